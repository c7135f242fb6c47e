"""``python -m validate stride``: the gait planned (leglab.stride.gait), then N strides open-loop in leglab,
MuJoCo and Drake on frictional ground; writes stride.json, figures and stride.rrd.

stride.json: ``fixed_point`` (the map's state: phase_s, phi_rad, dphi_radps, swing_s, apex_z_m,
apex_dx_mps), ``residual`` (scaled norm of F(x) - x), ``eigenvalues`` ([re, im] of dF/dx),
``strides`` {analytic, mujoco, drake}: per-stride dicts (apex_z_m, apex_dx_mps, liftoff_s,
touchdown_s, max_Fn_N, slip_m), ``notes`` (why a route stopped early), ``binding``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from leglab.outputs import staged_output, write_json
from leglab.model.defaults import GAITS
from leglab.errors import ConfigError, NoFlightError, PlanError
from leglab.model.params import Params, load_params, to_toml
from leglab.stride.stride import Reference, StrideRecord, stride
from validate.stride.engines import MUJOCO_STRIDE_TIMESTEP
from validate.stride.periods import concat, per_period

def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate stride", description=__doc__)
    add_config_args(parser)
    parser.add_argument("--strides", type=int, default=10, help="strides to run open-loop (default 10)")
    parser.add_argument("--swing", type=float, default=None, metavar="S",
                        help="swing time [s]: skip the search and run the design plan.phi0_deg, plan.dphi0 with it")
    parser.add_argument("--gait", choices=sorted(GAITS), default=None,
                        help="start from a named periodic gait (leglab.model.defaults.GAITS: its stance, damper and swing); "
                             "--config and --set apply on top")
    parser.add_argument("--search", action="store_true",
                        help="when the parameter set's stance has no periodic gait, screen 4096 stance designs "
                             "(batched planner) and solve the best 3 (minutes)")
    return parser


def check_args(args: argparse.Namespace) -> None:
    """Bad input before any work (ConfigError: exit 2, nothing written)."""
    if args.strides < 1:
        raise ConfigError(f"--strides = {args.strides}: out of range; allowed: an integer >= 1")
    if args.swing is not None and not (np.isfinite(args.swing) and args.swing > 0):
        raise ConfigError(f"--swing = {args.swing}: out of range; allowed: a swing time > 0 s")


def analytic_strides(p: Params, ref: Reference, n: int, phi: float, dphi: float,
                     servo: tuple[float, float] | None = None) -> tuple[list[StrideRecord], str]:
    """Touch-down-to-touch-down strides of the open-loop reference until n periods are covered
    (ideal servos, or the engines' servo law); the note says why it stopped early."""
    out: list[StrideRecord] = []
    t0, toe_x, toe_dx, motors = 0.0, 0.0, 0.0, None
    while t0 < (n + TAIL_PERIODS) * ref.period and len(out) < MAX_TOUCHDOWNS_PER_PERIOD * n:
        try:
            rec = stride(p, ref, t0, phi, dphi, toe_x, toe_dx, servo=servo, motors=motors, with_series=True)
        except NoFlightError as exc:
            if not out and servo is None:
                raise ConfigError(f"the design's swing hits the ground: {exc}") from None
            return out, f"stopped at t = {t0:.4g} s: {exc}"
        except PlanError as exc:
            return out, f"stopped at t = {t0:.4g} s: {exc}"
        out.append(rec)
        t0, phi, dphi, toe_x, toe_dx = rec.touchdown_s, rec.phi_td, rec.dphi_td, rec.toe_x_td, rec.toe_dx_td
        motors = rec.motors_td if servo is not None else None
    return out, ""


def route_strides(recs: list[StrideRecord], ref: Reference, n: int) -> list[dict[str, float]]:
    """leglab's per-period stride entries, from its strides' series (as the engines') and impacts."""
    impulses = [(r.touchdown_s, r.impact["P_Ns"]) for r in recs]
    return per_period(concat([r.traj["series"] for r in recs]), ref.period, n, impulses)


TAIL_PERIODS = 0.1  # every route runs this much past its last period (the last landing's impulse window)
MAX_TOUCHDOWNS_PER_PERIOD = 20  # a route bouncing more often than this has stopped making strides
NUDGE_RADPS = 1e-6  # [rad/s] the sensitivity check's change of the first touch-down's ankle rate
PARTED_PCT = 2.0  # [%] strides whose apex height or speed differ by more than this have parted
SPEED_FLOOR = 1.0  # [m/s] speeds are compared relative to at least this (the plan's touch-down speed is 1.27 m/s)


def sensitivity(base: list[dict[str, float]], nudged: list[dict[str, float]]) -> dict[str, Any]:
    """How soon one route's strides part from themselves when the first touch-down's ankle rate
    changes by NUDGE_RADPS: per stride the apex height and speed differences [%], and the first
    stride that has parted (:func:`parts_at`; null: none within the run). No engine is involved."""
    rows = [{k: 100 * (y[k] - x[k]) / abs(x[k]) if x[k] else float("nan") for k in ("apex_z_m", "apex_dx_mps")}
            for x, y in zip(base, nudged)]
    return {"route": "analytic_servo", "perturbation": f"phi' + {NUDGE_RADPS} rad/s at the first touch-down",
            "difference_pct": rows, "parts_at": parts_at(base, nudged), "parted_threshold_pct": PARTED_PCT}


def parts_at(a: list[dict[str, float]], b: list[dict[str, float]]) -> dict[str, Any] | None:
    """The first stride (1-based) where b parts from a: its apex height differs by more than
    PARTED_PCT, its forward speed by more than PARTED_PCT of max(|a's|, SPEED_FLOOR), one has a
    flight and the other none, or one route has stopped. None: they agree over all of a's strides."""
    for i in range(len(a)):
        if i >= len(b):
            return {"stride": i + 1, "why": "stopped"}
        x, y = a[i], b[i]
        if np.isnan(x["apex_z_m"]) != np.isnan(y["apex_z_m"]):
            return {"stride": i + 1, "why": "flight in one route only"}
        if np.isnan(x["apex_z_m"]):
            continue
        if abs(y["apex_z_m"] - x["apex_z_m"]) > PARTED_PCT / 100 * abs(x["apex_z_m"]):
            return {"stride": i + 1, "why": "apex height"}
        if abs(y["apex_dx_mps"] - x["apex_dx_mps"]) > PARTED_PCT / 100 * max(abs(x["apex_dx_mps"]), SPEED_FLOOR):
            return {"stride": i + 1, "why": "forward speed"}
    return None


def compare(routes: dict[str, list[dict[str, float]]], base: str = "analytic") -> dict[str, Any]:
    """Per stride, each engine's apex height and forward speed relative to the ``base`` route's [%]."""
    out: dict[str, Any] = {}
    ana = routes[base]
    for eng in ("mujoco", "drake"):
        rows = []
        for a, e in zip(ana, routes[eng]):
            rows.append({k: 100 * (e[k] - a[k]) / abs(a[k]) if a[k] else float("nan") for k in ("apex_z_m", "apex_dx_mps")})
        out[eng] = rows
    return out


def run(p: Params, n: int, out: Path, swing: float | None = None, overwrite: bool = False,
        search: bool = False, swing_guess: float | None = None) -> dict[str, Any]:
    """The whole command; outputs appear in ``out`` only when complete. ``swing_guess``: a swing
    time [s] the solve tries first (a named gait's)."""
    from leglab.stride import gait
    from validate.stride.engines import engine_run

    start = time.perf_counter()
    # Everything is computed before the output folder is touched (bad input writes nothing).
    if swing is None:
        g = gait.find_gait(p, search=search, swing_guess=swing_guess)
    else:
        g = gait.evaluate(p, np.array([p.plan.phi0_deg, p.plan.dphi0, swing]))
    theta = np.array([g.theta[k] for k in gait.NAMES])
    pd, sw = gait.design_params(p.replace(plan=g.plan), theta)
    ref = Reference(pd, sw)
    phi, dphi = float(np.deg2rad(theta[0])), float(theta[1])
    recs, note = analytic_strides(pd, ref, n, phi, dphi)
    servo_recs, servo_note = analytic_strides(pd, ref, n, phi, dphi, servo=(pd.sim.kp, pd.sim.kv))
    nudged, _ = analytic_strides(pd, ref, n, phi, dphi + NUDGE_RADPS, servo=(pd.sim.kp, pd.sim.kv))
    t_end = (n + TAIL_PERIODS) * ref.period
    engines = {name: engine_run(name, pd, ref, phi, dphi, t_end, n) for name in ("mujoco", "drake")}
    routes = {"analytic": route_strides(recs, ref, n), "analytic_servo": route_strides(servo_recs, ref, n),
              **{k: v["strides"] for k, v in engines.items()}}
    summary = gait.gait_summary(g)
    result = {
        "schema": 1, "parameters": pd.to_dict(), "design": {**summary["design"], **g.theta}, "period_s": ref.period,
        "fixed_point": summary["fixed_point"], "residual": summary["residual"], "periodic": summary["periodic"],
        "error": summary["error"], "eigenvalues": summary["eigenvalues"], "stable": summary["stable"],
        "binding": summary["binding"],
        "search": {"nfev": summary["nfev"], "ranges": summary["ranges"], "message": summary["message"]},
        "strides": routes, "impacts": [r.impact for r in recs],
        "friction_ratio_max": [r.max_friction_ratio for r in recs],
        "comparison_pct": compare(routes), "comparison_pct_servo": compare(routes, "analytic_servo"),
        "sensitivity": sensitivity(routes["analytic_servo"], route_strides(nudged, ref, n)),
        "parts_at_stride": {f"{eng}_vs_{base}": parts_at(routes[base], routes[eng]) for base in ("analytic", "analytic_servo")
                            for eng in ("mujoco", "drake")} | {"drake_vs_mujoco": parts_at(routes["mujoco"], routes["drake"])},
        "notes": {"analytic": note, "analytic_servo": servo_note, **{k: v["note"] for k, v in engines.items()}},
        "engine_settings": {"mujoco": {"timestep_s": min(pd.sim.timestep, MUJOCO_STRIDE_TIMESTEP), "ground": pd.sim.contact_model,
                                       "kp": pd.sim.kp, "kv": pd.sim.kv},
                            "drake": {"time_step_s": pd.drake.time_step, "approximation": pd.drake.approximation,
                                      "kp": pd.sim.kp, "kv": pd.sim.kv}},
        "routes": {"analytic": "leglab.contact.reference's physics, ideal servos (the plan's motors)",
                   "analytic_servo": "the same physics with the engines' servo law (kp, kv, the planned stance's "
                                     "torques as feed-forward faded over the swing's first 20 ms)",
                   "mujoco": "MuJoCo open-loop, slides ground", "drake": "Drake open-loop, point contact"},
        "units": "SI: m, m/s, s, N, rad; apex = the whole leg's COM in flight; comparison_pct = 100 (engine - leglab) / "
                 "|leglab| against analytic, comparison_pct_servo against analytic_servo",
    }
    timing = {"elapsed_s": time.perf_counter() - start,
              "engine_elapsed_s": {k: v["series"]["elapsed_s"] for k, v in engines.items()}}
    with staged_output(out, "validate stride", overwrite) as stage:
        write_json(stage / "stride.json", result)  # the same inputs give the same file
        write_json(stage / "timing.json", timing)
        (stage / "config.toml").write_text(to_toml(pd))
        from validate.stride.figures import write_figures, write_recording

        series = {"analytic": concat([r.traj["series"] for r in recs]),
                  "analytic_servo": concat([r.traj["series"] for r in servo_recs]),
                  **{k: v["series"] for k, v in engines.items()}}
        write_figures(stage, pd, ref, series, routes)
        write_recording(stage / "stride.rrd", pd, ref, recs, engines)
    return {**result, **timing}


def main(args: argparse.Namespace) -> int:
    check_args(args)
    named = GAITS[args.gait] if args.gait else None
    params = load_params(args.config, args.sets, base=named[0] if named else None)
    from leglab.outputs import check_out_dir
    from validate.__main__ import _default_out

    out = Path(args.out) if args.out is not None else _default_out("stride")
    check_out_dir(out, "validate stride", args.overwrite)  # before the computations, not after
    res = run(params, args.strides, out, args.swing, args.overwrite, args.search, named[1] if named else None)
    fp = res["fixed_point"]
    print(f"gait: {'periodic' if res['periodic'] else 'NO fixed point'} (residual {res['residual']:.3g}); "
          f"design phi0 {res['design']['phi0_deg']:.4g} deg, dphi0 {res['design']['dphi0_radps']:.4g} rad/s, "
          f"swing {fp['swing_s']:.4g} s")
    for b in res["binding"]:
        print(f"  binding: {b}")
    for name, rows in res["strides"].items():
        print(f"{name:<14} {len(rows)} strides" + (f"  ({res['notes'][name]})" if res["notes"][name] else ""))
    parts = ", ".join(f"{k} {v['stride']} ({v['why']})" if v else f"{k} -" for k, v in res["parts_at_stride"].items())
    print(f"first stride where the routes part (> {PARTED_PCT} % in apex height or speed): {parts}; leglab from "
          f"itself after a {NUDGE_RADPS} rad/s nudge: {res['sensitivity']['parts_at']}")
    print(f"wrote {out}/ (stride.json, timing.json, stride_states.png, stride_grf.png, stride.rrd, config.toml)")
    return 0
