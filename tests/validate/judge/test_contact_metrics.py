"""validate.judge.contact_metrics (and the judge's agreement of two figure sets) on synthetic signals whose figures
are known by construction."""

from types import SimpleNamespace

import numpy as np
import pytest

from validate.judge import contact_metrics as cm
from validate.judge.contact import agreement

T = np.arange(0, 2001) * 1e-4  # 0..0.2 s


def _engine():
    """Toe slides at 0.1 m/s over [10, 30] ms; off the floor for 3 ms at 60 ms and from 150 ms on."""
    x = 0.1 * np.clip(T - 0.01, 0.0, 0.02)
    on = np.ones_like(T, bool)
    on[(T >= 0.06) & (T < 0.063)] = False
    on[T >= 0.15] = False
    fn = np.where(T < 0.1, 40.0, 20.0)
    fn[T < 0.005] = 500.0  # touch-down transient: outside the maxima window
    ff = -0.5 * fn
    return x, on, ff, fn


def test_engine_figures():
    x, on, ff, fn = _engine()
    ref = SimpleNamespace(t=T, Fn=np.where(T < 0.16, 10.0, 0.0))
    m = cm.engine_metrics(T, x, on, ff, fn, te=0.2, ref=ref, body_weight=100.0)
    assert m["slip_onset_s"] == pytest.approx(0.015 + 1e-4, abs=1.5e-4)  # 0.1 m/s reaches 0.5 mm 5 ms in
    assert m["slip_end_s"] == pytest.approx(0.03, abs=2e-4)
    assert m["liftoff_s"] == pytest.approx(0.15)  # the 3 ms spell at 60 ms is too short
    assert m["slip_final_m"] == pytest.approx(0.002)
    assert m["max_Fn_N"] == 40.0 and m["max_abs_Ff_N"] == 20.0
    assert m["steps_off_floor"] == 30  # the 3 ms spell (30 steps); after lift-off nothing counts


def test_reference_figures_and_agreement():
    x, _, ff, fn = _engine()
    ref = SimpleNamespace(t=T, toe_x=x, Ff=ff, Fn=fn,
                          transitions=[(0.0, "stick", "slide+"), (0.03, "slide+", "stick"), (0.17, "stick", "flight")])
    r = cm.reference_metrics(ref, te=0.2)
    assert r["slip_end_s"] == 0.03 and r["liftoff_s"] == 0.17
    assert r["slip_final_m"] == pytest.approx(0.002)
    eng = dict(r, slip_onset_s=r["slip_onset_s"] + 0.0015, slip_final_m=0.0021, liftoff_s=None)
    ok = agreement(r, eng, {"slip_onset_s": (1e-3, 0.0), "slip_final_m": (2e-4, 0.05), "liftoff_s": (2e-3, 0.0)})
    assert not ok["slip_onset_s"]["pass"] and ok["slip_final_m"]["pass"] and not ok["liftoff_s"]["pass"]
    assert set(r) == set(cm.KEYS)


def test_steps_off_floor_without_a_reference_count_after_the_settle_time():
    """Without a reference the toe should press from the settle time (5 ms) to lift-off: a 3 ms lift in the first
    5 ms does not count, the 3 ms spell at 60 ms (30 steps) does, nothing from lift-off (150 ms) on."""
    _, on, _, _ = _engine()
    on = on.copy()
    on[T < 0.003] = False
    assert cm.steps_off_floor(T, ~on, end=0.15) == 30
