"""Plants: the simulated robot a controller drives, Pinocchio or MuJoCo behind one interface.

A plant holds the true state ``(q, q̇)`` and integrates the true dynamics, thesis eq. (24) with
the disturbance as an external torque (thesis eq. 42 solved for ``q̈``)::

    M(q) q̈ = τ + τ_ext − C(q, q̇) q̇ − g(q) − F(q̇)

over one control period with the torque held constant (zero-order hold, as a motor driver does),
in internal substeps.  Two engines:

* :class:`PinocchioPlant` — Pinocchio's ABA with the thesis' friction ``F = d q̇ + f sgn(q̇)``
  (thesis eq. 41), the Coulomb sign smoothed as ``tanh(q̇ / w)``, integrated stably (see the
  class docstring: a second-order step for the rigid body, friction linearly-implicit); or, with
  ``friction="stribeck"``, ``F = d q̇ + (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇ / w)``
  (static peak and Stribeck dip, richer than the controllers' viscous + Coulomb model).
* :class:`MuJoCoPlant` — MuJoCo on the *same* URDF: joint damping, constraint-based friction
  loss (stiction), active joint limits (the real end stops), contacts disabled.

Common interface (:class:`Plant`): ``reset(q, dq)``, ``step(tau, dt)``, ``q``, ``dq``, ``t``,
``nv``, ``joint_names``, ``tool_pose()``, ``tool_velocity()``, ``set_external_torque``,
``set_external_wrench``, ``clear_external``, ``add_payload``, ``remove_payload``,
``friction_scale``, ``energy()``, ``true_model``.  Make one with :func:`make_plant`.
:class:`PinocchioPlant` also has ``tool_poses(q)``: the tool pose at many configurations at once
(the simulation fills its logs with it after a run instead of querying every period).

Units: SI; ``q`` [rad or m], ``q̇`` [rad/s or m/s], torques [N·m or N]; wrenches ``[f; τ]``
[N, N·m] and tool velocities ``[v; ω]`` [m/s, rad/s] are world-aligned (axes of the world frame,
``base_footprint`` for the youBot), taken at the origin of the named frame.

Friction-free runs: pass ``friction_scale=0.0`` (or set the property).
"""

from __future__ import annotations

import abc
import math
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from control.core import fastpath
from youbot_model import dynamics
from youbot_model.conventions import ARM_JOINTS, FINGER_JOINTS, TOOL_FRAME, pose
from youbot_model.description import load_urdf
from youbot_model.exceptions import (
    DescriptionError,
    NonFiniteError,
    OptionError,
    ShapeError,
    UnknownNameError,
)
from youbot_model.validation import as_vector

__all__ = [
    "FRICTION_LAWS",
    "KINDS",
    "MAX_DT",
    "MuJoCoPlant",
    "PinocchioPlant",
    "Plant",
    "make_plant",
]

#: Plant kinds of :func:`make_plant`.
KINDS: tuple[str, ...] = ("pinocchio", "mujoco")
#: Longest control period :meth:`Plant.step` accepts [s]; anything longer is a unit mistake.
MAX_DT = 1.0
#: Friction laws of :class:`PinocchioPlant`.
FRICTION_LAWS = ("coulomb", "stribeck")
#: Stribeck law defaults (``friction="stribeck"``): static peak F_s = 1.5 F_c and Stribeck velocity
#: v_s = 0.05 rad/s.  Typical of geared joints: Armstrong-Hélouvry, Dupont & Canudas de Wit (1994,
#: "A survey of models, analysis tools and compensation methods for the control of machines with
#: friction", Automatica 30(7)) report static/Coulomb ratios of about 1.2–2 and Stribeck
#: velocities of 1e-3–0.1 (rad/s at the joint for harmonic drives); with the youBot URDF's
#: F_c = 0.5 N·m this is a 0.75 N·m breakaway, 25 % of which is gone at 0.027 rad/s and 98 % at
#: 0.1 rad/s.
STRIBECK_STATIC_RATIO = 1.5
STRIBECK_VELOCITY = 0.05

_F64 = np.dtype(np.float64)
_NDARRAY = np.ndarray
_isfinite = math.isfinite
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_TAU = "N·m or N"


def _fast_vec(x: object, n: int, name: str, unit: str) -> np.ndarray:
    """``x`` as a finite float64 vector of length ``n``, cheap (~1 µs) for an array already so.

    A float64 array is finite iff the Python sum of its entries is (NaN absorbs, ``inf − inf``
    is NaN; a finite sum that overflows only sends it down the slow, exact path).
    """
    if type(x) is _NDARRAY and x.shape == (n,) and x.dtype is _F64 and _isfinite(sum(x.tolist())):
        return x
    return as_vector(x, n, name, unit)


def _nonneg(x: object, name: str, unit: str = "") -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise OptionError(f"{name}: expected a number >= 0 [{unit}], got {x!r}") from exc
    if not math.isfinite(v) or v < 0.0:
        raise OptionError(f"{name}: expected a finite number >= 0 [{unit}], got {x!r}")
    return v


def _positive(x: object, name: str, unit: str, upper: float) -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise OptionError(f"{name}: expected a positive number [{unit}], got {x!r}") from exc
    if not (0.0 < v <= upper):  # also refuses NaN
        raise OptionError(f"{name}: expected 0 < {name} <= {upper:g} [{unit}], got {x!r}")
    return v


def _pin_robot(robot_or_model: object) -> tuple[pin.Model, Path | None]:
    """(model, URDF path or None) of a RobotWrapper, a Model or a URDF path."""
    if isinstance(robot_or_model, pin.Model):
        return robot_or_model, None
    if isinstance(robot_or_model, (str, Path)):
        path = Path(robot_or_model)
        probe = load_urdf(path, geometry=False)
        lock = tuple(n for n in FINGER_JOINTS if probe.model.existJointName(n))
        model = load_urdf(path, fixed_joints=lock, geometry=False).model if lock else probe.model
        return model, path
    model = getattr(robot_or_model, "model", None)
    if not isinstance(model, pin.Model):
        raise OptionError(
            f"expected a pinocchio.RobotWrapper, pinocchio.Model or URDF path, got {type(robot_or_model)}"
        )
    variant = getattr(robot_or_model, "variant", None)
    return model, (Path(variant.urdf) if variant is not None else None)


def _default_q(model: pin.Model) -> np.ndarray:
    """The youBot's candle pose (arm straight up, inside every joint range), else neutral."""
    if all(model.existJointName(n) for n in ARM_JOINTS):
        return pose("candle", model)
    return pin.neutral(model)


def _point_inertia(mass: float, placement: pin.SE3, offset: np.ndarray) -> pin.Inertia:
    """A point mass [kg] at ``offset`` [m] of a frame, expressed in the frame's parent joint."""
    return placement.act(pin.Inertia(mass, offset, np.zeros((3, 3))))


