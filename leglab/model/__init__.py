"""leglab/model."""
