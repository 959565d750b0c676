"""The ``youbot`` command: one console script, one subcommand per tool.

Every command is a module of :mod:`control.apps` with the same four names: ``NAME`` (the
subcommand), ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int`` (the exit
status).  :data:`COMMANDS` is the table; :func:`build_parser` makes one :class:`ToolParser`
subcommand of each, so usage lines and errors all say ``youbot NAME``; a command typed as two
words (:data:`TWO_WORDS`: ``youbot identify design`` is ``identify-design``) has its ``PROG``
(``youbot identify design``) in them instead.  A user's mistake
(:data:`~control.apps.parser.USER_ERRORS`) ends with exit status 2 and one line on stderr, never
a traceback.  SIGINT (Ctrl-C) and SIGTERM end every command alike (:mod:`control.apps.signals`):
the command drops or finishes what it was doing, its ``finally`` blocks stop its children, and
:func:`main` prints one line, ``youbot NAME: interrupted (SIGINT)``, and returns 130 (SIGINT) or
143 (SIGTERM); the signals after the first are ignored while it stops.

In a checkout, ``python tools/<file>.py ARGS`` runs ``youbot <command> ARGS``
(:func:`control.apps.__main__.run_tool`; the file names are in :data:`TOOL_FILES`).
"""

from __future__ import annotations

import argparse
import sys
from types import ModuleType

from control.apps import (
    acceptance,
    bench,
    demo,
    docs,
    faults,
    generate_urdf,
    identify,
    identify_design,
    info,
    nn_acceptance,
    play,
    plot,
    reproduce,
    simulate,
    sweep,
    teach,
    validate,
)
from control.apps.parser import USER_ERRORS, ToolParser, report_user_error
from control.apps.signals import interrupt_on_signals, interrupted_by, report_interrupt

__all__ = ["COMMANDS", "TOOL_FILES", "TWO_WORDS", "build_parser", "command", "main", "program", "routed"]

#: The command table, in the order ``youbot --help`` lists it.
COMMANDS: tuple[ModuleType, ...] = (validate, info, simulate, play, plot, demo, bench, sweep, faults, teach,
                                    identify, identify_design, acceptance, nn_acceptance, generate_urdf, docs,
                                    reproduce)  # fmt: skip

#: Commands typed as two words: ``youbot identify design ARGS`` runs ``identify-design`` (a module's
#: ``PROG`` is then the program its usage lines and errors name).
TWO_WORDS: dict[tuple[str, str], str] = {("identify", "design"): "identify-design"}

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
                           formatter_class=argparse.RawDescriptionHelpFormatter,
                           prog=getattr(c, "PROG", None))  # fmt: skip
        c.add_arguments(p)
        p.set_defaults(run=c.run, parser=p)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``youbot`` console script; returns the exit status."""
    argv = routed(sys.argv[1:] if argv is None else list(argv))
    prog = program(argv)
    try:
        with interrupt_on_signals():
            args, extra = build_parser().parse_known_args(argv)
            if extra:  # reported by the subcommand's parser, so that the line names `youbot NAME`
                args.parser.error(f"unrecognized arguments: {' '.join(extra)}")
            try:
                return int(args.run(args))
            except USER_ERRORS as exc:  # e.g. a bad parameter file, --json into a missing directory
                if interrupted_by(exc) is not None:  # the error an interrupt turned into
                    raise
                return report_user_error(args.parser.prog, exc)
    except Exception as exc:
        if interrupted_by(exc) is None:
            raise
        return report_interrupt(prog, exc, ignore=False)  # an interrupt C code turned into an error
    except KeyboardInterrupt as exc:  # an Interrupted (SIGINT, SIGTERM) or a bare Ctrl-C
        return report_interrupt(prog, exc, ignore=False)  # the handlers: as interrupt_on_signals left them


def routed(argv: list[str]) -> list[str]:
    """``argv`` with a two-word command (:data:`TWO_WORDS`, e.g. ``identify design``) as its
    table name (``identify-design``)."""
    name = TWO_WORDS.get((argv[0], argv[1])) if len(argv) >= 2 else None
    return [name, *argv[2:]] if name else argv


def program(argv: list[str]) -> str:
    """``youbot NAME`` for the command ``argv`` names (its first word that is a command; a
    two-word one as it is typed), else ``youbot``: the program in the interrupt line."""
    argv = routed(argv)
    names = {c.NAME for c in COMMANDS}
    name = next((a for a in argv if not a.startswith("-")), "")
    return str(getattr(command(name), "PROG", f"youbot {name}")) if name in names else "youbot"
