"""validate/judge."""
