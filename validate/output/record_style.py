"""How a validation run is shown, in the figures and in the rerun recording: colours, display units, names
and the leg's drawing, in lookup tables.

One place so that a new series is one table entry: a new route (e.g. a second engine) is a row of
:data:`ROUTE_RGB` (recording) and :data:`REPLAY_STYLE` (figures), a new engine on frictional ground a row
of :data:`CONTACT_ROUTE_RGB`, a new signal a row of :data:`DISPLAY` (unit shown, factor from SI). Colours
are RGB 0-255 (the matplotlib "tab" palette where it fits), so both writers use the same numbers; where a
colour depends on the background, the table says which (figures: white, the viewer: dark).
"""

from __future__ import annotations

import math
import zlib
from typing import Mapping, Sequence

import numpy as np

from validate.judge.cases import UNITS, Case

RGB = tuple[int, int, int]

# Unknown routes and replays get one of these, stably (crc32 of their name).
SPARE_RGB: tuple[RGB, ...] = ((148, 103, 189), (140, 86, 75), (188, 189, 34), (127, 127, 127))

# --- the recording (the viewer's dark background) --------------------------------------------------
# (formulation, route) -> colour. Route "plan" is the planned trajectory; the other routes are
# "<replay> <ground>". Consistent: cool colours, printed: warm.
ROUTE_RGB: dict[tuple[str, str], RGB] = {
    ("consistent", "plan"): (235, 235, 235),
    ("consistent", "inverse pinned"): (44, 160, 44),
    ("consistent", "forward pinned"): (31, 119, 180),
    ("consistent", "forward contact"): (23, 190, 207),
    ("printed", "plan"): (255, 221, 113),
    ("printed", "inverse pinned"): (227, 119, 194),
    ("printed", "forward pinned"): (214, 39, 40),
    ("printed", "forward contact"): (255, 127, 14),
}

# --- the figures (white background) -----------------------------------------------------------------
# Replays in the order they are drawn and listed, with their colour and a readable name.
REPLAY_STYLE: dict[tuple[str, str], dict[str, object]] = {
    ("forward", "pinned"): {"rgb": (31, 119, 180), "label": "MuJoCo forward, toe pinned"},
    ("forward", "contact"): {"rgb": (255, 127, 14), "label": "MuJoCo forward, frictional contact"},
    ("inverse", "pinned"): {"rgb": (44, 160, 44), "label": "MuJoCo inverse, toe pinned"},
}
PLAN_RGB: RGB = (0, 0, 0)  # the plan's curves and leg on white

# --- the leg (both) ----------------------------------------------------------------------------------
MUJOCO_LEG_RGB: RGB = (31, 119, 180)
PLAN_LEG_RGB: RGB = (235, 235, 235)  # the planned leg on the viewer's dark background (figures: PLAN_RGB)
FOURBAR_RGB: RGB = (148, 103, 189)
SPRING_RGB: RGB = (44, 160, 44)
GRF_RGB: RGB = (214, 39, 40)
GROUND_RGB: RGB = (128, 128, 128)
GRF_M_PER_N = 0.002  # fixed arrow scale [m/N]: 1 cm = 5 N, in leg.png and the recording
# Chains of named points drawn as polylines, in drawing order. A missing name breaks the chain
# there (the pieces on either side are still drawn). "fourbar" is motor 2's parallelogram:
# rack pivot (hip), crank tip, coupler end on the shank, and back along the shank to the knee.
LEG_CHAINS: dict[str, tuple[str, ...]] = {
    "segments": ("toe", "ankle", "knee", "hip"),
    "fourbar": ("hip", "crank", "coupler", "knee"),
    "spring": ("T", "H"),
}

# --- frictional ground: the analytic reference and the engines (contact.png, the recording's contact tab)
CONTACT_ROUTE_RGB: dict[str, RGB] = {"reference": (0, 0, 0), "mujoco": (255, 127, 14), "drake": (148, 103, 189)}
CONTACT_ROUTE_LABEL: dict[str, str] = {"reference": "analytic reference", "mujoco": "MuJoCo", "drake": "Drake"}
CONTACT_SPARE_RGB: RGB = (127, 127, 127)
# the same routes on the viewer's dark background, where they differ from the figures' (black would not show)
CONTACT_ROUTE_DARK_RGB: dict[str, RGB] = {"reference": (188, 189, 34)}
# quantity -> (factor from SI, unit) in contact.png (the toe in millimetres); the recording shows SI
CONTACT_FIGURE_DISPLAY: dict[str, tuple[float, str]] = {"toe_x": (1e3, "mm"), "toe_v": (1e3, "mm/s")}

# --- the stride (stride_states.png, stride_grf.png, stride.rrd): one colour per route, on white and dark
STRIDE_ROUTE_RGB: dict[str, RGB] = {"analytic": (31, 119, 180), "analytic_servo": (23, 190, 207),
                                    "mujoco": (255, 127, 14), "drake": (148, 103, 189)}
