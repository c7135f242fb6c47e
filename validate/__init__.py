"""validate: runs leglab's plans through MuJoCo and compares (docs/design.md sec. 1, 5)."""
