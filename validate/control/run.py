"""The computation of ``python -m validate control`` and its outputs: the gait's linearised map in
leglab (:mod:`leglab.stride.control`), the three controllers (open loop, the variable stiffness
with the swing, the swing alone with the stiffness held), and every (disturbance, controller,
route) run of n strides: leglab's map, MuJoCo, Drake. Jobs run on :func:`validate.executors.run_jobs`;
each is a pure function of its inputs, so the numbers do not depend on the worker count.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from leglab.errors import ConfigError
from leglab.model.params import Params, load_params, to_toml
from leglab.outputs import staged_output, write_json
from leglab.stance.planner import Stance
from leglab.stride import control, gait, servo_gait, servo_plant
from leglab.stride.disturbances import Disturbance
from leglab.stride.stride import PreImpact, Reference
from validate.control import engine_run, recovery
from validate.control.figures import write_figures
from validate.control.recording import write_recording
from validate.control.routes import ANALYTIC_ROUTES, IDEAL_SERVO_ROUTES
from validate.executors import run_jobs
from validate.judge.tolerances import RECOVERED_PCT


def nominal(p: Params, swing: float) -> dict[str, Any]:
    """The gait's design, reference, fixed point and its stride (the disturbances' kick time: the
    COM's apex in its flight), and its touch-down state as read with ideal servos (y_star) and with the
    engines' servo law (y_star_servo: :func:`leglab.stride.control.servo_reading`)."""
    theta = np.array([p.plan.phi0_deg, p.plan.dphi0, swing])
    pd, sw = gait.design_params(p, theta)
    ref = Reference(pd, sw)
    rec, _ = gait.one_stride(pd, theta)
    err = gait.error(rec, ref, theta)
    t_kick = float(rec.traj["t_flight"][int(np.argmax(rec.traj["com_z_flight"]))])
    x_star = np.array([0.0, np.deg2rad(theta[0]), theta[1]])
    delay = pd.control.read_delay_s
    return {"p": pd, "ref": ref, "x_star": x_star, "y_star": control.measure(pd, ref, x_star, delay),
            "y_star_servo": control.servo_reading(pd, ref, x_star, delay, (pd.sim.kp, pd.sim.kv)),
            "u_star": np.array([1.0, sw, pd.stride.retract_deg]), "residual": float(np.linalg.norm(err / gait.SCALE)),
            "gait": {"apex_z_m": rec.apex_z_m, "apex_dx_mps": rec.apex_dx_mps}, "t_kick_s": t_kick}


def finite_servo_controllers(p: Params, stance: Stance, nom: dict[str, Any], ctls: dict[str, control.Controller],
                             routes: tuple[str, ...], orbit: tuple[list[float], float] | None
                             ) -> tuple[dict[str, control.Controller], dict[str, Any] | None]:
    """The controllers of the routes with finite servos and the servo law's design (None: not made). With
    control.plant = 'ideal' they are leglab's with the gait's reading as control.reference_reading says (the same
    gain); with 'servo', :func:`leglab.stride.servo_plant.design`'s at control.operating_point: the named gait's
    stored ``orbit`` (z, swing time [s]), regulating its apex, or one landing from the gait, regulating the gait's."""
    if p.control.plant == "servo" and any(r not in IDEAL_SERVO_ROUTES for r in routes):
        servo = (p.sim.kp, p.sim.kv)
        if p.control.operating_point == "orbit":
            if orbit is None:
                raise ConfigError("control.operating_point = 'orbit': the gait has no stored orbit on the servo law's map "
                                  "(SERVO_GAITS); allowed: a gait with one, or control.operating_point = 'one_landing'")
            op = servo_gait.orbit(p, stance, nom["u_star"], *orbit, servo)
            apex = op.apex
        else:
            op = servo_plant.one_landing(p, stance, nom["x_star"], nom["u_star"], servo)
            apex = np.array([nom["gait"]["apex_z_m"], nom["gait"]["apex_dx_mps"]])
        return servo_plant.design(p, stance, op, nom["x_star"], control.input_bounds(p, op.u), apex)
    y_finite = nom["y_star_servo"] if p.control.reference_reading == "servo" else nom["y_star"]
    return {m: dataclasses.replace(c, y_star=y_finite) for m, c in ctls.items()}, None


def landing(p: Params, stance: Stance, ctl: control.Controller) -> PreImpact | None:
    """The state before the impact that lands a run on ctl.start (an orbit's post-impact state), where the engines
    start: the closing touch-down of the servo law's stride from it (an orbit: that stride lands on it again);
    None without a start (the engines then start at the gait's touch-down, at rest)."""
    if ctl.start is None:
        return None
    return servo_gait.landing(p, stance, ctl.start, ctl.u_star, (p.sim.kp, p.sim.kv))


