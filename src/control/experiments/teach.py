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

Acceleration limit: neither the URDF, KUKA's data (``../shared/reference``) nor the thesis gives
one.  :data:`ACCELERATION_LIMIT` = 3 rad/s² is the bound the toolkit's ``frantic`` excitation
(the hardware demo) already uses.  With every joint at 3 rad/s² at once, ``|M(q) q̈|`` stays below
1.5 N·m on joint 2 (of 9.5), 1.04 / 0.80 / 0.31 / 0.003 N·m on joints 1, 3, 4, 5 (of 9.5, 6, 2,
1), the worst over 2000 configurations drawn inside the limits: at most 16 % of any joint's
effort, which leaves the rest for gravity and friction.

``python tools/teach.py record --out DIR`` / ``replay LOG --out DIR`` (:func:`main`); the
``teach`` scenario (:mod:`control.experiments.scenarios`) runs both.  Units: SI (rad, rad/s, rad/s², m, N, s);
positions world frame.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from scipy.interpolate import BSpline, PPoly, make_interp_spline, make_smoothing_spline

import youbot_model as ym
from control.core.baselines import GravityCompensation
from control.sim.hand import HandOnPlant, HandPath, VirtualHand
from control.sim.simulation import SimConfig, SimResult, simulate
from control.core.trajectories import JointSample
from youbot_model.exceptions import LogError, NonFiniteError, OptionError, ShapeError
from control.apps.parser import USER_ERRORS, report_user_error
from youbot_model.validation import as_positive

__all__ = [
    "ACCELERATION_LIMIT",
    "RECORD_TOLERANCE",
    "Limits",
    "TaughtTrajectory",
    "limit_margins",
    "main",
    "record_hand_guided",
    "repeat",
    "replay",
    "replay_errors",
    "run_teach",
    "smooth_within_limits",
    "teaching_hand",
]

#: Joint acceleration limit [rad/s²] of the taught trajectory (module docstring: why 3).
ACCELERATION_LIMIT = 3.0
#: Distance [rad] kept from each joint's position limits.
POSITION_MARGIN = 0.02
#: How far [rad] a recorded sample may lie outside a joint's limits and still be clipped into
#: them (step a): the :class:`~control.core.safety.SafeController`'s default ``position_margin``, the
#: distance beyond which it rejects a measured q as no real pose (encoder noise and an arm resting
#: against its end stop stay well inside it).  A sample further out raises :class:`LogError`.
RECORD_TOLERANCE = 0.1
#: Smoothing cut-off [Hz] (gain 1/2) and the quintic's knot spacing [s].
CUTOFF = 2.0
KNOT_SPACING = 0.05
#: The hand's grip: stiffness [N/m] and damping [N·s/m].
TEACH_HAND_STIFFNESS = 400.0
TEACH_HAND_DAMPING = 15.0
#: Thesis-convention arm angles [deg] of the teaching start (the ``hold`` scenario's pose).
TEACH_START_DEG = (0.0, 30.0, 50.0, -60.0, 0.0)
#: Where the hand takes the tool [m] (world axes, relative to the start tool position) and when
#: [s]: out forward-left and up, across to the right, back and down, home.
TEACH_WAYPOINTS = ((0.0, 0.0, 0.0), (0.06, 0.08, 0.05), (0.10, -0.04, 0.0), (-0.02, -0.08, -0.04),
                   (0.0, 0.0, 0.0))  # fmt: skip
TEACH_TIMES = (0.5, 2.5, 4.5, 6.5, 8.5)
#: The recording's length [s] (the hand is home at 8.5 s; the rest lets the arm settle).
TEACH_DURATION = 10.0
#: Time [s] the replay runs on after the trajectory's end (the arm settles on the last pose).
SETTLE = 0.5
TOOL = "gripper_tip"


# ------------------------------------------------------------------------- the trajectory


def _extremes(pp: PPoly) -> tuple[float, float]:
    """Exact (min, max) of a scalar piecewise polynomial on its domain: its values at the
    breakpoints and at the real roots of its derivative."""
    x = pp.x
    roots = pp.derivative().roots(extrapolate=False) if pp.c.shape[0] > 1 else np.zeros(0)
    roots = roots[np.isfinite(roots) & (roots >= x[0]) & (roots <= x[-1])]
    v = pp(np.concatenate([x, roots]))
    return float(v.min()), float(v.max())


