"""``youbot nn-acceptance``: the learned residual subnet's acceptance, regressor-only vs ``adaptive-nn``.

``frantic`` with ±50 % parameter error and the rich friction (Stribeck on the Pinocchio plant,
MuJoCo's friction loss = true stiction), 60 s at 1 ms: the regressor-only controller
(``adaptive``) vs the one with the learned subnet (``adaptive-nn``) on both plants
(:mod:`control.experiments.nn_acceptance`).  "Final" error: max |q_d − q| over all joints in the
last 10 s (one period of the excitation) [rad].  With ``--long SECONDS`` also a long
``adaptive-nn`` run on the Pinocchio plant with the NN weight norms (max ‖Ŵ‖_F, ‖V̂‖_F and their
drift over the last minutes)::

    youbot nn-acceptance [--plants pinocchio mujoco] [--duration 60] [--long 600]
        [--seed 0] [--options '{"nn_hidden": 20}'] [--json out.json]

Exit status: 0 when every run is stable and, on every plant, the ratio regressor-only / with NN
of the final errors is >= 2 (REQUIRED_RATIO); 1 when a run is unstable or a ratio is below 2
(also when it is undefined: both final errors exactly 0); 2 for a user error (one line on
stderr; the ``--options`` are checked by building one controller with them before any run).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from control.apps.parser import non_negative_float, non_negative_int
from control.experiments.nn_acceptance import (
    FINAL_WINDOW,
    REQUIRED_RATIO,
    acceptance_rows,
    check_nn_options,
    long_run,
)
from control.experiments.scenarios import NN_OPTIONS
from control.sim.logs import jsonable
from control.sim.plants import KINDS as PLANTS
from youbot_model.exceptions import OptionError, YoubotError

__all__ = ["HELP", "NAME", "add_arguments", "report_long", "run"]

NAME = "nn-acceptance"
HELP = "acceptance of the learned residual subnet: regressor-only vs adaptive-nn"


def _options(text: str) -> dict:
    """``--options``: a JSON object of nn_* options."""
    try:
        v = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"expected a JSON object of nn_* options, got {text!r} "
                                         f"({exc})") from None
    if not isinstance(v, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object of nn_* options, got {text!r}")
    return v


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot nn-acceptance``."""
    p.add_argument("--plants", nargs="+", default=["pinocchio", "mujoco"], choices=list(PLANTS))
    p.add_argument("--duration", type=non_negative_float, default=60.0, help="simulated time per run [s]")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the ±50 %% parameter perturbation (an integer >= 0)")
    p.add_argument("--options", type=_options, default=None, help="nn_* options (JSON) over NN_OPTIONS")
    p.add_argument("--long", type=non_negative_float, default=0.0,
                   help="also a long adaptive-nn run of this many s")  # fmt: skip
    p.add_argument("--long-plant", default="pinocchio", choices=list(PLANTS))
    p.add_argument("--skip-acceptance", action="store_true")
    p.add_argument("--json", help="write the rows as JSON")


def _print_row(r: dict[str, Any]) -> None:
    """Print one row of :func:`~control.experiments.nn_acceptance.acceptance_rows` as it comes."""
    if "ratio" in r:
        print(f"{r['plant']:<10} ratio regressor-only / with NN: {r['ratio_text']} (required >= "
              f"{REQUIRED_RATIO:g}): {'pass' if r['passed'] else 'FAIL'}", flush=True)  # fmt: skip
        return
    per = np.array2string(np.array(r["per_joint_rad"]), precision=2)
    print(f"{r['plant']:<10} {r['controller']:<12} final max|e| (last {FINAL_WINDOW:g} s) "
          f"{r['final_error_rad']:.3e} rad  per joint {per}  stable {r['stable']}  wall {r['wall_s']:.1f} s",
          flush=True)  # fmt: skip


def report_long(duration: float, options: dict | None, plant: str = "pinocchio") -> dict[str, Any]:
    """Run :func:`control.experiments.nn_acceptance.long_run`, print its weight norms, their
    drift over the last minutes and the max |e| per 10 s window; return them (a JSON row)."""
    norms, windows, wall, stable = long_run(duration, options, plant)
    if not norms.size:  # nn_hidden = 0, or a run shorter than the first sample (0.1 s)
        hidden = dict(NN_OPTIONS, **(options or {}))["nn_hidden"]
        label = "regressor only" if hidden == 0 else "adaptive-nn, no NN weight norms sampled (< 0.1 s)"
        print(f"long run {duration:g} s ({plant}, rich friction, {label}): stable {stable}")
        print("  max |e| per 10 s window [rad]: " + " ".join(f"{w:.2e}" for w in windows))
        return {"windows": windows, "stable": stable}
    t, nw, nv, nreg = norms.T
    print(f"long run {duration:g} s ({plant}, rich friction, adaptive-nn): stable {stable}, "
          f"wall {wall:.0f} s")
    print(f"  max ||W||_F {nw.max():.4g}, max ||V||_F {nv.max():.4g}, "
          f"max ||regressor weights|| {nreg.max():.4g}")
    for a in (60.0, 120.0, 300.0):
        if duration > a + 60.0:
            m0 = (t >= duration - a - 60.0) & (t < duration - a)
            m1 = t >= duration - 60.0
            dw = (nw[m1].mean() / nw[m0].mean() - 1) * 100
            dv = (nv[m1].mean() / nv[m0].mean() - 1) * 100
            print(f"  mean over the last minute vs the minute {a:g} s before: ||W|| {nw[m1].mean():.5g} vs "
                  f"{nw[m0].mean():.5g} ({dw:+.2f} %), ||V|| {nv[m1].mean():.5g} vs {nv[m0].mean():.5g} "
                  f"({dv:+.2f} %)")
    print("  max |e| per 10 s window [rad]: " + " ".join(f"{w:.2e}" for w in windows))
    return {"t": t.tolist(), "W": nw.tolist(), "V": nv.tolist(), "windows": windows, "stable": stable}


def run(args: argparse.Namespace) -> int:
    """Exit status 0 (every run stable, every ratio >= 2), 1 (a run unstable or a ratio below 2
    or undefined); a user error raises (exit 2: one line)."""
    if args.duration == 0 and not args.skip_acceptance:
        raise OptionError("--duration: expected a positive time [s], got 0")
    try:
        check_nn_options(args.options)
    except YoubotError as exc:
        raise OptionError(f"--options: {exc}") from exc
    print(f"NN options: {dict(NN_OPTIONS, **(args.options or {}))}")
    rows = []
    if not args.skip_acceptance:
        for r in acceptance_rows(args.plants, args.duration, args.options, args.seed):
            _print_row(r)
            rows.append(r)
    if args.long:
        rows.append({"long": report_long(args.long, args.options, args.long_plant), "plant": args.long_plant})
    if args.json:
        Path(args.json).write_text(json.dumps(jsonable(rows), indent=1))
    stable = all(r["stable"] for r in rows if "stable" in r) and all(r["long"]["stable"] for r in rows
                                                                    if "long" in r)  # fmt: skip
    passed = all(r["passed"] for r in rows if "ratio" in r)
    reasons = [*([] if stable else ["a run unstable"]),
               *([] if passed else [f"a ratio below {REQUIRED_RATIO:g} or undefined"])]  # fmt: skip
    if reasons:
        print(f"youbot {NAME}: FAILED ({', '.join(reasons)})", flush=True)
    return 0 if stable and passed else 1
