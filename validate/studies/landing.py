"""What MuJoCo and Drake do at a touch-down, against leglab's rigid plastic impact, from one pre-impact state.

Every row starts from the same state: the named gait's touch-down just before its impact, as leglab's stride from
the gait's fixed point has it (ideal servos; the angles, their rates and accelerations and the toe's velocity,
:class:`leglab.stride.stride.StrideRecord`'s ``impact``), at the reference's time of that touch-down, and runs
the stride that follows until its flight has landed. Rows:

- leglab, ideal servos: the rigid plastic impact that holds the motors' rates (:func:`leglab.contact.modes.impact`),
  then the gait's own next stride;
- leglab, servo law: the same rigid impact with the motors given no impulse, then the engines' servo law
  (PD + feed-forward, sim.kp, sim.kv, the torques saturated);
- MuJoCo and Drake through their own contact (:mod:`validate.control.legs`: the toe's velocity set, the four-bar
  loop and the level preloaded, the toe not pressed in), at their defaults and with one contact setting changed.

Per row: the ground's momentum over the first LANDING_WINDOW_S (with leglab's impulse), the toe's highest
rebound in the first REBOUND_WINDOW_S, the ankle's deflection and rate and motor 2's rate READ_AFTER_S after the
touch-down, and the stride's lift-off, touch-down, apex height and forward speed (one definition for every
row, :func:`validate.stride.periods.per_period`), each against leglab's servo-law row with the same servos and
against the ideal one. The numbers in models/README.md come from

    python -m validate.studies.landing
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from leglab.cli import add_config_args, guarded, plain, run_process
from leglab.contact import modes as hybrid
from leglab.errors import ConfigError, NoFlightError, PlanError, SimulationError
from leglab.model.defaults import GAITS
from leglab.model.params import Params, load_params, to_toml
from leglab.outputs import check_out_dir, staged_output, write_json
from leglab.stride import gait
from leglab.stride.control import MIN_STRIDE_FRACTION
from leglab.stride.stride import PreImpact, Reference, ground_series, stride
from validate.control.legs import LEGS
from validate.out_dirs import default_out
from validate.output.figure_style import new_figure, save
from validate.stride.engines import feedforward, stance_on
from validate.stride.periods import LANDING_WINDOW_S, LandingWatch, concat, landing_impulse, per_period

COMMAND = "validate.studies.landing"
REBOUND_WINDOW_S = 0.02  # [s] after the touch-down: the toe's rebound is looked for here (the stance lasts 0.23 s)
READ_AFTER_S = (1e-3, 5e-3)  # [s] after the touch-down: the ankle and the motors read here
TOUCHDOWN_OFF_S = 1e-4  # [s] the most the gait's touch-down may miss its period's end (its fixed point: 6e-9 s)
STIFF_SERVOS = ["sim.kp=1e6", "sim.kv=100", "sim.timestep=1e-5", "drake.time_step=1e-5"]


@dataclass(frozen=True)
class Row:
    """One row: the route (leglab, leglab_servo, mujoco, drake), the --set overrides on the gait, the servo group."""

    route: str
    sets: tuple[str, ...] = ()
    servos: str = "default"


ROWS = {
    "leglab, ideal servos": Row("leglab"),
    "leglab, servo law": Row("leglab_servo"),
    "MuJoCo": Row("mujoco"),
    "MuJoCo, friction bound solved": Row("mujoco", ("sim.friction_bound=solved",)),
    "MuJoCo, contact stiffer (solref 2e-4 s)": Row("mujoco", ("sim.contact_solref=2e-4",)),
    "MuJoCo, contact softer (solref 2e-3 s)": Row("mujoco", ("sim.contact_solref=2e-3",)),
    "Drake": Row("drake"),
    "Drake, contact stiffer (1e8 N/m)": Row("drake", ("drake.stiffness=1e8",)),
    "Drake, more dissipation (200 s/m)": Row("drake", ("drake.dissipation=200",)),
    "leglab, servo law, stiff servos": Row("leglab_servo", tuple(STIFF_SERVOS), "stiff"),
    "MuJoCo, stiff servos": Row("mujoco", tuple(STIFF_SERVOS), "stiff"),
    "Drake, stiff servos": Row("drake", tuple(STIFF_SERVOS), "stiff"),
}
QUICK_ROWS = ("leglab, ideal servos", "leglab, servo law", "MuJoCo", "Drake")


def pre_impact(p: Params, ref: Reference, phi: float, dphi: float) -> PreImpact:
    """The gait's closing touch-down before its impact, from leglab's stride (ideal servos) from its fixed
    point (phi [rad], phi' [rad/s] after the impact at t = 0), at the reference's time of that touch-down."""
    pre = PreImpact.closing(stride(p, ref, 0.0, phi, dphi), ref)
    late = pre.t0
    if abs(late) > TOUCHDOWN_OFF_S:  # the rows' strides are windows of the reference's periods
        raise ConfigError(f"the gait's touch-down comes {1e3 * late:.3g} ms from its period's end: the parameters "
                          "moved it off its fixed point; allowed: settings that keep it there (the engines' and the "
                          f"servos', within {1e3 * TOUCHDOWN_OFF_S:g} ms)")
    return pre


def leglab_row(p: Params, ref: Reference, pre: PreImpact, servo: tuple[float, float] | None) -> dict[str, Any]:
    """leglab's rigid plastic impact (ideal servos hold their rates; finite ones get no impulse), then the
    stride from it until its landing's window is covered: the series (t, Ff, Fn, toe, com, tau, speed, q, qd)
    and the impacts (t, (Px, Pz)) [N s]."""
    after, impulse, _ = hybrid.impact(p, pre.q, pre.v, ideal=servo is None)
    motors = (pre.q[0], pre.q[1], after[2], after[3]) if servo is not None else None
    # a rebound of the toe (finite servos) is a bounce of the stance, as the engines' strides count one
    rec = stride(p, ref, pre.t0, pre.q[2] - pre.q[0], after[4] - after[2], 0.0, after[0], servo=servo,
                 motors=motors, with_series=True, min_duration=MIN_STRIDE_FRACTION * ref.period)
    tail = ground_series(p, ref, rec.touchdown_s, rec.phi_td, rec.dphi_td, rec.toe_x_td, rec.toe_dx_td,
                         LANDING_WINDOW_S, servo, rec.motors_td if servo is not None else None)
    head = rec.traj["series"]
    series = concat([head, tail])
    series["q"], series["qd"] = head["q"], head["qd"]
    series["t_q"] = head["t"]
    return {"series": series, "impacts": [(pre.t0, impulse), (rec.touchdown_s, rec.impact["P_Ns"])], "note": ""}


def engine_row(engine: str, p: Params, ref: Reference, pre: PreImpact, n: int = 1) -> dict[str, Any]:
    """One engine from the pre-impact state (its servo loop and its own contact) until the n-th stride's flight
    has landed, capped at a period more: the series and a note when it stopped early."""
    leg = LEGS[engine](p)
    t = pre.t0 + np.arange(int(np.ceil((n + 1) * ref.period / leg.dt)) + 1) * leg.dt
    r = ref.arrays(t)
    motors = SimpleNamespace(q=r["q12"], qd=r["qd12"], qdd=r["qdd12"], k=r["k"])
    ff = feedforward(ref, leg.inverse(stance_on(ref, t)), t)
    leg.start(pre.q, pre.v[2:], pre.a[2:], 0.0, pre.v[:2], pre.a[:2])
    keep: dict[str, list] = {k: [] for k in ("t", "Ff", "Fn", "toe", "com", "tau", "speed", "q", "qd")}
    watch, note = LandingWatch(n * ref.period), ""
    try:
        for i in leg.steps(motors, ff, t):
            s = leg.read()
            keep["t"].append(float(t[i]))
            for k in ("Ff", "Fn", "toe", "com", "tau", "speed", "q", "qd"):
                keep[k].append(s[k])
            if watch.done(float(t[i]), float(s["toe"][1])):
                break
        else:
            note = f"the last stride's flight had not landed by the cap t = {t[-1]:.4g} s"
    except (SimulationError, RuntimeError) as exc:  # RuntimeError: Drake's discrete solver failed
        note = f"{engine} stopped: {str(exc).splitlines()[0]}"
    series = {k: np.asarray(v, float) for k, v in keep.items()}
    series["t_q"] = series["t"]
    return {"series": series, "impacts": [], "note": note}


def figures(series: dict[str, Any], impacts, pre: PreImpact, period: float) -> dict[str, Any]:
    """A row's landing and stride numbers (SI; the module docstring)."""
    t, toe = series["t"], series["toe"]
    first = landing_impulse(series, pre.t0, impacts)
    early = (t >= pre.t0) & (t <= pre.t0 + REBOUND_WINDOW_S)
    tq, q, qd = series["t_q"], np.asarray(series["q"]), np.asarray(series["qd"])
    reads = {}
    for d in READ_AFTER_S:
        at = pre.t0 + d
        row = [float(np.interp(at, tq, x, right=np.nan)) for x in (q[:, 2] - q[:, 0], qd[:, 2] - qd[:, 0], qd[:, 1])]
        reads[f"{1e3 * d:g}ms"] = dict(zip(("phi_rad", "dphi_radps", "dphi2_radps"), row))
    strides = per_period(series, period, 1, impacts)
    out = {"landing_impulse_Ns": first, "rebound_m": float(toe[early, 1].max()) if early.any() else float("nan"),
           "after": reads, "stride": strides[0] if strides else None}
    return out


def run_row(label: str, p: Params, ref: Reference, pre: PreImpact) -> dict[str, Any]:
    """One row of the study from the pre-impact state ``pre`` (its parameter set ``p``: the gait's with the
    row's engine or servo settings, which leave the reference and ``pre`` as they are)."""
    row = ROWS[label]
    start = time.perf_counter()
    try:
        if row.route in ("leglab", "leglab_servo"):
            res = leglab_row(p, ref, pre, None if row.route == "leglab" else (p.sim.kp, p.sim.kv))
        else:
            res = engine_row(row.route, p, ref, pre)
    except (NoFlightError, PlanError) as exc:  # a recorded result, not the end of the other rows
        return {"route": row.route, "sets": list(row.sets), "servos": row.servos, "note": str(exc), "stride": None}
    if len(res["series"]["t"]) < 2:  # an engine that stopped at its first step
        return {"route": row.route, "sets": list(row.sets), "servos": row.servos, "note": res["note"], "stride": None}
    return {"route": row.route, "sets": list(row.sets), "servos": row.servos, "note": res["note"],
            "run_s": time.perf_counter() - start, **figures(res["series"], res["impacts"], pre, ref.period),
            "_series": res["series"]}


def differences(rows: dict[str, dict[str, Any]]) -> None:
    """Each row's stride against leglab's servo-law row with the same servos (``vs_servo_law``) and against
    the ideal row (``vs_ideal``): apex height and speed [%, of the value compared with], lift-off and
    touch-down [ms]."""
    ideal = rows.get("leglab, ideal servos", {}).get("stride")
    servo = {r["servos"]: r.get("stride") for r in rows.values() if r["route"] == "leglab_servo"}
    for r in rows.values():
        mine = r.get("stride")
        for key, base in (("vs_servo_law", servo.get(r["servos"])), ("vs_ideal", ideal)):
            if mine is None or base is None:
                r[key] = None
                continue
            r[key] = {"apex_z_pct": 100 * (mine["apex_z_m"] - base["apex_z_m"]) / abs(base["apex_z_m"]),
                      "apex_dx_pct": 100 * (mine["apex_dx_mps"] - base["apex_dx_mps"]) / abs(base["apex_dx_mps"]),
                      "liftoff_ms": 1e3 * (mine["liftoff_s"] - base["liftoff_s"]),
                      "touchdown_ms": 1e3 * (mine["touchdown_s"] - base["touchdown_s"])}


def _f(v: Any, fmt: str) -> str:
    return "-" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, fmt)


