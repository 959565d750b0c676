"""Reproducing the thesis' chapters 3 and 4, item by item (``youbot reproduce`` writes the page).

:func:`reproduce` computes one :class:`Entry` per table, equation and figure of the thesis:
Tables 3-1…3-3 and eqs. (65)–(66), (68) from the model (:mod:`~.tables`); the closed-loop
simulations of Figs. 4-3…4-10 and 4-16 for each controller and parameter set
(:mod:`~.closed_loop`, :mod:`~.closed_loop_entries`) and the line run to the workspace limit
(:mod:`~.workspace_limit`); the kinematic demo
of Figs. 4-11…4-15 with eq. (10)'s π-spikes and eq. (72) (:mod:`~.kinematic_demo`).  Each entry
quotes the thesis' claim, sets our numbers beside it, carries our figures (matplotlib, drawn the
thesis' way) and a verdict (reproduced, better, differs) with its reason; :func:`render_page`
makes the Markdown page.  Nothing here writes files.

Last, :mod:`~.beside` sets the thesis' controller (``thesis-fln``) beside the regressor law:
tracking errors on both plants, parameter counts, step times (the benchmark's measurement).

The package: :mod:`~.thesis` (the thesis' numbers), :mod:`~.entry` (entries, the page),
:mod:`~.figures` (drawing helpers), :mod:`~.weights` (Fig. 4-6's weight sums), :mod:`~.run`.
"""

from control.experiments.reproduction.entry import VERDICTS, Entry, markdown_table, render_page
from control.experiments.reproduction.run import PARAM_SETS, Reproduction, reproduce

__all__ = ["PARAM_SETS", "VERDICTS", "Entry", "Reproduction", "markdown_table", "render_page", "reproduce"]