class TaughtTrajectory:
    """A joint trajectory from :func:`smooth_within_limits`: per joint a quintic piecewise
    polynomial ``q_j(u)``, ``u ∈ [0, U]`` [s], played at ``t = k u`` (``k ≥ 1``, the time scale).

    ``sample(t)`` gives ``q(t/k)``, ``q'(t/k)/k``, ``q''(t/k)/k²`` (a :class:`JointSample`,
    [rad, rad/s, rad/s²]); before 0 and after :attr:`duration` the robot rests at the first /
    last pose (the ends are clamped at rest, so the trajectory is C² on the whole line).

    Attributes:
        pieces: the per-joint :class:`scipy.interpolate.PPoly` in the unscaled time u [s].
        scale: k [1].
        duration: ``k U`` [s].
        start_time: the recording's first time [s] (u = 0 there).
        squeeze: per joint, the affine factor b ≤ 1 applied to fit the position limits (1: none).
    """

    def __init__(self, pieces: list[PPoly], scale: float, start_time: float, squeeze: np.ndarray):
        self.pieces, self.scale, self.start_time = pieces, float(scale), float(start_time)
        self.squeeze = squeeze
        self.nv = len(pieces)
        self.span = float(pieces[0].x[-1])
        self.duration = self.scale * self.span
        self._d1 = [p.derivative() for p in pieces]
        self._d2 = [p.derivative(2) for p in pieces]

    def sample_many(self, t: object) -> JointSample:
        """Samples at many times (N,) [s]: arrays (N, nv)."""
        u = np.clip(np.asarray(t, dtype=np.float64) / self.scale, 0.0, self.span)
        k = self.scale
        q = np.stack([p(u) for p in self.pieces], axis=-1)
        dq = np.stack([p(u) for p in self._d1], axis=-1) / k
        ddq = np.stack([p(u) for p in self._d2], axis=-1) / (k * k)
        return JointSample(q, dq, ddq)

    def sample(self, t: float) -> JointSample:
        """The desired joint state at ``t`` [s] (class docstring)."""
        s = self.sample_many(np.array([float(t)]))
        return JointSample(s.q[0], s.dq[0], s.ddq[0])

    def extremes(self) -> dict[str, np.ndarray]:
        """Exact per-joint ``q_min``, ``q_max`` [rad], ``dq_max`` = max|q̇| [rad/s] and
        ``ddq_max`` = max|q̈| [rad/s²] of the *scaled* trajectory (roots of the derivatives)."""
        k = self.scale
        lo, hi, v, a = (np.empty(self.nv) for _ in range(4))
        for j, (p, d1, d2) in enumerate(zip(self.pieces, self._d1, self._d2, strict=True)):
            lo[j], hi[j] = _extremes(p)
            v[j] = max(abs(x) for x in _extremes(d1)) / k
            a[j] = max(abs(x) for x in _extremes(d2)) / (k * k)
        return {"q_min": lo, "q_max": hi, "dq_max": v, "ddq_max": a}


class _LimitFields(NamedTuple):
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


_LIMIT_UNITS = {"lower": "rad", "upper": "rad", "velocity": "rad/s", "acceleration": "rad/s²"}