def table(rows: dict[str, dict[str, Any]]) -> list[str]:
    """landing.md's two tables: the landing, and the stride after it against leglab's servo law and ideal servos."""
    win, (r1, r5) = f"{1e3 * LANDING_WINDOW_S:g} ms", (f"{1e3 * d:g}ms" for d in READ_AFTER_S)
    at = f"{r1[:-2]} / {r5[:-2]} ms"
    out = ["## The landing", "",
           f"| row | momentum Px, Pz over {win} [N s] | rebound [um] | phi' at {at} [rad/s] | phi2' at {at} [rad/s] | note |",
           "|---|---|---|---|---|---|"]
    for name, r in rows.items():
        if r.get("stride") is None and "after" not in r:
            out.append(f"| {name} | - | - | - | - | {r['note']} |")
            continue
        px, pz = r["landing_impulse_Ns"]
        a1, a5 = r["after"][r1], r["after"][r5]
        out.append(f"| {name} | {_f(px, '.4f')}, {_f(pz, '.4f')} | {_f(1e6 * r['rebound_m'], '.1f')} | "
                   f"{a1['dphi_radps']:.3f} / {a5['dphi_radps']:.3f} | {a1['dphi2_radps']:.3f} / {a5['dphi2_radps']:.3f} "
                   f"| {r['note']} |")
    out += ["", "## The stride after it", "",
            ("| row | lift-off [s] | touch-down [s] | apex [m] | speed [m/s] | vs servo law: apex, speed [%]; lift-off, "
            "touch-down [ms] | vs ideal servos: the same |"), "|---|---|---|---|---|---|---|"]
    for name, r in rows.items():
        s = r.get("stride")
        if s is None:
            out.append(f"| {name} | - | - | - | - | - | - |")
            continue
        cells = []
        for key in ("vs_servo_law", "vs_ideal"):
            d = r.get(key)
            cells.append("-" if d is None else f"{d['apex_z_pct']:+.3f}, {d['apex_dx_pct']:+.2f}; "
                         f"{d['liftoff_ms']:+.2f}, {d['touchdown_ms']:+.2f}")
        out.append(f"| {name} | {_f(s['liftoff_s'], '.4f')} | {_f(s['touchdown_s'], '.4f')} | {_f(s['apex_z_m'], '.5f')} "
                   f"| {_f(s['apex_dx_mps'], '.5f')} | {cells[0]} | {cells[1]} |")
    return out


