"""Can the arm follow a reference?  Its torque, speed and range, checked before a run.

::

    check = check_reference(model, reference, duration=10.0)
    check.feasible, check.violations, print(check.report())

:func:`check_reference` samples a joint-space reference (anything whose ``sample(t)`` returns
``q`` [rad], ``q̇`` [rad/s], ``q̈`` [rad/s²], a :class:`~control.core.trajectories.JointSample`;
``sample_many(times)`` is used when the reference has it) every ``period`` over
``[0, duration]`` and computes what following it exactly demands — the inverse dynamics of
thesis eq. (24)::

    τ(t) = M(q) q̈ + C(q, q̇) q̇ + g(q) + F(q̇),    F(q̇) = d ⊙ q̇ + f ⊙ sgn(q̇)

(:func:`youbot_model.dynamics.inverse_dynamics`: Pinocchio's RNEA, plus the model's viscous
``damping`` d and Coulomb ``friction`` f with the exact sign of q̇, thesis eq. 41; ``friction=False``
leaves F out) — and compares, joint by joint and sample by sample:

* ``effort``: ``|τ|`` with ``model.effortLimit`` [N·m];
* ``velocity``: ``|q̇|`` with ``model.velocityLimit`` [rad/s];
* ``position``: ``q`` with ``[lowerPositionLimit, upperPositionLimit]`` [rad], as the ratio
  ``|q − c| / h`` (c, h: the range's centre and half-width; 1 at a limit), for the joints with one
  coordinate.

Each ratio is the demand over the limit; a joint whose peak ratio exceeds ``1 − margin`` violates
that limit (``margin``: the fraction of each limit kept in reserve, e.g. for the feedback).  A
limit that is not a positive finite number, or is at least :data:`UNLIMITED` (Pinocchio's default
for a joint given none, the largest double), is not checked: its ratio is NaN.

The result, a :class:`ReferenceCheck`, carries its own verdict: the per-joint peak ratios, the
violations (each with the joint, the time of its worst sample, the demand, the limit, the ratio,
and how many samples exceeded it from when), ``feasible`` (no violation) and a readable
:meth:`~ReferenceCheck.report`.  A reference the check passes can still saturate in closed loop
(the feedback adds torque to correct errors): the run's own account of that is
:mod:`control.core.saturation`.

Cartesian references are refused: the joint targets of the Jacobian guidance depend on the
measured state, so their demand is that of a run (:func:`control.sim.simulation.simulate`, its
``saturation_episodes`` metric).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from control.core.saturation import joint_names
from youbot_model import dynamics
from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError
from youbot_model.models import as_model
from youbot_model.validation import is_real

__all__ = ["CHECKS", "MAX_SAMPLES", "UNLIMITED", "ReferenceCheck", "Violation", "check_reference"]

#: The limits checked, in the order of the report.
CHECKS = ("effort", "velocity", "position")
#: Most samples one check takes (a longer period covers a longer duration).
MAX_SAMPLES = 1_000_000
#: Limits at or above this value are "none" (Pinocchio's default is the largest double).
UNLIMITED = 1e300


class Violation(NamedTuple):
    """A limit that a reference exceeds on one joint (its worst sample).

    Attributes:
        joint: the joint's name.
        dof: its index in the velocity vector (``0 .. nv − 1``).
        what: ``"effort"``, ``"velocity"`` or ``"position"`` (:data:`CHECKS`).
        t: time of the worst sample [s].
        demand: the demand there: τ [N·m], q̇ [rad/s] or q [rad] (signed; N, m/s, m for a
            prismatic joint).
        limit: the limit it exceeds: τ_max, q̇_max (positive) or the position bound it is beyond.
        ratio: demand over limit (position: ``|q − c| / h``), > ``1 − margin``.
        t_first: time of the first sample beyond ``1 − margin`` [s].
        samples: how many samples are beyond it.
    """

    joint: str
    dof: int
    what: str
    t: float
    demand: float
    limit: float
    ratio: float
    t_first: float
    samples: int

    def describe(self, unit: str = "") -> str:
        """One line, e.g. ``arm_joint_5 effort: 1.285 N·m, limit 1 N·m (128.5 %) at t = 0 s ...``."""
        u = f" {unit}" if unit else ""
        return (f"{self.joint} {self.what}: {self.demand:.4g}{u}, limit {self.limit:.4g}{u} "
                f"({100 * self.ratio:.1f} %) at t = {self.t:.6g} s; {self.samples} samples beyond from "
                f"t = {self.t_first:.6g} s")  # fmt: skip


@dataclass(frozen=True, eq=False)
class ReferenceCheck:
    """What :func:`check_reference` found (module docstring); SI units, one entry per joint.

    Attributes:
        joint_names: the joints (velocity coordinates), ``nv`` names.
        t: the sample times (N,) [s].
        torque: the demand τ at those times (N, nv) [N·m].
        effort_ratio: peak ``|τ| / τ_max`` per joint (NaN: no limit).
        velocity_ratio: peak ``|q̇| / q̇_max`` per joint (NaN: no limit).
        position_ratio: peak ``|q − c| / h`` per joint (NaN: no finite range, or not a one-coordinate
            joint).
        violations: the limits exceeded, worst ratio first.
        margin: the fraction of each limit kept in reserve (a violation: ratio > 1 − margin).
        friction: whether the demand includes the model's friction.
        period: the sampling period [s].
        units: per joint, the units of (torque, velocity, position).
    """

    joint_names: tuple[str, ...]
    t: np.ndarray
    torque: np.ndarray
    effort_ratio: np.ndarray
    velocity_ratio: np.ndarray
    position_ratio: np.ndarray
    violations: tuple[Violation, ...]
    margin: float
    friction: bool
    period: float
    units: tuple[tuple[str, str, str], ...]

    @property
    def feasible(self) -> bool:
        """No limit exceeded: every checked peak ratio is at most ``1 − margin``."""
        return not self.violations

    @property
    def peak_ratio(self) -> float:
        """The largest checked ratio over every joint and limit (the check's worst "residual":
        ≤ 1 − margin when feasible); NaN when nothing was checked."""
        r = np.concatenate([self.effort_ratio, self.velocity_ratio, self.position_ratio])
        r = r[np.isfinite(r)]
        return float(r.max()) if r.size else math.nan

    @property
    def worst(self) -> Violation | None:
        """The violation of the highest ratio, or None."""
        return self.violations[0] if self.violations else None

    @property
    def message(self) -> str:
        """One line: the verdict and the worst violation."""
        span = f"t = 0 … {self.t[-1]:.6g} s, {self.t.size} samples"
        if self.feasible:
            return f"feasible: every limit holds ({span}; peak ratio {100 * self.peak_ratio:.1f} %)"
        w = self.violations[0]
        unit = self.units[w.dof][CHECKS.index(w.what)]
        return f"infeasible: {len(self.violations)} limit(s) exceeded ({span}); worst: {w.describe(unit)}"

    def ratios(self, what: str) -> np.ndarray:
        """The per-joint peak ratios of one of :data:`CHECKS` (a copy)."""
        if what not in CHECKS:
            raise OptionError(f"what: expected one of {', '.join(CHECKS)}, got {what!r}")
        return np.array(getattr(self, f"{what}_ratio"))

    def report(self) -> str:
        """The check as a readable table: the verdict, each joint's peak ratios (``!``: beyond
        ``1 − margin``; ``-``: not checked), then every violation, worst first."""
        lim = 1.0 - self.margin
        friction = "included" if self.friction else "left out"
        head = [f"reference check: {self.message}",
                f"  sampled every {self.period:.6g} s; friction {friction}; margin {100 * self.margin:.3g} % "
                f"(a limit holds up to {100 * lim:.4g} % of it)"]  # fmt: skip
        width = max(len("joint"), *(len(n) for n in self.joint_names))
        rows = ["  peak demand / limit per joint (position: |q − centre| / half-range):",
                f"  {'joint':<{width}}  {'effort':>10}  {'velocity':>10}  {'position':>10}"]
        for j, name in enumerate(self.joint_names):
            cells = []
            for r in (self.effort_ratio[j], self.velocity_ratio[j], self.position_ratio[j]):
                cells.append(f"{'-':>9} " if not math.isfinite(r) else
                             f"{100 * r:>7.1f} %{'!' if r > lim else ' '}")  # fmt: skip
            rows.append(f"  {name:<{width}}  " + "  ".join(cells).rstrip())
        tail = []
        if self.violations:
            tail.append("violations (worst first):")
            for v in self.violations:
                tail.append("  " + v.describe(self.units[v.dof][CHECKS.index(v.what)]))
        return "\n".join([*head, *rows, *tail])


def _real(x: object, name: str, what: str) -> float:
    """``x`` as a finite float > 0, or :class:`OptionError` naming it and ``what`` it is."""
    if not (is_real(x) and float(x) > 0.0):  # type: ignore[arg-type]
        raise OptionError(f"{name}: expected {what} > 0 [s] (a finite number), got {x!r}")
    return float(x)  # type: ignore[arg-type]


def _times(duration: float, period: float) -> np.ndarray:
    """0, period, 2 period, ... up to ``duration`` [s], and ``duration`` itself."""
    n = math.floor(duration / period * (1.0 + 1e-12)) + 1
    if n + 1 > MAX_SAMPLES:
        raise OptionError(f"period: {period!r} s over a duration of {duration!r} s makes {n} samples, more "
                          f"than {MAX_SAMPLES}; expected a longer period")  # fmt: skip
    t = period * np.arange(n, dtype=np.float64)
    if duration - t[-1] > 1e-9 * period:
        t = np.append(t, duration)
    return t


def _samples(reference: Any, t: np.ndarray, nq: int, nv: int) -> list[np.ndarray]:
    """The reference at times ``t``: q (N, nq), q̇ (N, nv), q̈ (N, nv), checked."""
    fields = (("q", nq, "rad"), ("dq", nv, "rad/s"), ("ddq", nv, "rad/s²"))
    many = getattr(reference, "sample_many", None)
    if callable(many):
        where = f"reference.sample_many(times) ({t.size} times)"
        s = many(t)
        out = [_field(s, name, where) for name, _, _ in fields]
        for a, (name, n, unit) in zip(out, fields, strict=True):
            if a.shape != (t.size, n):
                raise ShapeError(f"{where}.{name}: expected shape ({t.size}, {n}) [{unit}], got {a.shape}")
    else:
        out = [np.empty((t.size, n)) for _, n, _ in fields]
        for k, tk in enumerate(t.tolist()):
            s, where = reference.sample(tk), f"reference.sample({tk:.6g})"
            for a, (name, n, unit) in zip(out, fields, strict=True):
                v = _field(s, name, where)
                if v.shape != (n,):
                    raise ShapeError(f"{where}.{name}: expected shape ({n},) [{unit}], got {v.shape}")
                a[k] = v
    for a, (name, _, unit) in zip(out, fields, strict=True):
        bad = ~np.isfinite(a).all(axis=1)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise NonFiniteError(f"reference: {name} at t = {t[k]:.6g} s: expected finite values [{unit}], "
                                 f"got {np.array2string(a[k])}")  # fmt: skip
    return out


def _field(sample: Any, name: str, where: str) -> np.ndarray:
    value = getattr(sample, name, None)
    if value is None:
        raise OptionError(f"{where}: expected a joint sample with q [rad], dq [rad/s], ddq [rad/s²] (a "
                          f"JointSample), got a {type(sample).__name__}; a Cartesian reference's joint "
                          "targets depend on the measured state: simulate it (control.sim.simulate) and "
                          "read its saturation_episodes")  # fmt: skip
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{where}.{name}: expected numbers, got {value!r:.80}") from exc


def _limit(x: np.ndarray) -> np.ndarray:
    """The limits with "none" (non-positive, non-finite, ≥ :data:`UNLIMITED`) as NaN."""
    x = np.asarray(x, dtype=np.float64).copy()
    x[~(np.isfinite(x) & (x > 0.0) & (x < UNLIMITED))] = np.nan
    return x


def _units(model: pin.Model) -> tuple[tuple[str, str, str], ...]:
    """Per velocity coordinate, the units of (torque, velocity, position): N, m/s, m for a
    prismatic joint, N·m, rad/s, rad otherwise."""
    out = []
    for jid in range(1, model.njoints):
        kind = model.joints[jid].shortname()
        prismatic = kind in ("JointModelPX", "JointModelPY", "JointModelPZ") or "Prismatic" in kind
        out.extend([("N", "m/s", "m") if prismatic else ("N·m", "rad/s", "rad")] * model.joints[jid].nv)
    return tuple(out)


def _ranges(model: pin.Model) -> dict[int, tuple[int, float, float]]:
    """Per velocity index of a one-coordinate joint with a finite range: (its q index, lower,
    upper) [rad or m]."""
    lo, hi = np.asarray(model.lowerPositionLimit, float), np.asarray(model.upperPositionLimit, float)
    out = {}
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        if jm.nq == jm.nv == 1:
            a, b = float(lo[jm.idx_q]), float(hi[jm.idx_q])
            if math.isfinite(a) and math.isfinite(b) and 0.0 < b - a < UNLIMITED:
                out[jm.idx_v] = (jm.idx_q, a, b)
    return out


def _violation(name: str, j: int, what: str, t: np.ndarray, demand: np.ndarray, ratio: np.ndarray,
               limit: float, allowed: float) -> Violation:  # fmt: skip
    """The :class:`Violation` of joint ``j`` from its column of demands and ratios."""
    k = int(np.argmax(ratio))
    beyond = np.flatnonzero(ratio > allowed)
    return Violation(name, j, what, float(t[k]), float(demand[k]), float(limit), float(ratio[k]),
                     float(t[beyond[0]]), int(beyond.size))  # fmt: skip


def _peaks(r: np.ndarray) -> np.ndarray:
    """Column maxima of ``r`` (N, n); NaN for a column that is not checked (NaN)."""
    out = np.full(r.shape[1], np.nan)
    ok = np.isfinite(r).all(axis=0)
    if r.shape[0]:
        out[ok] = r[:, ok].max(axis=0)
    return out


def check_reference(model: object, reference: Any, duration: float, period: float = 1e-3,
                    friction: bool = True, margin: float = 0.0) -> ReferenceCheck:  # fmt: skip
    """Where a joint-space reference needs more torque, speed or range than the arm has (module
    docstring).

    Args:
        model: a ``pinocchio.Model`` or ``RobotWrapper`` (e.g. ``youbot_model.load()``): the
            dynamics, limits and friction.
        reference: a joint trajectory: ``sample(t)`` → ``q`` (nq,) [rad], ``dq``, ``ddq`` (nv,)
            [rad/s, rad/s²]; ``sample_many(times)`` is used if it has one.
        duration: the span checked, ``[0, duration]`` [s], finite and > 0.
        period: the sampling period [s] (default the 1 ms control period), > 0; at most
            :data:`MAX_SAMPLES` samples.
        friction: include the model's viscous and Coulomb friction in the demand.
        margin: fraction of each limit kept in reserve, in [0, 1).

    Returns:
        :class:`ReferenceCheck`.

    Raises:
        OptionError: a bad option, a model that is neither, or a reference without joint samples.
        ShapeError: samples of the wrong shape; NonFiniteError: a NaN or infinite sample.
    """
    m = as_model(model)
    if not callable(getattr(reference, "sample", None)):
        raise OptionError(f"reference: expected a joint trajectory with sample(t) -> JointSample, got "
                          f"{type(reference).__name__}")  # fmt: skip
    duration = _real(duration, "duration", "a duration")
    period = _real(period, "period", "a sampling period")
    if not isinstance(friction, (bool, np.bool_)):
        raise OptionError(f"friction: expected True or False, got {friction!r}")
    if not (is_real(margin) and 0.0 <= margin < 1.0):
        raise OptionError(f"margin: expected a fraction of the limits in [0, 1), got {margin!r}")
    t = _times(duration, period)
    Q, DQ, DDQ = _samples(reference, t, m.nq, m.nv)
    data, with_friction = m.createData(), bool(friction)
    tau = np.empty((t.size, m.nv))
    for k in range(t.size):
        tau[k] = dynamics.inverse_dynamics(m, data, Q[k], DQ[k], DDQ[k], friction=with_friction)
    names, allowed = joint_names(m), 1.0 - float(margin)
    effort, speed, ranges = _limit(m.effortLimit), _limit(m.velocityLimit), _ranges(m)
    with np.errstate(invalid="ignore"):  # NaN limits: NaN ratios
        r_tau, r_dq = np.abs(tau) / effort, np.abs(DQ) / speed
    r_q, q_v = np.full((t.size, m.nv), np.nan), np.full((t.size, m.nv), np.nan)
    for j, (iq, a, b) in ranges.items():
        q_v[:, j] = Q[:, iq]
        r_q[:, j] = np.abs(Q[:, iq] - 0.5 * (a + b)) / (0.5 * (b - a))
    violations = []
    for j in range(m.nv):
        checks = (("effort", tau, r_tau, effort[j]), ("velocity", DQ, r_dq, speed[j]),
                  ("position", q_v, r_q, math.nan))
        for what, demand, ratio, limit in checks:
            col = ratio[:, j]
            if not (np.isfinite(col).all() and col.max() > allowed):
                continue
            if what == "position":  # the bound on the side of the worst sample
                _, a, b = ranges[j]
                limit = a if q_v[int(np.argmax(col)), j] < 0.5 * (a + b) else b
            violations.append(_violation(names[j], j, what, t, demand[:, j], col, limit, allowed))
    violations.sort(key=lambda v: (-v.ratio, v.dof, CHECKS.index(v.what)))
    return ReferenceCheck(names, t, tau, _peaks(r_tau), _peaks(r_dq), _peaks(r_q), tuple(violations),
                          float(margin), with_friction, period, _units(m))  # fmt: skip
