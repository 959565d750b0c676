#!/usr/bin/env python3
"""Acceptance runs of the learned residual subnet (issue 10, README "Learned residual subnet").

``frantic`` with ±50 % parameter error and the rich friction (Stribeck on the Pinocchio plant,
MuJoCo's friction loss = true stiction), 60 s at 1 ms: the regressor-only controller
(``adaptive``) vs the one with the learned subnet (``adaptive-nn``) on both plants.  "Final" error:
max |q_d − q| over all joints in the last 10 s (one period of the excitation) [rad].  With
``--long SECONDS`` also a long ``adaptive-nn`` run on the Pinocchio plant with the NN weight norms
(max ‖Ŵ‖_F, ‖V̂‖_F and their drift over the last minutes).

    python tools/nn_acceptance.py [--plants pinocchio mujoco] [--duration 60] [--long 600]
        [--seed 0] [--options '{"nn_hidden": 20}'] [--json out.json]

Exit status: 0 when every run is stable and, on every plant, the ratio regressor-only / with NN
of the final errors is >= 2 (REQUIRED_RATIO); 1 when a run is unstable or a ratio is below 2
(also when it is undefined: both final errors exactly 0); 2 for a user error (one line on
stderr; the ``--options`` are checked by building one controller with them before any run).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from control.apps.parser import USER_ERRORS, ToolParser, non_negative_int, report_user_error
from control.experiments.scenarios import NN_OPTIONS, PLANTS, run_scenario
from youbot_model.exceptions import YoubotError

FINAL_WINDOW = 10.0  # [s]: one period of the frantic excitation
REQUIRED_RATIO = 2.0  # the learned subnet must at least halve the final error


def final_error(result, window: float = FINAL_WINDOW) -> tuple[float, list[float]]:
    """(max |e| over the last ``window`` s and all joints [rad], the same per joint)."""
    t, e = result.log["t"], np.abs(result.log["e"])
    last = t >= t[-1] - window
    per = e[last].max(axis=0)
    return float(per.max()), per.tolist()


def acceptance(plants, duration, options, seed=0):
    rows = []
    for plant in plants:
        for kind in ("adaptive", "adaptive-nn"):
            t0 = time.perf_counter()
            res = run_scenario("frantic", plant=plant, controller=kind, perturb=0.5, duration=duration,
                               rich_friction=True, seed=seed,
                               controller_options=options if kind == "adaptive-nn" else None)  # fmt: skip
            fe, per = final_error(res)
            rows.append({"plant": plant, "controller": kind, "final_error_rad": fe, "per_joint_rad": per,
                         "stable": res.metrics["stable"], "max_torque_ratio": res.metrics["max_torque_ratio"],
                         "wall_s": time.perf_counter() - t0})  # fmt: skip
            print(f"{plant:<10} {kind:<12} final max|e| (last {FINAL_WINDOW:g} s) {fe:.3e} rad  per joint "
                  f"{np.array2string(np.array(per), precision=2)}  stable {res.metrics['stable']}  "
                  f"wall {rows[-1]['wall_s']:.1f} s", flush=True)  # fmt: skip
        ratio, passed, text = _ratio(rows[-2]["final_error_rad"], rows[-1]["final_error_rad"])
        rows.append({"plant": plant, "ratio": ratio if ratio is not None and math.isfinite(ratio) else None,
                     "ratio_text": text, "passed": passed})  # JSON: inf and undefined are null
        print(f"{plant:<10} ratio regressor-only / with NN: {text} (required >= {REQUIRED_RATIO:g}): "
              f"{'pass' if passed else 'FAIL'}", flush=True)  # fmt: skip
    return rows


def _ratio(without: float, with_nn: float) -> tuple[float | None, bool, str]:
    """(ratio of the final errors regressor-only / with NN, whether it passes, its text).

    A zero error with the NN makes the ratio infinite (a pass when the regressor-only error is
    not zero too); both zero (e.g. a run shorter than one control period) leave it undefined:
    ``None`` (JSON null), a failure, since nothing was shown."""
    if with_nn > 0:
        ratio = without / with_nn
        return ratio, ratio >= REQUIRED_RATIO, f"{ratio:.2f}"
    if without > 0:
        return math.inf, True, "inf (zero final error with the NN)"
    return None, False, "undefined (both final errors are exactly 0: run longer)"


def long_run(duration, options, plant="pinocchio"):
    """A long ``adaptive-nn`` run (rich friction): the NN weight norms every 0.1 s and the max |e|
    per 10 s window."""
    import youbot_model as ym
    from control.experiments.scenarios import get, make_controller
    from control.sim.plants import make_plant
    from control.sim.simulation import SimConfig, simulate
    from youbot_model.perturb import perturbed_model

    sc = get("frantic")
    robot = ym.load(sc.base, "kuka")
    setup = sc.build(robot)
    ctrl = make_controller("adaptive-nn", robot.model, perturbed_model(robot.model, 0.5, 0), 1e-3, False,
                           sc.bandwidth, plant, **(options or {}))  # fmt: skip
    plant_obj = make_plant(plant, robot, **({"friction": "stribeck"} if plant == "pinocchio" else {}))
    norms: list[tuple[float, float, float, float]] = []
    count = [0]

    def watch(t, q, dq, tau):
        count[0] += 1
        if count[0] % 100 == 0 and ctrl.nn_W is not None:  # (nn_hidden=0: the regressor-only law)
            norms.append((t, float(np.linalg.norm(ctrl.nn_W)), float(np.linalg.norm(ctrl.nn_V)),
                          float(np.linalg.norm(ctrl.weights_vector))))  # fmt: skip

    t0 = time.perf_counter()
    cfg = SimConfig(duration=duration, period=1e-3, log_every=10, weight_log_every=10**9, progress=False)
    res = simulate(plant_obj, ctrl, setup.reference, cfg, q0=setup.q0, dq0=setup.dq0, on_step=watch)
    wall = time.perf_counter() - t0
    t, e = res.log["t"], np.abs(res.log["e"]).max(axis=1)
    starts = np.arange(0.0, duration, FINAL_WINDOW)
    windows = [float(e[(t >= a) & (t < a + FINAL_WINDOW)].max()) for a in starts]
    return np.array(norms), windows, wall, res.metrics["stable"]


def report_long(duration, options, plant="pinocchio"):
    norms, windows, wall, stable = long_run(duration, options, plant)
    if not norms.size:  # nn_hidden = 0, or a run shorter than the first sample (0.1 s)
        hidden = dict(NN_OPTIONS, **(options or {}))["nn_hidden"]
        label = "regressor only" if hidden == 0 else "adaptive-nn, no NN weight norms sampled (< 0.1 s)"
        print(f"long run {duration:g} s ({plant}, rich friction, {label}): stable {stable}")
        print("  max |e| per 10 s window [rad]: " + " ".join(f"{w:.2e}" for w in windows))
        return {"windows": windows, "stable": stable}
    t, nw, nv, nreg = norms.T
    print(f"long run {duration:g} s ({plant}, rich friction, adaptive-nn): stable {stable}, "
          f"wall {wall:.0f} s")
    print(f"  max ||W||_F {nw.max():.4g}, max ||V||_F {nv.max():.4g}, "
          f"max ||regressor weights|| {nreg.max():.4g}")
    for a in (60.0, 120.0, 300.0):
        if duration > a + 60.0:
            m0 = (t >= duration - a - 60.0) & (t < duration - a)
            m1 = t >= duration - 60.0
            dw = (nw[m1].mean() / nw[m0].mean() - 1) * 100
            dv = (nv[m1].mean() / nv[m0].mean() - 1) * 100
            print(f"  mean over the last minute vs the minute {a:g} s before: ||W|| {nw[m1].mean():.5g} vs "
                  f"{nw[m0].mean():.5g} ({dw:+.2f} %), ||V|| {nv[m1].mean():.5g} vs {nv[m0].mean():.5g} "
                  f"({dv:+.2f} %)")
    print("  max |e| per 10 s window [rad]: " + " ".join(f"{w:.2e}" for w in windows))
    return {"t": t.tolist(), "W": nw.tolist(), "V": nv.tolist(), "windows": windows, "stable": stable}


def _positive_seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a time [s], got {text!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"expected a finite time >= 0 [s], got {text!r}")
    return v


def _options(text: str) -> dict:
    try:
        v = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"expected a JSON object of nn_* options, got {text!r} "
                                         f"({exc})") from None
    if not isinstance(v, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object of nn_* options, got {text!r}")
    return v


def check_options(options: dict | None) -> None:
    """Build one ``adaptive-nn`` controller with ``options`` (over NN_OPTIONS): a bad option
    raises its :class:`~youbot_model.exceptions.YoubotError` before any run."""
    import youbot_model as ym
    from control.experiments.scenarios import make_controller

    model = ym.load("fixed", "kuka").model
    make_controller("adaptive-nn", model, model, 1e-3, False, **(options or {}))


def main(argv: list[str] | None = None) -> int:
    """Exit status 0 (every run stable, every ratio >= 2), 1 (a run unstable or a ratio below 2
    or undefined), 2 (a user error: one line)."""
    ap = ToolParser(prog="nn_acceptance", description=__doc__.splitlines()[0])
    ap.add_argument("--plants", nargs="+", default=["pinocchio", "mujoco"], choices=list(PLANTS))
    ap.add_argument("--duration", type=_positive_seconds, default=60.0, help="simulated time per run [s]")
    ap.add_argument("--seed", type=non_negative_int, default=0,
                    help="seed of the ±50 %% parameter perturbation (an integer >= 0)")
    ap.add_argument("--options", type=_options, default=None, help="nn_* options (JSON) over NN_OPTIONS")
    ap.add_argument("--long", type=_positive_seconds, default=0.0,
                    help="also a long adaptive-nn run of this many s")  # fmt: skip
    ap.add_argument("--long-plant", default="pinocchio", choices=list(PLANTS))
    ap.add_argument("--skip-acceptance", action="store_true")
    ap.add_argument("--json", help="write the rows as JSON")
    args = ap.parse_args(argv)
    if args.duration == 0 and not args.skip_acceptance:
        ap.error("--duration: expected a positive time [s], got 0")
    try:
        check_options(args.options)
    except YoubotError as exc:
        print(f"nn_acceptance: error: --options: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    print(f"NN options: {dict(NN_OPTIONS, **(args.options or {}))}")
    try:
        rows = [] if args.skip_acceptance else acceptance(args.plants, args.duration, args.options, args.seed)
        if args.long:
            rows.append({"long": report_long(args.long, args.options, args.long_plant),
                         "plant": args.long_plant})  # fmt: skip
        if args.json:
            with open(args.json, "w") as f:
                json.dump(rows, f, indent=1)
    except USER_ERRORS as exc:
        return report_user_error("nn_acceptance", exc)
    stable = all(r["stable"] for r in rows if "stable" in r) and all(r["long"]["stable"] for r in rows
                                                                    if "long" in r)  # fmt: skip
    passed = all(r["passed"] for r in rows if "ratio" in r)
    reasons = [*([] if stable else ["a run unstable"]),
               *([] if passed else [f"a ratio below {REQUIRED_RATIO:g} or undefined"])]  # fmt: skip
    if reasons:
        print(f"nn_acceptance: FAILED ({', '.join(reasons)})", flush=True)
    return 0 if stable and passed else 1


if __name__ == "__main__":
    sys.exit(main())
