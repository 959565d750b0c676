"""The demo (``make demo``, ``youbot demo``): the thesis' 90 mm circle under adaptive control.

Runs the ``circle90`` scenario (six joints: platform yaw + arm; a 90 mm circle every 2.5 s with
the orientation held; every inertial parameter of the controller off by up to ±50 %, friction
unknown; thesis Figs. 4-5, 4-6) with the adaptive controller on the Pinocchio plant, then writes
into ``out`` (default ``out/demo``):

* ``result.json`` and ``log.npz`` (:func:`control.experiments.scenarios.save`),
* ``plots/*.png`` (:func:`control.viz.plots.plot_log`, ``plots/summary.png`` the one-page sheet),
* ``playback.html`` (:func:`control.viz.playback.write_html`: open it from disk in any browser),

and prints a summary table.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from control.apps.parser import positive_float
from control.sim.plants import KINDS

__all__ = ["HELP", "NAME", "SCENARIO", "add_arguments", "run", "run_demo", "summary_table"]

NAME = "demo"
HELP = "the main demo: circle90 under adaptive control, plots and playback"
SCENARIO = "circle90"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot demo``."""
    p.add_argument("--out", default="out/demo", help="output directory (default out/demo)")
    p.add_argument("--plant", choices=KINDS, default="pinocchio")
    p.add_argument("--duration", type=positive_float, help="simulated time [s] (default 15)")


def run(args: argparse.Namespace) -> int:
    """Run the demo; 0 when the run was stable, else 1."""
    return run_demo(args.out, plant=args.plant, duration=args.duration)


def summary_table(metrics: dict[str, Any], log: dict[str, np.ndarray], timings: dict[str, float]) -> str:
    """The demo's table: final errors over the last 5 s, the torque peak, speed and wall times."""
    ratio = np.abs(log["tau"]) / log["effort_limit"]
    peak = np.unravel_index(int(np.nanargmax(ratio)), ratio.shape)
    names = [str(n) for n in log.get("joint_names", [])] or [f"joint {k + 1}" for k in range(ratio.shape[1])]
    rows = [
        ("final joint error (max over the last 5 s)", f"{metrics['final_joint_error_rad']:.3g} rad"),
        ("final tool position error (last 5 s)", f"{metrics['final_position_error_m'] * 1e3:.3g} mm"),
        ("max tool position error", f"{metrics['max_position_error_m'] * 1e3:.3g} mm"),
        ("max |torque| / effort limit", f"{metrics['max_torque_ratio']:.1%} ({names[peak[1]]})"),
        ("torque limit violations", f"{metrics['torque_limit_violations']}"),
        ("real-time factor (simulated / wall time)", f"{metrics['realtime_factor']:.3g}"),
        ("simulation wall time", f"{timings['simulation']:.3g} s ({metrics['duration_s']:.3g} s simulated)"),
        ("plots, playback wall time", f"{timings['plots']:.3g} s, {timings['playback']:.3g} s"),
        ("total wall time", f"{timings['total']:.3g} s"),
        ("stable", "yes" if metrics["stable"] else "NO"),
    ]
    width = max(len(a) for a, _ in rows)
    line = "-" * (width + 34)
    return "\n".join([line, *(f"  {a:<{width}}  {b}" for a, b in rows), line])


def run_demo(out: str | Path = "out/demo", plant: str = "pinocchio", duration: float | None = None,
             stream: TextIO | None = None, progress: bool | None = None) -> int:  # fmt: skip
    """Run the demo (module docstring); returns 0 when the run was stable, else 1.

    Args:
        out: output folder.
        plant: ``"pinocchio"`` or ``"mujoco"``.
        duration: simulated time [s] (default the scenario's 15 s).
        stream: where to print (default stdout).
        progress: show the simulation's progress bar (None: on a terminal).
    """
    from control.experiments import scenarios
    from control.sim.logs import load_log
    from control.viz import playback as viz
    from control.viz import plots

    stream = stream or sys.stdout
    out = Path(out)
    sc = scenarios.get(SCENARIO)
    print(f"youBot demo: {SCENARIO} — {sc.description}; adaptive controller, {plant} plant, "
          f"{duration or sc.duration:g} s", file=stream, flush=True)  # fmt: skip
    t0 = time.perf_counter()
    result = scenarios.run_scenario(SCENARIO, plant=plant, controller="adaptive", duration=duration, out=out,
                                    progress=progress)  # fmt: skip
    t1 = time.perf_counter()
    log = load_log(out)  # what was written, with its variant metadata
    files = plots.plot_log(log, out / "plots")
    t2 = time.perf_counter()
    info = viz.write_html(log, out / "playback.html")
    t3 = time.perf_counter()
    timings = {"simulation": t1 - t0, "plots": t2 - t1, "playback": t3 - t2, "total": t3 - t0}
    print(summary_table(result.metrics, log.arrays, timings), file=stream)
    print(f"wrote {out}/: result.json, log.npz, playback.html ({info.frames} frames), "
          f"plots/ ({', '.join(p.stem for p in files)})", file=stream)  # fmt: skip
    print(f"open the playback from disk: {(out / 'playback.html').resolve().as_uri()}", file=stream)
    print(f"  or live in meshcat:       youbot play {out / 'log.npz'}", file=stream)
    print(f"summary sheet:              {out / 'plots' / 'summary.png'}", file=stream, flush=True)
    return 0 if result.metrics["stable"] else 1