class Limits(_LimitFields):
    """Joint limits of a taught trajectory, per joint: ``lower``, ``upper`` [rad],
    ``velocity`` [rad/s], ``acceleration`` [rad/s²] (float64 copies of what was given).

    Checked at construction: four vectors of one length n ≥ 1 (ShapeError), finite
    (NonFiniteError), ``lower < upper``, ``velocity > 0``, ``acceleration > 0`` on every joint
    (OptionError naming the joint and the value).  :func:`smooth_within_limits` and
    :func:`limit_margins` check them again (:meth:`checked`: a tuple made otherwise, e.g. by
    ``_replace``) and that n is the number of joints.
    """

    __slots__ = ()

    def __new__(cls, lower: object, upper: object, velocity: object, acceleration: object) -> Limits:
        given = {"lower": lower, "upper": upper, "velocity": velocity, "acceleration": acceleration}
        arrays = {}
        for name, x in given.items():
            unit = _LIMIT_UNITS[name]
            try:
                a = np.array(x, dtype=np.float64)
            except (TypeError, ValueError):
                raise ShapeError(f"limits.{name}: expected a vector [{unit}], got {x!r}") from None
            if a.ndim != 1 or a.size == 0:
                raise ShapeError(f"limits.{name}: expected a non-empty vector [{unit}], got shape {a.shape}")
            if not np.isfinite(a).all():
                raise NonFiniteError(f"limits.{name}: expected finite values [{unit}], got "
                                     f"{np.array2string(a)}")  # fmt: skip
            arrays[name] = a
        shapes = {k: a.shape for k, a in arrays.items()}
        if len(set(shapes.values())) != 1:
            raise ShapeError(f"limits: expected one value per joint in each of lower, upper, velocity, "
                             f"acceleration, got shapes {shapes}")  # fmt: skip
        lo, hi = arrays["lower"], arrays["upper"]
        if np.any(lo >= hi):
            j = int(np.argmax(lo >= hi))
            raise OptionError(f"limits: expected lower < upper on every joint, got joint {j}: lower "
                              f"{float(lo[j]):.6g} >= upper {float(hi[j]):.6g} rad")  # fmt: skip
        for name in ("velocity", "acceleration"):
            a = arrays[name]
            if np.any(a <= 0):
                j = int(np.argmax(a <= 0))
                raise OptionError(f"limits.{name}: expected a bound > 0 [{_LIMIT_UNITS[name]}] on every "
                                  f"joint, got {float(a[j]):.6g} on joint {j}")  # fmt: skip
        return super().__new__(cls, lo, hi, arrays["velocity"], arrays["acceleration"])

    @classmethod
    def checked(cls, limits: object, nv: int) -> Limits:
        """``limits`` (a :class:`Limits` or any 4-tuple of vectors) checked again, as a new
        :class:`Limits`, and for ``nv`` joints (ShapeError otherwise)."""
        if not isinstance(limits, tuple) or len(limits) != 4:
            raise OptionError(f"limits: expected a Limits (lower, upper, velocity, acceleration), "
                              f"got {limits!r}")  # fmt: skip
        out = cls(*limits)
        if out.lower.size != nv:
            raise ShapeError(f"limits: expected {nv} values each (one per joint), got {out.lower.size}")
        return out

    @classmethod
    def of(cls, model: pin.Model, acceleration: float = ACCELERATION_LIMIT,
           velocity: float | None = None) -> Limits:  # fmt: skip
        """The model's position and velocity limits (``velocity`` [rad/s] replaces the latter)
        and ``acceleration`` [rad/s²] for every joint."""
        n = model.nv
        v = model.velocityLimit.copy() if velocity is None else np.full(n, as_positive(velocity, "velocity",
                                                                                      "rad/s"))  # fmt: skip
        a = np.full(n, as_positive(acceleration, "acceleration", "rad/s²"))
        return cls(model.lowerPositionLimit.copy(), model.upperPositionLimit.copy(), v, a)


def limit_margins(traj: TaughtTrajectory, limits: Limits) -> dict[str, Any]:
    """How close ``traj`` comes to ``limits`` (exact extremes): ``position_margin_rad`` (the
    smallest distance to a position limit, per joint), ``velocity_ratio`` = max|q̇| / v_max,
    ``acceleration_ratio`` = max|q̈| / a_max (per joint, ≤ 1 means inside).

    Raises:
        ShapeError, NonFiniteError, OptionError: ``limits`` invalid or not for ``traj.nv`` joints
        (:class:`Limits`)."""
    limits = Limits.checked(limits, traj.nv)
    e = traj.extremes()
    margin = np.minimum(e["q_min"] - limits.lower, limits.upper - e["q_max"])
    return {"position_margin_rad": margin.tolist(),
            "velocity_ratio": (e["dq_max"] / limits.velocity).tolist(),
            "acceleration_ratio": (e["ddq_max"] / limits.acceleration).tolist()}  # fmt: skip


