"""Screw theory on SO(3) and SE(3) in plain numpy: the thesis' kinematic fundamentals.

Twists are ordered ``ξ = [v; ω]`` as in the thesis eqs. (2) and (5) (and as Pinocchio's
``Motion``): ``v`` [m/s or m per unit joint motion] first, ``ω`` [rad/s or rad per unit joint
motion] second.  Homogeneous transforms ``g`` are 4x4 ``[[R, p], [0, 1]]`` (thesis eq. (3)),
``p`` in metres.  The references are Murray, Li and Sastry (1994), "A Mathematical Introduction
to Robotic Manipulation" (the thesis' [12], "MLS"), ch. 2.

Numerics: the exponentials and logarithms use Taylor series where the closed forms cancel
(rotation angles near 0) and the symmetric part of ``R`` near a half turn, so they are accurate
to a few ulps over the whole range.  :func:`exp_coords_eq9` keeps the thesis' literal formula
for comparison; it is *not* robust (see its docstring).

This module imports numpy only (no Pinocchio): it is an independent reference for the Pinocchio
based code.  Inputs are checked for shape and finiteness at every public function
(:class:`~youbot_model.exceptions.ShapeError`, :class:`~youbot_model.exceptions.NonFiniteError`);
rotation matrices are *assumed* orthonormal, not checked.
"""

from __future__ import annotations

import math

import numpy as np

from youbot_model.exceptions import NonFiniteError, ShapeError
from youbot_model.validation import as_matrix, as_vector

__all__ = [
    "ad",
    "adjoint",
    "exp_coords_eq9",
    "exp_se3",
    "exp_so3",
    "exp_twist",
    "hat",
    "inverse_se3",
    "left_jacobian_so3",
    "left_jacobian_so3_inv",
    "lie_bracket",
    "log_se3",
    "log_so3",
    "twist_prismatic",
    "twist_revolute",
    "vee",
    "vex",
    "wedge",
]

_I3 = np.eye(3)
#: Below this angle [rad] the series of sin θ/θ, θ/sin θ are used (they are exact to ulps there).
_SMALL = 1e-4
#: Below this angle [rad] the series of (θ − sin θ)/θ³ and (1 − (θ/2)cot(θ/2))/θ² are used:
#: the closed forms cancel catastrophically for small θ.
_SERIES = 0.1


# ---------------------------------------------------------------- argument checks (light, fast)


def _vec(x: object, n: int, name: str, unit: str) -> np.ndarray:
    """Fast path of :func:`~youbot_model.validation.as_vector`, which reports the errors."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        return as_vector(x, n, name, unit)
    if a.shape == (n,) and math.isfinite(a.sum()):
        return a
    return as_vector(x, n, name, unit)  # raises (or accepts finite values whose sum overflows)


def _mat(x: object, shape: tuple[int, int], name: str, unit: str) -> np.ndarray:
    """Fast path of :func:`~youbot_model.validation.as_matrix`, which reports the errors."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        return as_matrix(x, shape, name, unit)
    if a.shape == shape and math.isfinite(a.sum()):
        return a
    return as_matrix(x, shape, name, unit)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of 3-vectors, written out (np.cross has a large overhead on single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _scalar(x: object, name: str, unit: str) -> float:
    a = np.asarray(x, dtype=np.float64)
    if a.shape not in ((), (1,)):
        raise ShapeError(f"{name}: expected a scalar [{unit}], got shape {a.shape}")
    v = float(a.reshape(()))
    if not math.isfinite(v):
        raise NonFiniteError(f"{name}: expected a finite scalar [{unit}], got {v!r}")
    return v


# ---------------------------------------------------------------- so(3), se(3) maps (eqs. 4, 5, 8)


def _hat(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _vex(M: np.ndarray) -> np.ndarray:
    return 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])


def hat(a: object) -> np.ndarray:
    """Skew-symmetric matrix of a 3-vector, ``hat(a) @ b == a × b`` (thesis eq. (4)).

    Args:
        a: 3-vector (any unit; the result has the same unit).

    Returns:
        3x3 skew-symmetric matrix ``â``.
    """
    return _hat(_vec(a, 3, "a", "any"))


