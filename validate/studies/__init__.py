"""validate/studies."""
