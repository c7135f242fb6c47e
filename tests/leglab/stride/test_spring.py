"""leglab.stride.spring: the energies a stride obey the spring's energy balance, a derivation:
dVs/dt = s . q' + (Vs / k) k' (Vs = Vs(q, k), s = dVs/dq), so over a stride
Vs(end) - Vs(start) = stored - returned + device, for the gait's k(t) and for a fixed spring (device 0)."""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model import consistent
from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stance.planner import plan_stance
from leglab.stride import spring
from leglab.stride.stride import REFERENCE_SAMPLES, Reference, stride


@pytest.fixture(scope="module")
def gait_setup():
    base, swing, _ = GAITS["periodic"]
    p = load_params(None, [], base=base)
    z = np.array([p.plan.phi0_deg, p.plan.dphi0, swing, p.plan.Td])
    return p, swing, z


def _balance(p, ref, z):
    e = spring.energies(p, ref, z)
    s = stride(p, ref, 0.0, float(np.deg2rad(z[0])), float(z[1]), with_series=True).traj["series"]
    k = ref.arrays(s["t"])["k"]
    v = consistent.spring_energy(p, s["q"].T, k)
    return e, float(v[-1] - v[0])


def test_the_gaits_spring_energy_balances(gait_setup):
    p, swing, z = gait_setup
    e, dv = _balance(p, Reference(p, swing), z)
    assert e["device_work_J"] != 0.0
    # trapezoid quadrature on the series' 0.25 ms grid: 1e-4 of the energy stored
    assert e["spring_stored_J"] - e["spring_returned_J"] + e["device_work_J"] == pytest.approx(dv, abs=1e-4 * e["spring_stored_J"])


def test_a_fixed_springs_energy_balances_with_no_device_work(gait_setup):
    p, swing, z = gait_setup
    planned = plan_stance(p, t_eval=np.linspace(0.0, p.plan.te, REFERENCE_SAMPLES))
    const = spring.constant_stance(planned, 14000.0)
    assert np.all(np.asarray(const.k) == 14000.0) and np.array_equal(const.q, planned.q)
    e, dv = _balance(p, Reference(p, swing, const), z)
    assert e["spring_stored_J"] - e["spring_returned_J"] == pytest.approx(dv, abs=1e-4 * e["spring_stored_J"])
