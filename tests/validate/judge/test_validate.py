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


# The tests on the default run are marked slow: the run takes ~2 min (each of the three other runs as long).
@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate") / "run"
    # --check's verdict depends on the frictional-ground cases too (tests/test_contact_agreement.py)
    assert main(["--out", str(out), "--quiet"]) == 0
    return out


def _metrics(out: Path) -> dict:
    return json.loads((out / "metrics.json").read_text())


@pytest.mark.slow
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


@pytest.mark.slow
def test_contact_cases_are_judged_against_the_reference(default_run):
    # No "slip expected" any more: a frictional-ground case passes when MuJoCo agrees with the
    # analytic contact reference of its plan (leglab.contact.reference), whatever that physics does.
    # Expected: each engine's own figures of the same run (MuJoCo and Drake, independent of the reference and
    # of each other), within the contact events' tolerances (validate/judge/tolerances.py CONTACT_EVENTS).
    from validate.judge.contact_metrics import KEYS
    from validate.judge.tolerances import CONTACT_EVENTS

    cases = {c["id"]: c for c in _metrics(default_run)["cases"]}
    for form in ("consistent", "printed"):
        case = cases[f"{form}/forward/contact"]
        assert case["expectation"] == "reference"
        assert set(case["contact"]["reference"]) == set(KEYS)
        assert set(case["contact"]["mujoco"]) == set(KEYS) | {"steps_off_floor"}
        assert set(case["signals"]) >= {"Ff", "Fn", "tau1", "tau2", "phi", "x", "z", "toe_x"}
        ref = case["contact"]["reference"]
        engines = {"mujoco": case["contact"]["mujoco"], "drake": case["engines"]["drake"]["contact"]}
        for name, fig in engines.items():
            for key, (tol_abs, tol_rel) in CONTACT_EVENTS.items():
                if ref[key] is None:  # none in the reference (no lift-off before te): none in the engine either
                    assert fig[key] is None, (form, name, key, fig[key])
                    continue
                assert abs(fig[key] - ref[key]) <= max(tol_abs, tol_rel * abs(ref[key])), (form, name, key, fig[key], ref[key])
    # what the figures say happens: the consistent plan slides from touch-down and sticks again before te; the
    # printed plan lifts off before te (README "What it finds")
    consistent_ref = cases["consistent/forward/contact"]["contact"]["reference"]
    assert consistent_ref["slip_onset_s"] < consistent_ref["slip_end_s"] < 0.2 and consistent_ref["liftoff_s"] is None
    assert cases["printed/forward/contact"]["contact"]["reference"]["liftoff_s"] < 0.2
    assert (default_run / "figures" / "contact.png").is_file()


@pytest.mark.slow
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


@pytest.mark.slow
def test_printed_formulation_disagrees_with_physics(default_run):
    """README: replaying the printed plan needs torques 32 % (tau2) off the printed ones, 99 % of that difference
    explained by the printed terms (report.md "Diagnosis"). Expected from an independent route: the consistent
    equations (leglab.model.consistent, checked against Pinocchio and Drake) along the printed plan's own motion
    give the torques the chain needs; the run's tau1/tau2 errors must be theirs within the inverse-pinned
    tolerance (MuJoCo's four-bar armature), and its explained share must equal the share of MuJoCo's own
    inverse replay (run here) that this physics-minus-printed difference explains."""
    from leglab.model import consistent
    from leglab.model.params import load_params
    from leglab.stance.planner import plan_stance
    from validate.judge.tolerances import tolerance
    from validate.mujoco.replay import inverse_replay, sim_times

    cases = {c["id"]: c for c in _metrics(default_run)["cases"]}
    inv = cases["printed/inverse/pinned"]
    assert inv["expectation"] == "differ" and inv["pass"]
    p = load_params(sets=["plan.formulation=printed"])
    stance = plan_stance(p, t_eval=sim_times(p))
    physics = consistent.generalized_forces(p, stance.q, stance.qd, stance.qdd, stance.k)
    sim = inverse_replay(p, stance)
    for row, name in enumerate(("tau1", "tau2")):
        plan = getattr(stance, name)
        scale = float(np.abs(plan).max())
        tol_abs, tol_rel = tolerance("inverse", "pinned", name)
        expected = float(np.abs(physics[row] - plan).max()) / scale
        sig = inv["signals"][name]
        assert abs(sig["max_rel_err"] - expected) <= (tol_abs + tol_rel * scale) / scale, (name, sig, expected)
        observed = sim[name] - plan
        explained = 1.0 - np.linalg.norm(observed - (physics[row] - plan)) / np.linalg.norm(observed)
        assert inv["diagnosis"]["explained"][name] == pytest.approx(explained, abs=1e-9), name
        if name == "tau2":  # the README's signal: off by far more than its tolerance, and nearly all explained
            assert not sig["pass"] and expected > 10 * (tol_abs + tol_rel * scale) / scale
            bound = 1.0 - (tol_abs + tol_rel * scale) * np.sqrt(observed.size) / np.linalg.norm(observed)
            assert explained >= bound  # what is left is MuJoCo vs the consistent chain, inside its tolerance
    assert {"gravity", "grf"} <= set(inv["diagnosis"]["ranked_terms"])  # G_q and F_q differ (docs/design.md sec. 3)


