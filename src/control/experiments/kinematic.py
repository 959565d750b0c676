"""Kinematic simulation of the Jacobian guidance (thesis ch. 4, "kinematic demo", Figs. 4-11..4-15).

The joints are ideal double integrators driven by the thesis' eq. (23),

    q̈ = q̈_d + D (q̇_d − q̇) + P e_θ,     P = ω², D = 2ζω (per joint),

with ``e_θ``, ``q̇_d``, ``q̈_d`` from :class:`control.core.guidance.JacobianGuidance` (eqs. (13),
(21), (22)).  Near the trajectory ``e_θ ≈ q_d − q``, so every joint error obeys
``ë + 2ζω ė + ω² e = 0``.  Defaults ω = 100 rad/s, ζ = 1: critically damped (no overshoot,
which matters at a joint limit), a settling time of a few 1/ω = 10 ms, and ω dt = 0.1 at the
1 ms period, far inside the stability region of RK4 (|λ dt| ≲ 2.8) where its per-step
amplitude error for the double pole at −ω is ~(ω dt)⁵/120 ≈ 1e-7.

Integration: the closed loop is integrated as one continuous ODE in ``(q, q̇)`` with a
fixed-step classical Runge–Kutta (RK4) at the control period ``dt`` (default 1 ms); the guidance
and the trajectory are evaluated at the four RK4 stages (times t, t + dt/2, t + dt/2, t + dt).
The run starts *on* the trajectory: ``q0`` solves the forward kinematics for the pose at t = 0
(least squares, :func:`solve_pose`) unless given, and ``q̇0 = J⁺ ẋ_d(0)``.

Scenarios: :func:`kinematic_circle` (the thesis' 100 mm circle, 25 revolutions, 5-joint arm,
effector pointing down), :func:`object_capture_line` (the moving base of the object capture,
effector held still in the world until the arm runs out of reach) and
:func:`freedoms_pose_tracking` (a full 6-D pose trajectory, base joints as extra freedoms).

Units: SI (m, rad, s).  Logged poses and errors are in the world frame.
"""

from __future__ import annotations

import math
import time
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.guidance import (
    GuidanceStatus,
    JacobianGuidance,
    UnreachableError,
    express_in_base,
    unrealisable_rotation_axis,
)
from control.core.ik import solve_pose
from control.core.trajectories import CartesianSample, Circle, ObjectCapture
from youbot_model.exceptions import OptionError
from youbot_model.validation import as_positive, as_vector

__all__ = [
    "KinematicResult",
    "SwayingPose",
    "freedoms_pose_tracking",
    "kinematic_circle",
    "object_capture_line",
    "simulate_kinematic",
    "solve_pose",
]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: A task error [m, rad] beyond this stops a run as diverged.
DIVERGENCE = 1.0


class KinematicResult(NamedTuple):
    """Logs and metrics of a kinematic run.

    ``log`` keys (one row per logged step, world frame): ``t`` (N,) [s]; ``q``, ``dq`` (N, n)
    [rad, rad/s] of the solved joints; ``p``, ``R`` (N, 3), (N, 3, 3) tool pose; ``p_d``,
    ``R_d`` desired pose; ``position_error`` (N, 3) [m] ``p_d − p``; ``orientation_error``
    (N, 3) [rad] ``log(R_d Rᵀ)``; ``realisable_orientation_error`` (N, 3) [rad] (the latter
    without its component along the rotation axis the joints cannot produce, see
    :func:`control.core.guidance.unrealisable_rotation_axis`); ``task_error`` (N, 6) the guidance's
    (base frame for ``base="moving"``); ``status`` (N,) int flags; ``sigma_min`` (N,);
    ``base_pose`` (N, 3) for ``base="moving"``; ``joint_names``.

    ``metrics``: JSON-ready numbers (see each scenario).
    """

    log: dict[str, Any]
    metrics: dict[str, Any]


# ---------------------------------------------------------------- start pose


# ---------------------------------------------------------------- the simulation


