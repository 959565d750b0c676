"""Feedback gains from the arm in hand: its inertia, friction, limits and control period.

:func:`control.core.gains.design_gains` shapes the feedback by the inertia, ``K_v = k M̂(q)``,
which makes every mode of a frictionless arm obey the same error dynamics.  A real joint also has
viscous friction ``D`` (the model's ``damping`` [N·m·s/rad]), and on a light distal joint it
dominates: xArm7's last joint has ``M₇₇ ≈ 1.4e-4 kg·m²`` and ``d = 2 N·m·s/rad``, a time constant
``M/d ≈ 0.07 ms``, far below a 1 ms period.  The error dynamics of the controller of thesis
eq. (49) on such a plant (q̈_r = q̈_d + λė through the inertia, the friction feed-forward on
q̇_d, so the plant's ``D`` acts on ė),

.. math::

    M \\ddot e + (K_v + \\lambda M + D)\\,\\dot e + \\lambda K_v\\, e = 0,

have, with ``K_v = k M`` and ``D ≫ k M``, a slow pole near ``λ k M / D`` (1.6 rad/s for that
joint at ω = 150 rad/s): the position error is hardly corrected.  The damping part of the feedback

.. math::

    K_v = k \\hat M(q) + c\\, \\hat D, \\qquad c = \\text{damping\\_shaping} \\ (0.25)

moves the slow pole to about ``λ c / (1 + c)`` (ω/5 for c = 0.25, ζ = 1) on such joints and leaves
the inertia-dominated ones unchanged.  ``c`` must stay well below 1 because the sampled loop
feeds back the measured velocity: a joint whose velocity settles within one period sees the
velocity feedback as ``u_k ≈ −(K_v / D) u_{k−1}`` (``u_{k−2}`` with one period of delay), which
oscillates for ``K_v / D ≥ 1`` — and ``D`` is the *real* friction, which the model only
estimates.  With ``c = 0.25`` the loop stays stable for a real viscous friction down to half the
model's (``K_v / D ≈ 0.5``); :func:`arm_gains` checks it exactly over :data:`FRICTION_RANGE`
(``robust_spectral_radius``).  With ``c = 0.5`` a model that overstates the friction twice
would already be unstable.

The bandwidth follows from the period (:func:`default_bandwidth`): the largest ω up to
:data:`BANDWIDTH_CEILING` whose sampled double-integrator mode keeps a gain margin of
:data:`MARGIN` with the torque applied one period late.  :func:`arm_gains` then evaluates the
whole sampled loop exactly (the zero-order hold of ``M s² + D s`` at sampled poses, all joints
coupled) and reports its spectral radius and gain margin.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import scipy.linalg

from control.core.gains import GainDesign, design_gains, gain_margin, split_bandwidth
from youbot_model import dynamics
from youbot_model.exceptions import OptionError
from youbot_model.models import as_model
from youbot_model.validation import as_positive, is_real

__all__ = [
    "BANDWIDTH_CEILING",
    "DAMPING_SHAPING",
    "FRICTION_RANGE",
    "MARGIN",
    "ArmGains",
    "arm_gains",
    "default_bandwidth",
    "sampled_arm_matrices",
    "sampled_closed_loop",
]

#: ω [rad/s] of a 1 ms loop, and the most :func:`default_bandwidth` gives at any period.
BANDWIDTH_CEILING = 150.0
#: Gain margin :func:`default_bandwidth` keeps with the torque one period late.
MARGIN = 2.0
#: c of the damping part ``c D̂`` of K_v (dimensionless; < 1, see the module docstring).
DAMPING_SHAPING = 0.25
#: Real viscous friction as multiples of the model's over which ``robust_spectral_radius`` is taken.
FRICTION_RANGE = (0.5, 1.0, 2.0)


def default_bandwidth(period: float, margin: float = MARGIN, ceiling: float = BANDWIDTH_CEILING) -> float:
    """The largest ω ≤ ``ceiling`` whose sampled mode keeps ``margin`` with one period of delay.

    For the double integrator under zero-order hold the margin depends on ωT only, so the
    result is ``min(ceiling, x / T)`` with x the ωT of gain margin ``margin``
    (:func:`control.core.gains.gain_margin`, ζ = 1).

    Args:
        period: control period T [s].
        margin: required gain margin (> 1).
        ceiling: the largest bandwidth returned [rad/s].

    Returns:
        ω [rad/s].
    """
    T = as_positive(period, "period", "s", upper=0.1)
    if not (math.isfinite(margin) and margin > 1.0):
        raise OptionError(f"margin: expected a gain margin > 1, got {margin!r}")
    lam, k = split_bandwidth(0.01 / T, 1.0)  # ωT = 0.01: 0.01 × its margin is the largest stable ωT
    x = 0.01 * gain_margin(lam, k, T, 1) / margin
    return min(float(as_positive(ceiling, "ceiling", "rad/s")), x / T)


def sampled_arm_matrices(M: np.ndarray, D: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of ``M ẍ + D ẋ = u`` (state ``[x, ẋ]``).

    Args:
        M: (n, n) inertia [kg·m²]; D: (n,) viscous coefficients [N·m·s/rad]; period: T [s].

    Returns:
        ``(A_d, B_d)``: (2n, 2n) and (2n, n), ``z_{k+1} = A_d z_k + B_d u_k`` for u held over T.
    """
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.zeros((3 * n, 3 * n))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, n:2 * n] = -Minv * np.asarray(D)[None, :]
    A[n:2 * n, 2 * n:] = Minv
    E = scipy.linalg.expm(A * period)
    return E[:2 * n, :2 * n], E[:2 * n, 2 * n:]


