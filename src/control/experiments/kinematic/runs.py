"""The thesis' kinematic experiments (ch. 4, "kinematic demo", Figs. 4-11..4-15) and the object capture.

:func:`kinematic_circle` (the 100 mm circle, 25 revolutions, 5-joint arm, effector pointing
down), :func:`object_capture_line` (the moving base of the object capture, the effector held
still in the world until the arm runs out of reach) and :func:`freedoms_pose_tracking` (a full
6-D pose trajectory, the base joints as extra freedoms; its target :class:`SwayingPose`), each
a :func:`~control.experiments.kinematic.simulate_kinematic` run with its own metrics.  Units: SI
(m, rad, s), world frame.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.guidance import GuidanceStatus, JacobianGuidance, unrealisable_rotation_axis
from control.core.trajectories import CartesianSample, Circle, ObjectCapture
from control.experiments.kinematic.simulation import KinematicResult, simulate_kinematic
from youbot_model.exceptions import OptionError
from youbot_model.validation import as_positive, as_vector

__all__ = [
    "CIRCLE_CENTER",
    "SwayingPose",
    "freedoms_pose_tracking",
    "kinematic_circle",
    "object_capture_line",
]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _down(R: np.ndarray) -> np.ndarray:
    """R made exactly pointing down (tool z along world −z), keeping its heading (yaw)."""
    x = R[:, 0].copy()
    x[2] = 0.0
    x /= np.linalg.norm(x)
    z = np.array([0.0, 0.0, -1.0])
    return np.column_stack((x, np.cross(z, x), z))


#: Centre [m] (world frame) of :func:`kinematic_circle`'s default circle.
CIRCLE_CENTER = (0.167, 0.22, 0.10)


def kinematic_circle(
    revolutions: int = 25,
    radius: float = 0.05,
    period: float = 4.0,
    *,
    center: object = CIRCLE_CENTER,
    dt: float = 1e-3,
    orientation: str = "log",
    task_weights: object = None,
    omega: float = 100.0,
    zeta: float = 1.0,
    log_every: int = 1,
) -> KinematicResult:
    """The thesis' kinematic demo (Figs. 4-11..4-15): the 5-joint arm traces a horizontal circle.

    "Twenty-five revolutions of a one-hundred-millimeter circle": 100 mm is read as the
    *diameter* (radius 0.05 m), as the thesis gives its other circles by diameter ("increased
    from 20 millimeters to 90 millimeters").  Model ``ym.load("fixed", "kuka")``; the
    effector points straight down with a constant heading (the heading of
    ``POSES["capture_start"]``), which the arm can hold all around (joint 5 turns against
    joint 1), so the 6-D task is realisable although J is 6 × 5.  The circle lies in the
    horizontal plane z = 0.10 m, centred beside the platform 0.22 m to the left of joint 1's
    axis (``CIRCLE_CENTER``): every point is 0.17…0.27 m from that axis, away from the
    stretched-arm singularity and from the joint limits.  The start pose is solved by least
    squares on the forward kinematics from ``POSES["capture_start"]``.

    Orientation errors are reported "in the realisable directions": a 6 × 5 Jacobian misses
    one twist direction, its left null vector ``ν = [ν_v; ν_ω]`` (``νᵀJ = 0``); no joint motion
    rotates the tool about ``b = ν_ω/|ν_ω|`` (for the tool pointing down ``ν = [0; b]`` exactly,
    b horizontal and perpendicular to the pitch axis: thesis eq. (68)), so the component of
    ``e_R = log(R_d Rᵀ)`` along b is removed (per logged step, b from the J at that step).  For a
    realisable trajectory it is second order anyway (a first-order error ``J δq`` is ⊥ ν); the
    unprojected ``max_full_orientation_error_rad`` is reported too.

    Measured (25 revolutions, period 4 s, dt = 1 ms, ω = 100 rad/s, ζ = 1): position error
    1.9e-11 m in every revolution, orientation error 2.7e-15 rad, spike ratio 1.000003; the
    position error is RK4's global error, ∝ dt⁴ and ∝ ω² (1.1e-12 m at dt = 0.5 ms).

    Args:
        revolutions: number of revolutions (>= 2).
        radius: circle radius [m].
        period: time per revolution [s].
        center: circle centre (3,) [m], world frame.
        dt: control period [s].
        orientation, task_weights: passed to :class:`JacobianGuidance`.
        omega, zeta: gains of eq. (23).
        log_every: log every k-th step (the per-revolution maxima use logged steps only).

    Returns:
        :class:`KinematicResult`; metrics (besides :func:`simulate_kinematic`'s):
        ``scenario``, ``stable``, ``max_position_error_m`` and
        ``max_realisable_orientation_error_rad`` over revolutions 2..end,
        ``final_position_error_m`` (max over the last revolution), ``max_orientation_error_rad``
        over revolutions 2..end in the realisable rotation directions, ``spike_ratio``
        (max / median of the per-revolution maxima of the position error, revolutions 2..end),
        ``per_revolution_max_position_error_m``, ``per_revolution_max_orientation_error_rad``,
        ``wall_time_s``.  ``stable``: the run completed, stayed finite and its last
        revolution's maximum is at most 10 times the median revolution maximum (no growth).
    """
    if not (isinstance(revolutions, int) and revolutions >= 2):
        raise OptionError(f"revolutions: expected an integer >= 2, got {revolutions!r}")
    robot = ym.load("fixed", "kuka")
    m = robot.model
    c = as_vector(center, 3, "center", "m")
    q_cap = ym.pose("capture_start", m)
    R0 = _down(_tool_rotation(m, q_cap))
    circle = Circle(c, radius, period, normal=(0.0, 0.0, 1.0), R=R0)
    guidance = JacobianGuidance(robot, orientation=orientation, task_weights=task_weights)
    res = simulate_kinematic(robot, circle, revolutions * period, dt, guidance, q_guess=q_cap,
                             log_every=log_every, omega=omega, zeta=zeta)  # fmt: skip
    return KinematicResult(res.log, {**res.metrics, **_circle_metrics(res, revolutions, period)})


def _tool_rotation(m: pin.Model, q: np.ndarray) -> np.ndarray:
    d = m.createData()
    pin.framesForwardKinematics(m, d, q)
    return d.oMf[m.getFrameId(ym.TOOL_FRAME)].rotation.copy()


def _circle_metrics(res: KinematicResult, revolutions: int, period: float) -> dict[str, Any]:
    """Per-revolution maxima and the acceptance numbers (None where a run stopped early)."""
    log, t = res.log, res.log["t"]
    ep = np.linalg.norm(log["position_error"], axis=1)
    eR = np.linalg.norm(log["realisable_orientation_error"], axis=1)
    eF = np.linalg.norm(log["orientation_error"], axis=1)
    rev = np.minimum((t / period + 1e-9).astype(int), revolutions - 1)
    per_p = [float(ep[rev == r].max()) if np.any(rev == r) else None for r in range(revolutions)]
    per_R = [float(eR[rev == r].max()) if np.any(rev == r) else None for r in range(revolutions)]
    later = rev >= 1
    done = res.metrics["completed"] and res.metrics["finite"] and later.any()
    out: dict[str, Any] = {
        "scenario": "kinematic_circle",
        "revolutions": revolutions,
        "period_s": period,
        "per_revolution_max_position_error_m": per_p,
        "per_revolution_max_orientation_error_rad": per_R,
        "max_position_error_m": float(ep[later].max()) if later.any() else None,
        "final_position_error_m": per_p[-1],
        "max_orientation_error_rad": float(eR[later].max()) if later.any() else None,
        "max_full_orientation_error_rad": float(eF[later].max()) if later.any() else None,
        "spike_ratio": None,
        "stable": False,
    }
    out["max_realisable_orientation_error_rad"] = out["max_orientation_error_rad"]
    if done:
        maxima = np.array([x for x in per_p[1:] if x is not None])
        med = float(np.median(maxima))
        out["spike_ratio"] = float(maxima.max() / med) if med > 0 else math.inf
        last = per_p[-1]  # None only if the last revolution has no logged row
        out["stable"] = last is not None and bool(last <= 10.0 * med)
    return out


def object_capture_line(
    speed: float = 0.1,
    duration: float = 5.0,
    *,
    dt: float = 1e-3,
    drift_tolerance: float = 1e-6,
    omega: float = 100.0,
    zeta: float = 1.0,
    log_every: int = 1,
    guidance_options: dict[str, Any] | None = None,
) -> KinematicResult:
    """The thesis' object capture (ch. 4): the base drives on, the effector holds still in the world.

    Planar model (``ym.load("planar", "kuka")``) with ``base="moving"``: the base drives along
    +x at ``speed`` from the world origin; the arm starts at ``POSES["capture_start"]`` (the
    effector pointing down beside the platform near its foremost reach) and must keep the
    effector at its start pose in the world, i.e. move it backwards relative to the base, until
    it runs out of reach.  The run stops at the first update flagged UNREACHABLE (a clean
    stop: finite state, status logged).

    Returns:
        :class:`KinematicResult`; metrics (besides :func:`simulate_kinematic`'s):
        ``scenario``; ``distance_covered_m``: base travel [m] while the world drift
        ``|p − p_start|`` stayed within ``drift_tolerance``; ``max_drift_m`` over that stretch;
        ``distance_at_stop_m``, ``drift_at_stop_m``; ``stop_status`` (flag names at the stop).
    """
    speed = as_positive(speed, "speed", "m/s")
    robot = ym.load("planar", "kuka")
    m = robot.model
    q_full = ym.pose("capture_start", m)
    d = m.createData()
    pin.framesForwardKinematics(m, d, q_full)
    M = d.oMf[m.getFrameId(ym.TOOL_FRAME)]
    capture = ObjectCapture(M.translation.copy(), (speed, 0.0, 0.0), R=M.rotation.copy(), duration=duration)
    guidance = JacobianGuidance(robot, base="moving", **(guidance_options or {}))
    q0 = q_full[guidance.v_indices]
    res = simulate_kinematic(robot, capture, duration, dt, guidance, q0=q0, base_trajectory=capture,
                             log_every=log_every, omega=omega, zeta=zeta)  # fmt: skip
    log = res.log
    drift = np.linalg.norm(log["p"] - log["p"][0], axis=1)
    within = drift <= drift_tolerance
    last = int(np.argmin(within)) - 1 if not within.all() else len(within) - 1
    travel = log["base_pose"][:, 0] - log["base_pose"][0, 0]
    status = GuidanceStatus(int(log["status"][-1]))
    extra = {
        "scenario": "object_capture_line",
        "speed_m_s": speed,
        "distance_covered_m": float(travel[max(last, 0)]),
        "max_drift_m": float(drift[: max(last, 0) + 1].max()),
        "distance_at_stop_m": float(travel[-1]),
        "drift_at_stop_m": float(drift[-1]),
        "stop_status": [f.name for f in GuidanceStatus if f and f in status],
    }
    return KinematicResult(log, {**res.metrics, **extra})


class SwayingPose:
    """A 6-D pose trajectory: position and orientation sway sinusoidally about a start pose.

    ``p(t) = p0 + A sin(Ωt)``, ``R(t) = exp(φ(t) â) R0`` with ``φ(t) = φ0 sin(Ωt)`` about a fixed
    world axis ``a`` (unit), so ``w = φ̇ a``, ``dw = φ̈ a`` exactly (world frame).

    Args:
        p0: start position (3,) [m], world frame.  R0: start orientation (3, 3).
        amplitude: A (3,) [m].  axis: a (3,) [1] (normalised).  angle: φ0 [rad].
        period: 2π/Ω [s].
    """

    def __init__(self, p0: object, R0: object, amplitude: object, axis: object, angle: float, period: float):
        self.p0 = as_vector(p0, 3, "p0", "m")
        self.R0 = np.asarray(R0, dtype=np.float64)
        self.A = as_vector(amplitude, 3, "amplitude", "m")
        a = as_vector(axis, 3, "axis", "1")
        self.axis = a / np.linalg.norm(a)
        self.angle = float(angle)
        self.rate = 2.0 * math.pi / as_positive(period, "period", "s")

    def sample(self, t: float) -> CartesianSample:
        """The desired state at time t [s] (world frame)."""
        W = self.rate
        s, c = math.sin(W * t), math.cos(W * t)
        phi, dphi, ddphi = self.angle * s, self.angle * W * c, -self.angle * W * W * s
        return CartesianSample(
            self.p0 + self.A * s,
            pin.exp3(phi * self.axis) @ self.R0,
            self.A * (W * c),
            dphi * self.axis,
            self.A * (-W * W * s),
            ddphi * self.axis,
        )


def freedoms_pose_tracking(
    duration: float = 6.0,
    *,
    dt: float = 1e-3,
    angle: float = 0.3,
    period: float = 3.0,
    omega: float = 100.0,
    zeta: float = 1.0,
    log_every: int = 1,
) -> KinematicResult:
    """A full 6-D pose trajectory tracked with the base joints as extra freedoms.

    Planar model, ``base="freedoms"`` (8 Jacobian columns).  The arm starts at
    ``POSES["capture_start"]`` with joint 4 turned by −60°, the tool tilted 60° from vertical
    (pointing down, even the 8 columns could not turn the tool about the horizontal axis
    ``b`` of thesis eq. (68)); the target (:class:`SwayingPose`) sways by (40, −30, 20) mm and by
    ``angle`` about the fixed axis ``b + x̂``, ``b`` the 5-joint arm's unrealisable rotation
    axis there, which the arm alone cannot follow.

    Returns:
        :class:`KinematicResult`; metrics (besides :func:`simulate_kinematic`'s, whose
        ``max_position_error_m`` and ``max_orientation_error_rad`` are the full, not projected,
        6-D errors over the whole run): ``scenario``, ``arm_only_max_orientation_error_rad``
        and ``arm_only_max_position_error_m`` of the 5-joint arm alone (fixed base, same start
        and target; the run is not stopped when flagged unreachable).
    """
    robot = ym.load("planar", "kuka")
    m = robot.model
    q = ym.pose("capture_start", m)
    q[m.joints[m.getJointId("arm_joint_4")].idx_q] -= math.pi / 3
    d = m.createData()
    fid = m.getFrameId(ym.TOOL_FRAME)
    arm = [m.joints[m.getJointId(n)].idx_v for n in ym.ARM_JOINTS]
    J_arm = pin.computeFrameJacobian(m, d, q, fid, _LWA)[:, arm]
    pin.framesForwardKinematics(m, d, q)
    axis = unrealisable_rotation_axis(J_arm) + np.array([1.0, 0.0, 0.0])
    traj = SwayingPose(d.oMf[fid].translation, d.oMf[fid].rotation, (0.04, -0.03, 0.02), axis, angle, period)
    gains: dict[str, Any] = {"log_every": log_every, "omega": omega, "zeta": zeta}
    guidance = JacobianGuidance(robot, base="freedoms")
    res = simulate_kinematic(robot, traj, duration, dt, guidance, q0=q, **gains)
    fixed = ym.load("fixed", "kuka")
    arm_res = simulate_kinematic(fixed, traj, duration, dt, JacobianGuidance(fixed), q0=q[arm],
                                 stop_on_unreachable=False, **gains)  # fmt: skip
    extra = {
        "scenario": "freedoms_pose_tracking",
        "arm_only_max_orientation_error_rad": arm_res.metrics["max_orientation_error_rad"],
        "arm_only_max_position_error_m": arm_res.metrics["max_position_error_m"],
    }
    return KinematicResult(res.log, {**res.metrics, **extra})
