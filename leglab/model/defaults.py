"""The one place for default parameters, with where each number comes from.

Units are SI; angles are radians unless the key ends in ``_deg`` (the paper prints degrees).
``None`` marks a value derived at load time from others (see :mod:`leglab.model.params`).
"""

from __future__ import annotations

from typing import Any, NamedTuple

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
        # The leg's motors: the paper names none and gives no limit (Sec. 2.1: two motors in the rack).
        "motor_torque_max": (17.0, "assumption: the paper gives no motor; the peak joint torque of the MIT Mini Cheetah "
                                   "actuator (Katz, Di Carlo, Kim, ICRA 2019), a motor of a leg this size, each motor's "
                                   "|tau| bound [N m]; the default stance needs 10.9 N m (MuJoCo, frictional ground)"),
        "motor_speed_max": (40.0, "assumption: the paper gives no motor; the Mini Cheetah actuator's maximum joint speed "
                                  "(Katz, Di Carlo, Kim, ICRA 2019), each motor's |phi'| bound [rad/s]; the default stance "
                                  "needs 8.8 rad/s"),
    },
    "spring": {
        # Fitted by `python -m leglab reproduce` to the Sec. 4.3 stiffness ranges with the
        # consistent formulation and the torsional law (see reproduce.md, "l30 fit"): least
        # squares in log k over the 4 range endpoints gives 0.027612 m (printed formulation:
        # 0.039768 m); rounded here to 4 significant digits.
        "l30": (0.02761, "fit to Sec. 4.3 k ranges (least squares in log k over the 4 endpoints), consistent formulation, "
                         "torsional law, rounded to 4 significant digits; printed formulation's fit 0.03977 [m]"),
        "law": ("torsional", "docs/design.md sec. 2: torsional k l30^2 phi (the paper's planning)"),
        # The paper's planning has no damping; its Sec. 5 names the friction of the stiffness-adjusting
        # mechanism as the next step but gives no value, so 0 (the undamped ankle) is the default.
        "damping": (0.0, "assumption: undamped ankle as in the paper's planning (Sec. 5 names the mechanism's friction "
                         "but gives no value); N m s/rad on phi (torsional law) or N s/m along the spring (linear law)"),
        # Sec. 4.3 gives the stiffness its stance motions need (27.24-30.24 and 27.47-30.65 kN/m) and
        # says a tunable stiffness mechanism could realize it; no device range is given, so the union
        # of the two is taken as the range the device realizes (an assumption).
        "k_min": (27240.0, "Sec. 4.3, the lowest stiffness the paper's stance motions need, taken as the device's "
                           "lowest (assumption: the paper gives no mechanism range) [N/m]"),
        "k_max": (30650.0, "Sec. 4.3, the highest stiffness the paper's stance motions need, taken as the device's "
                           "highest (assumption: the paper gives no mechanism range) [N/m]"),
    },
    "plan": {
        "formulation": ("consistent", "docs/design.md sec. 3"),
        "Td": (0.14, "Sec. 4.1 unified parameters, excitation cycle [s]"),
        "te": (0.2, "Sec. 4.1 unified parameters, stance duration [s]"),
        "s": (0.947, "Sec. 4.1 unified parameters, frequency ratio [-]"),
        "phi_m_deg": (20.0, "Sec. 3.1, vibration amplitude [deg]"),
        "phi10_deg": (37.0, "inside Table III, initial thigh angle [deg]"),
        "dphi10": (0.0, "inside Table III, initial thigh rate [rad/s]"),
        "phi0_deg": (0.0, "Eq. 9 from rest: the ankle's deflection at touch-down, 0 in the paper [deg]"),
        "dphi0": (0.0, "Eq. 9 from rest: the ankle's deflection rate at touch-down, 0 in the paper [rad/s]"),
        "mu_s": (0.6, "Sec. 4.1 unified parameters, friction coefficient [-]"),
        "mu_k": (None, "kinetic friction coefficient [-] of the contact reference; derived: equal to mu_s "
                       "(the paper gives one coefficient)"),
        "phi2_coeffs_deg": ([2124.4, -2082.2, 503.1346, 18.6], "Eq. 11, deg, highest power first"),
        "n_samples": (401, "output samples over [0, te] (solver is adaptive, dense output); raised to "
                             "leglab.model.params.min_samples when not given and a long or fast stance needs more"),
        "rtol": (1e-10, "solve_ivp RK45 relative tolerance"),
        "atol": (1e-12, "solve_ivp RK45 absolute tolerance"),
    },
    "sim": {
        # Chosen by measurement: `python -m validate.studies.timestep` (numbers in models/README.md).
        "timestep": (2.5e-4, "MuJoCo timestep [s]; errors shrink with it (validate.studies.timestep)"),
        "integrator": ("Euler", "MuJoCo integrator; implicit(fast) diverge with the four-bar loop (validate.studies.timestep)"),
        "ground": ("pinned", "toe pinned by an equality ('pinned') or frictional contact ('contact')"),
        "kp": (2.0e4, "position servo stiffness of both motors [N m/rad] (validate.studies.timestep)"),
        "kv": (20.0, "position servo damping of both motors [N m s/rad]; explicit, so kv dt << inertia"),
        "link_mass": (1e-3, "mass of each four-bar link (crank, coupler) [kg]; 0 = four-bar left out"),
        "link_armature": (1e-4, "armature of the four-bar joints [kg m^2]; keeps the soft loop's leak small"),
        "crank_length": (0.03, "four-bar crank length [m] (assumption, not given by the paper)"),
        "eq_solref": (5e-4, "time constant of the pin/loop equalities [s] (>= 2 timestep, else MuJoCo clamps)"),
        "eq_solimp": (0.9999, "impedance of the pin/loop equalities [-] (MuJoCo's maximum)"),
        "contact_solref": (5e-4, "time constant of the toe-floor contact [s]"),
        "contact_solimp": (0.9999, "impedance of the toe-floor contact [-] (validate.studies.timestep)"),
        "toe_radius": (2e-4, "toe sphere radius [m]; it rolls: the toe moves radius x foot rotation (validate.studies.timestep)"),
        # Frictional ground (ground = "contact"): chosen by `python -m validate.studies.contact`
        # (table in models/README.md, "Frictional ground").
        "contact_model": ("slides", "toe-floor model on frictional ground: 'slides' = one-sided limit on the toe's z slide and "
                                    "Coulomb friction mu Fn (Fn of the previous step) as the x slide's frictionloss; 'geom' = "
                                    "MuJoCo's toe-sphere/floor contact, whose convex cone lifts a sliding toe (validate.studies.contact)"),
        "friction_bound": ("predicted", "the slides model's Coulomb bound mu Fn in a step: 'predicted' = Fn extrapolated from the "
                                        "two steps before (2 Fn_i - Fn_i-1); 'solved' = b = mu Fn(b) solved within the step "
                                        "(bracketed secant steps on mj_forward): Coulomb's law at every step (validate.studies.contact)"),
        "friction_update_steps": (1, "steps between updates of the slides model's Coulomb bound mu Fn (1: every step; "
                                     "k > 1: held k steps, predicted to their middle; validate.studies.contact)"),
        "contact_dampratio": (1.0, "damping ratio of the toe-floor normal constraint [-] (critical; validate.studies.contact)"),
        "cone": ("elliptic", "friction cone of the 'geom' contact model (validate.studies.contact)"),
        "impratio": (1.0, "MuJoCo's friction-to-normal impedance ratio (MuJoCo default; validate.studies.contact)"),
        "noslip_iterations": (0, "MuJoCo noslip solver iterations (MuJoCo default 0: off; validate.studies.contact)"),
        "solver_iterations": (100, "MuJoCo constraint solver iterations (MuJoCo default)"),
        "solver_tolerance": (1e-8, "MuJoCo constraint solver tolerance (MuJoCo default)"),
        "toe_geom": ("sphere", "toe geom of the 'geom' contact model: sphere (radius toe_radius) or box (half-size toe_radius)"),
    },
    # The stride's swing (leglab.stride.stride.Reference): minimum jerk back to the stance start, plus a knee bump.
    "stride": {
        "retract_deg": (0.0, "knee retraction at mid-swing [deg]: 64 D tau^3 (1 - tau)^3 added to phi2 over the swing "
                             "(zero rate and acceleration at both ends, so the reference stays C2); 0 = pure minimum jerk"),
    },
    # The stride-to-stride controller's inputs (leglab.stride.control): each one's allowed range, which is also
    # its LQR weight (Bryson's rule: the half-range).
    "control": {
        "k_scale_min": (0.8, "assumption: the stance's k(t) scaled down at most 20 % a stride (the spring's own range "
                             "is a margin, reported per stride)"),
        "k_scale_max": (1.2, "assumption: the stance's k(t) scaled up at most 20 % a stride"),
        "swing_range_s": (0.03, "assumption: the swing time within +- 30 ms of the gait's [s] (about 15 % of it)"),
        "retract_range_deg": (5.0, "assumption: the swing's knee retraction within +- 5 deg of the gait's [deg]"),
        "read_delay_s": (1e-3, "the touch-down state is read this long after the touch-down, in every route [s]: an "
                               "engine's impact lasts a few steps (validate.stride.periods.LANDING_WINDOW_S, its landing "
                               "window), so leglab's map reads its own as late; 0: the post-impact instant (leglab's "
                               "map only)"),
        "reference_reading": ("ideal", "the gait's reading a route with finite servos (leglab_servo, the engines) "
                                       "regulates: 'ideal', as ideal servos read it (the controller's design), or "
                                       "'servo', as the servo law reads it (its motors ring after a landing: "
                                       "leglab.stride.control.servo_reading); measured: 'servo' drifts further in every "
                                       "finite-servo route (README, the control bullet); with plant = 'servo' the "
                                       "reading regulated is that design's own"),
        "plant": ("ideal", "the map a route with finite servos (leglab_servo, the engines) has its controller designed on: "
                           "'ideal', leglab's map with ideal servos (the leglab route's, always), or 'servo', the servo "
                           "law's own map with the motors' states and the apex's integral (leglab.stride.servo_plant)"),
        "operating_point": ("orbit", "where plant = 'servo' linearises the servo law's map: 'orbit', the named gait's "
                                     "periodic orbit on that map (SERVO_GAITS; the finite-servo routes start at its "
                                     "landing and regulate its apex), or 'one_landing', the state one landing from "
                                     "the gait gives (not a fixed point; the integral takes out the offset; the runs "
                                     "start at the gait's touch-down and regulate its apex). Chosen by measurement "
                                     "at the 17 N m motors: `python -m validate control --set control.plant=servo "
                                     "--routes leglab,mujoco,drake,leglab_servo` holds Drake within 0.43 % "
                                     "undisturbed; with --set control.operating_point=one_landing both engines "
                                     "leave (README, the bullet 'Designed on that orbit')"),
    },
    # The second engine (validate/drake/model.py); chosen by measurement: `python -m validate.studies.drake`.
    "drake": {
        "time_step": (1e-4, "Drake discrete time step [s] (validate.studies.drake)"),
        "approximation": ("tamsi", "discrete contact approximation; TAMSI and Lagged treat sliding without the convex "
                                   "formulations' gliding (Drake docs; validate.studies.drake)"),
        "stiffness": (1e7, "point-contact stiffness of the toe-floor pair [N/m]; 1e6 bounces at touch-down (validate.studies.drake)"),
        "dissipation": (20.0, "Hunt-Crossley dissipation of the toe-floor pair [s/m] (validate.studies.drake)"),
        "stiction": (1e-4, "friction regularization: sliding speed below which the toe counts as stuck [m/s]"),
        "toe_radius": (2e-4, "toe sphere radius [m], as MuJoCo's sim.toe_radius"),
    },
}

