"""Steps 2 and 4 of teach and repeat: a recording smoothed into a trajectory within the joint limits.

:func:`smooth_within_limits` turns a recorded joint path ``(t, q)`` into a
:class:`TaughtTrajectory` that respects :class:`Limits` (position, velocity, acceleration)
exactly: clip (a), smoothing spline (b), quintic through it (c), affine squeeze into the position
limits (d), uniform time scaling (e) — see :mod:`control.experiments.teach`.
:func:`limit_margins` reports how close a trajectory comes to its limits.  Units: rad, rad/s,
rad/s², s.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from scipy.interpolate import BSpline, PPoly, make_interp_spline, make_smoothing_spline

from control.core.trajectories import JointSample
from control.experiments.teach.budget import BYTES_PER_KNOT, MEMORY_BUDGET, check_memory
from youbot_model.exceptions import LogError, NonFiniteError, OptionError, ShapeError
from youbot_model.validation import as_positive

__all__ = [
    "ACCELERATION_LIMIT",
    "CUTOFF",
    "KNOT_SPACING",
    "POSITION_MARGIN",
    "RECORD_TOLERANCE",
    "Limits",
    "TaughtTrajectory",
    "limit_margins",
    "smooth_within_limits",
]

#: Joint acceleration limit [rad/s²] of the taught trajectory (:mod:`control.experiments.teach`: why 3).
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
        """The model's limits, maybe tightened: its position limits, its velocity limits (the
        URDF's) or ``velocity`` [rad/s] on every joint, and ``acceleration`` [rad/s²] (default
        :data:`ACCELERATION_LIMIT`, the toolkit's bound: the model gives none) on every joint.

        A given limit may only tighten the model's, never loosen it.

        Raises:
            OptionError: ``velocity`` or ``acceleration`` not a positive finite number, or
                ``velocity`` above the model's velocity limit of some joint, or
                ``acceleration`` above :data:`ACCELERATION_LIMIT` (the message gives the model's
                limit).
        """
        n = model.nv
        v_model = model.velocityLimit.copy()
        v = v_model if velocity is None else np.full(n, as_positive(velocity, "velocity", "rad/s"))
        if np.any(v > v_model):
            j = int(np.argmax(v > v_model))
            raise OptionError(f"velocity limit {float(v[j]):g} rad/s is above the model's "
                              f"{float(v_model[j]):.8g} rad/s (joint {_joint_name(model, j)}, from its "
                              "URDF): a given limit may only tighten the model's")  # fmt: skip
        a = np.full(n, as_positive(acceleration, "acceleration", "rad/s²"))
        if np.any(a > ACCELERATION_LIMIT):
            raise OptionError(f"acceleration limit {float(a[0]):g} rad/s² is above the toolkit's "
                              f"{ACCELERATION_LIMIT:g} rad/s² (ACCELERATION_LIMIT: the model gives none): a "
                              "given limit may only tighten it")  # fmt: skip
        return cls(model.lowerPositionLimit.copy(), model.upperPositionLimit.copy(), v, a)

    def within(self, other: Limits) -> bool:
        """Whether these limits are at least as tight as ``other`` on every joint (positions
        inside, velocity and acceleration bounds not above)."""
        return bool(np.all(self.lower >= other.lower) and np.all(self.upper <= other.upper)
                    and np.all(self.velocity <= other.velocity)
                    and np.all(self.acceleration <= other.acceleration))  # fmt: skip


def _joint_name(model: pin.Model, j: int) -> str:
    """The name of the joint of velocity index ``j`` (its index when there is none)."""
    for jid in range(1, model.njoints):
        if model.joints[jid].idx_v <= j < model.joints[jid].idx_v + model.joints[jid].nv:
            return repr(model.names[jid])
    return str(j)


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
                         tolerance: float = RECORD_TOLERANCE, memory_budget: float = MEMORY_BUDGET
                         ) -> TaughtTrajectory:  # fmt: skip
    """A smooth trajectory through a recorded joint path that respects ``limits`` exactly
    (:mod:`control.experiments.teach`, step 2).

    Args:
        t: sample times (n,) [s], increasing.
        q: joint positions (n, nv) [rad].
        limits: :class:`Limits` (nv each).
        cutoff: smoothing cut-off [Hz] (gain 1/2), > 0.
        knot_spacing: the quintic's knot spacing [s], > 0 (at most; the knots are uniform).
        margin: distance kept from the position limits [rad], ≥ 0.
        tolerance: how far [rad] a sample may lie outside the limits and still be clipped, ≥ 0
            (default :data:`RECORD_TOLERANCE`; :mod:`control.experiments.teach`, step a).
        memory_budget: the bound [bytes] on the quintic's estimated memory
            (:mod:`~control.experiments.teach.budget`; ``math.inf``: none), checked before any
            work.

    Raises:
        ShapeError: bad shapes (of ``t``, ``q`` or ``limits``); NonFiniteError: a NaN or
            infinite sample or limit; OptionError: too short a recording, non-increasing times, a
            bad option or limit (:class:`Limits`), a margin that leaves no room inside a joint's
            limits, or knots so close that the quintic would exceed ``memory_budget``; LogError
            (field ``q``): a sample more than ``tolerance`` outside its joint's limits.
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
    check_memory(span / h + 1, BYTES_PER_KNOT, f"knot spacing {h:g} s over the recording's {span:.6g} s "
                 "(knots)", memory_budget)  # fmt: skip
    n_knots = math.ceil(span / h) + 1
    lo_m, hi_m = lo + margin, hi - margin
    if np.any(lo_m >= hi_m):
        j = int(np.argmax(lo_m >= hi_m))
        raise OptionError(f"margin: {margin:g} rad leaves no room inside joint {j}'s limits "
                          f"[{lo[j]:.4g}, {hi[j]:.4g}] rad")  # fmt: skip
    out = np.maximum(lo - q, q - hi)  # > 0: outside the limits by this much [rad]
    if np.any(out > tolerance):
        i, j = map(int, np.unravel_index(int(np.argmax(out)), out.shape))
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
    knots = np.linspace(0.0, span, n_knots)  # (c)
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
