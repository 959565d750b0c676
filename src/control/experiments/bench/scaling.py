"""The control step across arms: how its cost grows with the number of joints, against its floor.

``youbot bench --scaling`` (:mod:`control.apps.bench`) times, for each model of :data:`MODELS`
(5, 6, 7, 8 and 10 joints: the youBot's arm, the UR5 and the SO-100, the Panda and the xArm7,
the youBot on its planar base and the xArm7 on the same planar base,
:func:`youbot_model.with_planar_base`), on the states of a
:class:`~control.experiments.bench.cases.Case` (near the circles' start pose for the youBot, the
middle of the joint ranges for another arm; the mobile models' guidance solves every joint,
``base="freedoms"``):

* ``control_step``: :meth:`control.core.loop.CartesianLoop.step` (the compiled path when the
  kernels are available, ``compiled`` in the results), and ``control_step_composed``: the same
  as two calls, :meth:`JacobianGuidance.update` then :meth:`AdaptiveController.torque`;
* the **floor**: the Pinocchio calls that no control step can avoid, bare, from Python, on the
  same model and states: ``kinematics`` (``computeJointJacobians``, ``updateFramePlacement``,
  ``getFrameJacobian`` of the tool, world-aligned) and ``regressor``
  (``computeJointTorqueRegressor`` at the guidance's target velocity and acceleration), and
  ``floor`` = both back to back in one timed call; ``rnea`` (the inverse dynamics alone) beside
  them.  The step does more than the floor (``J̇q̇``, the damped least squares, the CRBA of the
  feedback gain, the Slotine–Li form of the regressor, the saturation and the weight update), so
  the ratio step / floor is what the toolkit adds on top of the unavoidable calls; each bare call
  also pays Pinocchio's Python binding once.

Every quantity is timed ``repeat`` calls at a time (:func:`~control.experiments.bench.timing.time_both`:
wall and thread CPU time) in ``rounds`` rounds that visit every model in turn (a drifting,
shared machine slows all models alike); the statistics of a quantity are the medians over the
rounds.  :func:`growth_fit` fits the medians against the number of joints n: least squares
``t ≈ a + b n + c n²`` [µs] and the log-log slope ``s`` of ``t ∝ n^s``.

:func:`run_scaling` returns the numbers (``--json``), :func:`scaling_report` the text table and
:func:`scaling_markdown` the same table in Markdown.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.core.guidance import JacobianGuidance
from control.experiments.bench.cases import PERIOD, Case
from control.experiments.bench.machine import busy_and_steal, cpu_times, load_average, machine
from control.experiments.bench.timing import NOISY_IQR, NOISY_P99, is_noisy, time_both, time_calls

__all__ = ["MODELS", "SCALING_QUANTITIES", "ScalingModel", "growth_fit", "run_scaling", "scaling_markdown",
           "scaling_report"]  # fmt: skip

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ScalingModel(NamedTuple):
    """One model of the study: a label, the robot (``"youbot"`` or a name of
    :func:`youbot_model.load_robot`) and whether it stands on the planar base."""

    label: str
    robot: str
    planar: bool = False


#: The models, by number of joints: 5 (the youBot's arm), 6 (UR5, SO-100), 7 (Panda, xArm7), 8
#: (the youBot on its planar base) and 10 (the xArm7 on the same planar base: base_x, base_y,
#: base_yaw).
MODELS = (
    ScalingModel("youBot arm", "youbot"),
    ScalingModel("UR5", "ur5"),
    ScalingModel("SO-100", "so100"),
    ScalingModel("Panda", "panda"),
    ScalingModel("xArm7", "xarm7"),
    ScalingModel("youBot on its planar base", "youbot", planar=True),
    ScalingModel("xArm7 on a planar base", "xarm7", planar=True),
)

#: The timed quantities: (key, label).
SCALING_QUANTITIES = (
    ("control_step", "CartesianLoop.step"),
    ("control_step_composed", "JacobianGuidance.update + AdaptiveController.torque"),
    ("floor", "floor: FK + frame Jacobian + joint torque regressor"),
    ("kinematics", "computeJointJacobians + updateFramePlacement + getFrameJacobian"),
    ("regressor", "computeJointTorqueRegressor"),
    ("rnea", "rnea"),
)


def _case(spec: ScalingModel, n_states: int) -> Case:
    """The :class:`Case` of one model (the mobile ones with ``base="freedoms"`` guidance)."""
    if spec.robot == "youbot":
        return Case("planar" if spec.planar else "fixed", False, n_states)
    robot = ym.load_robot(spec.robot)
    if spec.planar:
        robot = ym.with_planar_base(robot)
    return Case("planar" if spec.planar else spec.robot, False, n_states, robot=robot)


def _timers(case: Case) -> dict[str, Callable[[int], object]]:
    """The calls timed on ``case``, by key of :data:`SCALING_QUANTITIES`."""
    m, fid, N = case.model, case.fid, case.N
    d = m.createData()  # the bare calls' own workspace
    qs, dqs, ss, targets = case.q_list, case.dq_list, case.samples, case.targets
    loop, g, c = case.loop, case.guidance, case.ctrl

    def composed(i: int, c: AdaptiveController = c, g: JacobianGuidance = g) -> None:
        q, dq = qs[i % N], dqs[i % N]
        res = g.update(q, dq, ss[i % N])
        c.torque(q, dq, g.target_configuration(q, res.e_q), res.dq_d, res.ddq_d, PERIOD)

    def kinematics(i: int) -> None:
        pin.computeJointJacobians(m, d, qs[i % N])
        pin.updateFramePlacement(m, d, fid)
        pin.getFrameJacobian(m, d, fid, _LWA)

    def regressor(i: int) -> None:
        k = i % N
        _, dqd, ddqd = targets[k]
        pin.computeJointTorqueRegressor(m, d, qs[k], dqd, ddqd)

    def floor(i: int) -> None:
        k = i % N
        _, dqd, ddqd = targets[k]
        pin.computeJointJacobians(m, d, qs[k])
        pin.updateFramePlacement(m, d, fid)
        pin.getFrameJacobian(m, d, fid, _LWA)
        pin.computeJointTorqueRegressor(m, d, qs[k], dqd, ddqd)

    def rnea(i: int) -> None:
        k = i % N
        _, dqd, ddqd = targets[k]
        pin.rnea(m, d, qs[k], dqd, ddqd)

    return {"control_step": lambda i: loop.step(qs[i % N], dqs[i % N], ss[i % N], PERIOD),
            "control_step_composed": composed, "floor": floor, "kinematics": kinematics,
            "regressor": regressor, "rnea": rnea}  # fmt: skip


def growth_fit(n: object, t: object) -> dict[str, float]:
    """How a time grows with the number of joints.

    Args:
        n: the numbers of joints (k,), k >= 3 distinct values.
        t: the times [µs] (k,), positive.

    Returns:
        ``a_us``, ``b_us_per_joint``, ``c_us_per_joint2``: the least-squares ``t ≈ a + b n + c n²``
        [µs, µs, µs]; ``rms_residual_us`` of that fit; ``linear_a_us``,
        ``linear_b_us_per_joint``, ``linear_rms_residual_us``: the same for ``t ≈ a + b n`` (the
        cost of one more joint); ``loglog_slope``: the least-squares slope ``s`` of ``log t``
        against ``log n`` (``t ∝ n^s``: 1 linear, 2 quadratic; below 1 when a fixed cost
        dominates).
    """
    x, y = np.asarray(n, dtype=float), np.asarray(t, dtype=float)
    if x.shape != y.shape or x.ndim != 1 or np.unique(x).size < 3 or not np.all(y > 0):
        raise ym.OptionError(f"growth_fit: expected >= 3 distinct joint counts and as many positive times, "
                             f"got n={x.tolist()}, t={y.tolist()}")  # fmt: skip
    A = np.column_stack([np.ones_like(x), x, x**2])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    lin, *_ = np.linalg.lstsq(A[:, :2], y, rcond=None)
    slope = float(np.polyfit(np.log(x), np.log(y), 1)[0])
    res = float(np.sqrt(np.mean((A @ coef - y) ** 2)))
    res1 = float(np.sqrt(np.mean((A[:, :2] @ lin - y) ** 2)))
    return {"a_us": float(coef[0]), "b_us_per_joint": float(coef[1]), "c_us_per_joint2": float(coef[2]),
            "rms_residual_us": res, "linear_a_us": float(lin[0]), "linear_b_us_per_joint": float(lin[1]),
            "linear_rms_residual_us": res1, "loglog_slope": slope}  # fmt: skip


def _merge(rounds: list[dict[str, float]]) -> dict[str, Any]:
    """The medians over the rounds of each statistic, and the per-round medians [µs]."""
    out: dict[str, Any] = {k: float(np.median([r[k] for r in rounds])) for k in rounds[0] if k != "n"}
    out["n"] = int(sum(r["n"] for r in rounds))
    out["round_medians_us"] = [r["median_us"] for r in rounds]
    return out


def run_scaling(quick: bool = False, repeat: int | None = None, rounds: int | None = None,
                models: tuple[ScalingModel, ...] = MODELS,
                log: Callable[[str], None] | None = None) -> dict[str, Any]:  # fmt: skip
    """Time the control step and its floor on every model (module docstring).

    Args:
        quick: a few calls, one round (proves it runs; not a measurement).
        repeat: calls per quantity and round (default 5000; quick 30).
        rounds: rounds over the models (default 3; quick 1).
        models: the models (default :data:`MODELS`).
        log: called with a line of progress (default: nothing).

    Returns:
        ``machine``, ``quick``, ``repeat``, ``rounds``, ``warmup``, ``timer_overhead_us``;
        ``models``: one entry per model (``label``, ``robot``, ``planar``, ``joints``,
        ``tool_frame``, ``compiled``, ``quantities``: key → statistics [µs] of
        :func:`~control.experiments.bench.timing.time_both`, medians over the rounds, with
        ``round_medians_us``; ``ratio``: step median / floor median); ``fit``: quantity →
        :func:`growth_fit` of its medians.
    """
    say = log or (lambda s: None)
    n = repeat or (30 if quick else 5000)
    r = rounds or (1 if quick else 3)
    warmup = 5 if quick else 200
    info = machine()
    cpu0 = cpu_times()
    say("building the models ...")
    cases = [_case(spec, 64 if quick else 1000) for spec in models]
    timers = [_timers(case) for case in cases]
    overhead = time_calls(lambda i: None, 50 if quick else 2000, 10)["median_us"]
    raw: list[dict[str, list[dict[str, float]]]] = [{k: [] for k, _ in SCALING_QUANTITIES} for _ in cases]
    for k in range(r):
        for spec, case, calls, store in zip(models, cases, timers, raw, strict=True):
            say(f"round {k + 1}/{r}: {spec.label} ({case.nv} joints) ...")
            for key, _ in SCALING_QUANTITIES:
                store[key].append(time_both(calls[key], n, warmup))
    entries = []
    for spec, case, store in zip(models, cases, raw, strict=True):
        q = {key: _merge(store[key]) for key, _ in SCALING_QUANTITIES}
        entries.append({"label": spec.label, "robot": spec.robot, "planar": spec.planar, "joints": case.nv,
                        "tool_frame": case.tool, "compiled": bool(case.loop.compiled), "quantities": q,
                        "ratio": q["control_step"]["median_us"] / q["floor"]["median_us"]})  # fmt: skip
    joints = [e["joints"] for e in entries]
    fit = {}
    if len(set(joints)) >= 3:
        fit = {key: growth_fit(joints, [e["quantities"][key]["median_us"] for e in entries])
               for key in ("control_step", "control_step_composed", "floor")}  # fmt: skip
    info["load_average_after"] = load_average()
    info["cpu_share_during_run"] = busy_and_steal(cpu0, cpu_times())
    return {"machine": info, "quick": bool(quick), "repeat": n, "rounds": r, "warmup": warmup,
            "timer_overhead_us": overhead, "models": entries, "fit": fit}  # fmt: skip


_COLUMNS = ("control_step", "control_step_composed", "floor", "kinematics", "regressor", "rnea")


def _fit_line(name: str, f: dict[str, float]) -> str:
    line = f"{f['linear_a_us']:.1f} {f['linear_b_us_per_joint']:+.2f} n"
    poly = f"{f['a_us']:.1f} {f['b_us_per_joint']:+.2f} n {f['c_us_per_joint2']:+.3f} n^2"
    return (f"  {name:<9} t ~ {line} us (rms {f['linear_rms_residual_us']:.2f}) | t ~ {poly} us "
            f"(rms {f['rms_residual_us']:.2f}) | log-log slope {f['loglog_slope']:.2f}")  # fmt: skip


def scaling_report(res: dict[str, Any]) -> str:
    """The results of :func:`run_scaling` as a text table: joints → medians [µs], the ratio
    step / floor, the fits."""
    mi = res["machine"]
    v = mi["versions"]
    lines = [
        f"machine: {mi['cpu']}, {mi['cores']} cores ({mi['usable_cores']} usable), {mi['platform']}",
        f"load average (1, 5, 15 min): before {mi['load_average']}, after {mi.get('load_average_after')}",
        "versions: " + ", ".join(f"{k} {val}" for k, val in v.items()),
        f"per call: {res['repeat']} calls x {res['rounds']} round(s) per quantity, warm-up {res['warmup']}, "
        f"gc off; medians over the rounds, wall time [us]; timer overhead {res['timer_overhead_us']:.2f} us "
        "(not subtracted)" + ("   [--quick: NOT a measurement]" if res["quick"] else ""),
        "",
        f"{'joints':>6}  {'model':<26} {'step':>7} {'(CPU)':>7} {'composed':>8} {'floor':>7} {'(CPU)':>7} "
        f"{'ratio':>6} {'FK+J':>6} {'regr.':>6} {'rnea':>6}  compiled",
    ]  # fmt: skip
    noisy = []
    for e in res["models"]:
        q = e["quantities"]
        s, f = q["control_step"], q["floor"]
        lines.append(f"{e['joints']:>6}  {e['label']:<26} {s['median_us']:7.1f} {s['cpu_median_us']:7.1f} "
                     f"{q['control_step_composed']['median_us']:8.1f} {f['median_us']:7.1f} "
                     f"{f['cpu_median_us']:7.1f} {e['ratio']:5.1f}x {q['kinematics']['median_us']:6.1f} "
                     f"{q['regressor']['median_us']:6.1f} {q['rnea']['median_us']:6.1f}  "
                     f"{'yes' if e['compiled'] else 'NO'}")  # fmt: skip
        bad = [key for key in _COLUMNS if is_noisy(q[key])]
        if bad:
            noisy.append(f"{e['joints']} joints ({', '.join(bad)})")
    lines.append("  (step: CartesianLoop.step; composed: JacobianGuidance.update + "
                 "AdaptiveController.torque; floor: computeJointJacobians + updateFramePlacement + "
                 "getFrameJacobian + computeJointTorqueRegressor, bare Pinocchio calls; "
                 "ratio = step / floor)")
    if res["fit"]:
        lines.append("")
        lines.append("growth with the number of joints n (least squares over the models):")
        labels = {"control_step": "step", "control_step_composed": "composed", "floor": "floor"}
        for key, f in res["fit"].items():
            lines.append(_fit_line(labels[key], f))
    if noisy:
        lines.append("")
        lines.append(f"WARNING: noisy timings (p99 > {NOISY_P99:g} x median or IQR > {NOISY_IQR:g} x "
                     "median): " + "; ".join(noisy) + "; compare the medians of repeated runs")  # fmt: skip
    return "\n".join(lines)


def scaling_markdown(res: dict[str, Any]) -> str:
    """The table of :func:`scaling_report` in Markdown (medians [µs], wall time)."""
    rows = ["| joints | model | step `CartesianLoop.step` [µs] | update + torque [µs] | floor [µs] | "
            "step / floor | FK + J [µs] | regressor [µs] | rnea [µs] |",
            "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for e in res["models"]:
        q = e["quantities"]
        rows.append(f"| {e['joints']} | {e['label']} | {q['control_step']['median_us']:.1f} | "
                    f"{q['control_step_composed']['median_us']:.1f} | {q['floor']['median_us']:.1f} | "
                    f"{e['ratio']:.1f}× | {q['kinematics']['median_us']:.1f} | "
                    f"{q['regressor']['median_us']:.1f} | {q['rnea']['median_us']:.1f} |")  # fmt: skip
    return "\n".join(rows)
