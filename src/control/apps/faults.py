"""``youbot faults``: fault injection: every fault × plant under the SafeController, on the primary
task (with headroom) and the stress task (frantic), checked against its bound; writes
OUT/faults.json and OUT/faults.md.

The faults, matrices and bounds are :mod:`control.experiments.faults`.  Each matrix first prints its
a-priori criterion (:func:`~control.experiments.faults.a_priori`), then one line per run;
``OUT/events.log`` gets every safety event with its time (``--no-events-log``: not written).
``--from-json FILE`` renders a faults.json instead of running (the tables on stdout).

Exit status 0 when every run of the checked (primary) matrix passes and its a-priori criterion
holds, 1 when one fails — the stress matrix's failures are expected (it runs at the torque
limits) and reported, but do not decide it.  Exit status 1 also when nothing was checked: no
checked matrix, or one without runs (a run of ``--matrix stress`` only, or a ``--from-json`` file
whose ``matrices`` is empty) — one line on stderr says so; a pass needs at least one checked run.
Exit status 2 for a user error: a bad option, an unreadable file, or a ``--from-json`` file that
is not a faults.json (not JSON, not an object, a missing or ill-typed field:
:func:`~control.experiments.faults.load_doc`'s ``LogError``, naming the file and the field).

OUT is written as a whole (the tool owns the folder): faults.json, faults.md and events.log go into
a fresh temporary folder next to OUT, which replaces OUT once they are all written
(:func:`youbot_model.files.atomic_directory`; other files a user kept in OUT are carried over).
An interrupted run leaves the previous OUT as it was: never a new events.log beside an old
faults.json.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any

from control.apps.parser import non_negative_int, positive_float
from control.experiments.faults import (
    DURATION,
    FAULTS,
    MATRICES,
    PLANTS,
    Matrix,
    a_priori,
    faults_document,
    format_cell,
    load_doc,
    matrix_entry,
    render_markdown,
    run_matrix,
)
from control.sim.logs import jsonable
from youbot_model.exceptions import OptionError
from youbot_model.files import atomic_directory

__all__ = ["HELP", "NAME", "OWNED", "add_arguments", "run"]

NAME = "faults"
HELP = "fault injection under the SafeController: every fault × plant against its a-priori bound"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot faults``."""
    p.add_argument("--out", default="out/faults", help="output directory (default out/faults)")
    p.add_argument("--matrix", action="append", choices=list(MATRICES),
                   help="only this matrix (repeatable; default: primary and stress)")
    p.add_argument("--fault", action="append", choices=list(FAULTS), metavar="NAME",
                   help=f"only this fault (repeatable): {', '.join(FAULTS)}")  # fmt: skip
    p.add_argument("--plant", action="append", choices=PLANTS, help="only this plant (repeatable)")
    p.add_argument("--duration", type=positive_float, default=DURATION,
                   help=f"simulated time per run [s] (default {DURATION:g}; the faults start at 3-6 s)")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the perturbed model, noise and jitter, an integer >= 0 (default 0)")
    p.add_argument("--no-events-log", action="store_true",
                   help="do not write OUT/events.log (every safety event with its time)")
    p.add_argument("--from-json", metavar="FILE", help="render FILE (a faults.json) instead of running")


def _print_criterion(m: Matrix, c: dict[str, Any]) -> None:
    print(f"{m.name}: a priori ({'required' if m.checked else 'reported'}): ω = {c['bandwidth']:g} rad/s, "
          f"delayed-loop gain margin {c['delay_margin']:.2f} (s in [{c['mode_gain_design_range'][0]:.2f}, "
          f"{c['mode_gain_design_range'][1]:.2f}]; {c['delay_margin_nominal']:.2f} at s = 1), peak |q̇_d| "
          f"{c['velocity_ratio']:.2f} of the limit ({c['velocity_joint']}); "
          + ("criterion met" if c["passed"] else "criterion NOT met"), flush=True)  # fmt: skip
    for name, f in c["faults"].items():
        print(f"    {name:<10} predicted peak demand {f['demand_ratio']:.2f} × the limit of {f['joint']}",
              flush=True)


