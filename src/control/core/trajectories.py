"""Desired trajectories for the youBot: the thesis' circles, lines, excitation, object capture, filter.

Every Cartesian trajectory returns a :class:`CartesianSample` — the desired state the thesis'
Jacobian guidance starts from (thesis eq. (19): desired pose, its velocity and acceleration) —
and every joint trajectory a :class:`JointSample` (``q_d, q̇_d, q̈_d`` of thesis eqs. (21)–(23)).

* :class:`Circle` — the thesis ch. 4 circles (20 mm, 90 mm, then 100 mm "flat circle directly
  adjacent the device base"), orientation held constant ("three static dimensions of
  orientation"), with an optional smooth spin-up from rest.
* :class:`Line` — the ch. 4 line trace (≈ 300 mm along x), minimum-jerk profile.
* :class:`Excitation` — the "seemingly frantic motion" of the ch. 4 hardware demo that engages
  and refines the adaptive weights: a Swevers-style finite Fourier series per joint (Swevers,
  Ganseman, Tükel, De Schutter and Van Brussel 1997, "Optimal robot excitation and
  identification") whose position, velocity and
  acceleration stay inside given limits for *all* times, by analytic bounds.
* :class:`ObjectCapture` — the ch. 4 object-capture mission: the base drives at a constant planar
  velocity while the effector, pointing down, matches a passing object.
* :class:`OperatorFilter` — the ch. 1 ("Kinematic Guidance", last paragraphs) operator-input
  filter: "the absence of input declares the current position as the desired state, otherwise
  the input heading is linearly filtered to determine desired position, velocity and
  acceleration states".

Conventions: SI units (m, rad, s); positions, velocities and angular velocities in the world
frame unless stated otherwise.  Angular velocities are *spatial* (world-frame) ones,
``Ṙ = ŵ R``; ``dw`` is the time derivative of that world-frame ``w``.  The samples are exact
(analytic derivatives, no finite differences).

Errors: arguments are checked at the constructors and at ``sample``/``update``.  A wrong shape
raises :class:`~youbot_model.exceptions.ShapeError`, NaN/inf in an array or in a time raises
:class:`~youbot_model.exceptions.NonFiniteError`, and an out-of-range option (a non-positive
period, radius or duration, a joint start outside its limits, a NaN period, ...) raises
:class:`~youbot_model.exceptions.OptionError` (as :func:`~youbot_model.validation.as_positive`
does); unknown profile or frame names raise :class:`~youbot_model.exceptions.UnknownNameError`.
Times may be any finite number, negative included (see each class for what happens before its
start).

This module imports numpy only (no Pinocchio).
"""

from __future__ import annotations

import math
import numbers
from typing import NamedTuple

import numpy as np

from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError, UnknownNameError
from youbot_model.screws import exp_so3, log_so3
from youbot_model.validation import as_matrix, as_positive, as_vector

__all__ = [
    "PROFILES",
    "R_DOWN",
    "CartesianSample",
    "Circle",
    "Excitation",
    "JointSample",
    "Line",
    "ObjectCapture",
    "OperatorFilter",
    "smooth_step",
]

#: Names of the smooth-step profiles (see :func:`smooth_step`).
PROFILES = ("quintic", "septic")

#: The effector pointing down, ``Ry(π)``: its z axis along −z of the world (thesis ch. 4 capture).
R_DOWN = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])

_ROTATION_TOL = 1e-6  # [1] max |RᵀR − I| accepted for a rotation matrix


# ---------------------------------------------------------------- samples


class CartesianSample(NamedTuple):
    """A desired effector state: pose, twist and its rate (thesis eq. (19): ``x_d, ẋ_d, ẍ_d``).

    Attributes:
        p: position (3,) [m], world frame.
        R: orientation (3, 3), effector axes in world coordinates.
        v: linear velocity ``ṗ`` (3,) [m/s], world frame.
        w: angular velocity (3,) [rad/s], world frame, ``Ṙ = ŵ R``.
        a: linear acceleration ``p̈`` (3,) [m/s²], world frame.
        dw: angular acceleration ``ẇ`` (3,) [rad/s²], world frame.

    (:meth:`ObjectCapture.sample_in_base` returns the same fields expressed in the moving base
    frame instead of the world.)
    """

    p: np.ndarray
    R: np.ndarray
    v: np.ndarray
    w: np.ndarray
    a: np.ndarray
    dw: np.ndarray

    def pose_vector(self) -> np.ndarray:
        """``x = [p; ωθ]`` (6,) [m, rad] of thesis eq. (19), ``ωθ = log R`` (θ in [0, π])."""
        return np.concatenate([self.p, log_so3(self.R)])

    def twist(self) -> np.ndarray:
        """``[v; w]`` (6,) [m/s, rad/s], world frame (the ``ξ = [v; ω]`` order of the screws).

        This is the velocity the geometric Jacobian maps to (thesis eq. (21) uses it as
        ``ẋ_d``); it is *not* the time derivative of :meth:`pose_vector`'s ``ωθ``.
        """
        return np.concatenate([self.v, self.w])

    def twist_rate(self) -> np.ndarray:
        """``[a; dw]`` (6,) [m/s², rad/s²], world frame: the time derivative of :meth:`twist`."""
        return np.concatenate([self.a, self.dw])