def sampled_closed_loop(Ad: np.ndarray, Bd: np.ndarray, M: np.ndarray, Kv: np.ndarray, lam: float,
                        delay: int) -> np.ndarray:  # fmt: skip
    """The sampled closed loop (state matrix) of the error x = q − q_d [rad] with the feedback
    ``u = −λ M ẋ − K_v (λ x + ẋ)`` [N·m] (the λė of q̈_r through the exact inertia, thesis eq. (49),
    plus K_v r), applied at once (``delay`` 0; state [x, ẋ]) or one period late (1; state
    [x, ẋ, u held]).

    Args:
        Ad, Bd: :func:`sampled_arm_matrices` of the plant; M: (n, n) inertia [kg·m²];
        Kv: (n, n) K_v [N·m·s/rad]; lam: λ [1/s]; delay: 0 or 1.
    """
    n = Kv.shape[0]
    F = np.hstack([lam * Kv, Kv + lam * M])
    if delay == 0:
        return Ad - Bd @ F
    return np.block([[Ad, Bd], [-F, np.zeros((n, n))]])


def _radius(A: np.ndarray) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


class ArmGains(NamedTuple):
    """Result of :func:`arm_gains`: the feedback of thesis eqs. (43), (49) for one arm.

    Attributes:
        design: the inertia-shaped design (:class:`~control.core.gains.GainDesign`): λ [1/s],
            k [1/s], its double-integrator margin.
        damping_gain: (nv,) diagonal ``c D̂`` [N·m·s/rad] added to ``k M̂(q)`` in K_v.
        spectral_radius: of the exact sampled loop of the whole arm (worst sampled pose, with
            ``design.delay_steps``); < 1: stable.
        gain_margin: the factor by which the bandwidth may grow (k, λ scaled, ``c D̂`` kept)
            before that loop loses stability (worst pose).
        robust_spectral_radius: the worst spectral radius with the real viscous friction at each
            multiple of :data:`FRICTION_RANGE` of the model's (the feedback unchanged).
        poses: configurations [rad] (nq) the analysis sampled, one per row.
    """

    design: GainDesign
    damping_gain: np.ndarray
    spectral_radius: float
    gain_margin: float
    robust_spectral_radius: float
    poses: np.ndarray

    @property
    def stable(self) -> bool:
        """True when the sampled loop of the arm is asymptotically stable at every sampled pose,
        also with the real friction anywhere in :data:`FRICTION_RANGE` of the model's."""
        return self.spectral_radius < 1.0 and self.robust_spectral_radius < 1.0

    def feedback(self, M_hat: np.ndarray) -> np.ndarray:
        """K_v = k M̂ + diag(c D̂) [N·m·s/rad] for the inertia ``M_hat`` [kg·m²] at a pose."""
        Kv = self.design.kv * M_hat
        Kv[np.diag_indices_from(Kv)] += self.damping_gain
        return Kv


