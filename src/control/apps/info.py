"""``youbot info``: joints, limits, masses and the tool pose at the named poses of each variant.

``--robot NAME|URDF`` describes another robot instead (:func:`youbot_model.load_robot`): its
joints and the tool frame (``--tool FRAME``, default the model's last frame) at the neutral
configuration and at the middle of the joint ranges.
"""

from __future__ import annotations

import argparse

import youbot_model as ym

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "info"
HELP = "joints, limits, masses and named poses of the model variants"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot info``."""
    p.add_argument("--base", action="append", choices=ym.BASES, help="variant(s); default all")
    p.add_argument("--params", action="append", help="kuka, thesis or a parameter file; default both")
    p.add_argument("--robot", metavar="NAME|URDF",
                   help="describe another robot: an example-robot-data name (ur5, panda, xarm7, ...) "
                        "or a URDF path")
    p.add_argument("--tool", metavar="FRAME",
                   help=f"tool frame (default {ym.TOOL_FRAME} on the youBot, else the model's last frame)")


def run(args: argparse.Namespace) -> int:
    """Print one block per (base, params) variant, or the block of ``--robot``; returns 0."""
    from youbot_model.info import describe, describe_robot

    if args.robot and args.robot != "youbot":
        print(describe_robot(ym.load_robot(args.robot, tool=args.tool)), end="\n\n")
        return 0
    if args.tool is not None:
        ym.tool_frame(ym.load(), args.tool)  # refuse an unknown frame with the valid ones
    for base in args.base or list(ym.BASES):
        for params in args.params or list(ym.PARAM_SETS):
            print(describe(base, params), end="\n\n")
    return 0