class JointSample(NamedTuple):
    """A desired joint state (``q_d, q̇_d, q̈_d`` of thesis eqs. (21)–(23)).

    Attributes:
        q: joint positions (n,) [rad] (m for prismatic joints).
        dq: joint velocities (n,) [rad/s] (m/s).
        ddq: joint accelerations (n,) [rad/s²] (m/s²).

    :meth:`Excitation.sample_many` fills the same fields with (N, n) arrays.
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


# ---------------------------------------------------------------- argument checks


def _as_time(t: object, name: str = "t") -> float:
    """A finite time [s] (any sign); ShapeError for non-scalars, NonFiniteError for NaN/inf."""
    if type(t) is float:  # fast path (called at every control period)
        if math.isfinite(t):
            return t
        raise NonFiniteError(f"{name}: expected a finite time [s], got {t!r}")
    try:
        a = np.asarray(t, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected a time [s] (one number), got {t!r}") from exc
    if a.shape != ():
        raise ShapeError(f"{name}: expected a time [s] (one number), got shape {a.shape}")
    v = float(a)
    if not math.isfinite(v):
        raise NonFiniteError(f"{name}: expected a finite time [s], got {v!r}")
    return v


def _as_real(x: object, name: str, unit: str) -> float:
    """A finite real option (any sign), else OptionError."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise OptionError(f"{name}: expected a finite number [{unit}], got {x!r}") from exc
    if not math.isfinite(v):
        raise OptionError(f"{name}: expected a finite number [{unit}], got {x!r}")
    return v


def _as_nonnegative(x: object, name: str, unit: str) -> float:
    """A finite option ≥ 0, else OptionError."""
    v = _as_real(x, name, unit)
    if v < 0.0:
        raise OptionError(f"{name}: expected a number >= 0 [{unit}], got {x!r}")
    return v


def _as_rotation(R: object, name: str) -> np.ndarray:
    """A 3x3 rotation matrix (``None`` = identity), re-orthonormalised; OptionError if not one."""
    if R is None:
        return np.eye(3)
    M = as_matrix(R, (3, 3), name, "1")
    err = float(np.max(np.abs(M.T @ M - np.eye(3))))
    if err > _ROTATION_TOL or np.linalg.det(M) <= 0.0:
        raise OptionError(
            f"{name}: expected a rotation matrix (RᵀR = I within {_ROTATION_TOL:g}, det R = +1), "
            f"got max|RᵀR − I| = {err:.3g}, det R = {np.linalg.det(M):.6g}"
        )
    if err <= 1e-14:  # orthonormal to rounding: keep it as given
        return M.copy()
    U, _, Vt = np.linalg.svd(M)
    return U @ Vt


def _as_profile(profile: object) -> str:
    if profile not in PROFILES:
        raise UnknownNameError("profile", profile, PROFILES)
    return str(profile)


def _as_limits(x: object, n: int, name: str, unit: str) -> np.ndarray:
    """A positive bound per joint; a scalar is broadcast to all ``n`` joints."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected {n} numbers [{unit}], got {x!r}") from exc
    if a.ndim == 0:
        a = np.full(n, float(a))
    a = as_vector(a, n, name, unit)
    if np.any(a <= 0.0):
        raise OptionError(f"{name}: expected positive values [{unit}], got {np.array2string(a)}")
    return a


# ---------------------------------------------------------------- smooth steps


def smooth_step(x: float | np.ndarray, profile: str = "quintic") -> tuple:
    """A polynomial step from 0 at ``x ≤ 0`` to 1 at ``x ≥ 1``, with its integral and derivatives.

    ``"quintic"``: ``s = 10x³ − 15x⁴ + 6x⁵`` — the minimum-jerk profile (Flash and Hogan 1985),
    ``s', s''`` zero at both ends (the step is C² on the real line).  ``"septic"``:
    ``s = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷``, ``s', s'', s'''`` zero at both ends (C³).  Both satisfy
    ``s(x) + s(1 − x) = 1``, hence ``∫₀¹ s = 1/2``.

    Args:
        x: normalised time [1], scalar or array (clipped to [0, 1]).
        profile: ``"quintic"`` or ``"septic"``.

    Returns:
        ``(S, s, ds, dds)``: ``S(x) = ∫₀ˣ s`` (for ``x > 1`` the caller adds ``x − 1``), the step,
        and its first and second derivatives with respect to ``x``.
    """
    profile = _as_profile(profile)
    x = np.clip(x, 0.0, 1.0) if isinstance(x, np.ndarray) else min(max(float(x), 0.0), 1.0)
    y = 1.0 - x
    if profile == "quintic":
        S = x**4 * (2.5 + x * (-3.0 + x))
        s = x**3 * (10.0 + x * (-15.0 + 6.0 * x))
        ds = 30.0 * (x * y) ** 2
        dds = 60.0 * x * y * (y - x)
    else:
        S = x**5 * (7.0 + x * (-14.0 + x * (10.0 - 2.5 * x)))
        s = x**4 * (35.0 + x * (-84.0 + x * (70.0 - 20.0 * x)))
        ds = 140.0 * (x * y) ** 3
        dds = 420.0 * (x * y) ** 2 * (y - x)
    return S, s, ds, dds


#: Where |s''| peaks on [0, 1/2] and on [1/2, 1] (s' peaks at 1/2; s'' vanishes at 0, 1/2, 1).
_DDS_MODES = {
    "quintic": ((3.0 - math.sqrt(3.0)) / 6.0, (3.0 + math.sqrt(3.0)) / 6.0),
    "septic": (0.5 - 1.0 / math.sqrt(20.0), 0.5 + 1.0 / math.sqrt(20.0)),
}

#: Cells of [0, 1] (even, so that 1/2 is a node) on which the fade-in bounds are taken.
_FADE_CELLS = 2048


def _cell_maxima(profile: str, cells: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Upper ends ``x`` of ``cells`` equal cells of [0, 1] and the maxima of s, |s'|, |s''| on each.

    Exact: s is non-decreasing (max at the upper end), s' is unimodal with its peak at 1/2 and
    |s''| is unimodal on each half, so each maximum is the value at the point of the cell
    nearest the peak.
    """
    x = np.linspace(0.0, 1.0, cells + 1)
    lo, hi = x[:-1], x[1:]
    _, s, _, _ = smooth_step(hi, profile)
    _, _, ds, _ = smooth_step(np.clip(0.5, lo, hi), profile)
    m_lo, m_hi = _DDS_MODES[profile]
    mode = np.where(hi <= 0.5, m_lo, m_hi)
    _, _, _, dds = smooth_step(np.clip(mode, lo, hi), profile)
    return hi, s, ds, np.abs(dds)


