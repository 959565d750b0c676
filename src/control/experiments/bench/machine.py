"""The machine a benchmark ran on: CPU, cores, load, library versions, CPU time shares."""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

__all__ = ["busy_and_steal", "cpu_times", "load_average", "machine"]


def machine() -> dict[str, Any]:
    """CPU model, core counts, load average, library versions."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count() or 0
    versions = {"python": platform.python_version(), "numpy": np.__version__, "pinocchio": pin.__version__}
    try:
        import mujoco

        versions["mujoco"] = mujoco.__version__
    except ImportError:
        versions["mujoco"] = None
    try:
        import scipy

        versions["scipy"] = scipy.__version__
    except ImportError:  # pragma: no cover - a dependency
        versions["scipy"] = None
    from control.core import fastpath

    return {"cpu": cpu, "cores": os.cpu_count(), "usable_cores": usable, "platform": platform.platform(),
            "load_average": load_average(), "versions": versions,
            "compiled_kernels": fastpath.available(), "compiled_kernels_reason": fastpath.REASON}  # fmt: skip


def load_average() -> list[float] | None:
    """The 1, 5 and 15 min load averages (None where the system has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        return None


def cpu_times() -> list[int] | None:
    """The aggregate ``cpu`` line of /proc/stat (user nice system idle iowait irq softirq steal)."""
    try:
        with open("/proc/stat") as f:
            return [int(x) for x in f.readline().split()[1:9]]
    except (OSError, ValueError):  # pragma: no cover - not Linux
        return None


def busy_and_steal(t0: list[int] | None, t1: list[int] | None) -> dict[str, float] | None:
    """Share of the machine's CPU time that was busy (any process) and stolen by the hypervisor
    between two :func:`cpu_times` readings (a loaded or oversubscribed machine times slowly)."""
    if not t0 or not t1:
        return None
    d = [b - a for a, b in zip(t0, t1, strict=True)]
    total = sum(d)
    if total <= 0:
        return None
    idle = d[3] + d[4]
    return {"busy": round((total - idle) / total, 3), "steal": round(d[7] / total, 3)}
