"""The ``youbot`` command: one console script, one subcommand per tool.

``youbot validate`` (= ``tools/validate_model.py``), ``youbot info`` (= ``tools/model_info.py``),
``youbot simulate`` (= ``tools/simulate.py``), ``youbot play`` (= ``tools/playback.py``),
``youbot plot`` (= ``tools/plots.py``), ``youbot demo`` (= ``tools/demo.py``, ``make demo``).
User errors end with exit status 2 and one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import youbot_model as ym
from youbot_model import validate as val
from control.apps.parser import USER_ERRORS, ToolParser, non_negative_int, report_user_error

# ------------------------------------------------------------------------------- validate


def _validate_targets(args: argparse.Namespace) -> list[tuple[str, object, str, bool]]:
    """(label, robot, tool frame, is_youbot) for each model to validate."""
    if args.urdf:
        robot = ym.load_urdf(args.urdf, fixed_joints=tuple(args.lock), geometry=False,
                             check_physical=False)  # fmt: skip
        tool = args.tool or robot.model.frames[len(robot.model.frames) - 1].name
        return [(str(args.urdf), robot, tool, False)]
    out = []
    for base in args.base or list(ym.BASES):
        for params in args.params or list(ym.PARAM_SETS):
            out.append((f"base={base} params={params}", ym.load(base, params), args.tool or
                        ym.TOOL_FRAME, True))  # fmt: skip
    return out


def _check_table(checks: list[val.Check]) -> str:
    rows = [f"  {'quantity':<56} {'max error':>10} {'tolerance':>9}  result"]
    for c in checks:
        rows.append(f"  {c.quantity:<56} {c.max_error:>10.2e} {c.tolerance:>9.1e}  "
                    f"{'pass' if c.passed else 'FAIL'}")  # fmt: skip
    return "\n".join(rows)


def _gravity_table(fit: val.GravityFit) -> str:
    basis = ["sin(θ2+θ3+θ4)", "sin(θ2+θ3)", "sin(θ2)"]
    rows = [
        "  gravity on the basis of thesis eq. 65, coefficients [N*m] "
        f"(fit residual {fit.residual:.1e} N*m; |g| on the vertical axes {fit.other_joints:.1e} N*m)",
        f"  {'joint':<12} {'term':<15} {'model':>9} {'eq. 66':>9} {'diff':>9} {'hardware':>9} {'diff':>9}",
    ]
    for k in range(3):
        for j in range(3 - k):
            m, e, h = fit.W[k, j], val.THESIS_EQ66_NM[k, j], val.THESIS_HARDWARE_NM[k, j]
            rows.append(f"  arm_joint_{k + 2:<2} {basis[j]:<15} {m:>9.4f} {e:>9.4f} {m - e:>9.4f} "
                        f"{h:>9.4f} {m - h:>9.4f}")  # fmt: skip
    return "\n".join(rows)


def cmd_validate(args: argparse.Namespace) -> int:
    report, ok = [], True
    for label, robot, tool, is_youbot in _validate_targets(args):
        checks = val.validate_model(robot.model, tool, n_states=args.states, seed=args.seed)
        ok &= all(c.passed for c in checks)
        print(f"{label}: nq={robot.model.nq}, tool frame {tool}, {args.states} random states")
        print(_check_table(checks))
        entry = {"model": label, "tool_frame": tool, "n_states": args.states,
                 "checks": [{**c._asdict(), "passed": c.passed} for c in checks]}  # fmt: skip
        if is_youbot and robot.model.existJointName("arm_joint_2"):
            fit = val.gravity_coefficients(robot.model, seed=args.seed)
            print(_gravity_table(fit))
            entry["gravity"] = {
                "W_model_Nm": fit.W.tolist(), "W_eq66_Nm": val.THESIS_EQ66_NM.tolist(),
                "W_hardware_Nm": val.THESIS_HARDWARE_NM.tolist(),
                "fit_residual_Nm": fit.residual, "vertical_axes_max_Nm": fit.other_joints,
            }
        print()
        report.append(entry)
    print("all checks passed" if ok else "SOME CHECKS FAILED")
    if args.json:
        Path(args.json).write_text(json.dumps({"passed": ok, "models": report}, indent=1,
                                              default=_json_default))  # fmt: skip
    return 0 if ok else 1


def _json_default(x: object) -> object:
    """``json.dumps(default=...)`` of the tools: non-finite floats as strings, numpy values."""
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(type(x))


def add_validate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("validate", help="thesis formulas (PoE, Lagrange) vs Pinocchio, per quantity")
    p.add_argument("--base", action="append", choices=ym.BASES, help="variant(s); default all")
    p.add_argument("--params", action="append", help="kuka, thesis or a parameter file; default both")
    p.add_argument("--urdf", help="validate any serial arm given as a URDF instead")
    p.add_argument("--tool", help="tool frame (default gripper_tip; last frame for --urdf)")
    p.add_argument("--lock", action="append", default=[], help="joint of --urdf to lock at zero")
    p.add_argument("--states", type=_positive_int, default=50, help="random states (default 50)")
    p.add_argument("--seed", type=non_negative_int, default=0)
    p.add_argument("--json", help="also write the results to this JSON file")
    p.set_defaults(func=cmd_validate)


# ----------------------------------------------------------------------------------- info


def cmd_info(args: argparse.Namespace) -> int:
    from youbot_model.info import describe

    for base in args.base or list(ym.BASES):
        for params in args.params or list(ym.PARAM_SETS):
            print(describe(base, params), end="\n\n")
    return 0


def add_info(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("info", help="joints, limits, masses and named poses of the model variants")
    p.add_argument("--base", action="append", choices=ym.BASES)
    p.add_argument("--params", action="append", help="kuka, thesis or a parameter file")
    p.set_defaults(func=cmd_info)


# ------------------------------------------------------------------------------- simulate

#: Purely kinematic scenarios (joints as double integrators, thesis eq. 23).
KINEMATIC = ("kinematic-circle", "capture-line", "freedoms-pose")


def _run_kinematic(args: argparse.Namespace):
    from control.experiments import kinematic

    if args.scenario == "kinematic-circle":
        return kinematic.kinematic_circle(revolutions=args.revolutions, dt=args.period)
    if args.scenario == "capture-line":
        return kinematic.object_capture_line(dt=args.period)
    return kinematic.freedoms_pose_tracking(dt=args.period)


def cmd_simulate(args: argparse.Namespace) -> int:
    from control.experiments import scenarios

    out = Path(args.out) if args.out else None
    if args.scenario in KINEMATIC:
        res = _run_kinematic(args)
        metrics = {**res.metrics, "scenario": args.scenario}
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(out / "log.npz", **res.log)
            (out / "result.json").write_text(json.dumps(metrics, indent=1, default=_json_default) + "\n")
        log = None
    else:
        res = scenarios.run_scenario(
            args.scenario, plant=args.plant, controller=args.controller, period=args.period,
            jitter=args.jitter, duration=args.duration, perturb=args.perturb, seed=args.seed,
            out=out, params=args.params, observer=True if args.observer else None,
            rich_friction=args.rich_friction,
        )  # fmt: skip
        metrics, log = res.metrics, res.log
    _print_metrics(metrics)
    del log
    if args.html or args.plots:
        _artefacts(type(res)(res.log, metrics), args)
    return 0 if metrics.get("stable", True) else 1


def _artefacts(result: object, args: argparse.Namespace) -> None:
    """--plots DIR and --html FILE of ``simulate``, from the run's log and metrics."""
    from control.sim.logs import load_log

    log = load_log(result)
    if args.plots:
        from control.viz.plots import plot_log

        files = plot_log(log, args.plots)
        print(f"  plots: {len(files)} files in {args.plots}")
    if args.html:
        from control.viz.playback import write_html

        info = write_html(log, args.html)
        print(f"  playback: {args.html} ({info.describe()})")


