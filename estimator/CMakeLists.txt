# estimator/: the LIT pose estimator and its metrics - see README.md. Empty until its issue.