# Named stances: [plan] overrides of the defaults (consistent formulation), each with its source.
STANCES: dict[str, tuple[dict[str, Any], str]] = {
    "feasible": (
        {"formulation": "consistent", "phi10_deg": 15.36, "dphi10": 2.0, "Td": 0.1022, "te": 0.3498, "s": 0.9644,
         "phi_m_deg": 2.955},
        "best stance of `python -m validate design --seed 0` (default space, objective margin; 104,420 candidates), "
        "rounded to 4 significant digits: plan margin +0.294 (friction binds at 34 ms), MuJoCo on frictional ground "
        "+0.293 (`python -m validate`: toe slip 0.004 mm in MuJoCo, 0.08 mm in Drake); te 0.35 s runs Eq. 11's cubic 150 ms past the paper's 0.2 s"),
}

# Named periodic gaits: overrides of the defaults by section, the swing time [s], and the source.
GAITS: dict[str, tuple[dict[str, dict[str, Any]], float, str]] = {
    "periodic": (
        {"plan": {"formulation": "consistent", "phi10_deg": 16.66825, "dphi10": 1.10559, "Td": 0.319766, "te": 0.139846,
                  "s": 0.621875, "phi_m_deg": 27.581751, "phi2_coeffs_deg": [2704.6564, -1383.9705, 282.2844, 26.8887],
                  "mu_s": 0.6, "mu_k": 0.6, "phi0_deg": -0.021918780124569603, "dphi0": 1.0418063318276352},
         "spring": {"damping": 0.029872}, "stride": {"retract_deg": 0.0}},
        0.22309999142180958,
        "a fixed point of the touch-down-to-touch-down map in leglab.contact.reference's physics at mu 0.6 (scaled residual "
        "5e-8 in `python -m validate stride --gait periodic`, stride.json): a Sobol screen of 2048 stance designs (phi10, dphi10, Td, te, s, phi_m, Eq. 11's coefficients x "
        "0.5-1.5, spring.damping 0-0.1) run in the physics, the knee kept in 60-170 deg over the period, then the "
        "nested solve and Newton on (phi0, dphi0, swing); the swing is the minimum-jerk family. Re-found by "
        "`python -m validate gait --gait periodic --set spring.k_min=10000 --space <each axis at its value, swing_s "
        "0.99-1.01 x its swing> --seed 0 --budget 2` (tests/validate/gait). Outside the leg's limits: its k(t), 12.7-15.7 "
        "kN/m, is below Sec. 4.3's spring.k_min (the search refuses it unless k_min is lowered)"),
}