class Plant(abc.ABC):
    """The interface shared by the plants (see the module docstring).

    Attributes read by controllers and the simulation: ``q``, ``dq``, ``t``, ``nv``,
    ``joint_names``.  Everything else is the plant's truth, for disturbances, fault injection
    and tests (``true_model``, ``energy()``, payload, ``friction_scale``).
    """

    #: ``"pinocchio"`` or ``"mujoco"``.
    kind: str = ""

    def __init__(self, model: pin.Model, tool_frame: str, friction_scale: float):
        self._nominal = model.copy()  # the description's numbers, never modified
        self._truth = model.copy()  # + payload, × friction_scale: the true dynamics
        self._qdata = self._truth.createData()  # workspace of the queries (tool pose, energy)
        self.nq, self.nv = model.nq, model.nv
        self._joint_names = tuple(model.names[1:])
        self._tool_name = str(tool_frame)
        self._tool_id = model.getFrameId(self._tool_name) if model.existFrame(self._tool_name) else None
        self._tau_ext = np.zeros(self.nv)
        self._has_tau_ext = False
        self._wrenches: dict[str, tuple[int, np.ndarray]] = {}
        self._payload: tuple[str, float, np.ndarray] | None = None
        self._friction_scale = _nonneg(friction_scale, "friction_scale")
        self._t = 0.0
        self._dt_last = math.nan  # no period yet: the first step validates its dt (NaN != anything)
        self._n_last, self._h_last = 1, 0.0

    # ------------------------------------------------------------------ state

    @property
    def q(self) -> np.ndarray:
        """Configuration (``nq``) [rad or m], a copy."""
        return self._get_q()

    @property
    def dq(self) -> np.ndarray:
        """Velocity (``nv``) [rad/s or m/s], a copy."""
        return self._get_dq()

    @property
    def t(self) -> float:
        """Time since the last :meth:`reset` (or construction) [s]: the sum of the ``dt``."""
        return self._t

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints, in the order of ``q`` (one degree of freedom each here)."""
        return self._joint_names

    @property
    def true_model(self) -> pin.Model:
        """A copy of the Pinocchio model of the plant's true dynamics: the description's numbers
        plus the payload, friction (``damping``, ``friction``) scaled by ``friction_scale``."""
        return self._truth.copy()

    def reset(self, q: object, dq: object = None) -> None:
        """Set the state and the time to 0; externals and payload stay as they are.

        Args:
            q: configuration (``nq``) [rad or m].
            dq: velocity (``nv``) [rad/s or m/s]; default zero.
        """
        q = as_vector(q, self.nq, "q", "rad or m").copy()
        dq = np.zeros(self.nv) if dq is None else as_vector(dq, self.nv, "dq", "rad/s or m/s").copy()
        self._set_state(q, dq)
        self._t = 0.0

    def step(self, tau: object, dt: float) -> None:
        """Integrate the plant over ``dt`` [s] with the joint torque ``tau`` held constant.

        Args:
            tau: applied joint torque (``nv``) [N·m or N] (added to the external torque and the
                wrenches' ``Jᵀ w``).
            dt: the control period, 0 < dt <= :data:`MAX_DT` [s].

        Raises:
            ShapeError, NonFiniteError: ``tau`` malformed (a plant refuses NaN torques).
            OptionError: ``dt`` out of range.
            NonFiniteError: the state became non-finite (absurd torques); the state before the
                step is kept.
        """
        tau = _fast_vec(tau, self.nv, "tau", _TAU)
        if dt != self._dt_last:
            self._set_dt(dt)
        self._advance(tau, self._n_last, self._h_last)
        self._t += self._dt_last

    def _set_dt(self, dt: float) -> None:
        dt = _positive(dt, "dt", "s", MAX_DT)
        n = max(1, math.ceil(dt / self._max_substep() * (1.0 - 1e-9)))
        self._dt_last, self._n_last, self._h_last = dt, n, dt / n

    # ------------------------------------------------------------------ externals

    def set_external_torque(self, tau_ext: object) -> None:
        """Joint-space disturbance ``τ_ext`` (``nv``) [N·m or N], held until changed."""
        tau_ext = as_vector(tau_ext, self.nv, "tau_ext", _TAU)
        self._tau_ext = tau_ext.copy()
        self._has_tau_ext = bool(np.any(tau_ext != 0.0))
        self._externals_changed()

    def set_external_wrench(self, frame: str, wrench_world: object) -> None:
        """A wrench ``[f; τ]`` [N, N·m], world-aligned, applied at the origin of ``frame``.

        Held until changed; one wrench per frame (a new one for the same frame replaces it,
        wrenches at different frames add up); a zero wrench removes it.

        Raises:
            UnknownNameError: ``frame`` is not a frame of the model.
        """
        fid = self._frame_id(frame)
        w = as_vector(wrench_world, 6, "wrench_world", "N, N·m").copy()
        if np.any(w != 0.0):
            self._wrenches[frame] = (fid, w)
        else:
            self._wrenches.pop(frame, None)
        self._externals_changed()

    def clear_external(self) -> None:
        """Remove the external torque and every external wrench."""
        if self._has_tau_ext or self._wrenches:
            self._tau_ext = np.zeros(self.nv)
            self._has_tau_ext = False
            self._wrenches.clear()
            self._externals_changed()

    # ------------------------------------------------------------------ true dynamics

    def add_payload(self, mass: float, frame: str = TOOL_FRAME, com_offset: object = (0.0, 0.0, 0.0)) -> None:
        """Attach a point mass rigidly at ``frame`` (replacing a previous payload).

        Args:
            mass: [kg], > 0 (use :meth:`remove_payload` to remove it).
            frame: the frame it is attached to (default the tool frame ``gripper_tip``).
            com_offset: its position in ``frame`` [m] (frame's own axes).

        Raises:
            OptionError: mass not positive; UnknownNameError: unknown frame.
        """
        mass = _positive(mass, "mass", "kg", 1e3)
        self._frame_id(frame)
        offset = as_vector(com_offset, 3, "com_offset", "m").copy()
        self._payload = (frame, mass, offset)
        self._update_truth()

    def remove_payload(self) -> None:
        """Remove the payload (no-op without one)."""
        if self._payload is not None:
            self._payload = None
            self._update_truth()

    @property
    def payload(self) -> tuple[str, float, np.ndarray] | None:
        """``(frame, mass [kg], com_offset [m])`` of the payload, or None."""
        return self._payload

    @property
    def friction_scale(self) -> float:
        """Factor on the true damping and Coulomb friction / friction loss (1: the URDF's; 0:
        friction-free; 2: a fault)."""
        return self._friction_scale

    @friction_scale.setter
    def friction_scale(self, value: float) -> None:
        self._friction_scale = _nonneg(value, "friction_scale")
        self._update_truth()

    def _update_truth(self) -> None:
        """Rebuild the true model from the nominal one, the payload and the friction scale."""
        truth, nominal = self._truth, self._nominal
        for j in range(1, nominal.njoints):
            truth.inertias[j] = nominal.inertias[j]
        if self._payload is not None:
            frame, mass, offset = self._payload
            f = nominal.frames[nominal.getFrameId(frame)]
            truth.inertias[f.parentJoint] = nominal.inertias[f.parentJoint] + _point_inertia(
                mass, f.placement, offset
            )
        truth.damping = nominal.damping * self._friction_scale
        truth.friction = nominal.friction * self._friction_scale
        self._truth_changed()

    def _frame_id(self, frame: str) -> int:
        model = self._nominal
        if not isinstance(frame, str) or not model.existFrame(frame):
            raise UnknownNameError("frame", frame, [f.name for f in model.frames])
        return model.getFrameId(frame)

    def _tool(self) -> int:
        if self._tool_id is None:
            raise UnknownNameError("frame", self._tool_name, [f.name for f in self._nominal.frames])
        return self._tool_id

    # ------------------------------------------------------------------ engine hooks

    @abc.abstractmethod
    def _max_substep(self) -> float: ...

    @abc.abstractmethod
    def _get_q(self) -> np.ndarray: ...

    @abc.abstractmethod
    def _get_dq(self) -> np.ndarray: ...

    @abc.abstractmethod
    def _set_state(self, q: np.ndarray, dq: np.ndarray) -> None: ...

    @abc.abstractmethod
    def _advance(self, tau: np.ndarray, n: int, h: float) -> None: ...

    @abc.abstractmethod
    def _externals_changed(self) -> None: ...

    @abc.abstractmethod
    def _truth_changed(self) -> None: ...

    @abc.abstractmethod
    def tool_pose(self) -> np.ndarray:
        """Pose of the tool frame (``gripper_tip``) in the world: 4×4 homogeneous [m]."""

    @abc.abstractmethod
    def tool_velocity(self) -> np.ndarray:
        """Tool frame velocity ``[v; ω]`` (6,) [m/s, rad/s], world-aligned, at its origin."""

    @abc.abstractmethod
    def energy(self) -> float:
        """Kinetic + potential energy [J] (potential from the engine's own reference)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(nv={self.nv}, t={self._t:.6g} s)"


# ================================================================================================
# Pinocchio
# ================================================================================================


class PinocchioPlant(Plant):
    """Pinocchio forward dynamics (ABA) with viscous + smoothed Coulomb friction.

    Model (thesis eqs. 41, 42): ``M q̈ = τ + τ_ext + Σ Jᵀ w − C q̇ − g − F(q̇)`` with
    ``F = d ⊙ q̇ + f ⊙ tanh(q̇ / w)``, ``d = model.damping``, ``f = model.friction`` (the URDF's
    ``<dynamics damping friction>``) times ``friction_scale``.  The width ``w`` (default
    1e-3 rad/s) is part of the plant's friction model: below it the Coulomb torque is a steep
    viscous one (``f / w`` = 500 N·m·s/rad for the youBot), so a joint decelerates to rest and,
    under a load below ``f``, creeps at ``w · atanh(load / f)`` (< w up to 76 % of ``f``): a
    smoothed stiction, not a true one (:class:`MuJoCoPlant` has the true one).  Joint limits are
    not enforced (no end stops).

    ``friction="stribeck"``: the Coulomb level ``f`` becomes ``g(q̇) = F_c + (F_s − F_c)
    exp(−(q̇/v_s)²)`` (F_c = f, F_s = ``static_ratio``·f, defaults
    :data:`STRIBECK_STATIC_RATIO`, :data:`STRIBECK_VELOCITY`), evaluated at each substep's start
    velocity (explicit; its negative slope, down to −0.86 (F_s − F_c)/v_s ≈ −4.3 N·m·s/rad, would
    make the implicit matrix ``M + h ∂F/∂q̇`` indefinite on the wrist), the sign ``tanh``
    implicit as above, in the Python code and the compiled kernel alike (one ``exp`` per joint
    and substep).

    Integration, substep ``h`` (``max_substep``, default 1 ms: one per 1 ms control period,
    three per 2.5 ms), the torque held over the period:

    1. rigid body, second order (a position-midpoint, velocity-Verlet-like step):
       ``q_m = q + h/2 q̇``; the midpoint velocity that the Coriolis term sees is predicted
       from the previous substep's acceleration, ``q̇_m = q̇ + h/2 q̈_prev``;
    2. friction, linearly-implicit (backward) Euler with the friction Jacobian implicit —
       L-stable, so the stiff terms (on the wrist ``d/M₅₅`` ≈ 2.5·10³ s⁻¹, ``f/(w M₅₅)`` ≈
       2.5·10⁶ s⁻¹) can neither ring nor blow up::

           (M(q_m) + h ∂F/∂q̇) Δq̇ = h (τ − C(q_m, q̇_m) q̇_m − g(q_m) − F(q̇)),
           ∂F/∂q̇ = diag(d + f/w · sech²(q̇/w)),

       solved by one ABA call with ``h ∂F/∂q̇`` as joint armature (ABA solves
       ``(M + diag(armature)) q̈ = τ − nle``): O(n), no matrix formed, no factorisation;
    3. ``q̇⁺ = q̇ + Δq̇``, ``q⁺ = q_m + h/2 q̇⁺`` (= ``q + h (q̇ + q̇⁺)/2``).

    The linearisation is blind to the kink of ``tanh``: a joint sliding just above ``w`` would
    get the full explicit Coulomb increment ``h f / M`` (0.5 rad/s on the wrist at 0.2 ms) and
    chatter ±0.5 rad/s; one at rest would take several steps to break away.  So a substep in
    which a velocity crosses zero beyond ``w``, or enters or leaves the kink (a change > w/2 with
    one end within 3w), is re-solved by Newton iterations on the same implicit equation (crossing
    joints restarted from 0, where ``tanh`` is steepest): a few more ABA calls, only at such
    events (~1 % of the substeps in a tracking run).

    Measured (5-joint arm): friction-free, the error vs a fine RK4 of ``pinocchio.aba`` falls
    ×4 per halving of ``h`` (6.3e-6, 1.6e-6, 3.9e-7 rad after a 0.2 s fall at h = 1, 0.5,
    0.25 ms; semi-implicit Euler at 0.25 ms: 1.4e-3 rad); with friction it is first order
    (1.8e-4 … 5e-4 rad over 2 s of closed-loop tracking at 1 ms vs h = 10 µs, about the
    difference between this friction model and MuJoCo's).  Cost ≈ 1 ABA + ~15 µs of Python per
    substep; the state is kept in Python lists and the per-joint arithmetic done in floats, which
    for a handful of joints beats a dozen small numpy calls.
    """

    kind = "pinocchio"

    def __init__(
        self,
        robot_or_model: object,
        substeps: int | None = None,
        coulomb_width: float = 1e-3,
        max_substep: float = 1e-3,
        friction_scale: float = 1.0,
        tool_frame: str = TOOL_FRAME,
        max_newton: int = 8,
        fast: bool = True,
        friction: str = "coulomb",
        static_ratio: float = STRIBECK_STATIC_RATIO,
        stribeck_velocity: float = STRIBECK_VELOCITY,
    ):
        """
        Args:
            robot_or_model: ``pinocchio.RobotWrapper`` (e.g. ``youbot_model.load()``), a
                ``pinocchio.Model`` or a URDF path.  Copied: later changes do not reach the plant.
            substeps: fixed number of substeps per :meth:`step`; default None: as many as
                needed to keep ``h <= max_substep``.
            coulomb_width: ``w`` of ``tanh(q̇/w)`` [rad/s or m/s], > 0.
            max_substep: longest substep [s] when ``substeps`` is None.
            friction_scale: factor on ``d`` and ``f`` (0: friction-free).
            tool_frame: frame of :meth:`tool_pose` and :meth:`tool_velocity`.
            max_newton: cap on the Newton iterations of a substep at the kink of ``tanh``.
            fast: integrate in the compiled kernel (:mod:`control.core.fastpath`) when it is
                available, ``q ∈ ℝⁿ`` and no external wrench is applied (the same arithmetic);
                False: always the Python code.
            friction: ``"coulomb"`` (viscous + smoothed Coulomb, thesis eq. 41) or
                ``"stribeck"``: ``F = (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇/w) + d q̇`` with
                ``F_c = f``, ``F_s = static_ratio·f`` (see :data:`STRIBECK_STATIC_RATIO`).
            static_ratio: F_s / F_c of the Stribeck law (≥ 1).
            stribeck_velocity: v_s [rad/s or m/s] of the Stribeck law.
        """
        model, _ = _pin_robot(robot_or_model)
        super().__init__(model, tool_frame, friction_scale)
        if substeps is not None and (not isinstance(substeps, int) or isinstance(substeps, bool)
                                     or not 1 <= substeps <= 10000):  # fmt: skip
            raise OptionError(f"substeps: expected an integer in 1..10000 or None, got {substeps!r}")
        self._substeps = substeps
        self._max_h = _positive(max_substep, "max_substep", "s", MAX_DT)
        self._w = _positive(coulomb_width, "coulomb_width", "rad/s or m/s", 1e3)
        if not isinstance(max_newton, int) or max_newton < 1:
            raise OptionError(f"max_newton: expected a positive integer, got {max_newton!r}")
        self._max_newton = max_newton
        if friction not in FRICTION_LAWS:
            raise UnknownNameError("friction", friction, FRICTION_LAWS)
        self._stribeck = friction == "stribeck"
        self._static_ratio = float(static_ratio)
        if not (math.isfinite(self._static_ratio) and self._static_ratio >= 1.0):
            raise OptionError(f"static_ratio: expected F_s / F_c >= 1, got {static_ratio!r}")
        self._vs = _positive(stribeck_velocity, "stribeck_velocity", "rad/s or m/s", 1e3)
        self._euclid = model.nq == model.nv  # q ← q + h q̇ is exact (no quaternions, no SO(2))
        self._scalar = self._euclid  # the fast path (tests compare it with the vector one)
        self._buf = tuple(np.zeros(model.nv) for _ in range(4))  # q̇_m, τ', armature, q_m
        self._model = self._truth.copy()  # integration copy: its armature holds h ∂F/∂q̇
        self._data = self._model.createData()
        self._arm0 = self._nominal.armature.copy()
        self._h_coef = -1.0
        self._kernel = None
        if fast and self._euclid and fastpath.available() and fastpath.unsupported_joint(model) is None:
            self._kernel = fastpath.ext.PlantKernel(fastpath.model_spec(self._model), self._w, max_newton)
            if self._stribeck:
                self._kernel.set_stribeck(self._static_ratio, self._vs)
        self._update_truth()
        q0 = _default_q(model)
        self._set_state(q0, np.zeros(self.nv))

    # --- engine hooks

    def _max_substep(self) -> float:
        return self._max_h

    def _set_dt(self, dt: float) -> None:
        super()._set_dt(dt)
        if self._substeps is not None:
            self._n_last, self._h_last = self._substeps, self._dt_last / self._substeps

    # The state is kept as Python lists: for a handful of joints, float arithmetic in a loop costs
    # less than the per-call overhead of a dozen small numpy operations (~1 µs each).

    def _get_q(self) -> np.ndarray:
        return np.array(self._q)

    def _get_dq(self) -> np.ndarray:
        return np.array(self._v)

    def _set_state(self, q: np.ndarray, dq: np.ndarray) -> None:
        if self._kernel is not None:  # the kernel's state: float64 arrays
            self._q, self._v, self._a = q.astype(np.float64), dq.astype(np.float64), np.zeros(self.nv)
            return
        self._q, self._v = q.tolist(), dq.tolist()
        self._a = [0.0] * self.nv  # acceleration of the previous substep (midpoint predictor)

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` integrates in the compiled kernel (without external wrenches)."""
        return self._kernel is not None

    def _externals_changed(self) -> None:
        pass

    def _truth_changed(self) -> None:
        model, truth = self._model, self._truth
        for j in range(1, truth.njoints):
            model.inertias[j] = truth.inertias[j]
        self._d = truth.damping.copy()
        self._f = truth.friction.copy()
        self._fw = self._f / self._w  # the Coulomb slope at rest, f / w
        self._iw = 1.0 / self._w
        self._fs = self._static_ratio * self._f  # F_s of the Stribeck law (unused otherwise)
        self._ivs = 1.0 / self._vs
        self._joint = list(
            zip(self._d.tolist(), self._f.tolist(), self._arm0.tolist(), self._fw.tolist(), strict=True)
        )
        self._mode = 2 if np.any(self._f > 0.0) else (1 if np.any(self._d > 0.0) else 0)
        self._h_coef = -1.0  # recompute the coefficients for the next substep length
        model.armature = self._arm0
        if self._kernel is not None:
            pi = dynamics.parameter_vector(truth).reshape(-1, 10)  # per body, Pinocchio's order
            self._kernel.set_truth(pi, self._d, self._f, self._arm0)

    def _coefficients(self, h: float) -> None:
        """Per-substep-length constants: armature ``h ∂F/∂q̇ = c0 − c1 tanh²`` (cheap, as a
        jittered control period changes ``h`` every step)."""
        self._coef = [(d, f, a0 + h * (d + fw), h * fw) for d, f, a0, fw in self._joint]
        if self._mode == 1:
            self._model.armature = self._arm0 + h * self._d
        elif self._mode == 0:
            self._model.armature = self._arm0
        self._h_coef = h

    # --- integration

    def _advance(self, tau: np.ndarray, n: int, h: float) -> None:
        tau_tot = tau + self._tau_ext if self._has_tau_ext else tau
        if self._kernel is not None and not self._wrenches:  # (its own per-h coefficients)
            q, v, a = np.empty(self.nv), np.empty(self.nv), np.empty(self.nv)
            if self._kernel.advance(self._q, self._v, self._a, tau_tot, n, h, q, v, a):
                raise NonFiniteError(f"the plant state became non-finite over the step (tau = {tau}); "
                                     "state kept")  # fmt: skip
            self._q, self._v, self._a = q, v, a
            return
        if h != self._h_coef:
            self._coefficients(h)
        if self._scalar:
            q, v, a = self._advance_scalar(tau_tot, n, h)
        else:
            q, v, a = self._advance_vector(tau_tot, n, h)
        if not (_isfinite(sum(v)) and _isfinite(sum(q))):
            raise NonFiniteError(f"the plant state became non-finite over the step (tau = {tau}); state kept")
        if self._kernel is not None:  # back to the kernel's array state
            q, v, a = (np.array(x, dtype=np.float64) for x in (q, v, a))
        self._q, self._v, self._a = q, v, a

    def _advance_scalar(self, tau: np.ndarray, n: int, h: float) -> tuple[list, list, list]:
        """The substeps of :meth:`_advance_vector` for ``q ∈ ℝⁿ``, joint by joint in Python floats
        written into preallocated buffers (twice as fast for a handful of joints)."""
        model, data, aba, tanh = self._model, self._data, pin.aba, math.tanh
        mode, wrenches, coef, w, iw = self._mode, self._wrenches, self._coef, self._w, self._iw
        w2, w3 = 0.5 * w, 3.0 * w
        stribeck, exp, ivs = self._stribeck and mode == 2, math.exp, self._ivs
        if stribeck:
            scoef = [(dj, fj, fsj, a0 + h * dj) for (dj, fj, a0, _), fsj
                     in zip(self._joint, self._fs.tolist(), strict=True)]  # fmt: skip
            g_b = np.empty(self.nv)
        vm_b, te_b, arm_b, qm_b = self._buf
        J = range(self.nv)
        hh = 0.5 * h
        q, v, a = self._q, self._v, self._a
        tt = tau.tolist()
        # q_m of consecutive substeps chain as q_m ← q_m + h q̇⁺ (= q⁺ + h/2 q̇⁺)
        qm = [x + hh * y for x, y in zip(q, v, strict=True)]
        qm_b[:] = qm
        for i in range(n):
            if wrenches:
                tt = (tau + self._wrench_torque(qm_b)).tolist()
            if stribeck:  # the Coulomb level g(q̇) at the substep's start, the sign implicit
                for j, vj, aj, tj, (dj, fj, fsj, ahdj) in zip(J, v, a, tt, scoef, strict=True):
                    s = tanh(vj * iw)
                    u = vj * ivs
                    gj = fj + (fsj - fj) * exp(-u * u)
                    g_b[j] = gj
                    vm_b[j] = vj + hh * aj
                    arm_b[j] = ahdj + h * gj * iw * (1.0 - s * s)  # h (d + g/w sech²)
                    te_b[j] = tj - dj * vj - gj * s
                model.armature = arm_b
            elif mode == 2:
                for j, vj, aj, tj, (dj, fj, c0j, c1j) in zip(J, v, a, tt, coef, strict=True):
                    s = tanh(vj * iw)
                    vm_b[j] = vj + hh * aj
                    arm_b[j] = c0j - c1j * s * s  # h ∂F/∂q̇ = h (d + f/w sech²)
                    te_b[j] = tj - dj * vj - fj * s
                model.armature = arm_b
            else:  # armature = h d, set with the substep length (d = 0 without friction)
                for j, vj, aj, tj, cj in zip(J, v, a, tt, coef, strict=True):
                    vm_b[j] = vj + hh * aj
                    te_b[j] = tj - cj[0] * vj
            a = aba(model, data, qm_b, vm_b, te_b).tolist()
            vn = [x + h * y for x, y in zip(v, a, strict=True)]
            if mode == 2 and _isfinite(sum(vn)) and any(  # (non-finite: refused by _advance)
                (x * y < 0.0 and abs(y) > w) or (abs(y - x) > w2 and min(abs(x), abs(y)) < w3)
                for x, y in zip(v, vn, strict=True)
            ):  # a velocity crossed, entered or left the kink of tanh: re-solve by Newton
                vn_arr, a_arr = self._newton(qm_b, vm_b, np.array(v), np.array(tt), h, np.array(vn),
                                             g_b.copy() if stribeck else None)  # fmt: skip
                vn, a = vn_arr.tolist(), a_arr.tolist()
            v = vn
            if i + 1 < n:
                qm = [x + h * y for x, y in zip(qm, v, strict=True)]
                qm_b[:] = qm
        return [x + hh * y for x, y in zip(qm, v, strict=True)], v, a

    def _advance_vector(self, tau: np.ndarray, n: int, h: float) -> tuple[list, list, list]:
        """The substeps with numpy vectors and ``pinocchio.integrate`` (any joint types)."""
        model, data, aba, tanh = self._model, self._data, pin.aba, np.tanh
        mode, wrenches, euclid = self._mode, self._wrenches, self._euclid
        d, f, iw, w = self._d, self._f, self._iw, self._w
        c0, c1 = self._arm0 + h * (d + self._fw), h * self._fw  # armature = c0 − c1 tanh²
        hh = 0.5 * h
        q, v, a = np.array(self._q), np.array(self._v), np.array(self._a)
        qm = q + hh * v if euclid else pin.integrate(model, q, hh * v)
        for i in range(n):
            vm = v + hh * a
            tt = tau if not wrenches else tau + self._wrench_torque(qm)
            if mode == 2:
                t = tanh(v * iw)
                if self._stribeck:  # the Coulomb level g(q̇) at the substep's start
                    g = f + (self._fs - f) * np.exp(-(v * self._ivs) ** 2)
                    model.armature = (self._arm0 + h * d) + h * g * iw * (1.0 - t * t)
                else:
                    g = None
                    model.armature = c0 - c1 * (t * t)
                a = aba(model, data, qm, vm, tt - d * v - (f if g is None else g) * t)
                vn = v + h * a
                if np.isfinite(vn).all() and np.any(
                    ((v * vn < 0.0) & (np.abs(vn) > w))
                    | ((np.abs(vn - v) > 0.5 * w) & (np.minimum(np.abs(v), np.abs(vn)) < 3.0 * w))
                ):
                    vn, a = self._newton(qm, vm, v, tt, h, vn, g)
            else:
                a = aba(model, data, qm, vm, tt - d * v if mode else tt)
                vn = v + h * a
            v = vn
            if i + 1 < n:
                qm = qm + h * v if euclid else pin.integrate(model, qm, h * v)
        q = qm + hh * v if euclid else pin.integrate(model, qm, hh * v)
        return q.tolist(), v.tolist(), a.tolist()

    def _newton(
        self,
        qm: np.ndarray,
        vm: np.ndarray,
        v: np.ndarray,
        tt: np.ndarray,
        h: float,
        vn: np.ndarray,
        g: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(q̇⁺, q̈)`` of the implicit friction step, by Newton iterations from ``vn``.

        The equation is ``G(x) = M (x − q̇) + h (d x + f tanh(x/w) − tt + nle) = 0`` (M, nle at
        the substep's midpoint).  A Newton step from ``x_k`` is ``(M + h D_k)(x − q̇) =
        h (tt − nle − F(x_k) − D_k (q̇ − x_k))``: one ABA with armature ``h D_k``.  Joints whose
        velocity jumped across zero beyond ``w`` restart from 0, where the tangent of ``tanh`` is
        steepest and Newton approaches the root monotonically.  ``g``: the Stribeck Coulomb
        level of the substep [N·m] (None: ``f``).
        """
        w = self._w
        cross = (v * vn < 0.0) & (np.abs(vn) > w)
        model, data = self._model, self._data
        d, f, iw, fw = self._d, self._f, self._iw, self._fw
        if g is not None:
            f, fw = g, g * iw
        arm_h, hfw, tol = self._arm0 + h * d, h * fw, 1e-3 * w
        vk = vn
        vk[cross] = 0.0
        for _ in range(self._max_newton):
            t = np.tanh(vk * iw)
            sech2 = 1.0 - t * t
            model.armature = arm_h + hfw * sech2
            a = pin.aba(model, data, qm, vm, tt - d * vk - f * t - (d + fw * sech2) * (v - vk))
            vn = v + h * a
            cross = (vk * vn < 0.0) & (np.abs(vn) > w)
            if cross.any():
                vn[cross] = 0.0
            elif np.abs(vn - vk).max() <= tol:
                break
            vk = vn
        return vn, (vn - v) / h

    def _wrench_torque(self, q: np.ndarray) -> np.ndarray:
        """``Σ J(q)ᵀ w`` [N·m or N] of the external wrenches, J the world-aligned frame Jacobian."""
        total = np.zeros(self.nv)
        model, data = self._model, self._data
        for fid, w in self._wrenches.values():
            J = pin.computeFrameJacobian(model, data, q, fid, _LWA)
            total += J.T @ w
        return total

    # --- queries

    def tool_pose(self) -> np.ndarray:
        """Pose of the tool frame in the world, 4×4 homogeneous [m]."""
        fid = self._tool()
        pin.forwardKinematics(self._truth, self._qdata, np.array(self._q))
        return pin.updateFramePlacement(self._truth, self._qdata, fid).homogeneous

    def tool_poses(self, q: np.ndarray, out: tuple[np.ndarray, np.ndarray] | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Tool poses at many configurations (for logs, after a run): what :meth:`tool_pose`
        gives with the plant at each row of ``q`` (kinematics only; the state is not touched).

        Args:
            q: ``(N, nq)`` configurations [rad or m].
            out: optional ``((N, 3), (N, 3, 3))`` arrays to fill.

        Returns:
            ``(positions (N, 3) [m], rotations (N, 3, 3))``, world frame.
        """
        q = np.asarray(q, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != self.nq:
            raise ShapeError(f"q: expected shape (N, {self.nq}), got shape {q.shape}")
        fid = self._tool()
        pos, rot = out if out is not None else (np.empty((len(q), 3)), np.empty((len(q), 3, 3)))
        model, data, fk, place = self._truth, self._qdata, pin.forwardKinematics, pin.updateFramePlacement
        for i in range(len(q)):
            fk(model, data, q[i])
            T = place(model, data, fid)
            pos[i], rot[i] = T.translation, T.rotation
        return pos, rot

    def tool_velocity(self) -> np.ndarray:
        """Tool frame velocity ``[v; ω]`` [m/s, rad/s], world-aligned, at its origin."""
        fid = self._tool()
        pin.forwardKinematics(self._truth, self._qdata, np.array(self._q), np.array(self._v))
        return pin.getFrameVelocity(self._truth, self._qdata, fid, _LWA).vector.copy()

    def energy(self) -> float:
        """Kinetic + potential energy [J] of the true model (payload included); potential
        ``−Σ m gᵀ c`` of the moving bodies, zero at the world origin."""
        q, v = np.array(self._q), np.array(self._v)
        ke = pin.computeKineticEnergy(self._truth, self._qdata, q, v)
        pe = pin.computePotentialEnergy(self._truth, self._qdata, q)
        return float(ke + pe)

    @property
    def coulomb_width(self) -> float:
        """``w`` of the smoothed Coulomb sign ``tanh(q̇/w)`` [rad/s or m/s]."""
        return self._w

    @property
    def friction_law(self) -> str:
        """``"coulomb"`` or ``"stribeck"`` (see the constructor)."""
        return "stribeck" if self._stribeck else "coulomb"

    def friction_torque(self, dq: object) -> np.ndarray:
        """The true friction torque F(q̇) [N·m or N] the plant applies at velocity ``dq``
        [rad/s or m/s]: ``d q̇ + f tanh(q̇/w)``, or with ``friction="stribeck"``
        ``d q̇ + (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇/w)`` (F_c = f, F_s = static_ratio·f;
        the integrator evaluates the Stribeck level at each substep's start velocity)."""
        v = as_vector(dq, self.nv, "dq", "rad/s or m/s")
        level = self._f
        if self._stribeck:
            level = self._f + (self._fs - self._f) * np.exp(-((v * self._ivs) ** 2))
        return self._d * v + level * np.tanh(v * self._iw)


# ================================================================================================
# MuJoCo
# ================================================================================================

_INTEGRATORS = ("euler", "implicit", "implicitfast", "rk4")


class MuJoCoPlant(Plant):
    """MuJoCo on the same URDF as the Pinocchio model: an independent engine as the plant.

    * The URDF is loaded directly (``mujoco.MjSpec.from_file``); the finger joints are welded
      (``spec.delete``) when the Pinocchio model has them locked, and the remaining joints must
      be the Pinocchio model's, one to one (:class:`DescriptionError` otherwise).  The mass matrix
      and gravity torque are compared with Pinocchio's at construction (relative 1e-6).
    * Contacts are disabled (the links would collide with each other), so is MuJoCo's silent
      reset to ``qpos0`` on a bad acceleration (:meth:`step` raises instead).  Joint limits stay
      active: the end stops of the real arm (MuJoCo's soft limit constraints).
    * Friction: the URDF's ``damping`` → ``dof_damping`` (implicit in ``implicitfast``),
      ``friction`` → ``dof_frictionloss``: a constraint, i.e. stiction up to ``f``.  MuJoCo's
      default *soft* constraint lets a loaded joint creep (measured: 0.44 rad in 1 s on the
      wrist at 60 % of ``f``).  ``stiff_friction`` (default) sets the friction-loss ``solimp``
      to (0.9999, 0.9999) (the stiffest MuJoCo allows) and its time constant to two steps
      (creep then ~8e-5 rad/s at 60 % of ``f``), and ``noslip_iterations`` (default 10) runs
      MuJoCo's no-slip pass, which removes the softness: measured drift ≤ 3e-6 rad in 1 s at
      40 … 90 % of ``f`` (for ~10 % more time per step).
    * ``τ`` and the external torque go to ``qfrc_applied`` (held over the period); wrenches to
      ``xfrc_applied`` of the body carrying the frame, which MuJoCo applies at the body's centre
      of mass, so the moment ``(p_frame − p_com) × f`` is added, recomputed every step from the
      current kinematics (``mj_step1`` → forces → ``mj_step2``).
    * Payload: the point mass is merged into ``body_mass``, ``body_ipos``, ``body_iquat``,
      ``body_inertia`` of the body carrying the frame (``gripper_tip`` itself: the URDF keeps it
      as a body, ``fusestatic="false"``), then ``mj_setConst`` (which moves ``qpos`` to
      ``qpos0``; the state is put back).

    ``timestep`` (default 0.5 ms, two steps per 1 ms period) is the longest MuJoCo step.
    ``implicitfast`` is first order (semi-implicit Euler with implicit damping): measured
    5.6e-3, 2.8e-3, 1.4e-3 rad after a 0.2 s friction-free fall at 1, 0.5, 0.25 ms (Pinocchio's
    plant: 6.3e-6 rad at 1 ms), energy drift 9e-4 J in 1 s at 0.5 ms; 0.5 ms halves the
    error of 1 ms for ~1.6× the cost.
    """

    kind = "mujoco"

    def __init__(
        self,
        robot_or_urdf: object,
        timestep: float = 5e-4,
        integrator: str = "implicitfast",
        friction_scale: float = 1.0,
        tool_frame: str = TOOL_FRAME,
        stiff_friction: bool = True,
        noslip_iterations: int = 10,
        urdf: str | Path | None = None,
    ):
        """
        Args:
            robot_or_urdf: ``pinocchio.RobotWrapper`` from ``youbot_model.load`` (its
                ``variant.urdf`` is loaded), a URDF path (the finger joints are then locked), or
                a RobotWrapper / Model with ``urdf`` given.
            timestep: longest MuJoCo step [s].
            integrator: ``"implicitfast"`` (default), ``"implicit"``, ``"euler"`` or ``"rk4"``.
            friction_scale: factor on damping and friction loss (0: friction-free).
            tool_frame: frame of :meth:`tool_pose` and :meth:`tool_velocity`.
            stiff_friction: stiffen the friction-loss constraints (see the class docstring).
            noslip_iterations: iterations of MuJoCo's no-slip pass on the friction loss (0: off).
            urdf: the URDF to load, overriding the robot's.
        """
        import mujoco  # optional dependency: only this plant needs it

        self._mj = mujoco
        model, path = _pin_robot(robot_or_urdf)
        if urdf is not None:
            path = Path(urdf)
        if path is None:
            raise OptionError("MuJoCoPlant needs the URDF: pass a youbot_model.load() robot or urdf=PATH")
        if not path.is_file():
            raise DescriptionError(path, "no such URDF file")
        if model.nq != model.nv:
            raise DescriptionError(path, "MuJoCoPlant supports revolute and prismatic joints only")
        super().__init__(model, tool_frame, friction_scale)
        self._urdf = path
        self._max_h = _positive(timestep, "timestep", "s", MAX_DT)
        if integrator not in _INTEGRATORS:
            raise UnknownNameError("integrator", integrator, _INTEGRATORS)
        if not isinstance(noslip_iterations, int) or noslip_iterations < 0:
            raise OptionError(f"noslip_iterations: expected an integer >= 0, got {noslip_iterations!r}")
        self._stiff = bool(stiff_friction)

        spec = mujoco.MjSpec.from_file(str(path))
        for name in FINGER_JOINTS:
            joint = spec.joint(name)
            if joint is not None and not model.existJointName(name):
                spec.delete(joint)  # welds the finger (closed, q = 0) like Pinocchio's locking
        try:
            m = spec.compile()
        except Exception as exc:  # mujoco raises ValueError with the compiler's message
            raise DescriptionError(path, f"MuJoCo cannot compile it: {exc}") from exc
        self._m, self._d = m, mujoco.MjData(m)
        self._map_joints(path)
        # no contacts; no silent reset to qpos0 on a bad acceleration (step raises instead)
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
            mujoco.mjtDisableBit.mjDSBL_AUTORESET
        )
        m.opt.integrator = int(getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}"))
        m.opt.noslip_iterations = noslip_iterations
        m.opt.timestep = self._max_h
        self._damping0 = m.dof_damping.copy()
        self._frictionloss0 = m.dof_frictionloss.copy()
        self._body0 = (m.body_mass.copy(), m.body_ipos.copy(), m.body_iquat.copy(), m.body_inertia.copy())
        self._payload_body: int | None = None
        self._xfrc: list[tuple[int, np.ndarray, np.ndarray]] = []  # (body, offset in body, wrench)
        self._check_dynamics(path)
        self._update_truth()
        self._set_state(_default_q(model), np.zeros(self.nv))

    # --- construction helpers

    def _map_joints(self, path: Path) -> None:
        m, model, mj = self._m, self._nominal, self._mj
        mj_names = [m.joint(i).name for i in range(m.njnt)]
        pin_names = list(model.names[1:])
        if sorted(mj_names) != sorted(pin_names):
            raise DescriptionError(
                path,
                "MuJoCo and Pinocchio joints differ: only in MuJoCo "
                f"{sorted(set(mj_names) - set(pin_names))}, only in Pinocchio "
                f"{sorted(set(pin_names) - set(mj_names))}",
            )
        qadr, dadr = np.zeros(model.nq, dtype=np.intp), np.zeros(model.nv, dtype=np.intp)
        ok_types = (int(mj.mjtJoint.mjJNT_HINGE), int(mj.mjtJoint.mjJNT_SLIDE))
        for j in range(1, model.njoints):
            name = model.names[j]
            jm = m.joint(name)
            if int(m.jnt_type[jm.id]) not in ok_types or model.joints[j].nq != 1:
                raise DescriptionError(path, f"joint {name!r}: only 1-dof hinge/slide joints supported")
            if np.any(m.jnt_pos[jm.id] != 0.0):
                raise DescriptionError(path, f"joint {name!r}: MuJoCo joint not at its body's origin")
            qadr[model.joints[j].idx_q] = m.jnt_qposadr[jm.id]
            dadr[model.joints[j].idx_v] = m.jnt_dofadr[jm.id]
        self._identity = bool(np.array_equal(qadr, np.arange(m.nq)) and np.array_equal(dadr, np.arange(m.nv)))
        self._qadr, self._dadr = qadr, dadr

    def _check_dynamics(self, path: Path) -> None:
        """The Pinocchio model and MuJoCo's reading of the URDF must be the same robot."""
        mj, m, d, model = self._mj, self._m, self._d, self._nominal
        q = _default_q(model) + 0.1
        d.qpos[self._qadr] = q
        d.qvel[:] = 0.0
        mj.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mj.mj_fullM(m, d, M)
        M = M[np.ix_(self._dadr, self._dadr)]
        data = model.createData()
        M_pin = pin.crba(model, data, q)
        g_pin = pin.computeGeneralizedGravity(model, data, q)
        err_M = np.abs(M - M_pin).max() / max(1e-12, np.abs(M_pin).max())
        err_g = np.abs(d.qfrc_bias[self._dadr] - g_pin).max() / max(1e-12, np.abs(g_pin).max(initial=1.0))
        if err_M > 1e-6 or err_g > 1e-6:
            raise DescriptionError(
                path,
                f"MuJoCo's model of this URDF differs from the Pinocchio model (relative error "
                f"M {err_M:.1e}, g {err_g:.1e}): pass the robot loaded from this URDF",
            )

    def _body_of(self, fid: int) -> tuple[int, pin.SE3]:
        """(MuJoCo body, frame placement in that body) carrying the Pinocchio frame ``fid``."""
        model, m = self._nominal, self._m
        frame = model.frames[fid]
        bid = self._mj.mj_name2id(m, int(self._mj.mjtObj.mjOBJ_BODY), frame.name)
        if bid >= 0 and frame.type == pin.FrameType.BODY:
            return bid, pin.SE3.Identity()
        j = frame.parentJoint
        if j == 0:
            return 0, frame.placement  # the world body is the Pinocchio universe here
        return int(m.jnt_bodyid[m.joint(model.names[j]).id]), frame.placement

    # --- engine hooks

    def _max_substep(self) -> float:
        return self._max_h

    def _set_dt(self, dt: float) -> None:
        super()._set_dt(dt)
        h = self._h_last
        self._m.opt.timestep = h
        if self._stiff:
            self._m.dof_solimp[:, :2] = 0.9999
            self._m.dof_solref[:, 0] = 2.0 * h
            self._m.dof_solref[:, 1] = 1.0

    def _get_q(self) -> np.ndarray:
        return self._d.qpos.copy() if self._identity else self._d.qpos[self._qadr]

    def _get_dq(self) -> np.ndarray:
        return self._d.qvel.copy() if self._identity else self._d.qvel[self._dadr]

    def _set_state(self, q: np.ndarray, dq: np.ndarray) -> None:
        mj, m, d = self._mj, self._m, self._d
        mj.mj_resetData(m, d)
        d.qpos[self._qadr] = q
        d.qvel[self._dadr] = dq
        mj.mj_forward(m, d)

    def _externals_changed(self) -> None:
        self._d.xfrc_applied[:] = 0.0
        self._xfrc = []
        for fid, w in self._wrenches.values():
            bid, X = self._body_of(fid)
            self._xfrc.append((bid, X.translation.copy(), w))

    def _truth_changed(self) -> None:
        mj, m = self._mj, self._m
        s = self._friction_scale
        m.dof_damping[:] = self._damping0 * s
        m.dof_frictionloss[:] = self._frictionloss0 * s
        mass0, ipos0, iquat0, inertia0 = self._body0
        if self._payload_body is not None:
            b = self._payload_body
            m.body_mass[b], m.body_ipos[b] = mass0[b], ipos0[b]
            m.body_iquat[b], m.body_inertia[b] = iquat0[b], inertia0[b]
            self._payload_body = None
        if self._payload is not None:
            frame, mass, offset = self._payload
            b, X = self._body_of(self._nominal.getFrameId(frame))
            p = X.act(offset)
            self._merge_point_mass(b, mass, p)
            self._payload_body = b
        d = self._d
        qpos, qvel, t = d.qpos.copy(), d.qvel.copy(), d.time
        mj.mj_setConst(m, d)  # it leaves d at qpos0: put the state back
        d.qpos[:], d.qvel[:], d.time = qpos, qvel, t
        mj.mj_forward(m, d)

    def _merge_point_mass(self, b: int, mass: float, p: np.ndarray) -> None:
        """Add a point mass [kg] at ``p`` [m] (body frame) to MuJoCo body ``b``'s inertia."""
        m = self._m
        m0, c0 = float(m.body_mass[b]), m.body_ipos[b].copy()
        R0 = np.zeros(9)
        self._mj.mju_quat2Mat(R0, m.body_iquat[b])
        R0 = R0.reshape(3, 3)
        I0 = R0 @ np.diag(m.body_inertia[b]) @ R0.T  # about c0, body axes
        mt = m0 + mass
        c = (m0 * c0 + mass * p) / mt

        def shift(mk: float, r: np.ndarray) -> np.ndarray:
            return mk * (float(r @ r) * np.eye(3) - np.outer(r, r))

        I = I0 + shift(m0, c0 - c) + shift(mass, p - c)
        vals, vecs = np.linalg.eigh(0.5 * (I + I.T))
        if np.linalg.det(vecs) < 0:
            vecs[:, 0] = -vecs[:, 0]
        quat = np.zeros(4)
        self._mj.mju_mat2Quat(quat, vecs.reshape(-1))
        m.body_mass[b], m.body_ipos[b] = mt, c
        m.body_iquat[b], m.body_inertia[b] = quat, np.maximum(vals, 0.0)

    # --- integration

    def _advance(self, tau: np.ndarray, n: int, h: float) -> None:
        mj, m, d = self._mj, self._m, self._d
        q0, v0 = d.qpos.copy(), d.qvel.copy()
        if self._identity:
            d.qfrc_applied[:] = tau + self._tau_ext if self._has_tau_ext else tau
        else:
            d.qfrc_applied[self._dadr] = tau + self._tau_ext
        if not self._xfrc:
            mj.mj_step(m, d, n)
        else:
            for _ in range(n):
                mj.mj_step1(m, d)
                self._apply_wrenches()
                mj.mj_step2(m, d)
        if not (_isfinite(sum(d.qvel.tolist())) and _isfinite(sum(d.qpos.tolist()))):
            d.qpos[:], d.qvel[:] = q0, v0
            mj.mj_forward(m, d)
            raise NonFiniteError(f"the plant state became non-finite over the step (tau = {tau}); state kept")

    def _apply_wrenches(self) -> None:
        """xfrc_applied for the current kinematics: MuJoCo applies it at the body's COM."""
        d = self._d
        d.xfrc_applied[:] = 0.0
        for bid, offset, w in self._xfrc:
            p = d.xpos[bid] + d.xmat[bid].reshape(3, 3) @ offset
            f = w[:3]
            d.xfrc_applied[bid, :3] += f
            d.xfrc_applied[bid, 3:] += w[3:] + np.cross(p - d.xipos[bid], f)

    # --- queries

    def _frame_kinematics(self, fid: int) -> tuple[np.ndarray, np.ndarray, int, pin.SE3]:
        mj, m, d = self._mj, self._m, self._d
        mj.mj_kinematics(m, d)
        bid, X = self._body_of(fid)
        return d.xpos[bid].copy(), d.xmat[bid].reshape(3, 3).copy(), bid, X

    def tool_pose(self) -> np.ndarray:
        """Pose of the tool frame in the world, 4×4 homogeneous [m], from MuJoCo's kinematics."""
        p, R, _, X = self._frame_kinematics(self._tool())
        T = np.eye(4)
        T[:3, :3] = R @ X.rotation
        T[:3, 3] = p + R @ X.translation
        return T

    def tool_velocity(self) -> np.ndarray:
        """Tool frame velocity ``[v; ω]`` [m/s, rad/s], world-aligned, at its origin (MuJoCo)."""
        mj, m, d = self._mj, self._m, self._d
        p, R, bid, X = self._frame_kinematics(self._tool())
        mj.mj_comPos(m, d)
        mj.mj_comVel(m, d)
        res = np.zeros(6)
        mj.mj_objectVelocity(m, d, int(mj.mjtObj.mjOBJ_BODY), bid, res, 0)  # [ω; v] at the COM
        w, v = res[:3], res[3:]
        return np.concatenate([v + np.cross(w, p + R @ X.translation - d.xipos[bid]), w])

    def energy(self) -> float:
        """Kinetic + potential energy [J] from MuJoCo (``mj_energyPos``, ``mj_energyVel``);
        the potential includes the welded bodies, so it differs from :class:`PinocchioPlant`'s
        by a constant."""
        mj, m, d = self._mj, self._m, self._d
        mj.mj_forward(m, d)
        mj.mj_energyPos(m, d)
        mj.mj_energyVel(m, d)
        return float(d.energy[0] + d.energy[1])

    @property
    def mj_model(self) -> Any:
        """The ``mujoco.MjModel`` (for viewers and tests; changing it changes the plant)."""
        return self._m

    @property
    def mj_data(self) -> Any:
        """The ``mujoco.MjData``."""
        return self._d


# ================================================================================================


def make_plant(kind: str, robot: object, **options: Any) -> Plant:
    """A plant of ``kind`` (``"pinocchio"`` or ``"mujoco"``) for ``robot``.

    Args:
        kind: see :data:`KINDS`.
        robot: ``youbot_model.load(...)`` (or what the plant's constructor accepts).
        options: passed to :class:`PinocchioPlant` or :class:`MuJoCoPlant`.

    Raises:
        UnknownNameError: unknown kind.
        OptionError: an option the plant does not take.
    """
    classes = {"pinocchio": PinocchioPlant, "mujoco": MuJoCoPlant}
    if kind not in classes:
        raise UnknownNameError("plant", kind, KINDS)
    try:
        return classes[kind](robot, **options)
    except TypeError as exc:
        if "argument" in str(exc):
            raise OptionError(f"{kind} plant: {exc}") from exc
        raise
