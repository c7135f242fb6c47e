"""Validation levels 2 and 3: MuJoCo's inverse and forward replays of the default consistent plan.

Expected values come from the plan (leglab's analytic route) or from physics; tolerances are the
issue's targets (forces in body weight BW, torques in their peak).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from leglab.errors import ConfigError, SimulationError
from leglab.model.params import Params, default_params, load_params
from leglab.stance.planner import plan_stance
from validate.judge.tolerances import CONTACT_SETTLE_TIME, TOE_SLIP_LIMIT, TOLERANCES
from validate.mujoco import replay

FWD_PINNED, FWD_CONTACT = TOLERANCES[("forward", "pinned")], TOLERANCES[("forward", "contact")]
# Without the four-bar links MuJoCo's inverse dynamics and the plan are the same equations of the
# same rigid bodies: they agree to rounding (measured 3e-15 of the peak); 1e-9 leaves room for
# the order of floating-point sums, not for any physics.
ROUNDING_REL = 1e-9


@functools.cache
def _plan(sets: tuple[str, ...] = ()):
    p = load_params(sets=sets)
    return p, plan_stance(p, t_eval=replay.sim_times(p))


@functools.cache
def _forward(sets: tuple[str, ...] = (), ground: str = "pinned"):
    p, stance = _plan(sets)
    return replay.forward_replay(p, stance, ground)


def _rel(a, b) -> float:
    return float(np.abs(np.asarray(a) - b).max() / np.abs(b).max())


def _bw(p: Params) -> float:
    return p.body_weight


def test_inverse_replay_equals_the_plan_without_links() -> None:
    p, stance = _plan(("sim.link_mass=0",))
    inv = replay.inverse_replay(p, stance)
    for name in ("tau1", "tau2", "Ff", "Fn"):
        assert _rel(inv[name], getattr(stance, name)) < ROUNDING_REL, name
    np.testing.assert_allclose(inv["ankle_residual"], stance.ankle_residual, atol=1e-9)


def test_inverse_replay_with_links_differs_by_their_small_inertia() -> None:
    p, stance = _plan()
    inv = replay.inverse_replay(p, stance)
    for name in ("tau1", "tau2"):  # relative to the planned peak, as validate.judge.compare scales torques
        assert 1e-5 < _rel(inv[name], getattr(stance, name)) < TOLERANCES[("inverse", "pinned")][name][1], name
    links = 2 * p.sim.link_mass  # two 1 g links: their weight plus their acceleration (< 2 g)
    for name in ("Ff", "Fn"):
        assert np.abs(inv[name] - getattr(stance, name)).max() < links * 3 * p.leg.g, name


def test_rack_mass_changes_the_grf_as_physics_says() -> None:
    """Same motion, rack 0.8 kg heavier: the GRF grows by dm (a_hip + g), a_hip from the plan's x, z."""
    p, stance = _plan(("sim.link_mass=0",))
    heavy = load_params(sets=["sim.link_mass=0", "leg.m=3.0"])
    base, more = replay.inverse_replay(p, stance), replay.inverse_replay(heavy, stance)
    ax, az = np.gradient(stance.dx, stance.t), np.gradient(stance.dz, stance.t)
    inner = slice(2, -2)  # one-sided differences at the ends
    dm = heavy.leg.m - p.leg.m
    np.testing.assert_allclose((more["Ff"] - base["Ff"])[inner], dm * ax[inner], atol=1e-4 * _bw(p))
    np.testing.assert_allclose((more["Fn"] - base["Fn"])[inner], dm * (az + p.leg.g)[inner], atol=1e-4 * _bw(p))


def test_forward_replay_pinned_meets_the_targets() -> None:
    p, stance = _plan()
    f = _forward()
    assert np.abs(f["phi"] - stance.phi).max() < FWD_PINNED["phi"][0]
    for name in ("Ff", "Fn"):
        assert np.abs(f[name] - getattr(stance, name)).max() < FWD_PINNED[name][1] * _bw(p), name
    for name in ("tau1", "tau2"):
        assert _rel(f[name], getattr(stance, name)) < FWD_PINNED[name][1], name
    assert f["loop_closure"].max() < 1e-5
    assert f["toe_drift"].max() < 1e-4
    assert f["contact"].all()
    assert set(stance.columns()) <= set(f)


