"""Orientation errors of the Jacobian guidance: ``e_R`` [rad], world frame, for ``R_d`` and ``R``.

The pose error of :class:`~control.core.guidance.JacobianGuidance` is ``x_d − x = [p_d − p; e_R]``
[m, rad] with ``e_R`` one of three orientation errors (:data:`ORIENTATIONS`):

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

The flags are the ``ORIENTATION_*`` bits of
:class:`~control.core.guidance_results.GuidanceStatus`.  Re-exported by :mod:`control.core.guidance`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from control.core.guidance_results import STATUS_FLAGS, GuidanceStatus
from control.core.trajectories.checks import as_rotation
from youbot_model.exceptions import UnknownNameError
from youbot_model.screws import exp_coords_eq9

__all__ = ["ORIENTATIONS", "ORIENTATION_ERRORS", "ORIENTATION_TOL", "orientation_error", "zyz_angles"]

#: The orientation errors of the guidance (``orientation=``).
ORIENTATIONS = ("log", "exp9", "zyz")
#: |sin θ| (eq. 9) or sin β (ZYZ) below which the orientation coordinates are called singular.
ORIENTATION_TOL = 1e-6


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
        R: 3x3 rotation matrix (checked by
            :func:`~control.core.trajectories.checks.as_rotation`: OptionError otherwise).

    Returns:
        ``(α, β, γ, singular)`` [rad]; ``singular`` is True at gimbal lock
        (``sin β < ORIENTATION_TOL``) or when the saturation changed α or γ.
    """
    return _zyz(as_rotation(R, "R"))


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


#: The orientation errors by name, unchecked: ``ORIENTATION_ERRORS[method](R_d, R)`` is
#: ``(e_R [rad] (3,), flags)`` for two 3x3 float64 rotation matrices, ``flags`` the
#: ``ORIENTATION_*`` bits of :class:`~control.core.guidance_results.GuidanceStatus` as an int
#: (what :func:`orientation_error` returns, without its input checks: for the guidance's loop).
ORIENTATION_ERRORS: dict[str, Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, int]]] = {
    "log": _log_error, "exp9": _exp9_error, "zyz": _zyz_error}  # fmt: skip


def orientation_error(R_d: object, R: object, method: str = "log") -> tuple[np.ndarray, GuidanceStatus]:
    """The orientation error ``e_R`` [rad] (world frame) of the guidance, for R_d and R (3x3).

    Args:
        R_d: desired orientation (tool axes in world coordinates).
        R: actual orientation.
        method: ``"log"``, ``"exp9"`` or ``"zyz"`` (see the module docstring).

    Returns:
        ``(e_R, flags)``: a finite 3-vector and the ``ORIENTATION_*`` flags raised.

    Raises:
        ShapeError, NonFiniteError: not a finite 3x3 matrix.
        OptionError: not a rotation (:func:`~control.core.trajectories.checks.as_rotation`:
            orthonormal within 1e-6, det > 0).
    """
    if method not in ORIENTATION_ERRORS:
        raise UnknownNameError("orientation", method, ORIENTATIONS)
    e, f = ORIENTATION_ERRORS[method](as_rotation(R_d, "R_d"), as_rotation(R, "R"))
    return e, STATUS_FLAGS[f]
