"""The gait search's first stage: the leg's limits on many designs' planned stances at once.

A design's stance is planned in one batch with every other (:func:`leglab.stance.margins.plan_many`:
each stance its own RK45 steps, so a design's plan does not depend on its batch) and refused before
any stride is run when its knee angle theta1 = pi - phi1 - phi2 reaches the four-bar's toggle (180
deg) or folds flat (0) in the stance or the swing's minimum-jerk return (the reference's own check,
leglab.stride.stride.KNEE_RANGE_DEG), its k(t) leaves the spring's range (spring.k_min, k_max) or its
motor torques (the plan's consistent tau1, tau2, ideal servos) exceed leg.motor_torque_max. In the limits'
realizable region few designs of a wide space survive (measured: 130 of 8192 around the named gait,
0.14 % of a space twice as wide), so this stage is what lets a
search of a wide space spend its stride budget on designs the leg can run.

The batched planner takes one spring.damping: every batch is planned with the middle of the space's
damper range (so a design's verdict does not depend on its batch), exact when the space fixes it (the
default); when the range is not one value a design is refused only when it is outside a limit by more
than :data:`GUARD` (relative to the bound). The
exact check of each surviving design, with its own damper, the reference's 2001 samples and the
swing's return of k, is the stride stage's (:func:`leglab.stride.search.judge`).
"""

from __future__ import annotations

import numpy as np

from leglab.design import search as design
from leglab.design.space import base_value
from leglab.errors import PlanError
from leglab.model.params import Params
from leglab.stance import margins
from leglab.stride import flight
from leglab.stride.stride import KNEE_RANGE_DEG, knee_bump

SAMPLES = 201  # samples of each planned stance (0.5-1.25 ms over te 0.1-0.25 s)
SWING_SAMPLES = 101  # samples of each swing's return (the knee's check)
GUARD = 0.02  # relative to each bound: the batched plan's damper is the base's (see the module docstring)
BLOCK = 4096  # designs planned a batch at most (a power of 2: Sobol's balance)
# designs drawn at most per design asked for (measured pass rates: 0.14-1.6 % of a wide space), so a
# space the limits close is said to be closed after a minute, not an hour
DRAW_RATIO = 1024


def draw_cap(budget: int) -> int:
    """The most designs drawn for ``budget`` (a power of 2, Sobol's balance)."""
    return 1 << int(np.ceil(np.log2(budget * DRAW_RATIO)))


def block_size(need: int, drawn: int, cap: int) -> int:
    """The next batch: 64 designs a design still needed (a power of 2), at most BLOCK and what the cap leaves."""
    return min(BLOCK, cap - drawn, 1 << int(np.ceil(np.log2(64 * need))))
REASONS = ("input", "knee", "k_min", "k_max", "torque")


def stance_values(p: Params, cols: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The batched planner's per-stance values (SI) of designs given by column (search.AXES keys; the
    eq11.cN columns scale the base's Eq. 11 coefficients), through the design search's conversion."""
    n = len(next(iter(cols.values())))

    def value(key: str) -> np.ndarray:
        coeff = key.startswith("plan.phi2_coeffs_deg[")
        if coeff:
            return base_value(p, key) * cols[f"eq11.c{key[len('plan.phi2_coeffs_deg['):-1]}"]
        return cols[key] if key in cols else np.full(n, base_value(p, key))

    return design.stance_values(p, value)[0]


def knee_range(st, swing_s: np.ndarray, retract_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The knee angle theta1 = pi - phi1 - phi2 [rad]: its least and greatest over each design's stance
    and the swing's minimum-jerk return to the stance's start, with its knee bump (stride.retract_deg)."""
    tau = np.linspace(0.0, 1.0, SWING_SAMPLES)[:, None]
    swing = []
    for i in (0, 1):
        start = (st.q[i][:, -1], st.qd[i][:, -1], st.qdd[i][:, -1])
        end = (st.q[i][:, 0], st.qd[i][:, 0], st.qdd[i][:, 0])
        swing.append(flight.minimum_jerk(tau * swing_s, swing_s, start, end)[0])  # (SWING_SAMPLES, G)
    swing[1] = swing[1] + knee_bump(tau * swing_s, swing_s, retract_rad)[0]
    knee = np.concatenate([(np.pi - st.q[0] - st.q[1]).T, np.pi - swing[0] - swing[1]])
    return knee.min(axis=0), knee.max(axis=0)


def refusals(p: Params, cols: dict[str, np.ndarray], damping: tuple[float, float]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Each design's reason (REASONS, "" when it passes), and its planned k range [N/m] and peak motor
    torque [N m] ("k_lo", "k_hi", "torque_Nm"; NaN where its plan failed); ``damping`` the space's
    spring.damping range [N m s/rad] (planned at its middle, :data:`GUARD` when it is not one value)."""
    n = len(next(iter(cols.values())))
    nan = np.full(n, np.nan)
    guard = GUARD if damping[1] > damping[0] else 0.0
    pm = p.replace(spring={"damping": 0.5 * (damping[0] + damping[1])})
    try:
        st = margins.plan_many(pm, stance_values(p, cols), SAMPLES)
    except PlanError:  # one failed stance fails the batch: plan them one at a time to find which
        if n == 1:
            return np.array(["input"]), {"k_lo": nan, "k_hi": nan, "torque_Nm": nan}
        parts = [refusals(p, {k: v[i:i + 1] for k, v in cols.items()}, damping) for i in range(n)]
        return (np.concatenate([r for r, _ in parts]),
                {k: np.concatenate([v[k] for _, v in parts]) for k in ("k_lo", "k_hi", "torque_Nm")})
    with np.errstate(invalid="ignore"):
        k_lo, k_hi = st.k.min(axis=-1), st.k.max(axis=-1)
        torque = np.maximum(np.abs(st.tau1).max(axis=-1), np.abs(st.tau2).max(axis=-1))
        knee_lo, knee_hi = knee_range(st, np.asarray(cols["swing_s"], float), np.deg2rad(cols["stride.retract_deg"]))
    finite = np.isfinite(k_lo) & np.isfinite(k_hi) & np.isfinite(torque) & np.isfinite(knee_lo) & np.isfinite(knee_hi)
    lo, hi = np.deg2rad(KNEE_RANGE_DEG)
    why = np.full(n, "", dtype="<U6")
    why[finite & (torque > p.leg.motor_torque_max * (1 + guard))] = "torque"
    why[finite & (k_hi > p.spring.k_max * (1 + guard))] = "k_max"
    why[finite & (k_lo < p.spring.k_min * (1 - guard))] = "k_min"  # named first when both bounds are left
    why[finite & ((knee_lo <= lo) | (knee_hi >= hi))] = "knee"
    why[~finite] = "input"
    return why, {"k_lo": k_lo, "k_hi": k_hi, "torque_Nm": torque}
