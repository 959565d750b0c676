"""``youbot simulate``: run a named scenario of the thesis, closed loop or kinematic.

Every scenario of :data:`control.experiments.scenarios.REGISTRY` can be run.  The closed-loop
ones run a controller on a plant, the kinematic ones the Jacobian guidance on ideal double
integrators (thesis eq. 23; of the options only ``--period``, ``--revolutions``, ``--out``,
``--html`` and ``--plots`` apply to them); both print their metrics.  ``--out DIR`` writes
``log.npz`` and ``result.json``, ``--html`` the meshcat playback and ``--plots`` the figures.
``--params FILE`` of a file written by ``youbot identify`` (an ``identification:`` section) is the
controller's belief, not the plant's truth (:mod:`control.experiments.belief`: the plant is the
file's base parameter set, the controller starts from the identified model unperturbed;
``result.json`` says ``belief``).  ``--robot NAME|URDF`` runs a joint-space scenario
(``frantic``, ``hold``) on another arm (:func:`youbot_model.load_robot`), ``--tool FRAME`` sets
the run's tool frame; the Cartesian and kinematic scenarios are the youBot's.  Exit status 0
when the run was stable, 1 when not, 2 for a user error.  ``--trajectory FILE.csv`` plays a
tabulated joint reference (:func:`control.core.trajectories.periodic.load_trajectory`, e.g. the
output of ``youbot identify design``) in ``frantic`` instead of its excitation.

A closed-loop run's log is held in memory: its size is estimated from the duration, the period
and the arm's joints before the run (:func:`control.sim.budget.log_bytes`; 86400 s at 1 kHz
on the youBot is about 60 GB) and a run over the 2 GB memory budget is refused (exit 2, one line
with the estimate and the budget); ``--force`` goes past the budget.

Nothing is left half written: ``--out DIR`` is written as a whole (the tool owns the folder).
The run's files — ``log.npz``, ``result.json`` and the ``--plots`` / ``--html`` outputs that lie
inside DIR — go into a fresh temporary folder next to DIR, which replaces DIR when they are all
written (:func:`youbot_model.files.atomic_directory`; other files a user kept in DIR are carried
over).  An interrupted run leaves the previous DIR as it was.  A playback file outside DIR is
written atomically on its own.
"""

from __future__ import annotations

import argparse
import contextlib
import math
from pathlib import Path
from typing import Any

from control.apps.parser import non_negative_float, non_negative_int, positive_float, positive_int
from control.experiments.belief import split_params
from control.experiments.scenarios import CONTROLLERS, REGISTRY
from control.sim.plants import KINDS
from youbot_model.budget import MEMORY_BUDGET
from youbot_model.exceptions import OptionError
from youbot_model.files import atomic_directory

__all__ = ["HELP", "NAME", "OWNED", "add_arguments", "print_metrics", "run"]

NAME = "simulate"
HELP = "run a named scenario of the thesis (closed loop or kinematic)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot simulate``."""
    names = list(REGISTRY)
    p.add_argument("scenario", choices=names, metavar="SCENARIO", help=", ".join(names))
    p.add_argument("--plant", choices=KINDS, default="pinocchio")
    p.add_argument("--controller", choices=CONTROLLERS, help="default: the scenario's")
    p.add_argument("--period", type=positive_float, default=1e-3, help="control period [s]")
    p.add_argument("--jitter", type=non_negative_float, default=0.0, help="period jitter half-width [s]")
    p.add_argument("--duration", type=positive_float, help="simulated time [s]")
    p.add_argument("--perturb", type=non_negative_float, help="controller parameter error fraction")
    p.add_argument("--seed", type=non_negative_int, default=0)
    p.add_argument("--params", default="kuka",
                   help="the plant's parameter set (the truth; youBot only); a file written by `youbot "
                        "identify` is the controller's belief instead (the plant: its base parameter set)")
    p.add_argument("--robot", metavar="NAME|URDF",
                   help="another arm (an example-robot-data name such as ur5, panda, xarm7, or a URDF "
                        "path): the joint-space scenarios (frantic, hold) only; default the youBot")
    p.add_argument("--tool", metavar="FRAME",
                   help="the tool frame of the run (default gripper_tip on the youBot, else the model's "
                        "last frame)")
    p.add_argument("--trajectory", metavar="FILE.csv",
                   help="frantic only: play this tabulated reference (t, q1..qn, dq1..dqn, ddq1..ddqn; "
                        "`youbot identify design` writes one) instead of its excitation, repeated "
                        "periodically")
    p.add_argument("--revolutions", type=positive_int, default=25, help="kinematic-circle only")
    p.add_argument("--out", help="directory for log.npz and result.json")
    p.add_argument("--html", help="also write the meshcat playback as this self-contained HTML file")
    p.add_argument("--plots", metavar="DIR", help="also write the plots (PNG) into this directory")
    p.add_argument("--observer", action="store_true",
                   help="run the momentum observer and contact detector (always on for push); adds "
                        "detected, detection_latency_s, direction_error_deg, false_alarms to result.json")
    p.add_argument("--force", action="store_true",
                   help=f"go past the {MEMORY_BUDGET / 1e9:g} GB memory budget of the run's log (a long "
                        "run at a short period)")  # fmt: skip
    p.add_argument("--rich-friction", action="store_true",
                   help="plant friction richer than the controller's model: Stribeck on the Pinocchio "
                        "plant (F_s = 1.5 F_c, v_s = 0.05 rad/s); MuJoCo's friction loss is true stiction")


