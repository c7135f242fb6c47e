"""How the rerun recording shows things: colours, display units and names, in lookup tables.

One place so that a new series is one table entry: a new route (e.g. a second engine) is a row of
:data:`ROUTE_RGB`, a new signal a row of :data:`DISPLAY` (unit shown, factor from SI).
"""

from __future__ import annotations

import math
import zlib

from validate.judge.cases import UNITS, Case

# (formulation, route) -> RGB 0-255 on the viewer's dark background. Route "plan" is the planned
# trajectory; the other routes are "<replay> <ground>". Consistent: cool colours, printed: warm.
ROUTE_RGB: dict[tuple[str, str], tuple[int, int, int]] = {
    ("consistent", "plan"): (235, 235, 235),
    ("consistent", "inverse pinned"): (44, 160, 44),
    ("consistent", "forward pinned"): (31, 119, 180),
    ("consistent", "forward contact"): (23, 190, 207),
    ("printed", "plan"): (255, 221, 113),
    ("printed", "inverse pinned"): (227, 119, 194),
    ("printed", "forward pinned"): (214, 39, 40),
    ("printed", "forward contact"): (255, 127, 14),
}
_SPARE_RGB = ((148, 103, 189), (140, 86, 75), (188, 189, 34), (127, 127, 127))

# Signal -> (unit shown, factor from SI). Angles in degrees everywhere a user reads them.
_DEG = ("deg", math.degrees(1.0))
DISPLAY: dict[str, tuple[str, float]] = {
    "phi": _DEG, "track_phi1": _DEG, "track_phi2": _DEG, "crank_error": _DEG, "rack_tilt": _DEG,
    "loop_closure": ("m", 1.0), "toe_dx": ("m", 1.0), "toe_dz": ("m", 1.0), "toe_drift": ("m", 1.0),
    "spring_length": ("m", 1.0), "tau1_ff": ("N m", 1.0), "tau2_ff": ("N m", 1.0), "contact": ("1 = touching", 1.0),
}

# The leg view (3D, x right, z up, looked at along +y).
MUJOCO_LEG_RGB = (31, 119, 180)
PLAN_LEG_RGB = (235, 235, 235)
FOURBAR_RGB = (148, 103, 189)
SPRING_RGB = (44, 160, 44)
GRF_RGB = (214, 39, 40)
GROUND_RGB = (128, 128, 128)
GRF_M_PER_N = 0.002  # fixed arrow scale [m/N]: 1 cm = 5 N, as in leg.png
LOG_ERROR_FLOOR = -4.0  # log10(|error| / allowed) is drawn no lower than this


def route(c: Case) -> str:
    """The case's route name, e.g. ``forward pinned``."""
    return f"{c.replay} {c.ground}"


def rgb(formulation: str, route_name: str) -> tuple[int, int, int]:
    """Colour of a (formulation, route); unknown pairs get a stable spare colour."""
    key = (formulation, route_name)
    if key in ROUTE_RGB:
        return ROUTE_RGB[key]
    return _SPARE_RGB[zlib.crc32("/".join(key).encode()) % len(_SPARE_RGB)]


def display(signal: str) -> tuple[str, float]:
    """(unit, factor from SI) of a signal as shown; unknown signals in SI."""
    return DISPLAY.get(signal, (UNITS.get(signal, "-"), 1.0))


def grf_scale_text() -> str:
    return f"1 cm = {0.01 / GRF_M_PER_N:g} N"
