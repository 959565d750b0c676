"""``youbot teach``: guide the gravity-compensated arm by hand, record, smooth within the limits, replay.

``youbot teach record --out DIR`` runs the hand-guided gravity-compensation phase and writes
``DIR/log.npz`` and ``DIR/result.json``; ``youbot teach replay LOG --out DIR`` smooths any log's
``(t, q)`` within the joint position, velocity and acceleration limits and replays it with the
adaptive controller (:mod:`control.experiments.teach`).  Exit status 0 when the run was stable,
1 when not, 2 for a user error (one line on stderr).

``--vmax`` and ``--amax`` may only tighten the model's limits (its URDF velocity limits and the
toolkit's acceleration bound :data:`~control.experiments.teach.ACCELERATION_LIMIT`): a larger
value is a user error naming the model's limit; the replay's ``velocity_ratio`` and
``acceleration_ratio`` are measured against the model's limits.  A run whose estimated memory
exceeds :data:`~control.experiments.teach.MEMORY_BUDGET` (a long ``--duration``, a tiny
``--knot-spacing``, a replay slowed down by a tiny ``--vmax``) is refused before any work unless
``--force`` is given (:mod:`control.experiments.teach.budget`).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import pinocchio as pin

import youbot_model as ym
from control.apps.parser import ToolParser, arg_type, non_negative_float, non_negative_int, positive_float
from control.apps.signals import critical_section
from control.core.controller import PERIOD_RANGE
from control.experiments import teach
from control.experiments.results import save
from control.sim.plants import KINDS
from control.sim.simulation import SimResult
from youbot_model.exceptions import LogError, OptionError

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "teach"
HELP = "teach and repeat: record hand guiding, smooth within the joint limits, replay"

_LO, _HI = PERIOD_RANGE
#: ``--period``: a control period the controllers accept [s].
_PERIOD = arg_type(float, lambda v: math.isfinite(v) and _LO <= v <= _HI,
                   f"a control period in [{_LO:g}, {_HI:g}] s")  # fmt: skip
#: ``--perturb``: the controller's parameter error, as :func:`control.experiments.teach.replay` accepts it.
_PERTURB = arg_type(float, lambda v: 0 <= v <= 0.9, "a fraction in [0, 0.9]")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The subcommands ``record`` and ``replay`` of ``youbot teach`` and their options."""
    sub = p.add_subparsers(dest="action", required=True, parser_class=ToolParser, metavar="{record,replay}")
    rec = sub.add_parser("record", help="the hand-guided gravity-compensation phase: write DIR/log.npz")
    rec.add_argument("--out", required=True, help="directory for log.npz and result.json")
    rec.add_argument("--duration", type=positive_float, default=teach.TEACH_DURATION,
                     help="recording length [s]")  # fmt: skip
    rep = sub.add_parser("replay", help="smooth LOG's (t, q) within the limits and replay it")
    rep.add_argument("log", metavar="LOG", help="a log.npz (or its folder) with t and q")
    rep.add_argument("--out", required=True, help="directory for the replay's log.npz and result.json")
    rep.add_argument("--perturb", type=_PERTURB, default=0.5, help="controller parameter error (default 0.5)")
    rep.add_argument("--cutoff", type=positive_float, default=teach.CUTOFF,
                     help=f"smoothing cut-off [Hz] (default {teach.CUTOFF:g})")  # fmt: skip
    rep.add_argument("--knot-spacing", type=positive_float, default=teach.KNOT_SPACING,
                     help="quintic knot spacing [s]")  # fmt: skip
    rep.add_argument("--margin", type=non_negative_float, default=teach.POSITION_MARGIN,
                     help="kept from position limits [rad]")  # fmt: skip
    rep.add_argument("--amax", type=positive_float, default=teach.ACCELERATION_LIMIT,
                     help=f"acceleration limit [rad/s^2], at most the toolkit's {teach.ACCELERATION_LIMIT:g} "
                          "(the default)")  # fmt: skip
    rep.add_argument("--vmax", type=positive_float,
                     help="velocity limit [rad/s], at most the model's (the default)")  # fmt: skip
    for q in (rec, rep):
        q.add_argument("--force", action="store_true",
                       help=f"go past the {teach.MEMORY_BUDGET / 1e9:g} GB memory budget (a long recording, "
                            "fine knots, a slow replay)")  # fmt: skip
        q.add_argument("--plant", choices=KINDS, default="pinocchio")
        q.add_argument("--period", type=_PERIOD, default=1e-3,
                       help=f"control period [s], in [{_LO:g}, {_HI:g}] (default 1e-3)")  # fmt: skip
        q.add_argument("--seed", type=non_negative_int, default=0, help="simulation seed, an integer >= 0")


