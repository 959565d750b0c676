"""Base (identifiable) parameters of a model's joint torque regressor.

Not every inertial parameter changes the joint torques: some never appear (a body turning about
a vertical axis has no gravity torque from its mass), some only in fixed combinations.  The base
parameters ``π_b = K π`` are the combinations the torques determine (re-exported by
:mod:`youbot_model.dynamics`, whose parameter order, 10 per moving body, they use).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import scipy.linalg

from youbot_model.exceptions import OptionError, ShapeError
from youbot_model.validation import as_matrix, as_positive

__all__ = ["BaseParameters", "base_parameters", "base_regressor"]

_BETA_ZERO = 1e-12  # relative size below which a regrouping coefficient is a rounded zero


class BaseParameters(NamedTuple):
    """A base (identifiable) parameter set: ``π_b = regroup @ π``.

    Attributes:
        independent: ``(rank,)`` sorted column indices of the joint torque regressor kept.
        regroup: ``(rank, 10 (njoints − 1))`` matrix ``K`` with ``K[:, independent] = I`` and
            ``Y[:, independent] @ (K π) == Y @ π`` for every state.
        rank: the number of base parameters.
    """

    independent: np.ndarray
    regroup: np.ndarray
    rank: int


def base_parameters(
    model: pin.Model, n_samples: int = 100, seed: int = 0, tol: float = 1e-9
) -> BaseParameters:
    """Base parameters from the numerical rank of stacked joint torque regressors.

    The regressors at ``n_samples`` random states (``q`` every joint over ±π rad or ±π m from
    neutral, ``q̇``, ``q̈`` standard normal) are stacked into ``W``; a QR decomposition with
    column pivoting ``W P = Q R`` (``scipy.linalg.qr(pivoting=True)``) gives the rank as the
    number of ``|R_ii| > tol |R_00|`` and the independent columns as the first ``rank``
    pivots.  The other columns are combinations ``W_2 = W_1 β`` with ``β = R_11⁻¹ R_12``, so
    ``W π = W_1 (π_1 + β π_2)`` and ``K = [I β]`` (columns in model order).  The entries of ``β``
    are kinematic constants (lengths, squared lengths, ±1: ≳ 1e-6 for the arms here); entries
    below ``1e-12 max(1, |β|)`` are the rounding noise of exact zeros (≲ 1e-14 here) and are set
    to 0.

    Args:
        model: the robot (its parameter values do not matter, only its kinematics).
        n_samples: number of random states; ``n_samples · nv`` must be at least the number of
            parameters.
        seed: seed of ``numpy.random.default_rng``.
        tol: relative rank threshold on the diagonal of ``R``.

    Returns:
        :class:`BaseParameters`.
    """
    p = 10 * (model.njoints - 1)  # the inertial parameters (youbot_model.dynamics.n_parameters)
    if not isinstance(n_samples, int) or n_samples * model.nv < p:
        raise OptionError(f"n_samples must be an integer >= {-(-p // model.nv)}, got {n_samples!r}")
    tol = as_positive(tol, "tol", upper=1.0)
    W = _stacked_regressors(model, n_samples, np.random.default_rng(seed))
    _, R, perm = scipy.linalg.qr(W, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    rank = int(np.count_nonzero(diag > tol * diag[0]))
    beta = scipy.linalg.solve_triangular(R[:rank, :rank], R[:rank, rank:])
    beta[np.abs(beta) < _BETA_ZERO * max(1.0, np.abs(beta).max(initial=0.0))] = 0.0
    order = np.argsort(perm[:rank])
    K = np.zeros((rank, p))
    K[np.arange(rank), perm[:rank]] = 1.0
    K[:, perm[rank:]] = beta
    return BaseParameters(perm[:rank][order], K[order], rank)


def _stacked_regressors(model: pin.Model, n: int, rng: np.random.Generator) -> np.ndarray:
    data = model.createData()
    q0 = pin.neutral(model)
    rows = []
    for _ in range(n):
        q = pin.integrate(model, q0, rng.uniform(-np.pi, np.pi, model.nv))
        dq, ddq = rng.standard_normal((2, model.nv))
        rows.append(pin.computeJointTorqueRegressor(model, data, q, dq, ddq))
    return np.vstack(rows)


def base_regressor(Y: npt.ArrayLike, bp: BaseParameters) -> np.ndarray:
    """The base regressor ``Y_b = Y[:, bp.independent]``, with ``Y_b (K π) = Y π``.

    Args:
        Y: ``(rows, 10 (njoints − 1))`` joint torque or Slotine–Li regressor (or a stack).
        bp: from :func:`base_parameters` for the same model.

    Returns:
        ``(rows, bp.rank)``.
    """
    p = bp.regroup.shape[1]
    shape = np.shape(Y)
    if len(shape) != 2 or shape[1] != p:
        raise ShapeError(f"Y: expected shape (rows, {p}), got shape {shape}")
    Y = as_matrix(Y, shape, "Y")
    return Y[:, bp.independent]