def figure(path: Path, rows: dict[str, dict[str, Any]], pre: PreImpact) -> None:
    """landing.png: over the first 10 ms, Fn (leglab's impulses as text), the toe's height and the ankle's rate."""
    fig = new_figure(11.0, 3.6)
    axes = fig.subplots(1, 3)
    for name, r in rows.items():
        s = r.get("_series")
        if s is None:
            continue
        t = 1e3 * (s["t"] - pre.t0)
        m = t <= 10.0
        tq = 1e3 * (s["t_q"] - pre.t0)
        mq = tq <= 10.0
        style = "--" if r["route"].startswith("leglab") else "-"
        axes[0].plot(t[m], s["Fn"][m], style, label=name, lw=1)
        axes[1].plot(t[m], 1e6 * s["toe"][m, 1], style, lw=1)
        axes[2].plot(tq[mq], (s["qd"][:, 2] - s["qd"][:, 0])[mq], style, lw=1)
    axes[0].set(xlabel="time after the touch-down [ms]", ylabel="Fn [N] (leglab's impact is an impulse)")
    axes[1].set(xlabel="time after the touch-down [ms]", ylabel="toe height [um]")
    axes[2].set(xlabel="time after the touch-down [ms]", ylabel="ankle rate phi' [rad/s]")
    axes[0].legend(fontsize=6)
    save(fig, path)