# ---------------------------------------------------------------- circle


class Circle:
    """A circle traced at constant angular rate, orientation held (thesis ch. 4 circles).

    ``p(t) = c + r (cos θ(t) u + sin θ(t) n × u)`` in the plane through ``c`` perpendicular to
    ``n``, run counter-clockwise about ``n`` (right-hand rule; flip ``normal`` to reverse it),
    with ``u`` the start direction.  The orientation ``R`` is constant, so ``w = dw = 0``.

    Without ramp the phase is ``θ = phase + 2π t / period`` for every t (a periodic trajectory,
    negative times included).  With ``ramp > 0`` the angular rate rises smoothly from 0 over
    ``[0, ramp]``, ``θ̇ = (2π/period) s(t/ramp)`` with the smooth step ``s`` of ``profile``
    (quintic: rate C², position C³), so the circle starts from rest at the start point; for
    ``t ≤ 0`` the trajectory holds the start point, and for ``t ≥ ramp``
    ``θ = phase + 2π (t − ramp/2) / period`` (the ramp costs half its duration).

    Args:
        center: centre ``c`` (3,) [m], world frame.
        radius: radius ``r`` > 0 [m].
        period: time of one revolution at full rate, > 0 [s].
        normal: plane normal ``n`` (3,) [1], world frame (normalised here).
        R: constant orientation (3, 3) (default identity).
        phase: start angle [rad], measured from ``start_direction`` about ``n``.
        ramp: spin-up duration >= 0 [s] (0: no spin-up).
        start_direction: direction (3,) [1], world frame, from the centre towards the point of
            phase 0, projected onto the plane; default: the world axis least aligned with ``n``
            (x for the default normal z).
        profile: smooth step of the ramp, ``"quintic"`` or ``"septic"``.

    Raises:
        ShapeError, NonFiniteError: malformed vectors or matrix.
        OptionError: non-positive radius or period, negative ramp, zero normal, a start
            direction parallel to the normal, or ``R`` not a rotation.
    """

    def __init__(
        self,
        center: object,
        radius: float,
        period: float,
        normal: object = (0.0, 0.0, 1.0),
        R: object = None,
        phase: float = 0.0,
        ramp: float = 0.0,
        start_direction: object = None,
        *,
        profile: str = "quintic",
    ):
        self.center = as_vector(center, 3, "center", "m")
        self.radius = as_positive(radius, "radius", "m")
        self.period = as_positive(period, "period", "s")
        n = as_vector(normal, 3, "normal", "1")
        nn = float(np.linalg.norm(n))
        if nn < 1e-12:
            raise OptionError(f"normal: expected a non-zero vector, got {np.array2string(n)}")
        n = n / nn
        if start_direction is None:
            d = np.zeros(3)
            d[int(np.argmin(np.abs(n)))] = 1.0
        else:
            d = as_vector(start_direction, 3, "start_direction", "1")
        u = d - (d @ n) * n
        nu = float(np.linalg.norm(u))
        if nu <= 1e-9 * max(float(np.linalg.norm(d)), 1e-300):
            raise OptionError(
                f"start_direction: expected a direction not parallel to the normal "
                f"{np.array2string(n)}, got {np.array2string(d)}"
            )
        self.normal = n
        self.u = u / nu
        self.v = np.cross(n, self.u)
        self.R = _as_rotation(R, "R")
        self.phase = _as_real(phase, "phase", "rad")
        self.ramp = _as_nonnegative(ramp, "ramp", "s")
        self.profile = _as_profile(profile)
        #: full angular rate 2π/period [rad/s]
        self.rate = 2.0 * math.pi / self.period

    def angle(self, t: float) -> tuple[float, float, float]:
        """Phase ``θ`` [rad] and its rates ``θ̇`` [rad/s], ``θ̈`` [rad/s²] at time ``t`` [s]."""
        t = _as_time(t)
        W, Tr = self.rate, self.ramp
        if Tr == 0.0:
            return self.phase + W * t, W, 0.0
        if t <= 0.0:
            return self.phase, 0.0, 0.0
        if t >= Tr:
            return self.phase + W * (t - 0.5 * Tr), W, 0.0
        S, s, ds, _ = smooth_step(t / Tr, self.profile)
        return self.phase + W * Tr * S, W * s, W * ds / Tr

    def sample(self, t: float) -> CartesianSample:
        """The desired effector state at time ``t`` [s] (world frame, see the class docstring)."""
        th, dth, ddth = self.angle(t)
        c, s = math.cos(th), math.sin(th)
        e_r = c * self.u + s * self.v  # radial unit vector
        e_t = -s * self.u + c * self.v  # tangential unit vector
        r = self.radius
        z = np.zeros(3)
        return CartesianSample(
            p=self.center + r * e_r,
            R=self.R.copy(),
            v=(r * dth) * e_t,
            w=z,
            a=(r * ddth) * e_t - (r * dth * dth) * e_r,
            dw=z.copy(),
        )


# ---------------------------------------------------------------- line


