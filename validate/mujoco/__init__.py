"""MuJoCo: the MJCF leg from a parameter set, the slides ground, constraint preload, inverse / forward / batch replays."""