def target(ctl: control.Controller, gait_apex: dict[str, float]) -> dict[str, float]:
    """The apex (height [m], speed [m/s]) a run's recovery is measured against: the one its controller regulates
    (the servo design's), else the gait's."""
    if ctl.apex_star is None:
        return dict(gait_apex)
    return {"apex_z_m": float(ctl.apex_star[0]), "apex_dx_mps": float(ctl.apex_star[1])}


def _job(job: tuple) -> dict[str, Any]:
    """One (disturbance, controller, route) run."""
    p_dict, stance, ctl, case, route, n, t_kick, apex_z, pre = job
    p = load_params(None, [], base=p_dict)  # Params travels as its dict (a Section does not pickle)
    if route in ANALYTIC_ROUTES:
        start = time.perf_counter()
        servo = (p.sim.kp, p.sim.kv) if route == "leglab_servo" else None
        return {**control.run_map(p, stance, ctl, case, n, t_kick, servo), "elapsed_s": time.perf_counter() - start}
    out = engine_run.run(route, p, stance, ctl, case, n, t_kick, apex_z, pre)
    del out["series"]  # the per-stride rows are made from it; the recording takes the thinned legs
    return out


def run(p: Params, swing: float, cases: list[Disturbance], n: int, routes: tuple[str, ...], out: Path, workers: int,
        overwrite: bool, command: str, progress: bool = True,
        orbit: tuple[list[float], float] | None = None) -> dict[str, Any]:
    """Everything ``python -m validate control`` computes, written to ``out`` when complete; ``orbit``: the gait's
    stored orbit on the servo law's map (SERVO_GAITS' z and swing time [s]; None: none)."""
    start = time.perf_counter()
    nom = nominal(p, swing)
    pd, stance = nom["p"], nom["ref"].stance
    a, b = control.linearise(pd, stance, nom["x_star"], nom["u_star"])
    bounds = control.input_bounds(pd, nom["u_star"])
    ctls = {m: control.design(m, nom["x_star"], nom["u_star"], a, b, bounds, nom["y_star"]) for m in control.MODES}
    finite, servo_design = finite_servo_controllers(pd, stance, nom, ctls, routes, orbit)
    pre = landing(pd, stance, finite["open"])  # every mode's start is the design's
    jobs = [(pd.to_dict(), stance, (ctls if r in IDEAL_SERVO_ROUTES else finite)[m], c, r, n, nom["t_kick_s"],
             nom["gait"]["apex_z_m"], pre) for c in cases for m in control.MODES for r in routes]
    results: dict[tuple[str, str, str], dict[str, Any]] = {}
    bar = tqdm(total=len(jobs), desc="validate control", unit="run", disable=not progress)

    def done(job, res):
        results[(job[3].name, job[2].mode, job[4])] = res

    info = run_jobs(_job, jobs, done, workers=workers, progress=bar.update,
                    weight=lambda job: 1, name=lambda job, i: f"{job[3].name}/{job[2].mode}/{job[4]}")
    bar.close()
    doc_cases = {}
    for c in cases:
        entry: dict[str, Any] = {"disturbance": c.to_dict(), "runs": {}}
        from_stride = 1 if c.kind == "servos" else c.stride
        for m in control.MODES:
            entry["runs"][m] = {}
            for r in routes:
                res, goal = results[(c.name, m, r)], target((ctls if r in IDEAL_SERVO_ROUTES else finite)[m], nom["gait"])
                entry["runs"][m][r] = {"summary": {**recovery.summary(res["strides"], res["fall"], goal, from_stride, n),
                                                   "target": goal},
                                       "strides": res["strides"], "deviation_pct": recovery.deviations(res["strides"], goal)}
        doc_cases[c.name] = entry
    result = {
        "schema": 1, "command": command, "strides": n, "routes": list(routes), "parameters": pd.to_dict(),
        "gait": {**nom["gait"], "residual": nom["residual"], "x_star": nom["x_star"].tolist(), "y_star": nom["y_star"].tolist(),
                 "y_star_servo": nom["y_star_servo"].tolist(),
                 "read_delay_s": pd.control.read_delay_s, "u_star": nom["u_star"].tolist(),
                 "kick_time_s": nom["t_kick_s"]},
        "linearisation": {"state": ["phase_s", "phi_rad", "dphi_radps"], "inputs": list(control.INPUTS), "A": a.tolist(),
                          "B": b.tolist(), "open_loop_eigenvalues": ctls["open"].info["closed_loop_eigenvalues"],
                          "x_steps": control.X_FD.tolist(), "u_steps": control.U_FD.tolist()},
        "controllers": {m: c.to_dict() for m, c in ctls.items()},
        "finite_servo_controllers": {m: c.to_dict() for m, c in finite.items()},
        "servo_design": servo_design,
        "cases": doc_cases,
        "totals": recovery.totals(doc_cases),
        "units": "SI: s, rad, rad/s, m, m/s; k_scale a factor, retract_deg in degrees; deviation_pct = 100 (route - gait) "
                 "/ |gait| of the apex height and forward speed",
    }
    route_s = {r: sum(res["elapsed_s"] for (_, _, rr), res in results.items() if rr == r) for r in routes}
    timing = {"elapsed_s": time.perf_counter() - start, "workers": info.workers, "route_run_s": route_s}
    with staged_output(out, "validate control", overwrite) as stage:
        write_json(stage / "control.json", result)
        write_json(stage / "timing.json", timing)
        (stage / "config.toml").write_text(to_toml(pd))
        (stage / "control.md").write_text(report(result))
        write_figures(stage, result)
        write_recording(stage / "control.rrd", results, cases, routes, nom["gait"])
    return {**result, **timing}


