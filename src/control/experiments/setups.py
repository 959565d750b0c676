"""What a closed-loop run needs besides its controller: start poses, references, loads.

:class:`Setup` is what a scenario of :mod:`control.experiments.scenarios` builds from a youBot
variant: the reference, the start state and the loads.  The pieces here are shared by the
scenarios and by the compound runs (:mod:`control.experiments.teach`,
:mod:`control.experiments.yielding`, :mod:`control.experiments.bench`):

* :func:`arm_pose`: a full configuration with the arm at thesis-convention angles [deg];
* :func:`circle_setup`: the six-joint circles (``circle20``, ``circle90``, ``push``, ``yield``)
  from :data:`CIRCLE_START_DEG`;
* :func:`frantic_reference` and :func:`moderate_reference`: the joint-space excitations
  (``frantic`` on any arm: around :func:`joint_space_start`, the centre of the joint ranges of an
  arm that is not the youBot);
* :class:`Hold` (a constant joint reference) and :class:`HeldJoints` (some joints of a reference
  held still).

Units: SI (rad, m, s); thesis angles in degrees where the name says ``_DEG``; poses in the world
frame.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.ik import solve_pose
from control.core.trajectories import Circle, Excitation, JointSample
from control.sim.simulation import Disturbance, SimResult
from youbot_model.configuration import configuration, is_euclidean, tangent_limits
from youbot_model.conventions import TOOL_FRAME
from youbot_model.exceptions import OptionError

__all__ = [
    "CIRCLE_START_DEG",
    "FRANTIC_CENTER_DEG",
    "FRANTIC_VMAX",
    "MODERATE_CENTER_DEG",
    "MODERATE_VMAX",
    "HeldJoints",
    "Hold",
    "Setup",
    "arm_pose",
    "circle_setup",
    "frantic_reference",
    "joint_space_start",
    "moderate_reference",
    "range_center",
    "start_on",
    "tool_pose",
]


class Setup(NamedTuple):
    """What a scenario needs besides the controller: reference, start state, loads.

    Attributes:
        reference: joint (``sample(t) -> JointSample``) or Cartesian (``-> CartesianSample``)
            reference, world frame.
        q0, dq0: start state [rad, rad/s].
        cartesian: the reference is Cartesian (the run uses the Jacobian guidance).
        disturbances: external loads of the run.
        extra_metrics: more metrics from the finished run (or None).
    """

    reference: Any
    q0: np.ndarray
    dq0: np.ndarray
    cartesian: bool
    disturbances: tuple[Disturbance, ...] = ()
    extra_metrics: Callable[[SimResult], dict[str, Any]] | None = None


def tool_pose(model: pin.Model, q: np.ndarray) -> pin.SE3:
    """The pose of the tool frame (:data:`~youbot_model.conventions.TOOL_FRAME`) at ``q`` [rad],
    world frame (translation [m])."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(TOOL_FRAME)].copy()


def arm_pose(model: pin.Model, theta_deg: list[float] | tuple[float, ...]) -> np.ndarray:
    """The full configuration q (nq,) [rad] with the five arm joints at thesis-convention angles
    ``theta_deg`` [deg] (:func:`youbot_model.from_thesis`) and every other joint (base) at its
    neutral value."""
    q = pin.neutral(model)
    idx = [model.joints[model.getJointId(n)].idx_q for n in ym.ARM_JOINTS]
    q[idx] = ym.from_thesis(np.radians(theta_deg))
    return q


def start_on(model: pin.Model, reference: Any, q_seed: np.ndarray) -> np.ndarray:
    """The configuration [rad] whose tool pose is the Cartesian ``reference``'s at t = 0 (least
    squares from ``q_seed``).

    Raises:
        OptionError: the pose is not reachable (IK error above 1e-10 [m, rad])."""
    s = reference.sample(0.0)
    q, err = solve_pose(model, s.p, s.R, q_seed, TOOL_FRAME)
    if err > 1e-10:
        raise OptionError(f"the scenario's start pose is not reachable (IK error {err:.2e})")
    return q


#: Thesis-convention arm angles [deg] of the six-joint circles' start: tool pointing forward and
#: down, away from any singularity ("the end-effector points arbitrarily away from any axis").
CIRCLE_START_DEG = [10.0, 30.0, 50.0, 40.0, 20.0]


