"""report.md: the validation run, readable without the code."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from leglab.model.params import Params, sources
from validate.judge.cases import Case
from validate.judge.compare import scale_for
from validate.judge.tolerances import CONTACT_SETTLE_TIME
from validate.judge.verdict import EXPECTATION_TEXT, row_status, short
from validate.output.contact_views import report_lines
from validate.output.headline import headline_table
from validate.output.markdown import table
from validate.output.record_style import display

REPRODUCTION = "artifacts/reproduce/reproduce.md"  # python -m leglab reproduce's default output (another command)


def shown_scale(c: Case, p: Params, name: str, s: dict[str, Any]) -> float:
    """A signal's scale [SI] as the table shows it. A frictional-ground signal judged by an absolute
    bound only carries scale 1 (SI); the table shows the scale the pinned cases use for that signal
    (body weight, the reference's peak |value|, the leg length: compare.scale_for on the reference)."""
    if c.reference and s.get("tol_rms_rel") is None and name in c.reference:
        # the toe's x is a position like the hip's: the leg length (its reference peak is 0 on a sticking toe)
        return scale_for("x" if name == "toe_x" else name, c.reference[name], p)
    return float(s["scale"])


def agreement_table(cases: Sequence[Case], p: Params) -> list[str]:
    """One row per case and signal: errors, normalized error, tolerances, status.

    Status: pass/FAIL where the case is expected to agree (with the plan or the contact reference); within/off where it is not (a
    formulation that differs from physics), so no row contradicts its case's verdict.
    """
    rows = []
    for c in cases:
        for name, s in c.signals.items():
            unit, f = display(name)  # angles in degrees, as everywhere a user reads them
            scale = shown_scale(c, p, name, s)
            rows.append([f"`{c.id}`", c.expectation, name, unit, f * s["max_abs_err"], f * s["rms_err"], f * scale,
                         s["max_abs_err"] / scale, f * s["tol_abs"], s["tol_rel"], row_status(c, bool(s["pass"]))])
    return table(["case", "expected", "signal", "unit", "max abs err", "RMS err", "scale", "max rel err", "tol abs",
                  "tol rel", "status"], rows)


def plan_constraints_table(cases: Sequence[Case]) -> list[str]:
    """Does the plan itself meet Eq. 10? One row per formulation and predicate (leglab's numbers)."""
    rows, seen = [], set()
    for c in cases:
        if c.formulation in seen or not c.plan_constraints:
            continue
        seen.add(c.formulation)
        for name, r in c.plan_constraints.items():
            rows.append([c.formulation, name, r.get("rule"), r.get("value"), "meets" if r.get("pass") else "BREAKS",
                         r.get("first_violation_t")])
    return table(["plan", "predicate", "rule", "value", "the plan", "first violation [s]"], rows)


def constraints_table(cases: Sequence[Case]) -> list[str]:
    """Eq. 10 on MuJoCo's output beside the plan's own verdict: does MuJoCo disagree with the plan?"""
    rows = []
    for c in cases:
        if not c.constraints:
            continue
        for name, r in c.constraints.items():
            r = _on_the_ground(c, name, r)
            pr = c.plan_constraints.get(name)
            if pr is None:
                same = "-"
            else:
                same = "same verdict" if bool(pr["pass"]) == bool(r["pass"]) else "DISAGREES"
            rows.append([f"`{c.id}`", name, r["rule"], None if pr is None else ("meets" if pr["pass"] else "breaks"),
                         r["value"], "meets" if r["pass"] else "breaks", same, r["first_violation_t"]])
    return table(["case", "predicate", "rule", "plan", "MuJoCo value", "MuJoCo", "MuJoCo vs plan",
                  "first violation in MuJoCo [s]"], rows)


def _on_the_ground(c: Case, name: str, r: dict[str, Any]) -> dict[str, Any]:
    """On frictional ground the toe_slip predicate is shown as the toe's slip on the ground, to lift-off
    or te (the contact figures' ``slip_final_m``, the one toe-slip figure of the report): the
    predicate's own value, the max toe displacement to te, also counts the toe's travel in flight
    after a lift-off (metrics.json keeps both)."""
    fig = c.contact.get("mujoco") if c.contact else None
    if name != "toe_slip" or not fig or fig.get("slip_final_m") is None or r.get("limit") is None:
        return r
    value = abs(float(fig["slip_final_m"]))
    return {**r, "rule": f"toe slip on the ground, to lift-off or te (slip_final_m) < {r['limit']:g} m", "value": value,
            "pass": value < float(r["limit"]), "first_violation_t": r.get("first_violation_t") if value >= r["limit"] else None}


def impossible_lines(cases: Sequence[Case]) -> list[str]:
    """The plans the planner refused (a PlanError), once per plan: what it says, and which cases it ends."""
    by_plan: dict[str, list[Case]] = {}
    for c in cases:
        if c.impossible:
            by_plan.setdefault(c.formulation, []).append(c)
    if not by_plan:
        return []
    out = ["### Impossible plans", "",
           ("The planner refused these plans (no spring, or no leg above the ground, realizes them), so their cases "
            "have no replay and no signals; every other plan was replayed. A refused plan fails `--check` where its "
            "cases are expected to agree (the consistent formulation, a named stance)."), ""]
    rows = []
    for name, mine in by_plan.items():
        why = mine[0].impossible
        named = "-" if why.get("quantity") is None else f"{why['quantity']} = {why['value']:.6g} {why.get('unit') or ''}".rstrip()
        rows.append([name, ", ".join(f"`{c.id}`" for c in mine), named, why.get("t_s"), why["message"]])
    return out + table(["plan", "cases", "quantity", "at t [s]", "the planner's message"], rows) + [""]


def parameters_table(p: Params) -> list[str]:
    src = sources()
    rows = []
    for sec, values in p.to_dict().items():
        for key, val in values.items():
            rows.append([f"{sec}.{key}", val, src[sec][key]])
    return table(["key", "value (SI)", "source"], rows)


def _diagnosis_lines(c: Case) -> list[str]:
    d = c.diagnosis
    if not d:
        return []
    lines = [f"### `{c.id}`", ""]
    if "explained" in d:
        lines.append("Printed minus consistent generalized forces along this plan, per printed term "
                     "(max |difference| in N m; in brackets its share: sum over time of |term difference| over "
                     "sum of |total difference|, which exceeds 100% where terms cancel each other):")
        lines.append("")
        rows = []
        for name, rowd in d["terms"].items():
            rows.append([name] + [f"{rowd[r]['max_abs_diff']:.4g} ({100 * rowd[r]['share']:.0f}%)" for r in ("tau1", "tau2", "ankle")])
        lines += table(["term", "tau1 row", "tau2 row", "ankle row"], rows)
        lines.append("")
        expl = ", ".join(f"{row}: {100 * v:.1f}%" for row, v in d["explained"].items())
        lines.append(f"Fraction of MuJoCo-minus-plan explained by these terms (inverse replay): {expl}.")
        if d.get("ranked_terms"):
            lines.append(f"Terms that differ, largest first: {', '.join(d['ranked_terms'])}.")
    for note in d.get("notes", []):
        lines.append(f"- {note}")
    lines.append("")
    return lines


def render(p: Params, cases: Sequence[Case], settings: dict[str, Any], figures: Sequence[Path],
           summary: dict[str, Any]) -> str:
    """The whole report as markdown."""
    out = ["# leglab validation report", ""]
    out += [
        "Both formulations of the paper's stance planner (`consistent`: derived from first principles; "
        "`printed`: Eq. 1-6 as printed) planned with the same parameters, each plan replayed in MuJoCo "
        "(inverse dynamics of the planned motion; forward replay with position servos and the passive, "
        "k(t)-driven ankle, toe pinned or in frictional contact). MuJoCo's numbers come from MuJoCo "
        "only (constraint/contact forces, actuator forces, joint states); the plan enters only as inputs.",
        "",
        "## Headline",
        "",
    ]
    out += headline_table(cases)
    out += ["", "What each expectation means (the project's findings, not a hope): "
            + "; ".join(f"**{k}**: {EXPECTATION_TEXT.get(k, k)}" for k in dict.fromkeys(c.expectation for c in cases))
            + ". `--check` enforces the consistent formulation's cases. The printed formulation's diagnosis "
            "(below) says how much of its difference each printed term explains.", "",
            f"The paper's own numbers beside ours: another command, `python -m leglab reproduce`, writes "
            f"`{REPRODUCTION}` (Tables II-III, Sec. 4.3, Figs. 2, 4-7; paper values drawn in the same figures); "
            "this run does not write it."]
    out += ["", "## Agreement", "",
            f"A signal passes when max |MuJoCo - plan| <= tol_abs + tol_rel * scale; scale = body weight "
            f"({p.body_weight:.4g} N) for Ff, Fn; planned peak for tau1, tau2, phi; leg length for x, z. "
            f"Frictional-ground cases are compared with the analytic contact reference (MuJoCo - reference) after the "
            f"first {1000 * CONTACT_SETTLE_TIME:.0f} ms; where their bound is absolute (tol abs only), the scale shown is the "
            "one above taken on the reference (metrics.json stores 1, SI). Units SI, angles in degrees "
            "(metrics.json: SI, rad).", ""]
    out += agreement_table(cases, p)
    out += ["", "Case verdicts: " + ", ".join(f"`{c.id}` {short(c)}" for c in cases), ""]
    out += impossible_lines(cases)
    res_rows = [[f"`{c.id}`", c.ankle_residual_max] for c in cases if c.ankle_residual_max is not None]
    if res_rows:
        out += ["### Passive-ankle residual (inverse replay)", "",
                "The torque [N m] the ankle would need, beyond what the spring gives, for MuJoCo to follow "
                "the planned motion exactly: how far each plan is from being physically realizable.", ""]
        out += table(["case", "max |residual| [N m]"], res_rows) + [""]
    out += report_lines(cases)
    out += ["## Eq. 10: does the plan break it?", "",
            "leglab's Eq. 10 on each formulation's plan (Ff, Fn from the plan's own dynamics).", ""]
    out += plan_constraints_table(cases) + [""]
    out += ["## Eq. 10: does MuJoCo disagree with the plan?", "",
            "The same predicates on what MuJoCo produced in each forward replay, beside the plan's verdict.", ""]
    out += constraints_table(cases) + [""]
    out += ["## Diagnosis", ""]
    for c in cases:
        out += _diagnosis_lines(c)
    out += ["## MuJoCo settings", ""]
    out += table(["setting", "value"], [[k, v] for k, v in settings.items()]) + [""]
    out += ["## Parameters", ""]
    out += parameters_table(p) + [""]
    if figures:
        out += ["## Figures", ""]
        out += [f"![{f.stem}]({f.as_posix()})" for f in figures]
        out.append("")
    out += ["## Reproduce this run", "",
            "`config.toml` beside this report is the resolved parameter set and `model_*.xml` the compiled MJCF "
            "of each ground: `python -m validate --config config.toml` re-runs it.", ""]
    return "\n".join(out)
