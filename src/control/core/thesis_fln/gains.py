"""Adaptation gains F of the functional-link network (thesis eq. (57)), one per weight.

The thesis adapts each subnet with ``Ŵ̇ = F φ rᵀ`` (eq. (57), F positive definite).  The
Lyapunov argument of eqs. (52)–(58) holds column by column: with a diagonal ``F_i`` for the
weights of joint ``i``, ``L = ½ rᵀ M r + ½ Σ_i W̃_iᵀ F_i⁻¹ W̃_i`` has the same derivative.  So the
gain is a table ``F[b, i] > 0`` over the weights (basis function b, joint i), and it is sized as
the toolkit's regressor law sizes Γ (:func:`control.core.gains.adaptation_gains`):

.. math::

    F_{bi} = \\min\\Big(\\gamma\\, s_{bi}^2,\\ \\frac{1}{\\tau_a c_{bi}}\\Big), \\qquad
    c_{bi} = \\max_{x} \\frac{\\phi_b(x)^2}{K_{ii}(q)},

with ``s_bi`` the size of the weight (:meth:`~control.core.thesis_fln.bases.Bases.weight_scales`:
how far it moves when every inertial parameter is off by its size,
:func:`control.core.gains.parameter_scales`), and the cap: with ``K_v r ≈ φᵀW̃`` quasi-static, the
error of weight ``(b, i)`` decays at ``F_bi φ_b² / K_ii``, which must stay below ``1/τ_a``
(``K_ii = k M̂_ii + c D̂_i`` the diagonal of K_v, :mod:`control.core.arm_gains`).  The cap is per
weight: it bounds each weight's own rate, not joint i's error under all of its weights together,
which decays at ``Σ_b F_bi φ_b² / K_ii`` and can be several times ``1/τ_a`` (on the youBot arm, at
the default τ_a = 10 T, ``T Σ_b F_bi φ_b² / K_ii`` over the four subnets reached 0.5 on 200 random
states of the ranges below, against 0.1 per weight).  The maximum is
over random states inside the limits, ``|q̇|, |w| ≤`` the velocity limit (at most 2 rad/s) and
``|v| ≤ 10`` rad/s², as for the regressor law.  A weight that is zero for *every* parameter value
(a structural zero of the kinematics, ``s_bi = 0``) gets ``F = 0``: it stays zero.  Friction: the
viscous and Coulomb weights of joint i, ``γ_F s_F²`` capped the same way with ``φ ≤ (v_max, 1)``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from control.core.thesis_fln.bases import SUBNET_NAMES, Bases
from youbot_model import dynamics

__all__ = ["FLNGains", "fln_adaptation_gains"]


class FLNGains(NamedTuple):
    """Per-weight adaptation gains of the four subnets.

    Attributes:
        gains: ``{subnet: F}``, F of shape (n_basis, n) [weight unit² / (N·m·rad/s·s) ...: the
            unit that makes ``F φ r`` a weight rate].
        scales: ``{subnet: s}`` the weight sizes s (n_basis, n), unit of the weight.
        capped: fraction of the non-zero gains lowered by the adaptation-speed cap.
    """

    gains: dict[str, np.ndarray]
    scales: dict[str, np.ndarray]
    capped: float


def fln_adaptation_gains(
    bases: Bases,
    model: pin.Model,
    scales: dict[str, np.ndarray],
    gamma: float,
    gamma_friction: float,
    kv: float,
    damping_gain: np.ndarray,
    adaptation_time: float,
    n_samples: int = 32,
    seed: int = 0,
) -> FLNGains:
    """F per weight (module docstring).

    Args:
        bases: the arm's basis sets.
        model: the believed model (its inertia sets K_ii, its limits the sampled states).
        scales: the weight sizes per subnet (:meth:`Bases.weight_scales`).
        gamma, gamma_friction: γ of the inertia/Coriolis/gravity weights and of the friction ones.
        kv: k of K_v = k M̂ + diag(c D̂) [1/s]; damping_gain: (n,) c D̂ [N·m·s/rad].
        adaptation_time: τ_a [s], the fastest allowed weight time constant.
        n_samples, seed: the sampled states.
    """
    rng = np.random.default_rng(seed)
    data = model.createData()
    n = bases.n
    lo = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    vmax = np.minimum(model.velocityLimit, 2.0)
    c = {name: np.zeros((bases.counts[name], n)) for name in SUBNET_NAMES[:3]}
    k_min = np.full(n, np.inf)
    for _ in range(n_samples):
        q = rng.uniform(lo, hi)
        dq, w = rng.uniform(-vmax, vmax, (2, n))
        v = rng.uniform(-10.0, 10.0, n)
        Kii = kv * np.diag(dynamics.symmetrised(pin.crba(model, data, q))) + damping_gain
        k_min = np.minimum(k_min, Kii)
        phis = bases.phi(q, dq, v, w, dq, 1.0)[:3]
        for name, phi in zip(SUBNET_NAMES[:3], phis, strict=True):
            np.maximum(c[name], (phi * phi)[:, None] / Kii[None, :], out=c[name])
    gains, n_cap, n_all = {}, 0, 0
    for name in SUBNET_NAMES[:3]:
        s = scales[name]
        want = gamma * s * s
        cap = 1.0 / (adaptation_time * np.maximum(c[name], 1e-300))
        F = np.where(s > 0, np.minimum(want, cap), 0.0)
        gains[name] = F
        n_cap += int(np.count_nonzero((want > cap) & (s > 0)))
        n_all += int(np.count_nonzero(s > 0))
    s_f = scales["friction"]
    phi_f = np.concatenate([vmax, np.ones(n)])
    cap_f = k_min[None, :] / (adaptation_time * (phi_f * phi_f)[:, None])
    want_f = gamma_friction * s_f * s_f
    gains["friction"] = np.where(s_f > 0, np.minimum(want_f, cap_f), 0.0)
    n_cap += int(np.count_nonzero((want_f > cap_f) & (s_f > 0)))
    n_all += int(np.count_nonzero(s_f > 0))
    return FLNGains(gains, scales, n_cap / max(n_all, 1))