def _print_metrics(metrics: dict) -> None:
    keys = [k for k, v in metrics.items() if isinstance(v, (int, float, str, bool))]
    width = max(len(k) for k in keys)
    for k in keys:
        v = metrics[k]
        text = f"{v:.4g}" if isinstance(v, float) else str(v)
        print(f"  {k:<{width}}  {text}")


def add_simulate(sub: argparse._SubParsersAction) -> None:
    from control.experiments.scenarios import CONTROLLERS, PLANTS, SCENARIOS

    names = [*SCENARIOS, *KINEMATIC]
    p = sub.add_parser("simulate", help="run a named scenario of the thesis (closed loop or kinematic)")
    p.add_argument("scenario", choices=names, metavar="SCENARIO", help=", ".join(names))
    p.add_argument("--plant", choices=PLANTS, default="pinocchio")
    p.add_argument("--controller", choices=CONTROLLERS, help="default: the scenario's")
    p.add_argument("--period", type=_positive_float, default=1e-3, help="control period [s]")
    p.add_argument("--jitter", type=_nonneg_float, default=0.0, help="period jitter half-width [s]")
    p.add_argument("--duration", type=_positive_float, help="simulated time [s]")
    p.add_argument("--perturb", type=_nonneg_float, help="controller parameter error fraction")
    p.add_argument("--seed", type=non_negative_int, default=0)
    p.add_argument("--params", default="kuka", help="the plant's parameter set (the truth)")
    p.add_argument("--revolutions", type=_positive_int, default=25, help="kinematic-circle only")
    p.add_argument("--out", help="directory for log.npz and result.json")
    p.add_argument("--html", help="also write the meshcat playback as this self-contained HTML file")
    p.add_argument("--plots", metavar="DIR", help="also write the plots (PNG) into this directory")
    p.add_argument("--observer", action="store_true",
                   help="run the momentum observer and contact detector (always on for push); adds "
                        "detected, detection_latency_s, direction_error_deg, false_alarms to result.json")
    p.add_argument("--rich-friction", action="store_true",
                   help="plant friction richer than the controller's model: Stribeck on the Pinocchio "
                        "plant (F_s = 1.5 F_c, v_s = 0.05 rad/s); MuJoCo's friction loss is true stiction")
    p.set_defaults(func=cmd_simulate)