# The named gaits' orbits on the stride map with the engines' servo law (leglab.stride.servo_gait): the touch-down
# state after the impact z = (phase [s], phi [rad], phi' [rad/s], phi1, phi2 [rad], phi1', phi2' [rad/s]), the
# swing time [s], and the source.
SERVO_GAITS: dict[str, tuple[list[float], float, str]] = {
    "periodic": (
        [0.0, -0.0004120768489832876, 1.2181297721967623, 0.2909121793099063, 0.4693022812799981, 2.0148957277787187,
         6.934677227066488],
        0.22886903017760116,
        "`python -m validate.studies.servo_gait` (servo_gait.json z, swing_s; deterministic, no seed: least_squares "
        "from the state one landing from the gait gives): residual 7.2e-7, largest |eigenvalue| 3.30"),
}

FORMULATIONS = ("consistent", "printed")
SPRING_LAWS = ("torsional", "linear")
GROUNDS = ("pinned", "contact")
INTEGRATORS = ("Euler", "implicit", "implicitfast", "RK4")
CONTACT_MODELS = ("slides", "geom")
FRICTION_BOUNDS = ("predicted", "solved")
CONES = ("elliptic", "pyramidal")
TOE_GEOMS = ("sphere", "box")
DRAKE_APPROXIMATIONS = ("tamsi", "lagged", "sap", "similar")


