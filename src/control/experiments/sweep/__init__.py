"""Gain maps: sweeps of the adaptive controller's gains over a scenario (``youbot sweep``).

The thesis found its stable band of control gains by trial and error.  A sweep runs a grid
(:func:`grid`) or a seeded random sample (:func:`random_design`) of

=================  ======================================================================
axis               meaning
=================  ======================================================================
bandwidth_rad_s    ω [rad/s] of the joint error dynamics (:func:`control.core.gains.design_gains`)
zeta               damping ratio ζ ≥ 1; it sets Λ = λI: λ = ω(ζ − √(ζ²−1)), k = ω(ζ + √(ζ²−1))
gamma              adaptation gain γ (Γ = γ diag(s²); the friction weights' γ_F too)
kappa              e-modification κ (thesis App. B)
period_s           control period T [s] (the gains are designed for it, the loop runs at it)
perturb            parameter error p: every inertial parameter of the controller off by a
                   seeded factor in [1 − p, 1 + p]; p = 0: the controller knows the model
gains              ``"inertia"`` (K_v = k M̂(q), the toolkit's design), ``"diagonal"``
                   (K_v = k diag M̂(q), joint by joint) or ``"constant"`` (K_v = k diag M̂(q₀),
                   joint by joint with constant gains tuned at the start pose q₀)
scenario, plant    a scenario of :mod:`control.experiments.scenarios` (run short, ``duration_s``) and
                   the plant (``pinocchio`` or ``mujoco``)
seed               seed of the perturbation (and of the simulation)
=================  ======================================================================

over one scenario under the adaptive controller, and records one row per run in a CSV table
(:data:`COLUMNS`), appended and flushed as each run finishes; a sweep started again on the
same table skips the runs already in it (each run's id is a hash of its parameters,
:attr:`RunSpec.run_id`), so an interrupted sweep resumes where it stopped.  Runs go to local
processes (``workers``) or to an existing Dask cluster (``scheduler="tcp://HOST:PORT"``).
:func:`plot_maps` draws the maps and :func:`summarize` finds the stable band of bandwidths.

The submodules, one concept each: :mod:`~control.experiments.sweep.design` (the axes, the runs'
parameters, grids and random designs), :mod:`~control.experiments.sweep.run` (one run and its
stability), :mod:`~control.experiments.sweep.table` (the CSV table, resumable),
:mod:`~control.experiments.sweep.executors` (local processes or Dask),
:mod:`~control.experiments.sweep.report` (the stable bands) and
:mod:`~control.experiments.sweep.figures` (the maps).

A run is *stable* when the simulation completed (finite, the joint error stayed below
``divergence_rad``) and the torque does not chatter: ``torque_chatter`` — the RMS of the
torque's second difference over the second half of the run, divided by 4 × the effort limit,
worst joint — stays below ``chatter_limit``.  The second condition matters: the torques saturate
at the effort limits, so a sampled loop whose linear part is unstable does not run away; it
settles into a period-2 oscillation between the limits (a buzz on hardware) with a joint error
of only millimetres.  A period-2 oscillation of amplitude A gives ``torque_chatter = A /
limit``; smooth motion gives ~1e-3 or less.

::

    from control.experiments import sweep
    specs = sweep.grid({"bandwidth_rad_s": sweep.Span(5, 2000, 25), "perturb": (0.0, 0.5)})
    result = sweep.run_sweep(specs, "out/sweep/runs.csv", workers=2)
    sweep.plot_maps(result.rows, "out/sweep")
    sweep.summarize(result.rows)["ratios"]
"""

from control.experiments.sweep.design import (
    AXES,
    COLUMNS,
    DEFAULT_AXES,
    DEFAULT_SETTINGS,
    GAINS,
    LOG_AXES,
    MAP_AXES,
    RESULTS,
    SETTINGS,
    RunSpec,
    Span,
    canonical,
    grid,
    parse_values,
    random_design,
    unique_specs,
)
from control.experiments.sweep.executors import SweepResult, run_sweep
from control.experiments.sweep.figures import DPI, GAIN_COLORS, plot_maps
from control.experiments.sweep.report import (
    BandwidthCells,
    bandwidth_cells,
    default_map_axis,
    group_rows,
    stable_by_bandwidth,
    summarize,
    summary_text,
    y_cells,
)
from control.experiments.sweep.run import check_spec, make_sweep_controller, run_one, torque_chatter
from control.experiments.sweep.table import (
    TableBusyError,
    TableError,
    TableLock,
    TableWriter,
    format_value,
    read_table,
    table_line,
)

__all__ = [
    "AXES",
    "COLUMNS",
    "DEFAULT_AXES",
    "DEFAULT_SETTINGS",
    "DPI",
    "GAINS",
    "GAIN_COLORS",
    "LOG_AXES",
    "MAP_AXES",
    "RESULTS",
    "SETTINGS",
    "BandwidthCells",
    "RunSpec",
    "Span",
    "SweepResult",
    "TableBusyError",
    "TableError",
    "TableLock",
    "TableWriter",
    "bandwidth_cells",
    "canonical",
    "check_spec",
    "default_map_axis",
    "format_value",
    "grid",
    "group_rows",
    "make_sweep_controller",
    "parse_values",
    "plot_maps",
    "random_design",
    "read_table",
    "run_one",
    "run_sweep",
    "stable_by_bandwidth",
    "summarize",
    "summary_text",
    "table_line",
    "torque_chatter",
    "unique_specs",
    "y_cells",
]
