"""Argument checks shared by every public boundary of the toolkit.

They turn anything array-like into a float64 ``numpy.ndarray`` of the expected shape and refuse
wrong shapes and non-finite values with an error that names the argument, its unit and what
was received.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError

__all__ = ["as_float_vector", "as_matrix", "as_positive", "as_seed", "as_vector", "is_integer", "is_real"]


def _real_array(x: object, name: str, what: str, unit: str) -> np.ndarray:
    """``x`` as a float64 array, refusing what is not real numbers: strings, complex numbers
    (whose imaginary part a float64 conversion would drop), dates, objects that are not reals."""
    if type(x) is np.ndarray and x.dtype == np.float64:
        return x
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError) as exc:  # e.g. ragged nesting
        raise ShapeError(f"{name}: expected {what}{_u(unit)}, got {x!r}") from exc
    kind = raw.dtype.kind
    if kind == "O" and all(isinstance(v, numbers.Real) for v in raw.ravel().tolist()):
        kind = "f"  # Python numbers of mixed types (or too large for an int64): converted below
    if kind not in "biuf":
        raise ShapeError(f"{name}: expected {what}{_u(unit)} (real numbers), got dtype {raw.dtype}: {x!r}")
    try:
        return raw.astype(np.float64, copy=False)
    except (TypeError, ValueError, OverflowError) as exc:  # an integer beyond the float64 range
        raise ShapeError(f"{name}: expected {what}{_u(unit)}, got {x!r}") from exc


def as_float_vector(x: object, n: int, name: str, unit: str = "") -> np.ndarray:
    """Return ``x`` as a float64 vector of length ``n``, NaN and infinity allowed (for callers
    that handle non-finite values themselves, e.g. a fail-safe controller's sample check).

    Raises:
        ShapeError: ``x`` is not real numbers (strings and complex numbers are refused, the
            message names the dtype), or not a vector of length ``n``.
    """
    a = _real_array(x, name, f"{n} numbers", unit)
    if a.shape != (n,):
        raise ShapeError(f"{name}: expected shape ({n},){_u(unit)}, got shape {a.shape}")
    return a


def as_vector(x: object, n: int, name: str, unit: str = "") -> np.ndarray:
    """Return ``x`` as a finite float64 vector of length ``n``.

    Args:
        x: array-like input.
        n: expected length.
        name: argument name, for the message.
        unit: unit of the quantity, for the message (e.g. ``"rad"``).

    Raises:
        ShapeError: ``x`` is not real numbers (e.g. strings, complex), or not a vector of
            length ``n``.
        NonFiniteError: ``x`` holds NaN or infinity.
    """
    a = as_float_vector(x, n, name, unit)
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name}: expected finite values{_u(unit)}, got {np.array2string(a)}")
    return a


def as_matrix(x: object, shape: tuple[int, int], name: str, unit: str = "") -> np.ndarray:
    """Return ``x`` as a finite float64 matrix of the given shape (see :func:`as_vector`)."""
    a = _real_array(x, name, f"a {shape} matrix", unit)
    if a.shape != tuple(shape):
        raise ShapeError(f"{name}: expected shape {tuple(shape)}{_u(unit)}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name}: expected finite values{_u(unit)}, got {np.array2string(a)}")
    return a


def as_positive(x: object, name: str, unit: str = "", upper: float | None = None) -> float:
    """Return ``x`` as a finite float in (0, upper], or raise :class:`OptionError`."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise OptionError(f"{name}: expected a positive number{_u(unit)}, got {x!r}") from exc
    if not math.isfinite(v) or v <= 0.0:
        raise OptionError(f"{name}: expected a positive finite number{_u(unit)}, got {x!r}")
    if upper is not None and v > upper:
        raise OptionError(f"{name}: expected at most {upper}{_u(unit)}, got {x!r}")
    return v


def is_real(x: object) -> bool:
    """A finite real number: ``int``, ``float``, a numpy integer or float (not a bool)."""
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)) and math.isfinite(x)


def is_integer(x: object) -> bool:
    """An integer: ``int`` or a numpy integer (not a bool, not a float such as 2.0)."""
    return isinstance(x, numbers.Integral) and not isinstance(x, (bool, np.bool_))


def as_seed(x: object, name: str = "seed") -> int:
    """Return ``x`` as a seed of ``numpy.random.default_rng``: an integer >= 0 (``int`` or a
    numpy integer; not a bool, a float such as 1.5 or a string), or raise :class:`OptionError`."""
    # the isinstance check is is_integer's own first test, spelled out so that it narrows ``x``
    if not (isinstance(x, numbers.Integral) and is_integer(x)) or x < 0:
        raise OptionError(f"{name}: expected an integer >= 0, got {x!r}")
    return int(x)


def _u(unit: str) -> str:
    return f" [{unit}]" if unit else ""
