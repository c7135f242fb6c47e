"""Constant claims: a README number read from a named constant of the code or a line of a repository file, with
no command run. Judged on a toy module and a toy file written here, so each expected value is the one written
into them (an arrow scale of 0.002 m/N is 1 cm = 0.01 / 0.002 = 5 N by hand); a changed value is "differs", a
missing name or file "not produced", a malformed source refused by claim id and field."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

from leglab.errors import ConfigError
from validate.__main__ import main
from validate.claims import resolve, spec
from validate.claims.cli import select

TOY = '''
from typing import NamedTuple

class Rule(NamedTuple):
    lo: float
    hi: float
    reason: str

GRF_M_PER_N = 0.002
WINDOW = (1600, 1000)
RULES = {"stride": {"retract_deg": Rule(-60.0, 60.0, "beyond, the swing leaves the range")}}

def screen(p, n=4096, seed=0):
    return n
'''
RUN = "#!/usr/bin/env bash\n.venv/bin/python -m tools.mutation --sample 30 --seed 0 --min-score 0.9\n"


def claim(cid: str, text: str, value: str, **more: object) -> dict:
    return {"id": cid, "text": text, "value": value, "unit": "", "tol": 0.0, **more}


CLAIMS = [
    claim("scale", "GRF at 1 cm = 5 N", "5", source="python:toyconst.GRF_M_PER_N", scale=0.01, reciprocal=True),
    claim("scale-changed", "GRF at 1 cm = 6 N", "6", source="python:toyconst.GRF_M_PER_N", scale=0.01, reciprocal=True),
    claim("window", "Xvfb, 1600x1000", "1000", source="python:toyconst.WINDOW", key=[1]),
    claim("rule", "beyond 60 deg", "60", source="python:toyconst.RULES", key=["stride", "retract_deg", "hi"]),
    claim("rule-low", "beyond 60 deg", "60", source="python:toyconst.RULES", key=["stride", "retract_deg", "lo"],
          scale=-1.0),
    claim("default", "a screen of 4096 designs", "4096", source="python:toyconst.screen", key=["n"]),
    claim("sample", "a sample of 30", "30", source="file:.ci/run", key=[{"find": r"--sample (\d+)"}]),
    claim("score-changed", "fails below 0.8", "0.8", source="file:.ci/run", key=[{"find": r"--min-score ([0-9.]+)"}]),
    claim("no-name", "a sample of 30", "30", source="python:toyconst.SAMPLE"),
    claim("no-module", "a sample of 30", "30", source="python:toyconst_nonesuch.SAMPLE"),
    claim("no-file", "a sample of 30", "30", source="file:.ci/nonesuch", key=[{"find": r"(\d+)"}]),
]
SPEC = {"commands": {"toy": {"argv": ["python", "-c", "pass"], "files": ["out.json"], "speed": "slow", "measured_s": 9}},
        "claims": CLAIMS}


@pytest.fixture()
def toy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> spec.Spec:
    """The toy module on sys.path, the toy repository as the file sources' root."""
    (tmp_path / "toyconst.py").write_text(TOY)
    (tmp_path / ".ci").mkdir()
    (tmp_path / ".ci" / "run").write_text(RUN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(resolve, "ROOT", tmp_path)
    monkeypatch.delitem(sys.modules, "toyconst", raising=False)
    return spec.parse(SPEC)


def test_constants_hold_differ_or_are_not_produced(toy: spec.Spec) -> None:
    got = {c.id: resolve.judge(c, None) for c in toy.claims}
    for cid in ("scale", "window", "rule", "rule-low", "default", "sample"):
        assert got[cid].status == "holds", (cid, got[cid])
    assert got["scale"].found == pytest.approx(5.0)  # 0.01 m / 0.002 m/N
    assert got["rule-low"].found == pytest.approx(60.0)  # -1 x the rule's lo, -60
    assert got["scale-changed"].status == "differs" and got["scale-changed"].rel_diff == pytest.approx(1 / 6)
    assert got["score-changed"].status == "differs" and got["score-changed"].found == pytest.approx(0.9)
    assert got["no-name"].status == "not produced" and "no 'SAMPLE'" in got["no-name"].why
    assert got["no-module"].status == "not produced" and "toyconst_nonesuch" in got["no-module"].why
    assert got["no-file"].status == "not produced" and "no file .ci/nonesuch" in got["no-file"].why


def test_a_constant_claim_is_fast_and_runs_no_command(toy: spec.Spec) -> None:
    assert {c.id for c in select(toy, True, [])} == {c["id"] for c in CLAIMS}  # the toy command is slow: none of its
    assert all(toy.speed(c) == "fast" and not c.command for c in toy.claims)


def test_the_command_reports_a_changed_constant_as_differs(toy: spec.Spec, tmp_path: Path) -> None:
    path = tmp_path / "claims.toml"
    ids = ("scale", "scale-changed", "sample")
    doc = {"claims": [c for c in CLAIMS if c["id"] in ids]}
    path.write_text("claims = [\n" + "".join(f"  {_inline(c)},\n" for c in doc["claims"]) + "]\n")
    out = tmp_path / "out"
    assert main(["claims", "--spec", str(path), "--fast", "--out", str(out)]) == 1
    got = {c["id"]: c for c in json.loads((out / "claims.json").read_text())["claims"]}
    assert {i: got[i]["status"] for i in ids} == {"scale": "holds", "scale-changed": "differs", "sample": "holds"}
    assert got["sample"]["source"] == "file:.ci/run" and got["sample"]["command"] == ""
    assert "| scale-changed | differs | 6  |" in (out / "claims.md").read_text()
    assert not (out / "runs").exists()  # no command was run


def _inline(c: dict) -> str:
    """One claim as a TOML inline table (strings as JSON strings, which TOML reads alike)."""
    def val(v: object) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{json.dumps(k)} = {val(x)}" for k, x in v.items()) + "}"
        return json.dumps(v)
    return val(c)


