"""The events of :class:`~control.core.safety.SafeController`: their kinds, the event tuple, and
the book that counts them, keeps the first ones and logs each.

::

    book = EventLog(max_events=100_000)
    ev = book.record(0.01, "torque_clamp", 2, 1.3, "|tau| clipped at the effort limit")
    book.counts["torque_clamp"], book.events[-1], book.metrics(hold_time=0.0, holding=False)

Every event is a record of the logger ``"youbot.safety"``: WARNING for the faults, INFO for
clamps, rate limits and resumption (:data:`INFO_KINDS`); a ``NullHandler`` is attached, so
configure logging to see them.
"""

from __future__ import annotations

import logging
from typing import Any, NamedTuple

__all__ = ["BAD", "INFO_KINDS", "KINDS", "MISSED_POLICIES", "POLICIES", "EventLog", "SafetyEvent", "logger"]

#: The logger of every event (``"youbot.safety"``).
logger = logging.getLogger("youbot.safety")
logger.addHandler(logging.NullHandler())

#: What a bad sample, a bad reference or a bad demand does.
POLICIES = ("hold", "raise")
#: What a missed cycle does.
MISSED_POLICIES = ("clamp", "hold", "raise")
#: Event kinds, in the order of the checks (``hold``/``resume``: the safe state's transitions).
KINDS = ("missed_cycle", "non_finite_sample", "position_range", "velocity_range", "guidance_error",
         "non_finite_reference", "reference_clamp", "controller_error", "non_finite_torque", "torque_clamp",
         "rate_limit", "hold", "resume")  # fmt: skip
#: Kinds that put the controller into the safe state (or raise).
BAD = ("non_finite_sample", "position_range", "velocity_range", "guidance_error", "non_finite_reference",
       "controller_error", "non_finite_torque")  # fmt: skip
#: Kinds logged at INFO (the others at WARNING).
INFO_KINDS = ("reference_clamp", "torque_clamp", "rate_limit", "resume")


class SafetyEvent(NamedTuple):
    """One event of :class:`~control.core.safety.SafeController`.

    Attributes:
        t: time of the call [s].
        kind: one of :data:`KINDS`.
        joint: index of the (first) joint concerned, or None.
        value: the offending number (a joint value [rad, rad/s, N·m], dt [s], a demand ratio).
        detail: what was expected.
    """

    t: float
    kind: str
    joint: int | None
    value: float
    detail: str


class EventLog:
    """The counters of every event kind, the first ``max_events`` events, and their log records.

    Args:
        max_events: events kept in :attr:`events` (an integer >= 0; the counters are never
            truncated).

    Attributes:
        events: the :class:`SafetyEvent` recorded, in order (the first ``max_events``).
        counts: events per kind of :data:`KINDS` (complete).
    """

    def __init__(self, max_events: int):
        self.max_events = max_events
        self.events: list[SafetyEvent] = []
        self.counts: dict[str, int] = dict.fromkeys(KINDS, 0)

    def record(self, t: float, kind: str, joint: int | None, value: float, detail: str) -> SafetyEvent:
        """Count, keep (within ``max_events``) and log one event; returns it.

        Args:
            t: time [s]; kind: one of :data:`KINDS`; joint: the joint index or None; value: the
                offending number (its unit per kind); detail: what was expected.
        """
        ev = SafetyEvent(t, kind, joint, float(value), detail)
        self.counts[kind] += 1
        if len(self.events) < self.max_events:
            self.events.append(ev)
        level = logging.INFO if kind in INFO_KINDS else logging.WARNING
        if logger.isEnabledFor(level):
            logger.log(level, "t=%.6f s %s joint=%s value=%.6g: %s", t, kind, joint, ev.value, detail)
        return ev

    def metrics(self, hold_time: float, holding: bool) -> dict[str, Any]:
        """JSON-ready counters: ``safety_watchdog`` (missed cycles), ``safety_<kind>`` for every
        kind of :data:`KINDS`, ``safety_events`` (all), ``safety_events_dropped`` (beyond
        ``max_events``, counted but not kept), ``safety_hold_time_s`` (``hold_time`` [s]),
        ``safety_holding`` (``holding``)."""
        total = sum(self.counts.values())
        out: dict[str, Any] = {"safety_watchdog": self.counts["missed_cycle"]}
        out.update({f"safety_{k}": v for k, v in self.counts.items()})
        out.update(safety_events=total, safety_events_dropped=total - len(self.events),
                   safety_hold_time_s=float(hold_time), safety_holding=bool(holding))  # fmt: skip
        return out
