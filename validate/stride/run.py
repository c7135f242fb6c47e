"""The computation of ``python -m validate stride`` and its outputs: the gait planned
(:mod:`leglab.stride.gait`), then n strides open-loop in leglab (ideal servos and the engines' servo
law), MuJoCo and Drake on frictional ground, compared; stride.json, timing.json, config.toml, the
figures and stride.rrd written (:mod:`validate.stride.cli` documents stride.json).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from leglab.model.params import Params, to_toml
from leglab.outputs import staged_output, write_json
from leglab.stride import gait
from leglab.stride.stride import Reference
from validate.stride.engines import MUJOCO_STRIDE_TIMESTEP, engine_run
from validate.stride.figures import analytic_series, write_figures
from validate.stride.recording import write_recording
from validate.stride.routes import (
    NUDGE_RADPS,
    analytic_strides,
    compare,
    parts_at,
    route_series,
    route_strides,
    run_limits,
    sensitivity,
)


def run(p: Params, n: int, out: Path, swing: float | None = None, overwrite: bool = False,
        search: bool = False, swing_guess: float | None = None, progress: bool = False) -> dict[str, Any]:
    """The gait, n strides of every route and their comparison, written to ``out`` (the outputs appear
    only when complete); returns stride.json's document with the timings. ``swing``: skip the search
    and run the design's plan.phi0_deg, plan.dphi0 with this swing time [s]; ``swing_guess``: a swing
    time [s] the solve tries first (a named gait's); ``progress``: a bar over the steps (on stderr)."""
    start = time.perf_counter()
    bar = tqdm(total=7, desc="validate stride", unit="step", disable=not progress,
               bar_format="{desc}: {n}/{total} {bar} {elapsed}{postfix}")
    bar.set_postfix_str("the periodic gait (the stride map's fixed point)")
    # Everything is computed before the output folder is touched (bad input writes nothing).
    if swing is None:
        g = gait.find_gait(p, search=search, swing_guess=swing_guess)
    else:
        g = gait.evaluate(p, np.array([p.plan.phi0_deg, p.plan.dphi0, swing]))
    theta = np.array([g.theta[k] for k in gait.NAMES])
    pd, sw = gait.design_params(p.replace(plan=g.plan), theta)
    ref = Reference(pd, sw)
    phi, dphi = float(np.deg2rad(theta[0])), float(theta[1])
    bar.update()
    bar.set_postfix_str(f"leglab, {n} strides, ideal servos")
    recs, note = analytic_strides(pd, ref, n, phi, dphi)
    bar.update()
    bar.set_postfix_str(f"leglab, {n} strides, the engines' servo law")
    servo_recs, servo_note = analytic_strides(pd, ref, n, phi, dphi, servo=(pd.sim.kp, pd.sim.kv))
    bar.update()
    bar.set_postfix_str(f"leglab, {n} strides, nudged by {NUDGE_RADPS:g} rad/s")
    nudged, _ = analytic_strides(pd, ref, n, phi, dphi + NUDGE_RADPS, servo=(pd.sim.kp, pd.sim.kv))
    bar.update()
    engines = {}
    for name in ("mujoco", "drake"):
        bar.set_postfix_str(f"{'MuJoCo' if name == 'mujoco' else 'Drake'}, {n} strides")
        engines[name] = engine_run(name, pd, ref, phi, dphi, n)
        bar.update()
    routes = {"analytic": route_strides(recs, ref, n, pd), "analytic_servo": route_strides(servo_recs, ref, n, pd),
              **{k: v["strides"] for k, v in engines.items()}}
    summary = gait.gait_summary(g)
    lims = run_limits(pd, ref, routes)  # never silently outside the leg's limits: named in binding
    result = {
        "schema": 1, "parameters": pd.to_dict(), "design": {**summary["design"], **g.theta}, "period_s": ref.period,
        "fixed_point": summary["fixed_point"], "residual": summary["residual"], "periodic": summary["periodic"],
        "error": summary["error"], "eigenvalues": summary["eigenvalues"], "stable": summary["stable"],
        "binding": summary["binding"] + lims["binding"], "limits": lims["margins"],
        "search": {"nfev": summary["nfev"], "ranges": summary["ranges"], "message": summary["message"]},
        "strides": routes, "impacts": [r.impact for r in recs],
        "friction_ratio_max": [r.max_friction_ratio for r in recs],
        "comparison_pct": compare(routes), "comparison_pct_servo": compare(routes, "analytic_servo"),
        "sensitivity": sensitivity(routes["analytic_servo"], route_strides(nudged, ref, n)),
        "parts_at_stride": {f"{eng}_vs_{base}": parts_at(routes[base], routes[eng]) for base in ("analytic", "analytic_servo")
                            for eng in ("mujoco", "drake")} | {"drake_vs_mujoco": parts_at(routes["mujoco"], routes["drake"])},
        "notes": {"analytic": note, "analytic_servo": servo_note, **{k: v["note"] for k, v in engines.items()}},
        "engine_settings": {"mujoco": {"timestep_s": min(pd.sim.timestep, MUJOCO_STRIDE_TIMESTEP), "ground": pd.sim.contact_model,
                                       "friction_bound": pd.sim.friction_bound,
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
        series = {"analytic": route_series(recs), "analytic_servo": route_series(servo_recs),
                  **{k: v["series"] for k, v in engines.items()}}
        bar.set_postfix_str("stride_states.png, stride_grf.png, stride.rrd")
        write_figures(stage, pd, ref, series, routes)
        legs = {"analytic": analytic_series(pd, ref, recs), **{k: v["series"] for k, v in engines.items()}}
        write_recording(stage / "stride.rrd", series, legs, routes, pd.body_weight)
        bar.update()
    bar.close()
    return {**result, **timing}