def _show(r: dict[str, Any]) -> None:
    verdict = "pass" if r["passed"] else "FAIL " + "; ".join(r["failures"])
    print(f"  {r['fault']:<10} {r['plant']:<9} {r['outcome']:<9} measured "
          f"{format_cell(r.get('measured')):>8}  bound {format_cell(r.get('bound')):>8}  {verdict}  "
          f"({r['wall_time_s']:.1f} s)", flush=True)  # fmt: skip


#: The entries of OUT that ``youbot faults`` writes (its stale ones are not kept).
OWNED = ("faults.json", "faults.md", "events.log")


def _run_matrices(args: argparse.Namespace, out: Path, shown: Path) -> dict[str, Any]:
    """Run the chosen matrices, write ``out``/faults.json (and events.log); the document
    (``shown``: the folder the printed paths name)."""
    out.mkdir(parents=True, exist_ok=True)
    handler: logging.Handler = logging.NullHandler()
    if not args.no_events_log:
        handler = logging.FileHandler(out / "events.log", mode="w")
        handler.setFormatter(logging.Formatter("%(message)s"))
    log = logging.getLogger("youbot.safety")
    log.addHandler(handler)
    level, propagate = log.level, log.propagate
    log.setLevel(logging.INFO)
    log.propagate = False
    t0 = time.perf_counter()
    mats = []
    try:
        for name in args.matrix or list(MATRICES):
            m = MATRICES[name]
            t1 = time.perf_counter()
            c = a_priori(m, args.seed, args.fault)
            _print_criterion(m, c)
            if not args.no_events_log:
                handler.handle(logging.makeLogRecord({"msg": f"--- matrix {name}"}))
            rows = run_matrix(args.fault, args.plant, args.duration, args.seed, progress=_show,
                              matrix=m, criterion=c)  # fmt: skip
            mats.append(matrix_entry(m, c, rows, args.duration, time.perf_counter() - t1))
    finally:
        log.removeHandler(handler)
        log.setLevel(level)
        log.propagate = propagate
        handler.close()
    wall = time.perf_counter() - t0
    doc = faults_document(mats, args.seed, wall)
    (out / "faults.json").write_text(json.dumps(jsonable(doc), indent=1, allow_nan=False) + "\n")
    n_runs = sum(len(m["runs"]) for m in mats)
    summary = ", ".join(f"{m['name']} {sum(not r['passed'] for r in m['runs'])}/{len(m['runs'])} "
                        "failed" for m in mats)  # fmt: skip
    print(f"faults: {n_runs} runs in {wall:.1f} s ({summary}); {shown / 'faults.json'}, "
          f"{shown / 'faults.md'}"
          + ("" if args.no_events_log else f", {shown / 'events.log'}"))  # fmt: skip
    return doc


def run(args: argparse.Namespace) -> int:
    """Run (or, with ``--from-json``, read) the matrices, write or print the tables; the verdict."""
    out = Path(args.out)
    if args.from_json:
        doc = load_doc(args.from_json)
        print(render_markdown(doc), end="")
    else:
        if args.duration < 7.0:
            raise OptionError(f"--duration: the faults happen up to t = 6.3 s; expected >= 7 s, got "
                              f"{args.duration:g}")  # fmt: skip
        with atomic_directory(out, owned=OWNED) as tmp:
            doc = _run_matrices(args, tmp, out)
            md = render_markdown(doc)
            (tmp / "faults.md").write_text(md)
    checked = [m for m in doc["matrices"] if m["checked"]]
    if not checked or not all(m["runs"] for m in checked):
        src = args.from_json or "this run"
        names = ", ".join(m["name"] for m in doc["matrices"]) or "none"
        print(f"youbot {NAME}: nothing checked: {src} has no checked (primary) matrix with runs (matrices: "
              f"{names}); exit status 1", file=sys.stderr)  # fmt: skip
        return 1
    ok = (all(r["passed"] for m in checked for r in m["runs"])
          and all(m["criterion"]["passed"] for m in checked))
    return 0 if ok else 1
