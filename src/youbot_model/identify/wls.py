"""The weighted least-squares estimate of the base parameters and the friction, with standard errors.

:func:`weighted_least_squares` is the linear step of
:func:`~youbot_model.identify.fit.identify`:

The rows ``A = [Y_b, Y_F]`` (one per sample and joint) and the filtered torques ``y`` are solved
by ordinary least squares first; the residual of each joint gives its noise level
``σ_j² = Σ_k r_kj² / (N − p/n)`` (N samples, p = rank + the friction model's coefficients, n
joints; a stiction-aware fit counts only the joint's rows outside its stick band); the rows of
joint ``j`` are weighted by ``1/σ_j`` and solved again (``iterations`` times, default 1; the
columns are scaled to unit norm for the solve, ``numpy.linalg.lstsq``).  With ``W = diag(1/σ_j)``
the weights of the last solve, ``Ã = W A`` and ``r̃ = W (y − A θ̂)``, the covariance and the
standard errors are::

    cov θ̂ = s² (ÃᵀÃ)⁻¹,   s² = ‖r̃‖² / (N n − p),   se_i = √(cov θ̂)_ii

(``s² ≈ 1`` after the re-weighting).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from youbot_model.exceptions import LogError

__all__ = ["WLSFit", "masked_rms", "weighted_least_squares"]


def masked_rms(R: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Per-joint RMS (n,) of residuals ``R`` (N, n) over the samples of ``mask`` (N, n) [units of
    ``R``]; 0 for a joint without a sample."""
    return np.sqrt(np.sum(np.where(mask, R * R, 0.0), axis=0) / np.maximum(mask.sum(axis=0), 1))


def _per_joint(r: np.ndarray, n: int, dof: float, mask: np.ndarray) -> np.ndarray:
    """Per-joint residual standard deviation from stacked residuals (N n,) over the rows of
    ``mask`` (N n,)."""
    R, M = r.reshape(-1, n), mask.reshape(-1, n)
    count = M.sum(axis=0)
    return np.sqrt(np.sum(np.where(M, R * R, 0.0), axis=0) / np.maximum(count - dof, 1.0))


class WLSFit(NamedTuple):
    """The weighted least-squares estimate (module docstring).

    Attributes:
        theta: the estimate θ̂ (p,) [units of the regressor's parameters: base parameters in kg,
            kg·m, kg·m², then d [N·m·s/rad] and f [N·m]].
        stderr: its standard errors (p,) [same units].
        sigma: per-joint noise level σ_j (n,) [N·m] of the last weights.
        weights: the row weights of the last solve, ``1/σ_j`` per row (N n,) [1/(N·m)].
        s2: the variance factor ``s²`` of the weighted residual [1] (≈ 1 after re-weighting).
        condition: condition number of the weighted, column-scaled regressor [1].
    """

    theta: np.ndarray
    stderr: np.ndarray
    sigma: np.ndarray
    weights: np.ndarray
    s2: float
    condition: float


def weighted_least_squares(A: np.ndarray, y: np.ndarray, n: int, iterations: int, where: str,
                           mask: np.ndarray | None = None) -> WLSFit:  # fmt: skip
    """OLS, then ``iterations`` re-weighted solves (module docstring).

    Args:
        A: the stacked regressor (N n, p), rows sample by sample, joint by joint.
        y: the stacked torques (N n,) [N·m].
        n: number of joints.
        iterations: re-weightings after the OLS solve (>= 0).
        where: the log's source, for the messages.
        mask: the rows (N n,) the fit uses (None: all); the others get weight 0 (a
            stiction-aware fit's stuck rows, :mod:`~youbot_model.identify.friction`).

    Raises:
        LogError: the log does not excite every column (a zero column or rank < p).
    """
    p = A.shape[1]
    mask = np.ones(A.shape[0], bool) if mask is None else np.asarray(mask, bool)
    A = A * mask[:, None]
    col = np.linalg.norm(A, axis=0)
    if np.any(col == 0.0):
        raise LogError(f"the log does not excite regressor column(s) {np.flatnonzero(col == 0.0).tolist()}: "
                       "no torque depends on them", where)  # fmt: skip
    w = mask.astype(float)
    floor = 1e-15 * max(1.0, float(np.abs(y).max()))
    for it in range(iterations + 1):
        Aw = A * w[:, None] / col[None, :]
        z, _, rank, sv = np.linalg.lstsq(Aw, y * w, rcond=None)
        if rank < p:
            cond = sv[0] / sv[-1]
            raise LogError(f"the log does not excite the base parameters: the regressor has rank "
                           f"{rank} < {p} (condition {cond:.3g}); use an exciting trajectory",
                           where)  # fmt: skip
        theta = z / col
        sigma = np.maximum(_per_joint(y - A @ theta, n, p / n, mask), floor)
        if it < iterations:
            w = np.tile(1.0 / sigma, A.shape[0] // n) * mask
    rw = (y - A @ theta) * w
    s2 = float(rw @ rw) / max(int(mask.sum()) - p, 1)
    _, sv, Vt = np.linalg.svd(Aw, full_matrices=False)  # cov of z = s² (AwᵀAw)⁻¹
    se = np.sqrt(s2 * np.sum((Vt / sv[:, None]) ** 2, axis=0)) / col
    return WLSFit(theta, se, sigma, w, s2, float(sv[0] / sv[-1]))
