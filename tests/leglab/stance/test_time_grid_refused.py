"""The output times of a plan: t_eval must be a non-empty 1-D array of finite times within [0, te]; a time
past te by rounding (1e-13 te) is taken as te; anything else is refused with a PlanError naming the range.

Expected: that rule (leglab.stance.planner.time_grid's contract), on inputs built to break each clause once.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.errors import PlanError
from leglab.model.params import default_params
from leglab.stance import planner

TE = default_params().plan.te


@pytest.mark.parametrize("t_eval", [np.array([]), np.zeros((2, 2)), np.array([0.0, np.nan]), np.array([0.0, np.inf]),
                                    np.array([-1e-6, 0.1]), np.array([0.0, TE * (1 + 1e-9)])],
                         ids=["empty", "2-D", "nan", "inf", "before 0", "after te"])
def test_bad_output_times_are_refused(t_eval):
    with pytest.raises(PlanError, match=r"t_eval must be a non-empty 1-D array within \[0, te = 0.2\] s"):
        planner.time_grid(default_params(), t_eval)


def test_good_output_times_are_kept():
    p = default_params()
    np.testing.assert_array_equal(planner.time_grid(p, np.array([0.05])), [0.05])  # a single time is a grid
    np.testing.assert_array_equal(planner.time_grid(p, np.array([0.0, 0.1, TE])), [0.0, 0.1, TE])
    assert planner.time_grid(p, np.array([TE * (1 + 1e-13)]))[0] == TE  # rounding past te is te
    np.testing.assert_allclose(planner.time_grid(p, None), np.linspace(0.0, TE, p.plan.n_samples), rtol=0, atol=0)