class _Problem:
    """The sample at time t as the guidance needs it, and the world tool pose for the log."""

    def __init__(self, guidance: JacobianGuidance, trajectory: Any, base_trajectory: Any):
        self.g, self.traj, self.base = guidance, trajectory, base_trajectory
        self.moving = guidance.base == "moving"
        if self.moving and base_trajectory is None:
            raise OptionError("base_trajectory: required for a guidance with base='moving'")
        if not self.moving and base_trajectory is not None:
            raise OptionError(f"base_trajectory: only for base='moving', the guidance has {guidance.base!r}")
        self.relative = self.moving and guidance.sample_rates == "relative"
        self._cache: dict[float, tuple] = {}
        self._world: dict[float, CartesianSample] = {}

    def __call__(self, t: float) -> tuple[CartesianSample, np.ndarray | None, np.ndarray | None]:
        """(sample for the guidance, base velocity in B, base acceleration in B), cached: RK4
        evaluates t + dt/2 twice and the next step starts at this step's t + dt."""
        hit = self._cache.get(t)
        if hit is None:
            hit = self._evaluate(t)
            if len(self._cache) > 3:
                self._cache.clear()
            self._cache[t] = hit
        return hit

    def world_sample(self, t: float) -> CartesianSample:
        """The trajectory's own (world-frame) sample at t, cached."""
        s = self._world.get(t)
        if s is None:
            s = self.traj.sample(t)
            if len(self._world) > 3:
                self._world.clear()
            self._world[t] = s
        return s

    def _evaluate(self, t: float) -> tuple[CartesianSample, np.ndarray | None, np.ndarray | None]:
        if not self.moving:
            return self.world_sample(t), None, None
        pose = self.base.base_pose(t)
        if self.relative:
            return self.traj.sample_in_base(t), None, None
        c, s = math.cos(pose[2]), math.sin(pose[2])
        vw = self.base.base_velocity(t)
        aw = self._base_acceleration(t)
        vb = np.array([c * vw[0] + s * vw[1], -s * vw[0] + c * vw[1], vw[2]])
        ab = np.array([c * aw[0] + s * aw[1], -s * aw[0] + c * aw[1], aw[2]])
        return express_in_base(self.world_sample(t), pose), vb, ab

    def _base_acceleration(self, t: float) -> np.ndarray:
        """World base acceleration: the trajectory's ``base_acceleration(t)`` if it has one, else
        a central difference of ``base_velocity`` (exact for velocities linear in t)."""
        f = getattr(self.base, "base_acceleration", None)
        if f is not None:
            return np.asarray(f(t), dtype=np.float64)
        h = 1e-4
        v_plus, v_minus = self.base.base_velocity(t + h), self.base.base_velocity(t - h)
        return (np.asarray(v_plus, dtype=np.float64) - np.asarray(v_minus, dtype=np.float64)) / (2 * h)

    def world_pose(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Tool pose in the world from the guidance's last FK (B → world for a moving base)."""
        M = self.g.last_tool_pose()
        if not self.moving:
            return M.translation.copy(), M.rotation.copy(), None
        pose = self.base.base_pose(t)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        Rb = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return Rb @ M.translation + np.array([pose[0], pose[1], 0.0]), Rb @ M.rotation, pose


def _gains(x: object, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    a = np.full(n, float(a)) if a.ndim == 0 else as_vector(a, n, name, "1/s")
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise OptionError(f"{name}: expected positive finite values, got {np.array2string(a)}")
    return a


def simulate_kinematic(
    model: object,
    trajectory: Any,
    duration: float,
    dt: float = 1e-3,
    guidance: JacobianGuidance | None = None,
    q0: object = None,
    base_trajectory: Any = None,
    log_every: int = 1,
    *,
    dq0: object = None,
    omega: object = 100.0,
    zeta: object = 1.0,
    q_guess: object = None,
    stop_on_unreachable: bool = True,
) -> KinematicResult:
    """Integrate the guided double integrators (module docstring) along ``trajectory``.

    Args:
        model: RobotWrapper or pinocchio Model (fixed, yaw or planar youBot, or any arm).
        trajectory: anything with ``sample(t) -> CartesianSample`` (world frame).
        duration: simulated time > 0 [s].
        dt: RK4 step = control period > 0 [s].
        guidance: the :class:`JacobianGuidance` (default: one for ``model``, ``base="moving"``
            if ``base_trajectory`` is given, ``"freedoms"`` for a planar model, else ``"arm"``).
        q0: start configuration of the solved joints (n,) [rad]; default: solved on the
            trajectory at t = 0 from ``q_guess`` (:func:`solve_pose`).
        base_trajectory: for ``base="moving"``: ``base_pose(t)`` and ``base_velocity(t)``
            (world frame, e.g. :class:`~control.core.trajectories.ObjectCapture`).
        log_every: log every k-th step (1: all).
        dq0: start velocity (n,) [rad/s]; default ``J⁺ ẋ_d(0)``.
        omega, zeta: ω [rad/s] and ζ [1] of eq. (23), scalars or per joint.
        q_guess: initial guess of the start pose (n,); default the model's neutral
            configuration with ``POSES["capture_start"]`` on the arm joints.
        stop_on_unreachable: end the run at the first step flagged UNREACHABLE (logged).

    Returns:
        :class:`KinematicResult`; its metrics: ``steps``, ``completed``, ``stop_reason``
        (None, ``"unreachable"`` or ``"diverged"``), ``t_end`` [s], ``max_position_error_m``,
        ``max_orientation_error_rad``, ``max_realisable_orientation_error_rad``, first time
        of each status flag ``first_<FLAG>_s`` (or None), ``wall_time_s``,
        ``us_per_update`` (wall time per guidance update).
    """
    m = getattr(model, "model", model)
    duration = as_positive(duration, "duration", "s")
    dt = as_positive(dt, "dt", "s", upper=duration)
    if not (isinstance(log_every, int) and log_every >= 1):
        raise OptionError(f"log_every: expected an integer >= 1, got {log_every!r}")
    if guidance is None:
        planar = m.existJointName("base_x")
        base = "moving" if base_trajectory is not None else ("freedoms" if planar else "arm")
        guidance = JacobianGuidance(model, base=base)
    problem = _Problem(guidance, trajectory, base_trajectory)
    n = guidance.n
    P = _gains(omega, n, "omega") ** 2
    D = 2.0 * _gains(zeta, n, "zeta") * np.sqrt(P)
    q, dq = _start(guidance, problem, q0, dq0, q_guess)

    def f(t: float, q: np.ndarray, dq: np.ndarray):
        """Eq. (23): the closed-loop acceleration at (t, q, q̇), and the guidance result."""
        s, vb, ab = problem(t)
        g = guidance.update(q, dq, s, vb, ab)
        return g.ddq_d + D * (g.dq_d - dq) + P * g.e_q, g

    steps = round(duration / dt)
    logger = _Logger(steps // log_every + 1, n, problem.moving)
    wall0 = time.perf_counter()
    stop, k, updates = _run(f, q, dq, dt, steps, log_every, logger, problem, stop_on_unreachable)
    wall = time.perf_counter() - wall0
    log = logger.finish(guidance)
    return KinematicResult(log, _metrics(log, stop, wall, updates, k))


def _run(f, q, dq, dt, steps, log_every, logger, problem, stop_on_unreachable) -> tuple[str | None, int, int]:
    """The RK4 loop; returns (stop reason, last step, number of guidance updates)."""
    problem.g.reset()
    stop, updates, k = None, 0, 0
    for k in range(steps + 1):
        t = k * dt
        a1, g1 = f(t, q, dq)
        updates += 1
        if k % log_every == 0 or k == steps:
            logger.record(t, q, dq, g1, problem)
        if g1.status & GuidanceStatus.UNREACHABLE and stop_on_unreachable:
            stop = "unreachable"
            break
        if not (np.isfinite(q).all() and np.abs(g1.task_error).max() < DIVERGENCE):
            stop = "diverged"
            break
        if k == steps:
            break
        q, dq = _rk4(f, t, (k + 0.5) * dt, (k + 1) * dt, q, dq, a1)
        updates += 3
    return stop, k, updates


def _rk4(f, t: float, t_half: float, t_next: float, q: np.ndarray, dq: np.ndarray, a1: np.ndarray):
    """One classical RK4 step of (q̇, q̈) = (dq, a(t, q, dq)) from t to t_next, a1 = a(t, q, dq)
    given (the stage times are passed so that they repeat exactly from step to step)."""
    h = t_next - t
    q2, dq2 = q + 0.5 * h * dq, dq + 0.5 * h * a1
    a2 = f(t_half, q2, dq2)[0]
    q3, dq3 = q + 0.5 * h * dq2, dq + 0.5 * h * a2
    a3 = f(t_half, q3, dq3)[0]
    q4, dq4 = q + h * dq3, dq + h * a3
    a4 = f(t_next, q4, dq4)[0]
    q_new = q + (h / 6.0) * (dq + 2.0 * dq2 + 2.0 * dq3 + dq4)
    dq_new = dq + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q_new, dq_new


def _start(guidance, problem, q0, dq0, q_guess) -> tuple[np.ndarray, np.ndarray]:
    """Start state on the trajectory (module docstring)."""
    m, n = guidance.model, guidance.n
    s0, vb, ab = problem(0.0)
    if q0 is None:
        if q_guess is None:
            youbot = all(m.existJointName(j) for j in ym.ARM_JOINTS)
            full = ym.pose("capture_start", m) if youbot else pin.neutral(m)
            q_guess = full[guidance.v_indices]
        qg = as_vector(q_guess, n, "q_guess", "rad")
        full = np.zeros(m.nq)
        full[guidance.v_indices] = qg
        qs, err = solve_pose(m, s0.p, s0.R, full, guidance.tool_frame, guidance.joint_names)
        if err > 1e-9:
            raise UnreachableError(
                f"q0: the trajectory's pose at t = 0 is not reachable from q_guess (error {err:.3g} "
                f"[m, rad] after least squares); give q0", math.nan, guidance.reach, err)  # fmt: skip
        q0 = qs[guidance.v_indices]
    q0 = as_vector(q0, n, "q0", "rad").copy()
    if dq0 is None:
        dq0 = guidance.update(q0, np.zeros(n), s0, vb, ab).dq_d
    return q0, as_vector(dq0, n, "dq0", "rad/s").copy()


class _Logger:
    def __init__(self, rows: int, n: int, moving: bool):
        z = np.zeros
        self.k = 0
        self.t, self.status, self.sigma = z(rows), z(rows, dtype=np.int64), z(rows)
        self.q, self.dq = z((rows, n)), z((rows, n))
        self.p, self.R, self.p_d, self.R_d = z((rows, 3)), z((rows, 3, 3)), z((rows, 3)), z((rows, 3, 3))
        self.task, self.J = z((rows, 6)), z((rows, 6, n))
        self.base = z((rows, 3)) if moving else None

    def record(self, t, q, dq, g, problem: _Problem) -> None:
        k = self.k
        self.t[k], self.q[k], self.dq[k] = t, q, dq
        self.status[k], self.sigma[k], self.task[k] = int(g.status), g.sigma_min, g.task_error
        p, R, pose = problem.world_pose(t)
        self.p[k], self.R[k] = p, R
        s = problem.world_sample(t)
        self.p_d[k], self.R_d[k] = s.p, s.R
        g_ = problem.g
        Jf = g_.last_jacobian()[:, g_.v_indices]
        if pose is not None:  # B → world axes
            c, sn = math.cos(pose[2]), math.sin(pose[2])
            Rb = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
            Jf = np.vstack((Rb @ Jf[:3], Rb @ Jf[3:]))
            self.base[k] = pose
        self.J[k] = Jf
        self.k += 1

    def finish(self, guidance: JacobianGuidance) -> dict[str, Any]:
        k = self.k
        log = {"t": self.t[:k], "q": self.q[:k], "dq": self.dq[:k], "p": self.p[:k], "R": self.R[:k],
               "p_d": self.p_d[:k], "R_d": self.R_d[:k], "task_error": self.task[:k],
               "status": self.status[:k], "sigma_min": self.sigma[:k],
               "joint_names": guidance.joint_names}  # fmt: skip
        if self.base is not None:
            log["base_pose"] = self.base[:k]
        log["position_error"] = log["p_d"] - log["p"]
        e_R = np.array([pin.log3(Rd @ R.T) for Rd, R in zip(log["R_d"], log["R"], strict=True)]).reshape(k, 3)
        log["orientation_error"] = e_R
        log["realisable_orientation_error"] = _realisable(e_R, self.J[:k])
        return log


def _realisable(e_R: np.ndarray, J: np.ndarray) -> np.ndarray:
    """e_R without its component along the unrealisable rotation axis b of each J (6, n).

    ``b = ν_ω/|ν_ω|`` with ν the left null vector of J (the smallest left singular vector);
    nothing is removed where J has rank 6.
    """
    if J.shape[0] == 0:
        return e_R.copy()
    U, s, _ = np.linalg.svd(J, full_matrices=True)
    nu_w = U[:, 3:, 5]
    norm = np.linalg.norm(nu_w, axis=1)
    deficient = (s[:, 5] < 1e-9 if s.shape[1] >= 6 else np.ones(len(J), bool)) & (norm > 1e-12)
    b = np.where(deficient[:, None], nu_w / np.where(norm > 0, norm, 1.0)[:, None], 0.0)
    return e_R - np.sum(b * e_R, axis=1)[:, None] * b


def _first_times(log: dict[str, Any]) -> dict[str, float | None]:
    out = {}
    for flag in GuidanceStatus:
        if flag == GuidanceStatus.OK:
            continue
        hit = np.nonzero(log["status"] & int(flag))[0]
        out[f"first_{flag.name}_s"] = float(log["t"][hit[0]]) if hit.size else None
    return out


def _metrics(log: dict[str, Any], stop: str | None, wall: float, updates: int, k: int) -> dict[str, Any]:
    ep = np.linalg.norm(log["position_error"], axis=1)
    eR = np.linalg.norm(log["orientation_error"], axis=1)
    eRr = np.linalg.norm(log["realisable_orientation_error"], axis=1)
    return {
        "steps": int(k),
        "completed": stop is None,
        "stop_reason": stop,
        "t_end": float(log["t"][-1]),
        "finite": bool(np.isfinite(log["q"]).all() and np.isfinite(log["dq"]).all()),
        "max_position_error_m": float(ep.max()),
        "max_orientation_error_rad": float(eR.max()),
        "max_realisable_orientation_error_rad": float(eRr.max()),
        **_first_times(log),
        "wall_time_s": wall,
        "us_per_update": 1e6 * wall / max(updates, 1),
    }


# ---------------------------------------------------------------- scenarios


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
        out["stable"] = bool(per_p[-1] <= 10.0 * med)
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
    gains = {"log_every": log_every, "omega": omega, "zeta": zeta}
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
