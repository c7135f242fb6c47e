"""``python -m validate.studies.contact [--out DIR] [--quick]``: MuJoCo on frictional ground vs the analytic reference.

Every row replays one plan forward in MuJoCo on frictional ground (ground = "contact") with one
setting changed from the defaults, and compares it with :func:`leglab.contact.reference.simulate` (the
plan's stick/slide/lift-off physics, ideal servos) on the same samples, by the metrics of
the contact judge :mod:`validate.judge.contact` (the validation run's; after the first 5 ms). Settings: the contact model
(``slides``: the toe's root slides, the default; ``geom``: MuJoCo's toe-sphere/floor contact),
and for each its cone, impratio, noslip iterations, solref / damping ratio, solimp, toe geometry
and radius, timestep, solver iterations and tolerance, servo gains. A diverged run is a row too.

Outputs (staged, nothing written on error): ``contact_study.md`` (the tables of models/README.md),
``contact_study.json`` (every metric), ``contact_study.png`` (the default plan's Fn and toe x).
Default --out: artifacts/contact_study-<UTC>.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from leglab.cli import guarded, plain, run_process
from leglab.contact import reference as contact
from leglab.errors import SimulationError
from leglab.model.params import Params, load_params
from leglab.outputs import check_out_dir, staged_output, write_json
from leglab.stance.planner import plan_stance
from validate.judge.contact import bounds_met, floor_ok, judge_engine
from validate.judge.contact_metrics import reference_metrics
from validate.judge.tolerances import CONTACT_EVENTS, CONTACT_REFERENCE_SETTLE, CONTACT_SIGNALS, MAX_STEPS_OFF_FLOOR
from validate.mujoco import replay, slides_ground
from validate.out_dirs import default_out

# name -> (what it shows, --set overrides of the plan)
PLANS: dict[str, tuple[str, list[str]]] = {
    "default": ("slides 5.7 mm, sticks at 41 ms", []),
    "sticks": ("mu_s = 0.8 meets the plan's friction demand", ["plan.mu_s=0.8"]),
    "further": ("phi10 42 deg, dphi10 -0.4 rad/s: slides 12 mm, lifts off", ["plan.phi10_deg=42", "plan.dphi10=-0.4"]),
    "long": ("te = 0.2832 s: lifts off near the end", ["plan.te=0.2832"]),
    "printed": ("the printed formulation's plan", ["plan.formulation=printed"]),
    "printed_long": ("the printed plan with te = 0.2832 s (diverged with the stock contact)",
                     ["plan.formulation=printed", "plan.te=0.2832"]),
}
GEOM = ["sim.contact_model=geom"]
# label -> --set overrides of the settings (the defaults first)
SETTINGS: dict[str, list[str]] = {
    "slides (default)": [],
    "slides, solref 1e-3": ["sim.contact_solref=1e-3"],
    "slides, dampratio 0.5": ["sim.contact_dampratio=0.5"],
    "slides, solimp 0.99": ["sim.contact_solimp=0.99"],
    "slides, solver 10 it, tol 1e-6": ["sim.solver_iterations=10", "sim.solver_tolerance=1e-6"],
    "slides, dt 1e-4": ["sim.timestep=1e-4"],
    "slides, dt 1e-4, kp 1e5, kv 50": ["sim.timestep=1e-4", "sim.kp=1e5", "sim.kv=50"],
    "slides, dt 5e-5, kp 2e5, kv 100": ["sim.timestep=5e-5", "sim.kp=2e5", "sim.kv=100"],
    "slides, Fn lagged (no prediction)": ["@no_prediction"],
    "slides, bound held 2 steps": ["sim.friction_update_steps=2"],
    "slides, bound solved in the step": ["sim.friction_bound=solved"],
    "geom (stock contact)": GEOM,
    "geom, pyramidal": GEOM + ["sim.cone=pyramidal"],
    "geom, impratio 100": GEOM + ["sim.impratio=100"],
    "geom, noslip 50": GEOM + ["sim.noslip_iterations=50"],
    "geom, solref 2e-3": GEOM + ["sim.contact_solref=2e-3"],
    "geom, dampratio 0.5": GEOM + ["sim.contact_dampratio=0.5"],
    "geom, solimp 0.99": GEOM + ["sim.contact_solimp=0.99"],
    "geom, toe 2 mm": GEOM + ["sim.toe_radius=2e-3"],
    "geom, box toe 1 mm": GEOM + ["sim.toe_geom=box", "sim.toe_radius=1e-3"],
    "geom, dt 1e-4": GEOM + ["sim.timestep=1e-4"],
    "geom, solver 10 it, tol 1e-6": GEOM + ["sim.solver_iterations=10", "sim.solver_tolerance=1e-6"],
}
QUICK_PLANS = ("default", "sticks", "further", "long")
QUICK_SETTINGS = ("slides (default)", "slides, dt 1e-4", "slides, Fn lagged (no prediction)", "slides, bound solved in the step",
                  "geom (stock contact)", "geom, pyramidal", "geom, impratio 100", "geom, noslip 50", "geom, toe 2 mm")
TRANSITION_WINDOW = 3e-3  # [s] the "max away from transitions" column leaves out +-3 ms around each
METRICS = ("slip_onset_s", "slip_end_s", "slip_final_m", "liftoff_s", "Ff_rms_bw", "Ff_max_bw", "Fn_rms_bw",
           "Fn_max_bw", "steps_off_floor")
# The judge's bounds as contact_study.json lists them (the numbers live in validate/judge/tolerances.py).
TARGETS = {"slip_onset_s": CONTACT_EVENTS["slip_onset_s"][0], "slip_end_s": CONTACT_EVENTS["slip_end_s"][0],
           "slip_final_rel": CONTACT_EVENTS["slip_final_m"][1], "slip_final_abs_m": CONTACT_EVENTS["slip_final_m"][0],
           "liftoff_s": CONTACT_EVENTS["liftoff_s"][0], "rms_bw": CONTACT_SIGNALS["Fn"][0],
           "max_bw": CONTACT_SIGNALS["Fn"][1], "steps_off_floor": MAX_STEPS_OFF_FLOOR}


_CACHE: dict[tuple, tuple] = {}
_SERVO_CACHE: dict[tuple, object] = {}
_SERVO_KEYS = ("sim.timestep", "sim.kp", "sim.kv")


def _servo_reference(p, plan_sets: list[str], stance):
    """The reference with the engines' servo law instead of ideal servos (PD kp, kv plus the
    plan's inverse-dynamics feed-forward: ``leglab.contact.reference.simulate(..., servo=(kp, kv))``)."""
    key = (tuple(plan_sets), p.sim.timestep, p.sim.kp, p.sim.kv)
    if key not in _SERVO_CACHE:
        _SERVO_CACHE[key] = contact.simulate(p, stance, t_eval=replay.sim_times(p), servo=(p.sim.kp, p.sim.kv))
    return _SERVO_CACHE[key]


