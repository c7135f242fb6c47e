"""validate/mujoco."""
