"""validate.output.report and .headline: one ranking (error / allowed, as figures/verdicts.png), frictional-ground
rows with the scale the pinned cases use, one toe-slip figure per case, no link to a file this run does not write,
and the error curves of validation.rrd and figures/<signal>.png against the contact reference on frictional ground."""

from __future__ import annotations

import numpy as np

from leglab.model.params import load_params
from tests.validate.output.test_record import synthetic_cases
from validate.judge.cases import Case
from validate.output.headline import headline_table, worst
from validate.output.record import against, log_error
from validate.output.record_style import rgb
from validate.output.report import agreement_table, constraints_table, render
from validate.output.signal_figures import error_label


def _case(**signals) -> Case:
    c = synthetic_cases(20)[0]
    c.signals = signals
    return c


def test_worst_signal_is_ranked_by_error_over_allowed():
    # Ff: 10 % of its scale but 0.5 of its allowed error; tau1: 1 % of scale but 2x its allowed error.
    c = _case(Ff={"max_abs_err": 3.0, "scale": 30.0, "max_rel_err": 0.1, "tol_abs": 6.0, "tol_rel": 0.0, "pass": True},
              tau1={"max_abs_err": 0.02, "scale": 2.0, "max_rel_err": 0.01, "tol_abs": 0.01, "tol_rel": 0.0, "pass": False})
    assert worst(c.signals, c) == "tau1 2"
    # just over the line: 1.005 of the allowed error is a fail and must not read as "1"
    c.signals["tau1"] = {**c.signals["tau1"], "max_abs_err": 0.01005}
    assert worst(c.signals, c) == "tau1 1.005"
    c.signals["tau1"] = {**c.signals["tau1"], "max_abs_err": 0.02}
    assert "| tau1 2 |" in "\n".join(headline_table([c]))


def _contact_case() -> Case:
    c = next(c for c in synthetic_cases(40) if c.ground == "contact")
    c.expectation = "reference"
    c.reference = {k: v + 0.01 for k, v in c.plan.items()}
    c.signals["phi"] = {"max_abs_err": 2e-4, "rms_err": 1e-4, "scale": 1.0, "max_rel_err": 2e-4, "rms_rel_err": 1e-4,
                        "tol_rms_rel": None, "tol_abs": 3.5e-3, "tol_rel": 0.0, "pass": True}
    c.contact = {"reference": {"slip_onset_s": 0.0085, "slip_end_s": 0.0225, "slip_final_m": 0.00166, "liftoff_s": 0.1844},
                 "mujoco": {"slip_onset_s": 0.0085, "slip_end_s": 0.0225, "slip_final_m": 0.0017, "liftoff_s": 0.1862}}
    # the predicate's value to te counts the toe's travel in flight after lift-off
    c.constraints = {"toe_slip": {"rule": "max toe displacement < 0.0005 m", "value": 0.0088, "limit": 0.0005,
                                  "pass": False, "first_violation_t": 0.0085}}
    return c


def test_frictional_ground_rows_show_the_reference_peak_not_one_radian():
    p = load_params(None, [])
    c = _contact_case()
    row = next(r for r in agreement_table([c], p) if "| phi |" in r)
    cells = [x.strip() for x in row.split("|")]
    peak_deg = np.degrees(np.max(np.abs(c.reference["phi"])))  # compare.scale_for: the peak |value|, here of the reference
    assert np.isclose(float(cells[7]), peak_deg, rtol=1e-3) and not np.isclose(float(cells[7]), 57.3, rtol=1e-2)


def test_one_toe_slip_figure_the_slip_on_the_ground():
    c = _contact_case()
    text = "\n".join(constraints_table([c]) + headline_table([c]))
    assert "0.0017 |" in text and "1.7 mm" in text and "0.0088" not in text and "8.8" not in text


def test_report_links_no_file_the_run_does_not_write():
    p = load_params(None, [])
    md = render(p, synthetic_cases(20), {"timestep": 2.5e-4}, [], {})
    assert "](../reproduce" not in md and "python -m leglab reproduce" in md and "does not write it" in md


def test_contact_case_error_is_against_the_reference():
    c = _contact_case()
    np.testing.assert_array_equal(against(c, "Ff"), c.reference["Ff"])
    err = np.abs(c.mujoco["Ff"] - c.reference["Ff"])
    assert np.isclose(log_error(c, "Ff").max(), np.log10(err.max() / (c.signals["Ff"]["tol_abs"] + c.signals["Ff"]["tol_rel"]
                                                                          * c.signals["Ff"]["scale"])))


def test_named_stance_routes_have_distinct_colours():
    routes = ("plan", "inverse pinned", "forward pinned", "forward contact")
    colours = [rgb("feasible", r) for r in routes]
    assert len(set(colours)) == len(routes)


def test_a_case_expected_to_differ_never_says_fail():
    c = next(c for c in synthetic_cases(20) if c.formulation == "printed")
    c.expectation = "differ"
    c.signals["Ff"]["pass"] = False
    label = error_label(c, "Ff", np.ones(3), "N")
    assert "FAIL" not in label and "differs as expected" in label