def _plan_and_reference(p, plan_sets: list[str]):
    """The plan on the replay's samples and its analytic contact reference (cached: settings
    other than the timestep change neither)."""
    key = (tuple(plan_sets), p.sim.timestep)
    if key not in _CACHE:
        t = replay.sim_times(p)
        stance = plan_stance(p, t_eval=t)
        _CACHE[key] = (stance, contact.simulate(p, stance, t_eval=t))
    return _CACHE[key]


def _away_from_transitions(ref, out, bw: float) -> float:
    """Max |Fn error| [BW] over the compared window, +-TRANSITION_WINDOW around the reference's
    transitions left out: what is left when the GRF's jumps (ideal servos) are not counted."""
    t = np.asarray(out["t"])
    lift = [tt for tt, a, b in ref.transitions if b == "flight"]
    w = (t >= CONTACT_REFERENCE_SETTLE) & (t <= (lift[0] if lift else t[-1]))
    for tt, _, _ in ref.transitions:
        w &= np.abs(t - tt) > TRANSITION_WINDOW
    err = np.abs(np.asarray(out["Fn"]) - ref.Fn)[w] / bw
    return float(err.max()) if err.size else 0.0


def targets(p: Params, ref: contact.ContactResult, out: dict[str, np.ndarray]) -> dict[str, Any]:
    """One MuJoCo run (forward_replay's outputs on the reference's samples) judged against ``ref`` by
    :func:`validate.judge.contact.judge_engine`, as the study's columns: each entry {"value", "pass"} (slip
    onset, end, lift-off and final slip: |MuJoCo - reference|; Ff, Fn: RMS and max error in body weights,
    "-" when no sample is left to compare; steps off the floor), ``all_pass`` over them, and the two
    figure sets ``reference``, ``engine``. The stance ends at the last sample."""
    t = np.asarray(out["t"])
    te = float(t[-1])
    ref_figures = reference_metrics(ref, te)
    verdict = judge_engine(p, t, ref, ref_figures, out, te)
    res: dict[str, Any] = {"reference": ref_figures, "engine": verdict["contact"]}
    for key in ("slip_onset_s", "slip_end_s", "liftoff_s", "slip_final_m"):
        event = verdict["events"][key]
        res[key] = {"value": event.get("abs_err"), "pass": event["pass"]}
    for name in ("Ff", "Fn"):
        s = verdict["signals"][name]
        if not s["n_samples"]:  # the toe left the floor before the settle time: the events judge alone
            res[f"{name}_rms_bw"] = res[f"{name}_max_bw"] = {"value": None, "pass": s["pass"]}
            continue
        met = bounds_met(s["max_abs_err"], s["rms_err"], s["scale"], s["tol_rms_rel"], s["tol_abs"])
        res[f"{name}_rms_bw"] = {"value": s["rms_rel_err"], "pass": met["rms"]}
        res[f"{name}_max_bw"] = {"value": s["max_rel_err"], "pass": met["max"]}
    res["steps_off_floor"] = {"value": verdict["contact"]["steps_off_floor"], "pass": floor_ok(verdict["contact"])}
    res["all_pass"] = all(v["pass"] for v in res.values() if isinstance(v, dict) and "pass" in v)
    return res


