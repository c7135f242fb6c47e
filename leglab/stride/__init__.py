"""leglab/stride."""
