"""The Cartesian task of the guidance: task weights, and the desired effector state.

:class:`TaskWeights` (the weighting of thesis eq. (72), generalised) and
:func:`unrealisable_rotation_axis` (the rotation a 5-joint arm cannot make); the checks of a
:class:`~control.core.trajectories.CartesianSample` (:func:`sample_fields`, within
:data:`SAMPLE_BOUNDS`, a rotation ``R``) and its
re-expression in the base frame for a moving base (:func:`express_in_base`).  Re-exported by
:mod:`control.core.guidance`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from control.core.trajectories import CartesianSample
from control.core.trajectories.checks import as_rotation
from youbot_model.exceptions import OptionError, ShapeError, UnknownNameError
from youbot_model.validation import as_matrix, as_vector

__all__ = [
    "SAMPLE_BOUNDS",
    "SAMPLE_FIELDS",
    "TaskWeights",
    "express_in_base",
    "sample_fields",
    "unrealisable_rotation_axis",
    "vector3",
]

_F64 = np.dtype(np.float64)  # numpy's float64 descriptor is a singleton: `is` is exact
_NDARRAY = np.ndarray


class TaskWeights:
    """Task weighting generalising thesis eq. (72).

    ``W`` is a (k, 6) matrix acting on the task ``[v; ω]`` (k ≤ 6).  By default
    (``error_only=False``) the guidance solves the weighted task: ``J_w = W J`` and every
    right-hand side is weighted, ``e_θ = J_w⁺ W e``, ``q̇_d = J_w⁺ W ẋ_d``,
    ``q̈_d = J_w⁺ W (ẍ_d − J̇q̇)``, i.e. the weighted least-squares solutions.  A diagonal W
    weights the rows; a selection (rows of the identity, or any k × 6 matrix of rank k)
    keeps k task directions.

    With ``error_only=True`` (only for a 6 × 6 W) the thesis' eq. (72) is taken literally:
    ``q_e = J⁺ K (x_d − x)`` with the pseudo-inverse of the *unweighted* J, K applied to the
    pose error only (``q̇_d``, ``q̈_d`` unweighted).  For an invertible K with fewer than six
    joints the two differ: the literal form scales the error and then projects it, the
    weighted form changes which error the least squares minimises.

    Constructors: :meth:`identity` (the default, full 6-D task), :meth:`diagonal`,
    :meth:`eq72` (the literal thesis form), :meth:`select` (rows by name), :meth:`realisable`
    (position and the two rotations a 5-joint arm can make at a configuration).
    """

    ROWS = ("x", "y", "z", "rx", "ry", "rz")

    def __init__(self, W: object, *, error_only: bool = False, label: str = "custom"):
        Wm = np.asarray(W, dtype=np.float64) if not isinstance(W, TaskWeights) else W.W
        if Wm.ndim != 2 or Wm.shape[1] != 6 or not 1 <= Wm.shape[0] <= 6:
            raise ShapeError(f"task_weights: expected a (k, 6) matrix with 1 <= k <= 6, got shape {Wm.shape}")
        Wm = as_matrix(Wm, Wm.shape, "task_weights", "1")
        if error_only and (Wm.shape != (6, 6) or np.count_nonzero(Wm - np.diag(np.diag(Wm)))):
            raise OptionError(f"task_weights: error_only needs a 6 x 6 diagonal, got {np.array2string(Wm)}")
        if not error_only and np.linalg.matrix_rank(Wm) < Wm.shape[0]:
            raise OptionError(f"task_weights: expected rank {Wm.shape[0]}, got\n{np.array2string(Wm)}")
        self.W: np.ndarray = Wm
        self.error_only = bool(error_only)
        self.label = label
        #: True for the identity (the update skips the products)
        self.is_identity = Wm.shape == (6, 6) and bool(np.array_equal(Wm, np.eye(6)))

    def __repr__(self) -> str:
        return f"TaskWeights({self.label}, shape={self.W.shape}, error_only={self.error_only})"

    @classmethod
    def identity(cls) -> TaskWeights:
        """The full 6-D task, unweighted (least squares over all six rows)."""
        return cls(np.eye(6), label="identity")

    @classmethod
    def diagonal(cls, k: object) -> TaskWeights:
        """Row weights ``diag(k)`` (6,) [1] of the weighted least squares (zeros drop rows)."""
        kv = as_vector(k, 6, "task_weights", "1")
        keep = kv != 0.0
        if not keep.any():
            raise OptionError("task_weights: expected at least one non-zero weight, got all zeros")
        return cls(np.diag(kv)[keep], label=f"diagonal{tuple(kv.tolist())}")

    @classmethod
    def eq72(cls, k: float = 0.0) -> TaskWeights:
        """Thesis eq. (72) literally: ``q_e = J⁺ K (x_d − x)``, ``K = diag(1, 1, 1, 1, k, 1)``.

        ``k`` weights the world y rotation error (the thesis used 0, then −2⁻²⁷).
        """
        kk = float(k)
        if not math.isfinite(kk):
            raise OptionError(f"k: expected a finite number, got {k!r}")
        return cls(np.diag([1.0, 1.0, 1.0, 1.0, kk, 1.0]), error_only=True, label=f"eq72(k={kk:g})")

    @classmethod
    def select(cls, rows: tuple[str, ...] | list[str]) -> TaskWeights:
        """Keep the named task rows, e.g. ``("x", "y", "z", "rz")`` (names in :attr:`ROWS`)."""
        idx = []
        for r in rows:
            if r not in cls.ROWS:
                raise UnknownNameError("task row", r, cls.ROWS)
            idx.append(cls.ROWS.index(r))
        if not idx or len(set(idx)) != len(idx):
            raise OptionError(f"rows: expected distinct task rows, got {rows!r}")
        return cls(np.eye(6)[idx], label=f"select{tuple(rows)}")

    @classmethod
    def realisable(cls, J: object) -> TaskWeights:
        """Position plus the rotations the joints can produce, at the Jacobian ``J`` (6, n).

        For n < 6 joints, ``b`` = :func:`unrealisable_rotation_axis` ``(J)``; the selection is
        ``[[I₃, 0], [0, B]]`` with B (2 × 3) an orthonormal basis of ``b⊥``.  For the youBot
        with the tool pointing down, ``b`` is the horizontal axis perpendicular to the pitch
        axis (thesis eq. (68)); ``S J`` is then invertible (5 × 5).  The selection is
        constant: computed once at this J (use
        :meth:`~control.core.guidance.JacobianGuidance.jacobian`).
        """
        Jm = np.asarray(J, dtype=np.float64)
        if Jm.ndim != 2 or Jm.shape[0] != 6:
            raise ShapeError(f"J: expected a (6, n) Jacobian, got shape {Jm.shape}")
        b = unrealisable_rotation_axis(Jm)
        if b is None:
            return cls.identity()
        B = np.linalg.svd(np.eye(3) - np.outer(b, b))[0][:, :2].T  # orthonormal basis of b⊥
        S = np.zeros((5, 6))
        S[:3, :3] = np.eye(3)
        S[3:, 3:] = B
        return cls(S, label=f"realisable(b={np.array2string(b, precision=3)})")


def unrealisable_rotation_axis(J: object, tol: float = 1e-9) -> np.ndarray | None:
    """The rotation direction a rank-deficient 6 × n Jacobian cannot produce, or None.

    With n < 6 columns (or rank < 6) the twists ``J q̇`` miss the left null space of J: a
    unit 6-vector ``ν = [ν_v; ν_ω]`` with ``νᵀ J = 0`` (the smallest left singular vector).
    The returned axis is ``b = ν_ω / |ν_ω|`` [1], world frame: no joint motion rotates the tool
    about ``b`` without also violating the position task (for the youBot pointing down, ``ν_v = 0``
    and ``b`` is horizontal, perpendicular to the pitch axis: thesis eq. (68),
    ``J J⁺ = I − ννᵀ``).  None when J has full row rank (``σ_6 > tol``) or ν has no rotation part.
    """
    Jm = np.asarray(J, dtype=np.float64)
    U, s, _ = np.linalg.svd(Jm, full_matrices=True)
    if Jm.shape[1] >= 6 and s[5] > tol:
        return None
    nu = U[:, 5]
    nw = float(np.linalg.norm(nu[3:]))
    if nw < 1e-12:
        return None
    return nu[3:] / nw


def express_in_base(sample: CartesianSample, base_pose: object) -> CartesianSample:
    """A world-frame sample re-expressed in the base frame B (for ``base="moving"``).

    ``B`` has its origin at ``(x, y, 0)`` and its x axis at ``yaw`` (``base_pose = (x, y, yaw)``
    [m, m, rad], world frame).  Positions become B coordinates, ``p_B = Rbᵀ (p − (x, y, 0))``,
    ``R_B = Rbᵀ R``; the rates stay the motion relative to the *world*, only expressed in B
    axes: ``v_B = Rbᵀ v``, ``w_B = Rbᵀ w``, ``a_B = Rbᵀ a``, ``dw_B = Rbᵀ dw`` (no frame-motion
    terms; the guidance accounts for the base motion itself).

    Raises:
        ShapeError, NonFiniteError: a malformed sample or base pose (the message names it).
    """
    p, R, v, w, a, dw = sample_fields(sample, finite=True)
    x, y, yaw = vector3(base_pose, "base_pose", "m, m, rad").tolist()
    c, s = math.cos(yaw), math.sin(yaw)
    RbT = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    V = RbT.dot(np.array((p - (x, y, 0.0), v, w, a, dw)).T)
    return CartesianSample(V[:, 0], RbT.dot(R), V[:, 1], V[:, 2], V[:, 3], V[:, 4])


def vector3(x: object, name: str, unit: str) -> np.ndarray:
    """``x`` as a finite float64 3-vector [``unit``]: :func:`~youbot_model.validation.as_vector`
    with a fast path for an array that already is one (it is returned itself, not copied).

    Raises:
        ShapeError, NonFiniteError: naming ``name``.
    """
    if type(x) is np.ndarray and x.shape == (3,) and x.dtype == np.float64 and math.isfinite(sum(x.tolist())):
        return x
    return as_vector(x, 3, name, unit)


#: (name, shape, unit) of the fields of a CartesianSample, in order.
SAMPLE_FIELDS = (("p", (3,), "m"), ("R", (3, 3), "1"), ("v", (3,), "m/s"), ("w", (3,), "rad/s"),
                  ("a", (3,), "m/s²"), ("dw", (3,), "rad/s²"))  # fmt: skip

#: The largest Euclidean norm accepted for each vector field of a CartesianSample, in its unit
#: (:data:`SAMPLE_FIELDS`): position 1e4 m (10 km from the origin of the reference frame),
#: velocity 1e5 m/s, angular velocity 1e5 rad/s, acceleration 1e7 m/s², angular acceleration
#: 1e7 rad/s².  Generous physical bounds (a robot arm's tool moves at a few m/s and rad/s and
#: accelerates at some 10–100 m/s²): a larger value is a units mistake or corrupt data, and
#: within them the guidance's task rows and joint targets are finite numbers.
SAMPLE_BOUNDS = {"p": 1e4, "v": 1e5, "w": 1e5, "a": 1e7, "dw": 1e7}
_BOUND2 = tuple(SAMPLE_BOUNDS[k] ** 2 for k in ("p", "v", "w", "a", "dw"))
_ROTATION_EXACT = 1e-14  # max |RᵀR − I| that as_rotation keeps as given (no re-orthonormalisation)


def _norm2(x: list[float]) -> float:
    return x[0] * x[0] + x[1] * x[1] + x[2] * x[2]


def _exact_rotation(R: np.ndarray) -> bool:
    """Whether R is a rotation to rounding (max |RᵀR − I| ≤ 1e-14, det R > 0), on Python floats."""
    a, b, c, d, e, f, g, h, i = R.ravel().tolist()
    t = _ROTATION_EXACT
    return (abs(a * a + d * d + g * g - 1.0) <= t and abs(b * b + e * e + h * h - 1.0) <= t
            and abs(c * c + f * f + i * i - 1.0) <= t and abs(a * b + d * e + g * h) <= t
            and abs(a * c + d * f + g * i) <= t and abs(b * c + e * f + h * i) <= t
            and a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) > 0.0)  # fmt: skip


def sample_fields(s: object, finite: bool = True, full: bool = False) -> tuple[np.ndarray, ...]:
    """The six fields ``(p, R, v, w, a, dw)`` of a
    :class:`~control.core.trajectories.CartesianSample` [m, 1, m/s, rad/s, m/s², rad/s²] as
    float64 arrays, their shapes, values and ranges checked (the one check of a sample, in
    Python, of both the guidance's Python code and its compiled kernel).

    ``R`` must be a rotation (:func:`~control.core.trajectories.checks.as_rotation`: orthonormal
    within ``ROTATION_TOL`` = 1e-6, det R > 0; one orthonormal to rounding is used as given,
    another is re-orthonormalised); every vector finite with its norm within
    :data:`SAMPLE_BOUNDS`.  ``finite`` is kept for compatibility (always checked); ``full``:
    the slow path that converts every field and names the bad one.  A sample of float64 arrays
    of the right shapes and values is returned as it is (no copies).

    Raises:
        ShapeError, NonFiniteError: the message names the field (``sample.v``, ...).
        OptionError: ``R`` is not a rotation, or a vector beyond its bound (named, with its unit).
    """
    try:
        fields: tuple[Any, ...] = tuple(s)  # type: ignore[arg-type]
    except TypeError:
        fields = ()
    if len(fields) != 6:
        raise ShapeError(f"sample: expected a CartesianSample (p, R, v, w, a, dw), got {s!r}")
    if not full:
        p, R, v, w, a, dw = fields
        ok = (type(p) is type(R) is type(v) is type(w) is type(a) is type(dw) is _NDARRAY
              and p.shape == v.shape == w.shape == a.shape == dw.shape == (3,) and R.shape == (3, 3)
              and p.dtype is _F64 and R.dtype is _F64 and v.dtype is _F64 and w.dtype is _F64
              and a.dtype is _F64 and dw.dtype is _F64)  # fmt: skip
        if ok:  # (a NaN fails every comparison: it takes the slow path, which names it)
            bp, bv, bw, ba, bdw = _BOUND2
            if (_norm2(p.tolist()) <= bp and _norm2(v.tolist()) <= bv and _norm2(w.tolist()) <= bw
                    and _norm2(a.tolist()) <= ba and _norm2(dw.tolist()) <= bdw
                    and _exact_rotation(R)):  # fmt: skip
                return fields
    out = []
    for f, (nm, shape, u) in zip(fields, SAMPLE_FIELDS, strict=True):
        if len(shape) == 2:
            out.append(as_rotation(f, f"sample.{nm}"))
            continue
        x = as_vector(f, 3, f"sample.{nm}", u)
        bound = SAMPLE_BOUNDS[nm]
        if not _norm2(x.tolist()) <= bound * bound:
            raise OptionError(f"sample.{nm}: expected a norm of at most {bound:g} [{u}] (SAMPLE_BOUNDS), "
                              f"got {np.array2string(x)}")  # fmt: skip
        out.append(x)
    return tuple(out)
