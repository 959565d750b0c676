"""The linear sampled-loop theory the fault bounds rest on.

One joint-space mode with the designed gains follows ë + (λ+k) ė + λk e = d with the torque held
over a period T (:func:`control.core.gains.sampled_error_matrix`), which the inertia-shaped
feedback K_v = k M̂ gives every joint with a correct model.  :func:`sampled_loop` computes that
mode's figures: ``g``, the error's response to a unit acceleration disturbance d held over one
period, its ℓ1 norm ``‖g‖₁`` (a bound on the error under any |d| ≤ 1 rad/s²) and its ℓ2 norm
``‖g‖₂`` (the error's standard deviation under unit white d), and the peaks of the free
responses.  :func:`noise_propagation` runs measurement noise through the *coupled* loop of a
wrong model, P = M⁻¹M̂ frozen along a reference.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from control.core.arm_gains import sampled_arm_matrices
from control.core.gains import sampled_error_matrix
from youbot_model.dynamics import symmetrised

__all__ = ["Loop", "noise_propagation", "sampled_loop"]


class Loop(NamedTuple):
    """The sampled error dynamics of one mode (see the module docstring).

    Attributes:
        lam, k: the gains Λ = λI [1/s], K_v = k M̂ [1/s]; a = λ + k, b = λk.
        period: T [s]; delay: torque applied this many periods late (0, 1).
        g: the error [rad] per unit acceleration [rad/s²] held over period 0, at periods 0, 1, ...
        l1, l2: ‖g‖₁, ‖g‖₂ [rad per rad/s²].
        peak_e: max over time of the free error from e(0) = 1 (ė(0) = 0) [rad per rad].
        peak_v: max of the free error from ė(0) = 1 rad/s (e(0) = 0) [rad per rad/s].
        spectral_radius: of the sampled loop (< 1: stable).
    """

    lam: float
    k: float
    period: float
    delay: int
    g: np.ndarray
    l1: float
    l2: float
    peak_e: float
    peak_v: float
    spectral_radius: float


def sampled_loop(lam: float, k: float, period: float, delay: int = 0) -> Loop:
    """:class:`Loop` of gains ``lam``, ``k`` [1/s] at ``period`` [s] (``delay`` 0 or 1 periods)."""
    A = sampled_error_matrix(lam, k, period, delay)
    rho = float(np.abs(np.linalg.eigvals(A)).max())
    if rho >= 1.0:
        return Loop(lam, k, period, delay, np.full(1, np.inf), math.inf, math.inf, math.inf, math.inf, rho)
    T = period
    n = A.shape[0]
    steps = int(min(2e6, math.ceil(math.log(1e-12) / math.log(rho)) + 10))
    B = np.zeros(n)
    B[:2] = T * T / 2, T

    def run(x: np.ndarray) -> np.ndarray:
        out = np.empty(steps)
        for j in range(steps):
            out[j] = x[0]
            x = A @ x
        return out

    g = np.concatenate([[0.0], run(B)])
    x_e, x_v = np.zeros(n), np.zeros(n)
    x_e[0], x_v[1] = 1.0, 1.0
    if delay:  # the held input of the delayed loop starts as the feedback of the initial state
        x_e[2], x_v[2] = -lam * k, -(lam + k)
    return Loop(lam, k, period, delay, g, float(np.abs(g).sum()), float(np.sqrt(g @ g)),
                float(np.abs(run(x_e)).max()), float(np.abs(run(x_v)).max()), rho)  # fmt: skip


def noise_propagation(truth: pin.Model, believed: pin.Model, Q: np.ndarray, lam: float, k: float,
                      period: float, sigma_q: float, sigma_dq: float, every: int = 20,
                      damping_gain: np.ndarray | None = None
                      ) -> tuple[np.ndarray, np.ndarray, float]:  # fmt: skip
    """The feedback noise through the *coupled* sampled loop, frozen at each configuration of ``Q``.

    With K_v = k M̂ the feedback is M̂ (b e_m + a ė_m) (a = λ + k, b = λk; the λė of q̈_r goes through
    the same M̂), e_m = e − n_q, ė_m = ė − n_q̇; the true arm accelerates by M⁻¹ of it, so with
    P = M⁻¹M̂ the sampled error x = (e, ė) ∈ R²ⁿ follows (torque held over T)

        x⁺ = A x + B n,   A = Φ − Γ P [b I, a I],   B = Γ P [b I, a I],   n = (n_q, n_q̇),

    Φ = [[I, T I], [0, I]], Γ = [T²/2 I; T I].  Independent white noise on every joint, σ_q and σ_q̇,
    gives the stationary covariance X = A X Aᵀ + B W Bᵀ (W = diag(σ_q² I, σ_q̇² I)); a bounded
    |n_q| ≤ 1 the ℓ1 norm of the impulse response from n_q to e.  With P = I both reduce to the one
    decoupled mode of :func:`sampled_loop` (σ_e = ‖g‖₂·√((b σ_q)² + (a σ_q̇)²), λk‖g‖₁).

    With the damping part of the feedback (``damping_gain`` g: K_v = k M̂ + diag(g),
    :mod:`control.core.arm_gains`) the feedback torque is F x_m, F = [b M̂ + λ G_d, a M̂ + G_d]
    (G_d = diag g), and the true arm with its viscous friction D (``truth.damping``) is discretised
    exactly (:func:`control.core.arm_gains.sampled_arm_matrices`): A = A_d − B_d F, B = B_d F.
    With g = 0 and D = 0 this is the formula above.

    Returns:
        (nv,) σ_e per joint [rad] (max over ``Q[::every]``), (nv,) ℓ1 gain per joint from a bounded
        position error on every joint [rad per rad], and the largest spectral radius of A (≥ 1:
        the coupled loop is unstable somewhere, no bound).
    """
    from scipy.linalg import solve_discrete_lyapunov

    n = truth.nv
    a, b = lam + k, lam * k
    Gd = np.diag(np.zeros(n) if damping_gain is None else np.asarray(damping_gain, dtype=np.float64))
    D = np.maximum(np.asarray(truth.damping, dtype=np.float64), 0.0)
    W = np.diag(np.r_[np.full(n, sigma_q**2), np.full(n, sigma_dq**2)])
    d0, d1 = truth.createData(), believed.createData()
    sigma, l1, rho = np.zeros(n), np.zeros(n), 0.0
    for q in Q[::every]:
        M, M_hat = symmetrised(pin.crba(truth, d0, q)), symmetrised(pin.crba(believed, d1, q))
        Ad, Bd = sampled_arm_matrices(M, D, period)
        F = np.hstack([b * M_hat + lam * Gd, a * M_hat + Gd])
        A = Ad - Bd @ F
        r = float(np.abs(np.linalg.eigvals(A)).max())
        rho = max(rho, r)
        if r >= 1.0:
            continue
        B = Bd @ F
        X = solve_discrete_lyapunov(A, B @ W @ B.T)
        sigma = np.maximum(sigma, np.sqrt(np.diag(X)[:n]))
        x, acc = Bd @ F[:, :n], np.zeros((n, n))  # the response to a unit n_q on each joint
        for _ in range(math.ceil(math.log(1e-12) / math.log(r)) + 10):
            acc += np.abs(x[:n])
            x = A @ x
        l1 = np.maximum(l1, acc.sum(axis=1))
    return sigma, l1, rho
