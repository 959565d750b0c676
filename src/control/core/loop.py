"""One Cartesian control period in one call: Jacobian guidance, then adaptive torque.

The loop of the thesis (Fig. 3-1) per period: the desired effector state ``sample`` and the
measured ``(q, q̇)`` give the joint targets of thesis eqs. (21)–(22) through
:class:`~control.core.guidance.JacobianGuidance`; the targets ``q_d = q + e_θ``, ``q̇_d``, ``q̈_d``
give the torque of :class:`~control.core.adaptive.AdaptiveController` (thesis eqs. 43–64;
``q_d = q ⊕ e_θ``, ``pinocchio.integrate``, on a model with continuous joints)::

    loop = CartesianLoop(JacobianGuidance(robot), AdaptiveController(robot.model))
    tau = loop.step(q, dq, sample, 1e-3)          # every period [N·m]
    loop.guidance_result, loop.controller.info    # what the step computed

``step`` is exactly ``guidance.update`` followed by ``controller.torque`` (same checks, errors
and results); when both run compiled (:mod:`control.core.fastpath`) the two kernels are called back
to back from one Python call (``control.core.fastpath``: ``cartesian_step``), for any number of
joints.
"""

from __future__ import annotations

import numpy as np

from control.core import fastpath
from control.core.adaptive import AdaptiveController
from control.core.guidance import GuidanceResult, JacobianGuidance, sample_fields
from youbot_model.configuration import is_euclidean
from youbot_model.exceptions import OptionError

__all__ = ["CartesianLoop"]


class CartesianLoop:
    """Guidance and adaptive torque control of the same joints, one :meth:`step` per period.

    Args:
        guidance: the Jacobian guidance; it must solve every joint of the controller's model,
            in order (``base="arm"`` or ``"freedoms"``).
        controller: the adaptive controller of that model.

    Raises:
        OptionError: the guidance does not solve the controller's joints.
    """

    def __init__(self, guidance: JacobianGuidance, controller: AdaptiveController):
        if not isinstance(guidance, JacobianGuidance) or not isinstance(controller, AdaptiveController):
            raise OptionError(f"CartesianLoop(guidance, controller): expected a JacobianGuidance and an "
                              f"AdaptiveController, got {type(guidance).__name__}, "
                              f"{type(controller).__name__}")  # fmt: skip
        if guidance.n != controller.nv or not np.array_equal(guidance.v_indices, np.arange(controller.nv)):
            raise OptionError(f"the guidance solves joints {guidance.joint_names}, the controller drives "
                              f"{controller.nv} joints: they must be the same, in order")  # fmt: skip
        self.guidance, self.controller = guidance, controller
        self._euclid = is_euclidean(controller.model)  # q_d = q + e_θ (else guidance.target_configuration)
        self._result: GuidanceResult | None = None
        self._raw: tuple | None = None
        self._info = np.empty(fastpath.INFO_SIZE)  # the guidance kernel's info vector

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs both halves in the compiled kernels (not with
        ``on_unreachable="raise"``: the guidance must raise before the controller updates)."""
        g, c = self.guidance, self.controller
        return g.compiled and c.compiled and g.on_unreachable != "raise"

    def step(self, q: np.ndarray, dq: np.ndarray, sample, dt: float) -> np.ndarray:
        """The torque [N·m] for the measured joint state and the desired effector state.

        Args:
            q, dq: measured joint positions [rad] ((nq,): the configuration) and velocities
                [rad/s] (nv,) of the guidance's joints.
            sample: :class:`~control.core.trajectories.CartesianSample` (world frame).
            dt: the control period [s].

        Returns:
            (nv,) torque, finite and within the effort limits.
        """
        g, c = self.guidance, self.controller
        if self.compiled and c.is_loop_call(q, dq, q, dq, dq, dt):  # float64 (nv,) arrays, a float dt
            fp = fastpath
            p_d, R_d, v_d, w_d, a_d, dw_d = sample_fields(sample)
            X, e_x, out = np.empty(g.kernel_output_shape), np.empty(6), np.empty(c.kernel_output_shape)
            fl = fp.ext.cartesian_step(g.kernel, c.kernel, q, dq, p_d, R_d, v_d, w_d, a_d, dw_d, dt,
                                       c.weights_vector, X, e_x, self._info, out)  # fmt: skip
            gfl, cfl = fl & fp.STEP_GUIDANCE_MASK, fl >> fp.STEP_CONTROLLER_SHIFT
            if not (gfl & (fp.G_NONFINITE | fp.G_REDIRECT) or cfl & fp.A_NONFINITE):
                info = self._info.tolist()
                unreachable = g.record_compiled_update(info, p_d.tolist())
                self._raw, self._result = (gfl, X, e_x, info, unreachable), None
                return c.record_kernel_step(cfl, out, dt)
        # the Python composition: also names the culprit of a non-finite input or sample
        res = g.update(q, dq, sample)
        self._raw, self._result = None, res
        q_d = q + res.e_q if self._euclid else g.target_configuration(q, res.e_q)
        return c.torque(q, dq, q_d, res.dq_d, res.ddq_d, dt)

    @property
    def guidance_result(self) -> GuidanceResult | None:
        """The :class:`~control.core.guidance.GuidanceResult` of the last :meth:`step`."""
        if self._raw is not None:
            fl, X, e_x, info, unreachable = self._raw
            self._result = self.guidance.result_from_kernel(fl, X, e_x, info, unreachable)
            self._raw = None
        return self._result
