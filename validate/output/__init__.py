"""validate/output."""
