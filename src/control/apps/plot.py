"""``youbot plot``: the thesis-style figures of a simulation log (PNG, SVG or PDF)."""

from __future__ import annotations

import argparse

from control.viz.plots import FIGURES, FORMATS

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "plot"
HELP = "thesis-style figures of a simulation log (PNG, SVG)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot plot``."""
    p.add_argument("log", metavar="LOG", help="log.npz, or the folder holding it")
    p.add_argument("--out", required=True, metavar="DIR", help="directory for the figures")
    p.add_argument("--format", action="append", choices=FORMATS, help="png (default), svg or pdf; repeatable")
    p.add_argument("--figure", action="append", choices=FIGURES, metavar="NAME",
                   help=f"only this figure (repeatable): {', '.join(FIGURES)}")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Write the figures and print their paths; returns 0."""
    from control.viz.plots import plot_log

    files = plot_log(args.log, args.out, formats=args.format or ["png"], figures=args.figure or FIGURES)
    for f in files:
        print(f)
    return 0
