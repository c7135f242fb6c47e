"""The claims command's judgement on a tiny synthetic output folder: a value that holds, one that differs,
one whose key or file is missing (not produced), and bad input (exit 2, nothing written)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from leglab.errors import ConfigError
from validate.__main__ import main
from validate.claims import spec
from validate.claims.cli import recognise, select
from validate.claims.resolve import judge, markdown_rows

SPEC = {
    "commands": {"toy": {"argv": ["python", "-c", "pass"], "files": ["out.json", "table.md"], "speed": "fast", "measured_s": 0}},
    "claims": [
        {"id": "holds", "text": "the toe slid 5.63 mm", "command": "toy", "file": "out.json",
         "key": ["cases", {"id": "a"}, "slip_m"], "value": "5.63", "unit": "mm", "scale": "mm"},
        {"id": "differs", "text": "peaks at 64.35 N", "command": "toy", "file": "out.json",
         "key": ["cases", {"id": "a"}, "max_Fn_N"], "value": "64.35", "unit": "N"},
        {"id": "no-key", "text": "lifts at 184.4 ms", "command": "toy", "file": "out.json",
         "key": ["cases", {"id": "a"}, "liftoff_s"], "value": "184.4", "unit": "ms", "scale": "ms"},
        {"id": "cell", "text": "Drake 0.5 / 0.7 % RMS", "command": "toy", "file": "table.md",
         "key": [{"route": "drake"}, "rms [%]", 1], "value": "0.7", "unit": "%"},
        {"id": "bound", "text": "within 0.3 % BW", "command": "toy", "file": "out.json",
         "key": ["cases", {"count": {"ok": True}}], "value": "0.3", "unit": "", "compare": "le"},
    ],
}


@pytest.fixture()
def toy(tmp_path: Path) -> tuple[spec.Spec, Path]:
    folder = tmp_path / "run"
    folder.mkdir()
    # 5.63 mm written: 5.6349e-3 m rounds to it; 64.3 N is 0.05 N off 64.35 (10x the half-digit tolerance)
    (folder / "out.json").write_text(json.dumps({"cases": [{"id": "a", "slip_m": 5.6349e-3, "max_Fn_N": 64.3, "ok": False},
                                                           {"id": "b", "ok": False}]}))
    (folder / "table.md").write_text("| route | rms [%] |\n|---|---|\n| mujoco | 0.3 / 3.7 |\n| drake | 0.5 / 0.72 |\n")
    return spec.parse(SPEC), folder


def test_holds_differs_and_not_produced(toy: tuple[spec.Spec, Path]) -> None:
    s, folder = toy
    got = {c.id: judge(c, folder) for c in s.claims}
    assert got["holds"].status == "holds" and got["holds"].found == pytest.approx(5.6349)
    assert got["differs"].status == "differs"
    assert got["differs"].rel_diff == pytest.approx(0.05 / 64.35)
    assert got["no-key"].status == "not produced" and "no key 'liftoff_s'" in got["no-key"].why
    assert got["cell"].status == "holds" and got["cell"].found == pytest.approx(0.72)
    assert got["bound"].status == "holds" and got["bound"].found == 0  # no case ok: 0 <= 0.3


def test_a_missing_file_and_an_unrun_command_are_not_produced(toy: tuple[spec.Spec, Path], tmp_path: Path) -> None:
    s, folder = toy
    (folder / "out.json").unlink()
    r = judge(s.claims[0], folder)
    assert r.status == "not produced" and "no out.json" in r.why
    r = judge(s.claims[0], None, "exit 3, outputs missing")
    assert r.status == "not produced" and r.why == "exit 3, outputs missing"


def test_an_ambiguous_selector_is_not_produced(toy: tuple[spec.Spec, Path]) -> None:
    s, folder = toy
    (folder / "out.json").write_text(json.dumps({"cases": [{"id": "a", "slip_m": 1}, {"id": "a", "slip_m": 2}]}))
    r = judge(s.claims[0], folder)
    assert r.status == "not produced" and "2 elements" in r.why


def test_markdown_rows_skip_the_rule_line() -> None:
    rows = markdown_rows("text\n| a | b |\n|---|---|\n| 1 | 2 |\n\n| c |\n|---|\n| 3 |\n")
    assert rows == [{"a": "1", "b": "2"}, {"c": "3"}]


def test_a_from_folder_is_recognised_by_its_files(toy: tuple[spec.Spec, Path], tmp_path: Path) -> None:
    s, folder = toy
    assert recognise(s, [str(folder)]) == {"toy": folder}
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ConfigError, match="holds no command's outputs"):
        recognise(s, [str(empty)])
    with pytest.raises(ConfigError, match="--only 'nonesuch': no such claim"):
        select(s, False, ["nonesuch"])


def test_bad_input_exits_2_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "claims"
    assert main(["claims", "--only", "nonesuch", "--out", str(out)]) == 2
    assert "--only 'nonesuch': no such claim" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["claims", "--from", str(empty), "--out", str(out)]) == 2
    assert "holds no command's outputs" in capsys.readouterr().err
    assert not out.exists()


def test_a_differing_claim_exits_1_with_both_reports(toy: tuple[spec.Spec, Path], tmp_path: Path) -> None:
    _, folder = toy
    path = tmp_path / "claims.toml"
    path.write_text(spec.SPEC_PATH.read_text().split("claims = [")[0] + _toml(SPEC))
    out = tmp_path / "out"
    assert main(["claims", "--spec", str(path), "--from", str(folder), "--out", str(out)]) == 1
    doc = json.loads((out / "claims.json").read_text())
    assert {c["id"]: c["status"] for c in doc["claims"]}["differs"] == "differs"
    assert "| differs | differs |" in (out / "claims.md").read_text()


def _toml(doc: dict) -> str:
    """``doc`` as TOML (claims as one inline table a line; the commands as tables)."""
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return "{" + ", ".join(f"{json.dumps(k)} = {val(x)}" for k, x in v.items()) + "}"
    lines = ["claims = ["] + [f"  {val(c)}," for c in doc["claims"]] + ["]"]
    for name, cmd in doc["commands"].items():
        lines += [f"[commands.{name}]"] + [f"{k} = {val(v)}" for k, v in cmd.items()]
    return "\n".join(lines) + "\n"


def test_counts_medians_and_csv_rows() -> None:
    from validate.claims.resolve import csv_rows, walk

    rows = csv_rows("formulation,slip,status\nprinted,1.0,ok\nprinted,3.0,ok\nprinted,nan,diverged\nconsistent,9.0,ok\n")
    # by hand: printed's finite slips are 1 and 3 (median 2); one printed row diverged
    assert walk(rows, ({"median": "slip", "where": {"formulation": "printed"}},)) == 2.0
    assert walk(rows, ({"count": {"status": "diverged"}},)) == 1
    assert walk(rows, ({"count": {"slip": ">2"}},)) == 2  # 3 and 9
    nested = [{"printed": {"plan": {"pass": 0.78}}}, {"printed": {"plan": {"pass": 0.0}}}]
    assert walk(nested, ({"min": "printed.plan.pass", "where": {"printed.plan.pass": ">0"}},)) == 0.78


def test_find_reads_a_number_out_of_a_text() -> None:
    from validate.claims.resolve import NotProduced, number, walk

    doc = {"binding": ["design: its own", "the toe goes through slide+, stick (slips 5.65 mm): pinned"]}
    assert number(walk(doc, ("binding", {"find": r"slips ([-0-9.]+) mm"}))) == 5.65
    with pytest.raises(NotProduced, match="no text"):
        walk(doc, ("binding", {"find": r"lifts at ([0-9.]+) s"}))