def vex(R: object) -> np.ndarray:
    """The thesis' "hex" ``Ř`` of eq. (8): ``[r32 − r23, r13 − r31, r21 − r12] / 2``.

    This is the vee of the antisymmetric part ``(R − Rᵀ)/2``, hence the exact inverse of
    :func:`hat` on skew-symmetric matrices.  For a rotation ``R = exp(ω̂θ)`` it equals
    ``ω sin θ`` (used by thesis eq. (9)).

    Args:
        R: 3x3 matrix.

    Returns:
        3-vector.
    """
    return _vex(_mat(R, (3, 3), "R", "any"))


def wedge(xi: object) -> np.ndarray:
    """4x4 matrix ``ξ̂ = [[ω̂, v], [0, 0]]`` of a twist ``ξ = [v; ω]`` (thesis eq. (5)).

    Args:
        xi: twist ``[v; ω]``, v [m/s], ω [rad/s] (or per unit joint motion).
    """
    xi = _vec(xi, 6, "xi", "m/s, rad/s")
    X = np.zeros((4, 4))
    X[:3, :3] = _hat(xi[3:])
    X[:3, 3] = xi[:3]
    return X


def vee(Xi: object) -> np.ndarray:
    """Twist ``[v; ω]`` of a 4x4 matrix ``[[ω̂, v], [0, 0]]`` (thesis eq. (5), the "∨").

    The rotation block goes through :func:`vex`, i.e. only its antisymmetric part counts; the
    last row is ignored.  Exact inverse of :func:`wedge`.
    """
    Xi = _mat(Xi, (4, 4), "Xi", "m/s, rad/s")
    return np.concatenate((Xi[:3, 3], _vex(Xi[:3, :3])))


# ---------------------------------------------------------------- joint twists (eq. 2)


def twist_revolute(omega: object, point: object) -> np.ndarray:
    """Twist of a revolute joint, ``ξ = [−ω × q; ω]`` (thesis eq. (2), rotation).

    Args:
        omega: axis direction ω (unit length for a joint twist) in the reference frame.
        point: any point q [m] on the axis, in the reference frame.

    Returns:
        6-vector ``[v; ω]``, v [m/rad], ω [rad/rad].
    """
    w = _vec(omega, 3, "omega", "1")
    q = _vec(point, 3, "point", "m")
    return np.concatenate((-_cross(w, q), w))


def twist_prismatic(v: object) -> np.ndarray:
    """Twist of a prismatic joint, ``ξ = [v; 0]`` (thesis eq. (2), translation).

    Args:
        v: direction of motion (unit length for a joint twist) in the reference frame [m/m].
    """
    return np.concatenate((_vec(v, 3, "v", "1"), np.zeros(3)))


# ---------------------------------------------------------------- SO(3) exponential and logarithm


def _sinc(t: float) -> float:
    """sin t / t."""
    if t < _SMALL:
        t2 = t * t
        return 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0)
    return math.sin(t) / t


def _cosc(t: float) -> float:
    """(1 − cos t) / t², by the half-angle form 2 sin²(t/2)/t² (no cancellation)."""
    s = _sinc(0.5 * t)
    return 0.5 * s * s


def _sin3(t: float) -> float:
    """(t − sin t) / t³."""
    if t < _SERIES:
        t2 = t * t
        return 1 / 6 - t2 * (1 / 120 - t2 * (1 / 5040 - t2 * (1 / 362880 - t2 / 39916800)))
    return (t - math.sin(t)) / t**3


def _cot2(t: float) -> float:
    """(1 − (t/2) cot(t/2)) / t², the φ̂² coefficient of the inverse left Jacobian."""
    if t < _SERIES:
        t2 = t * t
        return 1 / 12 + t2 * (1 / 720 + t2 * (1 / 30240 + t2 * (1 / 1209600 + t2 / 47900160)))
    h = 0.5 * t
    return (1.0 - h * math.cos(h) / math.sin(h)) / (t * t)


def _exp_so3(w: np.ndarray) -> np.ndarray:
    t = math.sqrt(w @ w)
    W = _hat(w)
    return _I3 + _sinc(t) * W + _cosc(t) * (W @ W)


