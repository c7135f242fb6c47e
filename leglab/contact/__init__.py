"""leglab/contact."""
