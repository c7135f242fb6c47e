"""CI: on the default plan the analytic contact reference, MuJoCo and Drake agree on frictional ground.

The expected values are the reference's (leglab.contact.reference, an independent route: numpy/scipy
rigid-body contact with Coulomb friction, the engines' servo law); each engine's numbers are its
own (contact forces, joint states). Targets: validate/judge/tolerances.py (CONTACT_SIGNALS,
CONTACT_EVENTS, MAX_STEPS_OFF_FLOOR): Ff, Fn within 3 % of body weight RMS and 10 % max after
5 ms, slip onset within 1 ms, end of sliding within 2 ms, toe displacement within 5 % or 0.2 mm,
lift-off within 2 ms, no step off the floor while the reference presses.
"""

import importlib

import numpy as np
import pytest

from leglab.model.params import default_params
from leglab.stance import planner
from validate.judge.contact import judge_engine, reference, reference_signal_metrics
from validate.judge.contact_metrics import reference_metrics
from validate.judge.tolerances import CONTACT_REFERENCE_SETTLE, TOE_SLIP_LIMIT
from validate.mujoco.replay import sim_times


@pytest.fixture(scope="module")
def default_reference():
    p = default_params()
    t = sim_times(p)
    stance = planner.plan_stance(p, t_eval=t)
    ref = reference(p, stance)
    return p, t, stance, ref, reference_metrics(ref, p.plan.te)


def test_reference_default_plan(default_reference):
    """What the engines are held to, by what decides it: the plan asks |Ff|/Fn above mu_s at touch-down (its own
    Eq. 10 ratio, from the planner, not the hybrid integration), so the reference slides from t = 0, passes the
    0.5 mm slip limit before it sticks again, and stays on the floor. Its numbers (onset, end, final slip) are
    held to MuJoCo's and Drake's, computed in the next test, not to typed readings."""
    p, _, stance, ref, fig = default_reference
    assert abs(stance.Ff[0]) / stance.Fn[0] > p.plan.mu_s
    assert abs(ref.mode[0]) == 1 and [(a, b) for _, a, b in ref.transitions][:1] == [("slide+", "stick")]
    stick = ref.transitions[0][0]
    assert 0.0 < fig["slip_onset_s"] < stick and fig["slip_end_s"] == pytest.approx(stick, abs=1e-12)
    assert fig["slip_final_m"] > TOE_SLIP_LIMIT
    assert fig["liftoff_s"] is None
    assert np.all(ref.toe_z == 0.0)


@pytest.mark.parametrize("engine", ["mujoco", "drake"])
def test_engine_agrees_with_reference(default_reference, engine):
    p, t, stance, ref, fig = default_reference
    module = {"mujoco": "validate.mujoco.replay", "drake": "validate.drake.replay"}[engine]
    sim = importlib.import_module(module).forward_replay(p, stance, ground="contact")
    verdict = judge_engine(p, t, ref, fig, sim)
    failed = {k: (round(s["rms_rel_err"], 4), round(s["max_rel_err"], 4)) for k, s in verdict["signals"].items()
              if not s["pass"]}
    failed.update({k: e for k, e in verdict["events"].items() if not e["pass"]})
    off = verdict["contact"]["steps_off_floor"]
    assert off == 0, verdict["contact"]
    assert not failed, failed
    assert verdict["pass"]


def test_a_lift_off_before_the_settle_time_leaves_the_events_to_judge():
    """A toe that leaves before the settle time gives no samples to compare: each signal says so
    (n_samples 0, NaN errors) instead of failing the run; a window with samples counts them."""
    p = default_params()
    t = np.linspace(0.0, 0.02, 81)
    sig = {"Ff": np.zeros_like(t), "Fn": np.full_like(t, 10.0)}
    ref = {"Ff": np.zeros_like(t), "Fn": np.full_like(t, 10.0)}
    empty = reference_signal_metrics(t, sig, ref, p, end=0.5 * CONTACT_REFERENCE_SETTLE)
    assert set(empty) == {"Ff", "Fn"}
    assert all(s["n_samples"] == 0 and np.isnan(s["max_abs_err"]) and "events" in s["note"] for s in empty.values())
    full = reference_signal_metrics(t, {**sig, "Fn": sig["Fn"] + 20.0}, ref, p)
    assert full["Fn"]["n_samples"] == int(np.sum(t >= CONTACT_REFERENCE_SETTLE)) and not full["Fn"]["pass"]