def circle_setup(robot: pin.RobotWrapper, diameter: float, period: float) -> Setup:
    """The circles of the thesis (Figs. 4-3..4-6): from the arm at :data:`CIRCLE_START_DEG`
    (at rest), the tool traces a horizontal circle of ``diameter`` [m] in ``period`` [s] per
    revolution, starting along +x (world) with a 1 s speed ramp, its orientation held (Cartesian
    reference)."""
    model = robot.model
    q0 = arm_pose(model, CIRCLE_START_DEG)
    T0 = tool_pose(model, q0)
    r = diameter / 2
    ref = Circle(T0.translation - np.array([r, 0.0, 0.0]), r, period, normal=(0, 0, 1), R=T0.rotation,
                 ramp=1.0, start_direction=(1, 0, 0))  # fmt: skip
    return Setup(ref, q0, np.zeros(model.nv), True)


#: Thesis-convention arm angles [deg] around which the frantic excitation swings: the wrist
#: near vertical (θ2 + θ3 + θ4 = 20°), so that joint 4's gravity leaves room in its 2 N·m.
FRANTIC_CENTER_DEG = [0.0, 30.0, 50.0, -60.0, 0.0]
#: Velocity bounds [rad/s] of the excitation per arm joint: the URDF's viscous friction
#: (1 N·m·s/rad on joint 4, 0.5 on joint 5) plus 0.5 N·m Coulomb would otherwise exceed the
#: wrist's 2 N·m and 1 N·m effort limits.  With them the true model needs at most ~91 % of
#: joint 4's limit and ≤ 83 % elsewhere.
FRANTIC_VMAX = (1.0, 0.8, 0.8, 0.45, 0.4)


def _is_youbot(model: pin.Model) -> bool:
    return all(model.existJointName(n) for n in ym.ARM_JOINTS)


def _joint_space(model: pin.Model) -> None:
    """Joint-space scenarios need one velocity per joint: revolute, prismatic or continuous."""
    joints = zip(list(model.names)[1:], list(model.joints)[1:], strict=True)
    bad = [(name, j.shortname()) for name, j in joints if j.nv != 1 or j.nq not in (1, 2)]
    if bad:
        raise OptionError(f"a joint-space scenario needs one-degree-of-freedom joints (revolute, prismatic "
                          f"or continuous); the model {model.name!r} has joint {bad[0][0]!r} of type "
                          f"{bad[0][1]} (nq = {model.nq}, nv = {model.nv})")  # fmt: skip


def range_center(model: pin.Model) -> np.ndarray:
    """The middle of every joint's position range, a configuration (nq,) [rad or m] (the neutral
    value of a joint with an infinite limit; a continuous joint at θ = 0, ``(cos, sin) = (1, 0)``):
    the start of the joint-space scenarios on an arm that is not the youBot.

    Raises:
        OptionError: the model has a joint of several degrees of freedom (free, spherical, planar).
    """
    _joint_space(model)
    if not is_euclidean(model):  # the middle of the bounded tangent coordinates, 0 on the others
        lo, hi = tangent_limits(model)
        finite = np.isfinite(lo) & np.isfinite(hi)
        return configuration(model, 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)))
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    finite = np.isfinite(lo) & np.isfinite(hi)
    return np.where(finite, 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)), pin.neutral(model))


def joint_space_start(model: pin.Model) -> np.ndarray:
    """Where ``frantic`` swings around and ``hold`` holds [rad or m]: the youBot's arm at
    :data:`FRANTIC_CENTER_DEG` (:func:`arm_pose`), any other arm at :func:`range_center`."""
    return arm_pose(model, FRANTIC_CENTER_DEG) if _is_youbot(model) else range_center(model)


def frantic_reference(model: pin.Model, seed: int = 0) -> Excitation:
    """The excitation of ``frantic``: 5 harmonics of a 10 s period, |q̇| ≤ FRANTIC_VMAX,
    |q̈| ≤ 3 rad/s², 10 % of each range kept free at both ends (bounds analytic), faded in
    from rest over 1 s.

    On an arm that is not the youBot: around :func:`range_center`, |q̇| ≤ min(1, ½ of the
    URDF's velocity limit) [rad/s or m/s], an infinite position limit (a continuous joint's)
    taken as π from the centre (:meth:`Excitation.within`; its ``q`` is then the (nq,)
    configuration).

    Raises:
        OptionError: the model has a joint of several degrees of freedom (free, spherical, planar).
    """
    if not _is_youbot(model):
        return _any_arm_excitation(model, seed)
    q0 = arm_pose(model, FRANTIC_CENTER_DEG)
    vmax = np.ones(model.nv)
    idx = [model.joints[model.getJointId(n)].idx_v for n in ym.ARM_JOINTS]
    vmax[idx] = FRANTIC_VMAX
    return Excitation(q0, model.lowerPositionLimit, model.upperPositionLimit, vmax=vmax, amax=3.0,
                      period=10.0, harmonics=5, seed=seed, margin=0.1, fade=1.0,
                      fade_mode="warp")  # fmt: skip