STRIDE_ROUTE_LABEL: dict[str, str] = {"analytic": "leglab (ideal servos)", "analytic_servo": "leglab (engines' servo law)",
                                      "mujoco": "MuJoCo", "drake": "Drake"}
TOE_RGB: RGB = (214, 39, 40)  # the toe marker (as models/leg.xml's toe)
COM_RGB: RGB = (255, 221, 113)  # the COM's path and each stride's apex
# The GRF plots and arrows stop at this many body weights: the engines' impacts are spikes of a few
# steps (10x the stance force), which would flatten the stance (~2.8 body weights at its peak).
GRF_SHOWN_BW = 3.5

# Signal -> (unit shown, factor from SI). Angles in degrees everywhere a user reads them.
_DEG = ("deg", math.degrees(1.0))
DISPLAY: dict[str, tuple[str, float]] = {
    "phi": _DEG, "track_phi1": _DEG, "track_phi2": _DEG, "crank_error": _DEG, "rack_tilt": _DEG,
    "loop_closure": ("m", 1.0), "toe_dx": ("m", 1.0), "toe_dz": ("m", 1.0), "toe_drift": ("m", 1.0),
    "spring_length": ("m", 1.0), "tau1_ff": ("N m", 1.0), "tau2_ff": ("N m", 1.0), "contact": ("1 = touching", 1.0),
}
LOG_ERROR_FLOOR = -4.0  # log10(|error| / allowed) is drawn no lower than this


def _spare(key: Sequence[str]) -> RGB:
    return SPARE_RGB[zlib.crc32("/".join(key).encode()) % len(SPARE_RGB)]


def route(c: Case) -> str:
    """The case's route name, e.g. ``forward pinned``."""
    return f"{c.replay} {c.ground}"


def rgb(formulation: str, route_name: str) -> RGB:
    """Recording colour of a (formulation, route); a named stance (e.g. ``feasible``, planned with the
    consistent formulation) takes the consistent colours, so its routes stay distinct; unknown
    routes get a stable spare colour."""
    key = (formulation, route_name)
    if key not in ROUTE_RGB and ("consistent", route_name) in ROUTE_RGB and formulation not in {f for f, _ in ROUTE_RGB}:
        key = ("consistent", route_name)
    return ROUTE_RGB[key] if key in ROUTE_RGB else _spare(key)


def replay_style(case: Case) -> dict[str, object]:
    """Figure colour (RGB 0-255) and label of a case's replay; unknown replays get spare colours."""
    key = (case.replay, case.ground)
    if key in REPLAY_STYLE:
        return REPLAY_STYLE[key]
    return {"rgb": _spare(key), "label": f"MuJoCo {case.replay}, {case.ground}"}


def replay_rank(case: Case) -> int:
    """Sort key: forward pinned, forward contact, inverse pinned, then anything else."""
    keys = list(REPLAY_STYLE)
    key = (case.replay, case.ground)
    return keys.index(key) if key in keys else len(keys)


def contact_route_rgb(route_name: str, dark: bool = False) -> RGB:
    """Colour of a frictional-ground route (the reference or an engine) on white (figures) or, ``dark``,
    on the viewer's background; unknown routes grey."""
    if dark and route_name in CONTACT_ROUTE_DARK_RGB:
        return CONTACT_ROUTE_DARK_RGB[route_name]
    return CONTACT_ROUTE_RGB.get(route_name, CONTACT_SPARE_RGB)


def stride_route_rgb(route_name: str) -> RGB:
    """Colour of a stride route (leglab, its servo variant, an engine); unknown routes a stable spare."""
    return STRIDE_ROUTE_RGB[route_name] if route_name in STRIDE_ROUTE_RGB else _spare((route_name,))


def stride_route_label(route_name: str) -> str:
    return STRIDE_ROUTE_LABEL.get(route_name, route_name)


def contact_route_label(route_name: str) -> str:
    return CONTACT_ROUTE_LABEL.get(route_name, route_name)


def display(signal: str) -> tuple[str, float]:
    """(unit, factor from SI) of a signal as shown; unknown signals in SI."""
    return DISPLAY.get(signal, (UNITS.get(signal, "-"), 1.0))


def shown(signal: str, values) -> np.ndarray:
    """``values`` [SI] in the unit :func:`display` shows (phi in degrees)."""
    return display(signal)[1] * np.asarray(values, float)


def leg_polylines(points: Mapping[str, np.ndarray], chain: Sequence[str]) -> list[list[str]]:
    """Split ``chain`` into runs of consecutive names present in ``points`` (runs of >= 2 names)."""
    runs, run = [], []
    for name in chain:
        if name in points:
            run.append(name)
        else:
            if len(run) >= 2:
                runs.append(run)
            run = []
    if len(run) >= 2:
        runs.append(run)
    return runs


def grf_scale_text() -> str:
    return f"1 cm = {0.01 / GRF_M_PER_N:g} N"
