"""The limits an excitation is designed within, the margins it reaches, and fitting into them.

:func:`design_limits` takes a model's URDF limits (positions less a margin, velocities, a chosen
acceleration bound, a fraction of the efforts) as :class:`DesignLimits`;
:func:`limit_margins` measures how far samples stay from each (:class:`LimitMargins`, the effort
by ``pinocchio.rnea`` with the model's viscous friction and its Coulomb friction at its worst
sign); :func:`fit_into_limits` shrinks a
:class:`~control.core.trajectories.periodic.FourierExcitation` about its offset until every
sample of a grid is inside every limit.  Used by :mod:`control.core.trajectories.design`.

Units: SI (rad, rad/s, rad/s², N·m); a prismatic joint's in m, m/s, m/s², N.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from control.core.trajectories.periodic import FourierExcitation
from control.core.trajectories.samples import JointSample
from youbot_model.exceptions import OptionError
from youbot_model.validation import as_positive, as_vector, is_real

__all__ = ["DesignLimits", "LimitMargins", "design_limits", "fit_into_limits", "limit_margins"]

#: Relative safety of the linear kinematic scaling, so that rounding cannot put a sample over.
_SAFETY = 1e-9
_BISECTIONS = 24


class DesignLimits(NamedTuple):
    """The limits an excitation is designed within, per joint (n,) each.

    Attributes:
        lower, upper: position limits less the margin [rad or m].
        velocity: |q̇| bound [rad/s]; acceleration: |q̈| bound [rad/s²].
        effort: |τ| bound [N·m] (inf: none); the nominal torque with the Coulomb friction at its
            worst sign must stay inside.
        margin: the fraction of each joint range kept free at both ends [1].
        effort_scale: the fraction of the URDF's effort limits used [1].
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    effort: np.ndarray
    margin: float
    effort_scale: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (``null`` for an infinite effort bound)."""
        out: dict[str, Any] = {k: [None if not math.isfinite(v) else float(v) for v in getattr(self, k)]
                               for k in ("lower", "upper", "velocity", "acceleration", "effort")}  # fmt: skip
        out.update(margin=self.margin, effort_scale=self.effort_scale)
        return out


def _check_model(model: pin.Model) -> None:
    joints = zip(list(model.names)[1:], list(model.joints)[1:], strict=True)
    bad = [(name, j.shortname()) for name, j in joints if j.nq != 1 or j.nv != 1]
    if bad or model.nv == 0:
        what = f"joint {bad[0][0]!r} of type {bad[0][1]}" if bad else "no joint"
        raise OptionError(f"an excitation design needs one coordinate per joint (revolute or prismatic); the "
                          f"model {model.name!r} has {what}")  # fmt: skip


def _per_joint(x: object, n: int, name: str, unit: str) -> np.ndarray:
    v = np.full(n, float(x)) if is_real(x) else as_vector(x, n, name, unit)  # type: ignore[arg-type]
    if not np.all(np.isfinite(v) & (v > 0.0)):
        raise OptionError(f"{name}: expected positive finite bounds [{unit}], got {x!r}")
    return v


def design_limits(model: pin.Model, margin: float = 0.1, velocity: object = None, acceleration: object = 3.0,
                  effort_scale: float = 0.9) -> DesignLimits:  # fmt: skip
    """The :class:`DesignLimits` of a model from its URDF limits.

    Args:
        model: a ``pinocchio.Model`` with ``nq == nv``.
        margin: fraction of each position range kept free at both ends, in [0, 0.5).
        velocity: |q̇| bound [rad/s], scalar or (n,), each capped at the URDF's velocity limit
            (default: the URDF's limit; 1 rad/s where it has none).
        acceleration: |q̈| bound [rad/s²], scalar or (n,) (the URDF has none; default 3).
        effort_scale: fraction of the URDF's effort limit, in (0, 1] (a joint without one has
            no effort bound).

    Raises:
        OptionError: a model with a multi-coordinate joint, an option out of range.
    """
    _check_model(model)
    n = model.nv
    if not is_real(margin) or not 0.0 <= margin < 0.5:
        raise OptionError(f"margin: expected a fraction in [0, 0.5), got {margin!r}")
    effort_scale = as_positive(effort_scale, "effort_scale", "1", upper=1.0)
    lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    neutral = pin.neutral(model)
    lo = np.where(np.isfinite(lo), lo, neutral - math.pi)
    hi = np.where(np.isfinite(hi), hi, neutral + math.pi)
    if np.any(lo >= hi):
        i = int(np.flatnonzero(lo >= hi)[0])
        raise OptionError(f"joint {i + 1} of {model.name!r} has no position range: [{lo[i]!r}, {hi[i]!r}]")
    span = hi - lo
    vlim = model.velocityLimit
    has_v = np.isfinite(vlim) & (vlim > 0.0)
    vel = np.where(has_v, vlim, 1.0)
    if velocity is not None:
        vel = np.where(has_v, np.minimum(_per_joint(velocity, n, "velocity", "rad/s"), vlim),
                       _per_joint(velocity, n, "velocity", "rad/s"))  # fmt: skip
    elim = model.effortLimit
    eff = np.where(np.isfinite(elim) & (elim > 0.0), effort_scale * elim, math.inf)
    return DesignLimits(lo + margin * span, hi - margin * span, vel.astype(float),
                        _per_joint(acceleration, n, "acceleration", "rad/s^2"), eff, float(margin),
                        effort_scale)  # fmt: skip


class LimitMargins(NamedTuple):
    """The smallest distance to each limit over the samples, per joint (n,); ≥ 0 inside.

    Attributes:
        position: ``min_t min(q − lower, upper − q)`` [rad or m].
        velocity: ``min_t (q̇_max − |q̇|)`` [rad/s]; acceleration: likewise [rad/s²].
        effort: ``min_t (τ_max − |τ_0 + d q̇| − f)`` [N·m] (inf: no effort bound).
        usage: per kind, the largest fraction of the limit used and the joint (1-based) using it
            (position: of the half range about the middle of [lower, upper]).
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    effort: np.ndarray
    usage: dict[str, tuple[float, int]]

    def inside(self) -> bool:
        """Every sample inside every limit."""
        kinds = ("position", "velocity", "acceleration", "effort")
        return all(bool(np.all(getattr(self, k) >= 0.0)) for k in kinds)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        out: dict[str, Any] = {k: [None if not math.isfinite(v) else float(v) for v in getattr(self, k)]
                               for k in ("position", "velocity", "acceleration", "effort")}  # fmt: skip
        out["usage"] = {k: {"fraction": f, "joint": j} for k, (f, j) in self.usage.items()}
        return out