class Line:
    """A straight line from ``start`` to ``end`` with a smooth start and stop (thesis ch. 4 line).

    ``p(t) = start + s((t − t0)/duration) (end − start)`` with the minimum-jerk quintic
    (default) or the septic smooth step ``s``: at rest at ``start`` for ``t ≤ t0`` and at ``end``
    for ``t ≥ t0 + duration``, velocity and acceleration continuous everywhere.

    The orientation is ``R`` throughout, or, if ``R_end`` is given, turns about the fixed world
    axis of ``log(R_end Rᵀ)`` with the same profile: ``R(t) = exp(s φ̂) R``, ``w = ṡ φ``,
    ``dw = s̈ φ`` (world frame), ``φ = log_so3(R_end Rᵀ)``.

    Args:
        start, end: end points (3,) [m], world frame (equal points give a stationary pose).
        duration: travel time > 0 [s].
        R: orientation (3, 3) at the start (default identity).
        t0: start time [s] (any finite number).
        R_end: orientation (3, 3) at the end (default: ``R``, held).
        profile: ``"quintic"`` (minimum jerk) or ``"septic"`` (jerk continuous too).

    Raises:
        ShapeError, NonFiniteError: malformed vectors or matrices.
        OptionError: non-positive duration, non-finite t0, or a matrix that is not a rotation.
    """

    def __init__(
        self,
        start: object,
        end: object,
        duration: float,
        R: object = None,
        t0: float = 0.0,
        *,
        R_end: object = None,
        profile: str = "quintic",
    ):
        self.start = as_vector(start, 3, "start", "m")
        self.end = as_vector(end, 3, "end", "m")
        self.duration = as_positive(duration, "duration", "s")
        self.R = _as_rotation(R, "R")
        self.t0 = _as_real(t0, "t0", "s")
        self.R_end = self.R.copy() if R_end is None else _as_rotation(R_end, "R_end")
        self.profile = _as_profile(profile)
        self._delta = self.end - self.start
        #: rotation vector [rad] (world frame) from R to R_end
        self.rotation = log_so3(self.R_end @ self.R.T) if R_end is not None else np.zeros(3)

    @property
    def length(self) -> float:
        """Distance from start to end [m]."""
        return float(np.linalg.norm(self._delta))

    @property
    def t_end(self) -> float:
        """Arrival time ``t0 + duration`` [s]."""
        return self.t0 + self.duration

    def sample(self, t: float) -> CartesianSample:
        """The desired effector state at time ``t`` [s] (world frame, see the class docstring)."""
        t = _as_time(t)
        D = self.duration
        _, s, ds, dds = smooth_step((t - self.t0) / D, self.profile)
        ds /= D
        dds /= D * D
        phi = self.rotation
        R = exp_so3(s * phi) @ self.R if s != 0.0 and phi.any() else self.R.copy()
        return CartesianSample(
            p=self.start + s * self._delta,
            R=R,
            v=ds * self._delta,
            w=ds * phi,
            a=dds * self._delta,
            dw=dds * phi,
        )


# ---------------------------------------------------------------- excitation


_FADE_MODES = ("window", "warp")


