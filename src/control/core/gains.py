"""Gain design with a discrete-time stability margin.

The adaptive law (thesis eq. 43, 49) feeds back ``K_v r`` with ``r = Λ e + ė``.  With the
feedback shaped by the nominal inertia, ``K_v = k M̂(q)`` and ``Λ = λ I``, and a correct model,
every joint-space direction obeys the same error dynamics

    ë + (λ + k) ė + λ k e = 0,

so a bandwidth ``ω`` and damping ratio ``ζ ≥ 1`` give ``λ + k = 2ζω`` and ``λ k = ω²``
(``λ = k = ω`` for ζ = 1).  The continuous-time proof (thesis eqs. 52–60) is stable for any
positive gains; the real loop is sampled: the torque is computed from the state at ``t_k`` and
held over the period ``T`` (zero-order hold), optionally one period late.  :func:`design_gains`
evaluates that sampled loop exactly (the double integrator with ZOH) and reports its spectral
radius and gain margin.

Gains chosen joint by joint (``K_v = k diag(M̂(q))``) are not the same thing: the modes of
``M⁻¹ K_v`` then spread over the eigenvalues of ``M⁻¹ diag(M)``, which for the youBot's coupled
wrist (``M₅₅ ≈ 2e-4 kg·m²``) reach several times ``k``, so the sampled loop goes unstable at a
much lower bandwidth (see :func:`diagonal_mode_spread`; this is very likely the "extremely
narrow range of control gains" the thesis found by trial and error).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from youbot_model import dynamics
from youbot_model.exceptions import OptionError
from youbot_model.models import as_model
from youbot_model.validation import as_positive

__all__ = [
    "SHAPINGS",
    "AdaptationGains",
    "GainDesign",
    "adaptation_gains",
    "design_gains",
    "diagonal_mode_spread",
    "gain_margin",
    "parameter_scales",
    "sampled_error_matrix",
    "spectral_radius",
    "split_bandwidth",
]

#: Shapes of the feedback matrices: k M̂(q), k diag M̂(q), k diag M̂(q₀) (fixed).
SHAPINGS = ("inertia", "diagonal", "constant")


class GainDesign(NamedTuple):
    """Result of :func:`design_gains`.

    Attributes:
        bandwidth: ω [rad/s] of the error dynamics.
        zeta: damping ratio (≥ 1).
        period: control period T [s].
        lam: Λ = lam · I [1/s] (thesis eq. 43).
        kv: K_v = kv · M̂(q) [1/s] (thesis eq. 49), or kv · diag(M̂(q)) for diagonal shaping.
        delay_steps: torque applied this many periods late in the analysis (0 or 1).
        spectral_radius: of the sampled error dynamics (< 1: stable).
        gain_margin: factor by which ω may grow (λ, k scaled with it) before the sampled loop
            loses stability.
        mode_spread: max eigenvalue of M̂⁻¹·(shaping) over the sampled poses (1 for inertia
            shaping); the analysis scales k by it.
    """

    bandwidth: float
    zeta: float
    period: float
    lam: float
    kv: float
    delay_steps: int
    spectral_radius: float
    gain_margin: float
    mode_spread: float

    @property
    def stable(self) -> bool:
        """True when the sampled loop is asymptotically stable."""
        return self.spectral_radius < 1.0

    @property
    def margin(self) -> float:
        """1 − spectral radius: how far inside the unit circle the slowest mode is."""
        return 1.0 - self.spectral_radius


def split_bandwidth(bandwidth: float, zeta: float) -> tuple[float, float]:
    """(λ, k) with λ + k = 2ζω and λk = ω² (λ ≤ k); requires ζ ≥ 1."""
    root = math.sqrt(zeta * zeta - 1.0)
    return bandwidth * (zeta - root), bandwidth * (zeta + root)


def sampled_error_matrix(lam: float, k: float, period: float, delay_steps: int = 0) -> np.ndarray:
    """State matrix of the sampled error dynamics of one mode.

    Continuous: ë = −(λ + k) ė − λk e + (held input); the feedback is evaluated at t_k and held
    over T (exact double-integrator ZOH discretisation).  With ``delay_steps = 1`` the torque
    computed at t_k acts over [t_{k+1}, t_{k+2}] (state augmented with the held input).
    """
    a, b, T = lam + k, lam * k, period
    if delay_steps == 0:
        return np.array([[1.0 - b * T * T / 2, T - a * T * T / 2], [-b * T, 1.0 - a * T]])
    # x = [e, ė, u_prev]: u_k = −b e_k − a ė_k is applied during the next period
    return np.array(
        [[1.0, T, T * T / 2], [0.0, 1.0, T], [-b, -a, 0.0]]
    )


def spectral_radius(lam: float, k: float, period: float, delay_steps: int = 0) -> float:
    """Spectral radius of :func:`sampled_error_matrix`."""
    return float(np.abs(np.linalg.eigvals(sampled_error_matrix(lam, k, period, delay_steps))).max())


def diagonal_mode_spread(model: object, n_samples: int = 64, seed: int = 0,
                         q0: np.ndarray | None = None) -> float:  # fmt: skip
    """max eigenvalue of M(q)⁻¹ D over random configurations q inside the limits.

    With joint-by-joint gains ``K_v = k D`` the fastest closed-loop mode runs at this multiple
    of k: ``D = diag M(q)`` (``q0`` None, the gains follow the pose) or the fixed
    ``D = diag M(q0)`` (gains tuned once, at ``q0`` [rad]).
    """
    rng = np.random.default_rng(seed)
    m: pin.Model = as_model(model)
    data = m.createData()
    lo = np.clip(m.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(m.upperPositionLimit, -np.pi, np.pi)
    d0 = None if q0 is None else np.sqrt(np.diag(dynamics.mass_matrix(m, data, q0)))
    worst = 1.0
    for _ in range(n_samples):
        M = dynamics.symmetrised(pin.crba(m, data, pin.normalize(m, rng.uniform(lo, hi))))
        d = np.sqrt(np.diag(M)) if d0 is None else d0
        worst = max(worst, float(np.linalg.eigvalsh((M / d[:, None]) / d[None, :]).min() ** -1))
    return worst


def design_gains(
    bandwidth: float = 150.0,
    zeta: float = 1.0,
    period: float = 1e-3,
    delay_steps: int = 0,
    shaping: str = "inertia",
    model: pin.Model | None = None,
) -> GainDesign:
    """Λ and K_v for a bandwidth, damping ratio and control period, with the sampled margin.

    Args:
        bandwidth: ω [rad/s] of the joint error dynamics.
        zeta: damping ratio, ≥ 1 (real poles: Λ and K_v are scalars times I and M̂).
        period: control period T [s] (1 ms planned by the thesis, 2.5 ms achieved on hardware).
        delay_steps: 0 (torque applied at once, held one period) or 1 (one period late).
        shaping: ``"inertia"`` (K_v = k M̂(q), the default), ``"diagonal"`` (K_v = k diag M̂(q),
            joint by joint) or ``"constant"`` (K_v = k diag M̂(q₀), fixed: tuned once at the
            neutral configuration for this analysis); the last two need ``model`` to find the
            mode spread.
        model: the nominal model, for the joint-by-joint shapings.

    Returns:
        :class:`GainDesign`; check ``.stable`` and ``.gain_margin``.

    Raises:
        OptionError: a non-positive bandwidth or period, ζ < 1, a period above 0.1 s,
            an unknown shaping, a delay other than 0 or 1.
    """
    w = as_positive(bandwidth, "bandwidth", "rad/s", upper=1e5)
    T = as_positive(period, "period", "s", upper=0.1)
    z = float(zeta)
    if not math.isfinite(z) or z < 1.0:
        raise OptionError(f"zeta: expected a damping ratio >= 1 (real poles), got {zeta!r}")
    if delay_steps not in (0, 1):
        raise OptionError(f"delay_steps: expected 0 or 1, got {delay_steps!r}")
    if shaping not in SHAPINGS:
        raise OptionError(f"shaping: expected one of {', '.join(SHAPINGS)}, got {shaping!r}")
    spread = 1.0
    if shaping != "inertia":
        if model is None:
            raise OptionError(f"shaping={shaping!r} needs the nominal model to find the mode spread")
        spread = diagonal_mode_spread(model, q0=pin.neutral(model) if shaping == "constant" else None)
    lam, k = split_bandwidth(w, z)
    rho = spectral_radius(lam, k * spread, T, delay_steps)
    return GainDesign(w, z, T, lam, k, delay_steps, rho, gain_margin(lam, k * spread, T, delay_steps),
                      spread)  # fmt: skip


def gain_margin(lam: float, k: float, period: float, delay_steps: int) -> float:
    """The factor by which both gains may grow before the sampled loop loses stability.

    The largest s with ρ(sλ, sk) < 1 (:func:`spectral_radius`), by bisection to rounding (0 if
    the loop is unstable already; capped at about 1e6).

    Args:
        lam: λ [1/s]; k: k [1/s] (times the mode spread, for joint-by-joint shaping).
        period: control period T [s].
        delay_steps: 0 or 1 (see :func:`sampled_error_matrix`).

    Returns:
        s [1].
    """
    if spectral_radius(lam, k, period, delay_steps) >= 1.0:
        return 0.0
    lo, hi = 1.0, 2.0
    while spectral_radius(hi * lam, hi * k, period, delay_steps) < 1.0 and hi < 1e6:
        lo, hi = hi, 2.0 * hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if spectral_radius(mid * lam, mid * k, period, delay_steps) < 1.0:
            lo = mid
        else:
            hi = mid
    return lo


def parameter_scales(pi: np.ndarray, floors: tuple[float, float, float] = (0.05, 2e-3, 2e-5)) -> np.ndarray:
    """Typical size of each inertial parameter, for scaling adaptation gains.

    ``max(|π_j|, floor)`` with the floor per kind of parameter: mass [kg], first moment
    m·c [kg·m], rotational inertia [kg·m²] (Pinocchio's order, 10 per body).
    """
    pi = np.asarray(pi, dtype=np.float64)
    kinds = np.tile(np.array([0, 1, 1, 1, 2, 2, 2, 2, 2, 2]), pi.size // 10)
    return np.maximum(np.abs(pi), np.asarray(floors)[kinds])


class AdaptationGains(NamedTuple):
    """Diagonal adaptation gains (Γ of thesis eq. 57).

    Attributes:
        inertial: (10·nb,) Γ of the inertial parameters.
        friction: (2·nv,) Γ of the viscous and Coulomb weights.
        capped: fraction of the gains lowered by the adaptation-speed cap.
    """

    inertial: np.ndarray
    friction: np.ndarray
    capped: float


def adaptation_gains(
    model: pin.Model,
    pi_reference: np.ndarray,
    gamma: float,
    gamma_friction: float,
    friction_scale: tuple[float, float],
    kv: float,
    adaptation_time: float,
    n_samples: int = 32,
    seed: int = 0,
    damping_gain: np.ndarray | None = None,
) -> AdaptationGains:
    """Γ = γ diag(s²) per parameter, capped so that no adaptation loop is faster than τ_a.

    With the filtered error quasi-static (``K_v r ≈ φᵀ W̃``, ``K_v = k M``), the weight error of
    parameter j decays at the rate ``Γ_j Σ_i Y_ij² / (k M_ii)``.  On the youBot's wrist
    (``M₅₅ ≈ 2e-4 kg·m²``) a gain sized for the shoulder makes that rate 1e3–1e4 1/s, faster than a
    1 ms sampled loop can follow: the weights then oscillate and the joint bursts.  So each
    Γ_j is capped at ``1 / (τ_a c_j)``, ``c_j = max Σ_i Y_ij² / K_ii`` (``K_ii = k M_ii + g_i`` the
    diagonal of K_v, ``g`` its damping part, :mod:`control.core.arm_gains`) over random states inside the
    limits with |q̇| ≤ the velocity limit and |q̈_r| ≤ 10 rad/s² (the regressor with the model's
    velocity limits), friction columns with φ ≤ (v_max, 1).  Γ stays constant (the Lyapunov
    function of thesis eq. 52 keeps a constant Γ⁻¹).

    Args:
        model: the model whose inertia (M_ii) sets the cap.
        pi_reference: parameters whose sizes s scale Γ (:func:`parameter_scales`).
        gamma, gamma_friction: γ of the inertial parameters and of the friction weights.
        friction_scale: sizes (viscous [N·m·s/rad], Coulomb [N·m]) of the friction weights: two
            numbers, or one per weight, a (2, nv) or flat (2·nv,) array (the viscous ones first).
        kv: k of K_v = k M̂ [1/s].
        adaptation_time: τ_a [s], the fastest allowed weight time constant (≫ the period).
        damping_gain: (nv,) damping part g of K_v = k M̂ + diag(g) [N·m·s/rad] (None: 0).
    """
    rng = np.random.default_rng(seed)
    model = as_model(model)
    data = model.createData()
    lo = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    vmax = np.minimum(model.velocityLimit, 2.0)
    c_inert = np.zeros(10 * (model.njoints - 1))
    k_min = np.full(model.nv, np.inf)
    g = np.zeros(model.nv) if damping_gain is None else np.asarray(damping_gain, dtype=np.float64)
    for _ in range(n_samples):
        q = pin.normalize(model, rng.uniform(lo, hi))  # continuous joints: a unit (cos, sin)
        dq, dq_r = rng.uniform(-vmax, vmax, (2, model.nv))
        ddq_r = rng.uniform(-10.0, 10.0, model.nv)
        Kii = kv * np.diag(pin.crba(model, data, q)) + g  # the diagonal of K_v [N·m·s/rad]
        k_min = np.minimum(k_min, Kii)
        Y = dynamics.slotine_li_regressor(model, data, q, dq, dq_r, ddq_r)
        c_inert = np.maximum(c_inert, (Y * Y / Kii[:, None]).sum(axis=0))
    s = parameter_scales(pi_reference)
    cap = 1.0 / (adaptation_time * np.maximum(c_inert, 1e-300))
    g_inert = np.minimum(gamma * s * s, cap)
    fs = np.asarray(friction_scale, dtype=np.float64)
    s_f = (np.repeat(fs, model.nv) if fs.shape == (2,) else fs.reshape(-1)).copy()
    phi_f = np.concatenate([vmax, np.ones(model.nv)])
    cap_f = np.tile(k_min, 2) / (adaptation_time * phi_f * phi_f)
    g_fric = np.minimum(gamma_friction * s_f * s_f, cap_f)
    capped = float(np.mean(np.r_[g_inert < gamma * s * s, g_fric < gamma_friction * s_f * s_f]))
    return AdaptationGains(g_inert, g_fric, capped)
