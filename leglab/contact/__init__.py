"""The analytic contact reference: a plan on frictional ground (stick, slide, lift-off, flight, plastic landing)."""
