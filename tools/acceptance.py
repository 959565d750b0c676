#!/usr/bin/env python3
"""Run the closed-loop acceptance matrix of the adaptive controller and print it as a table.

Usage: ``python tools/acceptance.py [--quick] [--json FILE] [--only NAME ...]``.  Each row is one
``control.experiments.scenarios.run_scenario`` call (the same as ``tools/simulate.py``); ``--quick`` shortens
every run ten-fold (for a smoke test).  This takes about 15 minutes on a 2-core machine.
"""

from __future__ import annotations

import json
import sys
import time

from control.apps.parser import ToolParser
from control.experiments.scenarios import run_scenario

#: (label, scenario, plant, controller, period [s], jitter [s], duration [s])
RUNS = [
    ("frantic-1ms", "frantic", "pinocchio", "adaptive", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "pinocchio", "adaptive-frozen", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "pinocchio", "pd-gravity", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "pinocchio", "computed-torque", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "mujoco", "adaptive", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "mujoco", "adaptive-frozen", 1e-3, 0.0, 60.0),
    ("frantic-2.5ms", "frantic", "pinocchio", "adaptive", 2.5e-3, 5e-4, 60.0),
    ("frantic-2.5ms", "frantic", "mujoco", "adaptive", 2.5e-3, 5e-4, 60.0),
    ("circle20", "circle20", "pinocchio", "adaptive", 1e-3, 0.0, 15.0),
    ("circle20", "circle20", "mujoco", "adaptive", 1e-3, 0.0, 15.0),
    ("circle90", "circle90", "pinocchio", "adaptive", 1e-3, 0.0, 15.0),
    ("circle90", "circle90", "mujoco", "adaptive", 1e-3, 0.0, 15.0),
    ("line300", "line300", "pinocchio", "adaptive", 1e-3, 0.0, 5.0),
    ("line300", "line300", "mujoco", "adaptive", 1e-3, 0.0, 5.0),
    ("flatcircle", "flatcircle", "pinocchio", "adaptive", 1e-3, 0.0, 13.0),
    ("flatcircle", "flatcircle", "mujoco", "adaptive", 1e-3, 0.0, 13.0),
    ("hold", "hold", "pinocchio", "gravity", 1e-3, 0.0, 5.0),
    ("hold", "hold", "mujoco", "gravity", 1e-3, 0.0, 5.0),
    ("frantic-10min", "frantic", "pinocchio", "adaptive", 1e-3, 0.0, 600.0),
]

COLUMNS = ("final_joint_error_rad", "final_position_error_m", "max_torque_ratio", "wall_time_s")


def main(argv: list[str] | None = None) -> int:
    ap = ToolParser(prog="acceptance", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="every run 10x shorter")
    ap.add_argument("--json", help="write all metrics to this file")
    ap.add_argument("--only", nargs="*", help="labels to run")
    args = ap.parse_args(argv)
    labels = [run[0] for run in RUNS]
    unknown = [x for x in args.only or () if x not in labels]
    if unknown:
        ap.error(f"--only: unknown label {unknown[0]!r}; expected some of: {', '.join(labels)}")
    rows = []
    print("| run | plant | controller | final |e| [rad] | final pos err [m] | max τ/limit | wall [s] "
          "| extra |")
    print("|---|---|---|---|---|---|---|---|")
    for label, name, plant, ctrl, period, jitter, duration in RUNS:
        if args.only and label not in args.only:
            continue
        t0 = time.perf_counter()
        m = run_scenario(name, plant=plant, controller=ctrl, period=period, jitter=jitter,
                         duration=duration / 10 if args.quick else duration, progress=False).metrics
        keys = ("drift_after_release_m_per_s", "weight_norm_change_last_half")
        extra = {k: m[k] for k in keys
                 if k in m and m[k] is not None}  # fmt: skip
        rows.append({"label": label, **m})
        print(f"| {label} | {plant} | {ctrl} | {m['final_joint_error_rad']:.2e} | "
              f"{m['final_position_error_m']:.2e} | {m['max_torque_ratio']:.3f} | "
              f"{time.perf_counter() - t0:.1f} | {', '.join(f'{k}={v:.3g}' for k, v in extra.items())} |",
              flush=True)  # fmt: skip
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
