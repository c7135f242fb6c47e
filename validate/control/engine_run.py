"""The controlled gait in an engine: the controller of :mod:`leglab.stride.control` fed the engine's
own touch-down state, one decision a stride.

The reference the servos follow is re-planned at every touch-down the engine makes: stride i
runs the reference of its inputs u_i (:func:`leglab.stride.control.reference`) on the clock
t - T_i, T_i its planned start: T_1 = 0, and T_{i+1} the planned touch-down nearest the engine's,
T_i plus one period or a whole number more (:func:`leglab.stride.control.wrap_phase`), exactly as
leglab's map does. A touch-down is the toe's first step at
or below MIN_CLEARANCE after at least MIN_STRIDE_FRACTION of a period in which it flew; its state
x = (t_td - T_{i+1}, phi, phi') is read LANDED_S later (an engine's impact lasts a few steps,
leglab's is an instant) and the new inputs act from that step. The disturbances act as
:mod:`leglab.stride.disturbances` defines them, at the same times as in leglab.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from leglab.contact import limits
from leglab.errors import LeglabError, SimulationError
from leglab.model.params import Params
from leglab.stance.planner import Stance
from leglab.stride import control
from leglab.stride.disturbances import Disturbance
from leglab.stride.stride import MIN_CLEARANCE
from validate.control.legs import LEGS
from validate.mujoco import replay as mj_replay
from validate.stride.engines import feedforward, initial_state
from validate.stride.periods import LANDING_WINDOW_S, spells

LANDED_S = LANDING_WINDOW_S  # [s] after a landing: when the touch-down state is read and the inputs change
MIN_STRIDE_FRACTION = 0.5  # a landing this soon (x the period) after the last touch-down is a bounce of it
NO_TOUCHDOWN_PERIODS = 2.0  # no touch-down this long (x the period) after the last: a fall
COLLAPSE_FRACTION = 0.5  # the COM below this fraction of the gait's apex height: a fall
RECORD_EVERY = 20  # the leg's points are kept every 20th step (2 ms at 1e-4 s), for the recording


class Schedule:
    """The servos' reference rows (q, qd, qdd: phi1, phi2; k; ff), re-planned at each touch-down."""

    def __init__(self, p: Params, stance: Stance, ctl: control.Controller, t: np.ndarray, inverse: dict[str, np.ndarray]):
        self.p, self.stance, self.ctl, self.t, self.inverse = p, stance, ctl, t, inverse
        n = len(t)
        self.q, self.qd, self.qdd, self.k, self.ff = (np.zeros((2, n)), np.zeros((2, n)), np.zeros((2, n)), np.zeros(n),
                                                      np.zeros((2, n)))
        self.start_s = 0.0
        self.xs = [ctl.x_star.copy()]
        self.us = [ctl(ctl.x_star)]
        self.ref = control.reference(p, stance, self.us[0])
        self.fill(0)

    def fill(self, j: int) -> None:
        """Rows from step j over 2.5 periods (a stride that has not landed by then has fallen)."""
        dt = self.t[1] - self.t[0]
        hi = min(len(self.t), j + int(2.5 * self.ref.period / dt) + 2)
        s = self.t[j:hi] - self.start_s
        r = self.ref.arrays(s)
        self.q[:, j:hi], self.qd[:, j:hi], self.qdd[:, j:hi], self.k[j:hi] = r["q12"], r["qd12"], r["qdd12"], r["k"]
        self.ff[:, j:hi] = feedforward(self.ref, self.inverse, s)

    def touchdown(self, j: int, t_td: float, phi: float, dphi: float) -> None:
        """The stride that ends at t_td is over: the next one's state, inputs and reference from step j."""
        phase, periods = control.wrap_phase(t_td - self.start_s - self.ref.period, self.ref.period)
        self.start_s += (1 + periods) * self.ref.period
        x = np.array([phase, phi, dphi])
        u = self.ctl(x)
        self.xs.append(x)
        self.us.append(u)
        self.ref = control.reference(self.p, self.stance, u)
        self.fill(j)