class Excitation:
    """The "frantic" excitation of the thesis' hardware demo (ch. 4): a finite Fourier series.

    Per joint i, the Swevers et al. (1997) series with base pulsation
    ``ω_f = 2π/period`` and ``L = harmonics`` terms, shifted so that it starts at ``q0``,

        ``g_i(t) = Σ_l [a_il/(ω_f l) sin(ω_f l t) − b_il/(ω_f l) cos(ω_f l t)] + Σ_l b_il/(ω_f l)``

    (``g(0) = 0``), is faded in over ``[0, fade]`` with the septic smooth step ``s`` (C³,
    :func:`smooth_step`), in one of two ways:

    * ``fade_mode="window"`` (default): the series is multiplied by the window
      ``w(t) = s(t/fade)``, ``q(t) = q0 + w(t) g(t)``; after the fade ``q = q0 + g(t)``, which
      passes through ``q0`` at every multiple of ``period``.
    * ``fade_mode="warp"``: the series runs on a clock that spins up from rest,
      ``q(t) = q0 + g(τ(t))`` with ``τ̇ = s(t/fade)``, ``τ(0) = 0``; after the fade
      ``τ = t − fade/2``.  The window multiplies the whole series' derivatives by the fast
      window's, the warp only slows it down, so its bounds are much less conservative: at the
      default settings the sampled maxima of the warped series reach 60-95 % of the binding
      limit, about twice as far as the windowed one's (20-50 %).

    Either way ``q(0) = q0``, ``q̇(0) = q̈(0) = 0``, ``q = q0`` at rest for ``t ≤ 0``, and the
    motion is periodic with ``period`` after the fade.  With ``fade = 0`` there is no fade: the
    series runs for every t (``q(0) = q0`` still, but not at rest).

    The coefficients ``a_il, b_il`` [rad/s] are drawn from a standard normal distribution with
    ``numpy.random.default_rng(seed)`` and then scaled, joint by joint, as large as *analytic*
    bounds allow, valid for all t (not checked on samples): the tightest of
    ``|q − q0| ≤ room``, ``|q̇| ≤ vmax``, ``|q̈| ≤ amax`` becomes an equality of its bound, with
    ``room = min(q0 − lo, hi − q0)`` the distance from ``q0`` to the limits shrunk by ``margin``
    of the joint range, ``lo = lower + margin (upper − lower)``, ``hi = upper − margin (upper −
    lower)``.  With ``A_l = √(a_l² + b_l²)`` (the amplitude of ``a cos + b sin``),
    ``ω_l = ω_f l``:

        ``|g| ≤ G0 = Σ A_l/ω_l + |Σ b_l/ω_l|``,  ``|ġ| ≤ G1 = Σ A_l``,  ``|g̈| ≤ G2 = Σ A_l ω_l``,

    which bound ``|q − q0|``, ``|q̇|``, ``|q̈|`` after the fade.  During the fade the products
    with ``s, s', s''`` (window: ``q̇ = ẇ g + w ġ``, ``q̈ = ẅ g + 2 ẇ ġ + w g̈``; warp:
    ``q̇ = ġ τ̇``, ``q̈ = g̈ τ̇² + ġ τ̈``) are bounded term by term on 2048 cells of the fade,
    with the exact maxima of ``s, |s'|, |s''|`` on each cell and the growth bounds
    ``|g(t)| ≤ min(G0, G1 t, |ġ(0)| t + G2 t²/2)``, ``|ġ(t)| ≤ min(G1, |ġ(0)| + G2 t)``.

    Args:
        q0: start configuration (n,) [rad] (m for prismatic joints), inside [lo, hi].
        lower, upper: finite joint limits (n,) [rad], lower < upper.
        vmax: velocity bound [rad/s], > 0, scalar or (n,).
        amax: acceleration bound [rad/s²], > 0, scalar or (n,).
        period: fundamental period > 0 [s] (default 10 s, the hardware demo's run time).
        harmonics: number of harmonics L >= 1.
        seed: integer seed >= 0 of the coefficients.
        margin: fraction of each joint range kept free at both ends, in [0, 0.5).
        fade: fade-in duration >= 0 [s].
        fade_mode: ``"window"`` or ``"warp"`` (see above).

    Attributes:
        a, b: the scaled coefficients (n, L) [rad/s].
        position_bound, velocity_bound, acceleration_bound: the analytic bounds (n,) of
            ``|q − q0|`` [rad], ``|q̇|`` [rad/s], ``|q̈|`` [rad/s²] over all t.

    Raises:
        ShapeError, NonFiniteError: malformed vectors (infinite limits included).
        OptionError: bad period, harmonics, seed, margin or fade, ``lower >= upper``,
            non-positive ``vmax``/``amax``, or ``q0`` outside ``[lo, hi]``.
        UnknownNameError: an unknown ``fade_mode``.
    """

    def __init__(
        self,
        q0: object,
        lower: object,
        upper: object,
        vmax: object,
        amax: object,
        period: float = 10.0,
        harmonics: int = 5,
        seed: int = 0,
        margin: float = 0.1,
        fade: float = 1.0,
        *,
        fade_mode: str = "window",
    ):
        try:
            q0a = np.asarray(q0, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"q0: expected a vector of joint positions [rad], got {q0!r}") from exc
        if q0a.ndim != 1 or q0a.size == 0:
            raise ShapeError(f"q0: expected a non-empty vector [rad], got shape {q0a.shape}")
        n = q0a.size
        self.q0 = as_vector(q0, n, "q0", "rad")
        self.lower = as_vector(lower, n, "lower", "rad")
        self.upper = as_vector(upper, n, "upper", "rad")
        bad = np.flatnonzero(self.lower >= self.upper)
        if bad.size:
            i = int(bad[0])
            raise OptionError(
                f"lower, upper: expected lower < upper for every joint, got joint {i}: "
                f"lower = {self.lower[i]!r}, upper = {self.upper[i]!r} [rad]"
            )
        self.vmax = _as_limits(vmax, n, "vmax", "rad/s")
        self.amax = _as_limits(amax, n, "amax", "rad/s^2")
        self.period = as_positive(period, "period", "s")
        if isinstance(harmonics, bool) or not isinstance(harmonics, numbers.Integral) or harmonics < 1:
            raise OptionError(f"harmonics: expected an integer >= 1, got {harmonics!r}")
        self.harmonics = int(harmonics)
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
            raise OptionError(f"seed: expected an integer >= 0, got {seed!r}")
        self.seed = int(seed)
        self.margin = _as_nonnegative(margin, "margin", "1")
        if self.margin >= 0.5:
            raise OptionError(f"margin: expected a fraction in [0, 0.5), got {margin!r}")
        self.fade = _as_nonnegative(fade, "fade", "s")
        if fade_mode not in _FADE_MODES:
            raise UnknownNameError("fade_mode", fade_mode, _FADE_MODES)
        self.fade_mode = str(fade_mode)

        span = self.upper - self.lower
        self.lo = self.lower + self.margin * span
        self.hi = self.upper - self.margin * span
        out = np.flatnonzero((self.q0 < self.lo) | (self.q0 > self.hi))
        if out.size:
            i = int(out[0])
            raise OptionError(
                f"q0: expected every joint inside its limits less the margin, got joint {i}: "
                f"q0 = {self.q0[i]!r} outside [{self.lo[i]!r}, {self.hi[i]!r}] [rad]"
            )
        room = np.minimum(self.q0 - self.lo, self.hi - self.q0)

        #: fundamental pulsation 2π/period [rad/s]
        self.omega_f = 2.0 * math.pi / self.period
        self._wl = self.omega_f * np.arange(1, self.harmonics + 1)  # (L,) [rad/s]
        rng = np.random.default_rng(self.seed)
        a = rng.standard_normal((n, self.harmonics))
        b = rng.standard_normal((n, self.harmonics))
        P, V, A = self._unit_bounds(a, b)  # homogeneous of degree 1 in (a, b)
        k = np.min(np.stack([room / P, self.vmax / V, self.amax / A]), axis=0)
        self.a = a * k[:, None]
        self.b = b * k[:, None]
        self._A, self._B = self.a / self._wl, self.b / self._wl  # (n, L) [rad]
        self._Aw, self._Bw = self.a * self._wl, self.b * self._wl  # (n, L) [rad/s²]
        self.position_bound, self.velocity_bound, self.acceleration_bound = (k * P, k * V, k * A)

    def _unit_bounds(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bounds of |q − q0|, |q̇|, |q̈| for all t, for coefficients a, b (see the class docstring)."""
        wl = self._wl
        amp = np.hypot(a, b)
        G0 = (amp / wl).sum(axis=1) + np.abs((b / wl).sum(axis=1))
        G1 = amp.sum(axis=1)
        G2 = (amp * wl).sum(axis=1)
        if self.fade == 0.0:
            return G0, G1, G2
        F = self.fade
        g0, g1, g2 = G0[:, None], G1[:, None], G2[:, None]
        D0 = np.abs(a.sum(axis=1))[:, None]  # |ġ(0)|
        x, s, ds, dds = _cell_maxima("septic", _FADE_CELLS)  # per cell: upper end, max s, |s'|, |s''|
        if self.fade_mode == "window":
            t = F * x[None, :]  # upper ends of the cells [s]; the growth bounds increase with t
            bg = np.minimum(np.minimum(g0, g1 * t), D0 * t + 0.5 * g2 * t * t)
            bdg = np.minimum(g1, D0 + g2 * t)
            vf = (ds / F) * bg + s * bdg
            af = (dds / F**2) * bg + 2.0 * (ds / F) * bdg + s * g2
            return G0, np.maximum(vf.max(axis=1), G1), np.maximum(af.max(axis=1), G2)
        tau = F * smooth_step(x, "septic")[0][None, :]  # warped time at the cells' upper ends [s]
        af = g2 * s * s + (ds / F) * np.minimum(g1, D0 + g2 * tau)
        return G0, G1, np.maximum(af.max(axis=1), G2)

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.q0.size

    def _series(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """g, ġ, g̈ (N, n) at the times t (N,) [s]."""
        ph = t[:, None] * self._wl[None, :]  # (N, L)
        sn, cs = np.sin(ph), np.cos(ph)
        g = sn @ self._A.T + (1.0 - cs) @ self._B.T
        return g, cs @ self.a.T + sn @ self.b.T, cs @ self._Bw.T - sn @ self._Aw.T

    def _eval(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        F = self.fade
        if F == 0.0:
            g, dg, ddg = self._series(t)
            return self.q0 + g, dg, ddg
        S, w, dw, ddw = smooth_step(t / F, "septic")
        if self.fade_mode == "window":
            g, dg, ddg = self._series(t)
            w, dw, ddw = w[:, None], dw[:, None] / F, ddw[:, None] / F**2
            return self.q0 + w * g, dw * g + w * dg, ddw * g + 2.0 * dw * dg + w * ddg
        tau = F * S + np.maximum(t - F, 0.0)  # ∫₀ᵗ s(t'/F) dt'
        g, dg, ddg = self._series(tau)
        w, dw = w[:, None], dw[:, None] / F
        return self.q0 + g, dg * w, ddg * (w * w) + dg * dw

    def sample(self, t: float) -> JointSample:
        """The desired joint state at time ``t`` [s]: ``q`` [rad], ``dq`` [rad/s], ``ddq`` [rad/s²]."""
        t = _as_time(t)
        F = self.fade
        warp = F > 0.0 and self.fade_mode == "warp"
        if F > 0.0:  # (the scalar twin of _eval, 5x faster than a one-row _eval)
            S, w, dw, ddw = smooth_step(t / F, "septic")
            dw, ddw = dw / F, ddw / F**2
        else:
            S, w, dw, ddw = 0.0, 1.0, 0.0, 0.0
        tau = F * S + max(t - F, 0.0) if warp else t
        ph = self._wl * tau
        sn, cs = np.sin(ph), np.cos(ph)
        g = self._A @ sn + self._B @ (1.0 - cs)
        dg = self.a @ cs + self.b @ sn
        ddg = self._Bw @ cs - self._Aw @ sn
        if warp:
            return JointSample(self.q0 + g, w * dg, (w * w) * ddg + dw * dg)
        return JointSample(self.q0 + w * g, dw * g + w * dg, ddw * g + 2.0 * dw * dg + w * ddg)

    def sample_many(self, times: object) -> JointSample:
        """:meth:`sample` at many times (N,) [s] at once: fields of shape (N, n)."""
        try:
            ts = np.asarray(times, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"times: expected a vector of times [s], got {times!r}") from exc
        if ts.ndim != 1:
            raise ShapeError(f"times: expected a vector of times [s], got shape {ts.shape}")
        if not np.all(np.isfinite(ts)):
            raise NonFiniteError(f"times: expected finite times [s], got {np.array2string(ts)}")
        return JointSample(*self._eval(ts))


# ---------------------------------------------------------------- object capture


_FRAMES = ("world", "base")


def _rot2(c: float, s: float, x: float, y: float) -> tuple[float, float]:
    return c * x - s * y, s * x + c * y


class ObjectCapture:
    """The thesis' object-capture mission (ch. 4): the base drives by, the effector tracks an object.

    The object (and so the desired effector pose) moves at a constant world velocity,
    ``p_obj(t) = start + object_velocity t``, orientation ``R`` held (default pointing down,
    ``Ry(π)``): a static object on the floor by default, which the effector must hold still in
    the world while the base keeps driving ("the robot base continues while the end-effector
    temporarily matches speed with the target").  The motion is defined for every t (there is
    no hold); ``duration`` is the length of the mission [s] (e.g. for a simulation), not a
    limit of :meth:`sample`.

    The base moves with a constant planar velocity ``(vx, vy, wz)`` from the pose
    ``base_start = (x0, y0, yaw0)``.  With ``velocity_frame="world"`` (default) ``(vx, vy)`` is
    constant in the world: ``x = x0 + vx t``, ``y = y0 + vy t``, ``yaw = yaw0 + wz t``.  With
    ``velocity_frame="base"`` it is constant in the base frame (the youBot driver's
    ``setBaseVelocity`` convention): the base follows a circular arc,
    ``xy(t) = xy0 + t sinc(wz t/2) Rz(yaw0 + wz t/2) (vx, vy)``.  Both coincide when ``wz = 0``
    and ``yaw0 = 0``.

    The base frame B has its origin at ``(x, y, 0)`` (the floor-level frame of the planar base
    joints) and its x axis along ``yaw``.

    Args:
        start: object (desired effector) position at t = 0 (3,) [m], world frame.
        base_velocity: ``(vx, vy, wz)`` [m/s, m/s, rad/s], in ``velocity_frame``.
        object_velocity: object velocity (3,) [m/s], world frame.
        R: object (desired effector) orientation (3, 3); default ``Ry(π)``, pointing down.
        duration: mission length > 0 [s].
        base_start: base pose ``(x0, y0, yaw0)`` at t = 0 [m, m, rad], world frame.
        velocity_frame: ``"world"`` or ``"base"``, the frame of ``(vx, vy)``.

    Raises:
        ShapeError, NonFiniteError: malformed vectors or matrix.
        OptionError: non-positive duration or ``R`` not a rotation.
        UnknownNameError: an unknown ``velocity_frame``.
    """

    def __init__(
        self,
        start: object,
        base_velocity: object = (0.1, 0.0, 0.0),
        object_velocity: object = (0.0, 0.0, 0.0),
        R: object = None,
        duration: float = 3.0,
        *,
        base_start: object = (0.0, 0.0, 0.0),
        velocity_frame: str = "world",
    ):
        self.start = as_vector(start, 3, "start", "m")
        self.base_velocity_command = as_vector(base_velocity, 3, "base_velocity", "m/s, m/s, rad/s")
        self.object_velocity = as_vector(object_velocity, 3, "object_velocity", "m/s")
        self.R = R_DOWN.copy() if R is None else _as_rotation(R, "R")
        self.duration = as_positive(duration, "duration", "s")
        self.base_start = as_vector(base_start, 3, "base_start", "m, m, rad")
        if velocity_frame not in _FRAMES:
            raise UnknownNameError("velocity_frame", velocity_frame, _FRAMES)
        self.velocity_frame = str(velocity_frame)

    # -- the base

    def _base(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Base pose (x, y, yaw), world velocity (vx, vy, wz), world acceleration (ax, ay, 0)."""
        x0, y0, psi0 = self.base_start
        vx, vy, wz = self.base_velocity_command
        psi = psi0 + wz * t
        if self.velocity_frame == "world":
            return (
                np.array([x0 + vx * t, y0 + vy * t, psi]),
                np.array([vx, vy, wz]),
                np.zeros(3),
            )
        h = 0.5 * wz * t  # ∫₀ᵗ Rz(ψ0 + wz τ) dτ = t sinc(h) Rz(ψ0 + h), h = wz t/2
        k = t * float(np.sinc(h / math.pi))
        dx, dy = _rot2(math.cos(psi0 + h), math.sin(psi0 + h), vx, vy)
        wx, wy = _rot2(math.cos(psi), math.sin(psi), vx, vy)
        return (
            np.array([x0 + k * dx, y0 + k * dy, psi]),
            np.array([wx, wy, wz]),
            np.array([-wz * wy, wz * wx, 0.0]),
        )

    def base_pose(self, t: float) -> np.ndarray:
        """Base pose ``(x, y, yaw)`` (3,) [m, m, rad] in the world at time ``t`` [s]."""
        return self._base(_as_time(t))[0]

    def base_velocity(self, t: float) -> np.ndarray:
        """Base velocity ``(vx, vy, wz)`` (3,) [m/s, m/s, rad/s] in the world at time ``t`` [s]."""
        return self._base(_as_time(t))[1]

    # -- the object / desired effector

    def sample(self, t: float) -> CartesianSample:
        """The desired effector state (the object's) at time ``t`` [s], world frame."""
        t = _as_time(t)
        z = np.zeros(3)
        return CartesianSample(
            p=self.start + self.object_velocity * t,
            R=self.R.copy(),
            v=self.object_velocity.copy(),
            w=z,
            a=z.copy(),
            dw=z.copy(),
        )

    def sample_in_base(self, t: float) -> CartesianSample:
        """The desired effector state at time ``t`` [s] expressed in the moving base frame B.

        With ``Rb = Rz(yaw(t))``, ``d = p_obj − p_b`` (``p_b = (x, y, 0)``) and the base's world
        angular velocity ``Ω = (0, 0, wz)`` (constant):

        * ``p = Rbᵀ d`` [m], ``v = ṗ = Rbᵀ (ḋ − Ω × d)`` [m/s],
          ``a = v̇ = Rbᵀ (d̈ − 2 Ω × ḋ + Ω × (Ω × d))`` [m/s²];
        * ``R = Rbᵀ R_obj``, ``w = Rbᵀ (w_obj − Ω)`` [rad/s] with ``Ṙ = ŵ R`` in B coordinates,
          ``dw = ẇ = −Rbᵀ Ω × (w_obj − Ω)`` [rad/s²] (zero here: ``w_obj = 0``).

        For ``wz = 0`` and ``yaw = 0`` these are the plain differences ``p_obj − p_b``,
        ``v_obj − v_b``, ``a_obj − a_b``.  All derivatives are exact.
        """
        t = _as_time(t)
        pose, vel, acc = self._base(t)
        psi, wz = pose[2], vel[2]
        c, s = math.cos(psi), math.sin(psi)
        RbT = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        Om = np.array([0.0, 0.0, wz])
        obj = self.sample(t)
        d = obj.p - np.array([pose[0], pose[1], 0.0])
        dd = obj.v - np.array([vel[0], vel[1], 0.0])
        ddd = obj.a - np.array([acc[0], acc[1], 0.0])
        Om_d = np.cross(Om, d)
        Om_dd = np.cross(Om, dd)
        w_rel = obj.w - Om
        return CartesianSample(
            p=RbT @ d,
            R=RbT @ obj.R,
            v=RbT @ (dd - Om_d),
            w=RbT @ w_rel,
            a=RbT @ (ddd - 2.0 * Om_dd + np.cross(Om, Om_d)),
            dw=RbT @ (obj.dw - np.cross(Om, w_rel)),
        )


# ---------------------------------------------------------------- operator filter


def _clip_norm(u: np.ndarray, limit: float) -> np.ndarray:
    """``u`` scaled down to norm ``limit`` if longer (the heading is kept)."""
    n = math.sqrt(float(u @ u))
    return u * (limit / n) if n > limit else u


class OperatorFilter:
    """The thesis' operator-input filter (ch. 1, "Kinematic Guidance", last paragraphs).

    The operator gives a heading: a desired linear velocity ``u_lin`` [m/s] and angular velocity
    ``u_ang`` [rad/s], world frame, each clipped in norm (direction kept) to ``max_speed`` and
    ``max_rate``.  The desired velocity follows it through a first-order linear filter,
    ``v̇ = (u − v)/τ`` and ``ẇ = (u_ang − w)/τ``, and the desired pose integrates it, ``ṗ = v``,
    ``Ṙ = ŵ R``.  "The absence of input declares the current position as the desired state":
    with zero input the velocity decays to zero and the pose settles where it is (at rest, it
    does not move at all; moving, it coasts a further ``v τ``).

    :meth:`update` holds the input over the step and uses the *exact* solution of the linear
    system (zero-order hold), ``e = exp(−dt/τ)``:

        ``v⁺ = u + (v − u) e``,  ``p⁺ = p + u dt + (v − u) τ (1 − e)``,  ``a⁺ = (u − v⁺)/τ``,

    so the result does not depend on how a time interval is cut into steps, and p, v, a are the
    values of one smooth trajectory.  The angular velocity is filtered the same way, and the
    orientation is updated with its exact integral, ``R⁺ = exp(θ̂) R``,
    ``θ = u_ang dt + (w − u_ang) τ (1 − e)``: exact whenever the angular velocity keeps its axis
    over the step (rotation about a fixed axis, spin-up from rest, decay to rest); otherwise the
    neglected commutator term of the Magnus series is about ``|u_ang × w| dt³/(12 τ)`` [rad] per
    step (≤ 1e-10 rad at dt = 1 ms, τ = 0.2 s and the default limits).

    Args:
        p0: initial desired position (3,) [m], world frame.
        R0: initial desired orientation (3, 3) (default identity).
        time_constant: τ > 0 [s].
        max_speed: bound on |u_lin| > 0 [m/s].
        max_rate: bound on |u_ang| > 0 [rad/s].

    Raises:
        ShapeError, NonFiniteError: malformed vectors or matrix.
        OptionError: non-positive τ or bounds, ``R0`` not a rotation.
    """

    def __init__(
        self,
        p0: object,
        R0: object = None,
        time_constant: float = 0.2,
        max_speed: float = 0.2,
        max_rate: float = 0.5,
    ):
        self.time_constant = as_positive(time_constant, "time_constant", "s")
        self.max_speed = as_positive(max_speed, "max_speed", "m/s")
        self.max_rate = as_positive(max_rate, "max_rate", "rad/s")
        self.reset(p0, R0)

    def reset(self, p0: object, R0: object = None) -> None:
        """Restart at rest at the pose ``p0`` (3,) [m], ``R0`` (3, 3), world frame; time 0."""
        self._p = as_vector(p0, 3, "p0", "m").copy()
        self._R = _as_rotation(R0, "R0")
        self._v = np.zeros(3)
        self._w = np.zeros(3)
        self._a = np.zeros(3)
        self._dw = np.zeros(3)
        #: the last (clipped) inputs [m/s], [rad/s], world frame
        self.u_lin = np.zeros(3)
        self.u_ang = np.zeros(3)
        #: time since the last reset [s] (sum of the steps)
        self.time = 0.0

    @property
    def state(self) -> CartesianSample:
        """The current desired state (copies), world frame; ``a``, ``dw`` for the last input."""
        return CartesianSample(
            self._p.copy(), self._R.copy(), self._v.copy(), self._w.copy(), self._a.copy(), self._dw.copy()
        )

    def update(self, u_lin: object, u_ang: object, dt: float) -> CartesianSample:
        """Advance by ``dt`` [s] with the input held; return the state at the end of the step.

        Args:
            u_lin: desired linear velocity (3,) [m/s], world frame (clipped to ``max_speed``).
            u_ang: desired angular velocity (3,) [rad/s], world frame (clipped to ``max_rate``).
            dt: step > 0 [s].

        Returns:
            The desired state at ``time + dt`` (world frame); ``a`` and ``dw`` are those at the
            end of the step under this step's input (``(u − v⁺)/τ``).
        """
        ul = _clip_norm(as_vector(u_lin, 3, "u_lin", "m/s"), self.max_speed)
        ua = _clip_norm(as_vector(u_ang, 3, "u_ang", "rad/s"), self.max_rate)
        dt = as_positive(dt, "dt", "s")
        tau = self.time_constant
        x = dt / tau
        e = math.exp(-x)
        one_e = -math.expm1(-x)  # 1 − e without cancellation
        dv = self._v - ul
        dw = self._w - ua
        self._p = self._p + ul * dt + dv * (tau * one_e)
        self._v = ul + dv * e
        self._a = (ul - self._v) / tau
        theta = ua * dt + dw * (tau * one_e)
        if theta.any():
            self._R = exp_so3(theta) @ self._R
        self._w = ua + dw * e
        self._dw = (ua - self._w) / tau
        self.u_lin, self.u_ang = ul, ua
        self.time += dt
        return self.state
