"""report.md's headline: one table row per case, read at a glance.

One ranking everywhere: a case's worst signal is the one with the largest max |error| / allowed
(allowed = tol_abs + tol_rel x scale, :func:`validate.judge.compare.allowed_error`), as in
figures/verdicts.png; <= 1 passes. The error is against the plan (toe pinned) or against the
analytic contact reference (frictional ground). One toe-slip figure per frictional-ground case:
the toe's displacement on the ground, to lift-off or te (``slip_final_m``).
"""

from __future__ import annotations

from typing import Any, Sequence

from validate.judge.cases import Case
from validate.judge.compare import allowed_error
from validate.judge.verdict import short
from validate.output.markdown import table


def error_ratios(signals: dict[str, dict[str, Any]], case: Case) -> dict[str, float]:
    """signal -> max |error| / allowed of the signals that carry tolerances."""
    out = {}
    for name, s in signals.items():
        allowed = allowed_error(_with(case, signals), name)
        if allowed and s.get("max_abs_err") is not None:
            out[name] = float(s["max_abs_err"]) / allowed
    return out


def _with(case: Case, signals: dict[str, dict[str, Any]]) -> Case:
    """``case`` as allowed_error reads it, with another engine's signals (same tolerances' form)."""
    if signals is case.signals:
        return case
    return Case(case.formulation, case.replay, case.ground, case.t, {}, {}, signals=signals)


def worst(signals: dict[str, dict[str, Any]], case: Case) -> str:
    """"phi 0.25" (the largest error / allowed), "-" without tolerances; an impossible plan's case (no
    signals): the planner's message."""
    if case.impossible and not signals:
        return str(case.impossible["message"])
    ratios = error_ratios(signals, case)
    if not ratios:
        return "-"
    name = max(ratios, key=ratios.get)
    r = ratios[name]
    # two digits, three near the pass line: 1.005 (a fail) must not read as "1"
    return f"{name} {r:.3f}" if abs(r - 1.0) < 0.05 else f"{name} {r:.2g}"


def _mm(v: float | None) -> str:
    return "-" if v is None else f"{1e3 * v:.3g} mm"


def _ms(v: float | None) -> str:
    return "-" if v is None else f"{1e3 * v:.4g} ms"


def slip_text(fig: dict[str, Any]) -> str:
    """"1.70 mm (8.5-22.5 ms), lift-off 186.2 ms": the toe's slip on the ground and when."""
    text = _mm(fig.get("slip_final_m"))
    if fig.get("slip_onset_s") is not None:
        text += f" ({_ms(fig['slip_onset_s'])} to {_ms(fig.get('slip_end_s'))})"
    return text + f", lift-off {_ms(fig.get('liftoff_s'))}"


def eq10_text(c: Case) -> str:
    if not c.constraints:
        return "-"
    broken = [k for k, r in c.constraints.items() if not r["pass"]]
    if not broken:
        return "met"
    plan = [k for k in broken if k in c.plan_constraints and not c.plan_constraints[k]["pass"]]
    return f"broken: {', '.join(broken)} (the plan: {', '.join(plan) or 'none'})"


def note(c: Case) -> str:
    if c.impossible:
        return f"impossible plan (nothing replayed): {c.impossible['message']}"
    if c.diverged:
        return f"MuJoCo diverged: {c.diverged['message']}"
    if c.expectation == "differ" and c.diagnosis.get("explained"):
        return "printed terms explain " + ", ".join(f"{row} {100 * v:.0f} %" for row, v in c.diagnosis["explained"].items()) \
               + " of MuJoCo - plan"
    return ""


def headline_table(cases: Sequence[Case]) -> list[str]:
    """The headline's markdown lines: the table and what its columns mean."""
    rows = []
    for c in cases:
        drake = c.engines.get("drake", {})
        if "error" in drake:
            drake_text = drake["error"]
        elif drake:
            drake_text = f"{'pass' if drake.get('pass') else 'FAIL'}, {worst(drake.get('signals', {}), c)}"
        else:
            drake_text = "-"
        slips = ["-"] if not c.contact else [f"{who} {slip_text(c.contact[who])}" for who in ("reference", "mujoco", "drake")
                                             if who in c.contact]
        rows.append([f"`{c.id}`", c.expectation, f"**{short(c)}**", "-" if c.diverged or c.impossible else worst(c.signals, c),
                     eq10_text(c), "; ".join(slips), drake_text, note(c)])
    header = ["case", "expected", "verdict", "worst signal (error / allowed)", "Eq. 10 in MuJoCo",
              "toe slip on the ground (frictional ground)", "Drake (verdict, worst)", "note"]
    return table(header, rows) + [
        "", "Worst signal: the largest max |error| / allowed of the case (<= 1 passes; figures/verdicts.png ranks the same way); "
        "the error is MuJoCo - plan with the toe pinned and MuJoCo - the analytic contact reference on frictional ground. "
        "Toe slip: the toe's displacement on the ground, to lift-off or te (`slip_final_m`), with when it slid."]
