# generator/: dataset generation (scene sampling, physics, sharded writing) - see README.md.
# Empty until the dataset-generator issue; no target yet.
