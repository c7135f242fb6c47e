"""``python -m validate control``: a named gait controlled stride to stride under disturbances, in leglab, MuJoCo and Drake."""
