"""The one place for agreement tolerances (plan vs MuJoCo), with the reason for each number.

A signal passes when ``max_abs_err <= tol_abs + tol_rel * scale`` (numpy.isclose style), where
``scale`` normalizes it: body weight for forces, the planned peak |value| for torques and the
deflection, the leg length l1 + l2 + l3 for x and z (see :func:`validate.judge.compare.scale_for`).
The agreement targets: forward replay, toe pinned: phi within 0.1 deg, Ff and Fn within 1% of body
weight, tau within 2% of their peak; frictional contact: GRF within 3% of body weight.
"""

from __future__ import annotations

import math

# (replay, ground) -> signal -> (tol_abs [SI], tol_rel [-])
TOLERANCES: dict[tuple[str, str], dict[str, tuple[float, float]]] = {
    # Inverse dynamics of the same motion: only the four-bar links' small masses and armature
    # separate MuJoCo from the analytic model (measured in models/README.md).
    ("inverse", "pinned"): {
        # tau_abs: the links' armature (1e-4 kg m^2 per four-bar joint) times phi2'' (73 rad/s^2 at
        # touch-down with Eq. 11) is ~0.01-0.02 N m whatever the torque's peak (measured 0.011 N m on the
        # default plan, 0.0125 N m on the feasible stance, whose tau1 peaks at 1.24 N m only).
        "Ff": (0.0, 2e-3), "Fn": (0.0, 2e-3), "tau1": (0.02, 5e-3), "tau2": (0.02, 5e-3),
    },
    ("forward", "pinned"): {
        "Ff": (0.0, 0.01), "Fn": (0.0, 0.01), "tau1": (0.0, 0.02), "tau2": (0.0, 0.02),
        "phi": (math.radians(0.1), 0.0), "x": (1e-3, 0.0), "z": (1e-3, 0.0),
    },
    # Soft contact: the toe sinks and slides a little; GRF judged after the first 10 ms.
    ("forward", "contact"): {
        "Ff": (0.0, 0.03), "Fn": (0.0, 0.03), "tau1": (0.0, 0.05), "tau2": (0.0, 0.05),
        "phi": (math.radians(0.2), 0.0), "x": (1e-3, 0.0), "z": (1e-3, 0.0),
    },
}

# The settle times: the first instants after touch-down that a frictional-ground comparison leaves out
# (the soft contact's touch-down transient). Two, for two comparisons:
# - CONTACT_SETTLE_TIME: an engine against its plan (the pinned tolerances' form, the design verification,
#   the timestep study): the toe's sinking into the soft floor settles in 10 ms;
# - CONTACT_REFERENCE_SETTLE (below): an engine against the analytic contact reference: the first 5 ms
#   (its signals, the maxima of the contact figures, the steps off the floor).
CONTACT_SETTLE_TIME = 0.01  # s: an engine vs its plan on frictional ground, after the first 10 ms
TOE_SLIP_LIMIT = 5e-4  # m: a toe that moves more than 0.5 mm has slipped (Eq. 10's stance: a toe that stays put)
EXPECTED_TO_AGREE = ("consistent", "feasible")  # plans whose cases --check enforces
# Plans whose toe sticks (the design search's named stance meets Eq. 10 with margin): on
# frictional ground they must agree with their plan within the pinned tolerances.
STICKING_PLANS = ("feasible",)


def tolerance(replay: str, ground: str, signal: str) -> tuple[float, float]:
    """(tol_abs, tol_rel) for one signal of one case."""
    return TOLERANCES[(replay, ground)][signal]

# Frictional ground: each engine against the analytic contact reference (leglab.contact.reference, with the
# engines' servo law), judged over [CONTACT_REFERENCE_SETTLE, the earlier lift-off or te]. Targets of the frictional-ground
# work: Ff and Fn within 3 % of body weight RMS and 10 % max. The torques get the same pair on
# their peak, phi 0.2 deg, the hip x, z 1 mm (the pinned-toe forward replay's 1 mm, doubled
# nowhere: the toe itself is judged by slip_final_m). signal -> (rms_rel, max_rel) of the scale
# of validate.judge.compare.scale_for, or (None, max_abs) for an absolute bound [SI].
CONTACT_REFERENCE_SETTLE = 0.005  # s: an engine vs the contact reference, after the first 5 ms (touch-down transient)
CONTACT_SIGNALS: dict[str, tuple[float | None, float]] = {
    "Ff": (0.03, 0.10), "Fn": (0.03, 0.10), "tau1": (0.03, 0.10), "tau2": (0.03, 0.10),
    "phi": (None, math.radians(0.2)), "x": (None, 1e-3), "z": (None, 1e-3), "toe_x": (None, 2e-4),
}
# metrics.json contact figures, engine vs reference: key -> (tol_abs [SI], tol_rel [-]); a value
# passes within max(tol_abs, tol_rel |reference|) ("5 % or 0.2 mm"); null agrees only with null.
CONTACT_EVENTS: dict[str, tuple[float, float]] = {
    "slip_onset_s": (1e-3, 0.0), "slip_end_s": (2e-3, 0.0), "slip_final_m": (2e-4, 0.05), "liftoff_s": (2e-3, 0.0),
}
MAX_STEPS_OFF_FLOOR = 0  # steps with the toe off the floor while the reference presses (> 5 % BW)
RECOVERED_PCT = 1.0  # [%] a controlled gait has recovered when every later stride's apex height and speed are this close to the gait's
