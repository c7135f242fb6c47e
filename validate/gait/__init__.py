"""``python -m validate gait``: the gait search as a command (screen in leglab's contact physics, then the nested solve and polish)."""
