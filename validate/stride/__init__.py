"""validate/stride."""
