"""The test suite; one folder a package (tests/leglab/model tests leglab/model, ...)."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]  # the repository root
