"""Up-front resource budgets: the memory (or time) a run will need, estimated from its options
before any work and held to a bound, instead of a ``MemoryError`` (or an endless run) after
minutes.

An estimate is ``count × each``: how many samples, periods, runs or states, times what one takes
(bytes, seconds).  Each caller measures its own ``each`` on its real data and documents it (the
simulation log, :mod:`control.sim.simulation`; the teach recording and the quintic,
:mod:`control.experiments.teach.budget`; a sweep's runs, :mod:`control.experiments.sweep.design`);
this module holds the shared bound and the one check and message.  ``budget=math.inf`` (a tool's
``--force``) goes past the bound.
"""

from __future__ import annotations

import math
from decimal import Decimal

from youbot_model.exceptions import OptionError

__all__ = ["MEMORY_BUDGET", "check_memory", "format_count", "format_duration", "format_size"]

#: Memory a run may take [bytes] (2 GB), unless the caller gives another bound.
MEMORY_BUDGET = 2e9


def format_size(n: float) -> str:
    """A size [bytes] as a message writes it (``"60.3 GB"``, ``"512 kB"``)."""
    if not math.isfinite(n):
        return f"{n} B"
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def format_duration(s: float) -> str:
    """A time [s] as a message writes it (``"45 s"``, ``"24 h"``, ``"12 days"``: days from 48 h)."""
    if not math.isfinite(s):
        return f"{s} s"
    for unit, scale, above in (("days", 86400.0, 172800.0), ("h", 3600.0, 3600.0), ("min", 60.0, 60.0)):
        if s >= above:
            return f"{s / scale:.3g} {unit}"
    return f"{s:.3g} s"


def format_count(count: float, exact_below: float = 1e15) -> str:
    """A count as a message writes it: the integer below ``exact_below``, else 3 significant
    digits (``"4e+09"``, ``"1e+400"``; ``"inf"``, ``"nan"``).

    Safe for any Python or numpy integer, however many digits: an int too large for a float
    (``OverflowError`` in ``f"{n:.3g}"``) or for ``str`` (more than
    ``sys.get_int_max_str_digits()`` digits) is written from its :class:`~decimal.Decimal`.
    """
    if isinstance(count, float) and not math.isfinite(count):
        return f"{count}"
    n = int(count)  # an int (numpy's too) exactly; a float: its integer part
    if abs(n) < exact_below:
        return str(n)
    try:
        return f"{float(n):.3g}"
    except OverflowError:
        mantissa, exponent = f"{Decimal(n):.2e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{exponent}"


def _checked_budget(budget: object, name: str, unit: str) -> float:
    """``budget`` as a float > 0 (``inf`` allowed), or :class:`OptionError` naming ``name``."""
    if isinstance(budget, bool) or not (isinstance(budget, (int, float)) and budget > 0):
        raise OptionError(f"{name}: expected a number of {unit} > 0 (inf: no bound), got {budget!r}")
    return float(budget)


def check_memory(count: float, each: float, what: str, budget: float = MEMORY_BUDGET) -> None:
    """Raise :class:`~youbot_model.exceptions.OptionError` when ``count × each`` [bytes] exceeds
    ``budget`` [bytes] (``math.inf``: no bound).

    Args:
        count: how many samples, periods or knots (may be ``inf``).
        each: the bytes each takes.
        what: what is counted, for the message (``"duration 86400 s at period 0.001 s"``); the
            message goes on with the count, the estimate and the budget.
        budget: the bound [bytes], > 0 (NaN: refused).
    """
    budget = _checked_budget(budget, "memory_budget", "bytes")
    try:
        need = float(count) * float(each)
    except OverflowError:  # an int count too large for a float
        need = math.inf
    if need > budget or math.isnan(need):
        raise OptionError(f"{what}: {format_count(count)} × {format_size(each)} is about {format_size(need)} "
                          f"of memory, more than the {format_size(budget)} memory budget (memory_budget=inf, "
                          "a tool's --force, goes past it)")  # fmt: skip