def _budget(args: argparse.Namespace) -> float:
    return math.inf if args.force else teach.MEMORY_BUDGET


def _write(result: SimResult, out: Path, robot: pin.RobotWrapper, extra: dict[str, Any]) -> None:
    """Write DIR/log.npz and DIR/result.json, each atomically and the pair as a critical section:
    a SIGINT/SIGTERM meanwhile is acted on after both (never a new log with the old metrics)."""
    with critical_section():
        save(SimResult(result.log, {**extra, **result.metrics}), out, robot)


def _summary(metrics: dict[str, Any], keys: tuple[str, ...]) -> None:
    for k in keys:
        if k in metrics:
            v = metrics[k]
            print(f"  {k:<28} {v:.4g}" if isinstance(v, float) else f"  {k:<28} {v}")


def _record(args: argparse.Namespace) -> int:
    out = Path(args.out)
    robot = ym.load("fixed")
    res = teach.record_hand_guided(robot, args.plant, duration=args.duration, period=args.period,
                                   seed=args.seed, progress=None, memory_budget=_budget(args))  # fmt: skip
    _write(res, out, robot, {"scenario": "teach-record", "plant": args.plant, "controller": "gravity"})
    print(f"recorded {res.log['t'].size} samples of hand guiding ({args.plant} plant) into {out}/log.npz")
    _summary(res.metrics, ("stable", "hand_peak_force_N", "duration_s"))
    return 0 if res.metrics["stable"] else 1


def _replay(args: argparse.Namespace) -> int:
    from control.sim.logs import load_log

    out = Path(args.out)
    log = load_log(args.log)
    n = log.finite_samples("q")
    if n < 10:
        raise LogError(f"only {n} finite samples of t and q; at least 10 needed", log.path, "q")
    robot = ym.load(log.base, log.params)
    q = log.configurations(robot.model, log["q"][:n])
    try:
        limits = teach.Limits.of(robot.model, args.amax, args.vmax)
    except OptionError as exc:  # above the model's: name the option
        option = "--vmax" if str(exc).startswith("velocity") else "--amax"
        raise OptionError(f"{option}: {exc}") from None
    try:
        res, _ = teach.repeat(log.t[:n], q, robot, args.plant, args.period, args.perturb, args.seed, limits,
                              args.cutoff, args.knot_spacing, args.margin, memory_budget=_budget(args),
                              progress=None)  # fmt: skip
    except LogError as exc:  # a recorded sample out of range: name the file
        if exc.path is not None:
            raise
        raise LogError(exc.problem, log.path, exc.field) from None
    _write(res, out, robot, {"scenario": "teach-replay", "plant": args.plant, "controller": "adaptive",
                             "perturb": args.perturb, "source_log": str(args.log),
                             "base": log.base})  # fmt: skip
    print(f"replayed {args.log} ({n} samples, time scale {res.metrics['time_scale']:.4g}) into {out}/")
    _summary(res.metrics, ("stable", "replay_max_joint_error_rad", "replay_rms_joint_error_rad",
                           "replay_max_tool_error_m", "replay_rms_tool_error_m", "smoothing_max_deviation_m",
                           "path_max_error_m", "trajectory_duration_s"))  # fmt: skip
    for k in ("velocity_ratio", "acceleration_ratio"):  # of the model's limits
        print(f"  {'max ' + k:<28} {max(res.metrics[k]):.4g}")
    return 0 if res.metrics["stable"] else 1


def run(args: argparse.Namespace) -> int:
    """``record`` or ``replay``; 0 for a stable run, 1 for an unstable one (a user error is
    raised: one line and exit status 2, :mod:`control.apps.cli`)."""
    return _record(args) if args.action == "record" else _replay(args)
