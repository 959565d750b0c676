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
and 2 million knots.  ``memory_budget=math.inf`` (a tool's ``--force``) goes past the bound.  The
bound and the check are the toolkit's shared ones (:mod:`youbot_model.budget`).
"""

from __future__ import annotations

from youbot_model.budget import MEMORY_BUDGET, check_memory

__all__ = ["BYTES_PER_KNOT", "BYTES_PER_SAMPLE", "MEMORY_BUDGET", "check_memory"]

#: Estimated memory per control period of a recording or a replay [bytes].
BYTES_PER_SAMPLE = 1200
#: Estimated memory per knot of the quintic [bytes].
BYTES_PER_KNOT = 1000