def exp_so3(w: object) -> np.ndarray:
    """Rotation matrix of a rotation vector, Rodrigues' formula ``e^{ω̂θ}`` (thesis eqs. (3), (6)).

    ``R = I + (sin θ/θ) ŵ + ((1 − cos θ)/θ²) ŵ²`` with θ = |w|, the coefficients evaluated by
    series near θ = 0 and by the half-angle form, so it is accurate for every rotation vector.

    Args:
        w: rotation vector ωθ [rad] (any length).

    Returns:
        3x3 rotation matrix.
    """
    return _exp_so3(_vec(w, 3, "w", "rad"))


def _log_so3(R: np.ndarray) -> np.ndarray:
    s = _vex(R)  # = ω sin θ
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)  # = cos θ
    if c >= 0.0:  # θ ≤ π/2: the antisymmetric part is well conditioned
        sn = math.sqrt(s @ s)
        t = math.atan2(sn, c)
        return s / _sinc(t) if sn > 0.0 else np.zeros(3)
    # θ > π/2: axis from the symmetric part, (R + Rᵀ)/2 − cI = (1 − c) ωωᵀ
    S = 0.5 * (R + R.T) - c * _I3
    k = int(np.argmax(np.diag(S)))
    w = S[:, k] / math.sqrt(max(S[k, k], 0.0) * (1.0 - c))
    w /= math.sqrt(w @ w)
    sn = w @ s  # sin θ, signed by the chosen axis
    if sn < 0.0:  # pick the axis sign from the antisymmetric part
        w, sn = -w, -sn
    return math.atan2(sn, c) * w


def log_so3(R: object) -> np.ndarray:
    """Rotation vector ``ωθ`` with ``exp_so3(ωθ) = R``, θ in [0, π] (thesis eq. (10), ``log_m R``).

    Robust over the whole range: for θ ≤ π/2 from the antisymmetric part, ``ωθ = Ř θ/sin θ``
    with θ = atan2(|Ř|, (tr R − 1)/2) (series for θ/sin θ near 0); for θ > π/2 the axis comes
    from the symmetric part ``(R + Rᵀ)/2 − cos θ I = (1 − cos θ) ωωᵀ`` and its sign from the
    antisymmetric part ``Ř = ω sin θ``.  At exactly θ = π both signs are valid; the one with a
    positive component along the largest diagonal entry of ``R`` is returned.

    Args:
        R: 3x3 rotation matrix (assumed orthonormal).

    Returns:
        rotation vector [rad], norm in [0, π].
    """
    return _log_so3(_mat(R, (3, 3), "R", "1"))


def exp_coords_eq9(R: object) -> np.ndarray:
    """The thesis' eq. (9) taken literally: θ = arccos((tr R − 1)/2), ω = Ř / sin θ, return ωθ.

    For comparison only; use :func:`log_so3` instead.  As the thesis says (after eq. (9)), it
    "has a severe issue with rotation matrices corresponding to poses that approach zero
    rotation", and it is worse near a half turn:

    * θ = 0 exactly (R = I): 0/0, the result is NaN.
    * small θ: the angle ``arccos((tr R − 1)/2)`` loses half the digits (relative error ~1e-2
      at θ = 1e-7 rad), yet ``ωθ = Ř θ / sin θ`` stays accurate because θ/sin θ ≈ 1 hides it;
      below about 1.5e-8 rad the trace rounds to 3, θ = 0 and the result is NaN (0/0 again;
      rounding of (tr R − 1)/2 just above 1 gives NaN too).
    * θ near π: arccos near −1 loses half the digits (an error ~√ε ≈ 1.5e-8 rad in θ) and that
      error is divided by sin θ → 0: ωθ is off by ~1e-9 at π − 1e-3, ~1e-3 at π − 1e-6,
      O(1) at π − 1e-9, and NaN or noise at π (ε = 2.2e-16).

    No floating-point warning is emitted (computed under ``np.errstate(all="ignore")``); the
    non-finite or inaccurate value is returned as the formula gives it.

    Args:
        R: 3x3 rotation matrix.

    Returns:
        ωθ [rad], possibly NaN or inaccurate as described.
    """
    R = _mat(R, (3, 3), "R", "1")
    with np.errstate(all="ignore"):
        theta = np.arccos((np.trace(R) - 1.0) / 2.0)
        omega = _vex(R) / np.sin(theta)
        return omega * theta


