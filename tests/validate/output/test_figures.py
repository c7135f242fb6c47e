"""validate.output.figures: one non-empty PNG per compared signal plus the leg and verdict figures, written atomically;
the display units and leg chains of validate.output.record_style they are drawn with."""

from __future__ import annotations

import numpy as np

from tests.validate.output.test_record import synthetic_cases  # the synthetic cases shared with the recording test
from validate.judge.cases import compared_signals
from validate.output.figures import write_figures
from validate.output.leg_figure import LEG_FIGURE
from validate.output.record_style import display, leg_polylines, shown
from validate.output.verdict_figure import VERDICT_FIGURE

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_one_png_per_signal_plus_leg(tmp_path):
    cases = synthetic_cases(120)
    paths = write_figures(cases, tmp_path)
    signals = compared_signals(cases)
    assert signals == ["Ff", "Fn", "tau1", "tau2", "phi", "x", "z"]
    assert [p.name for p in paths] == [f"{s}.png" for s in signals] + [LEG_FIGURE, VERDICT_FIGURE]
    for p in paths:
        assert p.parent == tmp_path / "figures"
        data = p.read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, p.name
    # Nothing else (no temporary file) is left in the folder.
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == sorted(p.name for p in paths)


def test_inverse_only_cases_have_no_leg_figure(tmp_path):
    cases = [c for c in synthetic_cases(60) if c.replay == "inverse"]
    paths = write_figures(cases, tmp_path)
    assert [p.name for p in paths] == ["Ff.png", "Fn.png", "tau1.png", "tau2.png", VERDICT_FIGURE]


def test_helpers():
    assert display("phi")[0] == "deg"
    assert np.isclose(shown("phi", np.array([np.pi]))[0], 180.0)
    assert display("Fn")[0] == "N" and shown("Fn", np.array([1.0]))[0] == 1.0
    pts = {"toe": 0, "ankle": 0, "hip": 0, "T": 0, "H": 0}
    # A missing name breaks a chain; single names are not drawn.
    assert leg_polylines(pts, ("toe", "ankle", "knee", "hip")) == [["toe", "ankle"]]
    assert leg_polylines(pts, ("T", "H")) == [["T", "H"]]
