"""A grid point's result does not depend on its neighbours: equal across chunk sizes, chunk order
and rollout threads to 1e-12 relative, in the plan and in every verdict (the sweep's contract)."""

from __future__ import annotations

import numpy as np

from leglab.model.params import default_params
from leglab.stance.planner import integrate_phi1
from validate.mujoco.replay import sim_times
from validate.sweep.compute import run_chunk
from validate.sweep.store import Job

REL = 1e-12


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    fin = np.isfinite(a)
    if not np.array_equal(fin, np.isfinite(b)):
        return False
    return bool(np.all(np.abs(a[fin] - b[fin]) <= REL * np.abs(a[fin])))


def test_the_planner_is_independent_of_the_chunk_size() -> None:
    p = default_params()
    t = sim_times(p)
    phi = np.deg2rad(np.repeat([37.0, 41.0, 44.0, 47.0], 3))
    dphi = np.tile([-1.5, 0.0, 1.5], 4)
    ref = integrate_phi1(p, phi, dphi, t)[0]
    for chunk in (5, 8):
        parts = [integrate_phi1(p, phi[i:i + chunk], dphi[i:i + chunk], t)[0] for i in range(0, phi.size, chunk)]
        assert _close(ref, np.concatenate(parts)), chunk
    for j in (0, 7):  # alone
        assert _close(ref[j], integrate_phi1(p, phi[j], dphi[j], t)[0][0]), j
    rev = integrate_phi1(p, phi[::-1], dphi[::-1], t)[0][::-1]  # neighbours in the other order
    assert _close(ref, rev)


def test_every_verdict_is_independent_of_the_chunk_and_threads() -> None:
    pd = default_params().to_dict()
    # two points outside Table III's ranges on contact ground (toe slips, lifts), two inside
    phi, dphi = np.array([37.0, 39.0, 41.0, 44.0]), np.array([-1.4, -1.0, 0.3, 0.4])
    whole = run_chunk(Job("a", "b", 0, 0, pd, phi, dphi, threads=2, feedforward=True))
    parts = [run_chunk(Job("a", "b", 0, i, pd, phi[s], dphi[s], threads=1, feedforward=True))
             for i, s in enumerate((slice(0, 1), slice(1, 4)))]
    for name, value in whole.items():
        if name.startswith("timing/"):
            continue
        split = np.concatenate([np.atleast_1d(p[name]) for p in parts])
        if value.dtype.kind in "fc":
            assert _close(value, split), name
        else:
            assert np.array_equal(value, split), name


def test_the_many_stance_planner_is_independent_of_the_batch() -> None:
    """The design search's planner (leglab.stance.margins.plan_many): each stance is bit-identical planned
    in a batch of 64 different stances or with two others, in another order."""
    from scipy.stats import qmc

    from leglab.design import search as design
    from leglab.design.space import DEFAULT_SPACE, base_value
    from leglab.stance import margins

    p = default_params()
    keys = [k for k, _, _ in DEFAULT_SPACE]
    x = qmc.scale(qmc.Sobol(len(keys), seed=1).random(64), [a for _, a, _ in DEFAULT_SPACE], [b for _, _, b in DEFAULT_SPACE])

    def plan(rows):
        cols = {k: x[rows, i] for i, k in enumerate(keys)}
        values = design.stance_values(p, lambda key: cols[key] if key in cols else np.full(len(rows), base_value(p, key)))[0]
        return margins.plan_many(p, values, 51)

    whole, few = plan(np.arange(64)), plan(np.array([40, 3, 17]))
    for name in ("q", "Fn", "Ff", "k"):
        a, b = getattr(whole, name), getattr(few, name)
        sel = (slice(None), [40, 3, 17]) if name == "q" else [40, 3, 17]
        assert np.array_equal(a[sel], b, equal_nan=True), name