def run_one(plan_sets: list[str], setting: list[str]) -> dict[str, Any]:
    """One plan x setting: :func:`targets` against the ideal-servo reference (and, with the default
    servos, against the PD-servo reference too), or the error."""
    flags = [s for s in setting if s.startswith("@")]
    p = load_params(sets=plan_sets + [s for s in setting if not s.startswith("@")])
    stance, ref = _plan_and_reference(p, plan_sets)
    saved = slides_ground.PREDICT
    slides_ground.PREDICT = "@no_prediction" not in flags
    t0 = time.perf_counter()
    try:
        out = replay.forward_replay(p, stance, "contact")
    except SimulationError as exc:
        return {"status": f"diverged: {exc}"[:90], "reference": reference_metrics(ref, p.plan.te)}
    finally:
        slides_ground.PREDICT = saved
    bw = p.body_weight
    res = targets(p, ref, out)
    res["status"] = "ok"
    res["Fn_max_away_bw"] = _away_from_transitions(ref, out, bw)
    if not any(s.split("=")[0] in _SERVO_KEYS for s in setting):  # the default servos: vs their reference too
        sref = _servo_reference(p, plan_sets, stance)
        res["vs_servo_reference"] = {k: v for k, v in targets(p, sref, out).items() if k not in ("reference", "engine")}
    res["replay_s"] = time.perf_counter() - t0
    res["run"] = {k: out[k] for k in ("t", "Fn", "Ff", "toe_dx", "contact")}
    res["ref"] = {"t": ref.t, "Fn": ref.Fn, "Ff": ref.Ff, "toe_x": ref.toe_x}
    return res


def _fmt(entry: dict, scale: float, digits: int) -> str:
    v = entry["value"]
    cell = "-" if v is None else f"{v * scale:.{digits}f}"
    return cell if entry["pass"] else f"**{cell}**"


def table(name: str, rows: dict[str, dict]) -> str:
    """One plan's markdown table; a bold cell misses its target."""
    head = ("| setting | onset [ms] | end [ms] | final [mm] | lift-off [ms] | Ff rms | Ff max | Fn rms | Fn max | "
            "Fn max, +-3 ms of transitions out | off floor [steps] | vs PD-servo reference: Ff rms / max, Fn rms / max |")
    lines = [f"### {name}: {PLANS[name][0]} (`{' '.join('--set ' + s for s in PLANS[name][1]) or 'defaults'}`)", "",
             "Differences MuJoCo - reference after 5 ms (forces in % of body weight).", "", head, "|---" * 12 + "|"]
    for label, r in rows.items():
        if r["status"] != "ok":
            lines.append(f"| {label} | {r['status']} |" + " |" * 10)
            continue
        cells = [_fmt(r["slip_onset_s"], 1e3, 2), _fmt(r["slip_end_s"], 1e3, 2), _fmt(r["slip_final_m"], 1e3, 3),
                 _fmt(r["liftoff_s"], 1e3, 2)] + [_fmt(r[k], 100, 2) for k in ("Ff_rms_bw", "Ff_max_bw", "Fn_rms_bw", "Fn_max_bw")]
        cells += [f"{100 * r['Fn_max_away_bw']:.2f}", _fmt(r["steps_off_floor"], 1, 0)]
        sv = r.get("vs_servo_reference")
        cells.append(" / ".join(_fmt(sv[k], 100, 2) for k in ("Ff_rms_bw", "Ff_max_bw", "Fn_rms_bw", "Fn_max_bw"))
                     if sv else "n/a (other servos)")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    ref = next(iter(rows.values()))["reference"]
    fmt = lambda v, s=1e3: "none" if v is None else f"{v * s:.2f}"  # noqa: E731
    lines += ["", f"Reference: onset {fmt(ref['slip_onset_s'])} ms, end {fmt(ref['slip_end_s'])} ms, "
                  f"final {fmt(ref['slip_final_m'])} mm, lift-off {fmt(ref['liftoff_s'])} ms, "
                  f"max Fn {fmt(ref['max_Fn_N'], 1)} N, max |Ff| {fmt(ref['max_abs_Ff_N'], 1)} N.", ""]
    return "\n".join(lines)


