"""Rigid-body dynamics of the thesis, computed by Pinocchio, and its linear-in-parameter regressors.

The equation of motion is thesis eq. (24) without the disturbance::

    M(q) q̈ + C(q, q̇) q̇ + g(q) + F(q̇) = τ

with ``M`` the joint-space inertia (thesis eqs. 31, 35), ``C`` the Christoffel-consistent Coriolis
matrix (thesis eq. 37), ``g`` the gravity torque (thesis eq. 40) and ``F`` the viscous + Coulomb
friction (thesis eq. 41).  Everything here is the *fast* implementation for the control loop; the
plain-numpy formulas of the thesis live in :mod:`youbot_model.lagrange` as an independent check.

Conventions
-----------
* Joint space: ``q`` has ``model.nq`` entries, ``q̇``, ``q̈``, ``τ`` have ``model.nv``.  Units are
  rad, rad/s, rad/s², N·m for revolute joints and m, m/s, m/s², N for prismatic ones (the planar
  base's x, y); ``M`` is then in kg·m², kg·m or kg entry by entry, and "torque" means the
  generalised force of each joint.
* Gravity is ``model.gravity`` (world frame, default (0, 0, −9.81) m/s²).
* Inertial parameters: 10 per moving body (``model.njoints − 1`` bodies; the universe body,
  which holds the welded platform of the fixed-base youBot, never moves and has no columns),
  in Pinocchio's order ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]``
  [kg, kg·m, kg·m²], expressed in the body's joint frame, the rotational inertia ``I`` taken about
  the joint frame's origin (not the centre of mass), as
  ``pinocchio.Inertia.toDynamicParameters()``.
* Every function taking ``data`` uses it as Pinocchio's workspace (it must come from
  ``model.createData()``) and overwrites it; no function allocates a new ``Data``.  The arrays
  returned are fresh (Pinocchio's Python bindings copy their results out of ``data``).

Fast input checks
-----------------
Every vector argument is checked for shape (:class:`ShapeError`) and finiteness
(:class:`NonFiniteError`) at the boundary, cheaply for a float64 array of the right shape (see
``_vec``); the ``*_unchecked`` regressors skip them for loops that checked already.  Results are
not checked again (Pinocchio does not turn finite inputs into NaN), except the torque and
acceleration of :func:`inverse_dynamics` and :func:`forward_dynamics`, which would overflow for
absurd velocities (≳ 1e150).

Slotine–Li regressor
--------------------
For the Christoffel ``C``, ``C(q, a) b = C(q, b) a = B(a, b)`` is the symmetric bilinear form whose
quadratic form is the velocity product ``c(v) = C(q, v) v``; so ``C(q, q̇) q̇_r = B(q̇, q̇_r)``
is available from the velocity-product term of the joint torque regressor ``Y(q, v, a)`` (which
gives ``Y π = M a + c(v) + g``) by polarisation, ``4 B(a, b) = c(a + b) − c(a − b)``.  Choosing
the scalings so that gravity is counted exactly once gives the two-call formula used here::

    Y_SL = 2 Y(q, (q̇ + q̇_r)/√8, q̈_r) − Y(q, (q̇ − q̇_r)/2, q̈_r)

(``2[M q̈_r + c(q̇+q̇_r)/8 + g] − [M q̈_r + c(q̇−q̇_r)/4 + g] = M q̈_r + B(q̇, q̇_r) + g``).  Two
regressor calls is the minimum: one call cannot separate ``B`` from ``c(q̇)`` and ``c(q̇_r)``.
The alternatives cost more: the plain polarisation ``Y(q, 0, q̈_r) + ½[Y(q, q̇+q̇_r, 0) −
Y(q, q̇, 0) − Y(q, q̇_r, 0)] + ½ Y(q, 0, 0)`` five calls, a gravity-free model copy two calls plus
a second model and data to carry.  The split into inertia, Coriolis and gravity parts (thesis
eqs. 61–63) needs four calls (:func:`slotine_li_regressor_parts`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from youbot_model.exceptions import NonFiniteError, ParameterError, ShapeError
from youbot_model.identifiable import BaseParameters, base_parameters, base_regressor
from youbot_model.params import check_inertia
from youbot_model.validation import as_positive, as_vector

__all__ = [
    "BaseParameters",
    "SlotineLiParts",
    "base_parameters",
    "base_regressor",
    "coriolis_matrix",
    "forward_dynamics",
    "friction_parameters",
    "friction_regressor",
    "friction_torque",
    "gravity",
    "inverse_dynamics",
    "joint_torque_regressor",
    "mass_matrix",
    "n_parameters",
    "parameter_vector",
    "set_parameter_vector",
    "slotine_li_regressor",
    "slotine_li_regressor_parts",
    "slotine_li_regressor_parts_unchecked",
    "slotine_li_regressor_unchecked",
    "symmetrised",
]

_F64 = np.dtype(np.float64)  # numpy's float64 descriptor is a singleton: `is` is exact
_NDARRAY = np.ndarray
_isfinite = math.isfinite
_INV_SQRT8 = 1.0 / math.sqrt(8.0)
_ZEROS: dict[int, np.ndarray] = {}

# Units of the joint-space quantities, for error messages.
_Q, _DQ, _DDQ, _TAU = "rad or m", "rad/s or m/s", "rad/s² or m/s²", "N·m or N"


# --------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------


def _vec(x: object, n: int, name: str, unit: str) -> np.ndarray:
    """``x`` as a finite float64 vector of length ``n``, cheaply for the common case.

    A float64 array of the right shape is finite iff the Python sum of its entries is (NaN
    absorbs, ``inf − inf`` is NaN; a finite sum that overflows only sends it down the slow path).
    Python floats, unlike numpy reductions, raise no RuntimeWarning on ``inf − inf``.
    """
    if type(x) is _NDARRAY and x.shape == (n,) and x.dtype is _F64 and _isfinite(sum(x.tolist())):
        return x
    return as_vector(x, n, name, unit)


def _finite_result(x: np.ndarray, what: str, unit: str) -> np.ndarray:
    """Return ``x``, or raise NonFiniteError if finite inputs overflowed (absurd magnitudes)."""
    if math.isfinite(sum(x.tolist())) or np.all(np.isfinite(x)):
        return x
    raise NonFiniteError(f"{what} overflowed [{unit}]: {x}; are the inputs physical?")


def _zeros(n: int) -> np.ndarray:
    """A shared read-only zero vector of length ``n`` (no allocation per call)."""
    z = _ZEROS.get(n)
    if z is None:
        z = np.zeros(n)
        z.setflags(write=False)
        _ZEROS[n] = z
    return z


def _width(smooth_width: object) -> float:
    """0.0 (exact sign) or a positive smoothing width [rad/s or m/s]."""
    if isinstance(smooth_width, (int, float)) and smooth_width == 0:
        return 0.0
    return as_positive(smooth_width, "smooth_width", _DQ)


def _sign(dq: np.ndarray, width: float) -> np.ndarray:
    """``sgn(q̇)`` (0 at 0), or ``tanh(q̇ / width)`` for ``width > 0``."""
    return np.tanh(dq / width) if width else np.sign(dq)


# --------------------------------------------------------------------------------------------
# dynamics: thesis eqs. (24), (31)-(42)
# --------------------------------------------------------------------------------------------


def mass_matrix(model: pin.Model, data: pin.Data, q: object) -> np.ndarray:
    """Joint-space inertia matrix ``M(q)`` (thesis eqs. 31, 35), full and symmetric.

    Pinocchio's C++ CRBA fills only the upper triangle of ``data.M``; its Python binding
    ``pinocchio.crba`` mirrors it into the lower one (in ``data.M`` too) before returning a
    copy, so no symmetrisation is needed here (the tests check ``M == M.T`` exactly).  Do not
    read ``data.M`` after other algorithms: in Pinocchio 4.1 ``aba`` leaves it untouched, and
    C++ callers of ``crba`` get the upper triangle only.

    Args:
        model, data: Pinocchio model and its workspace.
        q: configuration (``model.nq``) [rad or m].

    Returns:
        ``(nv, nv)`` symmetric positive definite matrix [kg·m², kg·m or kg].
    """
    q = _vec(q, model.nq, "q", _Q)
    return pin.crba(model, data, q)


def symmetrised(M: np.ndarray) -> np.ndarray:
    """The full symmetric matrix whose upper triangle is that of ``M`` (a new array).

    Pinocchio's C++ CRBA, and so ``data.M`` as other algorithms leave it, holds only the upper
    triangle of the joint-space inertia; this mirrors it into the lower one, whatever the lower
    triangle held.  Units are those of ``M`` (kg·m², kg·m or kg for an inertia).
    """
    return np.triu(M) + np.triu(M, 1).T


def coriolis_matrix(model: pin.Model, data: pin.Data, q: object, dq: object) -> np.ndarray:
    """Christoffel-consistent Coriolis matrix ``C(q, q̇)`` (thesis eq. 37).

    ``C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_kj/∂q_i) q̇_k``: ``C(q, q̇) q̇`` is the velocity
    product, ``Ṁ − 2C`` is skew-symmetric and ``C(q, a) b = C(q, b) a``.
    ``pinocchio.computeCoriolisMatrix`` is exactly this matrix (checked against polarisation of
    ``nonLinearEffects`` in the tests), so it is used directly: one Pinocchio call.

    Args:
        q: configuration (``model.nq``) [rad or m].
        dq: joint velocity (``model.nv``) [rad/s or m/s].

    Returns:
        ``(nv, nv)`` matrix [kg·m²/s and mixed]; ``C @ q̇`` is in N·m or N.
    """
    q = _vec(q, model.nq, "q", _Q)
    dq = _vec(dq, model.nv, "dq", _DQ)
    return pin.computeCoriolisMatrix(model, data, q, dq)


def gravity(model: pin.Model, data: pin.Data, q: object) -> np.ndarray:
    """Gravity torque ``g(q) = ∂P/∂q`` (thesis eq. 40) for ``model.gravity`` (world frame).

    Args:
        q: configuration (``model.nq``) [rad or m].

    Returns:
        ``(nv,)`` [N·m or N]: the torque that holds the robot still against gravity.
    """
    q = _vec(q, model.nq, "q", _Q)
    return pin.computeGeneralizedGravity(model, data, q)


def friction_torque(
    model: pin.Model,
    dq: object,
    damping: object = None,
    coulomb: object = None,
    smooth_width: float = 0.0,
) -> np.ndarray:
    """Joint friction ``F(q̇) = d ⊙ q̇ + f ⊙ sgn(q̇)`` (thesis eq. 41).

    Pinocchio's ``rnea`` and ``aba`` ignore ``model.damping`` and ``model.friction``; this is
    where they enter (:func:`inverse_dynamics`, :func:`forward_dynamics` with ``friction=True``).

    Args:
        model: gives the defaults and ``nv``.
        dq: joint velocity (``model.nv``) [rad/s or m/s].
        damping: viscous coefficients ``d`` ≥ 0 [N·m·s/rad or N·s/m]; default
            ``model.damping`` (the URDF's ``<dynamics damping>``).
        coulomb: Coulomb friction ``f`` ≥ 0 [N·m or N]; default ``model.friction``
            (the URDF's ``<dynamics friction>``).
        smooth_width: 0 for the exact ``sgn`` (0 at rest: no stiction), or a velocity width
            ``w`` > 0 [rad/s or m/s] to use ``tanh(q̇ / w)``, which integrates stably.

    Returns:
        ``(nv,)`` friction torque [N·m or N], opposing the motion (it is *added* to the
        inverse-dynamics torque).

    Raises:
        ParameterError: a negative coefficient.
    """
    nv = model.nv
    dq = _vec(dq, nv, "dq", _DQ)
    d = model.damping if damping is None else _coefficients(damping, nv, "damping", "N·m·s/rad")
    f = model.friction if coulomb is None else _coefficients(coulomb, nv, "coulomb", _TAU)
    return d * dq + f * _sign(dq, _width(smooth_width))


def _coefficients(x: object, n: int, name: str, unit: str) -> np.ndarray:
    a = as_vector(x, n, name, unit)
    if np.any(a < 0.0):
        raise ParameterError(f"{name}: friction coefficients must be >= 0 [{unit}], got {a}")
    return a


def inverse_dynamics(
    model: pin.Model,
    data: pin.Data,
    q: object,
    dq: object,
    ddq: object,
    friction: bool = False,
    smooth_width: float = 0.0,
) -> np.ndarray:
    """Joint torque for a motion: ``τ = M q̈ + C q̇ + g [+ F(q̇)]`` (thesis eq. 24), by RNEA.

    Args:
        q, dq, ddq: configuration (``nq``) [rad or m], velocity, acceleration (``nv``).
        friction: add :func:`friction_torque` with the model's coefficients.
        smooth_width: passed to :func:`friction_torque`.

    Returns:
        ``(nv,)`` torque [N·m or N].
    """
    q = _vec(q, model.nq, "q", _Q)
    dq = _vec(dq, model.nv, "dq", _DQ)
    ddq = _vec(ddq, model.nv, "ddq", _DDQ)
    tau = pin.rnea(model, data, q, dq, ddq)
    if friction:
        tau += friction_torque(model, dq, smooth_width=smooth_width)
    return _finite_result(tau, "torque", _TAU)


def forward_dynamics(
    model: pin.Model,
    data: pin.Data,
    q: object,
    dq: object,
    tau: object,
    friction: bool = False,
    smooth_width: float = 0.0,
) -> np.ndarray:
    """Joint acceleration ``q̈ = M⁻¹ (τ − F(q̇) − g − C q̇)`` (thesis eq. 42), by ABA.

    The friction, if asked for, is evaluated at the given velocity (explicit treatment; with
    the exact ``sgn`` it is 0 at rest, so there is no stiction).

    Args:
        q, dq: configuration (``nq``) [rad or m] and velocity (``nv``) [rad/s or m/s].
        tau: applied joint torque (``nv``) [N·m or N].
        friction: subtract :func:`friction_torque` with the model's coefficients.
        smooth_width: passed to :func:`friction_torque`.

    Returns:
        ``(nv,)`` acceleration [rad/s² or m/s²].
    """
    q = _vec(q, model.nq, "q", _Q)
    dq = _vec(dq, model.nv, "dq", _DQ)
    tau = _vec(tau, model.nv, "tau", _TAU)
    if friction:
        tau = tau - friction_torque(model, dq, smooth_width=smooth_width)
    ddq = pin.aba(model, data, q, dq, tau)
    return _finite_result(ddq, "acceleration", _DDQ)


# --------------------------------------------------------------------------------------------
# regressors: thesis eqs. (45)-(47), (61)-(64)
# --------------------------------------------------------------------------------------------


def n_parameters(model: pin.Model) -> int:
    """Number of inertial parameters, 10 per moving body: ``10 (model.njoints − 1)``."""
    return 10 * (model.njoints - 1)


def joint_torque_regressor(
    model: pin.Model, data: pin.Data, q: object, dq: object, ddq: object
) -> np.ndarray:
    """Joint torque regressor ``Y(q, q̇, q̈)`` with ``Y π = M q̈ + C q̇ + g`` (RNEA, thesis eq. 24).

    Args:
        q, dq, ddq: configuration (``nq``) [rad or m], velocity, acceleration (``nv``).

    Returns:
        ``(nv, 10 (njoints − 1))`` matrix; ``π`` = :func:`parameter_vector` (see the module
        docstring for the column order and frames).  Units: column by column, torque per unit
        of the parameter.
    """
    q = _vec(q, model.nq, "q", _Q)
    dq = _vec(dq, model.nv, "dq", _DQ)
    ddq = _vec(ddq, model.nv, "ddq", _DDQ)
    return pin.computeJointTorqueRegressor(model, data, q, dq, ddq)


def slotine_li_regressor(
    model: pin.Model, data: pin.Data, q: object, dq: object, dq_r: object, ddq_r: object
) -> np.ndarray:
    """Slotine–Li regressor: ``Y π = M(q) q̈_r + C(q, q̇) q̇_r + g(q)`` exactly (Christoffel C).

    This is the known function ``f(x)`` of thesis eqs. (45)–(47) with the reference velocity
    ``q̇_r = q̇_d + Λ e`` and acceleration ``q̈_r = q̈_d + Λ ė`` (friction apart: see
    :func:`friction_regressor`), i.e. the sum of the inertia, Coriolis and gravity subnets of
    thesis eqs. (61)–(63).  Two joint-torque-regressor calls (see the module docstring)::

        Y = 2 Y_rnea(q, (q̇ + q̇_r)/√8, q̈_r) − Y_rnea(q, (q̇ − q̇_r)/2, q̈_r)

    Args:
        q: configuration (``nq``) [rad or m].
        dq: measured joint velocity (``nv``) [rad/s or m/s].
        dq_r: reference velocity (``nv``) [rad/s or m/s].
        ddq_r: reference acceleration (``nv``) [rad/s² or m/s²].

    Returns:
        ``(nv, 10 (njoints − 1))`` matrix, columns as :func:`joint_torque_regressor`.
    """
    return slotine_li_regressor_unchecked(model, data, *_reference_args(model, q, dq, dq_r, ddq_r))


def _reference_args(model: pin.Model, q, dq, dq_r, ddq_r) -> tuple[np.ndarray, ...]:
    """The checked (q, q̇, q̇_r, q̈_r) of the Slotine–Li regressors."""
    nv = model.nv
    return (_vec(q, model.nq, "q", _Q), _vec(dq, nv, "dq", _DQ), _vec(dq_r, nv, "dq_r", _DQ),
            _vec(ddq_r, nv, "ddq_r", _DDQ))  # fmt: skip


def slotine_li_regressor_unchecked(model: pin.Model, data: pin.Data, q: np.ndarray, dq: np.ndarray,
                                   dq_r: np.ndarray, ddq_r: np.ndarray) -> np.ndarray:  # fmt: skip
    """:func:`slotine_li_regressor` without the input checks, for a control loop that checked them
    already (e.g. the adaptive controller, once per period).

    The arguments must be finite float64 vectors of the right lengths (``q``: ``nq`` [rad or m];
    ``dq``, ``dq_r`` [rad/s or m/s], ``ddq_r`` [rad/s² or m/s²]: ``nv``); nothing is verified:
    a wrong one gives a wrong regressor or a Pinocchio error, not a
    :class:`~youbot_model.exceptions.YoubotError`.  Returns the same ``(nv, 10 (njoints − 1))``
    matrix as :func:`slotine_li_regressor`."""
    reg = pin.computeJointTorqueRegressor
    v = dq + dq_r
    v *= _INV_SQRT8
    Y = reg(model, data, q, v, ddq_r)
    Y *= 2.0
    v = dq - dq_r
    v *= 0.5
    Y -= reg(model, data, q, v, ddq_r)
    return Y


class SlotineLiParts(NamedTuple):
    """The Slotine–Li regressor split by thesis eqs. (61)–(63); ``Y_M + Y_C + Y_G == Y``.

    Attributes:
        Y_M: ``Y_M π = M(q) q̈_r`` (inertia subnet, eq. 61).
        Y_C: ``Y_C π = C(q, q̇) q̇_r`` (Coriolis subnet, eq. 62).
        Y_G: ``Y_G π = g(q)`` (gravity subnet, eq. 63).
    """

    Y_M: np.ndarray
    Y_C: np.ndarray
    Y_G: np.ndarray


def slotine_li_regressor_parts(
    model: pin.Model, data: pin.Data, q: object, dq: object, dq_r: object, ddq_r: object
) -> SlotineLiParts:
    """Inertia, Coriolis and gravity parts of :func:`slotine_li_regressor` (thesis eqs. 61–63).

    Four joint-torque-regressor calls ``Y(q, v, a)``, all scalings powers of two (exact)::

        Y_G = Y(q, 0, 0)
        Y_M = Y(q, 0, q̈_r) − Y_G
        Y_C = Y(q, (q̇ + q̇_r)/2, 0) − Y(q, (q̇ − q̇_r)/2, 0)      (polarisation; g cancels)

    Args:
        as :func:`slotine_li_regressor`.

    Returns:
        :class:`SlotineLiParts` of three ``(nv, 10 (njoints − 1))`` matrices.
    """
    return slotine_li_regressor_parts_unchecked(model, data, *_reference_args(model, q, dq, dq_r, ddq_r))


def slotine_li_regressor_parts_unchecked(model: pin.Model, data: pin.Data, q: np.ndarray, dq: np.ndarray,
                                         dq_r: np.ndarray, ddq_r: np.ndarray) -> SlotineLiParts:  # fmt: skip
    """:func:`slotine_li_regressor_parts` without the input checks: the arguments as
    :func:`slotine_li_regressor_unchecked` takes them, nothing verified."""
    reg = pin.computeJointTorqueRegressor
    zero = _zeros(model.nv)
    Y_G = reg(model, data, q, zero, zero)
    Y_M = reg(model, data, q, zero, ddq_r)
    Y_M -= Y_G
    Y_C = reg(model, data, q, (dq + dq_r) * 0.5, zero)
    Y_C -= reg(model, data, q, (dq - dq_r) * 0.5, zero)
    return SlotineLiParts(Y_M, Y_C, Y_G)


def friction_regressor(dq: npt.ArrayLike, smooth_width: float = 0.0) -> np.ndarray:
    """Friction regressor ``Y_F = [diag(q̇), diag(sgn q̇)]`` (thesis eqs. 41, 64).

    ``Y_F @ [d; f]`` = :func:`friction_torque` with the same ``smooth_width``;
    ``[d; f]`` = :func:`friction_parameters`.

    Args:
        dq: joint velocity (n,) [rad/s or m/s] — measured, or the desired velocity for a
            basis that does not chatter with measurement noise.
        smooth_width: 0 for the exact ``sgn``, or ``w`` > 0 [rad/s or m/s] for ``tanh(q̇/w)``.

    Returns:
        ``(n, 2n)`` matrix: columns ``0..n−1`` [rad/s or m/s], ``n..2n−1`` dimensionless.
    """
    shape = np.shape(dq)
    if len(shape) != 1 or shape[0] == 0:
        raise ShapeError(f"dq: expected a non-empty vector [{_DQ}], got shape {shape}")
    n = shape[0]
    dq = _vec(dq, n, "dq", _DQ)
    Y = np.zeros((n, 2 * n))
    flat = Y.reshape(-1)
    flat[0 :: 2 * n + 1] = dq
    flat[n :: 2 * n + 1] = _sign(dq, _width(smooth_width))
    return Y


# --------------------------------------------------------------------------------------------
# parameters
# --------------------------------------------------------------------------------------------


def parameter_vector(model: pin.Model) -> np.ndarray:
    """Inertial parameters ``π`` of the moving bodies, in regressor column order.

    Returns:
        ``(10 (njoints − 1),)``: per body ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz,
        I_yz, I_zz]`` [kg, kg·m, kg·m²] in the body's joint frame, ``I`` about its origin.
    """
    return np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)])


def set_parameter_vector(model: pin.Model, pi: object, physical: bool = True) -> pin.Model:
    """A copy of ``model`` whose body inertias are the parameters ``pi``.

    Args:
        model: left unchanged.
        pi: ``(10 (njoints − 1),)`` in the order of :func:`parameter_vector`.
        physical: refuse physically impossible bodies (mass ≤ 0, or a rotational inertia about
            the centre of mass that is not positive definite or violates the triangle
            inequality — equivalent to a positive definite pseudo-inertia).  With False any
            finite values are accepted (e.g. an adaptive estimate), except a zero mass with a
            non-zero first moment, which has no centre of mass.

    Returns:
        The new ``pinocchio.Model`` (create its ``Data`` with ``createData()``).

    Raises:
        ShapeError, NonFiniteError: ``pi`` malformed.
        ParameterError: a body fails the checks above (its name is given).
    """
    pi = as_vector(pi, n_parameters(model), "pi", "kg, kg·m, kg·m²")
    new = model.copy()
    for j in range(1, model.njoints):
        new.inertias[j] = _inertia(pi[10 * (j - 1) : 10 * j], model.names[j], physical)
    return new


def _inertia(p: np.ndarray, name: str, physical: bool) -> pin.Inertia:
    m = p[0]
    if m == 0.0 and not physical:
        if np.any(p[1:4] != 0.0):
            raise ParameterError(f"zero mass with a first moment {p[1:4]} kg*m", item=name)
        I_o = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
        return pin.Inertia(0.0, np.zeros(3), I_o)
    inertia = pin.Inertia.FromDynamicParameters(p)
    if physical:
        if m <= 0.0:
            raise ParameterError(f"mass must be positive, got {m} kg", item=name)
        check_inertia(inertia.inertia, name)
    return inertia


def friction_parameters(model: pin.Model) -> np.ndarray:
    """``[d; f]`` (2 nv,): ``model.damping`` [N·m·s/rad] then ``model.friction`` [N·m]."""
    return np.concatenate([model.damping, model.friction])
