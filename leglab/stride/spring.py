"""What the variable stiffness buys, in leglab's map: the gait with its planned k(t) against gaits with
a fixed spring, k(t) = k_c over the whole stride, at the same forward speed.

A fixed-spring gait keeps the gait's planned motor motion and lets the ankle run under k_c; its
fixed point and speed are solved by :func:`leglab.stride.family.solve_point` with the family's
freed stance axis (plan.Td) holding the speed. Energies a stride (touch-down to touch-down), from
the stride's samples of q, q', k:

- the motors' positive work W+ = int sum_i max(tau_i phi_i', 0) dt [J] and the cost of transport
  W+ / (m_tot g d), d the COM's travel (:func:`leglab.stride.family.cost_of_transport`'s definition);
- the spring's generalized force s = dVs/dq (:func:`leglab.model.consistent.spring`) does the power
  -s . q' on the leg: ``returned_J`` = int max(-s . q', 0) dt (the energy it gives back),
  ``stored_J`` = int max(s . q', 0) dt, and ``device_J`` = int (dVs/dk) k' dt = int (Vs / k) k' dt, the
  work the stiffness device puts into the spring by changing k (0 for a fixed spring).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from scipy.integrate import trapezoid

from leglab.model import consistent
from leglab.model.params import Params
from leglab.stance.planner import Stance, plan_stance
from leglab.stride import gait
from leglab.stride.stride import REFERENCE_SAMPLES, Reference, StrideRecord, stride


def constant_stance(stance: Stance, k: float) -> Stance:
    """The planned stance with k(t) = k [N/m] throughout (the motors' motion unchanged)."""
    return dataclasses.replace(stance, k=np.full_like(np.asarray(stance.k, float), float(k)))


def fixed_spring_stride(k: float):
    """A ``stride_of(params, z)`` for :func:`leglab.stride.family.solve_point`: the stride of design z with
    the spring fixed at k [N/m]."""
    def stride_of(pd: Params, z) -> tuple[StrideRecord, Reference]:
        planned = plan_stance(pd, t_eval=np.linspace(0.0, pd.plan.te, REFERENCE_SAMPLES))
        ref = Reference(pd, float(z[2]), constant_stance(planned, k))
        return stride(pd, ref, 0.0, float(np.deg2rad(z[0])), float(z[1])), ref
    return stride_of


def energies(p: Params, ref: Reference, z) -> dict[str, Any]:
    """One stride's energies and cost of transport from the design z's touch-down under ``ref`` (the
    module docstring); the stride's speed and apex beside them, and ``map_residual``: the scaled norm
    of F(x0) - x0 (leglab.stride.gait.error), the fixed point's four equations without the speed's."""
    rec = stride(p, ref, 0.0, float(np.deg2rad(z[0])), float(z[1]), with_series=True)
    s = rec.traj["series"]
    t = s["t"]
    q, qd = s["q"].T, s["qd"].T
    k = ref.arrays(t)["k"]
    kd = np.gradient(k, t)
    motor = trapezoid(np.sum(np.maximum(s["tau"] * s["speed"], 0.0), axis=1), t)
    power = np.sum(consistent.spring(p, q, k) * qd, axis=0)  # s . q': the rate the leg puts energy into the spring
    device = consistent.spring_energy(p, q, k) / k * kd
    distance = float(s["com"][-1, 0] - s["com"][0, 0])
    return {"motor_positive_work_J": float(motor), "cost_of_transport": float(motor / (p.body_weight * distance)),
            "spring_returned_J": float(trapezoid(np.maximum(-power, 0.0), t)),
            "spring_stored_J": float(trapezoid(np.maximum(power, 0.0), t)), "device_work_J": float(trapezoid(device, t)),
            "distance_m": distance, "speed_mps": rec.apex_dx_mps, "apex_z_m": rec.apex_z_m,
            "k_range_N_per_m": [float(k.min()), float(k.max())], "map_residual": float(np.linalg.norm(gait.error(rec, ref, z[:3]) / gait.SCALE))}
