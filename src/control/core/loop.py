"""One Cartesian control period in one call: Jacobian guidance, then adaptive torque.

The loop of the thesis (Fig. 3-1) per period: the desired effector state ``sample`` and the
measured ``(q, q̇)`` give the joint targets of thesis eqs. (21)–(22) through
:class:`~control.core.guidance.JacobianGuidance`; the targets ``q_d = q + e_θ``, ``q̇_d``, ``q̈_d``
give the torque of :class:`~control.core.adaptive.AdaptiveController` (thesis eqs. 43–64)::

    loop = CartesianLoop(JacobianGuidance(robot), AdaptiveController(robot.model))
    tau = loop.step(q, dq, sample, 1e-3)          # every period [N·m]
    loop.guidance_result, loop.controller.info    # what the step computed

``step`` is exactly ``guidance.update`` followed by ``controller.torque`` (same checks, errors
and results); when both run compiled (:mod:`control.core.fastpath`) the two kernels are called back
to back from one Python call, which is what makes the period short (``tools/bench.py``).
"""

from __future__ import annotations

import numpy as np

from control.core import fastpath
from control.core.adaptive import AdaptiveController
from control.core.guidance import _K_NONFINITE, _K_REDIRECT, GuidanceResult, JacobianGuidance, _sample_fields
from youbot_model.exceptions import OptionError

__all__ = ["CartesianLoop"]

_GUIDANCE_STOP = _K_NONFINITE | _K_REDIRECT  # the guidance kernel hands over to the Python code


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
        self._result: GuidanceResult | None = None
        self._raw: tuple | None = None

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs both halves in the compiled kernels (not with
        ``on_unreachable="raise"``: the guidance must raise before the controller updates)."""
        g, c = self.guidance, self.controller
        return g.compiled and c.compiled and g.on_unreachable != "raise" and c.nv <= 8

    def step(self, q: np.ndarray, dq: np.ndarray, sample, dt: float) -> np.ndarray:
        """The torque [N·m] for the measured joint state and the desired effector state.

        Args:
            q, dq: measured joint positions [rad] and velocities [rad/s] (the guidance's joints).
            sample: :class:`~control.core.trajectories.CartesianSample` (world frame).
            dt: the control period [s].

        Returns:
            (nv,) torque, finite and within the effort limits.
        """
        g, c = self.guidance, self.controller
        if self.compiled and c._loop_arrays(q, dq, q, dq, dq, dt):  # float64 (nv,) arrays, a float dt
            p_d, R_d, v_d, w_d, a_d, dw_d = _sample_fields(sample)
            X, e_x, out = np.empty(g._X_shape), np.empty(6), np.empty(c._out_shape)
            fl = fastpath.ext.cartesian_step(g._kernel, c._kernel, q, dq, p_d, R_d, v_d, w_d, a_d, dw_d, dt,
                                             c.weights_vector, X, e_x, g._info, out)  # fmt: skip
            cfl = fl >> 24
            if not (fl & _GUIDANCE_STOP or cfl & 1):
                g._last_compiled = True
                raw = (fl & 0xFFFFFF, X, e_x, g._info.tolist())
                unreachable = g._reach_decision(raw[3][3], p_d.tolist())
                self._raw, self._result = (*raw, unreachable), None
                c._any_saturated = cfl & 2
                c._rows = out
                return out[3]
        # the Python composition: also names the culprit of a non-finite input or sample
        res = g.update(q, dq, sample)
        self._raw, self._result = None, res
        return c.torque(q, dq, q + res.e_q, res.dq_d, res.ddq_d, dt)

    @property
    def guidance_result(self) -> GuidanceResult | None:
        """The :class:`~control.core.guidance.GuidanceResult` of the last :meth:`step`."""
        if self._raw is not None:
            fl, X, e_x, info, unreachable = self._raw
            self._result = self.guidance._result_from_kernel(fl, X, e_x, info, unreachable)
            self._raw = None
        return self._result
