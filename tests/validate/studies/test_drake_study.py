"""validate.studies.drake (Drake's settings, measured): its error measures and its --quick row.

Expected values: errors built by hand (a known offset on a known plan gives a known error: 0.01 rad is
0.573 deg, 1 N is 100 / body weight %, a 10 % larger torque is 10 % of its peak); for the study's TAMSI row
at 1e-4 s, the pinned targets of validate/judge/tolerances.py against the plan (leglab's analytic model)
and, on frictional ground, the slip figures of the analytic contact reference run here with the engines'
servo law (leglab.contact.reference), within the contact events' tolerances.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from leglab.contact import reference as contact
from leglab.model.params import load_params
from leglab.stance.planner import plan_stance
from validate.judge.contact_metrics import reference_metrics
from validate.judge.tolerances import CONTACT_EVENTS, CONTACT_REFERENCE_SETTLE, CONTACT_SIGNALS, tolerance
from validate.mujoco.replay import sim_times
from validate.studies import drake as study


def test_pinned_errors_of_known_offsets():
    p = load_params()
    st = plan_stance(p, t_eval=sim_times(p))
    out = {"phi": st.phi + 0.01, "Ff": st.Ff.copy(), "Fn": st.Fn + 1.0, "tau1": 1.1 * st.tau1, "tau2": st.tau2.copy()}
    e = study.pinned_errors(p, st, out)
    assert e["phi_deg"] == pytest.approx(math.degrees(0.01), rel=1e-12)
    assert e["Fn"] == pytest.approx(100.0 / ((p.leg.m + p.leg.m1 + p.leg.m2 + p.leg.m3) * p.leg.g), rel=1e-9)
    assert e["tau1"] == pytest.approx(10.0, rel=1e-9) and e["Ff"] == 0.0 and e["tau2"] == 0.0


def test_reference_errors_leave_out_the_touch_down_transient():
    p = load_params()
    t = np.linspace(0.0, 0.02, 81)
    ref = SimpleNamespace(t=t, Ff=np.zeros_like(t), Fn=np.full_like(t, 20.0))
    fn = ref.Fn + np.where(t >= CONTACT_REFERENCE_SETTLE, 2.0, 50.0)  # 2 N off after 5 ms, a spike before
    e = study.reference_errors(p, ref, {"t": t, "Ff": ref.Ff, "Fn": fn})
    bw = (p.leg.m + p.leg.m1 + p.leg.m2 + p.leg.m3) * p.leg.g
    assert e["Fn_rms"] == pytest.approx(200.0 / bw) and e["Fn_max"] == pytest.approx(200.0 / bw)
    assert e["Ff_rms"] == 0.0


def test_the_quick_tamsi_row_meets_the_targets():
    table = study.study(None, [], ["tamsi"], [1e-4], [(1e7, 20.0)]).splitlines()
    head = [c.strip() for c in table[0].strip("|").split("|")]
    row = dict(zip(head, (c.strip() for c in table[2].strip("|").split("|"))))
    assert row["approximation"] == "tamsi"
    assert float(row["pinned phi [deg]"]) < math.degrees(tolerance("forward", "pinned", "phi")[0])
    for name in ("Ff", "Fn"):
        assert float(row[f"{name} [%BW]"]) < 100 * tolerance("forward", "pinned", name)[1], name
    for name in ("tau1", "tau2"):
        assert float(row[f"{name} [%pk]"]) < 100 * tolerance("forward", "pinned", name)[1], name
    p = load_params()
    st = plan_stance(p, t_eval=sim_times(p))
    ref = reference_metrics(contact.simulate(p, st, t_eval=sim_times(p), servo=(p.sim.kp, p.sim.kv)), p.plan.te)
    # the table's 3 significant digits: ms for the times, mm for the slip
    drake = {"slip_onset_s": float(row["slip onset [ms]"]) / 1e3, "slip_end_s": float(row["slip end [ms]"]) / 1e3,
             "slip_final_m": float(row["slip at te [mm]"]) / 1e3}
    for key, value in drake.items():
        tol_abs, tol_rel = CONTACT_EVENTS[key]
        assert abs(value - ref[key]) <= max(tol_abs, tol_rel * abs(ref[key])), (key, value, ref[key])
    assert row["lift-off [ms]"] == "never" and ref["liftoff_s"] is None
    assert row["off floor (after 5 ms / first 5 ms)"] == "0 / 0"
    # the GRF against the reference run with Drake's own servo law (RMS, max over the stance after the settle)
    for name in ("Ff", "Fn"):
        rms, mx = (float(v) for v in row[f"{name} vs ref rms / max [%BW]"].split("/"))
        tol_rms, tol_max = CONTACT_SIGNALS[name]
        assert rms < 100 * tol_rms and mx < 100 * tol_max, (name, rms, mx)
