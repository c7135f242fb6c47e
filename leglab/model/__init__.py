"""The leg and its equations: parameters and defaults, kinematics, the consistent and printed formulations, the free-toe chain."""
