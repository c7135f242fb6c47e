"""The per-stride markdown of the stride recording (validate.stride.recording.stride_table): each number in
its own column, from hand-made rows (the values put in come out where the header says)."""

from __future__ import annotations

from validate.stride.recording import stride_table


def test_each_number_sits_under_its_header():
    rows = {"mujoco": [{"apex_z_m": 0.3727, "apex_dx_mps": 0.3846, "liftoff_s": 0.2313, "touchdown_s": 0.3652,
                        "slip_m": -1.163e-3, "max_friction_ratio": 10.47, "landing_impulse_Ns": [0.01, 0.19]}],
            "drake": [{"apex_z_m": 0.3727, "apex_dx_mps": 0.3861, "liftoff_s": 0.2314, "touchdown_s": 0.3639,
                       "slip_m": -0.81e-3, "max_friction_ratio": float("nan"), "landing_impulse_Ns": None}]}
    lines = stride_table(rows).splitlines()
    head = [c.strip() for c in next(line for line in lines if line.startswith("| stride")).strip("|").split("|")]
    cells = {line.split("|")[2].strip(): [c.strip() for c in line.strip("|").split("|")]
             for line in lines if line.startswith("| 1 |")}
    col = {name: head.index(name) for name in ("slip [mm]", "max abs(Ff) / Fn", "landing impulse Fn [N s]")}
    mj, dr = next(v for k, v in cells.items() if "MuJoCo" in k), next(v for k, v in cells.items() if "Drake" in k)
    assert (mj[col["slip [mm]"]], mj[col["max abs(Ff) / Fn"]], mj[col["landing impulse Fn [N s]"]]) == ("-1.16", "10.5", "0.19")
    assert (dr[col["max abs(Ff) / Fn"]], dr[col["landing impulse Fn [N s]"]]) == ("-", "-")
    assert all(len(c) == len(head) for c in cells.values())
