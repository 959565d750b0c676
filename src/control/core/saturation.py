"""Persistent torque saturation: episodes of a joint held at its effort limit, counted and reported.

A controller that saturates for a period or two is doing its job (a step of the reference, a
push); one that stays at a limit is asking for a motion the arm cannot produce — its reference
needs more torque than the drives have (check it beforehand with
:func:`control.core.feasibility.check_reference`) — and its tracking error grows.  This module
makes that visible.

**Episodes.**  An episode is a run of consecutive control periods in which one joint's demand
exceeds its effort limit (at either sign: the torque returned is the limit).  It starts at the
time of its first saturated call and lasts until the first call that is not saturated; one still
running lasts until the end of its last period (its time plus that call's ``dt``).  An episode
that lasts at least :data:`SATURATION_THRESHOLD` (50 ms, i.e. 50 periods at 1 ms; the
``threshold`` option of :class:`SaturationMonitor`) is *reported*, once, when it reaches the
threshold (so a loop that stays at the limit for ever is reported too): a WARNING record of the
logger ``"youbot.saturation"`` (a ``NullHandler`` is attached: configure logging to see it) and
a :class:`SaturationWarning` (a ``UserWarning``: ``warnings.simplefilter("ignore",
SaturationWarning)`` silences it), naming the joint, its limit, the start time and how long the
episode has lasted; :attr:`SaturationMonitor.episodes` then holds it with its final duration
once it ends.  Shorter runs are not episodes, but :attr:`SaturationMonitor.longest` counts them.

**Bookkeeping.**  Every :class:`~control.core.controller.TorqueController` holds a monitor
(``ctrl.saturation``) that its ``torque`` feeds once per call with the period and the saturated
joints (Python floats and lists: no numpy call; a call in which nothing is saturated and nothing
was costs a branch and an addition).  Its clock is the controller's: 0 at the first call, then
the sum of the ``dt`` passed (as :class:`~control.core.safety.SafeController`'s);
:meth:`SaturationMonitor.restart` sets it, :meth:`~control.core.controller.TorqueController.reset`
clears the monitor.  :func:`control.sim.simulation.simulate` restarts it at 0 with the run
(:func:`begin_run`) and adds :func:`end_run`'s metrics to the run's: ``saturation_episodes``,
``longest_saturation_s`` and the episodes themselves, ``saturation``.  A controller without a
monitor (a user's, or a wrapper such as the ``SafeController``) is judged from the run's log of
applied torques instead (:func:`episodes_from_log`, at the log's time resolution).
"""

from __future__ import annotations

import inspect
import logging
import math
import warnings
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from youbot_model.exceptions import OptionError, ShapeError

__all__ = [
    "MAX_LISTED",
    "SATURATION_THRESHOLD",
    "SaturationEpisode",
    "SaturationMonitor",
    "SaturationWarning",
    "begin_run",
    "end_run",
    "episodes_from_log",
    "joint_names",
    "report_episode",
    "saturation_metrics",
]

logger = logging.getLogger("youbot.saturation")
logger.addHandler(logging.NullHandler())

#: Shortest run of consecutive saturated periods [s] that is an episode (reported once).
SATURATION_THRESHOLD = 0.05
#: Episodes listed in a run's ``saturation`` metric (all are counted).
MAX_LISTED = 100
#: Slack [s] of the threshold test: 50 periods of 1 ms sum to 0.05 s only up to rounding.
_SLACK = 1e-9


class SaturationWarning(UserWarning):
    """A joint's torque has stayed at its effort limit for :data:`SATURATION_THRESHOLD` or
    longer (one warning per episode; the message names the joint, the limit, the start time and
    the duration so far)."""


