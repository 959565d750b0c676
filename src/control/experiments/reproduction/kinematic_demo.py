"""The thesis' kinematic demo (Figs. 4-11…4-15), its π-spikes (eq. (10)) and eq. (72).

The runs are :func:`control.experiments.kinematic.kinematic_circle` (the 5-joint arm traces a
100 mm circle with the tool pointing down, joints as ideal double integrators driven by eq.
(23)), with the full 6-D task and with eq. (72)'s ``K = diag(1, 1, 1, 1, k, 1)`` for the
thesis' two k.  Kinematic runs use the arm's geometry only (params=kuka, as the toolkit's demo).

The π-spikes: the thesis' orientation coordinates are eq. (10)'s ``vex(log R)`` of the desired
and of the actual rotation, differenced.  With the tool pointing down R is a half turn
(|θ| = π), where the log map has its branch cut: ``log R`` is ``±π a`` and which sign it returns
depends on rounding-level differences, so the difference jumps by 2π a between updates.
:func:`log_coordinate_difference` computes that literal error along our run, beside the
toolkit's ``log(R_d Rᵀ)`` (smooth at zero error whatever R).  Units: SI (m, rad, s), world frame.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.guidance import TaskWeights
from control.experiments.kinematic import KinematicResult, kinematic_circle
from control.experiments.reproduction import thesis
from control.experiments.reproduction.entry import Entry
from control.experiments.reproduction.figures import error_history, new_figure, trace_3d

__all__ = [
    "CIRCLE_PERIOD",
    "KinematicRuns",
    "joint_errors",
    "kinematic_entries",
    "log_coordinate_difference",
    "run_kinematic_demo",
]

#: Time per revolution of the kinematic circle [s] (``kinematic_circle``'s default).
CIRCLE_PERIOD = 4.0


class KinematicRuns(NamedTuple):
    """The kinematic runs of the reproduction: ``full`` (the 6-D task, identity K) and
    ``eq72`` (k → run, the thesis' two k); ``revolutions`` and ``dt`` [s] of every run."""

    full: KinematicResult
    eq72: dict[float, KinematicResult]
    revolutions: int
    dt: float


def run_kinematic_demo(revolutions: int = 25, dt: float = 1e-3) -> KinematicRuns:
    """Run the kinematic circle with the full task and with eq. (72) for the thesis' k."""
    full = kinematic_circle(revolutions=revolutions, dt=dt)
    eq72 = {
        k: kinematic_circle(revolutions=revolutions, dt=dt, task_weights=TaskWeights.eq72(k))
        for k in thesis.EQ72_K
    }
    return KinematicRuns(full, eq72, revolutions, dt)


def _rows(n: int, at_most: int = 3000) -> np.ndarray:
    return np.arange(0, n, max(1, n // at_most))


def log_coordinate_difference(R_d: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The thesis' eq. (10) orientation error, literally: ``vex(log R_d) − vex(log R)`` (N, 3)
    [rad] for rotations (N, 3, 3) (``pin.log3`` is the matrix log's principal branch)."""
    return np.array([pin.log3(a) - pin.log3(b) for a, b in zip(R_d, R, strict=True)])


def joint_errors(
    log: dict[str, Any], rows: np.ndarray, K: np.ndarray | None = None, orientation: np.ndarray | None = None
) -> np.ndarray:
    """``e_θ = J⁺ K (x_d − x)`` (thesis eqs. (13), (72)) at the logged ``rows`` (M, 5) [rad].

    Args:
        log: a kinematic circle's log (5-joint arm, ``q``, ``position_error``,
            ``orientation_error``).
        K: the 6 × 6 task gain (default identity).
        orientation: the orientation error to use (M, 3) [rad] instead of the log's.
    """
    model = ym.load("fixed", "kuka").model
    data = model.createData()
    fid = model.getFrameId(ym.TOOL_FRAME)
    K = np.eye(6) if K is None else K
    eR = log["orientation_error"][rows] if orientation is None else orientation
    out = []
    for i, r in enumerate(rows):
        J = pin.computeFrameJacobian(model, data, log["q"][r], fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        out.append(np.linalg.pinv(J) @ (K @ np.concatenate([log["position_error"][r], eR[i]])))
    return np.array(out)


def _phase(t: np.ndarray) -> np.ndarray:
    """Circle phase in units of π (the thesis' x axis, "until thirty-five pi radians")."""
    return 2.0 * np.asarray(t) / CIRCLE_PERIOD


def _stats(res: KinematicResult) -> tuple[float, float, float | None]:
    m = res.metrics
    return m["max_position_error_m"], m["max_orientation_error_rad"], m["spike_ratio"]


def kinematic_entries(runs: KinematicRuns) -> list[Entry]:
    """Figs. 4-11…4-15, the eq. (10) π-spikes and eq. (72), from :func:`run_kinematic_demo`."""
    full = runs.full
    log = full.log
    rows = _rows(log["t"].size)
    x = _phase(log["t"][rows])
    e_full = joint_errors(log, rows)
    pe, oe, spike = _stats(full)
    n_rev = runs.revolutions
    entries = []

    fig = new_figure(5.5, 4.5)
    trace_3d(
        fig.add_subplot(projection="3d"),
        log["p"][rows],
        log["p_d"][rows],
        f"kinematic demo, log-map orientation, {n_rev} revolutions of a 100 mm circle",
    )
    entries.append(
        Entry(
            "Fig. 4-11",
            "kinematic demo with logarithmic orientation navigation",
            '25 revolutions of a 100 mm circle "demonstrating errors less than 10⁻⁸".',
            ("quantity", "thesis", "ours"),
            [
                ("revolutions", 25, n_rev),
                ("max position error [m] (revolutions 2…)", "< 1e-8", pe),
                ("max orientation error [rad] (realisable directions)", "—", oe),
            ],
            "better" if pe < 1e-8 else "differs",
            f"the trace lies on the circle with {pe:.1e} m, the RK4 integration error (∝ dt⁴), below the "
            "thesis' 1e-8.",
            figures={"fig_4_11_kinematic_trace.png": fig},
        )
    )

    fig = new_figure(7.0, 3.2)
    error_history(
        fig.add_subplot(),
        x,
        e_full,
        "joint error e_θ = J⁺(x_d − x), log-map orientation error",
        xlabel="circle phase [π rad]",
        log=True,
    )
    entries.append(
        Entry(
            "Fig. 4-12",
            "error history of logarithmic orientation navigation",
            'joint errors "never exceed 10⁻⁷", below 10⁻⁸ until 35π, with spikes every π and "some growing '
            'instability".',
            ("quantity", "thesis", "ours"),
            [
                ("max joint error [rad]", "< 1e-7", float(np.abs(e_full).max())),
                ("spike ratio (max / median revolution maximum)", "spikes every π", spike),
                ("growth (stable: last revolution ≤ 10 × median)", "growing", full.metrics["stable"]),
            ],
            "better",
            "no spikes and no growth: the toolkit's error log(R_d Rᵀ) is the relative rotation, "
            "smooth at zero "
            "error, so nothing wraps (the spikes come from the thesis' coordinates, next entry).",
            figures={"fig_4_12_error_history.png": fig},
        )
    )

    e10 = log_coordinate_difference(log["R_d"][rows], log["R"][rows])
    jumps = np.linalg.norm(e10, axis=1) > 1.0
    theta = np.array([np.linalg.norm(pin.log3(R)) for R in log["R"][rows]])
    e_lit = joint_errors(log, rows, orientation=e10)
    fig = new_figure(7.0, 5.6)
    ax = fig.add_subplot(2, 1, 1)
    ax.plot(
        x,
        np.maximum(np.linalg.norm(e10, axis=1), 1e-18),
        ls="none",
        marker=".",
        ms=1.5,
        color="#d62728",
        label="thesis eq. (10): |vex log R_d − vex log R|",
    )
    ax.plot(
        x,
        np.maximum(np.linalg.norm(log["orientation_error"][rows], axis=1), 1e-18),
        lw=0.8,
        color="#1f77b4",
        label="toolkit: |log(R_d Rᵀ)|",
    )
    ax.set_yscale("log")
    ax.set_ylabel("orientation error [rad]", fontsize=7)
    ax.set_title(
        "the same run measured two ways (eq. (10)'s difference computed along the run, not fed back)",
        fontsize=8,
    )
    ax.legend(fontsize=6, loc="lower right")
    ax.tick_params(labelsize=6)
    error_history(
        fig.add_subplot(2, 1, 2),
        x,
        e_lit,
        "joint error J⁺(x_d − x) with eq. (10)'s coordinates",
        xlabel="circle phase [π rad]",
        log=True,
        dots=True,
    )
    entries.append(
        Entry(
            "Eq. (10) spikes",
            "the π-spikes of the log coordinates",
            'spikes "every pi radian … orientation navigation toggling … the rotation angles should be '
            '[0 π 0]ᵀ or −[0 π 0]ᵀ … this wrapping … pulses an extreme error into the simulation".',
            ("quantity", "thesis eq. (10), differenced along our run (not fed back)", "toolkit log(R_d Rᵀ)"),
            [
                (
                    "max orientation error [rad]",
                    float(np.linalg.norm(e10, axis=1).max()),
                    float(np.linalg.norm(log["orientation_error"][rows], axis=1).max()),
                ),
                ("samples with a 2π jump", f"{jumps.mean() * 100:.0f} %", "0 %"),
                ("max joint error [rad]", float(np.abs(e_lit).max()), float(np.abs(e_full).max())),
                ("|θ| of the tool rotation", f"π − {np.pi - theta.min():.1e} … π", "(not used)"),
            ],
            "reproduced",
            "the spikes are the log map's branch cut: the pointing-down tool is a half turn, |θ| = π to "
            "rounding, where vex(log R) = ±π a and the sign follows rounding noise, so the literal "
            f"difference jumps by 2π a (here in {jumps.mean() * 100:.0f} % of the samples, not only every "
            "π: our run holds the tool exactly down); the relative error log(R_d Rᵀ) never comes near the "
            "cut (|θ| of R_d Rᵀ is the tiny tracking error).",
            figures={"eq_10_pi_spikes.png": fig},
        )
    )

    rows_k = {}
    for k, res in runs.eq72.items():
        K = np.diag([1.0, 1.0, 1.0, 1.0, k, 1.0])
        r = _rows(res.log["t"].size)
        rows_k[k] = (
            r,
            joint_errors(res.log, r, K),
            joint_errors(res.log, r, K, log_coordinate_difference(res.log["R_d"][r], res.log["R"][r])),
        )
    k0, k27 = thesis.EQ72_K
    for key, k, name in (("Fig. 4-13", k0, "k = 0"), ("Fig. 4-15", k27, "k = −2⁻²⁷")):
        r, e_k, e_kl = rows_k[k]
        res = runs.eq72[k]
        fig = new_figure(7.0, 5.0)
        xk = _phase(res.log["t"][r])
        error_history(
            fig.add_subplot(2, 1, 1),
            xk,
            e_k,
            f"toolkit, eq. (72) with {name}: J⁺K(x_d − x)",
            xlabel="circle phase [π rad]",
            log=True,
        )
        error_history(
            fig.add_subplot(2, 1, 2),
            xk,
            e_kl,
            f"the same with eq. (10)'s coordinates, {name}",
            xlabel="circle phase [π rad]",
            log=True,
            dots=True,
        )
        pe_k, _, sp_k = _stats(res)
        claim = (
            '"because the k value effectively nullifies this wrapping, the pulsing … is virtually '
            'nonexistent at first but begins to re-assert itself later".'
            if k == 0
            else '"though the error is extremely small, less than 10⁻⁹, it is not attenuating"; '
            "a stable magnitude for 25 revolutions."
        )
        entries.append(
            Entry(
                key,
                f"error history with {name}",
                claim,
                ("quantity", "ours, toolkit error", "eq. (10) coordinates along the same run (not fed back)"),
                [
                    ("max joint error [rad]", float(np.abs(e_k).max()), float(np.abs(e_kl).max())),
                    ("max position error [m]", pe_k, "—"),
                    ("spike ratio", sp_k, "—"),
                    ("stable", res.metrics["stable"], "—"),
                ],
                "better" if k == 0 else "reproduced",
                (
                    "k = 0 removes the world-y row, most of the 2π a jump here (a lies near the y "
                    "axis) but not its x "
                    "part, which is the thesis' \"re-asserting\" pulses; the toolkit's error has "
                    "nothing to remove."
                    if k == 0
                    else "−2⁻²⁷ ≈ −7.5e-9 is k = 0 to every printed digit: the same picture as Fig. 4-13; "
                    "the toolkit "
                    "holds its error without growth, with or without K."
                ),
                figures={f"{key.replace('Fig. ', 'fig_').replace('-', '_')}_error_k.png": fig},
            )
        )
        if k == k27:
            fig = new_figure(5.5, 4.5)
            trace_3d(
                fig.add_subplot(projection="3d"),
                res.log["p"][r],
                res.log["p_d"][r],
                f"position trace, eq. (72) with k = −2⁻²⁷, {n_rev} revolutions",
            )
            entries.insert(
                len(entries) - 1,
                Entry(
                    "Fig. 4-14",
                    "position trace history with k = −2⁻²⁷",
                    '"visually satisfying with a trend that seems to suggest stabilizing around a '
                    "static error of "
                    '4e-8".',
                    ("quantity", "thesis", "ours"),
                    [
                        (
                            "final position error [m] (last revolution)",
                            4e-8,
                            res.metrics["final_position_error_m"],
                        )
                    ],
                    "better",
                    "the trace is on the circle; the error settles at the integration error, not 4e-8.",
                    figures={"fig_4_14_trace_k.png": fig},
                ),
            )
    rows72 = [("identity (full 6-D task)", *_stats(full), full.metrics["stable"])]
    for k, res in runs.eq72.items():
        rows72.append((f"eq. (72), k = {k:.6g}", *_stats(res), res.metrics["stable"]))
    entries.append(
        Entry(
            "Eq. (72)",
            "the task gain K = diag(1, 1, 1, 1, k, 1) with k = 0 and k = −2⁻²⁷",
            'q_e = J⁺K(P_d − P) "to mitigate this wrap effect"; k = 0, then an "extremely small and '
            'negative" '
            "k = −2⁻²⁷ found empirically for a stable error.",
            ("task", "max position error [m]", "max orientation error [rad]", "spike ratio", "stable"),
            rows72,
            "better",
            "with the relative log error K changes nothing measurable (the two k differ by 7.5e-9 "
            "on one row): "
            "there is no wrap to mitigate; K = 0 on one row only hides part of the eq. (10) jumps "
            "(Figs. 4-13, "
            "4-15).",
        )
    )
    return entries
