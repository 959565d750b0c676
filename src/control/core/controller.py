"""What every torque controller of the toolkit shares: the call, its checks, the saturation.

A controller is called once per control period from any loop (a simulation, a ROS node, a
real-time thread)::

    tau = ctrl.torque(q, dq, q_d, dq_d, ddq_d, dt)

with the measured joint positions ``q`` [rad] and velocities ``dq`` [rad/s], the desired
trajectory sample ``q_d`` [rad], ``dq_d`` [rad/s], ``ddq_d`` [rad/s²] and the time ``dt`` [s] since
the previous call (the control period).  ``q`` and ``q_d`` are Pinocchio configurations
(``model.nq`` entries: ``(cos θ, sin θ)`` for a continuous joint), the other vectors have
``model.nv``; the position error is ``q_d ⊖ q`` (:meth:`TorqueController.joint_error`,
``q_d − q`` when ``nq == nv``).  It returns the joint torques [N·m] (N for prismatic
joints), always finite and within the model's effort limits.  Bad input raises a
:class:`~youbot_model.exceptions.YoubotError` and never returns a torque.

Saturation that persists does not pass silently: each controller's ``saturation``
(:class:`~control.core.saturation.SaturationMonitor`) counts, per joint, the consecutive calls at
the effort limit and reports an episode of :data:`~control.core.saturation.SATURATION_THRESHOLD`
(50 ms) or longer once, with a :class:`~control.core.saturation.SaturationWarning` and a record
of the logger ``"youbot.saturation"`` (:mod:`control.core.saturation`).
"""

from __future__ import annotations

import math
import numbers
import operator
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from control.core.saturation import SaturationMonitor, joint_names
from youbot_model.exceptions import NonFiniteError, OptionError
from youbot_model.models import as_model
from youbot_model.validation import as_float_vector, as_vector

__all__ = ["PERIOD_RANGE", "StepInfo", "TorqueController", "check_period"]

#: Control periods outside this range [s] are refused as implausible (units mistake).
PERIOD_RANGE = (1e-5, 0.1)

_F64 = np.dtype(np.float64)  # numpy's float64 descriptor is a singleton: `is` is exact
_NDARRAY = np.ndarray
_isfinite = math.isfinite
_gt = operator.gt


class StepInfo(NamedTuple):
    """What the last :meth:`TorqueController.torque` call computed (all joint space).

    Attributes:
        e: position error q_d ⊖ q (nv,) [rad] (q_d − q when nq == nv; see
            :meth:`TorqueController.joint_error`).
        de: velocity error q̇_d − q̇ [rad/s].
        r: filtered error Λe + ė [rad/s] (thesis eq. 43; PD controllers: ė + Λe too).
        tau: the torque returned [N·m], after saturation.
        tau_demand: the torque before saturation [N·m].
        saturated: per joint, whether the demand exceeded the effort limit.
        subnets: per-part torques [N·m] ("inertia", "coriolis", "gravity", "friction",
            "feedback"), or None where not computed.
    """

    e: np.ndarray
    de: np.ndarray
    r: np.ndarray
    tau: np.ndarray
    tau_demand: np.ndarray
    saturated: np.ndarray
    subnets: dict[str, np.ndarray] | None


