"""The complete stride: swing and flight, the periodic reference, the stride map, gaits and their screen."""
