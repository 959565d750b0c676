"""The whole reproduction: every entry of the page, in the thesis' order (:func:`reproduce`).

Chapter 3: Tables 3-1…3-3, eqs. (65)–(66), (68); chapter 4: Figs. 4-3…4-6 (the six-joint
circles), 4-7/4-8 (layouts), 4-9 and the line to the workspace limit, 4-10, the kinematic demo
(Figs. 4-11…4-15 with eq. (10)'s π-spikes and eq. (72)), and Fig. 4-16 (the hardware demo);
last, the thesis' controller beside ours (:mod:`~.beside`: ``thesis-fln`` and the regressor law on
both plants, their parameter counts and step times).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import NamedTuple

from control.experiments.reproduction import closed_loop, kinematic_demo, tables
from control.experiments.reproduction.beside import beside_entry, reproduce_beside
from control.experiments.reproduction.closed_loop_entries import closed_loop_entries, layout_entry
from control.experiments.reproduction.entry import Entry
from control.experiments.reproduction.workspace_limit import limit_entry, run_workspace_limit

__all__ = ["PARAM_SETS", "QUICK_KINEMATIC", "Reproduction", "reproduce"]

#: The parameter sets every closed-loop entry runs with.
PARAM_SETS = ("thesis", "kuka")
#: (revolutions, RK4 step [s]) of the kinematic demo with ``quick`` (full: 25 revolutions, 1 ms).
QUICK_KINEMATIC = (2, 4e-3)


class Reproduction(NamedTuple):
    """The entries, in page order, and how the run was made (for the page's preamble)."""

    entries: list[Entry]
    controllers: tuple[str, ...]
    params: tuple[str, ...]
    quick: bool
    wall_time_s: float


def reproduce(
    controllers: Sequence[str], params: Sequence[str] = PARAM_SETS, quick: bool = False
) -> Reproduction:
    """Compute every entry.

    Args:
        controllers: the controllers of the closed-loop entries (names of
            :data:`control.experiments.controllers.CONTROLLERS`).
        params: the parameter sets of the closed-loop entries.
        quick: short runs (closed loop :data:`closed_loop.QUICK_DURATION`, kinematic
            :data:`QUICK_KINEMATIC`, the comparison of the controllers
            :data:`~.beside.QUICK_RUNS` only) instead of the thesis' durations.

    The last entry (:func:`~.beside.beside_entry`) always compares ``thesis-fln`` with
    ``adaptive`` (:data:`~.beside.COMPARED`), whatever ``controllers`` and ``params`` are.

    Raises:
        UnknownNameError: an unknown controller or parameter set.
    """
    start = time.perf_counter()
    entries = [
        tables.table_3_1_entry(),
        tables.table_3_2_entry(),
        tables.table_3_3_entry(),
        tables.eq66_entry(),
    ]
    runs = closed_loop.run_closed_loop(controllers, params, quick)
    by_case = closed_loop_entries(runs)
    entries += by_case.get("circle20", []) + by_case.get("circle90", [])
    entries.append(tables.eq68_entry())
    entries.append(layout_entry())
    entries += by_case.get("line300", [])
    entries.append(limit_entry(run_workspace_limit(controllers, params, quick)))
    entries += by_case.get("flatcircle", [])
    revolutions, dt = QUICK_KINEMATIC if quick else (25, 1e-3)
    entries += kinematic_demo.kinematic_entries(kinematic_demo.run_kinematic_demo(revolutions, dt))
    entries += by_case.get("frantic", [])
    entries.append(beside_entry(reproduce_beside(quick)))
    return Reproduction(entries, tuple(controllers), tuple(params), quick, time.perf_counter() - start)
