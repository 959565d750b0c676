"""The "frantic" excitation of the thesis' hardware demo: a finite Fourier series within limits.

:class:`Excitation` — the "seemingly frantic motion" of the ch. 4 hardware demo that engages and
refines the adaptive weights: a Swevers-style finite Fourier series per joint (Swevers, Ganseman,
Tükel, De Schutter and Van Brussel 1997, "Optimal robot excitation and identification") whose
position, velocity and acceleration stay inside given limits for *all* times, by analytic
bounds.  It returns :class:`~control.core.trajectories.samples.JointSample` (one time, or many at
once); :meth:`Excitation.within` builds one inside a model's limits, continuous joints included.
"""

from __future__ import annotations

import math

import numpy as np

from control.core.trajectories.checks import as_limits, as_nonnegative, as_time, as_times
from control.core.trajectories.profiles import cell_maxima, smooth_step
from control.core.trajectories.samples import JointSample
from youbot_model.configuration import JointCoordinates
from youbot_model.exceptions import OptionError, ShapeError, UnknownNameError
from youbot_model.validation import as_positive, as_seed, as_vector, is_integer

__all__ = ["Excitation"]

#: Cells of [0, 1] (even, so that 1/2 is a node) on which the fade-in bounds are taken.
_FADE_CELLS = 2048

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

    :meth:`within` builds the excitation of a Pinocchio model (any joints, continuous ones
    included) from its limits.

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
        self.vmax = as_limits(vmax, n, "vmax", "rad/s")
        self.amax = as_limits(amax, n, "amax", "rad/s^2")
        self.period = as_positive(period, "period", "s")
        # is_integer, not isinstance(harmonics, numbers.Integral): typeshed's int is no Integral,
        # so mypy would take that test as always false and the rest of __init__ as unreachable
        if not is_integer(harmonics) or harmonics < 1:
            raise OptionError(f"harmonics: expected an integer >= 1, got {harmonics!r}")
        self.harmonics = int(harmonics)
        self.seed = as_seed(seed, "seed")
        self.margin = as_nonnegative(margin, "margin", "1")
        if self.margin >= 0.5:
            raise OptionError(f"margin: expected a fraction in [0, 0.5), got {margin!r}")
        self.fade = as_nonnegative(fade, "fade", "s")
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
        self._coords: JointCoordinates | None = None  # set by within() for a model with nq != nv

    @classmethod
    def within(
        cls,
        model: object,
        vmax: object,
        amax: object,
        period: float = 10.0,
        harmonics: int = 5,
        *,
        q0: object = None,
        margin: float = 0.1,
        seed: int = 0,
        fade: float = 1.0,
        fade_mode: str = "window",
    ) -> Excitation:
        """The excitation of a Pinocchio model inside its limits, continuous joints included.

        The series runs on the model's nv tangent coordinates θ
        (:func:`youbot_model.configuration.angles`: the joint position of a revolute or
        prismatic joint [rad or m], the angle of a continuous one [rad]).  Their bounds are
        :func:`youbot_model.configuration.tangent_limits`, each infinite bound (a continuous
        joint's) taken as π from ``q0``: with the constructor's ``margin`` of the 2π span at both
        ends, a continuous joint swings up to ``±π (1 − 2 margin)`` around ``q0`` and may cross
        ±π.  On a model with ``nq != nv``, ``sample(t).q`` and ``sample_many(times).q`` are (nq,)
        and (N, nq) configurations (``(cos θ, sin θ)`` on continuous joints), ``dq`` and ``ddq``
        (nv,) [rad/s, rad/s²]; on a model with ``nq == nv`` the excitation is the constructor's
        with ``lower``/``upper`` the model's limits (infinite ones at ``q0 ∓ π``), the same
        numbers.  The attributes ``q0``, ``lower``, ``upper`` are tangent coordinates (nv,).

        Args:
            model: a ``pinocchio.Model`` or ``RobotWrapper``.
            vmax, amax, period, harmonics, margin, seed, fade, fade_mode: as for the constructor.
            q0: the centre, an (nq,) configuration or (nv,) tangent coordinates [rad or m];
                default the middle of each finite range (0 on a continuous joint).

        Example::

            robot = youbot_model.load_robot("tests/data/continuous_arm.urdf")
            ref = Excitation.within(robot.model, vmax=1.0, amax=3.0, period=10.0)
            s = ref.sample(2.5)            # s.q (nq,) = 6: (cos, sin) of base yaw and wrist roll
            youbot_model.configuration.angles(robot.model, s.q)   # the 4 joint angles [rad]

        Raises:
            ShapeError: ``q0`` of neither length.  OptionError, NonFiniteError: as the constructor.
        """
        coords = JointCoordinates(model)
        m = coords.model
        lo, hi = coords.lower.copy(), coords.upper.copy()
        if q0 is None:
            finite = np.isfinite(lo) & np.isfinite(hi)
            theta0 = 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0))
        else:
            size = np.size(q0) if isinstance(q0, (list, tuple, np.ndarray)) else -1
            if size not in (m.nq, m.nv):
                raise ShapeError(f"q0: expected a configuration of shape ({m.nq},) or tangent coordinates "
                                 f"of shape ({m.nv},) [rad or m], got {q0!r:.80}")  # fmt: skip
            theta0 = (coords.angles(as_vector(q0, m.nq, "q0", "rad or m")) if size == m.nq
                      else as_vector(q0, m.nv, "q0", "rad or m"))  # fmt: skip
        lo = np.where(np.isfinite(lo), lo, theta0 - math.pi)
        hi = np.where(np.isfinite(hi), hi, theta0 + math.pi)
        ex = cls(theta0, lo, hi, vmax, amax, period, harmonics, seed, margin, fade, fade_mode=fade_mode)
        ex._coords = None if coords.euclidean else coords
        return ex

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
        x, s, ds, dds = cell_maxima("septic", _FADE_CELLS)  # per cell: upper end, max s, |s'|, |s''|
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
        """The desired joint state at time ``t`` [s]: ``q`` [rad], ``dq`` [rad/s], ``ddq`` [rad/s²]
        (``q`` a configuration of ``nq`` entries for :meth:`within` a model with ``nq != nv``)."""
        t = as_time(t)
        F = self.fade
        warp = F > 0.0 and self.fade_mode == "warp"
        if F > 0.0:  # (the scalar twin of _eval, without a one-row _eval's array overhead)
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
        c = self._coords
        if warp:
            q, dq, ddq = self.q0 + g, w * dg, (w * w) * ddg + dw * dg
        else:
            q, dq, ddq = self.q0 + w * g, dw * g + w * dg, ddw * g + 2.0 * dw * dg + w * ddg
        return JointSample(q if c is None else c.configuration(q), dq, ddq)

    def sample_many(self, times: object) -> JointSample:
        """:meth:`sample` at many times (N,) [s] at once: fields of shape (N, n)."""
        q, dq, ddq = self._eval(as_times(times))
        return JointSample(q if self._coords is None else self._coords.configuration(q), dq, ddq)
