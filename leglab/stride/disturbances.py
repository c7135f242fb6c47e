"""The named disturbances a controlled gait is put through, one definition for every route.

Each acts at one stride, D (1-based), and from there as its kind says:

- ``step``: the ground changes height by ``value`` [m] under the flying leg (negative: a step down)
  at the kick time of stride D's flight and stays there. On flat ground only the height relative to the
  ground matters, so a step down by h is the flying leg translated up by h (and a step up by h,
  down by h; a toe lower than h above the old ground then meets the riser: a fall).
- ``push``: a horizontal impulse of ``value`` [N s] on the whole leg in stride D's flight, at the
  kick time: a translation velocity value / m_tot of every body (an impulse at the COM).
- ``friction``: the ground's mu_s = mu_k = ``value`` for stride D's stance only (a patch).
- ``mass``: the body's (rack's) mass leg.m times ``value`` from stride D on.
- ``servos``: nothing is changed: the engines run their own servos (p.sim.kp, kv) where leglab's
  map has ideal ones, so the undisturbed engine run is the disturbance.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from leglab.errors import ConfigError, NoFlightError
from leglab.model.params import Params

KINDS = ("step", "push", "friction", "mass", "servos")
DEFAULT_STRIDE = 5  # the disturbed stride: four undisturbed strides first show each route's own gait


@dataclass(frozen=True)
class Disturbance:
    """One named case: its kind, value (unit by kind: m, N s, mu, factor) and the stride it acts at."""

    name: str
    kind: str
    value: float
    stride: int = DEFAULT_STRIDE
    what: str = ""

    def params_at(self, p: Params, i: int) -> Params:
        """The parameter set stride i (1-based) runs with: the friction patch at D, the mass from D on."""
        if self.kind == "friction" and i == self.stride:
            return p.replace(plan={"mu_s": self.value, "mu_k": self.value})
        if self.kind == "mass" and i >= self.stride:
            return p.replace(leg={"m": p.leg.m * self.value})
        return p

    def kicks(self, i: int) -> bool:
        """Whether stride i's flight gets this disturbance's kick."""
        return self.kind in ("step", "push") and i == self.stride

    def shift(self, toe_z: float, total_mass: float) -> tuple[float, float]:
        """(dz [m], dx' [m/s]) the kick adds to the flying leg's toe height and forward speed, at a toe
        height toe_z [m] above the old ground; NoFlightError when the toe is below a step's top."""
        if self.kind == "step":
            if toe_z - self.value <= 0.0:
                raise NoFlightError(f"{self.name}: the toe is {1e3 * toe_z:.3g} mm above the ground at the step, below "
                                    f"its {1e3 * self.value:.3g} mm top: it meets the riser")
            return -self.value, 0.0
        if self.kind == "push":
            return 0.0, self.value / total_mass
        return 0.0, 0.0

    def to_dict(self) -> dict:
        return asdict(self)


CASES: dict[str, Disturbance] = {d.name: d for d in (
    Disturbance("step_down_1cm", "step", -0.01, what="the ground 1 cm lower from stride D's flight on"),
    Disturbance("step_down_2cm", "step", -0.02, what="the ground 2 cm lower from stride D's flight on"),
    Disturbance("step_up_1cm", "step", 0.01, what="the ground 1 cm higher from stride D's flight on"),
    Disturbance("step_up_2cm", "step", 0.02, what="the ground 2 cm higher from stride D's flight on"),
    Disturbance("friction_patch", "friction", 0.45, what="mu_s = mu_k = 0.45 (from the gait's 0.6) for stride D's stance"),
    Disturbance("mass_plus_10pct", "mass", 1.1, what="the body's mass leg.m x 1.1 from stride D on"),
    Disturbance("push_0p5Ns", "push", 0.5, what="a forward push of 0.5 N s at the COM in stride D's flight"),
    Disturbance("engine_servos", "servos", 0.0, what="none: the engines' own servos (sim.kp, sim.kv) against the map's ideal ones"),
)}


def check_names(names: list[str]) -> list[Disturbance]:
    """The cases named (all of CASES when none is), in CASES' order; ConfigError naming an unknown one."""
    for n in names:
        if n not in CASES:
            raise ConfigError(f"--disturbance = {n!r}: unknown case; allowed: {', '.join(CASES)}")
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise ConfigError(f"--disturbance = {dup!r} given twice; allowed: each case once")
    return [d for name, d in CASES.items() if not names or name in names]


def kick_state(d: Disturbance, y: np.ndarray, total_mass: float) -> np.ndarray:
    """leglab's flight state y (10,: toe x, z, q, toe x', z', q') after the kick."""
    dz, dvx = d.shift(float(y[1]), total_mass)
    y = np.array(y, float)
    y[1] += dz
    y[5] += dvx
    return y
