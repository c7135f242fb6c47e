"""The consistent plan's passive-ankle residual, recomputed by an independent rigid-body code.

Pinocchio (its own RNEA, not leglab's or MuJoCo's equations) is given the Table I chain rooted at
the toe and the motion read back from plan.csv. The torque the ankle needs beyond the spring,
row phi3 of its inverse dynamics, must equal plan.csv's ``ankle_residual`` (about 1e-3 N m at the
default plan): that residual is the plan's own, the cost of the planner linearising row 3 in phi
to set k(t), not an artefact of either engine.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin  # a pinned test dependency: its absence fails, never skips


def _chain(p) -> "pin.Model":
    """Toe pivot -> foot -> (ankle) shank -> (knee) thigh; the rack a point mass m at the hip.

    Three revolute joints about +y; joint angles theta = A q with q = (phi1, phi2, phi3) (design
    notes Sec. 2: a rotation a about +y maps the segment axis (0, 0, 1) to (sin a, 0, cos a)).
    """
    leg = p.leg
    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -leg.g])
    parent = 0
    place = pin.SE3.Identity()
    segments = [("foot", leg.l3, leg.m3, leg.ls3, leg.J3), ("shank", leg.l2, leg.m2, leg.ls2, leg.J2),
                ("thigh", leg.l1, leg.m1, leg.ls1, leg.J1)]
    for name, length, mass, ls, inertia in segments:
        jid = model.addJoint(parent, pin.JointModelRY(), place, name)
        com = np.array([0.0, 0.0, length - ls])  # ls from the segment's upper joint
        body = pin.Inertia(mass, com, np.diag([inertia, inertia, inertia]))
        if name == "thigh":  # the rack: a point mass at the hip, no rotational inertia of its own
            body = body + pin.Inertia(leg.m, np.array([0.0, 0.0, length]), np.zeros((3, 3)))
        model.appendBodyToJoint(jid, body, pin.SE3.Identity())
        parent, place = jid, pin.SE3(np.eye(3), np.array([0.0, 0.0, length]))
    return model


# theta = (toe, ankle, knee) about +y = (-phi3, phi2 + phi3, -(phi1 + phi2)).
A = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 1.0], [-1.0, -1.0, 0.0]])


def test_pinocchio_gives_the_consistent_plans_ankle_residual_from_plan_csv(tmp_path: Path) -> None:
    from leglab.model.params import default_params
    from leglab.stance.plan_io import write_plan
    from leglab.stance.planner import plan_stance

    p = default_params()
    assert p.plan.formulation == "consistent" and p.spring.law == "torsional"
    write_plan(tmp_path, p, plan_stance(p))
    csv = np.genfromtxt(tmp_path / "plan.csv", delimiter=",", names=True)
    q = np.stack([csv["phi1"], csv["phi2"], csv["phi3"]])
    qd = np.stack([csv["dphi1"], csv["dphi2"], csv["dphi3"]])
    qdd = np.stack([csv["ddphi1"], csv["ddphi2"], csv["ddphi3"]])
    model = _chain(p)
    data = model.createData()
    l30 = p.spring.l30
    out = np.empty((3, q.shape[1]))
    for i in range(q.shape[1]):
        tau_theta = pin.rnea(model, data, A @ q[:, i], A @ qd[:, i], A @ qdd[:, i])
        # Virtual work: Q_q = A^T tau_theta; the torsional spring's potential 1/2 k l30^2 (phi3 - phi1)^2
        # takes dV/dq = k l30^2 phi (-1, 0, 1) of what the joints must supply.
        spring = csv["k"][i] * l30**2 * (q[2, i] - q[0, i]) * np.array([-1.0, 0.0, 1.0])
        out[:, i] = A.T @ tau_theta + spring
    np.testing.assert_allclose(out[0], csv["tau1"], rtol=0, atol=1e-9 * np.abs(csv["tau1"]).max())
    np.testing.assert_allclose(out[1], csv["tau2"], rtol=0, atol=1e-9 * np.abs(csv["tau2"]).max())
    np.testing.assert_allclose(out[2], csv["ankle_residual"], rtol=0, atol=1e-9)
    # The number itself: about 1e-3 N m (models/README.md), small beside tau1's ~2.3 N m peak
    # but not zero: the plan is realizable with a passive ankle only to this residual.
    assert 5e-4 < np.abs(out[2]).max() < 2e-3
