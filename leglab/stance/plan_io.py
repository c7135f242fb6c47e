"""plan.csv and plan.json: the files other tools read (keep the names)."""

from __future__ import annotations

import platform
from pathlib import Path
from typing import Any

import numpy as np
import scipy

from leglab.model.params import Params, sources
from leglab.outputs import write_csv, write_json
from leglab.stance import eq10
from leglab.stance.planner import CSV_COLUMNS, CSV_UNITS, Stance


def plan_summary(p: Params, stance: Stance) -> dict[str, Any]:
    """Everything plan.json holds: resolved parameters, solver, Mv, Kv, Eq. 10, k range."""
    result = eq10.evaluate_stance(stance, p.plan.mu_s)
    return {
        "schema": 1,
        "parameters": p.to_dict(),
        "parameter_sources": sources(),
        "formulation": p.plan.formulation,
        "solver": stance.meta.get("solver", {}),
        "expansion": stance.meta["expansion"],
        "Mv": stance.meta["Mv"],
        "Kv": stance.meta["Kv"],
        "F0": stance.meta["F0"],
        "damping_coefficient_max_abs": stance.meta["damping_coefficient_max_abs"],
        "constraints": result,
        "all_pass": all(r["pass"] for r in result.values()),
        "body_point": "hip (rack point mass m), relative to the toe",
        "k_range": [float(np.min(stance.k)), float(np.max(stance.k))],
        "phi_amplitude_deg": float(np.rad2deg(np.max(np.abs(stance.phi)))),
        "ankle_residual_max_abs": float(np.max(np.abs(stance.ankle_residual))),
        "csv_columns": dict(zip(CSV_COLUMNS, CSV_UNITS)),
        "versions": {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__},
        "units": "SI: s, rad, rad/s, rad/s^2, N/m, m, m/s, N, N m (csv_columns gives each column's unit)",
    }


def write_plan(out: Path, p: Params, stance: Stance) -> dict[str, Any]:
    """Write plan.csv and plan.json into ``out`` (a staging folder); return the summary."""
    write_csv(out / "plan.csv", stance.columns())
    summary = plan_summary(p, stance)
    write_json(out / "plan.json", summary)
    return summary
