"""Baseline controllers with the same call as the adaptive one (see :mod:`control.core.controller`).

* :class:`GravityCompensation` — τ = ĝ(q) (+ optional friction feed-forward): the thesis'
  hardware "hold" mode (ch. 4), with which a person can guide the arm by hand.
* :class:`PDGravity` — τ = K_p e + K_d ė + ĝ(q), gains shaped by the nominal inertia.
* :class:`ComputedTorque` — τ = M̂(q)(q̈_d + K_d ė + K_p e) + ĉ(q, q̇) + ĝ(q) with a fixed
  (possibly wrong) model: exact linearisation when the model is right.

All take the model whose parameters they *believe* (pass a perturbed copy to study model error)
and a bandwidth ω [rad/s] / damping ratio ζ: K_p = ω² M̂(q), K_d = 2ζω M̂(q).  The position error
is ``e = q_d ⊖ q`` (:meth:`~control.core.controller.TorqueController.joint_error`: ``q_d − q``,
or ``pinocchio.difference`` on a model with continuous joints, whose ``q`` has ``nq`` entries).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from control.core.controller import StepInfo, TorqueController
from youbot_model.dynamics import symmetrised
from youbot_model.validation import as_positive

__all__ = ["ComputedTorque", "GravityCompensation", "PDGravity"]


class GravityCompensation(TorqueController):
    """τ = ĝ(q) [N·m] (+ d̂ q̇ + f̂ tanh(q̇/w) when ``friction=True``): hold the arm aloft.

    The desired trajectory is ignored (it is accepted so that the call is the same).

    Args:
        model: the model whose gravity (and friction) is compensated.
        friction: also feed forward the model's viscous and Coulomb friction along the
            measured velocity (makes hand guiding lighter; off by default).
        coulomb_width: w [rad/s] of the smoothed sign.
    """

    def __init__(self, model: object, friction: bool = False, coulomb_width: float = 0.05,
                 effort_limit: object = None):  # fmt: skip
        super().__init__(model, effort_limit)
        model = self.model  # a RobotWrapper's model
        self.friction = bool(friction)
        self.coulomb_width = as_positive(coulomb_width, "coulomb_width", "rad/s")

    def torque(self, q, dq, q_d, dq_d, ddq_d, dt) -> np.ndarray:
        q, dq, q_d, dq_d, ddq_d = self._inputs(q, dq, q_d, dq_d, ddq_d, dt)
        g = pin.computeGeneralizedGravity(self.model, self.data, q)
        demand = g.copy()
        if self.friction:
            demand += self.model.damping * dq + self.model.friction * np.tanh(dq / self.coulomb_width)
        self._finite_or_raise(demand, (q, "q"), (dq, "dq"))
        tau, sat = self._saturate(demand, dt)
        zero = np.zeros(self.nv)
        self.info = StepInfo(self.joint_error(q, q_d), dq_d - dq, zero, tau, demand, sat,
                             {"gravity": g, "friction": demand - g})  # fmt: skip
        return tau


class PDGravity(TorqueController):
    """τ = K_p(q) e + K_d(q) ė + ĝ(q) with K_p = ω² M̂(q), K_d = 2ζω M̂(q).

    Args:
        model: the believed model (gravity and inertia shaping).
        bandwidth: ω [rad/s]; zeta: damping ratio.
    """

    def __init__(self, model: object, bandwidth: float = 150.0, zeta: float = 1.0,
                 effort_limit: object = None):  # fmt: skip
        super().__init__(model, effort_limit)
        model = self.model  # a RobotWrapper's model
        self.bandwidth = as_positive(bandwidth, "bandwidth", "rad/s", upper=1e5)
        self.zeta = as_positive(zeta, "zeta")

    def torque(self, q, dq, q_d, dq_d, ddq_d, dt) -> np.ndarray:
        q, dq, q_d, dq_d, ddq_d = self._inputs(q, dq, q_d, dq_d, ddq_d, dt)
        w, z = self.bandwidth, self.zeta
        M = symmetrised(pin.crba(self.model, self.data, q))
        g = pin.computeGeneralizedGravity(self.model, self.data, q)
        e, de = self.joint_error(q, q_d), dq_d - dq
        fb = M @ (w * w * e + 2 * z * w * de)
        demand = fb + g
        self._finite_or_raise(demand, (q, "q"), (dq, "dq"), (q_d, "q_d"), (dq_d, "dq_d"))
        tau, sat = self._saturate(demand, dt)
        self.info = StepInfo(e, de, de + w * e, tau, demand, sat, {"gravity": g, "feedback": fb})
        return tau


class ComputedTorque(TorqueController):
    """τ = M̂(q)(q̈_d + K_d ė + K_p e) + ĉ(q, q̇) + ĝ(q), K_p = ω², K_d = 2ζω (fixed model).

    Args:
        model: the believed (fixed, possibly wrong) model.
        bandwidth: ω [rad/s]; zeta: damping ratio.
        friction: also feed forward the model's friction along q̇_d (default off).
    """

    def __init__(self, model: object, bandwidth: float = 150.0, zeta: float = 1.0,
                 friction: bool = False, coulomb_width: float = 0.05,
                 effort_limit: object = None):  # fmt: skip
        super().__init__(model, effort_limit)
        model = self.model  # a RobotWrapper's model
        self.bandwidth = as_positive(bandwidth, "bandwidth", "rad/s", upper=1e5)
        self.zeta = as_positive(zeta, "zeta")
        self.friction = bool(friction)
        self.coulomb_width = as_positive(coulomb_width, "coulomb_width", "rad/s")

    def torque(self, q, dq, q_d, dq_d, ddq_d, dt) -> np.ndarray:
        q, dq, q_d, dq_d, ddq_d = self._inputs(q, dq, q_d, dq_d, ddq_d, dt)
        w, z = self.bandwidth, self.zeta
        e, de = self.joint_error(q, q_d), dq_d - dq
        a = ddq_d + 2 * z * w * de + w * w * e
        demand = pin.rnea(self.model, self.data, q, dq, a).copy()  # M a + c + g
        if self.friction:
            demand += self.model.damping * dq_d + self.model.friction * np.tanh(dq_d / self.coulomb_width)
        self._finite_or_raise(demand, (q, "q"), (dq, "dq"), (q_d, "q_d"), (dq_d, "dq_d"),
                              (ddq_d, "ddq_d"))  # fmt: skip
        tau, sat = self._saturate(demand, dt)
        self.info = StepInfo(e, de, de + w * e, tau, demand, sat, None)
        return tau
