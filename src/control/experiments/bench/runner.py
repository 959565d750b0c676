"""The benchmark's run (:func:`run`: every part, the headline numbers) and its text report."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from control.experiments.bench.cases import PERIOD, Case
from control.experiments.bench.closed_loop import closed_loop, profile_report
from control.experiments.bench.fast import time_fast
from control.experiments.bench.machine import busy_and_steal, cpu_times, load_average, machine
from control.experiments.bench.reference import time_reference
from control.experiments.bench.timing import NOISY_IQR, NOISY_P99, is_noisy, time_calls

__all__ = ["QUANTITIES", "report", "run"]

#: The rows of the report: (key, label, reference key or None); ``<key>_python`` is the same on
#: the Python code (``fast=False``).
QUANTITIES = (
    ("control_step", "full control step: CartesianLoop.step", "control_step"),
    ("control_step_composed", "  same, JacobianGuidance.update + .torque", None),
    ("control_step_subnets", "  same, subnet torques recorded (4 regressor calls)", None),
    ("control_step_nn", "  same, adaptive-nn (learned residual subnet)", None),
    ("control_step_thesis_fln", "  same, thesis-fln (functional-link network, numpy)", None),
    ("guidance", "JacobianGuidance.update", None),
    ("torque", "AdaptiveController.torque", None),
    ("torque_nn", "  same, adaptive-nn (learned residual subnet)", None),
    ("torque_thesis_fln", "ThesisFLNController.torque (numpy)", None),
    ("regressor", "Slotine-Li regressor", "regressor"),
    ("kinematics", "FK + Jacobian + dJ/dt*dq", "kinematics"),
    ("plant_step_pinocchio", "plant step 1 ms, Pinocchio", "plant_step"),
    ("plant_step_mujoco", "plant step 1 ms, MuJoCo", None),
)


def run(quick: bool = False, repeat: int | None = None, sim_duration: float | None = None,
        bases: tuple[str, ...] = ("fixed", "planar"), log: Callable[[str], None] | None = None,
        profile: int = 0, robot: Any = None, tool: str | None = None) -> dict[str, Any]:  # fmt: skip
    """Run the benchmark and return the results (:mod:`control.experiments.bench`: the keys).

    Args:
        quick: a few iterations and a 0.1 s simulation (proves it runs; not a measurement).
        repeat: calls per quantity (default 5000, the reference 1000; quick 30).
        sim_duration: simulated seconds of ``frantic`` (default 5; quick 0.1).
        bases: the model variants to time.
        log: called with a line of progress before each part (default: nothing).
        profile: also the top ``profile`` cProfile entries (0: none).
        robot: another arm instead of the youBot (a name or URDF of
            :func:`youbot_model.load_robot`, or a RobotWrapper): its one model is timed (under
            ``models[<its name>]``, the headline keys without prefix) and its ``frantic``;
            ``bases`` is then not used.
        tool: the tool frame of ``robot`` (default :func:`youbot_model.tool_frame`'s).
    """
    say = log or (lambda s: None)
    n = repeat or (30 if quick else 5000)
    n_ref = max(5, n // 5) if repeat is None and not quick else n
    warmup = 5 if quick else 200
    dur = sim_duration if sim_duration is not None else (0.1 if quick else 5.0)
    try:
        import mujoco  # noqa: F401

        with_mj = True
    except ImportError:
        with_mj = False
    arm = None
    if robot is not None and not (isinstance(robot, str) and robot == "youbot"):
        import youbot_model as ym

        arm = ym.load_robot(robot, tool=tool) if isinstance(robot, (str, Path)) else robot
        tool = ym.tool_frame(arm, tool)
        bases = (str(getattr(arm, "robot_name", None) or arm.model.name),)
        with_mj = with_mj and getattr(arm, "urdf", None) is not None
    info = machine()
    cpu0 = cpu_times()
    results: dict[str, Any] = {"machine": info, "quick": bool(quick), "repeat": n, "repeat_reference": n_ref,
                               "warmup": warmup, "models": {}}  # fmt: skip
    results["timer_overhead_us"] = time_calls(lambda i: None, 2000 if not quick else 50, 10)["median_us"]
    if arm is not None:
        results["robot"], results["tool_frame"] = bases[0], tool
    for base in bases:
        say(f"timing base={base} ..." if arm is None else f"timing {base} ...")
        case = Case(base, with_mj, 64 if quick else 1000, robot=arm, tool=tool)
        fast = time_fast(case, n, warmup)
        ref, agree = (time_reference(case, n_ref, max(2, warmup // 10)) if case.pm is not None
                      else ({}, None))  # the numpy formulas do not model continuous joints
        results["models"][base] = {"nv": case.nv, "fast": fast, "reference": ref, "agreement": agree}
        if profile and base == bases[0]:
            results["profile"] = profile_report(case, profile, min(dur, 2.0))
    sims = {}
    on = {} if arm is None else {"robot": arm, "tool": tool}
    for plant in ("pinocchio", "mujoco") if with_mj else ("pinocchio",):
        say(f"closed loop frantic, {plant} plant, {dur:g} s ...")
        sims[plant] = closed_loop(plant, dur, **on)
    say(f"closed loop frantic, pinocchio plant, subnet torques not recorded, {dur:g} s ...")
    sims["pinocchio_no_subnets"] = closed_loop("pinocchio", dur, record_subnets=False, **on)
    results["simulation"] = {"scenario": "frantic", "period_s": PERIOD, "duration_s": dur, **sims}
    results["machine"]["load_average_after"] = load_average()
    results["machine"]["cpu_share_during_run"] = busy_and_steal(cpu0, cpu_times())
    results.update(_headline(results))
    return results


def _headline(res: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    pairs = (("fixed", ""), ("planar", "mobile_")) if "robot" not in res else ((res["robot"], ""),)
    for base, prefix in pairs:
        r = res["models"].get(base)
        if r is None:
            continue
        f, ref = r["fast"], r["reference"] or None
        out[f"{prefix}control_step_us_median"] = f["control_step"]["median_us"]
        out[f"{prefix}control_step_us_p99"] = f["control_step"]["p99_us"]
        out[f"{prefix}control_step_subnets_us_median"] = f["control_step_subnets"]["median_us"]
        out[f"{prefix}control_step_nn_us_median"] = f["control_step_nn"]["median_us"]
        out[f"{prefix}nn_step_ratio"] = f["control_step_nn"]["median_us"] / f["control_step"]["median_us"]
        out[f"{prefix}nn_torque_ratio"] = f["torque_nn"]["median_us"] / f["torque"]["median_us"]
        if "control_step_thesis_fln" in f:  # the thesis' functional-link network (thesis-fln)
            for key in ("control_step_thesis_fln", "torque_thesis_fln"):
                out[f"{prefix}{key}_us_median"] = f[key]["median_us"]
                out[f"{prefix}{key}_us_p99"] = f[key]["p99_us"]
            out[f"{prefix}thesis_fln_step_ratio"] = (f["control_step_thesis_fln"]["median_us"]
                                                     / f["control_step_composed"]["median_us"])  # fmt: skip
            out[f"{prefix}thesis_fln_torque_ratio"] = (f["torque_thesis_fln"]["median_us"]
                                                       / f["torque"]["median_us"])  # fmt: skip
        if ref is not None:
            out[f"{prefix}reference_step_us_median"] = ref["control_step"]["median_us"]
            out[f"{prefix}speedup_vs_reference"] = (ref["control_step"]["median_us"]
                                                    / f["control_step"]["median_us"])  # fmt: skip
        out[f"{prefix}control_step_python_us_median"] = f["control_step_python"]["median_us"]
        for key in ("guidance", "torque", "regressor", "kinematics", "plant_step_pinocchio",
                    "plant_step_mujoco", "guidance_python", "torque_python",
                    "plant_step_pinocchio_python"):  # fmt: skip
            if key in f:
                out[f"{prefix}{key}_us_median"] = f[key]["median_us"]
                out[f"{prefix}{key}_us_p99"] = f[key]["p99_us"]
        if ref is not None:
            for key in ("regressor", "kinematics", "plant_step"):
                out[f"{prefix}reference_{key}_us_median"] = ref[key]["median_us"]
    sim = res["simulation"]
    out["sim_realtime_factor"] = sim["pinocchio"]["realtime_factor"]
    out["sim_realtime_factor_mujoco"] = sim["mujoco"]["realtime_factor"] if "mujoco" in sim else None
    out["sim_realtime_factor_no_subnets"] = sim["pinocchio_no_subnets"]["realtime_factor"]
    f = res["models"].get(res.get("robot", "fixed"), {}).get("fast", {})
    if "control_step" in f:
        out["control_step_cpu_us_median"] = f["control_step"]["cpu_median_us"]
        out["control_step_cpu_us_p99"] = f["control_step"]["cpu_p99_us"]
    return out


def report(res: dict[str, Any]) -> str:
    """The results as a text table."""
    mi = res["machine"]
    v = mi["versions"]
    lines = [
        f"machine: {mi['cpu']}, {mi['cores']} cores ({mi['usable_cores']} usable), {mi['platform']}",
        f"load average (1, 5, 15 min): before {mi['load_average']}, after {mi.get('load_average_after')}; "
        f"CPU time of the machine during the run: {_share(mi.get('cpu_share_during_run'))}",
        "versions: " + ", ".join(f"{k} {val}" for k, val in v.items()),
        "compiled kernels (control.core.fastpath._ext): " + ("yes" if mi.get("compiled_kernels") else
                                                     f"NO ({mi.get('compiled_kernels_reason')})"),
        f"per call: {res['repeat']} calls (reference {res['repeat_reference']}), warm-up {res['warmup']}, "
        f"gc off; timer overhead {res['timer_overhead_us']:.2f} us (not subtracted); CPU = this thread's "
        "CPU time per call (time.thread_time, ~0.5 us overhead): the cost without preemption"
        + ("   [--quick: NOT a measurement]" if res["quick"] else ""),
    ]
    noisy = []
    for base, r in res["models"].items():
        f, ref = r["fast"], r["reference"]
        lines.append("")
        head = (f"base={base} ({r['nv']} joints)" if "robot" not in res
                else f"{base} ({r['nv']} joints, tool {res['tool_frame']})")  # fmt: skip
        lines.append(f"{head:<54}    wall time [us]      CPU [us]  Python code     numpy thesis formulas")
        lines.append(f"{'':<54} median      p99  median   p99  median  ratio  median [us]   ratio")
        for key, label, rkey in QUANTITIES:
            if key not in f:
                continue
            s = f[key]
            flag = "  (noisy)" if is_noisy(s) else ""
            if flag:
                noisy.append(f"{base}/{key}")
            row = (f"  {label:<52} {s['median_us']:8.1f} {s['p99_us']:8.1f} {s['cpu_median_us']:7.1f} "
                   f"{s['cpu_p99_us']:5.0f}")  # fmt: skip
            py = f.get(f"{key}_python")
            row += (f"  {py['median_us']:6.1f} {py['median_us'] / s['median_us']:5.1f}x" if py
                    else " " * 15)  # fmt: skip
            if rkey is not None and ref:
                rs = ref[rkey]
                if is_noisy(rs):
                    noisy.append(f"{base}/reference {rkey}")
                row += f"   {rs['median_us']:10.1f} {rs['median_us'] / s['median_us']:7.1f}x"
            lines.append(row + flag)
        a = r["agreement"]
        if a is None:
            lines.append("  (no numpy formulas: they model revolute and prismatic joints only)")
        else:
            lines.append(f"  fast vs reference (max relative difference): guidance {a['guidance']:.1e}, "
                         f"torque {a['torque']:.1e}, J̇q̇ {a['kinematics']:.1e} (absolute)")  # fmt: skip
    sim = res["simulation"]
    lines.append("")
    on = f" on {res['robot']}" if "robot" in res else ""
    lines.append(f"closed loop: frantic{on} at {sim['period_s'] * 1e3:g} ms, {sim['duration_s']:g} s "
                 "simulated")
    labels = {"pinocchio": "Pinocchio plant", "mujoco": "MuJoCo plant",
              "pinocchio_no_subnets": "Pinocchio plant, record_subnets=False"}  # fmt: skip
    for plant, label in labels.items():
        if plant in sim:
            s = sim[plant]
            lines.append(f"  {label:<38} {s['realtime_factor']:6.1f}x real time  ({s['us_per_period']:.1f} "
                         f"us per period, stable={s['stable']}, final error "
                         f"{s['final_joint_error_rad']:.1e} rad)")  # fmt: skip
    if noisy:
        lines.append("")
        lines.append(f"WARNING: noisy timings (p99 > {NOISY_P99:g} x median or IQR > {NOISY_IQR:g} x "
                     "median): " + ", ".join(noisy) + "; the machine is shared (see the load average): "
                     "compare the medians of repeated runs")  # fmt: skip
    if "profile" in res:
        lines.append("")
        lines.append(res["profile"])
    return "\n".join(lines)


def _share(x: dict[str, float] | None) -> str:
    if not x:
        return "unknown"
    return f"{100 * x['busy']:.0f} % busy, {100 * x['steal']:.0f} % stolen by the hypervisor"
