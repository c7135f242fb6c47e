"""Drake's settings, chosen by measurement: ``python -m validate.drake_study [--quick]``.

For each discrete contact approximation (TAMSI, Lagged, SAP, Similar) and a few time steps,
the default consistent plan replayed in Drake with the toe pinned (agreement with the plan: the
pinned targets of validate/tolerances.py) and on frictional ground (slip onset, final slip,
whether the toe leaves the floor, max Fn), with the run time; then the toe's stiffness and
dissipation. Prints a markdown table (the numbers in the notes and README come from it).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from leglab.params import Params, load_params
from validate.tolerances import TOE_SLIP_LIMIT

SETTLE = 0.005  # [s] the first 5 ms (touch-down transient) are left out of force maxima
STOP_SPEED, STOP_HOLD = 1e-3, 0.01  # [m/s], [s]: sliding has stopped (speed below, held this long)
LIFT_HOLD = 0.005  # [s] a lift-off is a spell off the floor at least this long


def contact_summary(out: dict[str, np.ndarray]) -> dict[str, Any]:
    """Slip and normal-force figures of a frictional-ground replay (SI units).

    slip_onset_s: first time the toe has moved more than TOE_SLIP_LIMIT from touch-down;
    slip_end_s: first time after onset the toe speed stays below 1 mm/s for 10 ms (None if never);
    slip_final_m: toe x displacement at lift-off or te; liftoff_s: start of the first spell of
    >= 5 ms off the floor (None if none); max_Fn_N, max_abs_Ff_N over [5 ms, lift-off or te];
    steps_off_floor: samples off the floor after 5 ms and before lift-off.
    """
    t, dx, off = out["t"], out["toe_dx"] - out["toe_dx"][0], out["contact"] < 0.5
    dt = t[1] - t[0]
    moved = np.abs(dx) > TOE_SLIP_LIMIT
    onset = float(t[np.argmax(moved)]) if moved.any() else None
    hold = max(int(round(LIFT_HOLD / dt)), 1)
    liftoff = None
    for i in np.flatnonzero(off):
        if off[i:i + hold].all() and i + hold <= len(t):
            liftoff = float(t[i])
            break
    end_i = len(t) - 1 if liftoff is None else int(np.searchsorted(t, liftoff))
    slip_end = None
    if onset is not None and "toe_vx" in out:
        slow = np.hypot(out["toe_vx"], out["toe_vz"]) < STOP_SPEED
        n_hold = int(round(STOP_HOLD / dt))
        for i in range(int(np.searchsorted(t, onset)), len(t) - n_hold):
            if slow[i:i + n_hold].all():
                slip_end = float(t[i])
                break
    window = (t >= SETTLE) & (np.arange(len(t)) <= end_i)
    return {"slip_onset_s": onset, "slip_end_s": slip_end, "slip_final_m": float(dx[end_i]), "liftoff_s": liftoff,
            "max_Fn_N": float(out["Fn"][window].max()), "max_abs_Ff_N": float(np.abs(out["Ff"][window]).max()),
            "steps_off_floor": int((off & window).sum()), "off_floor_first_5ms": int((off & (t < SETTLE)).sum())}


def pinned_errors(p: Params, stance: Any, out: dict[str, np.ndarray]) -> dict[str, float]:
    """Max |replay - plan|: phi [deg], Ff, Fn [% body weight], tau1, tau2 [% of the planned peak]."""
    bw = p.total_mass * p.leg.g
    err = {"phi_deg": math.degrees(float(np.abs(out["phi"] - stance.phi).max()))}
    for name in ("Ff", "Fn"):
        err[name] = 100 * float(np.abs(out[name] - getattr(stance, name)).max()) / bw
    for name in ("tau1", "tau2"):
        ref = getattr(stance, name)
        err[name] = 100 * float(np.abs(out[name] - ref).max() / np.abs(ref).max())
    return err


def _fmt(v: Any, scale: float = 1.0, digits: int = 3) -> str:
    return "never" if v is None else f"{v * scale:.{digits}g}"


def study(sets: list[str], approximations: list[str], steps: list[float], materials: list[tuple[float, float]]) -> str:
    """The markdown tables."""
    from leglab.planner import plan_stance
    from validate import drake_replay as dr
    from validate.replay import sim_times

    base = load_params(sets=sets)
    stance = plan_stance(base, t_eval=sim_times(base))
    lines = ["| approximation | time_step [s] | stiffness [N/m] | dissipation [s/m] | pinned phi [deg] | Ff [%BW] | Fn [%BW] "
             "| tau1 [%pk] | tau2 [%pk] | slip onset [ms] | slip end [ms] | slip at te [mm] | lift-off [ms] "
             "| off floor (after 5 ms / first 5 ms) | max Fn [N] | max abs Ff [N] | run pinned / contact [s] |",
             "|" + "---|" * 17]
    runs = [(a, h, m) for a in approximations for h in steps for m in materials[:1]]
    runs += [(approximations[0], steps[0], m) for m in materials[1:]]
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
            times = f"{float(pin['elapsed_s']):.2f} / " if pin is not None else "- / "
            row.append(times + f"{float(con['elapsed_s']):.2f}")
        except Exception as exc:
            row += [f"failed: {exc}"[:80]] + [""] * 7
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    ap.add_argument("--quick", action="store_true", help="TAMSI and Lagged at one time step only")
    args = ap.parse_args(argv)
    approximations = ["tamsi", "lagged"] if args.quick else ["tamsi", "lagged", "sap", "similar"]
    steps = [1e-4] if args.quick else [2.5e-4, 1e-4, 5e-5]
    materials = [(1e6, 20.0)] if args.quick else [(1e6, 20.0), (1e5, 20.0), (1e7, 20.0), (1e6, 0.0), (1e6, 100.0)]
    print(study(args.set, approximations, steps, materials))


if __name__ == "__main__":
    main()
