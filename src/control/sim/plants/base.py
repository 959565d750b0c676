"""The interface every plant shares (:class:`Plant`), and the argument checks of the plants.

See :mod:`control.sim.plants` for the interface; :class:`Plant` implements the engine-independent
part (state, time, externals, payload, friction scale, argument checks) and leaves the engine
hooks (``_advance``, ``_set_state``, ...) to :class:`~control.sim.plants.PinocchioPlant` and
:class:`~control.sim.plants.MuJoCoPlant`.
"""

from __future__ import annotations

import abc
import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from youbot_model.conventions import ARM_JOINTS, FINGER_JOINTS, pose
from youbot_model.description import load_urdf
from youbot_model.exceptions import OptionError, UnknownNameError
from youbot_model.robots import tool_frame as resolve_tool_frame
from youbot_model.validation import as_vector

__all__ = ["MAX_DT", "TORQUE_UNIT", "Plant", "as_bounded_positive", "default_configuration", "robot_model"]

#: Longest control period :meth:`Plant.step` accepts [s]; anything longer is a unit mistake.
MAX_DT = 1.0
#: The unit of a joint torque in the messages (revolute or prismatic joints).
TORQUE_UNIT = "N·m or N"

_F64 = np.dtype(np.float64)
_NDARRAY = np.ndarray
_isfinite = math.isfinite


def _fast_vec(x: object, n: int, name: str, unit: str) -> np.ndarray:
    """``x`` as a finite float64 vector of length ``n``, cheaply for an array that already is one.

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


def as_bounded_positive(x: object, name: str, unit: str, upper: float) -> float:
    """``x`` as a float in ``(0, upper]`` [``unit``], or :class:`OptionError` naming ``name``."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise OptionError(f"{name}: expected a positive number [{unit}], got {x!r}") from exc
    if not (0.0 < v <= upper):  # also refuses NaN
        raise OptionError(f"{name}: expected 0 < {name} <= {upper:g} [{unit}], got {x!r}")
    return v


def robot_model(robot_or_model: object) -> tuple[pin.Model, Path | None]:
    """(model, URDF path or None) of a RobotWrapper, a Model or a URDF path (the finger joints
    of a URDF are locked, as ``youbot_model.load`` does).  A RobotWrapper's URDF is its
    ``variant.urdf`` (``youbot_model.load``) or its ``urdf`` attribute
    (``youbot_model.load_robot``).

    Raises:
        OptionError: anything else.
    """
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
    urdf = variant.urdf if variant is not None else getattr(robot_or_model, "urdf", None)
    return model, (Path(urdf) if isinstance(urdf, (str, Path)) else None)


def default_configuration(model: pin.Model) -> np.ndarray:
    """The configuration a plant starts in [rad or m]: the youBot's candle pose (arm straight up,
    inside every joint range), else the model's neutral one."""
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

    def __init__(self, model: pin.Model, tool_frame: str | None, friction_scale: float, robot: object = None):
        """
        Args:
            model: the plant's model (copied).
            tool_frame: the tool frame, or None for the default of
                :func:`youbot_model.tool_frame` (of ``robot`` when given, else of ``model``).
            friction_scale: factor on the URDF's damping and friction (>= 0).
            robot: the RobotWrapper the model came from, if any (its ``tool_frame`` attribute).

        Raises:
            UnknownNameError: ``tool_frame`` is not a frame of the model (lists the frames).
        """
        source = robot if robot is not None and getattr(robot, "model", None) is model else model
        self._tool_name = resolve_tool_frame(source, tool_frame)
        self._nominal = model.copy()  # the description's numbers, never modified
        self._truth = model.copy()  # + payload, × friction_scale: the true dynamics
        self._qdata = self._truth.createData()  # workspace of the queries (tool pose, energy)
        self.nq, self.nv = model.nq, model.nv
        self._joint_names = tuple(model.names[1:])
        self._tool_id = model.getFrameId(self._tool_name)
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
    def tool_frame(self) -> str:
        """The frame of :meth:`tool_pose`, :meth:`tool_velocity` and the payload's default: the
        constructor's ``tool_frame``, else :func:`youbot_model.tool_frame`'s default
        (``gripper_tip`` for the youBot, the model's last frame otherwise)."""
        return self._tool_name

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
        tau = _fast_vec(tau, self.nv, "tau", TORQUE_UNIT)
        if dt != self._dt_last:
            self._set_dt(dt)
        self._advance(tau, self._n_last, self._h_last)
        self._t += self._dt_last

    def _set_dt(self, dt: float) -> None:
        dt = as_bounded_positive(dt, "dt", "s", MAX_DT)
        n = max(1, math.ceil(dt / self._max_substep() * (1.0 - 1e-9)))
        self._dt_last, self._n_last, self._h_last = dt, n, dt / n

    # ------------------------------------------------------------------ externals

    def set_external_torque(self, tau_ext: object) -> None:
        """Joint-space disturbance ``τ_ext`` (``nv``) [N·m or N], held until changed."""
        tau_ext = as_vector(tau_ext, self.nv, "tau_ext", TORQUE_UNIT)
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

    def add_payload(self, mass: float, frame: str | None = None,
                    com_offset: object = (0.0, 0.0, 0.0)) -> None:  # fmt: skip
        """Attach a point mass rigidly at ``frame`` (replacing a previous payload).

        Args:
            mass: [kg], > 0 (use :meth:`remove_payload` to remove it).
            frame: the frame it is attached to (default :attr:`tool_frame`, ``gripper_tip`` for
                the youBot).
            com_offset: its position in ``frame`` [m] (frame's own axes).

        Raises:
            OptionError: mass not positive; UnknownNameError: unknown frame.
        """
        mass = as_bounded_positive(mass, "mass", "kg", 1e3)
        frame = self._tool_name if frame is None else frame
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
        """Pose of the tool frame (:attr:`tool_frame`) in the world: 4×4 homogeneous [m]."""

    @abc.abstractmethod
    def tool_velocity(self) -> np.ndarray:
        """Tool frame velocity ``[v; ω]`` (6,) [m/s, rad/s], world-aligned, at its origin."""

    @abc.abstractmethod
    def energy(self) -> float:
        """Kinetic + potential energy [J] (potential from the engine's own reference)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(nv={self.nv}, t={self._t:.6g} s)"
