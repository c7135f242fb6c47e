"""validate/bench."""
