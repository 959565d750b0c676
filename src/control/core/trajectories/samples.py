"""The desired states every trajectory returns: :class:`CartesianSample` and :class:`JointSample`.

Every Cartesian trajectory returns a :class:`CartesianSample` — the desired state the thesis'
Jacobian guidance starts from (thesis eq. (19): desired pose, its velocity and acceleration) —
and every joint trajectory a :class:`JointSample` (``q_d, q̇_d, q̈_d`` of thesis eqs. (21)–(23)).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from youbot_model.screws import log_so3

__all__ = ["CartesianSample", "JointSample"]


class CartesianSample(NamedTuple):
    """A desired effector state: pose, twist and its rate (thesis eq. (19): ``x_d, ẋ_d, ẍ_d``).

    Attributes:
        p: position (3,) [m], world frame.
        R: orientation (3, 3), effector axes in world coordinates.
        v: linear velocity ``ṗ`` (3,) [m/s], world frame.
        w: angular velocity (3,) [rad/s], world frame, ``Ṙ = ŵ R``.
        a: linear acceleration ``p̈`` (3,) [m/s²], world frame.
        dw: angular acceleration ``ẇ`` (3,) [rad/s²], world frame.

    (:meth:`~control.core.trajectories.cartesian.ObjectCapture.sample_in_base` returns the same
    fields expressed in the moving base frame instead of the world.)
    """

    p: np.ndarray
    R: np.ndarray
    v: np.ndarray
    w: np.ndarray
    a: np.ndarray
    dw: np.ndarray

    def pose_vector(self) -> np.ndarray:
        """``x = [p; ωθ]`` (6,) [m, rad] of thesis eq. (19), ``ωθ = log R`` (θ in [0, π])."""
        return np.concatenate([self.p, log_so3(self.R)])

    def twist(self) -> np.ndarray:
        """``[v; w]`` (6,) [m/s, rad/s], world frame (the ``ξ = [v; ω]`` order of the screws).

        This is the velocity the geometric Jacobian maps to (thesis eq. (21) uses it as
        ``ẋ_d``); it is *not* the time derivative of :meth:`pose_vector`'s ``ωθ``.
        """
        return np.concatenate([self.v, self.w])

    def twist_rate(self) -> np.ndarray:
        """``[a; dw]`` (6,) [m/s², rad/s²], world frame: the time derivative of :meth:`twist`."""
        return np.concatenate([self.a, self.dw])


class JointSample(NamedTuple):
    """A desired joint state (``q_d, q̇_d, q̈_d`` of thesis eqs. (21)–(23)).

    Attributes:
        q: joint positions (n,) [rad] (m for prismatic joints).
        dq: joint velocities (n,) [rad/s] (m/s).
        ddq: joint accelerations (n,) [rad/s²] (m/s²).

    :meth:`~control.core.trajectories.excitation.Excitation.sample_many` fills the same fields with
    (N, n) arrays.
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
