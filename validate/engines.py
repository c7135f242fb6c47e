"""The engines behind one replay contract, by name: MuJoCo (validate/mujoco/replay.py) and Drake
(validate/drake/replay.py).

Each engine's ``forward_replay(p, stance, ground=...)`` and ``inverse_replay(p, stance)`` take the
same inputs and return the same signal names and units (validate/mujoco/replay.py's docstrings), so a
comparison can loop over :data:`ENGINES`. :func:`engine_record` is what the validation run keeps
of an extra engine's forward replay in metrics.json (``cases[i].engines.<name>``).
"""

from __future__ import annotations

import importlib
from dataclasses import replace
from typing import Any, Callable, NamedTuple

import numpy as np

from leglab.errors import ConfigError, SimulationError
from leglab.model.params import Params
from validate.judge import contact_metrics as cm
from validate.judge.cases import Case
from validate.judge.compare import signal_metrics
from validate.judge.tolerances import CONTACT_REFERENCE_SETTLE

ENGINES = ("mujoco", "drake")
_MODULES = {"mujoco": "validate.mujoco.replay", "drake": "validate.drake.replay"}

def contact_summary(out: dict[str, np.ndarray]) -> dict[str, Any]:
    """An engine's frictional-ground figures without a reference (SI units): the definitions of
    :func:`validate.judge.contact_metrics.engine_metrics`, plus ``steps_off_floor`` (samples off the floor
    after the first 5 ms and before lift-off or te) and ``off_floor_first_5ms``."""
    t = np.asarray(out["t"], float)
    toe = np.asarray(out["toe_dx"], float) - out["toe_dx"][0]
    on_floor = np.asarray(out["contact"]) > 0.5
    # the contact point's sliding speed where the engine gives it (the toe point also rolls)
    speed = out.get("slip_speed")
    figures = cm.engine_metrics(t, toe, on_floor, out["Ff"], out["Fn"], float(t[-1]), toe_vx=speed)
    end = figures["liftoff_s"] if figures["liftoff_s"] is not None else t[-1]
    off = ~on_floor
    figures["steps_off_floor"] = cm.steps_off_floor(t, off, end)
    figures["off_floor_first_5ms"] = int((off & (t < CONTACT_REFERENCE_SETTLE)).sum())
    return figures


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