def test_forward_replay_pinned_converges_with_the_timestep() -> None:
    """Without the links (whose armature is a physical, timestep-free difference to the plan)."""
    coarse_sets, fine_sets = ("sim.link_mass=0",), ("sim.link_mass=0", "sim.timestep=1e-4")
    (_, stance), (_, sf) = _plan(coarse_sets), _plan(fine_sets)
    coarse, fine = _forward(coarse_sets), _forward(fine_sets)
    for name in ("phi", "Ff", "Fn", "tau1", "tau2"):
        e_coarse = np.abs(coarse[name] - getattr(stance, name)).max()
        e_fine = np.abs(fine[name] - getattr(sf, name)).max()
        assert e_fine < 0.8 * e_coarse, name


def test_forward_replay_linear_spring() -> None:
    sets = ("spring.law=linear",)
    p, stance = _plan(sets)
    f = _forward(sets)
    assert np.abs(f["phi"] - stance.phi).max() < FWD_PINNED["phi"][0]
    assert np.abs(f["Fn"] - stance.Fn).max() < FWD_PINNED["Fn"][1] * _bw(p)


def test_contact_slips_where_the_plan_violates_friction() -> None:
    """The default plan needs |Ff|/Fn = 0.74 > mu_s = 0.6 at the start: the toe slides forward."""
    p, stance = _plan()
    assert np.abs(stance.Ff / stance.Fn).max() > p.plan.mu_s
    f = _forward((), "contact")
    assert f["toe_dx"].max() > 1e-3  # millimetres of slip (Ff < 0 on the leg: the toe slides forward)


def test_contact_with_enough_friction_holds_the_toe() -> None:
    """mu_s = 1 clears the plan's friction demand: the toe stays within 0.5 mm of the pin."""
    sets = ("plan.mu_s=1.0",)
    p, stance = _plan(sets)
    assert np.abs(stance.Ff / stance.Fn).max() < p.plan.mu_s
    pinned, contact = _forward(sets), _forward(sets, "contact")
    late = stance.t >= CONTACT_SETTLE_TIME
    drift = np.hypot(contact["toe_dx"] - pinned["toe_dx"], contact["toe_dz"] - pinned["toe_dz"])
    assert drift[late].max() < TOE_SLIP_LIMIT


def test_contact_grf_matches_pinned_after_10ms() -> None:
    sets = ("plan.mu_s=1.0",)
    p, stance = _plan(sets)
    pinned, contact = _forward(sets), _forward(sets, "contact")
    late = stance.t >= CONTACT_SETTLE_TIME
    for name in ("Ff", "Fn"):
        assert np.abs(contact[name] - pinned[name])[late].max() < FWD_CONTACT[name][1] * _bw(p), name


def test_divergence_raises_with_time_and_quantity() -> None:
    p, stance = _plan()
    bad = p.replace(sim={"kv": 2000.0})  # explicit damping far beyond the Euler limit
    with pytest.raises(SimulationError, match=r"t = \d.*diverged, qvel\["):
        replay.forward_replay(bad, stance)


def test_forward_replay_rejects_the_free_ground() -> None:
    p, stance = _plan()
    with pytest.raises(ConfigError, match="pinned, contact"):
        replay.forward_replay(p, stance, "free")


def test_resampled_plan_is_accepted() -> None:
    p = default_params()
    stance = plan_stance(p)  # 401 samples, not the step grid
    f = replay.forward_replay(p, stance)
    assert len(f["t"]) == len(replay.sim_times(p))
    on_grid = plan_stance(p, t_eval=f["t"])
    assert np.abs(f["phi"] - on_grid.phi).max() < FWD_PINNED["phi"][0]
