"""leglab/design."""
