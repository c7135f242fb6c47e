"""The controlled gait in an engine: the controller of :mod:`leglab.stride.control` fed the engine's
own touch-down state, one decision a stride.

The reference the servos follow is re-planned at every touch-down the engine makes: stride i
runs the reference of its inputs u_i (:func:`leglab.stride.control.reference`) on the clock
t - T_i, T_i its planned start: T_1 = 0, and T_{i+1} the planned touch-down nearest the engine's,
T_i plus the whole number of periods (usually one, possibly none) that puts it nearest
(:func:`leglab.stride.control.wrap_phase`), exactly as leglab's map does. A touch-down is the toe's first step at
or below MIN_CLEARANCE after at least MIN_STRIDE_FRACTION (:mod:`leglab.stride.control`) of a period in which it flew; its state
x = (t_td - T_{i+1}, phi, phi', phi1, phi2, phi1', phi2') (:data:`leglab.stride.control.READING`) is read control.read_delay_s later (an engine's impact lasts a few steps;
leglab's map reads its own as late, :func:`leglab.stride.control.measure`) and the new inputs act from that step. The disturbances act as
:mod:`leglab.stride.disturbances` defines them, at the same times as in leglab.
"""

from __future__ import annotations

import time
from bisect import bisect_left
from typing import Any

import numpy as np

from leglab.contact import limits
from leglab.errors import ConfigError, LeglabError, SimulationError
from leglab.model.params import Params
from leglab.stance.planner import Stance
from leglab.stride import control
from leglab.stride.disturbances import Disturbance
from leglab.stride.stride import MIN_CLEARANCE, PreImpact
from validate.control.legs import LEGS
from validate.mujoco import replay as mj_replay
from validate.stride.engines import feedforward, initial_state
from validate.stride.periods import spells

NO_TOUCHDOWN_PERIODS = 2.0  # no touch-down this long (x the period) after the last: a fall
COLLAPSE_FRACTION = 0.5  # the COM below this fraction of the gait's apex height: a fall
LANDING_OFF_S = 1e-6  # [s] a landing start's touch-down this close to t = 0 counts as the run's start (under a step)
RECORD_EVERY = 20  # the leg's points are kept every 20th step (2 ms at 1e-4 s), for the recording


class Schedule:
    """The servos' reference rows (q, qd, qdd: phi1, phi2; k; ff), re-planned at each touch-down."""

    def __init__(self, p: Params, stance: Stance, ctl: control.Controller, t: np.ndarray, inverse: dict[str, np.ndarray]):
        self.p, self.stance, self.ctl, self.t, self.inverse = p, stance, ctl, t, inverse
        n = len(t)
        self.q, self.qd, self.qdd, self.k, self.ff = (np.zeros((2, n)), np.zeros((2, n)), np.zeros((2, n)), np.zeros(n),
                                                      np.zeros((2, n)))
        self.start_s = 0.0
        self.xi = np.zeros(2)  # the controller's integral of the apex errors (:meth:`Controller.accumulate`)
        self.xs = [ctl.y_star.copy()]
        self.us = [ctl(ctl.y_star, self.xi)]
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

    def touchdown(self, j: int, t_td: float, q: np.ndarray, qd: np.ndarray, apex: tuple[float, float]) -> None:
        """The stride that ends at t_td is over (its flight's apex height [m] and speed [m/s]): the next one's
        reading (control.READING, from the joints' q, qd: phi1, phi2, phi3), inputs and reference from step j."""
        phase, periods = control.wrap_phase(t_td - self.start_s - self.ref.period, self.ref.period)
        self.start_s += (1 + periods) * self.ref.period
        x = control.reading(phase, q, qd)
        self.xi = self.ctl.accumulate(self.xi, apex, self.us[-1])
        u = self.ctl(x, self.xi)
        self.xs.append(x)
        self.us.append(u)
        self.ref = control.reference(self.p, self.stance, u)
        self.fill(j)


class Events:
    """What a run's steps amount to, step by step: its touch-downs (each confirmed ``read_delay`` [s] after the
    toe came down, when its state is read), the disturbance's kick and a fall."""

    def __init__(self, case: Disturbance, t_kick: float, apex_z: float, read_delay: float):
        self.case, self.t_kick, self.apex_z, self.read_delay = case, t_kick, apex_z, read_delay
        self.tds = [0.0]  # touch-down times [s], the run's start first
        self.stride = 1  # the stride under way (1-based)
        self.kicked = False
        self.ground = 0.0  # the ground's height the leg has met [m]
        self._pending: float | None = None  # a touch-down waiting for its landing window
        self._flew_since: float | None = None

    def landed(self, t: float, toe_z: float, period: float) -> float | None:
        """The touch-down time [s] whose landing window ends at t, or None. A touch-down is the toe's first
        step at or below MIN_CLEARANCE after a flight, at least control.MIN_STRIDE_FRACTION x period after the last."""
        if toe_z > MIN_CLEARANCE:
            self._flew_since = t if self._flew_since is None else self._flew_since
        elif self._flew_since is not None:
            if t - self.tds[-1] >= control.MIN_STRIDE_FRACTION * period and self._pending is None:
                self._pending = t
            self._flew_since = None
        if self._pending is None or t < self._pending + self.read_delay - 1e-12:
            return None
        t_td, self._pending = self._pending, None
        self.tds.append(t_td)
        return t_td

    def next_stride(self) -> None:
        """The stride that ended at the last touch-down is done (its successor's reference is planned)."""
        self.stride += 1

    def kick_due(self, t: float, toe_z: float, start_s: float) -> bool:
        """Whether the disturbance's kick acts now: its stride, its time on the stride's clock, the toe in flight."""
        return self.case.kicks(self.stride) and not self.kicked and t >= start_s + self.t_kick and toe_z > MIN_CLEARANCE

    def kick_done(self) -> None:
        self.kicked = True
        self.ground += self.case.value if self.case.kind == "step" else 0.0

    def fall(self, t: float, com_z: float, period: float) -> dict[str, Any] | None:
        """The fall at t, or None: no touch-down within NO_TOUCHDOWN_PERIODS, or the COM below
        COLLAPSE_FRACTION x the gait's apex height."""
        if t - self.tds[-1] > NO_TOUCHDOWN_PERIODS * period:
            return {"stride": self.stride, "t_s": t, "why": f"no touch-down within {NO_TOUCHDOWN_PERIODS:g} periods"}
        if com_z < COLLAPSE_FRACTION * self.apex_z:
            return {"stride": self.stride, "t_s": t,
                    "why": f"the COM fell below {COLLAPSE_FRACTION:g} x the gait's apex height"}
        return None


def run(engine: str, p: Params, stance: Stance, ctl: control.Controller, case: Disturbance, n: int, t_kick: float,
        apex_z: float, pre: PreImpact | None = None) -> dict[str, Any]:
    """n controlled strides of ``engine`` (mujoco, drake) under ``case``, from the gait's touch-down at rest or
    (``pre``) from a landing's state before its impact at t = 0; per-stride rows, the fall (or None), the series
    (t, toe, com, Fn, Ff, tau, speed, k, ground_z: the ground's height the leg has met [m]), the leg's points every
    RECORD_EVERY steps (``legs``: t, leg (N, P, 2), ground_z) and the wall time."""
    start = time.perf_counter()
    leg = LEGS[engine](p)
    dt = leg.dt
    ref0 = control.reference(p, stance, ctl(ctl.y_star, np.zeros(2)))  # the first stride's
    # room for n strides of the longest a stride may take before it counts as a fall
    longest = NO_TOUCHDOWN_PERIODS * (ref0.period + ctl.hi[1] - ctl.u_star[1])
    t = np.arange(int(np.ceil((n + 1) * longest / dt)) + 1) * dt
    inverse = leg.inverse(mj_replay.resample(stance, t[t <= ref0.te + 1e-12]))
    sched = Schedule(p, stance, ctl, t, inverse)
    if pre is None:
        q0, qd0, qdd0 = initial_state(ref0, float(ctl.x_star[1]), float(ctl.x_star[2]))
        leg.start(q0, qd0, qdd0, float(inverse["Fn"][0]))
    elif abs(pre.t0) > LANDING_OFF_S:
        raise ConfigError(f"the landing's touch-down is {pre.t0:.3g} s from the run's start; allowed: within "
                          f"{LANDING_OFF_S:g} s (an orbit's landing, at its period's end)")
    else:  # an orbit's landing: the toe's first touch, moving (its pre.t0 is within LANDING_OFF_S of 0)
        leg.start(pre.q, pre.v[2:], pre.a[2:], 0.0, pre.v[:2], pre.a[:2])
    keep = {"t": [], "toe": [], "com": [], "Fn": [], "Ff": [], "tau": [], "speed": [], "k": [], "ground_z": [], "kicks": []}
    legs: dict[str, list] = {"t": [], "leg": [], "ground_z": []}
    ev, fall = Events(case, t_kick, apex_z, p.control.read_delay_s), None
    _on_stride(leg, p, case, 1)
    try:
        for j in leg.steps(sched, sched.ff, t):
            s = leg.read()
            tj = float(t[j])
            for key, val in (("t", tj), ("toe", s["toe"]), ("com", s["com"]), ("Fn", s["Fn"]), ("Ff", s["Ff"]), ("tau", s["tau"]),
                             ("speed", s["speed"]), ("k", sched.k[j]), ("ground_z", ev.ground), ("kicks", float(ev.kicked))):
                keep[key].append(val)
            if j % RECORD_EVERY == 0:
                legs["t"].append(tj)
                legs["leg"].append(leg.points())
                legs["ground_z"].append(ev.ground)
            z = float(s["toe"][1])
            t_td = ev.landed(tj, z, sched.ref.period)
            if t_td is not None:
                # the stride that ended: its samples from its touch-down (the read delay's steps after it
                # stay in it, as in stride_rows)
                i0, i1 = bisect_left(keep["t"], ev.tds[-2] - 1e-12), bisect_left(keep["t"], t_td - 1e-12)
                apex = flight_apex(np.asarray(keep["t"][i0:i1]), np.asarray(keep["toe"][i0:i1])[:, 1],
                                   np.asarray(keep["com"][i0:i1]), np.asarray(keep["kicks"][i0:i1]))
                sched.touchdown(j + 1, t_td, np.asarray(s["q"], float), np.asarray(s["qd"], float), apex[:2])
                ev.next_stride()
                if ev.stride > n:
                    break
                _on_stride(leg, p, case, ev.stride)
            if ev.kick_due(tj, z, sched.start_s):
                leg.shift(*case.shift(z, leg.total_mass()))
                ev.kick_done()
            fall = ev.fall(tj, float(s["com"][1]), sched.ref.period)
            if fall is not None:
                break
        else:
            fall = {"stride": ev.stride, "t_s": float(t[-1]), "why": "the run's time ran out before the last touch-down"}
    except (SimulationError, RuntimeError) as exc:  # RuntimeError: Drake's discrete solver failed
        fall = {"stride": ev.stride, "t_s": float(keep["t"][-1]) if keep["t"] else 0.0,
                "why": f"{engine} stopped: {str(exc).splitlines()[0]}"}
    except LeglabError as exc:  # a step up the toe meets; a reference the inputs cannot make
        fall = {"stride": ev.stride, "t_s": float(keep["t"][-1]) if keep["t"] else 0.0, "why": str(exc)}
    series = {k: np.asarray(v, float) for k, v in keep.items()}
    rows = stride_rows(p, series, ev.tds, sched.xs, sched.us)
    return {"strides": rows, "fall": fall, "series": series, "legs": {k: np.asarray(v, float) for k, v in legs.items()},
            "elapsed_s": time.perf_counter() - start}


