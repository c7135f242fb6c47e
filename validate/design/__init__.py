"""python -m validate design: the design search, its candidates verified in MuJoCo and Drake."""