# ------------------------------------------------------------------------------ play, plot


def cmd_play(args: argparse.Namespace) -> int:
    from control.viz import playback as viz
    from control.sim.logs import load_log

    log = load_log(args.log)
    opts = {"speed": args.speed, "start": args.start, "stop": args.stop, "fps": args.fps,
            "repetitions": args.repeat}  # fmt: skip
    if args.html:
        info = viz.write_html(log, args.html, **opts)
        print(f"wrote {args.html}: {info.describe()}; open it in a browser (no server, no network needed)")
        return 0
    return viz.serve(log, port=args.port, zmq_url=args.zmq_url, **opts)


def add_play(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("play", help="replay a simulation log in meshcat (live server or --html file)")
    p.add_argument("log", metavar="LOG", help="log.npz, or the folder holding it")
    p.add_argument("--html", metavar="FILE", help="write one self-contained HTML file instead of serving")
    p.add_argument("--speed", type=_positive_float, default=1.0, help="playback speed (1 = real time)")
    p.add_argument("--start", type=float, help="start of the time window [s] (default: the log's start)")
    p.add_argument("--stop", type=float, help="end of the time window [s] (default: the log's end)")
    p.add_argument("--fps", type=_positive_float, default=30.0, help="animation frame rate (default 30)")
    p.add_argument("--repeat", type=_positive_int, default=1, help="play the animation N times (default 1)")
    p.add_argument("--port", type=_port, help="web port of the new server (default: first free from 7000)")
    p.add_argument("--zmq-url", help="draw into a running meshcat server instead, e.g. tcp://127.0.0.1:6000")
    p.set_defaults(func=cmd_play)


def cmd_plot(args: argparse.Namespace) -> int:
    from control.viz.plots import FIGURES, plot_log

    files = plot_log(args.log, args.out, formats=args.format or ["png"], figures=args.figure or FIGURES)
    for f in files:
        print(f)
    return 0


def add_plot(sub: argparse._SubParsersAction) -> None:
    from control.viz.plots import FIGURES, FORMATS

    p = sub.add_parser("plot", help="thesis-style figures of a simulation log (PNG, SVG)")
    p.add_argument("log", metavar="LOG", help="log.npz, or the folder holding it")
    p.add_argument("--out", required=True, metavar="DIR", help="directory for the figures")
    p.add_argument("--format", action="append", choices=FORMATS, help="png (default), svg or pdf; repeatable")
    p.add_argument("--figure", action="append", choices=FIGURES, metavar="NAME",
                   help=f"only this figure (repeatable): {', '.join(FIGURES)}")  # fmt: skip
    p.set_defaults(func=cmd_plot)


# ----------------------------------------------------------------------------------- demo


def cmd_demo(args: argparse.Namespace) -> int:
    from control.apps.demo import run_demo

    return run_demo(args.out, plant=args.plant, duration=args.duration)


def add_bench(sub: argparse._SubParsersAction) -> None:
    """``youbot bench ...`` is handed whole to :func:`control.experiments.bench.main` (see :func:`main`)."""
    sub.add_parser("bench", help="timing benchmark (= tools/bench.py; `youbot bench --help`)",
                   add_help=False)  # fmt: skip


def add_sweep(sub: argparse._SubParsersAction) -> None:
    """``youbot sweep ...`` is handed whole to :func:`control.experiments.sweep.main` (see :func:`main`)."""
    sub.add_parser("sweep", help="gain maps (= tools/sweep.py; `youbot sweep --help`)", add_help=False)


def add_faults(sub: argparse._SubParsersAction) -> None:
    """``youbot faults ...`` is handed whole to :func:`control.experiments.faults.main` (see :func:`main`)."""
    sub.add_parser("faults", help="fault-injection matrix (= tools/faults.py; `youbot faults --help`)",
                   add_help=False)  # fmt: skip


def add_teach(sub: argparse._SubParsersAction) -> None:
    """``youbot teach ...`` is handed whole to :func:`control.experiments.teach.main` (see :func:`main`)."""
    sub.add_parser("teach", help="teach and repeat: record hand guiding, smooth, replay (= tools/teach.py)",
                   add_help=False)  # fmt: skip


def add_demo(sub: argparse._SubParsersAction) -> None:
    from control.experiments.scenarios import PLANTS

    p = sub.add_parser("demo", help="the main demo: circle90 under adaptive control, plots and playback")
    p.add_argument("--out", default="out/demo", help="output directory (default out/demo)")
    p.add_argument("--plant", choices=PLANTS, default="pinocchio")
    p.add_argument("--duration", type=_positive_float, help="simulated time [s] (default 15)")
    p.set_defaults(func=cmd_demo)


# ----------------------------------------------------------------------------------- main


def _arg_type(convert, ok, expected: str):
    """An argparse ``type=``: ``convert(text)`` that must satisfy ``ok``, else one clear error."""

    def parse(text: str):
        try:
            v = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not ok(v):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return v

    return parse


_positive_int = _arg_type(int, lambda v: v > 0, "a positive integer")
_port = _arg_type(int, lambda v: 0 < v < 65536, "a port number 1..65535")
_positive_float = _arg_type(float, lambda v: math.isfinite(v) and v > 0, "a positive number")
_nonneg_float = _arg_type(float, lambda v: math.isfinite(v) and v >= 0, "a number >= 0")










def build_parser() -> argparse.ArgumentParser:
    ap = ToolParser(prog="youbot", description="KUKA youBot model, guidance and adaptive control tools")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=ToolParser)
    add_validate(sub)
    add_info(sub)
    add_simulate(sub)
    add_play(sub)
    add_plot(sub)
    add_demo(sub)
    add_bench(sub)
    add_sweep(sub)
    add_faults(sub)
    add_teach(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``youbot`` console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bench"]:  # the benchmark has its own options
        from control.experiments.bench import main as bench_main

        return bench_main(argv[1:])
    if argv[:1] == ["sweep"]:  # so has the sweep
        from control.experiments.sweep import main as sweep_main

        return sweep_main(argv[1:])
    if argv[:1] == ["teach"]:  # and teach and repeat
        from control.experiments.teach import main as teach_main

        return teach_main(argv[1:])
    if argv[:1] == ["faults"]:  # and the fault matrix
        from control.experiments.faults import main as faults_main

        return faults_main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except USER_ERRORS as exc:  # e.g. a bad parameter file, --json into a missing directory
        return report_user_error(f"youbot {args.command}", exc)


def run_tool(command: str) -> None:
    """``tools/<name>.py`` entry: ``youbot <command> <argv>``, exiting with its status."""
    sys.exit(main([command, *sys.argv[1:]]))
