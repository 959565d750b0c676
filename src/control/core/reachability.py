"""Reachability of a Jacobian guidance target: the shoulder bound and the irreducible task error.

``UNREACHABLE`` is reported when the target is farther from the shoulder (the origin of the
first solved revolute joint, a fixed point of the reference frame) than the chain can reach (the
sum of the link offsets from there to the tool: a true upper bound, not applied when a solved
joint is prismatic, e.g. ``base="freedoms"``), or when the task error the step cannot remove
(``|W(x_d − x) − WJ e_θ|``) exceeds ``reach_tolerance`` for ``reach_persist`` consecutive
:meth:`~control.core.guidance.JacobianGuidance.update` calls (an RK4 step of
:mod:`control.experiments.kinematic` makes four; :meth:`~control.core.guidance.JacobianGuidance.reset`
clears the count).  The outputs stay finite; ``on_unreachable="warn"`` also issues an
:class:`~control.core.guidance_results.UnreachableWarning`, ``"raise"`` raises
:class:`~control.core.guidance_results.UnreachableError`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin

from control.core.guidance_results import UnreachableError, UnreachableWarning

__all__ = ["Reachability"]


class Reachability:
    """The ``UNREACHABLE`` decision of one guidance (module docstring).

    Args:
        model: the guidance's model.
        frame_id: its tool frame.
        joint_names: its solved joints (the first one names the shoulder in messages).
        tolerance: ``reach_tolerance`` [m, rad]; persist: ``reach_persist`` [updates].
        on_unreachable: ``"status"``, ``"warn"`` or ``"raise"``.

    Attributes:
        shoulder: position [m] of the shoulder (the origin of the first solved revolute joint) in
            the reference frame (world, or B for ``base="moving"``), or None when the reach is
            unbounded.
        reach: reach [m] of the chain from the shoulder (inf: unbounded).
        count: consecutive updates with an irreducible task error.
    """

    def __init__(self, model: pin.Model, frame_id: int, joint_names: tuple[str, ...], tolerance: float,
                 persist: int, on_unreachable: str):  # fmt: skip
        self.joint_names, self.tolerance, self.persist = joint_names, tolerance, persist
        self.on_unreachable = on_unreachable
        self.count = 0
        m = model
        jid = m.frames[frame_id].parentJoint
        chain = []
        while jid > 0:
            chain.append(jid)
            jid = m.parents[jid]
        chain.reverse()
        solved_ids = [m.getJointId(n) for n in joint_names]
        first = next((j for j in chain if j in solved_ids), None)
        prismatic = any(m.joints[j].shortname().startswith("JointModelP") for j in chain if j in solved_ids)
        self.shoulder: np.ndarray | None = None
        self._shoulder: tuple[float, ...] | None = None
        self.reach = math.inf
        if first is None or prismatic:
            return
        k = chain.index(first)
        L = sum(float(np.linalg.norm(m.jointPlacements[j].translation)) for j in chain[k + 1 :])
        self.reach = L + float(np.linalg.norm(m.frames[frame_id].placement.translation))
        # the shoulder's origin is on its own axis, and the joints before it are fixed (or, for
        # base="moving", at their zero state): it is a constant point of the reference frame
        d = m.createData()
        pin.forwardKinematics(m, d, pin.neutral(m))
        self.shoulder = d.oMi[first].translation.copy()
        self._shoulder = tuple(self.shoulder.tolist())

    def reset(self) -> None:
        """Forget the count of updates with an irreducible task error."""
        self.count = 0

    def residual(self, J: np.ndarray, b: np.ndarray, e_q: np.ndarray) -> float:
        """``|b − J e_θ|`` [m, rad], the task error the step cannot remove (0 when ``|b|`` is below
        the tolerance: not evaluated); ``J`` the weighted Jacobian, ``b`` the weighted pose
        error ``W (x_d − x)``, ``e_q`` the step."""
        if b.dot(b) < self.tolerance**2:
            return 0.0
        r = b - J.dot(e_q)
        return math.sqrt(r.dot(r))

    def decide(self, residual: float, target: list[float]) -> bool:
        """UNREACHABLE from the shoulder distance of ``target`` (a position [m] as a list) and
        the persistence of ``residual`` [m, rad] (counted here: one call per update); reports it
        as ``on_unreachable`` says (a warning or :class:`UnreachableError`)."""
        distance, far = math.nan, False
        if self._shoulder is not None:
            x, y, z = target
            c = self._shoulder
            distance = math.sqrt((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2)
            far = distance > self.reach
        self.count = self.count + 1 if residual >= self.tolerance else 0
        unreachable = far or self.count >= self.persist
        if unreachable and self.on_unreachable != "status":
            self._report(distance, residual, far)
        return unreachable

    def _report(self, distance: float, residual: float, far: bool) -> None:
        if far:
            msg = (f"target out of reach: {distance:.4f} m from the shoulder "
                   f"({self.joint_names[0]}), reach {self.reach:.4f} m")  # fmt: skip
        else:
            msg = (f"target out of reach: a task error of {residual:.3g} [m, rad] the Jacobian cannot "
                   f"reduce for {self.count} updates (distance {distance:.4f} m from the shoulder, "
                   f"reach {self.reach:.4f} m)")  # fmt: skip
        if self.on_unreachable == "raise":
            raise UnreachableError(msg, distance, self.reach, residual)
        warnings.warn(msg, UnreachableWarning, stacklevel=5)
