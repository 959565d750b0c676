"""``youbot bench``: time the control loop; is the controller ready for a hard real-time 1 ms loop?

Times the adaptive control step, its parts and one plant step against the numpy implementation
of the thesis' formulas, on the 5-joint arm and the 8-joint mobile model, then the closed loop of
``frantic`` on both plants (:mod:`control.experiments.bench`), and prints the table; ``--json
FILE`` writes every number.  ``--quick`` proves that it runs (a few calls; not a measurement).
``--against DIR`` compares with another checkout side by side: both benchmarks, interleaved
``--rounds`` times in one run (:mod:`control.experiments.bench.compare`), and the ratio of every
median.  ``--robot NAME|URDF`` (and ``--tool FRAME``) times another arm instead: its control-step
table and its ``frantic``.  ``--scaling`` times the control step across arms of 5, 6, 7, 8 and
10 joints against its floor, the bare Pinocchio calls (:mod:`control.experiments.bench.scaling`),
and prints joints → medians, the ratio and the fitted growth.  Exit status 0, 2 for a user error.
Before any work the options are checked: ``--json FILE`` must be writable, and the run that
``--repeat`` and ``--sim-duration`` ask for must fit :data:`TIME_BUDGET_S` (:func:`check_budget`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from control.apps.parser import arg_type, non_negative_int, positive_int
from control.sim.logs import jsonable
from youbot_model.exceptions import OptionError

__all__ = ["HELP", "MAX_SIM_DURATION_S", "NAME", "REPEAT_COST_S", "SIM_COST", "TIME_BUDGET_S",
           "add_arguments", "check_budget", "check_writable", "estimated_seconds", "run"]

NAME = "bench"
HELP = "time the control step, the thesis formulas and the closed loop"

#: The wall time one run of the benchmark may take [s]: the options are checked against it before
#: any work (a typo such as ``--repeat 1000000000`` is refused, not started).
TIME_BUDGET_S = 3600.0
#: Estimated cost of one ``--repeat`` unit on one model [s]: every quantity once, the fast ones
#: (~0.3 ms together) and the thesis formulas (~1.5 ms) on the reference machine, with margin.
REPEAT_COST_S = 2.5e-3
#: Wall seconds per simulated second of the three ``frantic`` closed loops together (real-time
#: factors of about 80, 35 and 80 on the reference machine: 0.05 s/s), with margin.
SIM_COST = 0.1
#: The largest ``--sim-duration`` [s]: every period is logged (~1 kB per sample), so 600 s
#: (ten times the scenario's 60 s) is about 0.6 GB of log per closed loop.
MAX_SIM_DURATION_S = 600.0
#: ``--repeat``: a timing needs at least 5 calls (a median and a p99 of fewer mean nothing).
_REPEAT = arg_type(int, lambda v: v >= 5, "at least 5 calls")
#: ``--sim-duration``: simulated seconds in (0, MAX_SIM_DURATION_S].
_SIM_DURATION = arg_type(float, lambda v: 0 < v <= MAX_SIM_DURATION_S,
                         f"a number of simulated seconds in (0, {MAX_SIM_DURATION_S:g}]")  # fmt: skip


def estimated_seconds(repeat: int, sim_duration: float, models: int, rounds: int = 1) -> float:
    """The estimated wall time [s] of a benchmark run: ``repeat`` calls per quantity on ``models``
    models and ``sim_duration`` simulated seconds of the closed loops, ``rounds`` times (see
    :data:`REPEAT_COST_S`, :data:`SIM_COST`)."""
    return rounds * (repeat * models * REPEAT_COST_S + sim_duration * SIM_COST)


def check_budget(args: argparse.Namespace) -> None:
    """Refuse options whose estimated run exceeds :data:`TIME_BUDGET_S`, before any work.

    Raises:
        OptionError: naming the options and the estimate.
    """
    repeat = args.repeat if args.repeat is not None else (30 if args.quick else 5000)
    dur = args.sim_duration if args.sim_duration is not None else (0.1 if args.quick else 5.0)
    models = 5 if args.scaling else 1 if args.robot and args.robot != "youbot" else len(args.base or "ab")
    sides = 2 * args.rounds if args.against else 1
    est = estimated_seconds(repeat, 0.0 if args.scaling else dur, models, sides)
    if est > TIME_BUDGET_S:
        raise OptionError(f"--repeat {repeat}, --sim-duration {dur:g}: an estimated {est:.3g} s of wall "
                          f"time, more than the {TIME_BUDGET_S:g} s one run may take (about "
                          f"{REPEAT_COST_S * 1e3:g} ms per repeat and model, {SIM_COST:g} s per simulated "
                          "second)")  # fmt: skip


def check_writable(path: str, option: str = "--json") -> None:
    """Refuse an output file that cannot be written, before any work: its folder must exist and
    take a new file (one is created and removed), and it must not be a folder.

    Raises:
        OptionError: naming ``option``, the path and why.
    """
    import tempfile

    target = Path(path)
    if target.is_dir():
        raise OptionError(f"{option} {path}: is a folder; give a file name")
    try:
        with tempfile.NamedTemporaryFile(dir=target.parent if str(target.parent) else ".", prefix=".bench-"):
            pass
    except OSError as exc:
        raise OptionError(f"{option} {path}: cannot write there ({exc.strerror or exc})") from None


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot bench``."""
    p.add_argument("--quick", action="store_true",
                   help="a few iterations (proves it runs; not a measurement)")  # fmt: skip
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.add_argument("--repeat", type=_REPEAT, default=None,
                   help="calls per quantity, >= 5 (default 5000, reference 1000; quick 30)")  # fmt: skip
    p.add_argument("--sim-duration", type=_SIM_DURATION, default=None,
                   help=f"simulated seconds of frantic, at most {MAX_SIM_DURATION_S:g} (default 5; quick "
                        f"0.1); --repeat and --sim-duration must fit {TIME_BUDGET_S:g} s")  # fmt: skip
    p.add_argument("--base", action="append", choices=("fixed", "yaw", "planar"),
                   help="model variant(s) (default fixed and planar)")  # fmt: skip
    p.add_argument("--robot", metavar="NAME|URDF",
                   help="time another arm instead of the youBot: an example-robot-data name (ur5, panda, "
                        "xarm7, ...) or a URDF path; its control-step table and its frantic")
    p.add_argument("--tool", metavar="FRAME", help="the tool frame of --robot (default its last frame)")
    p.add_argument("--profile", type=non_negative_int, default=0, metavar="N",
                   help="also print the top N cProfile entries (control step, frantic loop)")  # fmt: skip
    p.add_argument("--against", metavar="DIR",
                   help="compare with the checkout at DIR (its tools/bench.py, its src/), interleaved")
    p.add_argument("--rounds", type=positive_int, default=3,
                   help="with --against: benchmarks of each side (default 3)")
    p.add_argument("--scaling", action="store_true",
                   help="the control step across arms (5, 6, 7, 8, 10 joints) against the bare Pinocchio "
                        "calls it cannot avoid (FK, frame Jacobian, joint torque regressor), with a fitted "
                        "growth; --quick, --repeat and --json apply")


