"""Drake's settings, chosen by measurement: ``python -m validate.studies.drake [--quick]``.

For each discrete contact approximation (TAMSI, Lagged, SAP, Similar) and a few time steps,
the default consistent plan replayed in Drake with the toe pinned (agreement with the plan: the
pinned targets of validate/judge/tolerances.py) and on frictional ground (slip onset, final slip,
whether the toe leaves the floor, max Fn; the GRF against the analytic contact reference,
leglab/contact/reference.py), with the run time; then the toe's stiffness and dissipation. Prints a markdown table (the numbers in the notes and README come from it).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from leglab.cli import add_config_args, exit_with, guarded, plain
from leglab.contact import reference as contact
from leglab.model.params import Params, explicit_keys, load_params, refuse_ignored
from leglab.stance.planner import plan_stance
from validate.engines import contact_summary
from validate.judge.tolerances import CONTACT_REFERENCE_SETTLE
from validate.mujoco.replay import sim_times


def pinned_errors(p: Params, stance: Any, out: dict[str, np.ndarray]) -> dict[str, float]:
    """Max |replay - plan|: phi [deg], Ff, Fn [% body weight], tau1, tau2 [% of the planned peak]."""
    bw = p.body_weight
    err = {"phi_deg": math.degrees(float(np.abs(out["phi"] - stance.phi).max()))}
    for name in ("Ff", "Fn"):
        err[name] = 100 * float(np.abs(out[name] - getattr(stance, name)).max()) / bw
    for name in ("tau1", "tau2"):
        ref = getattr(stance, name)
        err[name] = 100 * float(np.abs(out[name] - ref).max() / np.abs(ref).max())
    return err


def reference_errors(p: Params, ref: Any, out: dict[str, np.ndarray]) -> dict[str, float]:
    """RMS and max |Ff, Fn - reference| after the first 5 ms [% body weight]."""
    bw = p.body_weight
    w = out["t"] >= CONTACT_REFERENCE_SETTLE
    err = {}
    for name in ("Ff", "Fn"):
        e = (out[name] - np.interp(out["t"], ref.t, getattr(ref, name)))[w]
        err[name + "_rms"], err[name + "_max"] = 100 * float(np.sqrt(np.mean(e**2))) / bw, 100 * float(np.abs(e).max()) / bw
    return err


def _reference(p: Params, stance: Any, t: np.ndarray) -> contact.ContactResult:
    """The analytic contact reference of the plan on the samples ``t``, with the engines' servo law
    (p.sim's kp, kv and feed-forward: what Drake runs; with ideal servos the reference rings ~20 ms
    differently after the stick, models/README.md "Frictional ground")."""
    return contact.simulate(p, stance, t_eval=t, servo=(p.sim.kp, p.sim.kv))


def _fmt(v: Any, scale: float = 1.0, digits: int = 3) -> str:
    return "never" if v is None else f"{v * scale:.{digits}g}"


def study(config: str | None, sets: list[str], approximations: list[str], steps: list[float], materials: list[tuple[float, float]]) -> str:
    """The markdown tables."""
    from validate.drake import replay as dr  # lazy: pydrake's start-up, paid only by the study's run

    base = load_params(config, sets)
    stance = plan_stance(base, t_eval=sim_times(base))
    ref = _reference(base, stance, sim_times(base))
    lines = ["| approximation | time_step [s] | stiffness [N/m] | dissipation [s/m] | pinned phi [deg] | Ff [%BW] | Fn [%BW] "
             "| tau1 [%pk] | tau2 [%pk] | slip onset [ms] | slip end [ms] | slip at te [mm] | lift-off [ms] "
             "| off floor (after 5 ms / first 5 ms) | max Fn [N] | max abs Ff [N] | Ff vs ref rms / max [%BW] "
             "| Fn vs ref rms / max [%BW] | run pinned / contact [s] |",
             "|" + "---|" * 19]
    runs = [(a, h, m) for a in approximations for h in steps for m in materials[:1]]
    runs += [(approximations[0], base.drake.time_step, m) for m in materials[1:]]
    for approx, h, (k, d) in runs:
        p = base.replace(drake={"approximation": approx, "time_step": h, "stiffness": k, "dissipation": d})
        row = [approx, f"{h:g}", f"{k:g}", f"{d:g}"]
        try:
            pin = dr.forward_replay(p, stance, "pinned")
            e = pinned_errors(p, stance, pin)
            row += [f"{e['phi_deg']:.3g}", f"{e['Ff']:.3g}", f"{e['Fn']:.3g}", f"{e['tau1']:.3g}", f"{e['tau2']:.3g}"]
        except Exception as exc:  # a diverged run is a result of the study
            pin, row = None, row + [f"failed: {exc}"[:60]] + [""] * 4
        try:
            con = dr.forward_replay(p, stance, "contact")
            s = contact_summary(con)
            row += [_fmt(s["slip_onset_s"], 1e3), _fmt(s["slip_end_s"], 1e3), _fmt(s["slip_final_m"], 1e3),
                    _fmt(s["liftoff_s"], 1e3), f"{s['steps_off_floor']} / {s['off_floor_first_5ms']}",
                    f"{s['max_Fn_N']:.3g}", f"{s['max_abs_Ff_N']:.3g}"]
            e = reference_errors(p, ref, con)
            row += [f"{e['Ff_rms']:.2g} / {e['Ff_max']:.2g}", f"{e['Fn_rms']:.2g} / {e['Fn_max']:.2g}"]
            times = f"{float(pin['elapsed_s']):.2f} / " if pin is not None else "- / "
            row.append(times + f"{float(con['elapsed_s']):.2f}")
        except Exception as exc:
            row += [f"failed: {exc}"[:80]] + [""] * 9
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


# Settings the study varies itself (every run sets them): given with --set they would be overwritten.
IGNORED_BY_STUDY = {
    "drake.approximation": "the study runs each contact approximation in turn (tamsi, lagged, sap, similar)",
    "drake.time_step": "the study runs its own time steps",
    "drake.stiffness": "the study sets the toe's stiffness of every run",
    "drake.dissipation": "the study sets the toe's dissipation of every run",
}


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m validate.studies.drake", description=plain(__doc__.splitlines()[0]))
    add_config_args(ap)
    ap.add_argument("--quick", action="store_true", help="TAMSI and Lagged at one time step only")
    return ap


def main(argv: list[str] | None = None) -> int:
    return guarded(_run, build_parser().parse_args(argv))


def _run(args: argparse.Namespace) -> int:
    load_params(args.config, args.sets)  # bad input before pydrake's start-up
    refuse_ignored(explicit_keys(args.config, args.sets), IGNORED_BY_STUDY)
    approximations = ["tamsi", "lagged"] if args.quick else ["tamsi", "lagged", "sap", "similar"]
    steps = [1e-4] if args.quick else [2.5e-4, 1e-4, 5e-5]
    materials = [(1e7, 20.0)] if args.quick else [(1e7, 20.0), (1e5, 20.0), (1e6, 20.0), (1e8, 20.0), (1e7, 0.0),
                                                  (1e7, 100.0)]
    print(study(args.config, args.sets, approximations, steps, materials))
    return 0


if __name__ == "__main__":
    exit_with(main())
