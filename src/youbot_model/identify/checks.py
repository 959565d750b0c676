"""Plausibility checks of a recorded run: sample times, joint limits, the angle convention.

A real robot's recording can be wrong in ways that shapes and finiteness do not show: stamps that
go backwards or repeat, a pause in the recording, times in the wrong unit, angles in degrees or
in another zero convention.  Each check returns the problems it finds as
:class:`~youbot_model.exceptions.LogError` objects (none: the recording is plausible) and
:func:`enforce` turns them into the first error raised, or, with ``force``, into warning texts:

* :func:`time_problems`: a median sample period outside :data:`PERIOD_RANGE` (e.g. milliseconds
  given as seconds: a 1 kHz recording then has a period of 1 "s"), stamps that go backwards,
  duplicated stamps, gaps (an interval longer than :data:`GAP_FACTOR` times the median period);
* :func:`limit_problems`: positions outside the model's joint limits by more than
  :data:`LIMIT_TOLERANCE` [rad], with a hint when the values fit the limits in the thesis
  convention (:func:`youbot_model.conventions.to_thesis`) or, beyond a full turn somewhere, as
  degrees (up to 57 times the limits);
* :func:`convert_convention`: reads angles, velocities and torques given in the thesis
  convention (:data:`CONVENTIONS`) into the driver/URDF convention of the models.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from youbot_model.conventions import ARM_JOINTS, THESIS_SIGNS, from_thesis, to_thesis
from youbot_model.exceptions import LogError, OptionError

__all__ = [
    "CONVENTIONS",
    "GAP_FACTOR",
    "LIMIT_TOLERANCE",
    "PERIOD_RANGE",
    "convert_convention",
    "enforce",
    "increasing_order",
    "limit_problems",
    "time_problems",
]

#: How far [rad] (or [m] for a prismatic joint) a position may lie outside the model's joint
#: limits before it is a problem (about 3°: encoder offsets near the end stops).
LIMIT_TOLERANCE = 0.05
#: A sample interval longer than this many median periods is a gap in the recording.
GAP_FACTOR = 5.0
#: The plausible median sample period [s] of a joint-state recording: (shortest, longest).  A
#: period above 0.5 s (below 2 Hz) is taken for a unit mix-up, e.g. milliseconds given as seconds.
PERIOD_RANGE = (1e-6, 0.5)
#: The angle conventions a recording may be in: ``"youbot_description"`` (the driver's and the
#: URDF's, zero at the folded end stops; what every model uses) and ``"thesis"`` (zero at the
#: candle pose, thesis Table 3-1; :func:`youbot_model.conventions.to_thesis`).
CONVENTIONS = ("youbot_description", "thesis")


def enforce(problems: Sequence[LogError], force: bool = False) -> tuple[str, ...]:
    """Raise the first of ``problems``, or with ``force`` return them all as warning texts.

    Returns:
        The messages (empty when there are no problems).

    Raises:
        LogError: the first problem, when ``force`` is false.
    """
    if problems and not force:
        raise problems[0]
    return tuple(str(p) for p in problems)


def time_problems(t: np.ndarray, where: object = None, field: str = "t") -> list[LogError]:
    """The problems of a vector of sample times ``t`` (N,) [s], in this order: an implausible
    median period (outside :data:`PERIOD_RANGE`), stamps going backwards, duplicated stamps, gaps
    longer than :data:`GAP_FACTOR` median periods.  ``where`` (the file) and ``field`` name the
    source in the messages."""
    t = np.asarray(t, dtype=float)
    out: list[LogError] = []
    if t.size < 2:
        return out
    dt = np.diff(t)
    pos = dt[dt > 0]
    h = float(np.median(pos)) if pos.size else 0.0
    lo, hi = PERIOD_RANGE
    if pos.size and h > hi:
        out.append(LogError(f"median sample period {h:.6g} s is implausibly long (more than {hi:g} s): "
                            "times in milliseconds given as seconds?", where, field))  # fmt: skip
    elif pos.size and h < lo:
        out.append(LogError(f"median sample period {h:.3g} s is implausibly short (less than {lo:g} s): "
                            "times in a smaller unit than seconds?", where, field))  # fmt: skip
    back = np.flatnonzero(dt < 0)
    if back.size:
        k = int(back[0])
        out.append(LogError(f"sample times do not increase at sample {k + 1}: the stamps go backwards "
                            f"({t[k]:.10g} -> {t[k + 1]:.10g} s; {back.size} such steps)",
                            where, field))  # fmt: skip
    dup = np.flatnonzero(dt == 0)
    if dup.size:
        k = int(dup[0])
        out.append(LogError(f"sample times do not increase at sample {k + 1}: duplicated stamp {t[k]:.10g} s "
                            f"({dup.size} in all)", where, field))  # fmt: skip
    if h > 0:
        gaps = np.flatnonzero(dt > GAP_FACTOR * h)
        if gaps.size:
            k = int(gaps[0])
            out.append(LogError(f"gap of {dt[k]:.6g} s in the recording after t = {t[k]:.6g} s (sample {k}): "
                                f"{dt[k] / h:.3g} x the median period {h:.6g} s (more than {GAP_FACTOR:g} x; "
                                f"{gaps.size} such gaps)", where, field))  # fmt: skip
    return out


def increasing_order(t: np.ndarray) -> np.ndarray:
    """Indices that sort ``t`` (N,) [s] into increasing order, keeping only the first sample of
    each duplicated stamp (what a forced reading of stamps that go backwards or repeat uses)."""
    order = np.argsort(np.asarray(t, dtype=float), kind="stable")
    keep = np.r_[True, np.diff(np.asarray(t)[order]) > 0]
    return np.asarray(order[keep])


def _limits(model: pin.Model, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Columns of ``names`` with finite limits in ``model``, those limits [rad or m] and their units."""
    cols, lo, hi, units = [], [], [], []
    for c, name in enumerate(names):
        if not model.existJointName(name):
            continue
        j = model.joints[model.getJointId(name)]
        if j.nq != 1:
            continue
        a, b = float(model.lowerPositionLimit[j.idx_q]), float(model.upperPositionLimit[j.idx_q])
        if np.isfinite(a) and np.isfinite(b) and max(abs(a), abs(b)) < 1e6 and a <= b:
            cols.append(c)
            lo.append(a)
            hi.append(b)
            units.append("m" if j.shortname().removeprefix("JointModel").startswith("P") else "rad")
    return np.array(cols, dtype=int), np.array(lo), np.array(hi), units


