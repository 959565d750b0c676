"""The line of Fig. 4-9 run on to the workspace limit, and its entry.

:func:`run_workspace_limit` extends the object-capture line (``line300``: 0.3 m along −x from the
capture start) to :data:`LIMIT_LINE`, beyond the arm's reach, for every controller and parameter
set, with the toolkit's guidance (damped least squares, joint-limit clamping, reachability:
:mod:`control.core.least_squares`, :mod:`control.core.reachability`) and with the thesis' plain
inverse (damping 1e-9, no limits).  :func:`limit_summary` says what happened at the limit and
:func:`limit_entry` sets it beside the thesis' "divergent nature of the error in the final second".
Units: SI (m, rad, s), world frame.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np

import youbot_model as ym
from control.core.guidance import Damping, GuidanceStatus, JacobianGuidance
from control.core.trajectories import Line
from control.experiments.controllers import make_controller
from control.experiments.reproduction.closed_loop import RunKey, quiet
from control.experiments.reproduction.closed_loop_entries import Runs, run_grid, subsample
from control.experiments.reproduction.entry import Entry
from control.experiments.reproduction.figures import trace_xyz
from control.experiments.setups import tool_pose
from control.sim.plants import make_plant
from control.sim.simulation import SimConfig, SimResult, simulate
from youbot_model.exceptions import YoubotError
from youbot_model.perturb import perturbed_model

__all__ = ["LIMIT_LINE", "limit_entry", "limit_summary", "limit_verdict", "run_workspace_limit"]

#: The line to the workspace limit: length [m] along −x from the capture start, travel time [s],
#: start time [s] (the line of ``line300`` is 0.3 m in 3 s); ``quick`` halves the travel time and
#: stops the run at half of it.
LIMIT_LINE = (0.8, 8.0, 0.5)


def _limit_run(controller: str, params: str, plain: bool, quick: bool) -> SimResult:
    robot = ym.load("fixed", params)
    m = robot.model
    q0 = ym.pose("capture_start", m)
    T0 = tool_pose(m, q0)
    length, travel, t0 = LIMIT_LINE
    if quick:  # twice as fast: the limit comes at about 2.5 s
        travel /= 2.0
    ref = Line(T0.translation, T0.translation + np.array([-length, 0.0, 0.0]), travel, R=T0.rotation, t0=t0)
    guidance = (
        JacobianGuidance(m, ym.TOOL_FRAME, damping=Damping(1e-9, 1e-9), limits="off", fast=False)
        if plain
        else JacobianGuidance(m, ym.TOOL_FRAME)
    )
    ctrl = make_controller(controller, m, perturbed_model(m, 0.5, 0), 1e-3, False, 150.0, "pinocchio")
    duration = travel if quick else travel + t0 + 1.0
    return simulate(
        make_plant("pinocchio", robot),
        ctrl,
        ref,
        SimConfig(duration=duration, period=1e-3),
        guidance=guidance,
        q0=q0,
        dq0=np.zeros(m.nv),
    )


def run_workspace_limit(
    controllers: Sequence[str], params_sets: Sequence[str], quick: bool = False
) -> dict[RunKey, SimResult | str]:
    """The line of Fig. 4-9 run on (:data:`LIMIT_LINE`) to the workspace limit and beyond.

    Keys ``("toolkit" | "plain", controller, params)``: the toolkit's guidance, or the thesis'
    plain inverse (damping 1e-9, no joint limits), each with 50 % parameter error as ``line300``.
    """
    out: dict[RunKey, SimResult | str] = {}
    for variant in ("toolkit", "plain"):
        for c in controllers:
            for p in params_sets:
                try:
                    out[(variant, c, p)] = quiet(
                        functools.partial(_limit_run, c, p, variant == "plain", quick)
                    )
                except (YoubotError, ArithmeticError, np.linalg.LinAlgError) as exc:
                    out[(variant, c, p)] = f"{type(exc).__name__}: {exc}"
    return out


def limit_summary(result: SimResult) -> dict[str, Any]:
    """What happens at the workspace limit: the first UNREACHABLE flag, the errors before and
    after it, how far the line had gone, whether the run stayed finite and bounded."""
    log = result.log
    t = log["t"]
    err = np.linalg.norm(log["tool_pos_d"] - log["tool_pos"], axis=1)
    flagged = np.nonzero(log["status"].astype(int) & int(GuidanceStatus.UNREACHABLE))[0]
    i = int(flagged[0]) if flagged.size else None
    travel = np.linalg.norm(log["tool_pos_d"] - log["tool_pos_d"][0], axis=1)
    ok = bool(result.metrics["stable"])
    return {
        "t_unreachable_s": float(t[i]) if i is not None else None,
        "line_travel_at_flag_m": float(travel[i]) if i is not None else None,
        "max_error_before_m": float(err[: i or err.size].max()),
        "t_end_s": float(t[-1]),
        "final_error_m": float(err[-1]),
        "max_joint_error_rad": float(np.abs(log["e"]).max()),
        "stable": ok,
        "diverged_at_s": None if ok else float(t[-1]),
    }


def limit_verdict(toolkit_rows: Sequence[tuple[Any, ...]]) -> tuple[str, str]:
    """The verdict of :func:`limit_entry` from its ``toolkit`` rows, and its reason.

    ``"better"`` only when the toolkit's guidance flagged UNREACHABLE in every run (column 4 a
    time [s]) and no controller diverged after the flag (column 9, ``stable``, is ``True`` in
    every run); otherwise ``"differs"``, the reason naming the runs (``controller/params``) that
    were not flagged or that diverged (column 7, the divergence time [s]).
    """
    rows = list(toolkit_rows)
    unflagged = [f"{r[1]}/{r[2]}" for r in rows if not isinstance(r[4], float)]
    lost = [
        f"{r[1]}/{r[2]}" + (f" (at {r[7]:.2f} s)" if isinstance(r[7], float) else "")
        for r in rows
        if r[9] is not True
    ]
    if rows and not unflagged and not lost:
        return "better", "the guidance flagged the limit in every run and every controller stayed stable"
    reasons = []
    if not rows:
        reasons.append("no toolkit run")
    if unflagged:
        reasons.append(f"the guidance did not flag the limit in {', '.join(unflagged)}")
    if lost:
        reasons.append(f"{', '.join(lost)} diverged" + (" after the flag" if not unflagged else ""))
    return "differs", "; ".join(reasons)


def limit_entry(limit: Runs) -> Entry:
    """The line run on to the workspace limit (the end of Fig. 4-9)."""
    rows: list[tuple[Any, ...]] = []
    for (variant, c, p), r in limit.items():
        if isinstance(r, str):
            rows.append((variant, c, p, "failed", "—", "—", "—", "—", "—", r[:50]))
            continue
        s = limit_summary(r)
        rows.append(
            (
                variant,
                c,
                p,
                s["max_joint_error_rad"],
                s["t_unreachable_s"],
                s["line_travel_at_flag_m"],
                s["max_error_before_m"],
                s["diverged_at_s"],
                s["final_error_m"],
                s["stable"],
            )
        )

    def draw(axes: list[Any], r: SimResult, title: str) -> None:
        s = subsample(r.log["t"])
        t = r.log["t"][s]
        trace_xyz(axes[0], t, r.log["tool_pos"][s], r.log["tool_pos_d"][s], title)
        err = np.linalg.norm(r.log["tool_pos_d"][s] - r.log["tool_pos"][s], axis=1)
        axes[1].semilogy(t, np.maximum(err, 1e-12), lw=0.8)
        flagged = (r.log["status"][s].astype(int) & 4) > 0
        if flagged.any():
            axes[1].axvline(t[np.argmax(flagged)], color="red", lw=0.8, ls="--", label="UNREACHABLE")
            axes[1].legend(fontsize=6, loc="lower right")
        axes[1].set_xlabel("t [s]", fontsize=7)
        axes[1].set_ylabel("|p_d − p| [m]", fontsize=7)
        axes[1].tick_params(labelsize=6)

    figs = {}
    for variant in ("toolkit", "plain"):
        sub = {("limit", c, p): r for (v, c, p), r in limit.items() if v == variant}
        figs[f"fig_4_9_limit_{variant}.png"] = run_grid("limit", sub, draw, rows=2)
    tk = [r for r in rows if r[0] == "toolkit"]
    pl = [r for r in rows if r[0] == "plain"]
    flagged = all(isinstance(r[4], float) for r in tk) and bool(tk)
    diverged = all(r[9] is False for r in pl) and bool(pl)
    flags = {(r[1], r[2]): r[4] for r in tk if isinstance(r[4], float)}
    leads = [r[7] - flags[(r[1], r[2])] for r in pl if isinstance(r[7], float) and (r[1], r[2]) in flags]
    held = [f"{r[1]}/{r[2]}" for r in tk if r[9] is True]
    lost = [f"{r[1]}/{r[2]} (at {r[7]:.2f} s)" for r in tk if r[9] is not True and isinstance(r[7], float)]
    verdict, reason = limit_verdict(tk)
    parts = [] if verdict == "better" else [f"not better: {reason}"]
    parts += [
        "the thesis' plain inverse diverges at the limit in every run, as in the thesis"
        if diverged
        else "the plain inverse does not diverge in every run"
    ]
    if flagged:
        lead = f", {min(leads):.2f}–{max(leads):.2f} s before the plain inverse diverges" if leads else ""
        parts.append(f"the toolkit's guidance flags UNREACHABLE in every run{lead}: the abort signal the "
                     "thesis asked for")  # fmt: skip
    else:
        parts.append("the toolkit's guidance did not flag the limit in every run")
    if held:
        parts.append(f"after the flag {', '.join(held)} stay stable, damped least squares and the joint "
                     "limits keeping the arm at the edge of its reach (the tool slides along it towards the "
                     "target, x traded against y and z)")  # fmt: skip
    if lost:
        parts.append(
            "the runs that diverge after the flag do so because the guidance holds the target at the edge "
            "and that controller does not follow it there — a run should abort on the flag, and the limit is "
            "handled better only with the controllers that stay stable"
        )
    why = "; ".join(parts) + "."
    return Entry(
        "Fig. 4-9, at the limit",
        "the line run to the workspace limit",
        '"more concerning is the divergent nature of the error in the final second … almost certainly due '
        'to the approaching workspace limit … this would be the moment to abort capture".',
        (
            "guidance",
            "controller",
            "params",
            "max |e| [rad]",
            "UNREACHABLE at [s]",
            "line travel then [m]",
            "max error before [m]",
            "diverged at [s]",
            "final |p_d − p| [m]",
            "stable",
        ),
        rows,
        verdict,
        why,
        figures=figs,
        notes=(
            "The line goes on 0.8 m along −x in 8 s from the capture start (the thesis' 0.3 m line, "
            'continued); "plain" is the thesis\' J⁻¹ (damping 1e-9, no joint limits), "toolkit" the '
            "default guidance (damped least squares, joint-limit clamping, reachability, "
            "control.core.least_squares, control.core.reachability). A run that diverges is stopped by the "
            "simulation at its divergence test."
        ),
    )
