"""The README's fast claims hold: ``python -m validate claims --fast`` run once (the fast commands:
python -m validate, leglab plan, the passive-ankle and Drake studies, and the constant claims, which run
nothing; about 2 min on 2 cores), every
claim it checks reported as holding. The expected values are the README's, as written."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from validate.claims import spec

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = tmp_path_factory.mktemp("claims") / "out"
    proc = subprocess.run([sys.executable, "-m", "validate", "claims", "--fast", "--out", str(out)], cwd=ROOT, check=False,
                          capture_output=True, text=True)
    assert proc.returncode in (0, 1), proc.stderr[-2000:]
    return json.loads((out / "claims.json").read_text())


def test_every_fast_claim_is_checked(report: dict) -> None:
    s = spec.load()
    fast = {c.id for c in s.claims if s.speed(c) == "fast"}  # the fast commands' claims and the constant claims
    assert {c["id"] for c in report["claims"]} == fast


def test_every_fast_claim_holds(report: dict) -> None:
    bad = [f"{c['id']}: {c['status']} (written {c['written']} {c['unit']}, found {c['found']}; {c['why']})"
           for c in report["claims"] if c["status"] != "holds"]
    assert not bad, "README claims that the commands do not produce:\n" + "\n".join(bad)
