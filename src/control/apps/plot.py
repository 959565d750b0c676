"""``youbot plot``: the thesis-style figures of a simulation log or a recording (PNG, SVG or PDF).

LOG is what ``youbot play`` reads (a recording is read and checked the same way; it has no
reference, so only the figures of its fields are drawn).  ``--robot NAME|URDF`` (and ``--tool
FRAME``) is the model of the log instead of the youBot variant it implies: the forward
kinematics of a recording's tool path, the true parameters the weights are compared with.
A log that gives none of the asked figures (all its joint positions non-finite, or ``--figure
weights`` of a log without weights) is refused: exit status 2 and one line, no empty folder of
blank figures.
"""

from __future__ import annotations

import argparse

from control.apps.play import LOG_FORMATS, add_recording_arguments, add_robot_arguments, robot_option, warn
from control.viz.plots import FIGURES, FORMATS

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "plot"
HELP = "thesis-style figures of a simulation log or a recording (PNG, SVG)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot plot``."""
    p.add_argument("log", metavar="LOG", help=LOG_FORMATS)
    p.add_argument("--out", required=True, metavar="DIR", help="directory for the figures")
    p.add_argument("--format", action="append", choices=FORMATS, help="png (default), svg or pdf; repeatable")
    p.add_argument("--figure", action="append", choices=FIGURES, metavar="NAME",
                   help=f"only this figure (repeatable): {', '.join(FIGURES)}")  # fmt: skip
    add_robot_arguments(p, "to compute the tool path of a recording and the true parameters with")
    add_recording_arguments(p)


def run(args: argparse.Namespace) -> int:
    """Write the figures and print their paths; returns 0."""
    from control.sim.logs import load_log
    from control.viz.plots import plot_log

    log = load_log(args.log, topic=args.topic, convention=args.convention, check=True, force=args.force,
                   robot=robot_option(args))  # fmt: skip
    warn(f"youbot {NAME}", log.notes)
    files = plot_log(log, args.out, formats=args.format or ["png"], figures=args.figure or FIGURES)
    for f in files:
        print(f)
    return 0
