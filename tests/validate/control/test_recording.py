"""validate.control.recording: control.rrd reads back with one tab's legs per engine, the ground each
engine met (a step drawn at its height), the friction patch only where there is one, one apex label a
stride, and the per-stride series of every route and controller.

The runs are synthetic (a leg standing over a toe that moves forward, one stride a period), so the test
needs no engine and runs in seconds."""

from __future__ import annotations

import numpy as np
import pytest

from leglab.stride.disturbances import CASES
from tests.validate.output.rrd_reading import chunks, column
from validate.control.recording import write_recording
from validate.stride.engines import LEG_POINTS

N, PERIOD, DT = 6, 0.36, 2e-3  # six strides: the friction patch is at stride 5


def synthetic_run(step: float = 0.0) -> dict:
    t = np.arange(0.0, N * PERIOD, DT)
    toe = np.column_stack([0.4 * t, np.zeros_like(t)])
    leg = np.stack([toe + np.array([0.01 * i, 0.07 * i]) for i in range(len(LEG_POINTS))], axis=1)
    ground = np.where(t > 2.5 * PERIOD, step, 0.0)
    rows = [{"stride": k + 1, "apex_z_m": 0.37, "apex_dx_mps": 0.39, "apex_x_m": 0.4 * (k + 0.8) * PERIOD,
             "duration_s": PERIOD, "t_td_s": k * PERIOD} for k in range(N)]
    return {"strides": rows, "fall": None, "legs": {"t": t, "leg": leg, "ground_z": ground}}


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    cases = [CASES["step_down_2cm"], CASES["friction_patch"]]
    routes = ("leglab", "mujoco", "drake")
    results = {(c.name, m, r): synthetic_run(-0.02 if c.kind == "step" else 0.0)
               for c in cases for m in ("open", "variable", "fixed") for r in routes}
    path = tmp_path_factory.mktemp("control") / "control.rrd"
    write_recording(path, results, cases, routes, {"apex_z_m": 0.37, "apex_dx_mps": 0.39})
    return path, cases


def test_legs_ground_patch_and_apex_labels(recording):
    path, cases = recording
    rows, static = chunks(path)
    assert sorted(p.name for p in path.parent.iterdir()) == ["control.rrd"]  # no temporary left over
    for c in cases:
        for engine in ("mujoco", "drake"):
            root = f"/{c.name}/legs/{engine}"
            assert rows[f"{root}/segments"] == int(np.ceil(N * PERIOD / DT)) and rows[f"{root}/spring"] > 0
            labels = column(static[f"{root}/apex"], ":labels")
            assert [x for batch in labels for x in batch] == [str(k) for k in range(1, N + 1)]
            ground = np.array(column(static[f"{root}/ground"], ":strips")[0][0], float)
            assert sorted(set(np.round(ground[:, 2], 6))) == ([-0.02, 0.0] if c.kind == "step" else [0.0])
            assert (f"{root}/patch" in static) == (c.kind == "friction")
        for route in ("leglab", "mujoco", "drake"):
            for mode in ("open", "variable", "fixed"):
                assert rows[f"/{c.name}/per_stride/apex_z/{route}_{mode}"] == N
