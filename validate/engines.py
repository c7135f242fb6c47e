"""The engines behind one replay contract, by name: MuJoCo (validate/replay.py) and Drake
(validate/drake_replay.py).

Each engine's ``forward_replay(p, stance, ground=...)`` and ``inverse_replay(p, stance)`` take the
same inputs and return the same signal names and units (validate/replay.py's docstrings), so a
comparison can loop over :data:`ENGINES`. :func:`engine_record` is what the validation run keeps
of an extra engine's forward replay in metrics.json (``cases[i].engines.<name>``).
"""

from __future__ import annotations

import importlib
from dataclasses import replace
from typing import Any, Callable, NamedTuple

import numpy as np

from leglab.errors import ConfigError, SimulationError
from leglab.params import Params
from validate.cases import Case
from validate.compare import signal_metrics
from validate.tolerances import TOE_SLIP_LIMIT

ENGINES = ("mujoco", "drake")
_MODULES = {"mujoco": "validate.replay", "drake": "validate.drake_replay"}

SETTLE = 0.005  # [s] the first 5 ms (touch-down transient) are left out of force maxima
STOP_SPEED, STOP_HOLD = 1e-3, 0.01  # [m/s], [s]: sliding has stopped (speed below, held this long)
LIFT_HOLD = 0.005  # [s] a lift-off is a spell off the floor at least this long


def contact_summary(out: dict[str, np.ndarray]) -> dict[str, Any]:
    """Slip and normal-force figures of a frictional-ground replay (SI units).

    slip_onset_s: first time the toe has moved more than TOE_SLIP_LIMIT from touch-down;
    slip_end_s: first time after onset the sliding speed stays below 1 mm/s for 10 ms (None if never);
    slip_final_m: toe x displacement at lift-off or te; liftoff_s: start of the first spell of
    >= 5 ms off the floor (None if none); max_Fn_N, max_abs_Ff_N over [5 ms, lift-off or te];
    steps_off_floor: samples off the floor after 5 ms and before lift-off.
    """
    t, dx, off = out["t"], out["toe_dx"] - out["toe_dx"][0], out["contact"] < 0.5
    dt = t[1] - t[0]
    moved = np.abs(dx) > TOE_SLIP_LIMIT
    onset = float(t[np.argmax(moved)]) if moved.any() else None
    hold = max(int(round(LIFT_HOLD / dt)), 1)
    liftoff = None
    for i in np.flatnonzero(off):
        if off[i:i + hold].all() and i + hold <= len(t):
            liftoff = float(t[i])
            break
    end_i = len(t) - 1 if liftoff is None else int(np.searchsorted(t, liftoff))
    slip_end = None
    if onset is not None:
        # the contact point's sliding speed where the engine gives it (the toe point also rolls)
        if "slip_speed" in out:
            speed = out["slip_speed"]
        elif "toe_vx" in out:
            speed = np.hypot(out["toe_vx"], out["toe_vz"])
        else:  # the toe point's displacement rate (MuJoCo's replay reports no velocity)
            speed = np.hypot(np.gradient(out["toe_dx"], t), np.gradient(out["toe_dz"], t))
        slow = speed < STOP_SPEED
        n_hold = int(round(STOP_HOLD / dt))
        for i in range(int(np.searchsorted(t, onset)), len(t) - n_hold):
            if slow[i:i + n_hold].all():
                slip_end = float(t[i])
                break
    window = (t >= SETTLE) & (np.arange(len(t)) <= end_i)
    if not window.any():  # lifted off within the first 5 ms: no force window
        window = t >= SETTLE
    return {"slip_onset_s": onset, "slip_end_s": slip_end, "slip_final_m": float(dx[end_i]), "liftoff_s": liftoff,
            "max_Fn_N": float(out["Fn"][window].max()), "max_abs_Ff_N": float(np.abs(out["Ff"][window]).max()),
            "steps_off_floor": int((off & window).sum()), "off_floor_first_5ms": int((off & (t < SETTLE)).sum())}


class Replays(NamedTuple):
    forward: Callable[..., dict[str, np.ndarray]]
    inverse: Callable[..., dict[str, np.ndarray]]


def replays(engine: str) -> Replays:
    """The forward and inverse replay of one engine (imported on first use)."""
    if engine not in _MODULES:
        raise ConfigError(f"engine = {engine!r}: unknown option; allowed: {', '.join(ENGINES)}")
    mod = importlib.import_module(_MODULES[engine])
    return Replays(mod.forward_replay, mod.inverse_replay)


def series(sim: dict[str, Any]) -> dict[str, np.ndarray]:
    """The (N,) signals of a replay's output (drops points and scalars)."""
    return {k: np.asarray(v) for k, v in sim.items() if isinstance(v, np.ndarray) and v.ndim == 1 and k != "t"}


def engine_record(p: Params, stance: Any, case: Case, engine: str) -> dict[str, Any]:
    """An engine's forward replay of ``case``'s plan, compared with the plan as the case's MuJoCo
    signals are (same window, scales, tolerances): {"signals", "pass", "series"} and, on
    frictional ground, "contact" (:func:`contact_summary`); a diverged run gives
    {"error": message, "pass": False} instead of stopping the validation run."""
    try:
        sim = replays(engine).forward(p, stance, ground=case.ground)
    except SimulationError as exc:
        return {"error": str(exc), "pass": False}
    sig = series(sim)
    metrics = signal_metrics(replace(case, mujoco=sig), p)
    out = {"signals": metrics, "pass": all(m["pass"] for m in metrics.values()), "series": sig}
    if case.ground == "contact":
        out["contact"] = contact_summary(sim)
    if "elapsed_s" in sim:
        out["elapsed_s"] = float(sim["elapsed_s"])
    return out
