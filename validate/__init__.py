"""validate: runs leglab's plans through MuJoCo and compares (design notes sec. 1, 5)."""
