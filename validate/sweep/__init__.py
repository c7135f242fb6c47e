"""python -m validate sweep: Table III re-judged in physics over any grid, in resumable chunks."""