def left_jacobian_so3(w: object) -> np.ndarray:
    """Left Jacobian of SO(3), ``J_l(φ) = I + ((1 − cos θ)/θ²) φ̂ + ((θ − sin θ)/θ³) φ̂²``.

    It maps the rate of a rotation vector to the spatial (reference-frame) angular velocity of
    ``R = exp_so3(φ)``: ``ω_s = J_l(φ) φ̇`` (see e.g. Barfoot 2017, "State Estimation for
    Robotics", ch. 7).  It is also the ``V`` matrix of the SE(3) exponential,
    ``p = J_l(ω) v`` (compare thesis eq. (6)).

    Args:
        w: rotation vector φ [rad].

    Returns:
        3x3 matrix [dimensionless].
    """
    w = _vec(w, 3, "w", "rad")
    return _left_jacobian(w)


def _left_jacobian(w: np.ndarray) -> np.ndarray:
    t = math.sqrt(w @ w)
    W = _hat(w)
    return _I3 + _cosc(t) * W + _sin3(t) * (W @ W)


def _left_jacobian_inv(w: np.ndarray) -> np.ndarray:
    t = math.sqrt(w @ w)
    W = _hat(w)
    return _I3 - 0.5 * W + _cot2(t) * (W @ W)


def left_jacobian_so3_inv(w: object) -> np.ndarray:
    """Inverse of :func:`left_jacobian_so3`:
    ``J_l⁻¹(φ) = I − φ̂/2 + ((1 − (θ/2) cot(θ/2))/θ²) φ̂²``.

    ``φ̇ = J_l⁻¹(φ) ω_s``: the rate of the rotation vector of thesis eq. (10) from the spatial
    angular velocity; it turns the geometric Jacobian of eq. (18) into the analytic one of
    eq. (11).  Series near θ = 0; singular at θ = 2π (finite for θ ≤ π, the range of
    :func:`log_so3`).

    Args:
        w: rotation vector φ [rad], |φ| < 2π.

    Returns:
        3x3 matrix [dimensionless].
    """
    return _left_jacobian_inv(_vec(w, 3, "w", "rad"))


# ---------------------------------------------------------------- SE(3) exponential and logarithm


def _exp_se3(xi: np.ndarray) -> np.ndarray:
    w = xi[3:]
    g = np.eye(4)
    g[:3, :3] = _exp_so3(w)
    g[:3, 3] = _left_jacobian(w) @ xi[:3]
    return g


def exp_se3(xi: object) -> np.ndarray:
    """Exponential ``e^{ξ̂}`` of any twist (thesis eqs. (3), (6), without the unit-axis assumption).

    ``R = exp_so3(ω)``, ``p = J_l(ω) v`` with :func:`left_jacobian_so3`; for ω = 0, ``p = v``.

    Args:
        xi: twist coordinates ``[v; ω]`` (v [m], ω [rad]: a twist times its magnitude).

    Returns:
        4x4 homogeneous transform, p [m].
    """
    return _exp_se3(_vec(xi, 6, "xi", "m, rad"))


def _exp_twist(xi: np.ndarray, theta: float) -> np.ndarray:
    v, w = xi[:3], xi[3:]
    g = np.eye(4)
    if not w.any():  # prismatic: pure translation
        g[:3, 3] = v * theta
        return g
    if abs(w @ w - 1.0) > 1e-12:  # not a unit axis: eq. (6) does not apply
        return _exp_se3(xi * theta)
    R = _exp_so3(w * theta)
    g[:3, :3] = R
    g[:3, 3] = (_I3 - R) @ _cross(w, v) + w * (w @ v) * theta
    return g


def exp_twist(xi: object, theta: object) -> np.ndarray:
    """Screw motion ``e^{ξ̂θ}`` of a joint twist (thesis eq. (6)).

    For a unit axis (|ω| = 1): ``R = e^{ω̂θ}``, ``p = (I − R)(ω × v) + ωωᵀvθ``; for ω = 0
    (prismatic): ``R = I``, ``p = vθ``.  Any other twist is handed to :func:`exp_se3` with
    ``ξθ``, which gives the same exponential.

    Args:
        xi: joint twist ``[v; ω]`` in the reference frame (thesis eq. (2)).
        theta: joint displacement θ [rad for revolute, m for prismatic].

    Returns:
        4x4 homogeneous transform, p [m].
    """
    return _exp_twist(_vec(xi, 6, "xi", "m, rad"), _scalar(theta, "theta", "rad or m"))


