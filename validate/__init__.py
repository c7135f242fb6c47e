"""validate: runs leglab's plans through MuJoCo and compares (docs/design.md sec. 1, 5)."""

from validate.gl import screen_environment

screen_environment()  # before any module of the package imports mujoco
