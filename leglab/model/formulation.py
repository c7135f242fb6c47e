"""Dispatch between the two formulations (docs/design.md sec. 3)."""

from __future__ import annotations

import numpy as np

from leglab.errors import ConfigError
from leglab.model import consistent, printed
from leglab.model.defaults import FORMULATIONS
from leglab.model.params import Params

_MODULES = {"consistent": consistent, "printed": printed}


def _module(name: str):
    try:
        return _MODULES[name]
    except KeyError:
        raise ConfigError(f"formulation = {name!r}: unknown option; allowed: {', '.join(FORMULATIONS)}") from None


def generalized_forces(name: str, p: Params, q, qd, qdd, k) -> np.ndarray:
    """(tau1, tau2, tau_ankle) [N m] of formulation ``name`` at (q, q', q'') and stiffness k [N/m]."""
    return _module(name).generalized_forces(p, q, qd, qdd, k)


def row3(name: str, p: Params, q, qd, qdd, k) -> np.ndarray:
    """The passive-ankle row alone [N m] (what the planner expands), same as generalized_forces[2]."""
    return _module(name).row3(p, q, qd, qdd, k)


def spring_row3(name: str, p: Params, q, k) -> np.ndarray:
    """The k-dependent part of :func:`row3` [N m]: row3 = (row3 at k = 0) + spring_row3."""
    return _module(name).spring_row3(p, q, k)


def damping_row3(name: str, p: Params, q, qd) -> np.ndarray:
    """The damper's part of :func:`row3` [N m] (zero when spring.damping = 0)."""
    return _module(name).damping_row3(p, q, qd)