def smooth_within_limits(t: object, q: object, limits: Limits, cutoff: float = CUTOFF,
                         knot_spacing: float = KNOT_SPACING, margin: float = POSITION_MARGIN,
                         tolerance: float = RECORD_TOLERANCE) -> TaughtTrajectory:  # fmt: skip
    """A smooth trajectory through a recorded joint path that respects ``limits`` exactly
    (module docstring, step 2).

    Args:
        t: sample times (n,) [s], increasing.
        q: joint positions (n, nv) [rad].
        limits: :class:`Limits` (nv each).
        cutoff: smoothing cut-off [Hz] (gain 1/2), > 0.
        knot_spacing: the quintic's knot spacing [s], > 0 (at most; the knots are uniform).
        margin: distance kept from the position limits [rad], ≥ 0.
        tolerance: how far [rad] a sample may lie outside the limits and still be clipped, ≥ 0
            (default :data:`RECORD_TOLERANCE`; module docstring, step a).

    Raises:
        ShapeError: bad shapes (of ``t``, ``q`` or ``limits``); NonFiniteError: a NaN or
            infinite sample or limit; OptionError: too short a recording, non-increasing times, a
            bad option or limit (:class:`Limits`), or a margin that leaves no room inside a joint's
            limits; LogError (field ``q``): a sample more than ``tolerance`` outside its joint's
            limits.
    """
    try:
        t = np.asarray(t, dtype=np.float64)
        q = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError):
        raise ShapeError("t, q: expected arrays of numbers of shapes (n,) and (n, nv)") from None
    if t.ndim != 1 or q.ndim != 2 or q.shape[0] != t.size:
        raise ShapeError(f"t, q: expected shapes (n,) and (n, nv), got {t.shape} and {q.shape}")
    nv = q.shape[1]
    limits = Limits.checked(limits, nv)
    lo, hi, vmax, amax = limits
    cutoff = as_positive(cutoff, "cutoff", "Hz")
    h = as_positive(knot_spacing, "knot_spacing", "s")
    margin, tolerance = _distance(margin, "margin"), _distance(tolerance, "tolerance")
    for name, a in (("t", t), ("q", q)):
        if not np.isfinite(a).all():
            row = int(np.flatnonzero(~np.isfinite(a.reshape(a.shape[0], -1)).all(axis=1))[0])
            raise NonFiniteError(f"{name}: expected finite samples, got {a[row]!r} at sample {row} (cut a "
                                 "diverged log at its first non-finite row)")  # fmt: skip
    if t.size < 10 or np.any(np.diff(t) <= 0):
        raise OptionError(f"t: expected at least 10 increasing sample times [s], got {t.size} "
                          f"{'increasing' if np.all(np.diff(t) > 0) else 'not increasing'}")  # fmt: skip
    span = float(t[-1] - t[0])
    if span < 2 * h:
        raise OptionError(f"t: the recording lasts {span:.3g} s; at least 2 knot spacings ({2 * h:g} s) "
                          "are needed")
    lo_m, hi_m = lo + margin, hi - margin
    if np.any(lo_m >= hi_m):
        j = int(np.argmax(lo_m >= hi_m))
        raise OptionError(f"margin: {margin:g} rad leaves no room inside joint {j}'s limits "
                          f"[{lo[j]:.4g}, {hi[j]:.4g}] rad")  # fmt: skip
    out = np.maximum(lo - q, q - hi)  # > 0: outside the limits by this much [rad]
    if np.any(out > tolerance):
        i, j = np.unravel_index(int(np.argmax(out)), out.shape)
        n_bad = int(np.count_nonzero(out > tolerance))
        raise LogError(f"joint {j}: sample {i} (t = {t[i]:.6g} s) is q = {q[i, j]:.6g} rad, "
                       f"{out[i, j]:.3g} rad outside its limits [{lo[j]:.6g}, {hi[j]:.6g}] rad ({n_bad} "
                       f"samples beyond {tolerance:g} rad in all); expected at most {tolerance:g} rad "
                       "outside (end-stop noise, clipped): not a pose the arm can have been in (wrong units, "
                       "joint offsets or order?)", field="q")  # fmt: skip
    u = t - t[0]
    qc = np.clip(q, lo_m, hi_m)  # (a): at most `tolerance` beyond the limits
    dt = float(np.median(np.diff(u)))
    lam = 1.0 / (dt * (2.0 * math.pi * cutoff) ** 4)  # (b): gain 1/2 at the cut-off
    # held for 1/cutoff before and after (the robot at rest there), at the mean of the first /
    # last 1/(4 cutoff) s (not one noisy sample), so that the spline's free ends (zero q'', q''')
    # fall outside the recording instead of bending its first and last moments
    pad = dt * np.arange(1, math.ceil(1.0 / (cutoff * dt)) + 1)
    m = max(1, min(t.size, round(0.25 / (cutoff * dt))))
    first, last = qc[:m].mean(axis=0, keepdims=True), qc[-m:].mean(axis=0, keepdims=True)
    u_all = np.concatenate([-pad[::-1], u, span + pad])
    q_all = np.concatenate([np.repeat(first, pad.size, 0), qc, np.repeat(last, pad.size, 0)])
    smooth = make_smoothing_spline(u_all, q_all, lam=lam, axis=0)
    knots = np.linspace(0.0, span, math.ceil(span / h) + 1)  # (c)
    z = np.zeros(nv)
    quintic = make_interp_spline(knots, smooth(knots), k=5, bc_type=([(1, z), (2, z)], [(1, z), (2, z)]),
                                 axis=0)  # fmt: skip
    pieces = [PPoly.from_spline(BSpline(quintic.t, quintic.c[:, j], 5)) for j in range(nv)]
    squeeze = np.ones(nv)
    for j, p in enumerate(pieces):  # (d)
        mn, mx = _extremes(p)
        if mn >= lo_m[j] and mx <= hi_m[j]:
            continue
        new_lo, new_hi = max(mn, lo_m[j]), min(mx, hi_m[j])
        b = (new_hi - new_lo) / (mx - mn) * (1.0 - 1e-12)
        c = p.c.copy()
        c *= b
        c[-1] += new_lo + 0.5 * (new_hi - new_lo) * 1e-12 - b * mn  # q ← new_lo + b (q − mn)
        pieces[j], squeeze[j] = PPoly(c, p.x), b
    V = np.array([max(abs(x) for x in _extremes(p.derivative())) for p in pieces])  # (e)
    A = np.array([max(abs(x) for x in _extremes(p.derivative(2))) for p in pieces])
    k = max(1.0, float(np.max(V / vmax)), math.sqrt(float(np.max(A / amax)))) * (1.0 + 1e-9)
    return TaughtTrajectory(pieces, k, float(t[0]), squeeze)


