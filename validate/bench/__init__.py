"""python -m validate.bench: the speed figures, measured in one run."""