class SaturationEpisode(NamedTuple):
    """One episode: a joint at its effort limit for consecutive periods.

    Attributes:
        joint: the joint's name.
        dof: its index in the controller's joint vector (``0 .. nv − 1``).
        t_start: time of the first saturated call [s] (the monitor's clock, or the run's time).
        duration: how long it lasted [s] (so far, while ``ongoing``).
        limit: the joint's effort limit [N·m] (N for a prismatic joint).
        ongoing: whether the joint was still saturated at the last call.
    """

    joint: str
    dof: int
    t_start: float
    duration: float
    limit: float
    ongoing: bool

    def describe(self) -> str:
        """One line: ``joint 'arm_joint_5' at its effort limit 1 N·m from t = 0 s for 2.5 s``."""
        so_far = " so far" if self.ongoing else ""
        return (f"joint {self.joint!r} at its effort limit {self.limit:.4g} N·m from "
                f"t = {self.t_start:.6g} s for {self.duration:.6g} s{so_far}")  # fmt: skip

    def as_dict(self) -> dict[str, Any]:
        """The episode as a JSON-ready dict (``joint``, ``dof``, ``t_start_s``, ``duration_s``,
        ``limit``, ``ongoing``)."""
        return {"joint": self.joint, "dof": self.dof, "t_start_s": self.t_start,
                "duration_s": self.duration, "limit": self.limit, "ongoing": self.ongoing}  # fmt: skip


def joint_names(model: pin.Model) -> tuple[str, ...]:
    """One name per velocity coordinate of ``model`` (``nv``): the joint's own name, with
    ``[k]`` appended for the k-th coordinate of a joint with several."""
    names: list[str] = []
    for jid in range(1, model.njoints):
        nv_j, name = model.joints[jid].nv, str(model.names[jid])
        names.extend([name] if nv_j == 1 else [f"{name}[{k}]" for k in range(nv_j)])
    return tuple(names)


def _threshold(x: object) -> float:
    """``x`` as a threshold [s] > 0 (``math.inf``: never report), or :class:`OptionError`."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise OptionError(f"threshold: expected a duration > 0 [s] (inf: never report), got {x!r}") from None
    if not v > 0.0:  # NaN too
        raise OptionError(f"threshold: expected a duration > 0 [s] (inf: never report), got {x!r}")
    return v


class SaturationMonitor:
    """Per-joint runs of consecutive saturated calls, their episodes and the reports (module
    docstring).

    Args:
        names: one name per joint.
        limits: the effort limits [N·m] per joint (for the reports).
        threshold: shortest episode [s], :data:`SATURATION_THRESHOLD` by default (``math.inf``:
            count nothing, report nothing).

    Attributes:
        clock: the time of the last call [s].
        running: how many joints were saturated at the last call.
        longest: the longest run of consecutive saturated periods so far [s], episode or not.
    """

    def __init__(self, names: Sequence[str], limits: npt.ArrayLike,
                 threshold: float = SATURATION_THRESHOLD):  # fmt: skip
        self.names = tuple(str(n) for n in names)
        self.limits = tuple(float(v) for v in np.asarray(limits, dtype=np.float64).reshape(-1))
        if len(self.limits) != len(self.names):
            raise ShapeError(f"limits: expected {len(self.names)} effort limits [N·m], one per joint, got "
                             f"{len(self.limits)}")  # fmt: skip
        self.threshold = threshold
        self.restart()

    @property
    def threshold(self) -> float:
        """Shortest episode [s] (settable; ``math.inf`` switches the reports off)."""
        return self._threshold

    @threshold.setter
    def threshold(self, value: float) -> None:
        self._threshold = _threshold(value)

    def restart(self, t: float = 0.0) -> None:
        """Forget every run and episode; the next call is at time ``t`` [s]."""
        n = len(self.names)
        self.clock, self.running, self.longest = float(t), 0, 0.0
        self._fresh = True  # the next call is at `clock` itself (no dt added)
        self._dt = 0.0  # the dt of the last call [s]
        self._on = [False] * n  # whether joint j was saturated at the last call
        self._start = [0.0] * n  # start time of its current run [s]
        self._open: list[int] = [-1] * n  # index in _episodes of its current run once reported, else -1
        self._episodes: list[SaturationEpisode] = []

    def update(self, dt: float | None, saturated: Sequence[Any] | None = None) -> None:
        """Book one control call: ``dt`` [s] since the previous one (None: a call of unknown
        period, not booked), and per joint whether its demand exceeded the limit (any truthy
        values, e.g. a list of bools or of 0.0/1.0; None: no joint).  Reports an episode as it
        reaches the threshold."""
        if dt is None:
            return
        if self._fresh:
            self._fresh = False
            t = self.clock
        else:
            t = self.clock + dt
        self.clock, self._dt = t, dt
        if saturated is None:
            if self.running:
                for j in range(len(self._on)):
                    if self._on[j]:
                        self._end(j, t)
                self.running = 0
            return
        on, start, running = self._on, self._start, 0
        for j, s in enumerate(saturated):
            if s:
                running += 1
                if not on[j]:
                    on[j], start[j] = True, t
                if self._open[j] < 0 and t - start[j] + dt >= self._threshold - _SLACK:
                    self._report(j, start[j], t - start[j] + dt)
            elif on[j]:
                self._end(j, t)
        self.running = running

    def _end(self, j: int, t: float) -> None:
        """Joint ``j``'s run ends at ``t`` [s] (the first call not saturated)."""
        self._on[j] = False
        duration = t - self._start[j]
        self.longest = max(self.longest, duration)
        k = self._open[j]
        if k >= 0:
            self._episodes[k] = self._episodes[k]._replace(duration=float(duration), ongoing=False)
            self._open[j] = -1

    def _report(self, j: int, t_start: float, so_far: float) -> None:
        ep = SaturationEpisode(self.names[j], j, float(t_start), float(so_far), self.limits[j], True)
        self._open[j] = len(self._episodes)
        self._episodes.append(ep)
        report_episode(ep, self._threshold)

    @property
    def episodes(self) -> tuple[SaturationEpisode, ...]:
        """The episodes so far, in the order they were reported; a running one with its duration
        so far (up to the end of the last call's period) and ``ongoing=True``."""
        eps = list(self._episodes)
        for j, k in enumerate(self._open):
            if k >= 0:
                eps[k] = eps[k]._replace(duration=float(self.clock - self._start[j] + self._dt))
        return tuple(eps)

    def finish(self) -> tuple[SaturationEpisode, ...]:
        """End every run at the end of the last call's period (the end of a run of the loop) and
        return :attr:`episodes`; the episodes stay (``ongoing`` False) until :meth:`restart`."""
        end = self.clock + self._dt
        for j in range(len(self._on)):
            if self._on[j]:
                self._end(j, end)
        self.running = 0
        return self.episodes

    def metrics(self) -> dict[str, Any]:
        """:func:`saturation_metrics` of :attr:`episodes` and :attr:`longest` (running runs
        included)."""
        longest = self.longest
        for j in range(len(self._on)):
            if self._on[j]:
                longest = max(longest, self.clock - self._start[j] + self._dt)
        return saturation_metrics(self.episodes, longest)


