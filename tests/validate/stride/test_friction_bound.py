"""MuJoCo's slides ground on the free-flying leg's first stance (the named gait), against leglab's contact
physics with the same servo law (an independent route: scipy's integration of the hybrid stick/slide
model, Coulomb's law exact).

The stance sticks, then slides back from about 0.218 s; Fn reaches 0 at 0.2273 s and the toe, still
moving back, turns forward in the flight's first 3 ms. With the bound solved within each step
(sim.friction_bound = "solved") MuJoCo keeps |Ff| <= mu Fn at every step, lifts off 0.11 ms after leglab
and its toe's furthest-back point is leglab's within 0.55 % (0.9112 mm against 0.9162 mm). The predicted
bound (the default) starts a two-step oscillation of Fn and Ff there, |Ff| / Fn reaching 10.5: Fn first
reaches 0 at 0.2221 s and the toe goes back 1.195 mm (+30 %); that is the README's finding, not asserted here.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stride.stride import Reference, stride
from validate.stride.engines import mujoco_strides

# the furthest-back point is a turning point, so the step's timing hardly moves it; 2 % allows MuJoCo's soft
# friction's creep while it sticks (0.001 mm by 0.1 s) and its 0.1 ms step, four times the measured 0.55 %
SLIP_REL = 0.02
LIFTOFF_S = 2e-4  # two of MuJoCo's stride steps (1e-4 s)

pytestmark = pytest.mark.slow


@functools.cache
def _first_stance():
    base, swing, _ = GAITS["periodic"]
    p = load_params(None, ["sim.friction_bound=solved"], base=base)
    ref = Reference(p, swing)
    phi, dphi = np.deg2rad(p.plan.phi0_deg), p.plan.dphi0
    rec = stride(p, ref, 0.0, phi, dphi, servo=(p.sim.kp, p.sim.kv), with_series=True)
    run = mujoco_strides(p, ref, phi, dphi, rec.liftoff_s + 0.005)
    assert not run["note"], run["note"]
    return p, rec, run


def test_solved_bound_keeps_mujocos_friction_inside_the_cone_through_the_lift_off():
    p, _, run = _first_stance()
    fn, ff = np.asarray(run["Fn"]), np.asarray(run["Ff"])
    assert np.all(np.abs(ff) <= p.plan.mu_s * fn * (1 + 1e-8) + 1e-12)
    flying = np.asarray(run["toe"])[:, 1] > 1e-6
    assert flying.any() and np.all(ff[flying] == 0.0)  # no friction on a toe in the air


def test_solved_bound_slides_as_far_as_leglab_and_lifts_off_with_it():
    """Lift-off is where Fn reaches 0 after the stance (leglab's event; MuJoCo's first such step); the slip
    compared is the toe's furthest-back point within 5 ms of it (the stance's slide and the flight's start)."""
    _, rec, run = _first_stance()
    t, toe, fn = np.asarray(run["t"]), np.asarray(run["toe"]), np.asarray(run["Fn"])
    lift = int(np.argmax((t > 0.5 * rec.liftoff_s) & (fn <= 0.0)))
    assert abs(t[lift] - rec.liftoff_s) <= LIFTOFF_S
    assert rec.slip_m < -2e-4  # it does slide back (a stuck toe would make the comparison empty)
    series = rec.traj["series"]
    window = np.asarray(series["t"]) <= rec.liftoff_s + 0.005
    leglab_back = np.asarray(series["toe"])[window, 0].min()
    assert toe[t <= rec.liftoff_s + 0.005, 0].min() == pytest.approx(leglab_back, rel=SLIP_REL)
