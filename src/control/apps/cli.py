"""The ``youbot`` command: one console script, one subcommand per tool.

Every command is a module of :mod:`control.apps` with the same four names: ``NAME`` (the
subcommand), ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int`` (the exit
status).  :data:`COMMANDS` is the table; :func:`build_parser` makes one :class:`ToolParser`
subcommand of each, so usage lines and errors all say ``youbot NAME``.  A user's mistake
(:data:`~control.apps.parser.USER_ERRORS`) ends with exit status 2 and one line on stderr, never
a traceback.

In a checkout, ``python tools/<file>.py ARGS`` runs ``youbot <command> ARGS`` (:func:`run_tool`;
the file names are in :data:`TOOL_FILES`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from types import ModuleType

from control.apps import (
    acceptance,
    bench,
    demo,
    docs,
    faults,
    generate_urdf,
    identify,
    info,
    nn_acceptance,
    play,
    plot,
    simulate,
    sweep,
    teach,
    validate,
)
from control.apps.parser import USER_ERRORS, ToolParser, report_user_error

__all__ = ["COMMANDS", "TOOL_FILES", "build_parser", "command", "main", "run_tool"]

#: The command table, in the order ``youbot --help`` lists it.
COMMANDS: tuple[ModuleType, ...] = (validate, info, simulate, play, plot, demo, bench, sweep, faults, teach,
                                    identify, acceptance, nn_acceptance, generate_urdf, docs)

#: ``tools/<file>.py`` → subcommand, where the two names differ.
TOOL_FILES: dict[str, str] = {
    "validate_model": "validate",
    "model_info": "info",
    "playback": "play",
    "plots": "plot",
    "nn_acceptance": "nn-acceptance",
    "generate_urdf": "generate-urdf",
    "update_docs": "docs",
}

def command(name: str) -> ModuleType:
    """The command module named ``name`` (e.g. ``"validate"``).

    Raises:
        KeyError: no such command.
    """
    for c in COMMANDS:
        if c.NAME == name:
            return c
    raise KeyError(name)


def build_parser() -> ToolParser:
    """The ``youbot`` parser with one subcommand per entry of :data:`COMMANDS`."""
    ap = ToolParser(prog="youbot", description="KUKA youBot model, guidance and adaptive control tools")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=ToolParser, metavar="COMMAND")
    for c in COMMANDS:
        p = sub.add_parser(c.NAME, help=c.HELP, description=(c.__doc__ or c.HELP).split("\n\n")[0],
                           formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
        c.add_arguments(p)
        p.set_defaults(run=c.run, parser=p)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``youbot`` console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args, extra = build_parser().parse_known_args(argv)
    if extra:  # reported by the subcommand's parser, so that the line names `youbot NAME`
        args.parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return int(args.run(args))
    except USER_ERRORS as exc:  # e.g. a bad parameter file, --json into a missing directory
        return report_user_error(f"youbot {args.command}", exc)


def run_tool(path: str) -> None:
    """``tools/<file>.py`` entry: ``youbot <command> <argv>``, exiting with its status.

    Args:
        path: the shim's ``__file__``; its stem names the command (:data:`TOOL_FILES`).
    """
    stem = Path(path).stem
    sys.exit(main([TOOL_FILES.get(stem, stem), *sys.argv[1:]]))
