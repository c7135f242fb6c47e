"""The one place for default parameters, with where each number comes from.

Units are SI; angles are radians unless the key ends in ``_deg`` (the paper prints degrees).
``None`` marks a value derived at load time from others (see :mod:`leglab.params`).
"""

from __future__ import annotations

from typing import Any

# Each entry: key -> (default, source). The source is copied into plan.json and reports.
DEFAULTS: dict[str, dict[str, tuple[Any, str]]] = {
    "leg": {
        "m": (2.2, "Table I, rack mass [kg]"),
        "m1": (0.165, "Table I, thigh mass [kg]"),
        "m2": (0.4, "Table I, shank mass [kg]"),
        "m3": (0.078, "Table I, foot mass [kg]"),
        "l1": (0.145, "Table I, thigh length [m]"),
        "l2": (0.17, "Table I, shank length [m]"),
        "l3": (0.107, "Table I, foot length [m]"),
        "ls1": (0.04, "Table I, thigh COM from the hip [m]"),
        "ls2": (0.09, "Table I, shank COM from the knee [m]"),
        "ls3": (0.035, "Table I, foot COM from the ankle [m]"),
        "J1": (None, "assumption: slender rod about its COM, m1 l1^2/12 [kg m^2]"),
        "J2": (None, "assumption: slender rod about its COM, m2 l2^2/12 [kg m^2]"),
        "J3": (None, "assumption: slender rod about its COM, m3 l3^2/12 [kg m^2]"),
        "g": (9.81, "standard gravity [m/s^2]"),
    },
    "spring": {
        # Fitted by `python -m leglab reproduce` to the Sec. 4.3 stiffness ranges with the
        # consistent formulation and the torsional law (see reproduce.md, "l30 fit"): least
        # squares in log k over the 4 range endpoints gives 0.027612 m (printed formulation:
        # 0.039768 m); rounded here to 4 significant digits.
        "l30": (0.02761, "fit to Sec. 4.3 k ranges (least squares in log k over the 4 endpoints), consistent formulation, "
                         "torsional law, rounded to 4 significant digits; printed formulation's fit 0.03977 [m]"),
        "law": ("torsional", "design notes sec. 2: torsional k l30^2 phi (the paper's planning)"),
        # The paper's planning has no damping; its Sec. 5 names the friction of the stiffness-adjusting
        # mechanism as the next step but gives no value, so 0 (the undamped ankle) is the default.
        "damping": (0.0, "assumption: undamped ankle as in the paper's planning (Sec. 5 names the mechanism's friction "
                         "but gives no value); N m s/rad on phi (torsional law) or N s/m along the spring (linear law)"),
    },
    "plan": {
        "formulation": ("consistent", "design notes sec. 3"),
        "Td": (0.14, "Sec. 4.1 unified parameters, excitation cycle [s]"),
        "te": (0.2, "Sec. 4.1 unified parameters, stance duration [s]"),
        "s": (0.947, "Sec. 4.1 unified parameters, frequency ratio [-]"),
        "phi_m_deg": (20.0, "Sec. 3.1, vibration amplitude [deg]"),
        "phi10_deg": (37.0, "inside Table III, initial thigh angle [deg]"),
        "dphi10": (0.0, "inside Table III, initial thigh rate [rad/s]"),
        "phi0_deg": (0.0, "Eq. 9 from rest: the ankle's deflection at touch-down, 0 in the paper [deg]"),
        "dphi0": (0.0, "Eq. 9 from rest: the ankle's deflection rate at touch-down, 0 in the paper [rad/s]"),
        "mu_s": (0.6, "Sec. 4.1 unified parameters, friction coefficient [-]"),
        "phi2_coeffs_deg": ([2124.4, -2082.2, 503.1346, 18.6], "Eq. 11, deg, highest power first"),
        "n_samples": (401, "output samples over [0, te] (solver is adaptive, dense output)"),
        "rtol": (1e-10, "solve_ivp RK45 relative tolerance"),
        "atol": (1e-12, "solve_ivp RK45 absolute tolerance"),
    },
    "sim": {
        # Chosen by measurement: `python -m validate.timestep_study` (numbers in models/README.md).
        "timestep": (2.5e-4, "MuJoCo timestep [s]; errors shrink with it (validate.timestep_study)"),
        "integrator": ("Euler", "MuJoCo integrator; implicit(fast) diverge with the four-bar loop (validate.timestep_study)"),
        "ground": ("pinned", "toe pinned by an equality ('pinned') or frictional contact ('contact')"),
        "kp": (2.0e4, "position servo stiffness of both motors [N m/rad] (validate.timestep_study)"),
        "kv": (20.0, "position servo damping of both motors [N m s/rad]; explicit, so kv dt << inertia"),
        "link_mass": (1e-3, "mass of each four-bar link (crank, coupler) [kg]; 0 = four-bar left out"),
        "link_armature": (1e-4, "armature of the four-bar joints [kg m^2]; keeps the soft loop's leak small"),
        "crank_length": (0.03, "four-bar crank length [m] (assumption, not given by the paper)"),
        "eq_solref": (5e-4, "time constant of the pin/loop equalities [s] (>= 2 timestep, else MuJoCo clamps)"),
        "eq_solimp": (0.9999, "impedance of the pin/loop equalities [-] (MuJoCo's maximum)"),
        "contact_solref": (5e-4, "time constant of the toe-floor contact [s]"),
        "contact_solimp": (0.9999, "impedance of the toe-floor contact [-] (validate.timestep_study)"),
        "toe_radius": (2e-4, "toe sphere radius [m]; it rolls: the toe moves radius x foot rotation (validate.timestep_study)"),
        # Frictional ground (ground = "contact"): chosen by `python -m validate.contact_study`
        # (table in models/README.md, "Frictional ground").
        "contact_model": ("slides", "toe-floor model on frictional ground: 'slides' = one-sided limit on the toe's z slide and "
                                    "Coulomb friction mu Fn (Fn of the previous step) as the x slide's frictionloss; 'geom' = "
                                    "MuJoCo's toe-sphere/floor contact, whose convex cone lifts a sliding toe (validate.contact_study)"),
        "friction_update_steps": (1, "steps between updates of the slides model's Coulomb bound mu Fn (1: every step; "
                                     "k > 1: held k steps, predicted to their middle, k x fewer rollout calls; validate.contact_study)"),
        "contact_dampratio": (1.0, "damping ratio of the toe-floor normal constraint [-] (critical; validate.contact_study)"),
        "cone": ("elliptic", "friction cone of the 'geom' contact model (validate.contact_study)"),
        "impratio": (1.0, "MuJoCo's friction-to-normal impedance ratio (MuJoCo default; validate.contact_study)"),
        "noslip_iterations": (0, "MuJoCo noslip solver iterations (MuJoCo default 0: off; validate.contact_study)"),
        "solver_iterations": (100, "MuJoCo constraint solver iterations (MuJoCo default)"),
        "solver_tolerance": (1e-8, "MuJoCo constraint solver tolerance (MuJoCo default)"),
        "toe_geom": ("sphere", "toe geom of the 'geom' contact model: sphere (radius toe_radius) or box (half-size toe_radius)"),
    },
    # The second engine (validate/drake_model.py); chosen by measurement: `python -m validate.drake_study`.
    "drake": {
        "time_step": (1e-4, "Drake discrete time step [s] (validate.drake_study)"),
        "approximation": ("tamsi", "discrete contact approximation; TAMSI and Lagged treat sliding without the convex "
                                   "formulations' gliding (Drake docs; validate.drake_study)"),
        "stiffness": (1e6, "point-contact stiffness of the toe-floor pair [N/m] (validate.drake_study)"),
        "dissipation": (20.0, "Hunt-Crossley dissipation of the toe-floor pair [s/m] (validate.drake_study)"),
        "stiction": (1e-4, "friction regularization: sliding speed below which the toe counts as stuck [m/s]"),
        "toe_radius": (2e-4, "toe sphere radius [m], as MuJoCo's sim.toe_radius"),
    },
}

FORMULATIONS = ("consistent", "printed")
SPRING_LAWS = ("torsional", "linear")
GROUNDS = ("pinned", "contact")
INTEGRATORS = ("Euler", "implicit", "implicitfast", "RK4")
CONTACT_MODELS = ("slides", "geom")
CONES = ("elliptic", "pyramidal")
TOE_GEOMS = ("sphere", "box")
DRAKE_APPROXIMATIONS = ("tamsi", "lagged", "sap", "similar")
