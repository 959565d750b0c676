"""Argument checks of the trajectories: times, real options, rotations, per-joint limits.

Each returns the checked value or raises the toolkit's error naming the argument and its unit:
:class:`~youbot_model.exceptions.ShapeError` for a wrong shape,
:class:`~youbot_model.exceptions.NonFiniteError` for NaN/inf in a time or an array, and
:class:`~youbot_model.exceptions.OptionError` for an out-of-range option.
"""

from __future__ import annotations

import math

import numpy as np

from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError
from youbot_model.validation import as_matrix, as_vector

__all__ = ["ROTATION_TOL", "as_limits", "as_nonnegative", "as_real", "as_rotation", "as_time", "as_times"]

#: Max |RᵀR − I| [1] accepted for a rotation matrix (:func:`as_rotation`).
ROTATION_TOL = 1e-6


def as_time(t: object, name: str = "t") -> float:
    """``t`` as a finite time [s] (any sign); ``name`` names it in the errors.

    Raises:
        ShapeError: not one number.
        NonFiniteError: NaN or infinity.
    """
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


def as_times(times: object) -> np.ndarray:
    """``times`` as a finite float vector (N,) [s], or raise :class:`ShapeError` /
    :class:`NonFiniteError` with the offending value."""
    try:
        ts = np.asarray(times, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"times: expected a vector of times [s], got {times!r:.80}") from exc
    if ts.ndim != 1:
        raise ShapeError(f"times: expected a vector of times [s], got shape {ts.shape}")
    if not np.all(np.isfinite(ts)):
        raise NonFiniteError(f"times: expected finite times [s], got {np.array2string(ts, threshold=8)}")
    return ts


def as_real(x: object, name: str, unit: str) -> float:
    """``x`` as a finite real option (any sign) in ``unit`` (``name`` and ``unit`` for the message).

    Raises:
        OptionError: not a number, or not finite.
    """
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise OptionError(f"{name}: expected a finite number [{unit}], got {x!r}") from exc
    if not math.isfinite(v):
        raise OptionError(f"{name}: expected a finite number [{unit}], got {x!r}")
    return v


def as_nonnegative(x: object, name: str, unit: str) -> float:
    """``x`` as a finite option ≥ 0 in ``unit`` (see :func:`as_real`).

    Raises:
        OptionError: not a finite number, or negative.
    """
    v = as_real(x, name, unit)
    if v < 0.0:
        raise OptionError(f"{name}: expected a number >= 0 [{unit}], got {x!r}")
    return v


def as_rotation(R: object, name: str) -> np.ndarray:
    """``R`` as a 3x3 rotation matrix [1] (``None`` = identity), re-orthonormalised (by SVD) unless
    orthonormal to rounding.

    Raises:
        ShapeError, NonFiniteError: not a finite 3x3 matrix.
        OptionError: not a rotation within :data:`ROTATION_TOL` (or det R ≤ 0).
    """
    if R is None:
        return np.eye(3)
    M = as_matrix(R, (3, 3), name, "1")
    err = float(np.max(np.abs(M.T @ M - np.eye(3))))
    if err > ROTATION_TOL or np.linalg.det(M) <= 0.0:
        raise OptionError(
            f"{name}: expected a rotation matrix (RᵀR = I within {ROTATION_TOL:g}, det R = +1), "
            f"got max|RᵀR − I| = {err:.3g}, det R = {np.linalg.det(M):.6g}"
        )
    if err <= 1e-14:  # orthonormal to rounding: keep it as given
        return M.copy()
    U, _, Vt = np.linalg.svd(M)
    return U @ Vt


def as_limits(x: object, n: int, name: str, unit: str) -> np.ndarray:
    """``x`` as a positive bound per joint (n,) in ``unit`` (e.g. rad/s); a scalar is broadcast to
    all ``n`` joints.

    Raises:
        ShapeError, NonFiniteError: not ``n`` finite numbers.
        OptionError: a bound ≤ 0.
    """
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
