"""``youbot acceptance``: the closed-loop acceptance matrix of the adaptive controller, as a table.

Each row is one run of :data:`control.experiments.acceptance.RUNS`, a
:func:`control.experiments.scenarios.run_scenario` call (the same as ``youbot simulate``);
``--quick`` shortens every run ten-fold (for a smoke test), ``--only LABEL ...`` runs some rows.
Exit status 0, or 2 for a user error (an unknown label).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from control.experiments.acceptance import RUNS, extra_metrics, labels, run_acceptance
from control.sim.logs import jsonable
from youbot_model.exceptions import OptionError

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "acceptance"
HELP = "the closed-loop acceptance matrix of the adaptive controller, as a table"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot acceptance``."""
    p.add_argument("--quick", action="store_true", help="every run 10x shorter")
    p.add_argument("--json", help="write all metrics to this file")
    p.add_argument("--only", nargs="*", help="labels to run")


def run(args: argparse.Namespace) -> int:
    """Run the matrix (or the ``--only`` rows), print one table row per run; 0."""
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