def run(engine: str, p: Params, stance: Stance, ctl: control.Controller, case: Disturbance, n: int, t_kick: float,
        apex_z: float) -> dict[str, Any]:
    """n controlled strides of ``engine`` (mujoco, drake) under ``case``; per-stride rows, the fall (or
    None), the series (t, toe, com, Fn, Ff, tau, speed, k, ground_z: the ground's height the leg has met
    [m]), the leg's points every RECORD_EVERY steps (``legs``: t, leg (N, P, 2), ground_z) and the wall time."""
    start = time.perf_counter()
    leg = LEGS[engine](p)
    dt = leg.dt
    ref0 = control.reference(p, stance, ctl(ctl.x_star))
    # room for n strides of the longest a stride may take before it counts as a fall
    longest = NO_TOUCHDOWN_PERIODS * (ref0.period + control.SWING_RANGE_S)
    t = np.arange(int(np.ceil((n + 1) * longest / dt)) + 1) * dt
    inverse = leg.inverse(mj_replay.resample(stance, t[t <= ref0.te + 1e-12]))
    sched = Schedule(p, stance, ctl, t, inverse)
    q0, qd0, qdd0 = initial_state(ref0, float(ctl.x_star[1]), float(ctl.x_star[2]))
    leg.start(q0, qd0, qdd0, float(inverse["Fn"][0]))
    keep = {"t": [], "toe": [], "com": [], "Fn": [], "Ff": [], "tau": [], "speed": [], "k": [], "ground_z": [], "kicks": []}
    legs: dict[str, list] = {"t": [], "leg": [], "ground_z": []}
    tds, fall, pending, flew_since, ground = [0.0], None, None, None, 0.0
    kicked, i_stride = False, 1
    _on_stride(leg, p, case, 1)
    try:
        for j in leg.steps(sched, sched.ff, t):
            s = leg.read()
            tj = float(t[j])
            for key, val in (("t", tj), ("toe", s["toe"]), ("com", s["com"]), ("Fn", s["Fn"]), ("Ff", s["Ff"]), ("tau", s["tau"]),
                             ("speed", s["speed"]), ("k", sched.k[j]), ("ground_z", ground), ("kicks", float(kicked))):
                keep[key].append(val)
            if j % RECORD_EVERY == 0:
                legs["t"].append(tj)
                legs["leg"].append(leg.points())
                legs["ground_z"].append(ground)
            z = float(s["toe"][1])
            if z > MIN_CLEARANCE:
                flew_since = tj if flew_since is None else flew_since
            elif flew_since is not None:
                if tj - tds[-1] >= MIN_STRIDE_FRACTION * sched.ref.period and pending is None:
                    pending = tj
                flew_since = None
            if pending is not None and tj >= pending + LANDED_S - 1e-12:
                tds.append(pending)
                sched.touchdown(j + 1, pending, float(s["q"][2] - s["q"][0]), float(s["qd"][2] - s["qd"][0]))
                pending, i_stride = None, i_stride + 1
                if i_stride > n:
                    break
                _on_stride(leg, p, case, i_stride)
            if case.kicks(i_stride) and not kicked and tj >= sched.start_s + t_kick and z > MIN_CLEARANCE:
                dz, dvx = case.shift(z, leg.total_mass())
                leg.shift(dz, dvx)
                ground += case.value if case.kind == "step" else 0.0
                kicked = True
            if tj - tds[-1] > NO_TOUCHDOWN_PERIODS * sched.ref.period:
                fall = {"stride": i_stride, "t_s": tj, "why": f"no touch-down within {NO_TOUCHDOWN_PERIODS:g} periods"}
                break
            if float(s["com"][1]) < COLLAPSE_FRACTION * apex_z:
                fall = {"stride": i_stride, "t_s": tj, "why": f"the COM fell below {COLLAPSE_FRACTION:g} x the gait's apex height"}
                break
        else:
            fall = {"stride": i_stride, "t_s": float(t[-1]), "why": "the run's time ran out before the last touch-down"}
    except (SimulationError, RuntimeError) as exc:  # RuntimeError: Drake's discrete solver failed
        fall = {"stride": i_stride, "t_s": float(keep["t"][-1]) if keep["t"] else 0.0,
                "why": f"{engine} stopped: {str(exc).splitlines()[0]}"}
    except LeglabError as exc:  # a step up the toe meets; a reference the inputs cannot make
        fall = {"stride": i_stride, "t_s": float(keep["t"][-1]) if keep["t"] else 0.0, "why": str(exc)}
    series = {k: np.asarray(v, float) for k, v in keep.items()}
    rows = stride_rows(p, series, tds, sched.xs, sched.us)
    return {"strides": rows, "fall": fall, "series": series, "legs": {k: np.asarray(v, float) for k, v in legs.items()},
            "elapsed_s": time.perf_counter() - start}


def _on_stride(leg, p: Params, case: Disturbance, i: int) -> None:
    """Stride i's parameter changes in the engine: the friction patch on and off, the mass from it on."""
    pi = case.params_at(p, i)
    if case.kind == "friction":
        leg.set_friction(pi)
    elif case.kind == "mass" and i == case.stride:
        leg.set_mass(float(pi.leg.m))


def stride_rows(p: Params, series: dict[str, np.ndarray], tds: list[float], xs: list[np.ndarray],
                us: list[np.ndarray]) -> list[dict[str, Any]]:
    """Per completed stride (touch-down to touch-down): its touch-down state, inputs, the longest
    flight's apex height (highest COM sample) and speed (the COM's mean over it; of a kicked flight,
    the part after the kick, as leglab's), the limits' margins."""
    t, toe, com = series["t"], series["toe"], series["com"]
    rows = []
    for i in range(len(tds) - 1):
        sel = np.flatnonzero((t >= tds[i]) & (t < tds[i + 1]))
        air = toe[sel, 1] > MIN_CLEARANCE
        flights = spells(air)
        a, b = max(flights, key=lambda ab: ab[1] - ab[0]) if flights else (0, 1)
        a, b = sel[a], sel[b - 1]
        a = max(a, b - int(np.sum(series["kicks"][a:b + 1] == series["kicks"][b])) + 1)  # after a kick: its part only (as leglab)
        top = a + int(np.argmax(com[a:b + 1, 1])) if flights else a
        rows.append(control.row(
            i + 1, xs[i], us[i], float(com[top, 1]) if flights else float("nan"),
            float((com[b, 0] - com[a, 0]) / (t[b] - t[a])) if flights and b > a else float("nan"), tds[i + 1] - tds[i],
            limits.margins(p, series["k"][sel], series["tau"][sel].T, series["speed"][sel].T),
            t_td_s=float(tds[i]), apex_x_m=float(com[top, 0]) if flights else float("nan"),
            kicked=bool(np.any(np.diff(series["kicks"][sel]) > 0))))
    return rows