def run(args: argparse.Namespace) -> int:
    """Run the scenario, print its metrics, write the requested outputs."""
    from control.experiments import scenarios

    robot = {"robot": args.robot} if args.robot and args.robot != "youbot" else {}
    if robot and args.params != "kuka":
        raise OptionError("--params is the youBot's parameter set; it does not apply with --robot")
    if robot and args.html:
        raise OptionError("--html plays the youBot back; it does not apply with --robot")
    if args.tool is not None:
        robot["tool"] = args.tool
    params, belief = split_params(args.params) if "robot" not in robot else (args.params, None)
    if belief is not None:
        robot["belief"] = belief
    if args.trajectory is not None:  # a bad file: LogError naming it (exit 2)
        if args.scenario != "frantic":
            raise OptionError(f"--trajectory replaces the excitation of frantic; scenario {args.scenario!r} "
                              "has its own reference")  # fmt: skip
        from control.core.trajectories.periodic import load_trajectory

        robot["reference"] = load_trajectory(args.trajectory)
    with contextlib.ExitStack() as stack:
        out = None
        if args.out:
            out = stack.enter_context(atomic_directory(args.out, owned=OWNED))
            args = _inside(args, Path(args.out), out)
        res = scenarios.run_scenario(
            args.scenario, plant=args.plant, controller=args.controller, period=args.period,
            jitter=args.jitter, duration=args.duration, perturb=args.perturb, seed=args.seed,
            out=out, params=params,
            observer=True if args.observer else None, rich_friction=args.rich_friction,
            revolutions=args.revolutions, memory_budget=math.inf if args.force else MEMORY_BUDGET, **robot,
        )  # fmt: skip
        metrics = res.metrics
        print_metrics(metrics)
        if args.html or args.plots:
            _artefacts(res, args)
    return 0 if metrics.get("stable", True) else 1


#: The entries of ``--out DIR`` that ``youbot simulate`` writes (its stale ones are not kept).
OWNED = ("log.npz", "result.json", "plots", "playback.html")


def _inside(args: argparse.Namespace, target: Path, tmp: Path) -> argparse.Namespace:
    """``args`` with the ``--plots`` / ``--html`` paths inside ``target`` moved into ``tmp``
    (the temporary folder that becomes ``target``); the printed paths stay the user's."""
    new = argparse.Namespace(**vars(args))
    new.shown = {}
    for name in ("plots", "html"):
        value = getattr(args, name)
        if not value:
            continue
        try:
            rel = Path(value).resolve().relative_to(target.resolve())
        except ValueError:
            continue
        setattr(new, name, str(tmp / rel))
        new.shown[name] = value
    return new


def _artefacts(result: object, args: argparse.Namespace) -> None:
    """--plots DIR and --html FILE, from the run's log and metrics."""
    from control.sim.logs import load_log

    log = load_log(result)
    shown = getattr(args, "shown", {})
    if args.plots:
        from control.viz.plots import plot_log

        files = plot_log(log, args.plots)
        print(f"  plots: {len(files)} files in {shown.get('plots', args.plots)}")
    if args.html:
        from control.viz.playback import write_html

        info = write_html(log, args.html)
        print(f"  playback: {shown.get('html', args.html)} ({info.describe()})")


def print_metrics(metrics: dict[str, Any]) -> None:
    """Print the scalar metrics of a run, one ``name  value`` line each."""
    keys = [k for k, v in metrics.items() if isinstance(v, (int, float, str, bool))]
    width = max(len(k) for k in keys)
    for k in keys:
        v = metrics[k]
        text = f"{v:.4g}" if isinstance(v, float) else str(v)
        print(f"  {k:<{width}}  {text}")
