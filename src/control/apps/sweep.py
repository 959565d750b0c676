"""``youbot sweep``: gain maps: sweep the adaptive controller's gains over a scenario, record
stability and final error per run, draw the maps.

The design is a grid of the swept axes (``a,b,c`` values, ``LO:HI:N`` ranges) or, with
``--sample N``, a seeded random design of N runs (:mod:`control.experiments.sweep`).  The rows go
to a CSV table (default OUT/runs.csv), one flushed line per finished run; the same command on the
same table resumes: the runs already in it are skipped.  Then OUT/summary.json and the maps.

Every run's options are checked before the first run (a mistake is exit status 2 and one line,
not a table of failed runs), and the table is locked while the sweep writes it: a second sweep on
the same table exits 2 at once ("table X is being written by another sweep (pid N)").

SIGINT (Ctrl-C) and SIGTERM are handled alike: the runs in progress are dropped, their workers
killed (no child process is left behind), the table keeps every complete row, one line on stderr
says so, and the exit status is 130 (SIGINT) or 143 (SIGTERM); run the same command again to
resume.  Signals that arrive while the sweep is stopping are ignored.  The summary and the maps are
written atomically, each file on its own (OUT also holds the table, which the tool appends to and
never replaces): summary.json is written last and names the maps it goes with (``maps``).

Exit status 0 when every run of the design is in the table, 1 when some are pending (``--limit``,
or runs lost with a worker), 2 for a user error, 130 / 143 when interrupted.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from control.apps.parser import non_negative_int, positive_float, positive_int
from control.apps.signals import ignore_signals, interrupt_on_signals, report_interrupt
from control.experiments.sweep import (
    DEFAULT_SETTINGS,
    MAP_AXES,
    RunSpec,
    SweepResult,
    grid,
    parse_values,
    plot_maps,
    random_design,
    read_table,
    run_sweep,
    summarize,
    summary_text,
)
from control.experiments.sweep.design import MAX_RUNS, TIME_BUDGET
from control.sim.logs import jsonable
from youbot_model.files import atomic_write_text

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "sweep"
HELP = "gain maps: sweep the adaptive controller's gains, stability and final error per run"

#: The axis each swept option sets.
_FLAGS = {"scenario": "--scenario", "plant": "--plant", "gains": "--gains", "bandwidth_rad_s": "--bandwidth",
          "zeta": "--zeta", "gamma": "--gamma", "kappa": "--kappa", "period_s": "--period",
          "perturb": "--perturb", "seed": "--seed"}  # fmt: skip


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot sweep``."""
    axes = p.add_argument_group("swept axes (a,b,c = values; LO:HI:N = N values, geometric for "
                                "bandwidth/gamma/kappa/period; add :lin or :log to choose)")  # fmt: skip
    axes.add_argument("--scenario", default="frantic", help="scenario name(s) (default frantic)")
    axes.add_argument("--plant", default="pinocchio", help="pinocchio and/or mujoco (default pinocchio)")
    axes.add_argument("--gains", default="inertia,diagonal",
                      help="inertia, diagonal and/or constant (default inertia,diagonal)")
    axes.add_argument("--bandwidth", default="5:2000:25", help="ω [rad/s] (default 5:2000:25)")
    axes.add_argument("--zeta", default="1", help="damping ratio ζ >= 1, sets Λ (default 1)")
    axes.add_argument("--gamma", default="200", help="adaptation gain γ (default 200)")
    axes.add_argument("--kappa", default="1e-8", help="e-modification κ (default 1e-8)")
    axes.add_argument("--period", default="0.001,0.0025", help="control period T [s] (default 0.001,0.0025)")
    axes.add_argument("--perturb", default="0.5", help="parameter error fraction in [0, 0.9] (default 0.5)")
    axes.add_argument("--seed", default="0", help="seed of the perturbation (default 0)")
    p.add_argument("--duration", type=positive_float, default=DEFAULT_SETTINGS["duration_s"],
                   help="simulated seconds per run (default 2)")  # fmt: skip
    p.add_argument("--divergence", type=positive_float, default=DEFAULT_SETTINGS["divergence_rad"],
                   help="joint error [rad] that stops a run as unstable (default 1)")  # fmt: skip
    p.add_argument("--chatter", type=positive_float, default=DEFAULT_SETTINGS["chatter_limit"],
                   help="torque chatter bound, fraction of the effort limit (default 0.05)")  # fmt: skip
    p.add_argument("--sample", type=positive_int, metavar="N",
                   help="a random design of N runs instead of the grid (drawn from the LO:HI ranges)")
    p.add_argument("--design-seed", type=non_negative_int, default=0, help="seed of --sample (default 0)")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="local processes (default: the number of CPUs; 1 = in this process)")  # fmt: skip
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask cluster instead")
    p.add_argument("--limit", type=non_negative_int, help="run at most N new runs now (resume later)")
    p.add_argument("--out", default="out/sweep", help="directory of the maps and summary (default out/sweep)")
    p.add_argument("--table", help="the CSV table (default OUT/runs.csv); an existing one is resumed")
    p.add_argument("--map-y", choices=MAP_AXES, help="second axis of the maps (default: the first varied)")
    p.add_argument("--no-maps", action="store_true", help="only run; no maps, no summary")
    p.add_argument("--dry-run", action="store_true", help="print the number of runs and stop")
    p.add_argument("--force", action="store_true",
                   help=f"go past the design's budget (at most {MAX_RUNS} runs and {TIME_BUDGET / 3600:g} h "
                        "of estimated run time)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _design(args: argparse.Namespace) -> list[RunSpec]:
    """The runs the options describe: the grid of the swept axes, or ``--sample`` random runs.

    Raises:
        OptionError, UnknownNameError: a value outside its axis' range, an unknown name.
    """
    axes = {axis: parse_values(getattr(args, flag[2:]), axis) for axis, flag in _FLAGS.items()}
    settings = {"duration_s": args.duration, "divergence_rad": args.divergence, "chatter_limit": args.chatter}
    if args.sample:
        return random_design(args.sample, axes, seed=args.design_seed, force=args.force, **settings)
    return grid(axes, force=args.force, **settings)


def run(args: argparse.Namespace) -> int:
    """Run the design's missing runs, then the summary and the maps; the exit status."""
    specs = _design(args)
    table = Path(args.table) if args.table else Path(args.out) / "runs.csv"
    if args.dry_run:
        print(f"{len(specs)} runs; table {table}")
        return 0
    with interrupt_on_signals():
        try:
            res = run_sweep(specs, table, workers=args.workers, scheduler=args.scheduler,
                            progress=False if args.no_progress else None, limit=args.limit)  # fmt: skip
            return _report(args, specs, table, res)
        except KeyboardInterrupt as exc:  # the one line names what the table kept
            ignore_signals()
            n = len(read_table(table))
            return report_interrupt(f"youbot {NAME}", exc,
                                    f"{table} holds {n} rows: run the same command again to resume")


def _report(args: argparse.Namespace, specs: list[RunSpec], table: Path, res: SweepResult) -> int:
    """Print the counts, write the summary (last, naming its maps) and the maps; the exit status."""
    print(f"sweep: {len(specs)} runs: {res.ran} run now, {res.skipped} already in {table}, "
          f"{res.pending} pending" + (f" ({res.lost} lost with their worker)" if res.lost else ""))
    if not args.no_maps and res.rows:
        summary = summarize(res.rows, by=args.map_y)
        files = plot_maps(res.rows, args.out, y_axis=args.map_y)
        path = Path(args.out) / "summary.json"
        summary = {**summary, "maps": [Path(f).name for f in files]}
        atomic_write_text(path, json.dumps(jsonable(summary), indent=1, allow_nan=False) + "\n")
        print(summary_text(summary))
        print(f"  maps: {', '.join(str(f) for f in files)}; summary: {path}")
    return 0 if res.pending == 0 else 1