def _forwarded(args: argparse.Namespace) -> list[str]:
    """The timing options, for both sides of ``--against``."""
    out = ["--quick"] if args.quick else []
    if args.repeat is not None:
        out += ["--repeat", str(args.repeat)]
    if args.sim_duration is not None:
        out += ["--sim-duration", repr(args.sim_duration)]
    for b in args.base or ():
        out += ["--base", b]
    return out


def _side_by_side(args: argparse.Namespace) -> int:
    from control.experiments.bench.compare import compare, render_comparison, side_by_side

    if args.json:
        Path(args.json).parent.resolve(strict=True)  # a bad folder fails now, not after the run
    old, new = side_by_side(args.against, args.rounds, _forwarded(args),
                            log=lambda s: print(s, file=sys.stderr, flush=True))  # fmt: skip
    rows = compare(old, new)
    print(render_comparison(rows, args.rounds))
    if args.json:
        doc = {"baseline": str(args.against), "rounds": args.rounds, "baseline_runs": old,
               "current_runs": new, "comparison": [{**r._asdict(), "ratio": r.ratio} for r in rows]}
        Path(args.json).write_text(json.dumps(jsonable(doc), indent=1) + "\n")
    return 0


def _scaling(args: argparse.Namespace) -> int:
    from control.experiments.bench.scaling import run_scaling, scaling_report

    given = [opt for opt, on in (("--robot", args.robot), ("--tool", args.tool), ("--base", args.base),
                                 ("--against", args.against), ("--profile", args.profile),
                                 ("--sim-duration", args.sim_duration is not None)) if on]  # fmt: skip
    if given:
        raise OptionError(f"{', '.join(given)}: not with --scaling (its models are fixed: 5, 6, 7, 8 and 10 "
                          "joints)")  # fmt: skip
    if args.json:
        Path(args.json).parent.resolve(strict=True)  # a bad folder fails now, not after the run
    res = run_scaling(quick=args.quick, repeat=args.repeat,
                      log=lambda s: print(s, file=sys.stderr, flush=True))  # fmt: skip
    print(scaling_report(res))
    if args.json:
        Path(args.json).write_text(json.dumps(jsonable(res), indent=1) + "\n")
    return 0


def run(args: argparse.Namespace) -> int:
    """Run the benchmark (or the side-by-side comparison), print the report, write ``--json``; 0."""
    from control.experiments import bench

    if args.json:
        check_writable(args.json)
    check_budget(args)
    if args.scaling:
        return _scaling(args)
    arm = args.robot if args.robot and args.robot != "youbot" else None
    if arm is not None and (args.base or args.against):
        raise OptionError("--base and --against time the youBot; they do not apply with --robot")
    if arm is None and args.tool is not None:
        raise OptionError("--tool names the tool frame of --robot")
    if args.against:
        return _side_by_side(args)
    robot = {} if arm is None else {"robot": arm, "tool": args.tool}
    res = bench.run(quick=args.quick, repeat=args.repeat, sim_duration=args.sim_duration,
                    bases=tuple(args.base or ("fixed", "planar")), profile=args.profile,
                    log=lambda s: print(s, file=sys.stderr, flush=True), **robot)  # fmt: skip
    print(bench.report(res))
    if args.json:
        Path(args.json).write_text(json.dumps(jsonable(res), indent=1) + "\n")
    return 0