# --- ranges -------------------------------------------------------------------------------------
# Every key of DEFAULTS has one rule here, checked by leglab.model.params before any computation (a test,
# tests/test_params.py::test_every_key_has_a_rule, fails for a key without one). To add a key:
#   1. add it to DEFAULTS above as (default, source);
#   2. add its rule below: number(lo, hi, reason) for a float (bounds inclusive unless lo_open /
#      hi_open), integer(lo, hi, reason), choice(options, reason) for a string, numbers(lo, hi,
#      reason) for a non-empty list of floats. The reason says why values outside are not
#      physical or make the result meaningless (it is shown in the error message);
#   3. a rule relating several keys (ls1 < l1, timestep <= te / 20) goes in leglab.model.params.RELATIONS.
# A new section needs a table here too (RULES["drake"] = {...}).


class Rule(NamedTuple):
    """What one key accepts: its kind, bounds (None = unbounded), options and why."""

    kind: str  # "number", "integer", "choice" or "numbers" (a non-empty list of numbers)
    lo: float | None = None
    hi: float | None = None
    reason: str = ""
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()


def number(lo: float | None, hi: float | None, reason: str, lo_open: bool = False, hi_open: bool = False) -> Rule:
    return Rule("number", lo, hi, reason, lo_open, hi_open)