def _friction(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(model.damping, dtype=float).copy(), np.asarray(model.friction, dtype=float).copy()


def _efforts(model: pin.Model, data: pin.Data, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """``|τ_0 + d q̇| + f`` (N, n) [N·m] by ``pinocchio.rnea``."""
    d, f = _friction(model)
    rnea = pin.rnea
    tau = np.empty_like(q)
    for k in range(q.shape[0]):
        tau[k] = rnea(model, data, q[k], dq[k], ddq[k])
    return np.abs(tau + d * dq) + f


def limit_margins(model: pin.Model, sample: JointSample, limits: DesignLimits) -> LimitMargins:
    """The :class:`LimitMargins` of the samples (fields (N, n)); the effort by ``pinocchio.rnea``."""
    q, dq, ddq = (np.asarray(x, dtype=float) for x in sample)
    e = _efforts(model, model.createData(), q, dq, ddq)
    mid, half = 0.5 * (limits.lower + limits.upper), 0.5 * (limits.upper - limits.lower)
    used = {"position": np.abs(q - mid) / half, "velocity": np.abs(dq) / limits.velocity,
            "acceleration": np.abs(ddq) / limits.acceleration, "effort": e / limits.effort}  # fmt: skip
    usage = {}
    for k, u in used.items():
        per = u.max(axis=0)
        usage[k] = (float(per.max()), int(np.argmax(per)) + 1)
    return LimitMargins(np.minimum(q - limits.lower, limits.upper - q).min(axis=0),
                        (limits.velocity - np.abs(dq)).min(axis=0),
                        (limits.acceleration - np.abs(ddq)).min(axis=0),
                        (limits.effort - e).min(axis=0), usage)  # fmt: skip


def fit_into_limits(model: pin.Model, excitation: FourierExcitation, times: np.ndarray, limits: DesignLimits,
                    largest: float = 1.0) -> tuple[FourierExcitation, float]:  # fmt: skip
    """The excitation scaled about its ``q0`` by the largest ``k ≤ largest`` found at which every
    sample of ``times`` is inside every limit, and ``k``.

    The positions, velocities and accelerations scale linearly (their largest ``k`` is exact, less
    a relative 1e-9 against rounding); the effort does not (gravity at ``q0 + k Δq``), so if the
    kinematic ``k`` breaks an effort limit, ``k`` is bisected between 0 (at rest at ``q0``) and it
    (24 halvings; the ``k`` returned is one found inside).

    Raises:
        OptionError: ``q0`` outside the position limits, or holding still at ``q0`` already
            needs more than an effort limit.
    """
    q0 = excitation.q0
    if np.any(q0 < limits.lower) or np.any(q0 > limits.upper):
        i = int(np.flatnonzero((q0 < limits.lower) | (q0 > limits.upper))[0])
        raise OptionError(f"the excitation's offset q0 of joint {i + 1} ({q0[i]:.6g} rad) is outside its "
                          f"limits [{limits.lower[i]:.6g}, {limits.upper[i]:.6g}] rad")  # fmt: skip
    q, dq, ddq = excitation.sample_many(times)
    dqs = q - q0
    with np.errstate(divide="ignore", over="ignore"):
        up = np.where(dqs > 0.0, (limits.upper - q0) / dqs, math.inf)
        down = np.where(dqs < 0.0, (limits.lower - q0) / dqs, math.inf)
        k_kin = min(float(np.min(up, initial=math.inf)), float(np.min(down, initial=math.inf)),
                    float(np.min(limits.velocity / np.abs(dq), initial=math.inf)),
                    float(np.min(limits.acceleration / np.abs(ddq), initial=math.inf)))  # fmt: skip
    k_top = min(largest, k_kin * (1.0 - _SAFETY))
    data = model.createData()

    def slack(k: float) -> np.ndarray:
        return limits.effort - _efforts(model, data, q0 + k * dqs, k * dq, k * ddq).max(axis=0)

    if np.all(slack(k_top) >= 0.0):
        return excitation.scaled(k_top), k_top
    rest = slack(0.0)
    if np.any(rest < 0.0):
        i = int(np.argmin(rest))
        raise OptionError(f"holding still at the excitation's offset q0 already needs more than joint "
                          f"{i + 1}'s effort limit {limits.effort[i]:.4g} N*m (gravity plus Coulomb "
                          "friction)")  # fmt: skip
    lo, hi = 0.0, k_top
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.all(slack(mid) >= 0.0) else (lo, mid)
    return excitation.scaled(lo), lo
