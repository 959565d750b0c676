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

The package: :mod:`~control.experiments.kinematic.simulation` (the loop and its integrator),
:mod:`~control.experiments.kinematic.recording` (the log and the metrics),
:mod:`~control.experiments.kinematic.runs` (the three experiments).
"""

from control.core.ik import solve_pose
from control.experiments.kinematic.runs import (
    CIRCLE_CENTER,
    SwayingPose,
    freedoms_pose_tracking,
    kinematic_circle,
    object_capture_line,
)
from control.experiments.kinematic.simulation import DIVERGENCE, KinematicResult, simulate_kinematic

__all__ = [
    "CIRCLE_CENTER",
    "DIVERGENCE",
    "KinematicResult",
    "SwayingPose",
    "freedoms_pose_tracking",
    "kinematic_circle",
    "object_capture_line",
    "simulate_kinematic",
    "solve_pose",
]
