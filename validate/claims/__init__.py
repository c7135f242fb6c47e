"""The README's numbers, each checked against the output of the command that produces it."""
