"""The damped least squares of the Jacobian guidance, and its joint-limit handling.

Singularity robustness: damped least squares ``J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹`` (or the equal
``(JᵀJ + λ²I)⁻¹Jᵀ`` when the task has more rows than solved joints, e.g. the 6-D task of the
5-joint arm, where ``JJᵀ`` is always singular), with the damping of Nakamura and Hanafusa
(1986) as refined by Maciejewski and Klein (1988)::

    λ² = 0                          if σ_min ≥ ε
    λ² = λ_max² (1 − (σ_min/ε)²)     otherwise

σ_min is the smallest of the ``min(k, n)`` singular values of the k × n weighted task
Jacobian (a 6 × 5 Jacobian has 5; its structural rank deficiency is not a singularity).
Defaults (:class:`~control.core.guidance_results.Damping`): ε = 0.02, λ_max = 0.04.  The
computation is one symmetric eigenvalue solve of the smaller Gram matrix ``G`` (5 × 5 for the
arm; LAPACK ``dsyev``, no SVD) and one Cholesky solve (``dposv``) of ``G + λ²I`` with the three
right-hand sides at once.  Through ``G`` the squared singular values are exact to rounding
of ``‖J‖²``, so σ_min is resolved down to ~1e-8 (below that it reads ~1e-8, which only matters
for the report, not for the damping, ε ≫ 1e-8).

Joint limits (``limits=``): the predicted position ``q + e_θ + q̇_d h`` (horizon ``h``) of each
solved joint is compared with its limits less a margin.  A joint that would leave them is
reported (``JOINT_LIMIT``, :attr:`~control.core.guidance_results.GuidanceResult.limited`) and,
with ``"clamp"``, its desired position is clipped into the band and its outward desired velocity
and acceleration are zeroed; with ``"redirect"`` the least-squares problem is solved again
without that joint's column (the other joints take over the task) and the joint is held
(``e_θ`` back into the band, ``q̇_d = q̈_d = 0``); ``"off"`` does nothing.

References: Nakamura, Y. and Hanafusa, H. (1986), "Inverse kinematic solutions with singularity
robustness for robot manipulator control", J. Dyn. Sys. Meas. Control 108;
Maciejewski, A. A. and Klein, C. A. (1988), "Numerical filtering for the operation of robotic
manipulators through kinematically singular configurations", J. Robotic Systems 5(6).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from control.core.guidance_results import Damping

__all__ = ["clamp_into_limits", "damped_least_squares", "predicted_outside", "redirect_around_limits"]

_dsyev, _dposv = lapack.dsyev, lapack.dposv


def damped_least_squares(J: np.ndarray, B: np.ndarray,
                         damping: Damping) -> tuple[np.ndarray, float, float, float]:  # fmt: skip
    """``X = J⁺ B`` (module docstring) for a k × n Jacobian ``J`` and k × c right-hand sides ``B``.

    Args:
        J: the (weighted) task Jacobian (k, n), float64.
        B: the right-hand sides (k, c), float64, e.g. ``[x_d − x, ẋ_d, ẍ_d − J̇q̇]`` [m, rad, ...].
        damping: ε and λ_max [same unit as σ].

    Returns:
        ``(X (n, c), σ_min, λ, √det G)``: the damped solution, the smallest singular value of
        ``J``, the damping used (0 when σ_min ≥ ε) and the product of the ``min(k, n)``
        singular values.
    """
    k, n = J.shape
    tall = k > n
    G = J.T.dot(J) if tall else J.dot(J.T)
    ev = _dsyev(G, 0)[0].tolist()  # compute_v=0 (positional: cheaper to parse)
    sigma = math.sqrt(ev[0]) if ev[0] > 0.0 else 0.0
    det = 1.0
    for x in ev:
        det *= x
    manip = math.sqrt(det) if det > 0.0 else 0.0
    eps, lmax = damping
    lam2 = 0.0 if sigma >= eps else lmax * lmax * (1.0 - (sigma / eps) ** 2)
    if lam2 > 0.0:
        G.flat[:: G.shape[0] + 1] += lam2
    rhs = J.T.dot(B) if tall else B
    _, Y, info = _dposv(G, rhs)
    if info != 0:  # numerically singular despite the test above (σ_min at rounding level)
        lam2 += lmax * lmax
        G.flat[:: G.shape[0] + 1] += lmax * lmax
        _, Y, info = _dposv(G, rhs)
    X = Y if tall else J.T.dot(Y)
    return X, sigma, math.sqrt(lam2), manip


def predicted_outside(q: np.ndarray, X: np.ndarray, lo: list[float], hi: list[float],
                      horizon: float) -> dict[int, float]:  # fmt: skip
    """The joints whose predicted position ``q + e_θ + q̇_d h`` leaves the band ``[lo, hi]``.

    Args:
        q: joint positions (n,) [rad, m].
        X: ``[e_θ, q̇_d, q̈_d]`` (n, 3) [rad, rad/s, rad/s²].
        lo, hi: the band (the limits less the margin) [rad, m], as lists.
        horizon: h [s].

    Returns:
        ``{joint index: +1.0 above the band, −1.0 below}``.
    """
    out = {}
    rows = zip(q.tolist(), X.tolist(), lo, hi, strict=True)
    for j, (qj, (ej, vj, *_), lo_j, hi_j) in enumerate(rows):
        x = qj + ej + vj * horizon
        if x > hi_j:
            out[j] = 1.0
        elif x < lo_j:
            out[j] = -1.0
    return out


def clamp_into_limits(q: np.ndarray, X: np.ndarray, out: dict[int, float], lo: list[float],
                      hi: list[float]) -> None:  # fmt: skip
    """``limits="clamp"``, in place on ``X = [e_θ, q̇_d, q̈_d]``: each joint of ``out``
    (:func:`predicted_outside`) has its desired position clipped into ``[lo, hi]`` and its
    outward desired velocity and acceleration zeroed."""
    for j, s in out.items():
        X[j, 0] = min(max(q[j] + X[j, 0], lo[j]), hi[j]) - q[j]
        if s * X[j, 1] > 0.0:
            X[j, 1] = 0.0
        if s * X[j, 2] > 0.0:
            X[j, 2] = 0.0


def redirect_around_limits(q: np.ndarray, J: np.ndarray, B: np.ndarray, out: dict[int, float],
                           lo: list[float], hi: list[float], horizon: float,
                           damping: Damping) -> np.ndarray:  # fmt: skip
    """``limits="redirect"``: ``X = [e_θ, q̇_d, q̈_d]`` (n, 3) solved again without the columns
    of the limited joints until no further joint is predicted out (``out`` is updated in
    place); the limited joints are held (back into the band, no motion).

    Args:
        q: joint positions (n,) [rad, m]; J, B: as :func:`damped_least_squares`.
        out: the joints predicted out (:func:`predicted_outside`), updated.
        lo, hi, horizon: as :func:`predicted_outside`.
        damping: as :func:`damped_least_squares`.
    """
    n = len(q)
    X = np.zeros((n, 3))
    for _ in range(n):
        keep = [j for j in range(n) if j not in out]
        X[:] = 0.0
        if keep:
            X[keep] = damped_least_squares(J[:, keep], B, damping)[0]
        new = {}
        for j in keep:
            x = q[j] + X[j, 0] + X[j, 1] * horizon
            if x > hi[j] or x < lo[j]:
                new[j] = 1.0 if x > hi[j] else -1.0
        if not new:
            break
        out.update(new)
    for j in out:
        X[j] = (min(max(q[j], lo[j]), hi[j]) - q[j], 0.0, 0.0)
    return X