def integer(lo: int, hi: int, reason: str) -> Rule:
    return Rule("integer", lo, hi, reason)


def choice(options: tuple[str, ...], reason: str) -> Rule:
    return Rule("choice", reason=reason, choices=tuple(options))


def numbers(lo: float | None, hi: float | None, reason: str) -> Rule:
    return Rule("numbers", lo, hi, reason)


_MASS = "from a 0.1 g link to a 1 t machine; outside, the leg is not a legged robot's and Eq. 10's body weight degenerates"
_LENGTH = "a link from 1 mm to 10 m; outside, the plan's geometry and stiffness are not a leg's"
_RATE = "|rate| <= 100 rad/s (~950 rpm): faster is not a touch-down state"
RULES: dict[str, dict[str, Rule]] = {
    "leg": {
        "m": number(1e-4, 1e3, _MASS),
        "m1": number(1e-4, 1e3, _MASS),
        "m2": number(1e-4, 1e3, _MASS),
        "m3": number(1e-4, 1e3, _MASS),
        "l1": number(1e-3, 10.0, _LENGTH),
        "l2": number(1e-3, 10.0, _LENGTH),
        "l3": number(1e-3, 10.0, _LENGTH),
        "ls1": number(0.0, None, "the COM lies on the link", lo_open=True),
        "ls2": number(0.0, None, "the COM lies on the link", lo_open=True),
        "ls3": number(0.0, None, "the COM lies on the link", lo_open=True),
        "J1": number(0.0, None, "an inertia is not negative; m l^2 bounds it above"),
        "J2": number(0.0, None, "an inertia is not negative; m l^2 bounds it above"),
        "J3": number(0.0, None, "an inertia is not negative; m l^2 bounds it above"),
        "g": number(0.1, 100.0, "from a small moon to 10 g; Eq. 10 and the reports divide by body weight, so g > 0"),
        "motor_torque_max": number(0.0, 1e4, "a motor's torque bound [N m]: > 0 (a motor that gives none drives nothing); "
                                             "1e4 N m is beyond any motor of a leg", lo_open=True),
        "motor_speed_max": number(0.0, 1e4, "a motor's speed bound [rad/s]: > 0; 1e4 rad/s is ~95,000 rpm", lo_open=True),
    },
    "spring": {
        "l30": number(1e-4, 1.0, "the spring's lever arm, 0.1 mm to 1 m; k ~ 1/l30^2 is not finite as l30 -> 0"),
        "law": choice(SPRING_LAWS, "the spring laws leglab implements"),
        "damping": number(0.0, 1e3, "a passive ankle damper: a negative one adds energy; above 1e3 (N m s/rad or N s/m) "
                                    "it is a lock, not a spring"),
        "k_min": number(0.0, 1e8, "the device's lowest stiffness [N/m]: > 0 (k <= 0 is not a spring); below k_max "
                                  "(checked with the stride's limits)", lo_open=True),
        "k_max": number(0.0, 1e8, "the device's highest stiffness [N/m]: > 0; above k_min (checked with the stride's "
                                  "limits)", lo_open=True),
    },
    "plan": {
        "formulation": choice(FORMULATIONS, "the equations of motion leglab implements"),
        "Td": number(0.01, 10.0, "an excitation cycle of 10 ms to 10 s; shorter makes the phi1 ODE too stiff to plan"),
        "te": number(0.01, 10.0, "a stance of 10 ms to 10 s (longer would run for hours)"),
        "s": number(0.1, 10.0, "Kv ~ 1/s^2: outside 0.1..10 the spring is 100x stiffer or softer than at resonance and "
                               "the plan needs k <= 0 or an unbounded deflection period"),
        "phi_m_deg": number(-90.0, 90.0, "an ankle deflection amplitude within +-90 deg (a foot, not a flip)"),
        "phi10_deg": number(-180.0, 180.0, "an angle (the geometry check also keeps the hip above the ground)",
                            lo_open=True, hi_open=True),
        "dphi10": number(-100.0, 100.0, _RATE),
        "phi0_deg": number(-90.0, 90.0, "an ankle deflection within +-90 deg"),
        "dphi0": number(-100.0, 100.0, _RATE),
        "mu_s": number(0.0, 5.0, "a friction coefficient: real pairs are 0.01..2; 5 bounds any rubber", lo_open=True),
        "mu_k": number(0.0, 5.0, "a kinetic friction coefficient; at most mu_s (a relation)"),
        "phi2_coeffs_deg": numbers(-1e7, 1e7, "Eq. 11's coefficients [deg/s^k]; the plan's geometry is checked too"),
        "n_samples": integer(2, 1_000_000, "samples of the plan over the stance; Eq. 10 needs a minimum (a relation)"),
        # Measured on the default plan against rtol 1e-13: forward velocity error ~0.3 rtol m/s and
        # height error ~0.01 rtol m, so at rtol 1e-6 every Eq. 10 value is within 1e-6 of its limit scale.
        "rtol": number(2.3e-14, 1e-6, "RK45's relative tolerance: above 1e-6 Eq. 10's values move by more than 3e-7 "
                                      "(velocity, m/s); below 100 eps scipy cannot honour it"),
        "atol": number(1e-20, 1e-8, "RK45's absolute tolerance [rad, rad/s]: above 1e-8 rad Eq. 10's values move by "
                                    "more than 1e-6 (measured); below 1e-20 scipy's first-step estimate overflows"),
    },
    "sim": {
        "timestep": number(1e-6, 1e-2, "MuJoCo's step, 1 us to 10 ms; te / 20 bounds it too"),
        "integrator": choice(INTEGRATORS, "MuJoCo's integrators"),
        "ground": choice(GROUNDS, "the toe models validate implements"),
        "kp": number(1.0, 1e6, "a position servo of 1 to 1e6 N m/rad; stiffer diverges with explicit integration"),
        "kv": number(0.0, 1e4, "servo damping up to 1e4 N m s/rad, 500x the default; explicit Euler already diverges "
                               "far below that (a diverged replay is a result, not bad input)", lo_open=True),
        "link_mass": number(0.0, 1.0, "a four-bar link of up to 1 kg (0 = left out)"),
        "link_armature": number(0.0, 0.1, "a four-bar joint armature up to 0.1 kg m^2"),
        "crank_length": number(1e-3, None, "a crank of at least 1 mm: shorter makes the four-bar loop singular; "
                                           "l2 bounds it above"),
        "eq_solref": number(1e-6, 1.0, "the equalities' time constant [s]"),
        "eq_solimp": number(1e-4, 0.9999, "MuJoCo's impedance range (0.9999 is its maximum)"),
        "contact_solref": number(1e-6, 1.0, "the contact's time constant [s]"),
        "contact_solimp": number(1e-4, 0.9999, "MuJoCo's impedance range (0.9999 is its maximum)"),
        "toe_radius": number(1e-6, 0.05, "a toe sphere of 1 um to 5 cm"),
        "contact_model": choice(CONTACT_MODELS, "the toe-floor models validate implements"),
        "friction_bound": choice(FRICTION_BOUNDS, "the slides model's two ways to set Coulomb's bound in a step"),
        "friction_update_steps": integer(1, 1000, "steps the slides model holds its Coulomb bound (1 = every step)"),
        "contact_dampratio": number(0.0, 100.0, "a damping ratio of the normal constraint: > 0, and beyond 100 the "
                                                "contact is a dashpot", lo_open=True),
        "cone": choice(CONES, "MuJoCo's friction cones"),
        "impratio": number(0.0, 1e4, "MuJoCo's friction-to-normal impedance ratio, > 0", lo_open=True),
        "noslip_iterations": integer(0, 10_000, "MuJoCo's noslip iterations (0 = off; beyond 1e4 a step takes seconds)"),
        "solver_iterations": integer(1, 100_000, "MuJoCo's solver iterations (at least 1)"),
        "solver_tolerance": number(0.0, 1e-2, "MuJoCo's solver tolerance (0 = run all iterations); above 1e-2 the "
                                              "constraint forces are not converged"),
        "toe_geom": choice(TOE_GEOMS, "the toe geoms validate builds"),
    },
    "stride": {
        "retract_deg": number(-60.0, 60.0, "a knee bump of at most 60 deg either way: beyond, the swing leaves the "
                                           "leg's working range"),
    },
    "control": {
        "k_scale_min": number(0.0, 1.0, "a scale of k(t) that keeps it positive and allows the gait's own (1)",
                              lo_open=True, hi_open=True),
        "k_scale_max": number(1.0, 10.0, "a scale of k(t) above the gait's own (1), at most 10 (beyond, no spring "
                                         "of the leg's range)", lo_open=True),
        "swing_range_s": number(0.0, 0.1, "a swing change above 0 and at most 100 ms (half a swing: beyond, the flight "
                                          "is another gait)", lo_open=True),
        "retract_range_deg": number(0.0, 30.0, "a retraction change above 0 and at most 30 deg (beyond, the knee bump "
                                               "leaves the leg's working range)", lo_open=True),
        "read_delay_s": number(0.0, 0.02, "a reading at or after the touch-down (0: the post-impact instant, which "
                                          "only leglab's map has) and at most 20 ms (a tenth of the stance: later, the "
                                          "stance has moved on)"),
        "reference_reading": choice(("servo", "ideal"), "the servo models leglab's map has"),
        "plant": choice(("servo", "ideal"), "the controller designs leglab.stride has"),
        "operating_point": choice(("orbit", "one_landing"), "the operating points leglab.stride.servo_plant has"),
    },
    "drake": {
        "time_step": number(1e-6, 1e-2, "Drake's discrete step, 1 us to 10 ms; te / 20 bounds it too"),
        "approximation": choice(DRAKE_APPROXIMATIONS, "Drake's discrete contact approximations"),
        "stiffness": number(1.0, 1e10, "a point-contact stiffness of 1 N/m (a sponge) to 1e10 N/m (steel on steel)"),
        "dissipation": number(0.0, 1e4, "Hunt-Crossley dissipation [s/m]: not negative (that adds energy); above 1e4 the "
                                        "contact is a plastic lock"),
        "stiction": number(1e-8, 1.0, "the sliding speed taken as stuck [m/s]: above 1 m/s every slip counts as stuck"),
        "toe_radius": number(1e-6, 0.05, "a toe sphere of 1 um to 5 cm"),
    },
}
