"""What a Jacobian guidance update reports, and the options that say how it reports it.

:class:`GuidanceStatus` (the flags of an update), :class:`GuidanceResult` (the joint targets of
thesis eqs. (13), (21), (22) and the diagnostics), :class:`Damping` (the damped-least-squares
parameters), :class:`UnreachableWarning` / :class:`UnreachableError` (a target out of reach) and
the option values of :class:`~control.core.guidance.JacobianGuidance`.  Re-exported by
:mod:`control.core.guidance`.
"""

from __future__ import annotations

import enum
from typing import NamedTuple

import numpy as np

from youbot_model.exceptions import YoubotError

__all__ = [
    "BASE_MODES",
    "LIMIT_MODES",
    "PLANAR_BASE",
    "SAMPLE_RATES",
    "STATUS_FLAGS",
    "UNREACHABLE_MODES",
    "Damping",
    "GuidanceResult",
    "GuidanceStatus",
    "UnreachableError",
    "UnreachableWarning",
]

#: Joint-limit handling of the guidance (``limits=``).
LIMIT_MODES = ("clamp", "redirect", "off")
#: What the guidance does with an unreachable target (``on_unreachable=``).
UNREACHABLE_MODES = ("status", "warn", "raise")
#: Base modes of the guidance (``base=``).
BASE_MODES = ("arm", "moving", "freedoms")
#: What the rates of a ``base="moving"`` sample are (``sample_rates=``).
SAMPLE_RATES = ("world", "relative")
#: Base joints of the planar model, in order (x [m], y [m], yaw [rad]).
PLANAR_BASE = ("base_x", "base_y", "base_yaw")


class GuidanceStatus(enum.IntFlag):
    """What an update found (flags combine).

    * ``OK``: nothing to report.
    * ``NEAR_SINGULAR``: σ_min < ε, the damping is active (tracking is approximate).
    * ``JOINT_LIMIT``: desired motion would leave a joint's limits (see ``limited``).
    * ``UNREACHABLE``: the target is out of reach (see :class:`~control.core.guidance.JacobianGuidance`).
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



#: ``STATUS_FLAGS[i] == GuidanceStatus(i)`` for every combination of the flags: the update looks
#: its status up instead of building an ``IntFlag`` (whose arithmetic is slow) in the loop.
STATUS_FLAGS: tuple[GuidanceStatus, ...] = tuple(GuidanceStatus(i) for i in range(32))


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
    """The output of :meth:`~control.core.guidance.JacobianGuidance.update` (joint vectors over the
    solved joints).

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
