"""leglab/paper."""