def report_episode(ep: SaturationEpisode, threshold: float, where: str = "", warn: bool = True) -> None:
    """The report of an episode (module docstring): a WARNING record of ``"youbot.saturation"``
    and, with ``warn``, a :class:`SaturationWarning` attributed to the first caller outside
    :mod:`control.core` (a user's loop, or :func:`~control.sim.simulation.simulate`); ``where``
    is added to the message."""
    msg = (f"saturation: {ep.describe()} (episodes: at least {threshold * 1e3:.4g} ms at the limit"
           f"{where}); the reference, or a load, may need more torque than the joint has: see "
           "control.core.feasibility.check_reference")  # fmt: skip
    logger.warning(msg)
    if warn:
        warnings.warn(msg, SaturationWarning, stacklevel=_outside_core())


def _outside_core() -> int:
    """The ``stacklevel`` that, given to ``warnings.warn`` in :func:`report_episode`, names the
    first frame that is not in :mod:`control.core`."""
    frame, level = inspect.currentframe(), 0  # this function's frame: report_episode is level 1
    try:
        while frame is not None and str(frame.f_globals.get("__name__", "")).startswith("control.core."):
            frame, level = frame.f_back, level + 1
        return max(level, 1)
    finally:
        del frame


def saturation_metrics(episodes: Sequence[SaturationEpisode], longest: float = math.nan) -> dict[str, Any]:
    """The run metrics of ``episodes``: ``saturation_episodes`` (their number),
    ``longest_saturation_s`` (``longest`` [s], default the longest episode, 0.0 for none) and
    ``saturation`` (the first :data:`MAX_LISTED` episodes as :meth:`SaturationEpisode.as_dict`)."""
    if math.isnan(longest):
        longest = max((ep.duration for ep in episodes), default=0.0)
    return {"saturation_episodes": len(episodes), "longest_saturation_s": float(longest),
            "saturation": [ep.as_dict() for ep in episodes[:MAX_LISTED]]}  # fmt: skip


