"""The free-toe leg built in Pinocchio (independent rigid-body code), for the tests that check leglab's chain."""

from __future__ import annotations

import numpy as np
import pinocchio as pin  # a pinned test dependency: its absence fails, never skips

from leglab.model.params import Params


def free_toe_chain(p: Params):
    """(model, {"foot", "shank", "thigh"}: joint ids, t): the planar leg, toe slides first, the rack a point mass
    at the hip.

    Joints are relative rotations about y; R_y(theta) maps z to (sin theta, cos theta), so the segment
    angles are theta3 = -phi3 (foot), theta2 = phi2 (shank), theta1 = -phi1 (thigh); t maps
    (x, z, phi1, phi2, phi3) to Pinocchio's (x, z, foot, ankle, knee) coordinates.
    """
    leg = p.leg
    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -leg.g])
    massless = pin.Inertia(0.0, np.zeros(3), np.zeros((3, 3)))
    j = 0
    for name, joint in (("toe_x", pin.JointModelPX()), ("toe_z", pin.JointModelPZ())):
        j = model.addJoint(j, joint, pin.SE3.Identity(), name)
        model.appendBodyToJoint(j, massless, pin.SE3.Identity())
    ids = {}
    for name, offset, mass, com, inertia in (("foot", 0.0, leg.m3, leg.l3 - leg.ls3, leg.J3),
                                             ("shank", leg.l3, leg.m2, leg.l2 - leg.ls2, leg.J2),
                                             ("thigh", leg.l2, leg.m1, leg.l1 - leg.ls1, leg.J1)):
        j = model.addJoint(j, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.0, 0.0, offset])), name)
        model.appendBodyToJoint(j, pin.Inertia(mass, np.array([0.0, 0.0, com]), np.diag([inertia] * 3)),
                                pin.SE3.Identity())
        ids[name] = j
    model.appendBodyToJoint(j, pin.Inertia(leg.m, np.array([0.0, 0.0, leg.l1]), np.zeros((3, 3))), pin.SE3.Identity())
    t = np.zeros((5, 5))
    t[0, 0] = t[1, 1] = 1.0
    t[2, 4] = -1.0
    t[3, 3] = t[3, 4] = 1.0
    t[4, 2] = t[4, 3] = -1.0
    return model, ids, t
