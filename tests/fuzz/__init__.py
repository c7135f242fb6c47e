"""The bad-input campaign: every command, found from its parser, gets every class of bad input."""
