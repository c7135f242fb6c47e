"""The headless validation run: agreement, files, --check and bad input.

Expected agreement comes from an independent route: MuJoCo's own physics of the consistent
plan (contact/constraint forces, actuator forces, joint states) against leglab's analytic plan.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from validate.__main__ import main
from validate.mujoco import model as mjmodel

CASE_IDS = [f"{f}/{r}" for f in ("consistent", "printed", "feasible")
            for r in ("inverse/pinned", "forward/pinned", "forward/contact")]


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate") / "run"
    # --check's verdict depends on the frictional-ground cases too (tests/test_contact_agreement.py)
    assert main(["--out", str(out), "--quiet"]) == 0
    return out


def _metrics(out: Path) -> dict:
    return json.loads((out / "metrics.json").read_text())


def test_default_consistent_cases_agree(default_run):
    cases = {c["id"]: c for c in _metrics(default_run)["cases"]}
    assert sorted(cases) == sorted(CASE_IDS)
    for cid in ("consistent/inverse/pinned", "consistent/forward/pinned"):
        assert cases[cid]["pass"], cases[cid]["signals"]
        assert all(s["pass"] for s in cases[cid]["signals"].values())
    # The forward-replay targets (validate/judge/tolerances.py), toe pinned: phi within 0.1 deg, GRF within 1% of body
    # weight, torques within 2% of their peak.
    sig = cases["consistent/forward/pinned"]["signals"]
    assert sig["phi"]["max_abs_err"] < np.radians(0.1)
    assert sig["Ff"]["max_rel_err"] < 0.01 and sig["Fn"]["max_rel_err"] < 0.01
    assert sig["tau1"]["max_rel_err"] < 0.02 and sig["tau2"]["max_rel_err"] < 0.02


def test_contact_cases_are_judged_against_the_reference(default_run):
    # No "slip expected" any more: a frictional-ground case passes when MuJoCo agrees with the
    # analytic contact reference of its plan (leglab.contact.reference), whatever that physics does.
    from validate.judge.contact_metrics import KEYS

    cases = {c["id"]: c for c in _metrics(default_run)["cases"]}
    for form in ("consistent", "printed"):
        case = cases[f"{form}/forward/contact"]
        assert case["expectation"] == "reference"
        assert set(case["contact"]["reference"]) == set(KEYS)
        assert set(case["contact"]["mujoco"]) == set(KEYS) | {"steps_off_floor"}
        assert case["pass"] is case["contact_checks"]["mujoco"]["pass"]
        assert set(case["signals"]) >= {"Ff", "Fn", "tau1", "tau2", "phi", "x", "z", "toe_x"}
    ref = cases["consistent/forward/contact"]["contact"]["reference"]
    # the default plan slides from touch-down (|Ff|/Fn 0.74 > 0.6) and sticks again (MuJoCo, Drake: ~8, ~41 ms)
    assert 0.006 < ref["slip_onset_s"] < 0.011 and 0.035 < ref["slip_end_s"] < 0.047
    assert (default_run / "figures" / "contact.png").is_file()


def test_feasible_stance_sticks_and_agrees_on_frictional_ground(default_run):
    # The design search's named stance meets Eq. 10 with margin in its plan, so on frictional ground
    # the toe must stick and MuJoCo must agree with the plan within the pinned targets: phi
    # within 0.1 deg, GRF within 1% of body weight, torques within 2% of their peak.
    cases = {c["id"]: c for c in _metrics(default_run)["cases"]}
    case = cases["feasible/forward/contact"]
    assert all(r["pass"] for r in case["plan_constraints"].values())
    # judged against the contact reference (which sticks: no slip, no lift-off) and, kept beside
    # it, against its plan within the pinned targets
    assert case["expectation"] == "reference" and case["pass"] is True
    assert case["contact"]["reference"]["slip_onset_s"] is None and case["contact"]["reference"]["liftoff_s"] is None
    assert all(r["pass"] for r in case["constraints"].values()), case["constraints"]
    sig = case["signals_vs_plan"]
    assert sig["phi"]["max_abs_err"] < np.radians(0.1)
    assert sig["Ff"]["max_rel_err"] < 0.01 and sig["Fn"]["max_rel_err"] < 0.01
    assert sig["tau1"]["max_rel_err"] < 0.02 and sig["tau2"]["max_rel_err"] < 0.02
    assert cases["feasible/forward/pinned"]["pass"] and cases["feasible/inverse/pinned"]["pass"]


def test_printed_formulation_disagrees_with_physics(default_run):
    # The printed G_q, F_q and M_sq differ from the chain's physics (docs/design.md sec. 3): MuJoCo
    # replaying the printed plan must not reproduce its torques.
    cases = {c["id"]: c for c in _metrics(default_run)["cases"]}
    inv = cases["printed/inverse/pinned"]
    assert inv["expectation"] == "differ" and inv["pass"]  # as the project finds: it differs
    assert not all(s["pass"] for s in inv["signals"].values())
    assert inv["diagnosis"]["ranked_terms"]  # the report names the printed terms that differ


def test_metrics_schema(default_run):
    m = _metrics(default_run)
    assert m["schema"] == 1 and set(m["parameters"]) == {"leg", "spring", "plan", "sim", "stride", "drake"}
    for c in m["cases"]:
        assert {"id", "formulation", "replay", "ground", "signals", "ankle_residual_max", "constraints", "pass"} <= set(c)
        expected = {"Ff", "Fn", "tau1", "tau2"} | ({"phi", "x", "z"} if c["replay"] == "forward" else set())
        contact = c["ground"] == "contact"  # judged against the contact reference: also the toe, and RMS
        assert set(c["signals"]) == expected | ({"toe_x"} if contact else set())
        for s in c["signals"].values():
            keys = {"max_abs_err", "rms_err", "scale", "max_rel_err", "tol_abs", "tol_rel", "pass"}
            assert set(s) == keys | ({"rms_rel_err", "tol_rms_rel", "n_samples"} if contact else set())
            assert s["max_rel_err"] == pytest.approx(s["max_abs_err"] / s["scale"])
        if c["replay"] == "inverse":
            assert c["ankle_residual_max"] >= 0
        else:
            assert {"forward_velocity", "height_return", "normal_force", "friction"} <= set(c["constraints"])


def test_files_and_report(default_run):
    names = {p.name for p in default_run.iterdir()}
    assert {"metrics.json", "report.md", "figures", "validation.rrd", "config.toml", "model_pinned.xml",
            "model_contact.xml"} <= names
    assert not [n for n in names if n.startswith(".") and n != ".leglab-outputs"]  # no staging leftovers
    report = (default_run / "report.md").read_text()
    for cid in CASE_IDS:
        assert f"`{cid}`" in report
    assert "integrator" in report and "timestep" in report
    pngs = list((default_run / "figures").glob("*.png"))
    assert len(pngs) == 10 and all(p.stat().st_size > 10_000 for p in pngs)  # 7 signals, leg, verdicts, contact
    assert "reproduce.md" in report  # the paper's numbers are linked


def test_no_row_contradicts_its_cases_verdict(default_run):
    """A case expected to agree and passing has only "pass" rows; cases that are expected to
    differ say "within"/"off", never pass/FAIL, so the headline cannot be contradicted."""
    report = (default_run / "report.md").read_text()
    cases = {c["id"]: c for c in _metrics(default_run)["cases"]}
    rows = [line.split("|")[1:-1] for line in report.splitlines() if line.startswith("| `")]
    statuses: dict[str, set] = {}
    for cells in rows:
        cells = [x.strip() for x in cells]
        if len(cells) == 11 and cells[0].strip("`") in cases:
            statuses.setdefault(cells[0].strip("`"), set()).add(cells[-1])
    assert set(statuses) == set(cases)
    for cid, found in statuses.items():
        c = cases[cid]
        if c["expectation"] in ("agree", "reference"):  # expected to agree: with the plan, or the contact reference
            assert found == ({"pass"} if c["pass"] else found | {"FAIL"}), (cid, found)
        else:
            assert found <= {"within", "off"}, (cid, found)


def test_recording_reads_back(default_run):
    from leglab.model.defaults import STANCES

    def n_of(cid: str) -> int:  # one sample per MuJoCo step over te (0.2 s; the feasible stance's own te)
        te = STANCES["feasible"][0]["te"] if cid.startswith("feasible/") else 0.2
        return len(np.arange(0, te + 1e-12, 2.5e-4))

    rows: dict[str, int] = {}
    for chunk in RrdReader(default_run / "validation.rrd").stream():
        if not chunk.is_static:
            path = str(chunk.entity_path)
            rows[path] = rows.get(path, 0) + chunk.num_rows
    for cid in CASE_IDS:
        for sig in ("Ff", "Fn", "tau1", "tau2"):
            for kind in ("plan", "mujoco", "error"):
                assert rows.get(f"/signals/{sig}/{cid}/{kind}") == n_of(cid), (sig, cid, kind)
    assert any(p.startswith("/leg/consistent/forward/pinned/mujoco") for p in rows)


def test_config_reruns_exactly(default_run, tmp_path):
    # The resolved config reproduces the run's numbers bit for bit (determinism).
    out = tmp_path / "again"
    assert main(["--config", str(default_run / "config.toml"), "--out", str(out), "--quiet"]) == 0
    a, b = _metrics(default_run)["cases"], _metrics(out)["cases"]
    assert [c["signals"] for c in a] == [c["signals"] for c in b]


def test_far_parameter_set_agrees(tmp_path):
    # Nothing tuned to Table I: a heavier rack and a longer shank still agree (consistent cases).
    out = tmp_path / "far"
    assert main(["--set", "leg.m=3.5", "--set", "leg.l2=0.22", "--out", str(out), "--quiet"]) == 0
    cases = {c["id"]: c for c in _metrics(out)["cases"]}
    assert cases["consistent/forward/pinned"]["pass"] and cases["consistent/inverse/pinned"]["pass"]
    assert _metrics(out)["parameters"]["leg"]["m"] == 3.5


def test_check_fails_on_perturbed_mujoco(tmp_path, monkeypatch, capsys):
    # MuJoCo's rack 10% heavier than the plan's: physics must now disagree (GRF by ~7.7% of body
    # weight: 0.22 kg * g against 2.843 kg * g), and --check must say so with a non-zero exit.
    build = mjmodel.build_spec

    def heavier(p, ground=None, motor_limits=False):
        spec = build(p, ground, motor_limits)
        spec.body("rack").mass *= 1.1
        return spec

    monkeypatch.setattr(mjmodel, "build_spec", heavier)
    assert main(["--out", str(tmp_path / "bad"), "--quiet", "--check"]) == 1
    assert "consistent/forward/pinned" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, message",
    [
        (["--set", "leg.nope=1"], "unknown key 'leg.nope'"),
        (["--set", "leg.m=-2"], "leg.m = -2.0: out of range; allowed: 0.0001 <= m <= 1000 kg"),
        (["--set", "plan.s=1"], "resonance"),
        (["--set", "sim.timestep=0"], "sim.timestep = 0.0: out of range"),
        (["--set", "sim.ground=mud"], "sim.ground = 'mud': unknown option; allowed: pinned, contact"),
    ],
)
def test_bad_input_writes_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    assert main(args + ["--out", str(out), "--quiet"]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())


def test_unwritable_out(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["--out", str(blocker / "sub"), "--quiet"]) == 2
    assert "--out" in capsys.readouterr().err


def test_drake_runs_beside_mujoco(default_run):
    """Every forward case carries Drake's replay of the same plan, compared the same way; the
    consistent pinned case meets the pinned targets in Drake too, and on frictional ground
    Drake's toe slides (the default plan breaks the friction limit at touch-down)."""
    m = _metrics(default_run)
    assert m["drake"]["drake_version"] == "1.51.1" and m["drake"]["approximation"] == m["parameters"]["drake"]["approximation"]
    cases = {c["id"]: c for c in m["cases"]}
    for cid, c in cases.items():
        assert ("drake" in c["engines"]) == (c["replay"] == "forward"), cid
    pinned = cases["consistent/forward/pinned"]["engines"]["drake"]
    assert pinned["pass"] and set(pinned["signals"]) == {"Ff", "Fn", "tau1", "tau2", "phi", "x", "z"}
    contact = cases["consistent/forward/contact"]["engines"]["drake"]["contact"]
    assert contact["slip_onset_s"] is not None and contact["steps_off_floor"] == 0