def _on_stride(leg, p: Params, case: Disturbance, i: int) -> None:
    """Stride i's parameter changes in the engine: the friction patch on and off, the mass from it on."""
    pi = case.params_at(p, i)
    if case.kind == "friction":
        leg.set_friction(pi)
    elif case.kind == "mass" and i == case.stride:
        leg.set_mass(float(pi.leg.m))


def flight_apex(t: np.ndarray, toe_z: np.ndarray, com: np.ndarray, kicks: np.ndarray) -> tuple[float, float, float]:
    """A stride's (apex height [m], speed [m/s], apex x [m]) from its samples: the longest flight's highest COM
    sample and the COM's mean speed over it (of a kicked flight, the part after the kick, as leglab's); NaN when
    it has no flight."""
    flights = spells(toe_z > MIN_CLEARANCE)
    if not flights:
        return float("nan"), float("nan"), float("nan")
    a, b = max(flights, key=lambda ab: ab[1] - ab[0])
    b -= 1
    a = max(a, b - int(np.sum(kicks[a:b + 1] == kicks[b])) + 1)  # after a kick: its part only (as leglab)
    top = a + int(np.argmax(com[a:b + 1, 1]))
    speed = float((com[b, 0] - com[a, 0]) / (t[b] - t[a])) if b > a else float("nan")
    return float(com[top, 1]), speed, float(com[top, 0])


def stride_rows(p: Params, series: dict[str, np.ndarray], tds: list[float], xs: list[np.ndarray],
                us: list[np.ndarray]) -> list[dict[str, Any]]:
    """Per completed stride (touch-down to touch-down): its touch-down state, inputs, the flight's apex
    (:func:`flight_apex`), the limits' margins."""
    t = series["t"]
    rows = []
    for i in range(len(tds) - 1):
        sel = np.flatnonzero((t >= tds[i]) & (t < tds[i + 1]))
        apex_z, apex_dx, apex_x = flight_apex(t[sel], series["toe"][sel, 1], series["com"][sel], series["kicks"][sel])
        rows.append(control.row(
            i + 1, xs[i], us[i], apex_z, apex_dx, tds[i + 1] - tds[i],
            limits.margins(p, series["k"][sel], series["tau"][sel].T, series["speed"][sel].T),
            t_td_s=float(tds[i]), apex_x_m=apex_x, kicked=bool(np.any(np.diff(series["kicks"][sel]) > 0))))
    return rows