def figure(path: Path, rows: dict[str, dict]) -> None:
    """Fn(t) and toe x(t): the reference, the slides model and the stock contact (default plan)."""
    import matplotlib  # lazy: seconds of start-up, paid only when drawing

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    first = next(r for r in rows.values() if r["status"] == "ok")
    ax[0].plot(first["ref"]["t"], first["ref"]["Fn"], "k", lw=2, label="reference")
    ax[1].plot(first["ref"]["t"], 1e3 * (first["ref"]["toe_x"] - first["ref"]["toe_x"][0]), "k", lw=2, label="reference")
    for label in ("slides (default)", "geom (stock contact)"):
        r = rows.get(label)
        if r is None or r["status"] != "ok":
            continue
        ax[0].plot(r["run"]["t"], r["run"]["Fn"], lw=1, label=f"MuJoCo {label}")
        ax[1].plot(r["run"]["t"], 1e3 * (r["run"]["toe_dx"] - r["run"]["toe_dx"][0]), lw=1, label=f"MuJoCo {label}")
    ax[0].set_ylabel("Fn [N]")
    ax[1].set_ylabel("toe x [mm]")
    ax[1].set_xlabel("t [s]")
    ax[0].set_xlim(0, 0.08)
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    ax[0].set_title("default consistent plan on frictional ground (mu_s = 0.6)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def study(plans, settings) -> dict[str, dict[str, dict]]:
    """Every plan x setting (progress dots on stderr)."""
    out: dict[str, dict[str, dict]] = {}
    for name in plans:
        out[name] = {}
        for label in settings:
            out[name][label] = run_one(PLANS[name][1], SETTINGS[label])
            print(".", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    return out


def _summary(res: dict[str, dict[str, dict]]) -> dict[str, Any]:
    keep = METRICS + ("Fn_max_away_bw", "vs_servo_reference", "reference", "engine", "all_pass", "status", "replay_s")
    return {n: {s: {k: r[k] for k in keep if k in r} for s, r in rows.items()} for n, rows in res.items()}


def _run(args: argparse.Namespace) -> int:
    out = args.out if args.out is not None else default_out("contact_study")
    plans = QUICK_PLANS if args.quick else tuple(PLANS)
    settings = QUICK_SETTINGS if args.quick else tuple(SETTINGS)
    load_params()  # fail early on a broken default set
    check_out_dir(out, COMMAND, args.overwrite)  # before minutes of work, not after
    t0 = time.perf_counter()
    res = study(plans, settings)
    cmd = "python -m validate.studies.contact" + (" --quick" if args.quick else "")
    md = ["# MuJoCo on frictional ground vs the analytic contact reference", "",
          f"Command: `{cmd}` ({time.perf_counter() - t0:.0f} s). Targets: onset 1 ms, end 2 ms, final 5 % or "
          "0.2 mm, lift-off 2 ms, Ff/Fn 3 % BW RMS and 10 % BW max, 0 steps off the floor while the reference "
          "presses > 5 % BW; **bold** misses its target. '-' = both agree there is none. The reference has ideal "
          "servos; the last column compares with the reference run with the engines' servo law instead "
          "(PD kp, kv + feed-forward; only for rows with the default servos and timestep).", ""]
    md += [table(name, rows) for name, rows in res.items()]
    with staged_output(out, COMMAND, args.overwrite) as stage:
        (stage / "contact_study.md").write_text("\n".join(md) + "\n")
        write_json(stage / "contact_study.json", {"command": cmd, "targets": TARGETS, "plans": {
            n: {"what": PLANS[n][0], "sets": PLANS[n][1]} for n in plans}, "settings": {s: SETTINGS[s] for s in settings},
            "results": _summary(res)})
        figure(stage / "contact_study.png", res.get("default", next(iter(res.values()))))
    print("\n".join(md))
    print(f"wrote {out}/contact_study.md, .json, .png", file=sys.stderr)
    return 0


COMMAND = "validate.studies.contact"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate.studies.contact", description=plain(__doc__.split("\n")[0]))
    parser.add_argument("--out", metavar="DIR", help="output folder (default artifacts/contact_study-<UTC>)")
    parser.add_argument("--overwrite", action="store_true", help="replace the contents of a non-empty --out")
    parser.add_argument("--quick", action="store_true", help="4 plans x 9 settings")
    return parser


def main(argv: list[str] | None = None) -> int:
    return guarded(_run, build_parser().parse_args(argv))


if __name__ == "__main__":
    run_process(main)
