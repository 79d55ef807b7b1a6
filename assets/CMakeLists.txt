# assets/ holds data (textures, and from the ProLIT-world issue the five glass object models).
# No library target yet: nothing in it is code.