class TorqueController:
    """Base class: input checks, effort saturation, the last step's :class:`StepInfo`.

    Args:
        model: Pinocchio model of the robot (fixed or yaw/planar base; continuous joints, with
            ``nq != nv``, too: ``q``, ``q_d`` are then (nq,) configurations).
        effort_limit: per-joint torque limits [N·m]; default ``model.effortLimit``.
        saturate: clip the torque at the limits (True, the safe default) or return the demand.

    Attributes:
        saturation: the :class:`~control.core.saturation.SaturationMonitor` of the calls
            (episodes of a joint at its limit; ``ctrl.saturation.threshold`` [s] sets the shortest
            one reported, :data:`~control.core.saturation.SATURATION_THRESHOLD` by default).
    """

    def __init__(self, model: object, effort_limit: object = None, saturate: bool = True):
        m: pin.Model = as_model(model)
        self.model = m
        self.data = m.createData()
        self.nv, self.nq = m.nv, m.nq
        #: nq == nv: the position error is q_d − q (else pin.difference; decided once, here)
        self._euclid = m.nq == m.nv
        limit = m.effortLimit if effort_limit is None else effort_limit
        self.effort_limit = as_vector(limit, self.nv, "effort_limit", "N·m")
        if np.any(self.effort_limit <= 0):
            raise OptionError(f"effort_limit: expected positive limits, got {self.effort_limit}")
        self.saturate = bool(saturate)
        self.info: StepInfo | None = None
        self._shape = (self.nv,)
        self._q_shape = (self.nq,)
        self._any_saturated = False  # set by _saturate
        self.saturation = SaturationMonitor(joint_names(m), self.effort_limit)
        if not self._euclid:  # the configuration check replaces the one-shape check
            self.is_loop_call = self._is_loop_call_configuration  # type: ignore[method-assign]

    # ------------------------------------------------------------------ checks
    def _inputs(self, q, dq, q_d, dq_d, ddq_d, dt) -> tuple[np.ndarray, ...]:
        """The five vectors as float64 arrays (q, q_d of shape (nq,), the others (nv,)), all
        finite, and a plausible dt.

        Finiteness costs one sum per vector: a NaN or infinity anywhere makes the total
        non-finite (a non-finite joint angle does not always reach Pinocchio's outputs, so the
        inputs themselves are checked).
        """
        if self.is_loop_call(q, dq, q_d, dq_d, ddq_d, dt) and _isfinite(
                sum(q.tolist()) + sum(dq.tolist()) + sum(q_d.tolist()) + sum(dq_d.tolist())
                + sum(ddq_d.tolist())):  # fmt: skip
            return q, dq, q_d, dq_d, ddq_d  # the loop's case: one Python sum, no numpy call
        n, nq = self.nv, self.nq
        out = []
        total = 0.0
        for x, name, k in ((q, "q", nq), (dq, "dq", n), (q_d, "q_d", nq), (dq_d, "dq_d", n),
                           (ddq_d, "ddq_d", n)):  # fmt: skip
            a = as_float_vector(x, k, name)  # NaN/inf: checked below, all five in one sum
            out.append(a)
            total += float(a.sum())
        if not math.isfinite(total):  # (a sum of finite values may overflow: then nothing raises)
            for name, a in zip(("q", "dq", "q_d", "dq_d", "ddq_d"), out, strict=True):
                if not np.isfinite(a).all():
                    raise NonFiniteError(f"{name}: expected finite values, got {np.array2string(a)}")
        check_period(dt)
        return tuple(out)

    def is_loop_call(self, q, dq, q_d, dq_d, ddq_d, dt) -> bool:
        """Whether the arguments of a :meth:`torque` call are what a loop passes: float64 numpy
        arrays of shape (nv,) (``q``, ``q_d``: (nq,)) and a Python float period in
        :data:`PERIOD_RANGE` [s].  Only their types and shapes are looked at, not their values
        (the compiled kernels check those), so such arguments can go to a kernel without
        conversion."""
        shape = self._shape
        return (type(q) is type(dq) is type(q_d) is type(dq_d) is type(ddq_d) is _NDARRAY
                and q.shape == dq.shape == q_d.shape == dq_d.shape == ddq_d.shape == shape
                and q.dtype is _F64 and dq.dtype is _F64 and q_d.dtype is _F64 and dq_d.dtype is _F64
                and ddq_d.dtype is _F64 and type(dt) is float
                and PERIOD_RANGE[0] <= dt <= PERIOD_RANGE[1])  # fmt: skip

    def _is_loop_call_configuration(self, q, dq, q_d, dq_d, ddq_d, dt) -> bool:
        """:meth:`is_loop_call` of a model with ``nq != nv`` (q, q_d (nq,), the others (nv,))."""
        shape = self._shape
        return (type(q) is type(dq) is type(q_d) is type(dq_d) is type(ddq_d) is _NDARRAY
                and q.shape == q_d.shape == self._q_shape and dq.shape == dq_d.shape == ddq_d.shape == shape
                and q.dtype is _F64 and dq.dtype is _F64 and q_d.dtype is _F64 and dq_d.dtype is _F64
                and ddq_d.dtype is _F64 and type(dt) is float
                and PERIOD_RANGE[0] <= dt <= PERIOD_RANGE[1])  # fmt: skip

    def joint_error(self, q: np.ndarray, q_d: np.ndarray) -> np.ndarray:
        """The position error ``q_d ⊖ q`` (nv,) [rad or m] of the configurations ``q``, ``q_d``
        (nq,): ``pinocchio.difference(model, q, q_d)``, which is ``q_d − q`` on revolute and
        prismatic joints and the shortest signed angle in [−π, π] on a continuous joint.  The
        arguments must be float64 arrays of shape (nq,) (as :meth:`torque` passes them)."""
        if self._euclid:
            return q_d - q
        return pin.difference(self.model, q, q_d)

    def _finite_or_raise(self, tau: np.ndarray, *arrays: tuple[np.ndarray, str]) -> None:
        """A NaN or infinity in any input reaches the torque; name the culprit."""
        if _isfinite(sum(tau.tolist())) or np.isfinite(tau).all():
            return
        for a, name in arrays:
            if not np.isfinite(a).all():
                raise NonFiniteError(f"{name}: expected finite values, got {np.array2string(a)}")
        raise NonFiniteError(f"the torque demand is not finite ({np.array2string(tau)}) for finite "
                             "inputs: the controller's model or weights are corrupt")  # fmt: skip

    def _saturate(self, tau: np.ndarray, dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(the torque clipped at the limits, which joints exceeded them); ``tau`` itself when
        none did (tested on Python floats: one pass, no numpy call in that common case).  With
        the call's period ``dt`` [s] the call is booked in :attr:`saturation` (a subclass that
        passes none books nothing)."""
        if not any(map(_gt, map(abs, tau.tolist()), self.effort_limit.tolist())):
            self._any_saturated = False
            self.saturation.update(dt)
            return tau, np.zeros(self.nv, dtype=bool)
        self._any_saturated = True
        lim = self.effort_limit
        sat = np.abs(tau) > lim
        self.saturation.update(dt, sat.tolist())
        if self.saturate:  # np.clip(tau, -lim, lim) without its Python-level wrapper
            return np.minimum(np.maximum(tau, -lim), lim), sat
        return tau, sat

    def reset(self) -> None:
        """Forget the last step and the saturation episodes (:attr:`saturation` restarts at 0 s;
        adaptive controllers also restore their initial weights)."""
        self.info = None
        self.saturation.restart()

    def torque(self, q, dq, q_d, dq_d, ddq_d, dt) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


def check_period(dt: object) -> float:
    """``dt`` as a float in :data:`PERIOD_RANGE` [s], or :class:`OptionError`.

    ``dt`` must be a real number (``int``, ``float``, a numpy integer or float, a 0-d array of
    one; not a bool, a string such as ``"0.001"`` or a complex number)."""
    array0 = isinstance(dt, np.ndarray) and dt.shape == () and dt.dtype.kind in "iuf"
    if not (isinstance(dt, numbers.Real) or array0) or isinstance(dt, (bool, np.bool_)):
        raise OptionError(f"dt: expected a control period in seconds (a real number), got {dt!r}")
    try:
        T = float(dt)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise OptionError(f"dt: expected a control period in seconds, got {dt!r}") from None
    lo, hi = PERIOD_RANGE
    if not (math.isfinite(T) and lo <= T <= hi):
        raise OptionError(f"dt: expected a control period in [{lo:g}, {hi:g}] s, got {dt!r}")
    return T
