"""validate/drake."""
