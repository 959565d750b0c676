"""The memory a teach run will need, estimated before it runs and held to a budget.

A recording of ``duration`` s at ``period`` s, a quintic with knots ``knot_spacing`` s apart or a
replay slowed down by a large time scale is refused *before* any work when its estimate exceeds
:data:`MEMORY_BUDGET` (instead of ending, after minutes, in a ``MemoryError``).  The estimate is
``count × bytes each``:

* a control period of a recording or a replay: :data:`BYTES_PER_SAMPLE` = 1200 B (the log holds
  78 float64 per period on the 5-joint arm, 624 B, plus the hand's and the controller's buffers
  and the copies made when the log is assembled: the peak resident memory measured grows by
  0.86–1.1 kB per period);
* a knot of the quintic: :data:`BYTES_PER_KNOT` = 1000 B (its coefficients, the spline solve and
  the derivatives searched for the extremes: 0.73–0.98 kB per knot measured).

With the 2 GB budget: about 1.67 million control periods, i.e. 27 minutes of recording at 1 kHz,
and 2 million knots.  ``memory_budget=math.inf`` (a tool's ``--force``) goes past the bound.
"""

from __future__ import annotations

import math

from youbot_model.exceptions import OptionError

__all__ = ["BYTES_PER_KNOT", "BYTES_PER_SAMPLE", "MEMORY_BUDGET", "check_memory"]

#: Memory a teach run may take [bytes] (2 GB).
MEMORY_BUDGET = 2e9
#: Estimated memory per control period of a recording or a replay [bytes].
BYTES_PER_SAMPLE = 1200
#: Estimated memory per knot of the quintic [bytes].
BYTES_PER_KNOT = 1000


def _size(n: float) -> str:
    if not math.isfinite(n):
        return f"{n} B"
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def check_memory(count: float, each: float, what: str, budget: float = MEMORY_BUDGET) -> None:
    """Raise :class:`~youbot_model.exceptions.OptionError` when ``count × each`` [bytes] exceeds
    ``budget`` [bytes] (``math.inf``: no bound).

    Args:
        count: how many samples or knots (may be ``inf``).
        each: the bytes each takes (:data:`BYTES_PER_SAMPLE`, :data:`BYTES_PER_KNOT`).
        what: what is counted, for the message (``"duration 86400 s at period 0.001 s"``); the
            message goes on with the count, the estimate and the budget.
        budget: the bound [bytes], > 0 (NaN: refused).
    """
    if not (isinstance(budget, (int, float)) and budget > 0):
        raise OptionError(f"memory_budget: expected a number of bytes > 0 (inf: no bound), got {budget!r}")
    need = float(count) * float(each)
    if need > budget or math.isnan(need):
        n = f"{count:.3g}" if count >= 1e15 or not math.isfinite(count) else f"{int(count)}"
        raise OptionError(f"{what}: {n} × {_size(each)} is about {_size(need)} of memory, more than the "
                          f"{_size(budget)} memory budget (memory_budget=inf, a tool's --force, goes past "
                          "it)")  # fmt: skip
