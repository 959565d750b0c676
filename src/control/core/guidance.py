"""Jacobian guidance: joint targets from Cartesian goals (thesis eqs. (11)–(13), (19)–(22), (72)).

:class:`JacobianGuidance` turns a desired effector state (a
:class:`~control.core.trajectories.CartesianSample`: pose, twist and twist rate, world frame) and the
measured joint state into the joint-space quantities of thesis eqs. (21)–(22)::

    e_θ  = J⁺ W (x_d − x)           joint error estimate          (eqs. 13, 21, 72)
    q̇_d = J⁺ W ẋ_d                desired joint velocity        (eq. 21)
    q̈_d = J⁺ W (ẍ_d − J̇ q̇)        desired joint acceleration    (eq. 22)

where ``J⁺`` is the damped least-squares inverse of the weighted task Jacobian ``W J`` (the
weighted least-squares solution; see :class:`TaskWeights` for the thesis' literal eq. (72)).

Frames and units.  Velocities are world-aligned twists at the tool point, ``[v; ω]`` with
``v = ṗ`` [m/s] and ``ω`` [rad/s] the world-frame angular velocity (``Ṙ = ω̂R``): the Jacobian is
Pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobian (thesis eq. (18)), ``J̇q̇`` Pinocchio's
classical frame acceleration at zero joint acceleration (exactly ``J̇q̇`` for ``[ṗ; ω]``).
The pose error is ``x_d − x = [p_d − p; e_R]`` [m, rad] with ``e_R`` from one of three
orientation errors (:data:`ORIENTATIONS`: ``"log"``, the default, ``log(R_d Rᵀ)``; the thesis'
``"exp9"`` and ``"zyz"`` coordinates, differenced), described in :mod:`control.core.orientation`.

Singularity robustness: damped least squares with the damping of Nakamura and Hanafusa (1986) as
refined by Maciejewski and Klein (1988), parameters :class:`Damping` (ε = 0.02, λ_max = 0.04);
joint limits (``limits=``): ``"clamp"``, ``"redirect"`` or ``"off"``.  Both are described, and
implemented, in :mod:`control.core.least_squares`.

Reachability: ``UNREACHABLE`` when the target is out of reach (farther from the shoulder than
the chain reaches, or an error the step cannot remove for ``reach_persist`` updates;
:mod:`control.core.reachability`); ``on_unreachable="warn"`` also issues an
:class:`UnreachableWarning`, ``"raise"`` raises :class:`UnreachableError`.

Inputs are checked at every update, in Python for both the Python code and the kernel
(:func:`sample_fields`; :class:`ShapeError`, :class:`NonFiniteError` and :class:`OptionError`
name the argument): finite values, ``sample.R`` a rotation (orthonormal within 1e-6, det > 0),
the sample's vectors within :data:`SAMPLE_BOUNDS` (|p| ≤ 1e4 m, |v| ≤ 1e5 m/s, |ω| ≤ 1e5 rad/s,
|a| ≤ 1e7 m/s², |ω̇| ≤ 1e7 rad/s²).  The joint targets returned are always finite: an update
whose arithmetic overflows (e.g. an absurd ``dq``) raises :class:`NonFiniteError` instead.

The compiled kernel (:mod:`control.core.fastpath`) runs :meth:`~JacobianGuidance.update` in
the configurations it implements (``"log"``, every model joint solved), the same arithmetic.

The pieces live in :mod:`control.core.guidance_results` (status, result, damping, errors),
:mod:`control.core.orientation` (the orientation errors), :mod:`control.core.task_space` (task
weights, samples), :mod:`control.core.least_squares` (the damped solve, joint limits) and
:mod:`control.core.reachability`; their public names are re-exported here.

Mobile base (``base=``, planar models):

* ``"moving"`` (the thesis' proposal): the reference frame travels with the base.  The base
  joints have zero state (``q_base ≡ 0``: the model's world frame is the inertial frame that
  coincides with the base frame B at this instant) and a *known* velocity ``base_velocity``
  ``(vx, vy, wz)`` in B.  ``q``, ``dq`` and the outputs hold the arm joints only.  The sample
  is the desired motion relative to the world expressed in B (see :func:`express_in_base`): the
  arm's task velocity is ``ẋ_d − J_b q̇_b`` and its acceleration ``ẍ_d − J_b q̈_b − J̇q̇`` with
  the base velocity in ``J̇q̇``.  With ``sample_rates="relative"`` the sample holds instead the
  time derivatives of the B coordinates (as :meth:`control.core.trajectories.ObjectCapture.sample_in_base`
  returns them), which already contain the base motion; then ``base_velocity`` is not used.
* ``"freedoms"``: the base joints are ordinary columns of the Jacobian (8 for the planar model),
  commanded like the arm's; the task is then full rank 6 wherever the tool axis is not
  vertical.
* ``"arm"``: fixed and yaw models; the yaw joint is an ordinary joint (the thesis' six-joint
  simulation).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from control.core import fastpath
from control.core.guidance_results import (
    BASE_MODES,
    LIMIT_MODES,
    PLANAR_BASE,
    SAMPLE_RATES,
    STATUS_FLAGS,
    UNREACHABLE_MODES,
    Damping,
    GuidanceResult,
    GuidanceStatus,
    UnreachableError,
    UnreachableWarning,
)
from control.core.least_squares import (
    clamp_into_limits,
    damped_least_squares,
    predicted_outside,
    redirect_around_limits,
)
from control.core.orientation import (
    ORIENTATION_ERRORS,
    ORIENTATION_TOL,
    ORIENTATIONS,
    orientation_error,
    zyz_angles,
)
from control.core.reachability import Reachability
from control.core.task_space import (
    SAMPLE_BOUNDS,
    SAMPLE_FIELDS,
    TaskWeights,
    express_in_base,
    sample_fields,
    unrealisable_rotation_axis,
    vector3,
)
from control.core.trajectories import CartesianSample
from youbot_model.configuration import JointCoordinates
from youbot_model.exceptions import NonFiniteError, OptionError, UnknownNameError
from youbot_model.models import as_model
from youbot_model.robots import tool_frame as resolve_tool_frame
from youbot_model.validation import as_positive, as_vector

__all__ = [
    "BASE_MODES",
    "LIMIT_MODES",
    "ORIENTATIONS",
    "ORIENTATION_TOL",
    "PLANAR_BASE",
    "SAMPLE_BOUNDS",
    "SAMPLE_FIELDS",
    "SAMPLE_RATES",
    "UNREACHABLE_MODES",
    "Damping",
    "GuidanceResult",
    "GuidanceStatus",
    "JacobianGuidance",
    "TaskWeights",
    "UnreachableError",
    "UnreachableWarning",
    "express_in_base",
    "orientation_error",
    "sample_fields",
    "unrealisable_rotation_axis",
    "zyz_angles",
]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_F64 = np.dtype(np.float64)  # numpy's float64 descriptor is a singleton: `is` is exact
_NDARRAY = np.ndarray
_isfinite = math.isfinite
# the flags as plain ints for the loop (cheaper than IntFlag arithmetic)
_NEAR_SINGULAR, _JOINT_LIMIT, _UNREACHABLE = 1, 2, 4


def _choice(value: object, valid: tuple[str, ...], kind: str) -> str:
    if not isinstance(value, str) or value not in valid:
        raise UnknownNameError(kind, value, valid)
    return value


def _nonneg(x: object, name: str, unit: str) -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise OptionError(f"{name}: expected a number >= 0 [{unit}], got {x!r}") from exc
    if not (math.isfinite(v) and v >= 0.0):
        raise OptionError(f"{name}: expected a finite number >= 0 [{unit}], got {x!r}")
    return v


class JacobianGuidance:
    """Jacobian guidance of a Pinocchio model's tool frame (see the module docstring).

    Args:
        model: ``pinocchio.RobotWrapper`` or ``pinocchio.Model``, e.g. ``youbot_model.load(...)``
            (continuous joints, ``nq != nv``: ``q`` is then the (nq,) configuration, and
            ``base="moving"`` is not available).
        tool_frame: the guided frame (default :func:`youbot_model.tool_frame`'s: the
            RobotWrapper's ``tool_frame``, ``gripper_tip`` for the youBot, else the model's
            last frame).
        orientation: ``"log"``, ``"exp9"`` or ``"zyz"`` (module docstring).
        task_weights: None (the full 6-D task), a :class:`TaskWeights`, a (6,) diagonal or a
            (k, 6) selection matrix (weighted least squares, see :class:`TaskWeights`).
        damping: :class:`Damping` or ``(epsilon, lambda_max)``.
        limits: ``"clamp"``, ``"redirect"`` or ``"off"`` (module docstring).
        on_unreachable: ``"status"`` (flag only), ``"warn"`` (:class:`UnreachableWarning`) or
            ``"raise"`` (:class:`UnreachableError`).
        base: ``"arm"``, ``"moving"`` or ``"freedoms"`` (module docstring).
        limit_margin: margin inside the joint limits [rad, m] (default 0.02).
        limit_horizon: look-ahead h of the limit prediction [s] (default 0.02).
        reach_tolerance: task error [m, rad] the step may leave unremoved (default 1e-3).
        reach_persist: consecutive updates above it that declare UNREACHABLE (default 20).
        sample_rates: ``"world"`` or ``"relative"``: what the rates of a ``base="moving"``
            sample are (module docstring).
        fast: run :meth:`update` in the compiled kernel (:mod:`control.core.fastpath`) where it
            implements the configuration (``"log"`` orientation, every model joint solved:
            ``base="arm"`` or ``"freedoms"``); False: always the Python code.

    Raises:
        UnknownNameError: an unknown option value, tool frame.
        OptionError: an invalid number, or a base mode the model does not support.
    """

    def __init__(
        self,
        model: object,
        tool_frame: str | None = None,
        orientation: str = "log",
        task_weights: object = None,
        damping: Damping | tuple[float, float] | None = None,
        limits: str = "clamp",
        on_unreachable: str = "status",
        base: str = "arm",
        *,
        limit_margin: float = 0.02,
        limit_horizon: float = 0.02,
        reach_tolerance: float = 1e-3,
        reach_persist: int = 20,
        sample_rates: str = "world",
        fast: bool = True,
    ):
        self.model = m = as_model(model)
        if not isinstance(m, pin.Model):
            raise OptionError(f"model: expected a Pinocchio Model/RobotWrapper, got {type(model).__name__}")
        self.data, self._coords = m.createData(), JointCoordinates(m)
        tool_frame = resolve_tool_frame(model, tool_frame)
        self.tool_frame = tool_frame
        self._fid = m.getFrameId(tool_frame)
        #: Pinocchio frame id of the tool frame
        self.frame_id = self._fid
        self.orientation = _choice(orientation, ORIENTATIONS, "orientation")
        self._orient = ORIENTATION_ERRORS[self.orientation]
        self.limits = _choice(limits, LIMIT_MODES, "limits")
        self.on_unreachable = _choice(on_unreachable, UNREACHABLE_MODES, "on_unreachable")
        self.base = _choice(base, BASE_MODES, "base")
        self.sample_rates = _choice(sample_rates, SAMPLE_RATES, "sample_rates")
        try:
            d = Damping(*(damping if damping is not None else Damping()))
        except TypeError as exc:
            raise OptionError(f"damping: expected Damping(epsilon, lambda_max), got {damping!r}") from exc
        self.damping = Damping(as_positive(d.epsilon, "damping.epsilon"),
                               as_positive(d.lambda_max, "damping.lambda_max"))  # fmt: skip
        self.limit_margin = _nonneg(limit_margin, "limit_margin", "rad")
        self.limit_horizon = _nonneg(limit_horizon, "limit_horizon", "s")
        self.reach_tolerance = as_positive(reach_tolerance, "reach_tolerance", "m, rad")
        if not (isinstance(reach_persist, int) and reach_persist >= 1):
            raise OptionError(f"reach_persist: expected an integer >= 1, got {reach_persist!r}")
        self.reach_persist = reach_persist
        self._set_weights(task_weights)
        self._set_joints()
        self._set_reach()
        self._set_kernel(bool(fast))
        self.reset()

    # -- construction helpers

    def _set_weights(self, task_weights: object) -> None:
        if task_weights is None:
            tw = TaskWeights.identity()
        elif isinstance(task_weights, TaskWeights):
            tw = task_weights
        else:
            a = np.asarray(task_weights, dtype=np.float64)
            tw = TaskWeights.diagonal(a) if a.ndim == 1 else TaskWeights(a)
        self.task_weights = tw
        self._W = None if (tw.is_identity or tw.error_only) else tw.W
        self._K = np.diag(tw.W).copy() if tw.error_only else None

    def _set_joints(self) -> None:
        m = self.model
        names = list(m.names)[1:]
        present = [n for n in PLANAR_BASE if n in names]
        if self.base == "moving" and present != list(PLANAR_BASE):
            raise OptionError(f"base='moving' needs a planar model (joints {PLANAR_BASE}), got {names}")
        if self.base == "freedoms" and not present:
            raise OptionError(f"base='freedoms' needs base joints ({PLANAR_BASE}), got joints {names}")
        if self.base == "arm" and ("base_x" in present or "base_y" in present):
            raise OptionError("base='arm' is for fixed and yaw models; planar ones need 'moving'|'freedoms'")
        if self.base == "moving" and not self._coords.euclidean:
            raise OptionError(f"base='moving' needs nq == nv (no continuous joint), got nq={m.nq}, nv={m.nv}")
        vidx = {n: m.joints[m.getJointId(n)].idx_v for n in names}
        #: the planar base's velocity indices (base="moving"), else None
        self._base_idx: np.ndarray | None
        if self.base == "moving":
            self._base_idx = np.array([vidx[n] for n in PLANAR_BASE])
            solved = [n for n in names if n not in PLANAR_BASE]
        else:
            self._base_idx = None
            solved = names
        #: names of the solved joints (the order of q, dq and the outputs)
        self.joint_names = tuple(solved)
        self._idx = np.array([vidx[n] for n in solved])
        #: their indices in the model's velocity (= configuration) vector
        self.v_indices = self._idx.copy()
        self.n = len(solved)
        self._contiguous = bool(np.all(np.diff(self._idx) == 1))
        self._sl = slice(int(self._idx[0]), int(self._idx[-1]) + 1) if self._contiguous else self._idx
        lo, hi = self._coords.lower[self._idx], self._coords.upper[self._idx]  # ±inf: continuous
        self._lo = (lo + self.limit_margin).tolist()
        self._hi = (hi - self.limit_margin).tolist()
        self._qf = np.zeros(m.nq)
        self._vf = np.zeros(m.nv)
        self._a0 = np.zeros(m.nv)
        self._shape, self._q_shape = (self.n,), (self.n if self._coords.euclidean else m.nq,)
        #: the solved joints are all the model's, in order: the Jacobian is used unsliced
        self._all_columns = self._base_idx is None and np.array_equal(self._idx, np.arange(m.nv))

    def _set_reach(self) -> None:
        """The reachability test (:mod:`control.core.reachability`): the shoulder and the reach."""
        self._reach = Reachability(self.model, self._fid, self.joint_names, self.reach_tolerance,
                                   self.reach_persist, self.on_unreachable)  # fmt: skip
        #: shoulder position [m], reference frame (world, or B for base="moving"); None: unbounded
        self.shoulder = self._reach.shoulder
        #: reach [m] of the chain from the shoulder (inf: unbounded)
        self.reach = self._reach.reach

    def _set_kernel(self, fast: bool) -> None:
        self._kernel = None
        self._last_compiled = False
        if not (fast and fastpath.available() and self.orientation == "log" and self._all_columns
                and fastpath.unsupported_joint(self.model) is None):  # fmt: skip
            return
        fp = fastpath
        weighting = (fp.WEIGHTING_ERROR_ONLY if self._K is not None
                     else fp.WEIGHTING_MATRIX if self._W is not None else fp.WEIGHTING_NONE)  # fmt: skip
        W = self._W if self._W is not None else np.zeros((0, 6))
        K = self._K if self._K is not None else np.zeros(0)
        modes = {"clamp": fp.LIMITS_CLAMP, "redirect": fp.LIMITS_REDIRECT, "off": fp.LIMITS_OFF}
        self._kernel = fp.ext.GuidanceKernel(
            fp.model_spec(self.model, self._fid), weighting, W, K, self.damping.epsilon,
            self.damping.lambda_max, modes[self.limits], self.limit_horizon, np.array(self._lo),
            np.array(self._hi), self.reach_tolerance)  # fmt: skip
        self._info = np.empty(fp.INFO_SIZE)

    @property
    def compiled(self) -> bool:
        """Whether :meth:`update` runs in the compiled kernel (:mod:`control.core.fastpath`)."""
        return self._kernel is not None

    @property
    def limit_band(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` (n,) [rad, m]: the solved joints' position limits less ``limit_margin``,
        the band of the joint-limit handling (fresh arrays)."""
        return np.array(self._lo), np.array(self._hi)

    @property
    def kernel(self) -> object | None:
        """The compiled ``GuidanceKernel`` of :meth:`update` (None: the Python code runs), for a
        caller that runs it itself (:class:`control.core.loop.CartesianLoop`; then
        :meth:`record_compiled_update` and :meth:`result_from_kernel`)."""
        return self._kernel

    @property
    def kernel_output_shape(self) -> tuple[int, int]:
        """Shape ``(n, fastpath.X_COLS)`` of the array ``X`` the compiled kernel writes its joint
        targets into (columns ``fastpath.X_E``, ``X_DQ``, ``X_DDQ``, ``X_LIMITED``)."""
        return (self.n, fastpath.X_COLS)

    def last_tool_pose(self) -> pin.SE3:
        """The tool pose [m] in the reference frame (world, or B for ``base="moving"``) at the
        configuration of the last :meth:`update` (a copy)."""
        kernel = self._kernel
        if self._last_compiled and kernel is not None:
            return pin.SE3(kernel.last_pose())
        return self.data.oMf[self._fid].copy()

    def last_jacobian(self) -> np.ndarray:
        """The world-aligned tool Jacobian (6, nv) [m/rad, rad/rad] of all the model's joints
        at the configuration of the last :meth:`update` (unweighted, a copy)."""
        kernel = self._kernel
        if self._last_compiled and kernel is not None:
            return kernel.last_jacobian()
        return pin.getFrameJacobian(self.model, self.data, self._fid, _LWA)

    def reset(self) -> None:
        """Forget the history (the count of updates with an irreducible task error)."""
        self._reach.reset()

    # -- analysis helpers (allocate; not for the loop)

    def _full_q(self, q: np.ndarray) -> np.ndarray:
        if self.base != "moving":
            return q
        qf = np.zeros(self.model.nq)
        qf[self._idx] = q
        return qf

    def jacobian(self, q: object) -> np.ndarray:
        """The world-aligned tool Jacobian of the solved joints at q (6, n), unweighted."""
        q = as_vector(q, self._q_shape[0], "q", "rad")
        J = pin.computeFrameJacobian(self.model, self.model.createData(), self._full_q(q), self._fid, _LWA)
        return J[:, self._idx]

    def pseudo_inverse(self, q: object) -> tuple[np.ndarray, np.ndarray, float, float]:
        """``(J_w, J_w⁺, σ_min, λ)`` at q: the weighted Jacobian and its damped inverse (n, k)."""
        J = self.jacobian(q)
        Jw = J if self._W is None else self._W.dot(J)
        k = Jw.shape[0]
        X, sigma, lam, _ = damped_least_squares(Jw, np.eye(k), self.damping)
        return Jw, X, sigma, lam

    # -- the update

    def update(
        self,
        q: object,
        dq: object,
        sample: CartesianSample,
        base_velocity: object = None,
        base_acceleration: object = None,
    ) -> GuidanceResult:
        """Joint targets for the desired state ``sample`` at the measured ``(q, dq)``.

        Args:
            q: solved joint positions (n,) [rad, m] (the arm joints for ``base="moving"``; the
                (nq,) configuration on a model with continuous joints).
            dq: their velocities (n,) [rad/s, m/s].
            sample: desired effector state (:class:`~control.core.trajectories.CartesianSample`),
                world frame (B for ``base="moving"``, see the module docstring).
            base_velocity: ``base="moving"`` only: ``(vx, vy, wz)`` [m/s, m/s, rad/s], the
                base's velocity in B (required with ``sample_rates="world"``).
            base_acceleration: ``base="moving"`` only: ``(ax, ay, dwz)`` [m/s², m/s², rad/s²],
                the acceleration of B's origin in B axes and the yaw acceleration (default 0).

        Returns:
            :class:`GuidanceResult`.

        Raises:
            ShapeError, NonFiniteError: malformed q, dq, sample or base velocity (the message
                names the argument); NonFiniteError also for joint targets that overflow.
            OptionError: ``sample.R`` not a rotation, a sample vector beyond :data:`SAMPLE_BOUNDS`.
            UnreachableError: out of reach with ``on_unreachable="raise"``.
        """
        q, dq = self._check_q(q, "q", "rad", self._q_shape), self._check_q(dq, "dq", "rad/s")
        p_d, R_d, v_d, w_d, a_d, dw_d = sample_fields(sample)
        kernel = self._kernel
        if kernel is not None and base_velocity is None and base_acceleration is None:
            result = self._update_compiled(kernel, q, dq, sample, p_d, R_d, v_d, w_d, a_d, dw_d)
            if result is not None:
                return result
        self._last_compiled = False
        if self._base_idx is None and base_velocity is None:
            qf, vf = q, dq
        else:
            qf, vf = self._state(q, dq, base_velocity)
        m, d, fid = self.model, self.data, self._fid
        pin.forwardKinematics(m, d, qf, vf, self._a0)
        pin.computeJointJacobians(m, d)
        M = pin.updateFramePlacement(m, d, fid)
        Jf = pin.getFrameJacobian(m, d, fid, _LWA)
        e_R, flags = self._orient(R_d, M.rotation)
        pl = p_d.tolist()
        Bt = self._rhs(pl, v_d, w_d, a_d, dw_d, M.translation, e_R)
        J = Jf if self._all_columns else Jf[:, self._sl]
        if self._base_idx is not None and self.sample_rates == "world":
            self._cancel_base(Jf, Bt, base_acceleration)
        return self._finish(q if self._coords.euclidean else self._coords.angles(q), J, Bt, pl, flags)

    def _update_compiled(self, kernel, q, dq, sample, p_d, R_d, v_d, w_d, a_d, dw_d) -> GuidanceResult | None:
        """:meth:`update` in the compiled kernel (:attr:`kernel`); None when the Python code must
        take over (a joint predicted out of its limits with ``limits="redirect"``)."""
        X = np.empty(self.kernel_output_shape)
        e_x = np.empty(6)
        fl = kernel.update(q, dq, p_d, R_d, v_d, w_d, a_d, dw_d, X, e_x, self._info)
        if fl & fastpath.G_NONFINITE:
            raise NonFiniteError(f"the joint targets overflow at q = {q}, dq = {dq} (finite sample)")
        if fl & fastpath.G_REDIRECT:
            return None
        info = self._info.tolist()
        return self.result_from_kernel(fl, X, e_x, info, self.record_compiled_update(info, p_d.tolist()))

    def record_compiled_update(self, info: list[float], target: list[float]) -> bool:
        """Book an update the compiled kernel made (in :meth:`update`, or run by the caller on
        :attr:`kernel`): :meth:`last_tool_pose` and :meth:`last_jacobian` then read the kernel, and
        the UNREACHABLE decision is taken as :meth:`update` takes it (the count of irreducible
        task errors, ``on_unreachable``'s warning or error).

        Args:
            info: the kernel's ``info`` vector as a list (σ_min, λ, √det G, residual [m, rad]:
                indices ``fastpath.INFO_*``).
            target: the target position ``p_d`` [m] (reference frame) as a list.

        Returns:
            Whether the target is unreachable (the ``UNREACHABLE`` flag of the result).
        """
        self._last_compiled = True
        return self._reach.decide(info[fastpath.INFO_RESIDUAL], target)

    def result_from_kernel(self, flags: int, X: np.ndarray, e_x: np.ndarray, info: list[float],
                           unreachable: bool) -> GuidanceResult:  # fmt: skip
        """The :class:`GuidanceResult` of a compiled update.

        Args:
            flags: the kernel's returned flags (the status bits below ``fastpath.G_STATUS_MASK``).
            X: its joint targets (:attr:`kernel_output_shape`, columns ``fastpath.X_*``); the
                result's vectors are views of it.
            e_x: its task error ``[p_d − p; e_R]`` (6,) [m, rad].
            info: its ``info`` vector as a list (indices ``fastpath.INFO_*``).
            unreachable: the decision of :meth:`record_compiled_update`.
        """
        fp = fastpath
        status = flags & fp.G_STATUS_MASK
        limited: tuple[str, ...] = ()
        if status & fp.G_JOINT_LIMIT:
            lim = X[:, fp.X_LIMITED].tolist()
            limited = tuple(name for name, x in zip(self.joint_names, lim, strict=True) if x)
        if unreachable:
            status |= _UNREACHABLE
        return GuidanceResult(X[:, fp.X_E], X[:, fp.X_DQ], X[:, fp.X_DDQ], e_x, info[fp.INFO_MANIPULABILITY],
                              info[fp.INFO_SIGMA], info[fp.INFO_DAMPING], STATUS_FLAGS[status], limited,
                              info[fp.INFO_RESIDUAL])  # fmt: skip

    def _rhs(self, pl, v_d, w_d, a_d, dw_d, p, e_R) -> np.ndarray:
        """Rows ``[x_d − x; ẋ_d; ẍ_d − J̇q̇]`` (3, 6); checks that they are finite.

        ``pl``: ``p_d`` as a list (the per-joint arithmetic is done on Python floats: cheaper
        than a dozen small numpy calls)."""
        pc, er = p.tolist(), e_R.tolist()
        a, dw = a_d.tolist(), dw_d.tolist()
        j = pin.getFrameClassicalAcceleration(self.model, self.data, self._fid, _LWA).vector.tolist()
        rows = [pl[0] - pc[0], pl[1] - pc[1], pl[2] - pc[2], er[0], er[1], er[2]]
        rows += v_d.tolist() + w_d.tolist()
        rows += [a[0] - j[0], a[1] - j[1], a[2] - j[2], dw[0] - j[3], dw[1] - j[4], dw[2] - j[5]]
        if not _isfinite(sum(rows)):
            raise NonFiniteError(f"the task rows overflow for a finite sample (q or dq beyond range): {rows}")
        return np.fromiter(rows, np.float64, 18).reshape(3, 6)

    def _finish(self, q, J, Bt, pl, flags) -> GuidanceResult:
        e_x = Bt[0]
        B = Bt.T
        if self._K is not None:  # thesis eq. (72) literally: K on the pose error only
            B = np.array((self._K * e_x, Bt[1], Bt[2])).T
        elif self._W is not None:
            J, B = self._W.dot(J), self._W.dot(B)
        X, sigma, lam, manip = damped_least_squares(J, B, self.damping)
        if lam > 0.0:
            flags |= _NEAR_SINGULAR
        limited: tuple[str, ...] = ()
        if self.limits != "off":
            X, limited = self._limit(q, J, B, X)
            if limited:
                flags |= _JOINT_LIMIT
        e_q, dq_d, ddq_d = X[:, 0], X[:, 1], X[:, 2]
        residual = self._reach.residual(J, B[:, 0], e_q)
        if not _isfinite(sum(X.ravel().tolist()) + residual):  # as the kernel: no non-finite target
            raise NonFiniteError(f"the joint targets overflow at q = {q} (task rows {Bt.tolist()})")
        unreachable = self._reach.decide(residual, pl)
        if unreachable:
            flags |= _UNREACHABLE
        return GuidanceResult(e_q, dq_d, ddq_d, e_x, manip, sigma, lam, STATUS_FLAGS[flags], limited,
                              residual)  # fmt: skip

    # -- pieces of the update

    def _check_q(self, x: object, name: str, unit: str, shape: tuple[int] | None = None) -> np.ndarray:
        shape = shape or self._shape
        if type(x) is _NDARRAY and x.shape == shape and x.dtype is _F64:
            if _isfinite(sum(x.tolist())):
                return x
        return as_vector(x, shape[0], name, unit)

    def target_configuration(self, q: object, e_q: object) -> np.ndarray:
        """``q_d = q ⊕ e_θ`` [rad, m]: the configuration ``q`` (the solved joints') moved by the
        joint error estimate ``e_q`` (n,) of a :class:`GuidanceResult` — ``q + e_q``, or
        ``pinocchio.integrate`` on a model with continuous joints (``q`` then (nq,))."""
        c = self._coords
        if c.euclidean and type(q) is _NDARRAY and type(e_q) is _NDARRAY:
            return q + e_q  # (the loop's case: no conversion)
        return c.integrate(np.asarray(q, dtype=np.float64), np.asarray(e_q, dtype=np.float64))

    def _state(self, q: np.ndarray, dq: np.ndarray, base_velocity: object) -> tuple[np.ndarray, np.ndarray]:
        """Full model configuration and velocity (moving base: q_base = 0, v_base known)."""
        if self._base_idx is None:
            if base_velocity is not None:
                raise OptionError(f"base_velocity: only for base='moving', this guidance has {self.base!r}")
            return q, dq
        qf, vf = self._qf, self._vf
        qf[self._sl] = q
        vf[self._sl] = dq
        if self.sample_rates == "world":
            if base_velocity is None:
                raise OptionError("base_velocity: required with base='moving' (vx, vy, wz in the base frame)")
            vf[self._base_idx] = vector3(base_velocity, "base_velocity", "m/s, m/s, rad/s")
        elif base_velocity is not None:
            raise OptionError("base_velocity: not used with sample_rates='relative' (the sample has it)")
        return qf, vf

    def _cancel_base(self, Jf: np.ndarray, Bt: np.ndarray, base_acceleration: object) -> None:
        """Remove the base's contribution in place: ẋ − J_b q̇_b, ẍ − J_b q̈_b (J̇q̇ has v_b)."""
        Jb = Jf[:, self._base_idx]
        Bt[1] -= Jb.dot(self._vf[self._base_idx])
        if base_acceleration is not None:
            Bt[2] -= Jb.dot(vector3(base_acceleration, "base_acceleration", "m/s², m/s², rad/s²"))

    def _limit(self, q, J, B, X) -> tuple[np.ndarray, tuple[str, ...]]:
        """Joint-limit prediction and clamping/redirection (:mod:`control.core.least_squares`)."""
        out = predicted_outside(q, X, self._lo, self._hi, self.limit_horizon)
        if not out:
            return X, ()
        if self.limits == "redirect":
            X = redirect_around_limits(q, J, B, out, self._lo, self._hi, self.limit_horizon, self.damping)
        else:
            X = X.copy()
        clamp_into_limits(q, X, out, self._lo, self._hi)
        return X, tuple(self.joint_names[j] for j in sorted(out))
