"""Teach and repeat: guide the gravity-compensated arm by hand, record, smooth, replay.

The thesis (ch. 5, "Physical Experimentation" and "Discussion") ran its youBot in a torque mode
"to apply gravity compensation only" and pointed at what that is for: "an operator [could]
program a device by physically guiding a manipulator through a series of motions which it would
record and repeat".  This module does that in simulation, in four steps:

1. **Guide** (:func:`record_hand_guided`): the arm under :class:`~control.core.baselines.GravityCompensation`
   (the thesis' gravity-only mode, with the nominal model's gravity: the hardware compensated
   with its three trigonometric terms) is moved by a person's hand, a
   :class:`~control.sim.hand.VirtualHand` (spring-damper grip, ``TEACH_HAND_STIFFNESS`` [N/m] and
   ``TEACH_HAND_DAMPING`` [N·s/m], at the tool) whose point visits the waypoints
   ``TEACH_WAYPOINTS`` [m, world, relative to the start tool position].  The hand overcomes the
   joints' friction (the plant's 0.5 N·m Coulomb and 1 N·m·s/rad viscous terms), so the arm lags
   it; what is recorded is what the arm did: ``(t, q)`` at every control period.
2. **Smooth** (:func:`smooth_within_limits`): the recording becomes a trajectory that respects the
   joint position, velocity and acceleration limits *exactly*:

   a. samples clipped into ``[lower + margin, upper − margin]``.  Only samples at most
      :data:`RECORD_TOLERANCE` (0.1 rad) outside the joint limits are clipped: encoder noise or a
      joint resting against its end stop.  A sample further out is not a pose the arm can have
      been in (wrong units, joint offsets or joint order), and replaying its clipped version
      would replay a different motion: it raises :class:`~youbot_model.exceptions.LogError`
      naming the joint, the sample and its value;
   b. a smoothing spline (``scipy.interpolate.make_smoothing_spline``, cubic, penalty
      ``λ ∫ q''²``) with ``λ = 1 / (Δt ω_c⁴)``: for samples Δt apart its frequency response is
      ``1 / (1 + (ω/ω_c)⁴)``, a low-pass whose gain is 1/2 at ``ω_c = 2π · cutoff``
      (default 2 Hz: a hand's deliberate motion is slower; friction stick-slip is faster); its
      bias on a slow path is about ``q'''' / ω_c⁴``.  The recording is extended by ``1 / cutoff``
      of its first and last pose held (the arm at rest before and after; each the mean of the
      first / last ``1 / (4 cutoff)`` s), so that the spline's free ends do not bend the
      recording's own first and last moments;
   c. a quintic interpolating spline through the smoothed path at knots ``knot_spacing`` apart
      (default 50 ms), clamped at rest (q̇ = q̈ = 0) at both ends: the robot leaves the first
      recorded pose from rest and stops at the last;
   d. the *exact* extremes of q, q̇, q̈ per joint from the piecewise polynomial (the real roots of
      its derivatives on every piece, plus the breakpoints); a joint that pokes out of its
      margined range is mapped affinely into it (``q ← lo' + b (q − q_min)``, b ≤ 1, taking
      ``[q_min, q_max]`` to ``[max(q_min, lo'), min(q_max, hi')]``: no point moves by more than
      the overshoot, and q̇, q̈ scale by b);
   e. a uniform time scaling ``t = k u``, ``k = max(1, max|q̇|/v_max, √(max|q̈|/a_max))`` (times
      1 + 1e-9 for rounding): q̇ shrinks by k, q̈ by k², so both bounds hold everywhere.

3. **Repeat** (:func:`replay`): the adaptive controller (``make_controller("adaptive", ...)``)
   tracks the trajectory from its first pose (the first recorded pose, at rest).
4. **Report** (:func:`replay_errors`): joint tracking error (max, RMS [rad]), tool position error
   against the trajectory and against the recorded tool path (max, RMS [m]), the time scale and
   the remaining limit margins.

Acceleration limit: neither the URDF, KUKA's published data nor the thesis gives
one.  :data:`ACCELERATION_LIMIT` = 3 rad/s² is the bound the toolkit's ``frantic`` excitation
(the hardware demo) already uses.  With every joint at 3 rad/s² at once, ``|M(q) q̈|`` stays below
1.5 N·m on joint 2 (of 9.5), 1.04 / 0.80 / 0.31 / 0.003 N·m on joints 1, 3, 4, 5 (of 9.5, 6, 2,
1), the worst over 2000 configurations drawn inside the limits: at most 16 % of any joint's
effort, which leaves the rest for gravity and friction.

``youbot teach record --out DIR`` / ``youbot teach replay LOG --out DIR`` (:mod:`control.apps.teach`)
run the steps from the command line; the ``teach`` scenario (:mod:`control.experiments.scenarios`)
runs them all.  Units: SI (rad, rad/s, rad/s², m, N, s); positions world frame.

Limits that stay limits: a velocity or acceleration bound given to :meth:`Limits.of` or
:func:`repeat` may only tighten the model's (its URDF velocity limits, :data:`ACCELERATION_LIMIT`);
the report's ``velocity_ratio`` and ``acceleration_ratio`` are against the model's limits.  A
recording, a quintic or a replay whose estimated memory exceeds :data:`MEMORY_BUDGET` (2 GB) is
refused before it starts (:mod:`~control.experiments.teach.budget`).

The package: :mod:`~control.experiments.teach.guiding` (step 1),
:mod:`~control.experiments.teach.smoothing` (step 2 and the limit margins),
:mod:`~control.experiments.teach.replaying` (steps 3 and 4, and the scenario),
:mod:`~control.experiments.teach.budget` (the memory estimates).
"""

from control.experiments.teach.budget import BYTES_PER_KNOT, BYTES_PER_SAMPLE, MEMORY_BUDGET, check_memory
from control.experiments.teach.guiding import (
    TEACH_DURATION,
    TEACH_HAND_DAMPING,
    TEACH_HAND_STIFFNESS,
    TEACH_START_DEG,
    TEACH_TIMES,
    TEACH_WAYPOINTS,
    record_hand_guided,
    teaching_hand,
)
from control.experiments.teach.replaying import SETTLE, repeat, replay, replay_errors, run_teach
from control.experiments.teach.smoothing import (
    ACCELERATION_LIMIT,
    CUTOFF,
    KNOT_SPACING,
    POSITION_MARGIN,
    RECORD_TOLERANCE,
    Limits,
    TaughtTrajectory,
    limit_margins,
    smooth_within_limits,
)

__all__ = [
    "ACCELERATION_LIMIT",
    "BYTES_PER_KNOT",
    "BYTES_PER_SAMPLE",
    "CUTOFF",
    "KNOT_SPACING",
    "MEMORY_BUDGET",
    "POSITION_MARGIN",
    "RECORD_TOLERANCE",
    "SETTLE",
    "TEACH_DURATION",
    "TEACH_HAND_DAMPING",
    "TEACH_HAND_STIFFNESS",
    "TEACH_START_DEG",
    "TEACH_TIMES",
    "TEACH_WAYPOINTS",
    "Limits",
    "TaughtTrajectory",
    "check_memory",
    "limit_margins",
    "record_hand_guided",
    "repeat",
    "replay",
    "replay_errors",
    "run_teach",
    "smooth_within_limits",
    "teaching_hand",
]
