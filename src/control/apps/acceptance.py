"""``youbot acceptance``: the closed-loop acceptance matrix of the adaptive controller, as a table.

Each row is one run of :data:`control.experiments.acceptance.RUNS`, a
:func:`control.experiments.scenarios.run_scenario` call (the same as ``youbot simulate``);
``--quick`` shortens every run ten-fold (for a smoke test), ``--only LABEL ...`` runs some rows.

``--robot NAME|URDF ...`` runs the any-arm acceptance instead
(:func:`control.experiments.arms.track_arm`): the default ``AdaptiveController(model, period=T)``
on each arm, every inertial parameter off by up to ±50 %, on each ``--plant``, one row per arm and
plant; exit status 1 if a run misses the bound.  Exit status 0, or 2 for a user error (an
unknown label, robot or plant).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from control.apps.parser import positive_float
from control.experiments.acceptance import RUNS, extra_metrics, labels, run_acceptance
from control.experiments.arms import TRACKING_BOUND, track_arm, tracking_row
from control.sim.logs import jsonable
from control.sim.plants import KINDS
from youbot_model.exceptions import OptionError

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "acceptance"
HELP = "the closed-loop acceptance matrix of the adaptive controller, as a table"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot acceptance``."""
    p.add_argument("--quick", action="store_true", help="every run 10x shorter")
    p.add_argument("--json", help="write all metrics to this file")
    p.add_argument("--only", nargs="*", help="labels to run")
    p.add_argument("--robot", nargs="+", metavar="NAME|URDF",
                   help="run the any-arm acceptance on these robots instead "
                        "(example-robot-data names or URDFs)")
    p.add_argument("--plant", nargs="+", choices=KINDS, default=list(KINDS),
                   help="plants of the any-arm runs (default: both)")
    p.add_argument("--duration", type=positive_float, default=60.0,
                   help="simulated time of an any-arm run [s]")
    p.add_argument("--window", type=positive_float, default=10.0,
                   help="final stretch the any-arm error is judged on [s]")


def run(args: argparse.Namespace) -> int:
    """Run the matrix (or the ``--only`` rows), print one table row per run; 0."""
    if args.robot:
        return _run_arms(args)
    known = labels()
    unknown = [x for x in args.only or () if x not in known]
    if unknown:
        raise OptionError(f"--only: unknown label {unknown[0]!r}; expected some of: {', '.join(known)}")
    rows = []
    print("| run | plant | controller | final |e| [rad] | final pos err [m] | max τ/limit | wall [s] "
          "| extra |")
    print("|---|---|---|---|---|---|---|---|")
    for r in RUNS:
        if args.only and r.label not in args.only:
            continue
        t0 = time.perf_counter()
        m = run_acceptance(r, quick=args.quick)
        extra = extra_metrics(m)
        rows.append({"label": r.label, **m})
        print(f"| {r.label} | {r.plant} | {r.controller} | {m['final_joint_error_rad']:.2e} | "
              f"{m['final_position_error_m']:.2e} | {m['max_torque_ratio']:.3f} | "
              f"{time.perf_counter() - t0:.1f} | {', '.join(f'{k}={v:.3g}' for k, v in extra.items())} |",
              flush=True)  # fmt: skip
    if args.json:
        Path(args.json).write_text(json.dumps(jsonable(rows), indent=1, default=str))
    return 0


def _run_arms(args: argparse.Namespace) -> int:
    """The any-arm acceptance: one row per robot and plant; 1 if a run misses the bound."""
    if args.window > args.duration:
        raise OptionError(f"--window: expected at most --duration ({args.duration:g} s), got {args.window:g}")
    print(f"default AdaptiveController(model, period=1 ms), parameters off by up to ±50 %, "
          f"{args.duration:g} s; bound {TRACKING_BOUND:g} rad over the last {args.window:g} s")
    print("| arm | plant | joints | max error, last window [rad] | worst joint | max τ/limit "
          "| saturation episodes | sampled ρ | controller | verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for robot in args.robot:
        for plant in args.plant:
            m = track_arm(robot, plant, duration=args.duration, window=args.window)
            rows.append(m)
            print(tracking_row(m), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(jsonable(rows), indent=1, default=str))
    return 0 if all(m["passed"] for m in rows) else 1