def _run(args: argparse.Namespace) -> int:
    labels = QUICK_ROWS if args.quick else tuple(ROWS)
    overrides, swing, _ = GAITS[args.gait]
    base = load_params(args.config, args.sets, base=overrides)
    params = {n: load_params(args.config, [*args.sets, *ROWS[n].sets], base=overrides) for n in labels}
    out = args.out if args.out is not None else default_out("landing_study")
    check_out_dir(out, COMMAND, args.overwrite)  # before the runs; the folder as given (an empty name is refused as itself)
    out = Path(out)
    t0 = time.perf_counter()
    theta = np.array([base.plan.phi0_deg, base.plan.dphi0, swing])
    pd, sw = gait.design_params(base, theta)
    ref = Reference(pd, sw)
    pre = pre_impact(pd, ref, float(np.deg2rad(theta[0])), float(theta[1]))
    rows = {}
    for n in labels:
        rows[n] = run_row(n, gait.design_params(params[n], theta)[0], ref, pre)
        print(".", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    differences(rows)
    cmd = "python -m validate.studies.landing" + "".join(f" --set {x}" for x in args.sets) + (" --quick" if args.quick else "")
    md = ["# The landing: MuJoCo and Drake against leglab's rigid plastic impact", "",
          (f"Command: `{cmd}` ({time.perf_counter() - t0:.0f} s). Every row starts from the {args.gait} gait's touch-down "
          f"before its impact (leglab, ideal servos; t = {pre.t0:.3g} s of the reference; the toe at "
          f"({pre.v[0]:.4f}, {pre.v[1]:.4f}) m/s) and runs the stride after it. Momentum: (Ff, Fn) over the first "
          f"{1e3 * LANDING_WINDOW_S:g} ms plus leglab's impulse. Rebound: the toe's highest point in the first "
          f"{1e3 * REBOUND_WINDOW_S:g} ms. 'vs servo law': against leglab's servo-law row with the same servos."), ""]
    md += table(rows)
    keep = {n: {k: v for k, v in r.items() if not k.startswith("_")} for n, r in rows.items()}
    with staged_output(out, COMMAND, args.overwrite) as stage:
        (stage / "landing.md").write_text("\n".join(md) + "\n")
        write_json(stage / "landing.json", {
            "command": cmd, "gait": args.gait, "swing_s": sw,
            "pre_impact": {"t0_s": pre.t0, "q_rad": pre.q.tolist(), "qdot": pre.v.tolist(), "qddot": pre.a.tolist()},
            "windows_s": {"momentum": LANDING_WINDOW_S, "rebound": REBOUND_WINDOW_S, "read_after": list(READ_AFTER_S)},
            "rows": keep, "units": "SI: m, m/s, s, N s, rad, rad/s; *_pct = 100 (row - base) / |base|; *_ms in ms"})
        (stage / "config.toml").write_text(to_toml(pd))
        figure(stage / "landing.png", rows, pre)
    print("\n".join(md))
    print(f"wrote {out}/landing.md, landing.json, landing.png, config.toml", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate.studies.landing", description=plain(__doc__.split("\n")[0]))
    add_config_args(parser)
    parser.add_argument("--gait", choices=sorted(GAITS), default="periodic", help="the named gait (default periodic)")
    parser.add_argument("--out", metavar="DIR", help="output folder (default artifacts/landing_study-<UTC>)")
    parser.add_argument("--overwrite", action="store_true", help="replace the contents of a non-empty --out")
    parser.add_argument("--quick", action="store_true", help=f"{len(QUICK_ROWS)} rows: {', '.join(QUICK_ROWS)}")
    return parser


def main(argv: list[str] | None = None) -> int:
    return guarded(_run, build_parser().parse_args(argv))


if __name__ == "__main__":
    run_process(main)