def _any_arm_excitation(model: pin.Model, seed: int) -> Excitation:
    vlim = model.velocityLimit
    vmax = np.where(np.isfinite(vlim) & (vlim > 0.0), np.minimum(1.0, 0.5 * np.abs(vlim)), 1.0)
    return Excitation.within(model, vmax=vmax, amax=3.0, period=10.0, harmonics=5, q0=range_center(model),
                             margin=0.1, seed=seed, fade=1.0, fade_mode="warp")  # fmt: skip


#: Thesis-convention arm angles [deg] of the ``moderate`` excitation's centre (the fault matrix's
#: primary task, :mod:`control.experiments.faults`): closer to upright than ``frantic``'s, so that the
#: shoulder's and elbow's gravity leave room for a 0.5 kg payload.
MODERATE_CENTER_DEG = [0.0, 10.0, 50.0, -55.0, 0.0]
#: Velocity bounds [rad/s] of the moderate excitation per arm joint (0: the joint is held at the
#: centre; arm_joint_5's doubled Coulomb friction alone would equal its 1 N·m limit).
MODERATE_VMAX = (0.5, 0.3, 0.3, 0.15, 0.0)


class HeldJoints:
    """A joint reference with some joints held at ``q0`` (zero velocity and acceleration).

    Args:
        reference: a joint reference with ``q0``, ``period``, ``sample`` and ``sample_many``.
        joints: the velocity indices of the held joints.
    """

    def __init__(self, reference: Any, joints: list[int]):
        self.reference, self.joints = reference, list(joints)
        self.q0 = reference.q0.copy()
        self.period = reference.period

    def _hold(self, s: JointSample) -> JointSample:
        q, dq, ddq = s.q.copy(), s.dq.copy(), s.ddq.copy()
        j = self.joints
        q[..., j], dq[..., j], ddq[..., j] = self.q0[j], 0.0, 0.0
        return JointSample(q, dq, ddq)

    def sample(self, t: float) -> JointSample:
        """The reference's sample at ``t`` [s] with the held joints at ``q0``, at rest."""
        return self._hold(self.reference.sample(t))

    def sample_many(self, times: object) -> JointSample:
        """:meth:`sample` at many times (N,) [s]: arrays (N, nv)."""
        return self._hold(self.reference.sample_many(times))


def moderate_reference(model: pin.Model, seed: int = 0) -> HeldJoints:
    """A slower, smaller ``frantic``: the same 5-harmonic, 10 s excitation around
    :data:`MODERATE_CENTER_DEG` with |q̇| ≤ :data:`MODERATE_VMAX` (≤ 32 % of the URDF's 1.57 rad/s),
    |q̈| ≤ 1 rad/s², arm_joint_5 held (the primary task of :mod:`control.experiments.faults`)."""
    q0 = arm_pose(model, MODERATE_CENTER_DEG)
    vmax = np.ones(model.nv)
    idx = [model.joints[model.getJointId(n)].idx_v for n in ym.ARM_JOINTS]
    held = [i for i, v in zip(idx, MODERATE_VMAX, strict=True) if v == 0.0]
    vmax[idx] = [v if v > 0 else 1.0 for v in MODERATE_VMAX]
    ref = Excitation(q0, model.lowerPositionLimit, model.upperPositionLimit, vmax=vmax, amax=1.0,
                     period=10.0, harmonics=5, seed=seed, margin=0.1, fade=1.0,
                     fade_mode="warp")  # fmt: skip
    return HeldJoints(ref, held)


class Hold:
    """A constant joint reference at ``q`` [rad], at rest (a gravity-compensated arm has no goal).

    Args:
        q: the configuration held [rad or m].
        nv: the velocity size (default ``len(q)``; a model with continuous joints: ``model.nv``,
            its ``q`` having ``nq`` entries).
    """

    def __init__(self, q: object, nv: int | None = None):
        self.q = np.array(q, dtype=np.float64)
        self.nv = self.q.size if nv is None else int(nv)

    def sample(self, t: float) -> JointSample:
        """``q`` with zero velocity and acceleration (nv,), at any ``t`` [s]."""
        z = np.zeros(self.nv)
        return JointSample(self.q.copy(), z, z.copy())