def arm_gains(
    model: object,
    period: float = 1e-3,
    bandwidth: float | None = None,
    zeta: float = 1.0,
    delay_steps: int = 1,
    damping_shaping: float = DAMPING_SHAPING,
    n_poses: int = 8,
    seed: int = 0,
) -> ArmGains:
    """Λ, K_v for the arm ``model`` and the control period, with the exact sampled margin.

    Args:
        model: the controller's model (its inertia and ``damping`` are the belief the feedback is
            shaped with); a ``pinocchio.Model`` or ``RobotWrapper``.
        period: control period T [s].
        bandwidth: ω [rad/s]; None: :func:`default_bandwidth` of the period.
        zeta: damping ratio (≥ 1).
        delay_steps: 0 or 1, the torque applied at once or one period late in the analysis.
        damping_shaping: c ∈ [0, 1) of the damping part ``c D̂`` of K_v.
        n_poses: configurations sampled inside the limits (the first is the neutral one).
        seed: of the sampled poses.

    Returns:
        :class:`ArmGains`.

    Raises:
        OptionError: a bad period, bandwidth, ζ, delay, or ``damping_shaping`` outside [0, 1).
    """
    m: pin.Model = as_model(model)
    w = default_bandwidth(period) if bandwidth is None else bandwidth
    design = design_gains(w, zeta, period, delay_steps=delay_steps)
    c = damping_shaping
    if not (is_real(c) and 0.0 <= c < 1.0):
        raise OptionError(f"damping_shaping: expected a number in [0, 1), got {damping_shaping!r}")
    D = np.maximum(np.asarray(m.damping, dtype=np.float64), 0.0)
    kd = c * D
    poses = _poses(m, n_poses, seed)
    data = m.createData()
    T, lam, k = design.period, design.lam, design.kv
    worst, margin, robust = 0.0, math.inf, 0.0
    for q in poses:
        M = dynamics.symmetrised(pin.crba(m, data, q))
        Ad, Bd = sampled_arm_matrices(M, D, T)
        Kv = k * M + np.diag(kd)
        worst = max(worst, _radius(sampled_closed_loop(Ad, Bd, M, Kv, lam, delay_steps)))
        margin = min(margin, _arm_margin(Ad, Bd, M, kd, lam, k, delay_steps))
        for f in FRICTION_RANGE:
            Ad_f, Bd_f = (Ad, Bd) if f == 1.0 else sampled_arm_matrices(M, f * D, T)
            robust = max(robust, _radius(sampled_closed_loop(Ad_f, Bd_f, M, Kv, lam, delay_steps)))
    return ArmGains(design, kd, worst, margin, robust, poses)


def _poses(m: pin.Model, n: int, seed: int) -> np.ndarray:
    """``n`` configurations: the neutral one, then uniform inside the limits (clipped at ±π)."""
    rng = np.random.default_rng(seed)
    rows = [pin.neutral(m)]
    lo = np.clip(m.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(m.upperPositionLimit, -np.pi, np.pi)
    for _ in range(max(0, int(n) - 1)):
        q = rng.uniform(lo, hi)
        rows.append(pin.normalize(m, q))  # continuous joints: a unit (cos, sin)
    return np.array(rows)


def _arm_margin(Ad, Bd, M, kd, lam, k, delay) -> float:
    """The largest s with a stable loop for λ → sλ, K_v → s k M + diag(kd) (bisection)."""
    def stable(s: float) -> bool:
        Kv = s * k * M + np.diag(kd)
        return _radius(sampled_closed_loop(Ad, Bd, M, Kv, s * lam, delay)) < 1.0

    if not stable(1.0):
        return 0.0
    lo, hi = 1.0, 2.0
    while stable(hi) and hi < 1e4:
        lo, hi = hi, 2.0 * hi
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo
