"""Jacobian guidance: joint targets from Cartesian goals (thesis eqs. (11)–(13), (19)–(22), (72)).

:class:`JacobianGuidance` turns a desired effector state (a
:class:`~control.core.trajectories.CartesianSample`: pose, twist and twist rate, world frame) and the
measured joint state into the joint-space quantities of thesis eqs. (21)–(22)::

    e_θ  = J⁺ W (x_d − x)           joint error estimate          (eqs. 13, 21, 72)
    q̇_d = J⁺ W ẋ_d                desired joint velocity        (eq. 21)
    q̈_d = J⁺ W (ẍ_d − J̇ q̇)        desired joint acceleration    (eq. 22)

where ``J⁺`` is the damped least-squares inverse of the weighted task Jacobian ``W J`` (the
weighted least-squares solution; see :class:`TaskWeights` for the thesis' literal eq. (72)).

Frames and units.  Velocities are world-aligned twists at the tool point, ``[v; ω]`` with
``v = ṗ`` [m/s] and ``ω`` [rad/s] the world-frame angular velocity (``Ṙ = ω̂R``): the Jacobian is
Pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobian (thesis eq. (18)), ``J̇q̇`` Pinocchio's
classical frame acceleration at zero joint acceleration (exactly ``J̇q̇`` for ``[ṗ; ω]``).
The pose error is ``x_d − x = [p_d − p; e_R]`` [m, rad] with ``e_R`` from one of three
orientation errors (:data:`ORIENTATIONS`):

* ``"log"`` (default): ``e_R = log(R_d Rᵀ)`` (thesis eq. (10) applied to the *relative*
  rotation): the world-frame rotation vector taking R to R_d.  Smooth and exact at zero error
  whatever the absolute orientation (the pointing-down effector is a half turn, where the
  absolute coordinates of eqs. (9), (10) wrap); its only discontinuity is at a relative half
  turn, where the two antipodal vectors ``±πa`` describe the same rotation.
* ``"exp9"``: the thesis' eq. (9) coordinates of R_d and of R, differenced,
  ``e_R = ω_dθ_d − ωθ``.  Reproduces the thesis' failures: wrong near θ = 0 (0/0) and near θ = π
  (axis from rounding noise; the pointing-down effector *is* θ = π, the thesis' "toggling"
  spikes).  Never NaN here: where eq. (9) gives a non-finite value for R or R_d, ``e_R = 0``
  for that update and ``ORIENTATION_FALLBACK | ORIENTATION_SINGULAR`` is reported; where
  ``|sin θ| < ORIENTATION_TOL`` for either, the (finite, unreliable) difference is used as the
  thesis did and ``ORIENTATION_SINGULAR`` is reported.
* ``"zyz"``: the thesis' ZYZ Euler angles (eqs. (69)–(71), with its saturation of α and γ to
  ``±√(π² − β²)``), differenced (each difference wrapped to (−π, π]) and mapped to a world
  angular displacement through the ZYZ rate matrix ``E(α, β)`` of the current orientation,
  ``ω = E [α̇; β̇; γ̇]``, ``E = [[0, −sα, cα sβ], [0, cα, sα sβ], [1, 0, cβ]]``.  Gimbal lock at
  ``sin β = 0`` (β = 0: effector up; β = π: effector *down*, the capture and circle tasks): α and
  γ are then undefined (only α ± γ is), E is singular, and the thesis' saturation squeezes α, γ
  towards 0 as β → π, which hides yaw errors.  ``ORIENTATION_SINGULAR`` is reported when
  ``sin β < ORIENTATION_TOL`` or the saturation is active for R or R_d; the error is used as
  computed (finite).

Singularity robustness: damped least squares ``J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹`` (or the equal
``(JᵀJ + λ²I)⁻¹Jᵀ`` when the task has more rows than solved joints, e.g. the 6-D task of the
5-joint arm, where ``JJᵀ`` is always singular), with the damping of Nakamura and Hanafusa
(1986) as refined by Maciejewski and Klein (1988)::

    λ² = 0                          if σ_min ≥ ε
    λ² = λ_max² (1 − (σ_min/ε)²)     otherwise

σ_min is the smallest of the ``min(k, n)`` singular values of the k × n weighted task
Jacobian (a 6 × 5 Jacobian has 5; its structural rank deficiency is not a singularity).
Defaults (:class:`Damping`): ε = 0.02, λ_max = 0.04.  The computation is one symmetric
eigenvalue solve of the smaller Gram matrix ``G`` (5 × 5 for the arm; LAPACK ``dsyev``, no SVD)
and one Cholesky solve (``dposv``) of ``G + λ²I`` with the three right-hand sides at once, on
preallocated Pinocchio data.  Through ``G`` the squared singular values are exact to rounding
of ``‖J‖²``, so σ_min is resolved down to ~1e-8 (below that it reads ~1e-8, which only matters
for the report, not for the damping, ε ≫ 1e-8).  Cost: ≈ 27–45 µs per :meth:`~JacobianGuidance.update`
for the 5-joint arm, ≈ 35–55 µs for the planar modes (Python 3.11, Pinocchio 4.1, best of
repeated runs on a loaded 2-core machine): the Python and numpy call overhead dominates, the
Pinocchio kinematics take ≈ 5 µs and the linear algebra ≈ 10 µs.

Joint limits (``limits=``): the predicted position ``q + e_θ + q̇_d h`` (horizon ``h``) of each
solved joint is compared with its limits less a margin.  A joint that would leave them is
reported (``JOINT_LIMIT``, :attr:`GuidanceResult.limited`) and, with ``"clamp"``, its desired
position is clipped into the band and its outward desired velocity and acceleration are zeroed;
with ``"redirect"`` the least-squares problem is solved again without that joint's column (the
other joints take over the task) and the joint is held (``e_θ`` back into the band,
``q̇_d = q̈_d = 0``); ``"off"`` does nothing.

Reachability: ``UNREACHABLE`` is reported when the target is farther from the shoulder (the
origin of the first solved revolute joint, a fixed point of the reference frame) than the chain
can reach (the sum of the link offsets from there to the tool: a true upper bound, not
applied when a solved joint is prismatic, e.g. ``base="freedoms"``), or when the task error
the step cannot remove (``|W(x_d − x) − WJ e_θ|``) exceeds ``reach_tolerance`` for
``reach_persist`` consecutive :meth:`~JacobianGuidance.update` calls (an RK4 step of
:mod:`control.experiments.kinematic` makes four; :meth:`~JacobianGuidance.reset` clears the count).  The
outputs stay finite; ``on_unreachable="warn"`` also issues an :class:`UnreachableWarning`,
``"raise"`` raises :class:`UnreachableError`.

Inputs are checked at every update (shapes, finite values; :class:`ShapeError` and
:class:`NonFiniteError` name the argument); ``sample.R`` is *assumed* orthonormal, not
checked (a 3 × 3 product per update would be wasted on the trajectory generators' exact
rotations).

Mobile base (``base=``, planar models):

* ``"moving"`` (the thesis' proposal): the reference frame travels with the base.  The base
  joints have zero state (``q_base ≡ 0``: the model's world frame is the inertial frame that
  coincides with the base frame B at this instant) and a *known* velocity ``base_velocity``
  ``(vx, vy, wz)`` in B.  ``q``, ``dq`` and the outputs hold the arm joints only.  The sample
  is the desired motion relative to the world expressed in B (see :func:`express_in_base`): the
  arm's task velocity is ``ẋ_d − J_b q̇_b`` and its acceleration ``ẍ_d − J_b q̈_b − J̇q̇`` with
  the base velocity in ``J̇q̇``.  With ``sample_rates="relative"`` the sample holds instead the
  time derivatives of the B coordinates (as :meth:`control.core.trajectories.ObjectCapture.sample_in_base`
  returns them), which already contain the base motion; then ``base_velocity`` is not used.
* ``"freedoms"``: the base joints are ordinary columns of the Jacobian (8 for the planar model),
  commanded like the arm's; the task is then full rank 6 wherever the tool axis is not
  vertical.
* ``"arm"``: fixed and yaw models; the yaw joint is an ordinary joint (the thesis' six-joint
  simulation).

References: Nakamura, Y. and Hanafusa, H. (1986), "Inverse kinematic solutions with singularity
robustness for robot manipulator control", J. Dyn. Sys. Meas. Control 108;
Maciejewski, A. A. and Klein, C. A. (1988), "Numerical filtering for the operation of robotic
manipulators through kinematically singular configurations", J. Robotic Systems 5(6).
"""

from __future__ import annotations

import enum
import math
import warnings
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from control.core import fastpath
from control.core.trajectories import CartesianSample
from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError, UnknownNameError, YoubotError
from youbot_model.screws import exp_coords_eq9
from youbot_model.validation import as_matrix, as_positive, as_vector

__all__ = [
    "BASE_MODES",
    "LIMIT_MODES",
    "ORIENTATIONS",
    "ORIENTATION_TOL",
    "UNREACHABLE_MODES",
    "Damping",
    "GuidanceResult",
    "GuidanceStatus",
    "JacobianGuidance",
    "TaskWeights",
    "UnreachableError",
    "UnreachableWarning",
    "express_in_base",
    "orientation_error",
    "unrealisable_rotation_axis",
    "zyz_angles",
]

ORIENTATIONS = ("log", "exp9", "zyz")
LIMIT_MODES = ("clamp", "redirect", "off")
UNREACHABLE_MODES = ("status", "warn", "raise")
BASE_MODES = ("arm", "moving", "freedoms")
SAMPLE_RATES = ("world", "relative")
#: Base joints of the planar model, in order (x [m], y [m], yaw [rad]).
PLANAR_BASE = ("base_x", "base_y", "base_yaw")
#: |sin θ| (eq. 9) or sin β (ZYZ) below which the orientation coordinates are called singular.
ORIENTATION_TOL = 1e-6

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_F64 = np.dtype(np.float64)  # numpy's float64 descriptor is a singleton: `is` is exact
_NDARRAY = np.ndarray
_isfinite = math.isfinite
_dsyev, _dposv = lapack.dsyev, lapack.dposv


class GuidanceStatus(enum.IntFlag):
    """What an update found (flags combine).

    * ``OK``: nothing to report.
    * ``NEAR_SINGULAR``: σ_min < ε, the damping is active (tracking is approximate).
    * ``JOINT_LIMIT``: desired motion would leave a joint's limits (see ``limited``).
    * ``UNREACHABLE``: the target is out of reach (see :class:`JacobianGuidance`).
    * ``ORIENTATION_SINGULAR``: the orientation coordinates (``"exp9"``, ``"zyz"``) are at or
      near their singularity; the orientation error is unreliable.
    * ``ORIENTATION_FALLBACK``: eq. (9) was undefined (non-finite); zero orientation error used.
    """

    OK = 0
    NEAR_SINGULAR = 1
    JOINT_LIMIT = 2
    UNREACHABLE = 4
    ORIENTATION_SINGULAR = 8
    ORIENTATION_FALLBACK = 16


_STATUS = tuple(GuidanceStatus(i) for i in range(32))  # avoids building flags in the loop
# the flags as plain ints for the loop (IntFlag arithmetic costs ~1 µs per operation)
_NEAR_SINGULAR, _JOINT_LIMIT, _UNREACHABLE = 1, 2, 4
# the compiled kernel's extra bits (control/_fastpath.cpp: G_NONFINITE, G_REDIRECT, G_MASK_SHIFT)
_K_NONFINITE, _K_REDIRECT, _K_SHIFT = 1 << 8, 1 << 9, 16


class UnreachableWarning(UserWarning):
    """Issued by ``JacobianGuidance(on_unreachable="warn")`` when the target is out of reach."""


class UnreachableError(YoubotError, RuntimeError):
    """Raised by ``JacobianGuidance(on_unreachable="raise")`` when the target is out of reach.

    Attributes:
        distance: distance [m] from the shoulder to the target (NaN if not applicable).
        reach: reach [m] of the chain from the shoulder (inf if unbounded).
        residual: task error the step could not remove [m, rad].
    """

    def __init__(self, message: str, distance: float, reach: float, residual: float):
        self.distance, self.reach, self.residual = distance, reach, residual
        super().__init__(message)


class GuidanceResult(NamedTuple):
    """The output of :meth:`JacobianGuidance.update` (joint vectors over the solved joints).

    Attributes:
        e_q: joint error estimate ``e_θ ≈ q_d − q`` (n,) [rad, m] (thesis eqs. (13), (21)).
        dq_d: desired joint velocity (n,) [rad/s, m/s] (thesis eq. (21)).
        ddq_d: desired joint acceleration (n,) [rad/s², m/s²] (thesis eq. (22)).
        task_error: ``[p_d − p; e_R]`` (6,) [m, rad], world frame (B for ``base="moving"``),
            before weighting.
        manipulability: ``√det G`` of the weighted task, G the smaller Gram matrix
            (``J Jᵀ`` or ``JᵀJ``): the product of its ``min(k, n)`` singular values.
        sigma_min: smallest of those singular values.
        damping: λ used (0 when σ_min ≥ ε) [same unit as σ].
        status: :class:`GuidanceStatus` flags.
        limited: names of the joints limited at this update.
        residual: ``|W(x_d − x) − WJ e_θ|``, the task error the step cannot remove [m, rad]
            (0 when the weighted error is below ``reach_tolerance``: not evaluated).
    """

    e_q: np.ndarray
    dq_d: np.ndarray
    ddq_d: np.ndarray
    task_error: np.ndarray
    manipulability: float
    sigma_min: float
    damping: float
    status: GuidanceStatus
    limited: tuple[str, ...]
    residual: float


class Damping(NamedTuple):
    """Damped-least-squares parameters (Nakamura–Hanafusa 1986, Maciejewski–Klein 1988).

    Attributes:
        epsilon: ε > 0, the σ_min below which damping starts [same unit as σ: the task rows'
            units per joint unit, m/rad and rad/rad for the youBot].  Default 0.02: the
            youBot's σ_min is ≈ 0.05 at ``capture_start`` and 0 at ``candle``.
        lambda_max: λ_max > 0, the damping at σ_min = 0.  Default 0.04: at a singularity the
            step along the lost direction is at most ``1/(2λ_max)`` ≈ 12 joint units per task
            unit.
    """

    epsilon: float = 0.02
    lambda_max: float = 0.04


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
        self.W = Wm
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
        constant: computed once at this J (use :meth:`JacobianGuidance.jacobian`).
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


# ---------------------------------------------------------------- orientation errors


def _log_error(R_d: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, int]:
    return pin.log3(R_d.dot(R.T)), 0


def _eq9_sin(R: np.ndarray) -> float:
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    return math.sqrt(max(0.0, 1.0 - c * c))


def _exp9_error(R_d: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, int]:
    phi_d = exp_coords_eq9(R_d)
    phi = exp_coords_eq9(R)
    e = phi_d - phi
    if not math.isfinite(sum(e.tolist())):
        return np.zeros(3), int(GuidanceStatus.ORIENTATION_FALLBACK | GuidanceStatus.ORIENTATION_SINGULAR)
    if min(_eq9_sin(R_d), _eq9_sin(R)) < ORIENTATION_TOL:
        return e, int(GuidanceStatus.ORIENTATION_SINGULAR)
    return e, 0


def zyz_angles(R: object) -> tuple[float, float, float, bool]:
    """The thesis' ZYZ Euler angles of R (eqs. (69)–(71)), ``R = Rz(α) Ry(β) Rz(γ)``.

    ``β = atan2(√(r13² + r23²), r33)`` in [0, π]; ``α = atan2(r23/sβ, r13/sβ)``,
    ``γ = atan2(r32/sβ, −r31/sβ)``, evaluated as ``atan2(r23, r13)``, ``atan2(r32, −r31)``
    (equal for sβ > 0 and finite at sβ = 0, where α and γ are undefined), then saturated as in
    eq. (71) to ``[−tol, tol]``, ``tol = √(π² − β²)``.

    Args:
        R: 3x3 rotation matrix.

    Returns:
        ``(α, β, γ, singular)`` [rad]; ``singular`` is True at gimbal lock
        (``sin β < ORIENTATION_TOL``) or when the saturation changed α or γ.
    """
    return _zyz(as_matrix(R, (3, 3), "R", "1"))


def _zyz(R: np.ndarray) -> tuple[float, float, float, bool]:
    r13, r23, r33 = R[0, 2], R[1, 2], R[2, 2]
    sb = math.hypot(r13, r23)
    beta = math.atan2(sb, r33)
    tol = math.sqrt(max(0.0, math.pi**2 - beta * beta))
    alpha = math.atan2(r23, r13)
    gamma = math.atan2(R[2, 1], -R[2, 0])
    a_s = min(max(alpha, -tol), tol)
    g_s = min(max(gamma, -tol), tol)
    singular = math.sin(beta) < ORIENTATION_TOL or a_s != alpha or g_s != gamma
    return a_s, beta, g_s, singular


def _wrap(x: float) -> float:
    """x wrapped to (−π, π]."""
    return x - 2.0 * math.pi * math.ceil((x - math.pi) / (2.0 * math.pi))


def _zyz_error(R_d: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, int]:
    ad, bd, gd, sing_d = _zyz(R_d)
    a, b, g, sing = _zyz(R)
    da, db, dg = _wrap(ad - a), _wrap(bd - b), _wrap(gd - g)
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    e = np.array([-sa * db + ca * sb * dg, ca * db + sa * sb * dg, da + cb * dg])
    return e, int(GuidanceStatus.ORIENTATION_SINGULAR) if (sing_d or sing) else 0


_ORIENTATION_FUNCS = {"log": _log_error, "exp9": _exp9_error, "zyz": _zyz_error}


def orientation_error(R_d: object, R: object, method: str = "log") -> tuple[np.ndarray, GuidanceStatus]:
    """The orientation error ``e_R`` [rad] (world frame) of the guidance, for R_d and R (3x3).

    Args:
        R_d: desired orientation (tool axes in world coordinates).
        R: actual orientation.
        method: ``"log"``, ``"exp9"`` or ``"zyz"`` (see the module docstring).

    Returns:
        ``(e_R, flags)``: a finite 3-vector and the ``ORIENTATION_*`` flags raised.
    """
    if method not in _ORIENTATION_FUNCS:
        raise UnknownNameError("orientation", method, ORIENTATIONS)
    e, f = _ORIENTATION_FUNCS[method](as_matrix(R_d, (3, 3), "R_d", "1"), as_matrix(R, (3, 3), "R", "1"))
    return e, _STATUS[f]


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
    p, R, v, w, a, dw = _sample_fields(sample, finite=True)
    x, y, yaw = _vec3(base_pose, "base_pose", "m, m, rad").tolist()
    c, s = math.cos(yaw), math.sin(yaw)
    RbT = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    V = RbT.dot(np.array((p - (x, y, 0.0), v, w, a, dw)).T)
    return CartesianSample(V[:, 0], RbT.dot(R), V[:, 1], V[:, 2], V[:, 3], V[:, 4])


def _vec3(x: object, name: str, unit: str) -> np.ndarray:
    """Fast path of :func:`~youbot_model.validation.as_vector` for 3-vectors."""
    if type(x) is np.ndarray and x.shape == (3,) and x.dtype == np.float64 and math.isfinite(sum(x.tolist())):
        return x
    return as_vector(x, 3, name, unit)


_SAMPLE_FIELDS = (("p", (3,), "m"), ("R", (3, 3), "1"), ("v", (3,), "m/s"), ("w", (3,), "rad/s"),
                  ("a", (3,), "m/s²"), ("dw", (3,), "rad/s²"))  # fmt: skip


def _sample_fields(s: object, finite: bool = False, full: bool = False) -> tuple[np.ndarray, ...]:
    """The six fields of a CartesianSample, shapes checked; R always checked finite, the others
    with ``finite`` (the guidance checks them later, in one sum); ``full``: the slow path that
    names the bad field."""
    try:
        fields = tuple(s)  # type: ignore[arg-type]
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
        if ok:
            total = sum(R.ravel().tolist())
            if finite:
                total += sum(p.tolist()) + sum(v.tolist()) + sum(w.tolist())
                total += sum(a.tolist()) + sum(dw.tolist())
            if math.isfinite(total):
                return fields
    return tuple(
        as_matrix(f, shape, f"sample.{nm}", u) if len(shape) == 2 else as_vector(f, 3, f"sample.{nm}", u)
        for f, (nm, shape, u) in zip(fields, _SAMPLE_FIELDS, strict=True)
    )


# ---------------------------------------------------------------- the guidance


def _choice(value: object, valid: tuple[str, ...], kind: str) -> str:
    if not isinstance(value, str) or value not in valid:
        raise UnknownNameError(kind, value, valid)
    return value


def _nonneg(x: object, name: str, unit: str) -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise OptionError(f"{name}: expected a number >= 0 [{unit}], got {x!r}") from exc
    if not (math.isfinite(v) and v >= 0.0):
        raise OptionError(f"{name}: expected a finite number >= 0 [{unit}], got {x!r}")
    return v


class JacobianGuidance:
    """Jacobian guidance of a Pinocchio model's tool frame (see the module docstring).

    Args:
        model: ``pinocchio.RobotWrapper`` or ``pinocchio.Model`` (``nq == nv``), e.g.
            ``youbot_model.load(...)``.
        tool_frame: the guided frame (default the youBot's ``"gripper_tip"``).
        orientation: ``"log"``, ``"exp9"`` or ``"zyz"`` (module docstring).
        task_weights: None (the full 6-D task), a :class:`TaskWeights`, a (6,) diagonal or a
            (k, 6) selection matrix (weighted least squares, see :class:`TaskWeights`).
        damping: :class:`Damping` or ``(epsilon, lambda_max)``.
        limits: ``"clamp"``, ``"redirect"`` or ``"off"`` (module docstring).
        on_unreachable: ``"status"`` (flag only), ``"warn"`` (:class:`UnreachableWarning`) or
            ``"raise"`` (:class:`UnreachableError`).
        base: ``"arm"``, ``"moving"`` or ``"freedoms"`` (module docstring).
        limit_margin: margin inside the joint limits [rad, m] (default 0.02).
        limit_horizon: look-ahead h of the limit prediction [s] (default 0.02).
        reach_tolerance: task error [m, rad] the step may leave unremoved (default 1e-3).
        reach_persist: consecutive updates above it that declare UNREACHABLE (default 20).
        sample_rates: ``"world"`` or ``"relative"``: what the rates of a ``base="moving"``
            sample are (module docstring).
        fast: run :meth:`update` in the compiled kernel (:mod:`control.core.fastpath`) where it
            implements the configuration (``"log"`` orientation, every model joint solved:
            ``base="arm"`` or ``"freedoms"``); False: always the Python code.

    Raises:
        UnknownNameError: an unknown option value, tool frame.
        OptionError: an invalid number, or a base mode the model does not support.
    """

    def __init__(
        self,
        model: object,
        tool_frame: str = "gripper_tip",
        orientation: str = "log",
        task_weights: object = None,
        damping: Damping | tuple[float, float] | None = None,
        limits: str = "clamp",
        on_unreachable: str = "status",
        base: str = "arm",
        *,
        limit_margin: float = 0.02,
        limit_horizon: float = 0.02,
        reach_tolerance: float = 1e-3,
        reach_persist: int = 20,
        sample_rates: str = "world",
        fast: bool = True,
    ):
        self.model = m = getattr(model, "model", model)
        if not isinstance(m, pin.Model):
            raise OptionError(f"model: expected a Pinocchio Model/RobotWrapper, got {type(model).__name__}")
        if m.nq != m.nv:
            raise OptionError(f"model: expected nq == nv (no free-flyer), got nq={m.nq}, nv={m.nv}")
        self.data = m.createData()
        if not isinstance(tool_frame, str) or not m.existFrame(tool_frame):
            raise UnknownNameError("frame", tool_frame, [f.name for f in m.frames])
        self.tool_frame = tool_frame
        self._fid = m.getFrameId(tool_frame)
        #: Pinocchio frame id of the tool frame
        self.frame_id = self._fid
        self.orientation = _choice(orientation, ORIENTATIONS, "orientation")
        self._orient = _ORIENTATION_FUNCS[self.orientation]
        self.limits = _choice(limits, LIMIT_MODES, "limits")
        self.on_unreachable = _choice(on_unreachable, UNREACHABLE_MODES, "on_unreachable")
        self.base = _choice(base, BASE_MODES, "base")
        self.sample_rates = _choice(sample_rates, SAMPLE_RATES, "sample_rates")
        try:
            d = Damping(*(damping if damping is not None else Damping()))
        except TypeError as exc:
            raise OptionError(f"damping: expected Damping(epsilon, lambda_max), got {damping!r}") from exc
        self.damping = Damping(as_positive(d.epsilon, "damping.epsilon"),
                               as_positive(d.lambda_max, "damping.lambda_max"))  # fmt: skip
        self.limit_margin = _nonneg(limit_margin, "limit_margin", "rad")
        self.limit_horizon = _nonneg(limit_horizon, "limit_horizon", "s")
        self.reach_tolerance = as_positive(reach_tolerance, "reach_tolerance", "m, rad")
        if not (isinstance(reach_persist, int) and reach_persist >= 1):
            raise OptionError(f"reach_persist: expected an integer >= 1, got {reach_persist!r}")
        self.reach_persist = reach_persist
        self._set_weights(task_weights)
        self._set_joints()
        self._set_reach()
        self._set_kernel(bool(fast))
        self.reset()

    # -- construction helpers

    def _set_weights(self, task_weights: object) -> None:
        if task_weights is None:
            tw = TaskWeights.identity()
        elif isinstance(task_weights, TaskWeights):
            tw = task_weights
        else:
            a = np.asarray(task_weights, dtype=np.float64)
            tw = TaskWeights.diagonal(a) if a.ndim == 1 else TaskWeights(a)
        self.task_weights = tw
        self._W = None if (tw.is_identity or tw.error_only) else tw.W
        self._K = np.diag(tw.W).copy() if tw.error_only else None

    def _set_joints(self) -> None:
        m = self.model
        names = list(m.names)[1:]
        present = [n for n in PLANAR_BASE if n in names]
        if self.base == "moving" and present != list(PLANAR_BASE):
            raise OptionError(f"base='moving' needs a planar model (joints {PLANAR_BASE}), got {names}")
        if self.base == "freedoms" and not present:
            raise OptionError(f"base='freedoms' needs base joints ({PLANAR_BASE}), got joints {names}")
        if self.base == "arm" and ("base_x" in present or "base_y" in present):
            raise OptionError("base='arm' is for fixed and yaw models; planar ones need 'moving'|'freedoms'")
        vidx = {n: m.joints[m.getJointId(n)].idx_v for n in names}
        if self.base == "moving":
            self._base_idx = np.array([vidx[n] for n in PLANAR_BASE])
            solved = [n for n in names if n not in PLANAR_BASE]
        else:
            self._base_idx = None
            solved = names
        #: names of the solved joints (the order of q, dq and the outputs)
        self.joint_names = tuple(solved)
        self._idx = np.array([vidx[n] for n in solved])
        #: their indices in the model's velocity (= configuration) vector
        self.v_indices = self._idx.copy()
        self.n = len(solved)
        self._contiguous = bool(np.all(np.diff(self._idx) == 1))
        self._sl = slice(int(self._idx[0]), int(self._idx[-1]) + 1) if self._contiguous else self._idx
        lo = m.lowerPositionLimit[self._idx]
        hi = m.upperPositionLimit[self._idx]
        self._lo = (lo + self.limit_margin).tolist()
        self._hi = (hi - self.limit_margin).tolist()
        self._qf = np.zeros(m.nq)
        self._vf = np.zeros(m.nv)
        self._a0 = np.zeros(m.nv)
        self._shape = (self.n,)
        #: the solved joints are all the model's, in order: the Jacobian is used unsliced
        self._all_columns = self._base_idx is None and np.array_equal(self._idx, np.arange(m.nv))

    def _set_reach(self) -> None:
        """Shoulder joint and reach bound (module docstring); inf if a solved joint is prismatic."""
        m = self.model
        jid = m.frames[self._fid].parentJoint
        chain = []
        while jid > 0:
            chain.append(jid)
            jid = m.parents[jid]
        chain.reverse()
        solved_ids = [m.getJointId(n) for n in self.joint_names]
        first = next((j for j in chain if j in solved_ids), None)
        prismatic = any(m.joints[j].shortname().startswith("JointModelP") for j in chain if j in solved_ids)
        if first is None or prismatic:
            self._shoulder, self.shoulder, self.reach = None, None, math.inf
            return
        k = chain.index(first)
        L = sum(float(np.linalg.norm(m.jointPlacements[j].translation)) for j in chain[k + 1 :])
        self.reach = L + float(np.linalg.norm(m.frames[self._fid].placement.translation))
        # the shoulder's origin is on its own axis, and the joints before it are fixed (or, for
        # base="moving", at their zero state): it is a constant point of the reference frame
        d = m.createData()
        pin.forwardKinematics(m, d, pin.neutral(m))
        #: shoulder position [m], reference frame (world, or B for base="moving")
        self.shoulder = d.oMi[first].translation.copy()
        self._shoulder = tuple(self.shoulder.tolist())

    def _set_kernel(self, fast: bool) -> None:
        self._kernel = None
        self._last_compiled = False
        if not (fast and fastpath.available() and self.orientation == "log" and self._all_columns
                and fastpath.unsupported_joint(self.model) is None):  # fmt: skip
            return
        weighting = 2 if self._K is not None else (1 if self._W is not None else 0)
        W = self._W if self._W is not None else np.zeros((0, 6))
        K = self._K if self._K is not None else np.zeros(0)
        self._kernel = fastpath.ext.GuidanceKernel(
            fastpath.model_spec(self.model, self._fid), weighting, W, K, self.damping.epsilon,
            self.damping.lambda_max, LIMIT_MODES.index(self.limits) + 1 if self.limits != "off" else 0,
            self.limit_horizon, np.array(self._lo), np.array(self._hi), self.reach_tolerance)  # fmt: skip
        self._info = np.empty(4)
        self._X_shape = (self.n, 3)

    @property
    def compiled(self) -> bool:
        """Whether :meth:`update` runs in the compiled kernel (:mod:`control.core.fastpath`)."""
        return self._kernel is not None

    def last_tool_pose(self) -> pin.SE3:
        """The tool pose [m] in the reference frame (world, or B for ``base="moving"``) at the
        configuration of the last :meth:`update` (a copy)."""
        if self._last_compiled:
            return pin.SE3(self._kernel.last_pose())
        return self.data.oMf[self._fid].copy()

    def last_jacobian(self) -> np.ndarray:
        """The world-aligned tool Jacobian (6, nv) [m/rad, rad/rad] of all the model's joints
        at the configuration of the last :meth:`update` (unweighted, a copy)."""
        if self._last_compiled:
            return self._kernel.last_jacobian()
        return pin.getFrameJacobian(self.model, self.data, self._fid, _LWA)

    def reset(self) -> None:
        """Forget the history (the count of updates with an irreducible task error)."""
        self._persist = 0

    # -- analysis helpers (allocate; not for the loop)

    def _full_q(self, q: np.ndarray) -> np.ndarray:
        if self.base != "moving":
            return q
        qf = np.zeros(self.model.nq)
        qf[self._idx] = q
        return qf

    def jacobian(self, q: object) -> np.ndarray:
        """The world-aligned tool Jacobian of the solved joints at q (6, n), unweighted."""
        q = as_vector(q, self.n, "q", "rad")
        J = pin.computeFrameJacobian(self.model, self.model.createData(), self._full_q(q), self._fid, _LWA)
        return J[:, self._idx]

    def pseudo_inverse(self, q: object) -> tuple[np.ndarray, np.ndarray, float, float]:
        """``(J_w, J_w⁺, σ_min, λ)`` at q: the weighted Jacobian and its damped inverse (n, k)."""
        J = self.jacobian(q)
        Jw = J if self._W is None else self._W.dot(J)
        k = Jw.shape[0]
        X, sigma, lam, _ = self._solve(Jw, np.eye(k))
        return Jw, X, sigma, lam

    # -- the update

    def update(
        self,
        q: object,
        dq: object,
        sample: CartesianSample,
        base_velocity: object = None,
        base_acceleration: object = None,
    ) -> GuidanceResult:
        """Joint targets for the desired state ``sample`` at the measured ``(q, dq)``.

        Args:
            q: solved joint positions (n,) [rad, m] (the arm joints for ``base="moving"``).
            dq: their velocities (n,) [rad/s, m/s].
            sample: desired effector state (:class:`~control.core.trajectories.CartesianSample`),
                world frame (B for ``base="moving"``, see the module docstring).
            base_velocity: ``base="moving"`` only: ``(vx, vy, wz)`` [m/s, m/s, rad/s], the
                base's velocity in B (required with ``sample_rates="world"``).
            base_acceleration: ``base="moving"`` only: ``(ax, ay, dwz)`` [m/s², m/s², rad/s²],
                the acceleration of B's origin in B axes and the yaw acceleration (default 0).

        Returns:
            :class:`GuidanceResult`.

        Raises:
            ShapeError, NonFiniteError: malformed q, dq, sample or base velocity (the message
                names the argument).
            UnreachableError: out of reach with ``on_unreachable="raise"``.
        """
        q, dq = self._check_q(q, "q", "rad"), self._check_q(dq, "dq", "rad/s")
        p_d, R_d, v_d, w_d, a_d, dw_d = _sample_fields(sample)
        if self._kernel is not None and base_velocity is None and base_acceleration is None:
            result = self._update_compiled(q, dq, sample, p_d, R_d, v_d, w_d, a_d, dw_d)
            if result is not None:
                return result
        self._last_compiled = False
        if self._base_idx is None and base_velocity is None:
            qf, vf = q, dq
        else:
            qf, vf = self._state(q, dq, base_velocity)
        m, d, fid = self.model, self.data, self._fid
        pin.forwardKinematics(m, d, qf, vf, self._a0)
        pin.computeJointJacobians(m, d)
        M = pin.updateFramePlacement(m, d, fid)
        Jf = pin.getFrameJacobian(m, d, fid, _LWA)
        e_R, flags = self._orient(R_d, M.rotation)
        pl = p_d.tolist()
        Bt = self._rhs(pl, v_d, w_d, a_d, dw_d, M.translation, e_R, sample)
        J = Jf if self._all_columns else Jf[:, self._sl]
        if self._base_idx is not None and self.sample_rates == "world":
            self._cancel_base(Jf, Bt, base_acceleration)
        return self._finish(q, J, Bt, pl, flags)

    def _update_compiled(self, q, dq, sample, p_d, R_d, v_d, w_d, a_d, dw_d) -> GuidanceResult | None:
        """:meth:`update` in the compiled kernel; None when the Python code must take over (a
        joint predicted out of its limits with ``limits="redirect"``)."""
        X = np.empty(self._X_shape)
        e_x = np.empty(6)
        info = self._info
        fl = self._kernel.update(q, dq, p_d, R_d, v_d, w_d, a_d, dw_d, X, e_x, info)
        if fl & _K_NONFINITE:
            _sample_fields(sample, full=True)  # raises, naming the field
            raise NonFiniteError("sample: overflow in the task error or rates")
        if fl & _K_REDIRECT:
            return None
        self._last_compiled = True
        info = self._info.tolist()
        return self._result_from_kernel(fl, X, e_x, info, self._reach_decision(info[3], p_d.tolist()))

    def _result_from_kernel(self, fl: int, X: np.ndarray, e_x: np.ndarray, info: list[float],
                            unreachable: bool) -> GuidanceResult:  # fmt: skip
        """The :class:`GuidanceResult` of a compiled update (flags, X = [e_θ, q̇_d, q̈_d], task
        error, [σ_min, λ, √det G, residual], the UNREACHABLE decision)."""
        sigma, lam, manip, residual = info
        flags = fl & 0xFF
        limited: tuple[str, ...] = ()
        mask = fl >> _K_SHIFT
        if mask:
            limited = tuple(name for j, name in enumerate(self.joint_names) if mask >> j & 1)
        if unreachable:
            flags |= _UNREACHABLE
        return GuidanceResult(X[:, 0], X[:, 1], X[:, 2], e_x, manip, sigma, lam, _STATUS[flags], limited,
                              residual)  # fmt: skip

    def _rhs(self, pl, v_d, w_d, a_d, dw_d, p, e_R, sample) -> np.ndarray:
        """Rows ``[x_d − x; ẋ_d; ẍ_d − J̇q̇]`` (3, 6); checks that the sample was finite.

        ``pl``: ``p_d`` as a list (the per-joint arithmetic is done on Python floats: cheaper
        than a dozen small numpy calls)."""
        pc, er = p.tolist(), e_R.tolist()
        a, dw = a_d.tolist(), dw_d.tolist()
        j = pin.getFrameClassicalAcceleration(self.model, self.data, self._fid, _LWA).vector.tolist()
        rows = [pl[0] - pc[0], pl[1] - pc[1], pl[2] - pc[2], er[0], er[1], er[2]]
        rows += v_d.tolist() + w_d.tolist()
        rows += [a[0] - j[0], a[1] - j[1], a[2] - j[2], dw[0] - j[3], dw[1] - j[4], dw[2] - j[5]]
        if not _isfinite(sum(rows)):
            _sample_fields(sample, full=True)  # raises, naming the field
            raise NonFiniteError(f"sample: overflow in the task error or rates {rows}")
        return np.fromiter(rows, np.float64, 18).reshape(3, 6)

    def _finish(self, q, J, Bt, pl, flags) -> GuidanceResult:
        e_x = Bt[0]
        B = Bt.T
        if self._K is not None:  # thesis eq. (72) literally: K on the pose error only
            B = np.array((self._K * e_x, Bt[1], Bt[2])).T
        elif self._W is not None:
            J, B = self._W.dot(J), self._W.dot(B)
        X, sigma, lam, manip = self._solve(J, B)
        if lam > 0.0:
            flags |= _NEAR_SINGULAR
        limited: tuple[str, ...] = ()
        if self.limits != "off":
            X, limited = self._limit(q, J, B, X)
            if limited:
                flags |= _JOINT_LIMIT
        e_q, dq_d, ddq_d = X[:, 0], X[:, 1], X[:, 2]
        residual, unreachable = self._reachability(J, B[:, 0], e_q, pl)
        if unreachable:
            flags |= _UNREACHABLE
        return GuidanceResult(e_q, dq_d, ddq_d, e_x, manip, sigma, lam, _STATUS[flags], limited, residual)

    # -- pieces of the update

    def _check_q(self, x: object, name: str, unit: str) -> np.ndarray:
        if type(x) is _NDARRAY and x.shape == self._shape and x.dtype is _F64:
            if _isfinite(sum(x.tolist())):
                return x
        return as_vector(x, self.n, name, unit)

    def _state(self, q: np.ndarray, dq: np.ndarray, base_velocity: object) -> tuple[np.ndarray, np.ndarray]:
        """Full model configuration and velocity (moving base: q_base = 0, v_base known)."""
        if self._base_idx is None:
            if base_velocity is not None:
                raise OptionError(f"base_velocity: only for base='moving', this guidance has {self.base!r}")
            return q, dq
        qf, vf = self._qf, self._vf
        qf[self._sl] = q
        vf[self._sl] = dq
        if self.sample_rates == "world":
            if base_velocity is None:
                raise OptionError("base_velocity: required with base='moving' (vx, vy, wz in the base frame)")
            vf[self._base_idx] = _vec3(base_velocity, "base_velocity", "m/s, m/s, rad/s")
        elif base_velocity is not None:
            raise OptionError("base_velocity: not used with sample_rates='relative' (the sample has it)")
        return qf, vf

    def _cancel_base(self, Jf: np.ndarray, Bt: np.ndarray, base_acceleration: object) -> None:
        """Remove the base's contribution in place: ẋ − J_b q̇_b, ẍ − J_b q̈_b (J̇q̇ has v_b)."""
        Jb = Jf[:, self._base_idx]
        Bt[1] -= Jb.dot(self._vf[self._base_idx])
        if base_acceleration is not None:
            Bt[2] -= Jb.dot(_vec3(base_acceleration, "base_acceleration", "m/s², m/s², rad/s²"))

    def _solve(self, J: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, float, float, float]:
        """Damped least squares ``X = J⁺ B`` (J k × n, B k × c); also σ_min, λ, √det G."""
        k, n = J.shape
        tall = k > n
        G = J.T.dot(J) if tall else J.dot(J.T)
        ev = _dsyev(G, 0)[0].tolist()  # compute_v=0 (positional: cheaper to parse)
        sigma = math.sqrt(ev[0]) if ev[0] > 0.0 else 0.0
        det = 1.0
        for x in ev:
            det *= x
        manip = math.sqrt(det) if det > 0.0 else 0.0
        eps, lmax = self.damping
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

    def _limit(self, q, J, B, X) -> tuple[np.ndarray, tuple[str, ...]]:
        """Joint-limit prediction and clamping/redirection (module docstring); X = [e_θ, q̇_d, q̈_d]."""
        h, out = self.limit_horizon, {}
        rows = zip(q.tolist(), X.tolist(), self._lo, self._hi, strict=True)
        for j, (qj, (ej, vj, _), lo, hi) in enumerate(rows):
            x = qj + ej + vj * h
            if x > hi:
                out[j] = 1.0
            elif x < lo:
                out[j] = -1.0
        if not out:
            return X, ()
        X = self._redirect(q, J, B, out) if self.limits == "redirect" else X.copy()
        for j, s in out.items():
            X[j, 0] = min(max(q[j] + X[j, 0], self._lo[j]), self._hi[j]) - q[j]
            if s * X[j, 1] > 0.0:
                X[j, 1] = 0.0
            if s * X[j, 2] > 0.0:
                X[j, 2] = 0.0
        return X, tuple(self.joint_names[j] for j in sorted(out))

    def _redirect(self, q, J, B, out) -> np.ndarray:
        """Re-solve without the limited joints' columns until no further joint is predicted out
        (``out`` is updated); the limited joints are held: back into the band, no motion."""
        h, lo, hi = self.limit_horizon, self._lo, self._hi
        X = np.zeros((self.n, 3))
        for _ in range(self.n):
            keep = [j for j in range(self.n) if j not in out]
            X[:] = 0.0
            if keep:
                X[keep] = self._solve(J[:, keep], B)[0]
            new = {}
            for j in keep:
                x = q[j] + X[j, 0] + X[j, 1] * h
                if x > hi[j] or x < lo[j]:
                    new[j] = 1.0 if x > hi[j] else -1.0
            if not new:
                break
            out.update(new)
        for j in out:
            X[j] = (min(max(q[j], lo[j]), hi[j]) - q[j], 0.0, 0.0)
        return X

    def _reachability(self, J, b, e_q, pl) -> tuple[float, bool]:
        """Residual of the step and the UNREACHABLE decision (module docstring); ``pl``: the
        target position as a list [m]."""
        residual = 0.0
        if b.dot(b) >= self.reach_tolerance**2:
            r = b - J.dot(e_q)
            residual = math.sqrt(r.dot(r))
        return residual, self._reach_decision(residual, pl)

    def _reach_decision(self, residual: float, pl: list[float]) -> bool:
        """UNREACHABLE from the shoulder distance and the persistence of ``residual``; reports it
        as ``on_unreachable`` says."""
        distance, far = math.nan, False
        if self._shoulder is not None:
            x, y, z = pl
            c = self._shoulder
            distance = math.sqrt((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2)
            far = distance > self.reach
        self._persist = self._persist + 1 if residual >= self.reach_tolerance else 0
        unreachable = far or self._persist >= self.reach_persist
        if unreachable and self.on_unreachable != "status":
            self._report(distance, residual, far)
        return unreachable

    def _report(self, distance: float, residual: float, far: bool) -> None:
        if far:
            msg = (f"target out of reach: {distance:.4f} m from the shoulder "
                   f"({self.joint_names[0]}), reach {self.reach:.4f} m")  # fmt: skip
        else:
            msg = (f"target out of reach: a task error of {residual:.3g} [m, rad] the Jacobian cannot "
                   f"reduce for {self._persist} updates (distance {distance:.4f} m from the shoulder, "
                   f"reach {self.reach:.4f} m)")  # fmt: skip
        if self.on_unreachable == "raise":
            raise UnreachableError(msg, distance, self.reach, residual)
        warnings.warn(msg, UnreachableWarning, stacklevel=5)