def _log_se3(g: np.ndarray) -> np.ndarray:
    w = _log_so3(g[:3, :3])
    return np.concatenate((_left_jacobian_inv(w) @ g[:3, 3], w))


def log_se3(g: object) -> np.ndarray:
    """Twist coordinates ``ξ = [v; ω]`` with ``exp_se3(ξ) = g``, |ω| in [0, π].

    ``ω = log_so3(R)``, ``v = J_l⁻¹(ω) p``; accurate near θ = 0 and θ = π (at θ = π the sign of ω
    is the one chosen by :func:`log_so3`).

    Args:
        g: 4x4 homogeneous transform, p [m] (R assumed orthonormal).

    Returns:
        6-vector ``[v; ω]``, v [m], ω [rad].
    """
    return _log_se3(_mat(g, (4, 4), "g", "m"))


# ---------------------------------------------------------------- group operations (eqs. 16, 39)


def inverse_se3(g: object) -> np.ndarray:
    """Inverse of a rigid transform, ``g⁻¹ = [[Rᵀ, −Rᵀp], [0, 1]]``.

    Args:
        g: 4x4 homogeneous transform, p [m] (R assumed orthonormal).
    """
    g = _mat(g, (4, 4), "g", "m")
    Rt = g[:3, :3].T
    h = np.eye(4)
    h[:3, :3] = Rt
    h[:3, 3] = -Rt @ g[:3, 3]
    return h


def _adjoint(g: np.ndarray) -> np.ndarray:
    R = g[:3, :3]
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[3:, 3:] = R
    A[:3, 3:] = _hat(g[:3, 3]) @ R
    return A


def adjoint(g: object) -> np.ndarray:
    """Adjoint ``Ad_g = [[R, p̂R], [0, R]]`` of a rigid transform (thesis eq. (16)).

    It maps a twist expressed in the frame that ``g`` locates to the reference frame of ``g``:
    ``wedge(Ad_g ξ) = g ξ̂ g⁻¹`` (e.g. body to spatial velocity for ``g = g_st``).

    Args:
        g: 4x4 homogeneous transform, p [m].

    Returns:
        6x6 matrix acting on ``[v; ω]``.
    """
    return _adjoint(_mat(g, (4, 4), "g", "m"))


def lie_bracket(xi1: object, xi2: object) -> np.ndarray:
    """Lie bracket ``[ξ₁, ξ₂] = (ξ̂₁ξ̂₂ − ξ̂₂ξ̂₁)^∨`` of two twists (thesis eq. (39)).

    Evaluated in closed form, ``[ω₁ × v₂ − ω₂ × v₁; ω₁ × ω₂]``.

    Args:
        xi1, xi2: twists ``[v; ω]`` in the same frame.

    Returns:
        6-vector ``[v; ω]`` (units: product of the inputs').
    """
    a = _vec(xi1, 6, "xi1", "m/s, rad/s")
    b = _vec(xi2, 6, "xi2", "m/s, rad/s")
    return _bracket(a, b)


def _bracket(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.concatenate((_cross(a[3:], b[:3]) - _cross(b[3:], a[:3]), _cross(a[3:], b[3:])))


def ad(xi: object) -> np.ndarray:
    """Matrix ``ad_ξ = [[ω̂, v̂], [0, ω̂]]`` of the Lie bracket: ``ad(ξ₁) @ ξ₂ = [ξ₁, ξ₂]``
    (thesis eq. (39)); the derivative of :func:`adjoint`, ``d/dt Ad_g = ad(ġg⁻¹ ∨) Ad_g``.

    Args:
        xi: twist ``[v; ω]``.

    Returns:
        6x6 matrix.
    """
    xi = _vec(xi, 6, "xi", "m/s, rad/s")
    A = np.zeros((6, 6))
    W = _hat(xi[3:])
    A[:3, :3] = W
    A[3:, 3:] = W
    A[:3, 3:] = _hat(xi[:3])
    return A