@pytest.mark.slow
def test_metrics_schema(default_run):
    m = _metrics(default_run)
    assert m["schema"] == 1 and set(m["parameters"]) == {"leg", "spring", "plan", "sim", "stride", "control", "drake"}
    for c in m["cases"]:
        assert {"id", "formulation", "replay", "ground", "signals", "ankle_residual_max", "constraints", "pass"} <= set(c)
        expected = {"Ff", "Fn", "tau1", "tau2"} | ({"phi", "x", "z"} if c["replay"] == "forward" else set())
        contact = c["ground"] == "contact"  # judged against the contact reference: also the toe, and RMS
        assert set(c["signals"]) == expected | ({"toe_x"} if contact else set())
        for s in c["signals"].values():
            keys = {"max_abs_err", "rms_err", "scale", "max_rel_err", "tol_abs", "tol_rel", "pass"}
            assert set(s) == keys | ({"rms_rel_err", "tol_rms_rel", "n_samples"} if contact else set())
        # the scales validate/judge/tolerances.py documents: body weight for the forces, the leg's length for x, z
        # (from the run's own parameters, not from the code that set them)
        leg = m["parameters"]["leg"]
        for name in ("Ff", "Fn"):
            assert c["signals"][name]["scale"] == pytest.approx((leg["m"] + leg["m1"] + leg["m2"] + leg["m3"]) * leg["g"])
        for name in {"x", "z"} & set(c["signals"]) if not contact else ():  # on frictional ground: absolute, in m
            assert c["signals"][name]["scale"] == pytest.approx(leg["l1"] + leg["l2"] + leg["l3"])
        if c["replay"] != "inverse":
            assert {"forward_velocity", "height_return", "normal_force", "friction"} <= set(c["constraints"])


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_config_reruns_exactly(default_run, tmp_path):
    # The resolved config reproduces the run's numbers bit for bit (determinism).
    out = tmp_path / "again"
    assert main(["--config", str(default_run / "config.toml"), "--out", str(out), "--quiet"]) == 0
    a, b = _metrics(default_run)["cases"], _metrics(out)["cases"]
    assert [c["signals"] for c in a] == [c["signals"] for c in b]


@pytest.mark.slow
def test_far_parameter_set_agrees(tmp_path):
    # Nothing tuned to Table I: a heavier rack and a longer shank still agree (consistent cases).
    out = tmp_path / "far"
    assert main(["--set", "leg.m=3.5", "--set", "leg.l2=0.22", "--out", str(out), "--quiet"]) == 0
    cases = {c["id"]: c for c in _metrics(out)["cases"]}
    assert cases["consistent/forward/pinned"]["pass"] and cases["consistent/inverse/pinned"]["pass"]
    assert _metrics(out)["parameters"]["leg"]["m"] == 3.5


@pytest.mark.slow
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


@pytest.mark.slow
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
