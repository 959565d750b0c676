"""``youbot docs``: regenerate the measured results under ``docs/results/`` (one command).

Each result is a recipe of ``youbot`` subcommands whose outputs become files of ``docs/results/``:

* ``validate``: ``youbot validate --json`` → ``validate.json`` and its tables ``validate.txt``;
* ``faults``: ``youbot faults`` (both matrices) → ``faults.json``, ``faults.md`` and the short
  ``faults_summary.md`` that the faults-and-safety page includes;
* ``bench``: ``youbot bench --json`` → ``bench.json`` and its report ``bench.txt``;
* ``sweep``: the 300-run gain map of ``frantic`` (inertia-shaped, diagonal and constant gains,
  T = 1 ms and 2.5 ms, p = 0 and 0.5) → ``sweep_summary.json`` and
  ``sweep_stable_fraction.png``.

Every recipe runs into a fresh temporary folder; its files replace the old ones only when it has
finished, each with ``os.replace`` (an interrupted run leaves the previous results).  Library code
never writes documentation: this command is the only writer of ``docs/results/``.  Exit status 0
when every recipe ran, 1 when one of the commands reported a failure (its files are kept beside
the others, and the line says which), 2 for a user error.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import NamedTuple

from control.apps import bench, faults, sweep, validate
from control.apps.parser import ToolParser
from youbot_model.exceptions import YoubotError

__all__ = ["HELP", "NAME", "RECIPES", "Recipe", "add_arguments", "regenerate", "run"]

NAME = "docs"
HELP = "regenerate the measured results under docs/results/ (validate, faults, bench, sweep)"


class Recipe(NamedTuple):
    """How one result is made: ``youbot`` argv lists (``{tmp}`` is the run's temporary folder),
    the file that receives the commands' stdout, and the files to keep (temporary name → name in
    ``docs/results/``)."""

    commands: tuple[tuple[str, ...], ...]
    stdout: str | None
    keep: dict[str, str]
    after: Callable[[Path], None] | None = None


def _faults_summary(tmp: Path) -> None:
    from control.experiments.faults import load_doc, render_summary

    doc = load_doc(tmp / "faults.json")
    (tmp / "faults_summary.md").write_text(render_summary(doc, link="results/faults.md"))


SWEEP = ("sweep", "--bandwidth", "5:2000:25", "--gains", "inertia,diagonal,constant",
         "--period", "0.001,0.0025", "--perturb", "0,0.5", "--duration", "2", "--no-progress",
         "--out", "{tmp}")  # fmt: skip

#: The results, in the order they are made.
RECIPES: dict[str, Recipe] = {
    "validate": Recipe((("validate", "--json", "{tmp}/validate.json"),), "validate.txt",
                       {"validate.json": "validate.json", "validate.txt": "validate.txt"}),
    "faults": Recipe((("faults", "--out", "{tmp}", "--no-events-log"),), None,
                     {"faults.json": "faults.json", "faults.md": "faults.md",
                      "faults_summary.md": "faults_summary.md"}, _faults_summary),
    "bench": Recipe((("bench", "--json", "{tmp}/bench.json"),), "bench.txt",
                    {"bench.json": "bench.json", "bench.txt": "bench.txt"}),
    "sweep": Recipe((SWEEP,), None, {"summary.json": "sweep_summary.json",
                                    "stable_fraction.png": "sweep_stable_fraction.png"}),
}  # fmt: skip


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot docs``."""
    p.add_argument("--only", action="append", choices=list(RECIPES), metavar="NAME",
                   help=f"only this result (repeatable): {', '.join(RECIPES)}; default all")  # fmt: skip
    p.add_argument("--out", default="docs/results", help="the results folder (default docs/results)")


#: The commands the recipes run.
_COMMANDS: dict[str, ModuleType] = {m.NAME: m for m in (validate, faults, bench, sweep)}


def _youbot(argv: list[str]) -> int:
    """``youbot ARGV`` for one of the recipes' commands: its exit status (user errors raise)."""
    command = _COMMANDS[argv[0]]
    p = ToolParser(prog=f"youbot {command.NAME}")
    command.add_arguments(p)
    return int(command.run(p.parse_args(argv[1:])))


def regenerate(name: str, out: Path, main: Callable[[list[str]], int] = _youbot) -> int:
    """Make result ``name`` into ``out``; the worst exit status of its commands (the files are
    replaced only when every command returned 0 or 1).

    Args:
        name: a key of :data:`RECIPES`.
        out: the results folder.
        main: runs one ``youbot`` argv list and returns its exit status.
    """
    recipe = RECIPES[name]
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out, prefix=f".{name}-") as tmp_name:
        tmp = Path(tmp_name)
        status = 0
        with contextlib.ExitStack() as stack:
            if recipe.stdout:
                stream = stack.enter_context(open(tmp / recipe.stdout, "w"))
                stack.enter_context(contextlib.redirect_stdout(stream))
            for argv in recipe.commands:
                status = max(status, int(main([a.replace("{tmp}", str(tmp)) for a in argv])))
                if status > 1:
                    return status
        if recipe.after is not None:
            recipe.after(tmp)
        missing = [src for src in recipe.keep if not (tmp / src).is_file()]
        if missing:
            raise YoubotError(f"docs: {name}: the commands wrote no {', '.join(missing)}; nothing replaced")
        for src, dst in recipe.keep.items():
            os.replace(tmp / src, out / dst)
        shutil.rmtree(tmp, ignore_errors=True)
    return status


def run(args: argparse.Namespace) -> int:
    """Regenerate the chosen results; the worst exit status."""
    out = Path(args.out)
    worst = 0
    for name in args.only or list(RECIPES):
        status = regenerate(name, out)
        print(f"docs: {name}: " + ("written" if status == 0 else f"written, the command exited {status}")
              + f" ({', '.join(str(out / f) for f in RECIPES[name].keep.values())})", flush=True)  # fmt: skip
        if status > 1:
            return status
        worst = max(worst, status)
    return worst
