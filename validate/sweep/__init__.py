"""validate/sweep."""
