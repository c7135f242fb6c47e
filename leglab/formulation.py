"""Dispatch between the two formulations (design notes sec. 3)."""

from __future__ import annotations

from typing import Callable

import numpy as np

from leglab import dynamics, printed
from leglab.defaults import FORMULATIONS
from leglab.errors import ConfigError
from leglab.params import Params

_FORCES: dict[str, Callable[..., np.ndarray]] = {
    "consistent": dynamics.generalized_forces,
    "printed": printed.generalized_forces,
}


def generalized_forces(name: str, p: Params, q, qd, qdd, k) -> np.ndarray:
    """(tau1, tau2, tau_ankle) [N m] of formulation ``name`` at (q, q', q'') and stiffness k [N/m]."""
    try:
        fn = _FORCES[name]
    except KeyError:
        raise ConfigError(f"formulation = {name!r}: unknown option; allowed: {', '.join(FORMULATIONS)}") from None
    return fn(p, q, qd, qdd, k)
