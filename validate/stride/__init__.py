"""python -m validate stride: many strides in leglab, MuJoCo and Drake, per-stride numbers, figures, recording."""