@pytest.mark.parametrize("change, message", [
    ({"source": "pythn:toyconst.X"}, "source = 'pythn:toyconst.X': unknown kind 'pythn'"),
    ({"source": "python:GRF_M_PER_N"}, "source = 'python:GRF_M_PER_N': not a dotted Python name"),
    ({"source": "python:toy const.X"}, "not a dotted Python name"),
    ({"source": "file:../secrets"}, "source = 'file:../secrets': not a path inside the repository"),
    ({"source": "file:/etc/passwd"}, "not a path inside the repository"),
    ({"source": 3}, "source = '3': not str"),
    ({"command": "toy"}, "command = 'toy' with source = 'python:toyconst.GRF_M_PER_N'; allowed: either command and file"),
    ({"file": "out.json"}, "file = 'out.json' with source"),
    ({"reciprocal": "yes"}, "reciprocal = 'yes': not true or false"),
    ({"key": "n"}, "key = 'n': not a non-empty list of path components"),
])
def test_a_malformed_constant_claim_is_refused_by_id_and_field(change: dict, message: str) -> None:
    doc = {"commands": SPEC["commands"], "claims": [{**CLAIMS[0], **change}]}
    with pytest.raises(ConfigError, match=r"claim #1 \('scale'\): " + ".*" + re.escape(message)):
        spec.parse(doc)


def test_a_command_claim_still_needs_its_command_and_key() -> None:
    bare = {k: v for k, v in CLAIMS[0].items() if k not in ("source", "scale", "reciprocal")}
    with pytest.raises(ConfigError, match="missing key 'command'"):
        spec.parse({"commands": SPEC["commands"], "claims": [bare]})
    with pytest.raises(ConfigError, match="missing key 'key'"):
        spec.parse({"commands": SPEC["commands"], "claims": [{**bare, "command": "toy", "file": "out.json"}]})
