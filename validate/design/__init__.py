"""validate/design."""
