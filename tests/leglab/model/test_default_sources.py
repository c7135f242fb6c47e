"""Defaults chosen by a study or written elsewhere equal that other holder (leglab.model.defaults names it as the source).

Expected values: the study's own runs, as ``python -m validate.studies.drake`` would make them (its table is not
run here: the study function is replaced by one that records what it is asked for). The study runs every
contact approximation and time step with one toe material and varies the stiffness or the dissipation alone
around it: that centre is its choice, and its --quick run (README: "Drake (no four-bar, dt 1e-4 s)") the chosen step.
The Drake toe's radius: models/leg.xml's toe sphere, read by MuJoCo. The "MuJoCo default" solver settings:
MuJoCo's own defaults. The named stance `feasible`: the margin the design search recorded for it (README). The
touch-down deflection and rate: Eq. 9 as printed (from rest). The named servo gait: an orbit of the map its
command solved (one stride of it returns to it).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from leglab.model.defaults import DEFAULTS, GAITS, SERVO_GAITS, STANCES
from leglab.model.params import default_params, load_params
from leglab.stance import margins, planner
from leglab.stride import gait, servo_gait, servo_plant
from leglab.stride.stride import REFERENCE_SAMPLES
from tests import REPO
from validate.studies import drake


def _runs(monkeypatch, argv: list[str]) -> dict:
    asked = {}

    def record(config, sets, approximations, steps, materials):
        asked.update(approximations=approximations, steps=steps, materials=materials)
        return ""

    monkeypatch.setattr(drake, "study", record)
    assert drake.main(argv) == 0
    return asked


def test_drake_contact_defaults_are_the_studys_centre(monkeypatch):
    """drake.stiffness, drake.dissipation: the material every other run of the study differs from in one of the
    two; drake.time_step and approximation: the --quick run's step and first approximation."""
    materials = _runs(monkeypatch, [])["materials"]
    centre = materials[0]
    assert len(materials) > 2 and all(sum(a != b for a, b in zip(m, centre)) == 1 for m in materials[1:])
    assert (DEFAULTS["drake"]["stiffness"][0], DEFAULTS["drake"]["dissipation"][0]) == centre
    quick = _runs(monkeypatch, ["--quick"])
    assert quick["materials"] == [centre]
    assert quick["steps"] == [DEFAULTS["drake"]["time_step"][0]]
    assert quick["approximations"][0] == DEFAULTS["drake"]["approximation"][0]


def test_drake_toe_is_the_mujoco_models_toe():
    """drake.toe_radius is MuJoCo's (its source says so): the toe sphere of models/leg.xml, read by MuJoCo."""
    leg = mujoco.MjModel.from_xml_path(str(REPO / "models" / "scene.xml"))
    assert DEFAULTS["drake"]["toe_radius"][0] == pytest.approx(leg.geom("toe").size[0], rel=1e-12)


def test_mujoco_solver_defaults_are_mujocos_own():
    """The sim keys whose source is "MuJoCo default": the options of an empty model compiled by MuJoCo."""
    opt = mujoco.MjModel.from_xml_string("<mujoco/>").opt
    sim = {k: v for k, (v, _) in DEFAULTS["sim"].items()}
    assert (sim["solver_tolerance"], sim["solver_iterations"]) == (opt.tolerance, opt.iterations)
    assert (sim["impratio"], sim["noslip_iterations"]) == (opt.impratio, opt.noslip_iterations)


def test_the_named_feasible_stance_keeps_the_design_searchs_margin():
    """STANCES["feasible"] (its source and README "Design search": `python -m validate design --seed 0`, rounded to
    4 digits): plan margin +0.294 to the 3 digits recorded, friction binding."""
    p = default_params().replace(plan=STANCES["feasible"][0])
    out = margins.stance_metrics(p, planner.plan_stance(p), p.plan.mu_s)
    assert float(out["margin"]) == pytest.approx(0.294, abs=5e-4)
    assert str(out["binding"]) == "friction"


def test_the_default_stance_starts_from_rest_as_eq9_does():
    """Eq. 9 as printed, phi = phi_m (sin w t - s sin w0 t) with s = w / w0, has phi(0) = 0 and
    phi'(0) = phi_m (w - s w0) = 0: the default plan touches down with the ankle undeflected and at rest."""
    p = default_params()
    st = planner.plan_stance(p)
    assert st.t[0] == 0.0
    assert st.phi[0] == pytest.approx(0.0, abs=1e-15)
    assert st.qd[2, 0] - st.qd[0, 0] == pytest.approx(0.0, abs=1e-12)  # phi' = phi3' - phi1'


def test_the_controllers_input_ranges_are_the_assumptions_they_state():
    """Each stride input's range is the assumption its description writes out (an assumption has no other holder):
    k(t) scaled at most 20 % down and up, the swing within +- 30 ms, the retraction within +- 5 deg."""
    import re

    control = DEFAULTS["control"]
    pct = {k: float(re.search(r"at most (\d+) %", control[k][1]).group(1)) for k in ("k_scale_min", "k_scale_max")}
    assert control["k_scale_min"][0] == pytest.approx(1 - pct["k_scale_min"] / 100, rel=1e-12)
    assert control["k_scale_max"][0] == pytest.approx(1 + pct["k_scale_max"] / 100, rel=1e-12)
    assert control["swing_range_s"][0] == pytest.approx(1e-3 * float(re.search(r"\+- (\d+) ms", control["swing_range_s"][1]).group(1)))
    assert control["retract_range_deg"][0] == float(re.search(r"\+- (\d+) deg", control["retract_range_deg"][1]).group(1))


def test_the_named_servo_gait_is_an_orbit_of_the_servo_laws_map():
    """SERVO_GAITS["periodic"] (its source: `python -m validate.studies.servo_gait`, residual 7.2e-7): one stride of
    leglab's servo-law map from its touch-down state under its swing comes back to it, within 1e-5 of each
    component's scale (a motor rate to 1 mrad/s), the landing at the period's end."""
    overrides, swing, _ = GAITS["periodic"]
    base = load_params(base=overrides)
    p, sw = gait.design_params(base, [base.plan.phi0_deg, base.plan.dphi0, swing])
    stance = planner.plan_stance(p, t_eval=np.linspace(0.0, p.plan.te, REFERENCE_SAMPLES))
    z, swing_s, _ = SERVO_GAITS["periodic"]
    u = servo_gait.inputs(np.array([1.0, sw, p.stride.retract_deg]), swing_s)
    out = servo_plant.step(p, stance, np.array(z), u, (p.sim.kp, p.sim.kv))
    assert z[0] == 0.0
    assert np.max(np.abs((out[:7] - np.array(z)) / servo_plant.STATE_SCALE)) < 1e-5
