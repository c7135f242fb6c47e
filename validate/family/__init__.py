"""``python -m validate family``: gaits at stated speeds by continuation from a named gait."""
