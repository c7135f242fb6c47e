"""What a validation run writes: report.md, figures, the rerun recording and its style."""
