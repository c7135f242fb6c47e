"""The damped printed plan on frictional ground: the contact reference against an independent route, MuJoCo.

The plan (printed formulation, spring.damping = 0.5 N m s/rad) sticks until |Ff| reaches mu_s Fn a few ms
before te, slides for under a millisecond while Fn falls from about one body weight to 0, and hops a few
micrometres. Expected from the other engine (MuJoCo's tendon damper on the spring's path, its own
contact; nothing shared but the plan):

- up to the reference's last stick -> slide transition, MuJoCo is within the judge's bounds
  (validate.judge.tolerances.CONTACT_SIGNALS) on every signal, and the reference without its damper is not:
  the agreement needs the damper, with the engines' sign and axis;
- the lift-off that follows is a sub-millisecond event: MuJoCo's first step off the floor approaches the
  reference's lift-off as its time step shrinks (the routes converge; the default step lags it).
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.contact import reference as contact
from leglab.model import freetoe
from leglab.model.params import load_params
from leglab.stance.planner import plan_stance
from validate.judge.contact import engine_signals, reference_signal_metrics, reference_signals
from validate.mujoco.replay import forward_replay, sim_times

DAMPED = ["plan.formulation=printed", "spring.damping=0.5"]
# finer MuJoCo steps, each with the equality/contact time constants at 2 steps (MuJoCo's floor)
FINER = ["sim.timestep=5e-5", "sim.eq_solref=1e-4", "sim.contact_solref=1e-4"]


def _run(sets: list[str]):
    p = load_params(sets=sets)
    stance = plan_stance(p, t_eval=sim_times(p))
    return p, stance, contact.simulate(p, stance, servo=(p.sim.kp, p.sim.kv))


def _last_slide_before_liftoff(ref: contact.ContactResult) -> tuple[float, float]:
    """(the last stick -> slide before the first lift-off, that lift-off) [s]."""
    lift = next(t for t, a, b in ref.transitions if b == "flight")
    slide = max(t for t, a, b in ref.transitions if a == "stick" and b.startswith("slide") and t <= lift)
    return slide, lift


def _first_off_floor(t: np.ndarray, sim: dict, after: float) -> float:
    off = (np.asarray(sim["contact"]) < 0.5) & (t > after)
    assert off.any(), "MuJoCo's toe never leaves the floor"
    return float(t[np.argmax(off)])


@pytest.fixture(scope="module")
def damped():
    p, stance, ref = _run(DAMPED)
    return p, stance, ref, forward_replay(p, stance, ground="contact")


def test_mujoco_agrees_with_the_damped_reference_until_the_slide(damped, monkeypatch) -> None:
    p, stance, ref, sim = damped
    slide, lift = _last_slide_before_liftoff(ref)
    assert slide < lift < p.plan.te
    eng = engine_signals({**sim, "t": stance.t})
    metrics = reference_signal_metrics(stance.t, eng, reference_signals(ref), p, end=slide)
    assert all(s["pass"] for s in metrics.values()), {k: s["max_rel_err"] for k, s in metrics.items()}
    # the same comparison without the reference's damper: far outside the bounds
    real = freetoe.damping
    monkeypatch.setattr(freetoe, "damping", lambda p_, q, qd: 0.0 * real(p_, q, qd))
    undamped = contact.simulate(p, stance, servo=(p.sim.kp, p.sim.kv))
    end = min(slide, _last_slide_before_liftoff(undamped)[0])
    off = reference_signal_metrics(stance.t, eng, reference_signals(undamped), p, end=end)
    assert not off["Fn"]["pass"] and not off["phi"]["pass"]


def test_mujoco_liftoff_converges_to_the_reference_with_the_step(damped) -> None:
    _, stance, ref, sim = damped
    slide, lift = _last_slide_before_liftoff(ref)
    lag_default = _first_off_floor(stance.t, sim, slide) - lift
    pf, stance_f, ref_f = _run(DAMPED + FINER)
    assert _last_slide_before_liftoff(ref_f)[1] == pytest.approx(lift, abs=1e-6)  # the reference: not the engine's step
    lag_fine = _first_off_floor(stance_f.t, forward_replay(pf, stance_f, ground="contact"), slide) - lift
    # MuJoCo leaves the floor after the reference (a soft contact lags the rigid one) and 5x finer steps
    # bring it at least 3x closer: the reference's sub-millisecond lift-off is the limit the engine tends to
    assert 0 < lag_fine < lag_default / 3
