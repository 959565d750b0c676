"""``youbot info``: joints, limits, masses and the tool pose at the named poses of each variant."""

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


def run(args: argparse.Namespace) -> int:
    """Print one block per (base, params) variant; returns 0."""
    from youbot_model.info import describe

    for base in args.base or list(ym.BASES):
        for params in args.params or list(ym.PARAM_SETS):
            print(describe(base, params), end="\n\n")
    return 0
