"""report.md: the validation run, readable without the code."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from leglab.params import Params, sources
from validate.cases import UNITS, Case
from validate.tolerances import CONTACT_SETTLE_TIME


def _fmt(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "pass" if v else "FAIL"
    if isinstance(v, (float, np.floating)):
        if not np.isfinite(v):
            return str(v)
        return f"{v:.4g}"
    if v is None:
        return "-"
    return str(v).replace("|", "\\|")  # a literal pipe would split the markdown cell


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(c) for c in row) + " |" for row in rows]
    return lines


def agreement_table(cases: Sequence[Case]) -> list[str]:
    """One row per case and signal: errors, normalized error, tolerances, status."""
    rows = []
    for c in cases:
        for name, s in c.signals.items():
            rows.append([f"`{c.id}`", name, UNITS.get(name, ""), s["max_abs_err"], s["rms_err"], s["scale"],
                         s["max_rel_err"], s["tol_abs"], s["tol_rel"], s["pass"]])
    return _table(["case", "signal", "unit", "max abs err", "RMS err", "scale", "max rel err", "tol abs",
                   "tol rel", "status"], rows)


def constraints_table(cases: Sequence[Case]) -> list[str]:
    """Eq. 10 judged on the plan and on MuJoCo's output, per case."""
    rows = []
    for c in cases:
        if not c.constraints:
            continue
        for name, r in c.constraints.items():
            pr = c.plan_constraints.get(name, {})
            rows.append([f"`{c.id}`", name, r["rule"], pr.get("value"), pr.get("pass"), r["value"], r["pass"],
                         r["first_violation_t"]])
    return _table(["case", "predicate", "rule", "plan value", "plan", "MuJoCo value", "MuJoCo",
                   "first violation in MuJoCo [s]"], rows)


def parameters_table(p: Params) -> list[str]:
    src = sources()
    rows = []
    for sec, values in p.to_dict().items():
        for key, val in values.items():
            rows.append([f"{sec}.{key}", val, src[sec][key]])
    return _table(["key", "value (SI)", "source"], rows)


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
        lines += _table(["term", "tau1 row", "tau2 row", "ankle row"], rows)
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
    out += [f"- {line}" for line in summary.get("headline", [])]
    out += ["", "## Agreement", "",
            f"A signal passes when max |MuJoCo - plan| <= tol_abs + tol_rel * scale; scale = body weight "
            f"({p.total_mass * p.leg.g:.4g} N) for Ff, Fn; planned peak for tau1, tau2, phi; leg length for x, z. "
            f"Contact cases are compared after the first {1000 * CONTACT_SETTLE_TIME:.0f} ms. Units SI (phi in rad).", ""]
    out += agreement_table(cases)
    out += ["", "Case verdicts: " + ", ".join(f"`{c.id}` {'pass' if c.passed else 'FAIL'}" for c in cases), ""]
    res_rows = [[f"`{c.id}`", c.ankle_residual_max] for c in cases if c.ankle_residual_max is not None]
    if res_rows:
        out += ["### Passive-ankle residual (inverse replay)", "",
                "The torque [N m] the ankle would need, beyond what the spring gives, for MuJoCo to follow "
                "the planned motion exactly: how far each plan is from being physically realizable.", ""]
        out += _table(["case", "max |residual| [N m]"], res_rows) + [""]
    from validate.contact_views import report_lines

    out += report_lines(cases)
    out += ["## Eq. 10 on the plan and on MuJoCo's output", ""]
    out += constraints_table(cases) + [""]
    out += ["## Diagnosis", ""]
    for c in cases:
        out += _diagnosis_lines(c)
    out += ["## MuJoCo settings", ""]
    out += _table(["setting", "value"], [[k, v] for k, v in settings.items()]) + [""]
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
