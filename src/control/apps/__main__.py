"""The ``youbot`` console script and ``python -m control.apps ARGS`` (= ``youbot ARGS``).

:func:`main` makes SIGINT and SIGTERM raise :class:`~control.apps.signals.Interrupted` before it
imports the command table (numpy, Pinocchio, ...), so a Ctrl-C while ``youbot``
is still importing ends it with one line and exit status 130 (143 for SIGTERM), never a
traceback.  ``control`` and ``control.apps``, imported before this module, are light (their
names are loaded on first use).  Once the command has returned, the signals are ignored: the
interpreter resets a handled signal to its default action while it shuts down, and a signal then
would kill the finished process (exit status -2 / -15, after its outputs were complete).
:func:`run_tool` is the same for the ``tools/<file>.py`` shims.
"""

from __future__ import annotations

import sys

from control.apps.signals import ignore_signals, install, interrupted_by, report_interrupt

__all__ = ["main", "run_tool"]


def _program(argv: list[str]) -> str:
    """``youbot NAME`` for the first word of ``argv`` that is not an option (the command table is
    not imported yet: this names the program of an interrupt during the imports)."""
    name = next((a for a in argv if not a.startswith("-")), "")
    return f"youbot {name}" if name.replace("-", "").isalnum() else "youbot"


def main(argv: list[str] | None = None) -> int:
    """``youbot ARGS`` (``argv``, default ``sys.argv[1:]``); returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    install()
    try:
        from control.apps import cli

        status = cli.main(argv)
    except BaseException as exc:  # during the imports (cli.main reports its own)
        if interrupted_by(exc) is None:
            raise
        return report_interrupt(_program(argv), exc)
    ignore_signals()  # the work is done: a signal now must not kill the exiting interpreter
    return status


def run_tool(path: str) -> None:
    """``tools/<file>.py`` entry: ``youbot <command> <argv>``, exiting with its status.

    Args:
        path: the shim's ``__file__``; its stem names the command
            (:data:`control.apps.cli.TOOL_FILES`; the table is read after the handlers are up).
    """
    from pathlib import Path

    stem = Path(path).stem
    install()
    try:
        from control.apps.cli import TOOL_FILES
    except BaseException as exc:
        if interrupted_by(exc) is None:
            raise
        sys.exit(report_interrupt(f"youbot {stem}", exc))
    sys.exit(main([TOOL_FILES.get(stem, stem), *sys.argv[1:]]))


if __name__ == "__main__":
    sys.exit(main())
