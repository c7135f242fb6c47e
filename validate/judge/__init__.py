"""The comparison: cases, tolerances, per-signal agreement, the contact judge, the printed terms' diagnosis, verdicts."""
