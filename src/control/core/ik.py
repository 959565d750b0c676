"""Inverse kinematics by Gauss–Newton least squares, used once to put a start pose on a trajectory.

(The controllers never solve IK while running: they follow the thesis' Jacobian guidance.)
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

import youbot_model as ym
from youbot_model.models import as_model
from youbot_model.validation import as_vector

__all__ = ["solve_pose"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def solve_pose(
    model: object,
    p_d: object,
    R_d: object,
    q_guess: object,
    tool_frame: str = ym.TOOL_FRAME,
    joints: tuple[str, ...] | None = None,
    iterations: int = 100,
    tol: float = 1e-14,
) -> tuple[np.ndarray, float]:
    """Joint positions putting the tool at ``(p_d, R_d)``: Gauss–Newton least squares on the FK.

    Independent of the guidance: plain Pinocchio forward kinematics and world-aligned
    Jacobian, error ``[p_d − p; log(R_d Rᵀ)]`` [m, rad], step ``lstsq(J, e)`` (a velocity, applied
    with ``pinocchio.integrate`` on a model with continuous joints), only over
    ``joints`` (default all; the others keep ``q_guess``).  For a pose the joints cannot
    reach exactly it converges to the least-squares compromise.

    Args:
        model: RobotWrapper or pinocchio Model.
        p_d: position (3,) [m], world frame.  R_d: orientation (3, 3).
        q_guess: full configuration (nq,) to start from [rad, m].
        tool_frame: frame to place.
        joints: names of the joints to move.
        iterations: Gauss–Newton iterations at most.
        tol: stop when the error norm is below it [m, rad].

    Returns:
        ``(q, error)``: the configuration (nq,) and the final error norm [m, rad].
    """
    m: pin.Model = as_model(model)
    d = m.createData()
    fid = m.getFrameId(tool_frame)
    q = as_vector(q_guess, m.nq, "q_guess", "rad").copy()
    p_d = as_vector(p_d, 3, "p_d", "m")
    R_d = np.asarray(R_d, dtype=np.float64)
    names = list(m.names)[1:] if joints is None else list(joints)
    idx = [m.joints[m.getJointId(n)].idx_v for n in names]
    err = math.inf
    for _ in range(iterations):
        pin.framesForwardKinematics(m, d, q)
        M = d.oMf[fid]
        e = np.concatenate((p_d - M.translation, pin.log3(R_d @ M.rotation.T)))
        err = float(np.linalg.norm(e))
        if err < tol:
            break
        J = pin.computeFrameJacobian(m, d, q, fid, _LWA)[:, idx]
        if m.nq == m.nv:
            q[idx] += np.linalg.lstsq(J, e, rcond=None)[0]
        else:  # continuous joints: the step is a velocity (nv), q ⊕ step
            v = np.zeros(m.nv)
            v[idx] = np.linalg.lstsq(J, e, rcond=None)[0]
            q = pin.integrate(m, q, v)
    return q, err