def episodes_from_log(t: object, tau: object, effort_limit: object, names: Sequence[str] | None = None,
                      threshold: float = SATURATION_THRESHOLD,
                      ) -> tuple[tuple[SaturationEpisode, ...], float]:  # fmt: skip
    """The episodes of a log of applied torques: ``(episodes, longest run [s])``.

    A sample is saturated where ``|τ| ≥ τ_max`` (to 1e-12 relative: a clipped torque is the limit
    itself); runs are measured on the log's times, an episode ending at its first unsaturated
    sample, or at the end of the last sample's period (the last time step) at the end of the
    log.  A log kept every n-th period is judged at that resolution.

    Args:
        t: times (N,) [s], increasing.
        tau: torques (N, nv) [N·m].
        effort_limit: (nv,) [N·m].
        names: joint names (default ``joint 1`` ...).
        threshold: shortest episode [s].
    """
    t_arr = np.asarray(t, dtype=np.float64).reshape(-1)
    T = np.asarray(tau, dtype=np.float64)
    lim = np.asarray(effort_limit, dtype=np.float64).reshape(-1)
    if T.ndim != 2 or T.shape[0] != t_arr.size or T.shape[1] != lim.size:
        raise ShapeError(f"tau: expected shape ({t_arr.size}, {lim.size}) [N·m] (one row per time, one "
                         f"column per effort limit), got {T.shape}")  # fmt: skip
    thr = _threshold(threshold)
    n = lim.size
    names = tuple(names) if names is not None else tuple(f"joint {j + 1}" for j in range(n))
    if t_arr.size == 0:
        return (), 0.0
    last_dt = float(t_arr[-1] - t_arr[-2]) if t_arr.size > 1 else 0.0
    ends_t = np.append(t_arr, t_arr[-1] + last_dt)  # the time each run ending at sample i ends
    sat = np.abs(T) >= lim * (1.0 - 1e-12)
    out, longest = [], 0.0
    for j in range(n):
        edges = np.diff(np.concatenate([[0], sat[:, j].astype(np.int8), [0]]))
        for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
            duration = float(ends_t[b] - t_arr[a])
            longest = max(longest, duration)
            if duration >= thr - _SLACK:
                out.append(SaturationEpisode(str(names[j]), j, float(t_arr[a]), duration, float(lim[j]),
                                             False))  # fmt: skip
    out.sort(key=lambda ep: (ep.t_start, ep.dof))
    return tuple(out), longest


def _monitor(controller: Any) -> SaturationMonitor | None:
    m = getattr(controller, "saturation", None)
    return m if isinstance(m, SaturationMonitor) else None


def begin_run(controller: Any, t: float = 0.0) -> SaturationMonitor | None:
    """Start a run of ``controller``: restart its monitor (and that of the controller it wraps, as
    ``controller.controller``: a :class:`~control.core.safety.SafeController`'s) so that the first
    call is at time ``t`` [s]; returns its own monitor, or None."""
    inner = _monitor(getattr(controller, "controller", None))
    if inner is not None:
        inner.restart(t)
    own = _monitor(controller)
    if own is not None:
        own.restart(t)
    return own


def end_run(monitor: SaturationMonitor | None, controller: Any, log: dict[str, Any]) -> dict[str, Any]:
    """The saturation metrics of a finished run (:func:`saturation_metrics`): from ``monitor``
    (:func:`begin_run`'s), else from the log's ``t``, ``tau`` and ``effort_limit``
    (:func:`episodes_from_log`, each episode reported; with a :class:`SaturationWarning` unless the
    wrapped controller's monitor warned already); {} when the log has no effort limits."""
    if monitor is not None:
        monitor.finish()
        return monitor.metrics()
    if "effort_limit" not in log:
        return {}
    n, names = np.size(log["effort_limit"]), log.get("joint_names")
    if names is None and isinstance(getattr(controller, "model", None), pin.Model):
        names = joint_names(controller.model)
    names = [str(x) for x in names] if names is not None and len(names) == n else None
    inner = _monitor(getattr(controller, "controller", None))
    thr = inner.threshold if inner is not None else SATURATION_THRESHOLD
    episodes, longest = episodes_from_log(log["t"], log["tau"], log["effort_limit"], names, thr)
    for ep in episodes:
        report_episode(ep, thr, " in the run's log of applied torques", warn=inner is None)
    return saturation_metrics(episodes, longest)