def report(doc: dict[str, Any]) -> str:
    """control.md: the outcome table, one row per disturbance and controller."""
    routes = doc["routes"]
    lines = [f"# validate control: {doc['strides']} strides", "", f"Command: `{doc['command']}`", "",
             (f"Gait: apex {doc['gait']['apex_z_m']:.4f} m, speed {doc['gait']['apex_dx_mps']:.4f} m/s (residual "
              f"{doc['gait']['residual']:.2g}). Recovered: every later stride within {RECOVERED_PCT:g} % of the run's "
              "target apex height and speed (the apex its controller regulates: the gait's unless said below; "
              "control.json summary.target); worst: the largest deviation from the disturbed stride on. A stride with no flight has "
              "no apex: it counts as outside the band, and worst skips it."), "",
             (f"Each route reads the touch-down state (phase, phi, phi', the motors' angles and rates; a design on ideal "
              "servos weighs the first three) "
              f"{1e3 * doc['gait']['read_delay_s']:g} ms "
              f"after the touch-down (control.read_delay_s). The gait's reading: phi' {doc['gait']['y_star'][2]:.4g} rad/s "
              f"with ideal servos, {doc['gait']['y_star_servo'][2]:.4g} rad/s with the engines' servo law (its motors ring "
              f"after a landing). {_finite_servo_sentence(doc)}"), "",
             "| disturbance | controller | " + " | ".join(f"{r}: recovered at / worst height, speed % / fall" for r in routes) + " |",
             "|---|---|" + "---|" * len(routes)]
    for name, entry in doc["cases"].items():
        for m, per_route in entry["runs"].items():
            cells = []
            for r in routes:
                s = per_route[r]["summary"]
                fall = f"fell at {s['fall']['stride']}" if s["fall"] else "-"
                rec = "-" if s["recovered_at"] is None else str(s["recovered_at"])
                cells.append(f"{rec} / {s['worst_pct']['apex_z_m']:.2f}, {s['worst_pct']['apex_dx_mps']:.2f} / {fall}")
            lines.append(f"| {name} | {m} | " + " | ".join(cells) + " |")
    lines += ["", "| controller | " + " | ".join(f"{r}: recovered / fell / runs" for r in routes) + " |",
              "|---|" + "---|" * len(routes)]
    for m, per_route in doc["totals"].items():
        lines.append(f"| {m} | " + " | ".join(
            f"{per_route[r]['recovered']} / {per_route[r]['falls']} / {per_route[r]['runs']}" for r in routes) + " |")
    return "\n".join(lines) + "\n"


def _finite_servo_sentence(doc: dict[str, Any]) -> str:
    """What control.md says the finite-servo routes' controller regulates."""
    design = doc["servo_design"]
    if design is None:
        return (f"The finite-servo routes regulate the {doc['parameters']['control']['reference_reading']} one with leglab's "
                "gain (control.reference_reading).")
    orbit = design["operating_point"] == "orbit"
    where = "the gait's periodic orbit on that map (SERVO_GAITS)" if orbit else "the state one landing from the gait gives"
    then = (" Those routes start at the orbit's landing, and their recovery is measured against the orbit's apex, "
            "not the gait's." if orbit else "")
    return ("The finite-servo routes' controller is designed on the servo law's own map (control.plant = servo) at "
            f"{where} (residual from a fixed point {design['operating_point_residual']:.3g}): it reads the motors too, "
            f"regulates the reading {_fmt(design['y_s'])} (control.json servo_design.state) and the apex "
            f"{_fmt(design['apex_regulated'])} (m, m/s), and sums the apex's relative errors (the integral).{then}")


def _fmt(v: list[float]) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"

