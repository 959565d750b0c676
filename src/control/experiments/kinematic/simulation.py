"""The kinematic closed loop: ideal double integrators driven by thesis eq. (23), integrated by RK4.

The joints follow ``q̈ = q̈_d + D (q̇_d − q̇) + P e_θ`` with ``e_θ``, ``q̇_d``, ``q̈_d`` from
:class:`control.core.guidance.JacobianGuidance`; :func:`simulate_kinematic` integrates that as
one continuous ODE in ``(q, q̇)`` with a fixed-step classical Runge–Kutta at the control period,
the guidance and the trajectory evaluated at the four stages, from a start on the trajectory
(see :mod:`control.experiments.kinematic`).  Units: SI (m, rad, s), world frame.
"""

from __future__ import annotations

import math
import time
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.guidance import GuidanceStatus, JacobianGuidance, UnreachableError, express_in_base
from control.core.ik import solve_pose
from control.core.trajectories import CartesianSample
from control.experiments.kinematic.recording import KinematicLog, run_metrics
from youbot_model.exceptions import OptionError
from youbot_model.models import as_model
from youbot_model.validation import as_positive, as_vector

__all__ = ["DIVERGENCE", "KinematicResult", "simulate_kinematic"]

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
    """Integrate the guided double integrators (:mod:`control.experiments.kinematic`) along ``trajectory``.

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
    m: pin.Model = as_model(model)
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
    logger = KinematicLog(steps // log_every + 1, n, problem.moving)
    wall0 = time.perf_counter()
    stop, k, updates = _run(f, q, dq, dt, steps, log_every, logger, problem, stop_on_unreachable)
    wall = time.perf_counter() - wall0
    log = logger.finish(guidance)
    return KinematicResult(log, run_metrics(log, stop, wall, updates, k))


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
    """Start state on the trajectory (:mod:`control.experiments.kinematic`)."""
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