def _distance(x: object, name: str) -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise OptionError(f"{name}: expected a distance >= 0 [rad], got {x!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise OptionError(f"{name}: expected a distance >= 0 [rad], got {x!r}")
    return v


# ------------------------------------------------------------------------ guide and record


def teaching_hand(model: pin.Model, q0: np.ndarray, stiffness: float = TEACH_HAND_STIFFNESS,
                  damping: float = TEACH_HAND_DAMPING) -> VirtualHand:  # fmt: skip
    """The teaching hand: grips the tool at the start pose ``q0`` [rad] and visits
    :data:`TEACH_WAYPOINTS` (relative to that tool position [m], world) at :data:`TEACH_TIMES` [s]."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q0)
    p0 = data.oMf[model.getFrameId(TOOL)].translation.copy()
    return VirtualHand(HandPath(TEACH_TIMES, p0 + np.array(TEACH_WAYPOINTS)), stiffness, damping)


def record_hand_guided(robot: pin.RobotWrapper, plant: str = "pinocchio", q0: object = None,
                       duration: float = TEACH_DURATION, period: float = 1e-3, seed: int = 0,
                       hand: VirtualHand | None = None, progress: bool | None = False, jitter: float = 0.0
                       ) -> SimResult:  # fmt: skip
    """The guided phase (module docstring, step 1): gravity compensation with the hand on the tool.

    Args:
        robot: the youBot variant (plant and the compensated gravity: the nominal model).
        plant: ``"pinocchio"`` or ``"mujoco"``.
        q0: start configuration [rad] (default :data:`TEACH_START_DEG`, arm at rest).
        duration: recording length [s]; period: control period [s]; seed: the simulation's seed;
            jitter: the period's jitter half-width [s].
        hand: the :class:`VirtualHand` (default :func:`teaching_hand`).

    Returns:
        the run (:class:`SimResult`); its log also holds ``hand_t``, ``hand_force`` [N],
        ``hand_point`` [m] (world).
    """
    from control.sim.plants import make_plant
    from control.experiments.scenarios import _arm_pose

    model = robot.model
    q0 = _arm_pose(model, list(TEACH_START_DEG)) if q0 is None else np.asarray(q0, dtype=np.float64)
    hand = teaching_hand(model, q0) if hand is None else hand
    guided = HandOnPlant(make_plant(plant, robot), hand, TOOL)
    # no goal: q_d is the start pose and is ignored; 10 rad (more than any joint's range) turns
    # the divergence test on q_d − q off
    config = SimConfig(duration=duration, period=period, jitter=jitter, seed=seed, divergence=10.0,
                       progress=progress)  # fmt: skip
    res = simulate(guided, GravityCompensation(model), _Rest(q0), config, q0=q0)
    log = {**res.log, **guided.log()}
    F = np.linalg.norm(log["hand_force"], axis=1)
    metrics = {**res.metrics, "hand_stiffness_N_per_m": hand.stiffness, "hand_damping_Ns_per_m": hand.damping,
               "hand_peak_force_N": float(F.max()) if F.size else math.nan}  # fmt: skip
    return SimResult(log, metrics)


class _Rest:
    """A constant joint reference (the gravity-compensated arm has no goal)."""

    def __init__(self, q: np.ndarray):
        self.q = np.array(q, dtype=np.float64)

    def sample(self, t: float) -> JointSample:
        z = np.zeros_like(self.q)
        return JointSample(self.q.copy(), z, z.copy())


# --------------------------------------------------------------------------------- repeat


def replay(traj: TaughtTrajectory, robot: pin.RobotWrapper, plant: str = "pinocchio", period: float = 1e-3,
           perturb: float = 0.5, seed: int = 0, controller: str = "adaptive", bandwidth: float = 150.0,
           progress: bool | None = False, **sim_options: Any) -> SimResult:  # fmt: skip
    """Track ``traj`` from its first pose at rest, for its duration + :data:`SETTLE` s.

    Args:
        traj: the :class:`TaughtTrajectory` (joint space [rad]).
        robot: the youBot variant (plant and controller model).
        plant: ``"pinocchio"`` or ``"mujoco"``; period: control period [s]; seed: of the
            perturbation and the simulation.
        perturb: the controller's parameter error p (each parameter × a factor in [1 − p, 1 + p]).
        controller: a name of :data:`control.experiments.scenarios.CONTROLLERS` (default the adaptive one).
        bandwidth: ω [rad/s] of the gain design.
        **sim_options: more :class:`SimConfig` fields (jitter, noise_q, ...).
    """
    from control.sim.plants import make_plant
    from control.experiments.scenarios import make_controller
    from youbot_model.perturb import perturbed_model

    model = robot.model
    if traj.nv != model.nv:
        raise ShapeError(f"trajectory: {traj.nv} joints for a {model.nv}-joint model")
    try:
        perturb = float(perturb)
    except (TypeError, ValueError):
        raise OptionError(f"perturb: expected a fraction in [0, 0.9], got {perturb!r}") from None
    if not 0.0 <= perturb <= 0.9:  # False for NaN
        raise OptionError(f"perturb: expected a fraction in [0, 0.9], got {perturb!r}")
    believed = perturbed_model(model, perturb, seed) if perturb > 0 else model
    ctrl = make_controller(controller, model, believed, period, perturb == 0.0, bandwidth, plant)
    config = SimConfig(duration=traj.duration + SETTLE, period=period, seed=seed, progress=progress,
                       **sim_options)  # fmt: skip
    return simulate(make_plant(plant, robot), ctrl, traj, config, q0=traj.sample(0.0).q)


def _tool_positions(model: pin.Model, Q: np.ndarray) -> np.ndarray:
    data, fid = model.createData(), model.getFrameId(TOOL)
    out = np.empty((len(Q), 3))
    for i, q in enumerate(Q):
        pin.forwardKinematics(model, data, q)
        out[i] = pin.updateFramePlacement(model, data, fid).translation
    return out


def replay_errors(model: pin.Model, t_rec: np.ndarray, q_rec: np.ndarray, traj: TaughtTrajectory,
                  result: SimResult) -> dict[str, float]:  # fmt: skip
    """The replay's numbers (module docstring, step 4).

    ``replay_*_joint_error_rad``: |q_d − q| of the replay (max over joints and time, RMS over
    all); ``replay_*_tool_error_m``: |p_d − p|, p_d the tool at q_d; ``smoothing_*_deviation_m``:
    the trajectory's tool path against the recorded one at the same (unscaled) time;
    ``path_*_error_m``: the replayed tool path against the recorded one (at t = k (t_rec − t_0)),
    both effects together.  Every sample of the replay counts (settling included).
    """
    log = result.log
    e = log["e"]
    ep = np.linalg.norm(log["tool_pos_d"] - log["tool_pos"], axis=1)
    stride = max(1, len(t_rec) // 2000)  # the FK of ≤ 2000 recorded samples
    tr, qr = t_rec[::stride], q_rec[::stride]
    p_rec = _tool_positions(model, qr)
    tau = traj.scale * (tr - traj.start_time)
    p_traj = _tool_positions(model, traj.sample_many(tau).q)
    idx = np.clip(np.searchsorted(log["t"], tau), 0, len(log["t"]) - 1)
    p_rep = log["tool_pos"][idx]
    dev, path = np.linalg.norm(p_traj - p_rec, axis=1), np.linalg.norm(p_rep - p_rec, axis=1)
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))  # noqa: E731
    return {"replay_max_joint_error_rad": float(np.abs(e).max()), "replay_rms_joint_error_rad": rms(e),
            "replay_max_tool_error_m": float(ep.max()), "replay_rms_tool_error_m": rms(ep),
            "smoothing_max_deviation_m": float(dev.max()), "smoothing_rms_deviation_m": rms(dev),
            "path_max_error_m": float(path.max()), "path_rms_error_m": rms(path)}  # fmt: skip


def repeat(t_rec: np.ndarray, q_rec: np.ndarray, robot: pin.RobotWrapper, plant: str = "pinocchio",
           period: float = 1e-3, perturb: float = 0.5, seed: int = 0, limits: Limits | None = None,
           cutoff: float = CUTOFF, knot_spacing: float = KNOT_SPACING, margin: float = POSITION_MARGIN,
           **options: Any) -> tuple[SimResult, TaughtTrajectory]:  # fmt: skip
    """Smooth a recording ``(t_rec [s], q_rec [rad])`` and replay it (steps 2–4): the replay's
    :class:`SimResult` (metrics: the run's, :func:`replay_errors`, :func:`limit_margins`, the time
    scale) and the trajectory."""
    model = robot.model
    limits = Limits.of(model) if limits is None else Limits.checked(limits, model.nv)
    traj = smooth_within_limits(t_rec, q_rec, limits, cutoff, knot_spacing, margin)
    res = replay(traj, robot, plant, period, perturb, seed, **options)
    metrics = {**res.metrics, **replay_errors(model, t_rec, q_rec, traj, res),
               "time_scale": traj.scale, "trajectory_duration_s": traj.duration,
               "recording_duration_s": float(t_rec[-1] - t_rec[0]), "cutoff_Hz": cutoff,
               "knot_spacing_s": knot_spacing, "position_margin_kept_rad": margin,
               "velocity_limit_rad_s": limits.velocity.tolist(),
               "acceleration_limit_rad_s2": limits.acceleration.tolist(),
               "squeeze": traj.squeeze.tolist(), **limit_margins(traj, limits)}  # fmt: skip
    return SimResult(res.log, metrics), traj


def run_teach(plant: str = "pinocchio", controller: str = "adaptive", period: float = 1e-3,
              jitter: float = 0.0, duration: float | None = None, perturb: float = 0.5, seed: int = 0,
              params: str = "kuka", progress: bool | None = False, **sim_options: Any
              ) -> SimResult:  # fmt: skip
    """The ``teach`` scenario: record ``duration`` s (default :data:`TEACH_DURATION`) of hand
    guiding, then smooth and replay under ``controller`` (weights off by ``perturb``; ``jitter``
    [s] and ``sim_options`` for the replay's :class:`SimConfig`).  The result's log is the
    replay's, plus the recording as ``record_t``, ``record_q``, ``hand_force``, ``hand_point``;
    its metrics the replay's plus ``hand_*`` of the recording."""
    robot = ym.load("fixed", params)
    rec = record_hand_guided(robot, plant, duration=duration or TEACH_DURATION, period=period, seed=seed,
                             progress=progress, jitter=jitter)  # fmt: skip
    t_rec, q_rec = rec.log["t"], rec.log["q"]
    res, _ = repeat(t_rec, q_rec, robot, plant, period, perturb, seed, controller=controller, jitter=jitter,
                    progress=progress, **sim_options)  # fmt: skip
    log = {**res.log, "record_t": t_rec, "record_q": q_rec, "hand_force": rec.log["hand_force"],
           "hand_point": rec.log["hand_point"]}  # fmt: skip
    rm = rec.metrics
    metrics = {**res.metrics, "record_stable": rm["stable"],
               **{k: rm[k] for k in ("hand_stiffness_N_per_m", "hand_damping_Ns_per_m", "hand_peak_force_N")}}
    return SimResult(log, metrics)


# ------------------------------------------------------------------------------- the tool


def _parser() -> argparse.ArgumentParser:
    from control.apps.parser import arg_type as _arg_type
    from control.core.controller import PERIOD_RANGE
    from control.experiments.scenarios import PLANTS
    from control.apps.parser import ToolParser, non_negative_int

    lo, hi = PERIOD_RANGE
    period = _arg_type(float, lambda v: math.isfinite(v) and lo <= v <= hi,
                       f"a control period in [{lo:g}, {hi:g}] s")  # fmt: skip
    pos = _arg_type(float, lambda v: math.isfinite(v) and v > 0, "a positive number")
    nonneg = _arg_type(float, lambda v: math.isfinite(v) and v >= 0, "a number >= 0")
    frac = _arg_type(float, lambda v: 0 <= v <= 0.9, "a fraction in [0, 0.9]")
    ap = ToolParser(prog="teach", description="teach and repeat: guide the gravity-compensated arm by hand, "
                 "record, smooth within the joint limits, replay with the adaptive controller")  # fmt: skip
    sub = ap.add_subparsers(dest="command", required=True, parser_class=ToolParser)
    rec = sub.add_parser("record", help="the hand-guided gravity-compensation phase: write DIR/log.npz")
    rec.add_argument("--out", required=True, help="directory for log.npz and result.json")
    rec.add_argument("--duration", type=pos, default=TEACH_DURATION, help="recording length [s]")
    rep = sub.add_parser("replay", help="smooth LOG's (t, q) within the limits and replay it")
    rep.add_argument("log", metavar="LOG", help="a log.npz (or its folder) with t and q")
    rep.add_argument("--out", required=True, help="directory for the replay's log.npz and result.json")
    rep.add_argument("--perturb", type=frac, default=0.5, help="controller parameter error (default 0.5)")
    rep.add_argument("--cutoff", type=pos, default=CUTOFF, help=f"smoothing cut-off [Hz] (default {CUTOFF:g})"
                     )  # fmt: skip
    rep.add_argument("--knot-spacing", type=pos, default=KNOT_SPACING, help="quintic knot spacing [s]")
    rep.add_argument("--margin", type=nonneg, default=POSITION_MARGIN, help="kept from position limits [rad]")
    rep.add_argument("--amax", type=pos, default=ACCELERATION_LIMIT, help="acceleration limit [rad/s^2]")
    rep.add_argument("--vmax", type=pos, help="velocity limit [rad/s] (default the model's)")
    for p in (rec, rep):
        p.add_argument("--plant", choices=PLANTS, default="pinocchio")
        p.add_argument("--period", type=period, default=1e-3,
                       help=f"control period [s], in [{lo:g}, {hi:g}] (default 1e-3)")  # fmt: skip
        p.add_argument("--seed", type=non_negative_int, default=0, help="simulation seed, an integer >= 0")
    return ap


def _write(result: SimResult, out: Path, robot: pin.RobotWrapper, extra: dict[str, Any]) -> None:
    from control.experiments.scenarios import save

    save(SimResult(result.log, {**extra, **result.metrics}), out, robot)


def _summary(metrics: dict[str, Any], keys: tuple[str, ...]) -> None:
    for k in keys:
        if k in metrics:
            v = metrics[k]
            print(f"  {k:<28} {v:.4g}" if isinstance(v, float) else f"  {k:<28} {v}")


def _cmd(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if args.command == "record":
        robot = ym.load("fixed")
        res = record_hand_guided(robot, args.plant, duration=args.duration, period=args.period,
                                 seed=args.seed, progress=None)  # fmt: skip
        _write(res, out, robot, {"scenario": "teach-record", "plant": args.plant, "controller": "gravity"})
        print(f"recorded {res.log['t'].size} samples of hand guiding ({args.plant} plant) into {out}/log.npz")
        _summary(res.metrics, ("stable", "hand_peak_force_N", "duration_s"))
        return 0 if res.metrics["stable"] else 1
    from control.sim.logs import load_log

    log = load_log(args.log)
    n = log.finite_samples("q")
    if n < 10:
        raise LogError(f"only {n} finite samples of t and q; at least 10 needed", log.path, "q")
    robot = ym.load(log.base, log.params)
    q = log.configurations(robot.model, log["q"][:n])
    limits = Limits.of(robot.model, args.amax, args.vmax)
    try:
        res, _ = repeat(log.t[:n], q, robot, args.plant, args.period, args.perturb, args.seed, limits,
                        args.cutoff, args.knot_spacing, args.margin, progress=None)  # fmt: skip
    except LogError as exc:  # a recorded sample out of range: name the file
        if exc.path is not None:
            raise
        raise LogError(exc.problem, log.path, exc.field) from None
    _write(res, out, robot, {"scenario": "teach-replay", "plant": args.plant, "controller": "adaptive",
                             "perturb": args.perturb, "source_log": str(args.log),
                             "base": log.base})  # fmt: skip
    print(f"replayed {args.log} ({n} samples, time scale {res.metrics['time_scale']:.4g}) into {out}/")
    _summary(res.metrics, ("stable", "replay_max_joint_error_rad", "replay_rms_joint_error_rad",
                           "replay_max_tool_error_m", "replay_rms_tool_error_m", "smoothing_max_deviation_m",
                           "path_max_error_m", "trajectory_duration_s"))  # fmt: skip
    return 0 if res.metrics["stable"] else 1


def main(argv: list[str] | None = None) -> int:
    """``tools/teach.py record --out DIR`` / ``replay LOG --out DIR``; exit status 0 (stable
    run), 1 (unstable), 2 (user error: one line on stderr)."""
    args = _parser().parse_args(argv)
    try:
        return _cmd(args)
    except USER_ERRORS as exc:
        return report_user_error("teach", exc)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