def _excess(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.maximum(lo - q, q - hi)


def _arm_columns(names: Sequence[str]) -> list[int] | None:
    """Columns of the five arm joints (in ARM_JOINTS order), or None when one is absent."""
    index = {n: c for c, n in enumerate(names)}
    if not all(n in index for n in ARM_JOINTS):
        return None
    return [index[n] for n in ARM_JOINTS]


def _hint(q: np.ndarray, names: Sequence[str], cols: np.ndarray, lo: np.ndarray, hi: np.ndarray,
          convention: str, tolerance: float) -> str:  # fmt: skip
    """Why the positions may be out of the limits: the first reading of them that fits."""
    arm = _arm_columns(names)
    candidates: list[tuple[str, np.ndarray]] = []

    def converted(x: np.ndarray, f: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        y = np.array(x, copy=True)
        y[:, arm] = f(x[:, arm])
        return y

    if arm is not None and convention == "youbot_description":
        candidates.append(("the thesis convention (zero at the candle pose): read them with convention "
                           "'thesis' (--convention thesis)", converted(q, from_thesis)))  # fmt: skip
    if arm is not None and convention == "thesis":
        candidates.append(("the youbot_description convention (zero at the folded stops), not the thesis "
                           "one: read them with convention 'youbot_description'",
                           converted(q, to_thesis)))  # fmt: skip
    if np.max(np.abs(q[:, cols])) > 2 * np.pi:  # more than a turn: degrees, if in radians they fit
        candidates.append(("degrees: in radians they are within the limits; convert them to rad",
                           np.radians(q)))  # fmt: skip
        if arm is not None and convention == "youbot_description":
            candidates.append(("degrees in the thesis convention: convert them to rad and read them with "
                               "convention 'thesis'", converted(np.radians(q), from_thesis)))  # fmt: skip
    for text, x in candidates:
        if np.all(_excess(x[:, cols], lo, hi) <= tolerance):
            return f"; the values look like {text}"
    return ""


def limit_problems(t: np.ndarray, q: np.ndarray, names: Sequence[str], model: pin.Model, where: object = None,
                   convention: str = "youbot_description",
                   tolerance: float = LIMIT_TOLERANCE) -> list[LogError]:  # fmt: skip
    """The positions ``q`` (N, n) [rad, m] outside ``model``'s joint limits by more than
    ``tolerance`` [rad, m] (one problem: the joint with the largest excess), with a hint when the
    values fit the limits read as degrees or in the other angle convention.

    Args:
        t: sample times (N,) [s], for the message.
        q: positions, columns named by ``names``; joints the model lacks, or without finite
            limits, are not checked.
        model: the robot whose ``lowerPositionLimit``/``upperPositionLimit`` apply.
        where: the file, for the message.
        convention: the convention ``q`` was read in (one of :data:`CONVENTIONS`), for the hint.
    """
    q = np.asarray(q, dtype=float)
    cols, lo, hi, units = _limits(model, names)
    if cols.size == 0 or q.shape[0] == 0:
        return []
    ex = _excess(q[:, cols], lo, hi)
    if not np.any(ex > tolerance):
        return []
    worst = int(np.argmax(ex.max(axis=0)))
    k = int(np.argmax(ex[:, worst]))
    c = int(cols[worst])
    count = int(np.sum(np.any(ex > tolerance, axis=1)))
    hint = _hint(q, names, cols, lo, hi, convention, tolerance)
    u = units[worst]
    return [LogError(f"joint {names[c]!r} at {q[k, c]:.6g} {u} (t = {float(t[k]):.6g} s) is "
                     f"{ex[k, worst]:.4g} {u} outside its limits [{lo[worst]:.6g}, {hi[worst]:.6g}] {u} "
                     f"(tolerance {tolerance:g}; {count} of {q.shape[0]} samples outside){hint}",
                     where, "q")]  # fmt: skip


def convert_convention(q: np.ndarray, dq: np.ndarray | None, tau: np.ndarray | None, names: Sequence[str],
                       convention: str, where: object = None,
                       ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:  # fmt: skip
    """Positions [rad], velocities [rad/s] and torques [N·m] read in ``convention`` →
    the driver/URDF convention (``youbot_description``) of the models.

    For ``"thesis"`` the five arm joints (named :data:`~youbot_model.conventions.ARM_JOINTS`)
    are converted: ``q = from_thesis(θ)``, ``q̇ = s ⊙ θ̇``, ``τ = s ⊙ τ_θ`` with the axis signs
    ``s`` = :data:`~youbot_model.conventions.THESIS_SIGNS` (the power ``τ · q̇`` is unchanged);
    other columns are left as they are.  ``"youbot_description"`` returns the arrays unchanged.

    Raises:
        OptionError: an unknown convention.
        LogError: ``"thesis"`` without all five arm joints.
    """
    if convention not in CONVENTIONS:
        raise OptionError(f"convention: expected one of {', '.join(CONVENTIONS)}, got {convention!r}")
    if convention == "youbot_description":
        return q, dq, tau
    arm = _arm_columns(names)
    if arm is None:
        raise LogError(f"the thesis convention needs the five arm joints {', '.join(ARM_JOINTS)}; the "
                       f"recording has {', '.join(names)}", where, "joint_names")  # fmt: skip
    q = np.array(q, dtype=float, copy=True)
    q[:, arm] = from_thesis(q[:, arm])
    out = []
    for a in (dq, tau):
        if a is not None:
            a = np.array(a, dtype=float, copy=True)
            a[:, arm] = THESIS_SIGNS * a[:, arm]
        out.append(a)
    return q, out[0], out[1]
