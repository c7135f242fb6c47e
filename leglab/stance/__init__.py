"""leglab/stance."""
