"""``python -m validate spring``: what the variable stiffness buys, the gait against fixed springs at its speed."""
