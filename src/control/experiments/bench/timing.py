"""Timing one call at a time: the benchmark's clock (:func:`time_calls`) and its noise flag.

Every quantity is called ``n`` times, each call timed alone (``time.perf_counter`` or
``time.thread_time``) after a warm-up, with the garbage collector disabled; the statistics are
per call in µs.  A timing is flagged noisy (:func:`is_noisy`) when ``p99 > NOISY_P99 × median``
or the interquartile range exceeds ``NOISY_IQR × median`` (a shared, loaded machine).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable

import numpy as np

__all__ = ["NOISY_IQR", "NOISY_P99", "is_noisy", "time_both", "time_calls"]

#: A timing is flagged noisy when p99 / median exceeds this ...
NOISY_P99 = 3.0
#: ... or the interquartile range / median does.
NOISY_IQR = 0.5


def time_calls(fn: Callable[[int], object], n: int, warmup: int,
               setup: Callable[[int], object] | None = None,
               clock: Callable[[], float] = time.perf_counter) -> dict[str, float]:  # fmt: skip
    """Time ``fn(i)`` for ``i = 0 .. n-1`` one call at a time (``setup(i)`` untimed, before).

    ``clock``: ``time.perf_counter`` (wall time: what a control loop sees, preemption by other
    processes included) or ``time.thread_time`` (this thread's CPU time: the code's own cost).

    Returns:
        ``{"median_us", "p99_us", "p25_us", "p75_us", "min_us", "max_us", "n"}`` [µs].
    """
    pc = clock
    for i in range(warmup):
        if setup is not None:
            setup(i)
        fn(i)
    out = np.empty(n)
    enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        if setup is None:
            for i in range(n):
                t0 = pc()
                fn(i)
                out[i] = pc() - t0
        else:
            for i in range(n):
                setup(i)
                t0 = pc()
                fn(i)
                out[i] = pc() - t0
    finally:
        if enabled:
            gc.enable()
    us = out * 1e6
    p25, med, p75, p99 = np.percentile(us, [25, 50, 75, 99])
    return {"median_us": float(med), "p99_us": float(p99), "p25_us": float(p25), "p75_us": float(p75),
            "min_us": float(us.min()), "max_us": float(us.max()), "n": int(n)}  # fmt: skip


def time_both(fn: Callable[[int], object], n: int, warmup: int,
               setup: Callable[[int], object] | None = None) -> dict[str, float]:  # fmt: skip
    """:func:`time_calls` in wall time, then again in thread CPU time (``cpu_median_us``,
    ``cpu_p99_us``: the spread of the code itself, without the preemption by other jobs)."""
    out = time_calls(fn, n, warmup, setup)
    cpu = time_calls(fn, n, warmup, setup, clock=time.thread_time)
    out["cpu_median_us"], out["cpu_p99_us"] = cpu["median_us"], cpu["p99_us"]
    return out


def is_noisy(s: dict[str, float]) -> bool:
    """Whether the statistics ``s`` of :func:`time_calls` are noisy (module docstring)."""
    med = s["median_us"]
    return s["p99_us"] > NOISY_P99 * med or (s["p75_us"] - s["p25_us"]) > NOISY_IQR * med
