"""The entries of the closed-loop figures (Figs. 4-3…4-10, 4-16).

Every entry sets, for each controller × parameter set, our numbers beside the thesis' claim and
draws our figure the thesis' way: Cartesian traces in mm (desired red, actual blue), joint error
histories one line per joint, Fig. 4-6's per-joint weight sums, Fig. 4-16's offset traces.
The runs come from :mod:`control.experiments.reproduction.closed_loop`.  Units: SI, mm in the
traces.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from control.experiments.reproduction.closed_loop import RunKey, error_window
from control.experiments.reproduction.entry import Entry
from control.experiments.reproduction.figures import error_history, new_figure, trace_3d, trace_xyz
from control.experiments.reproduction.weights import SUBNETS, subnet_layout, weight_groups
from control.sim.simulation import SimResult

__all__ = ["Runs", "closed_loop_entries", "layout_entry", "run_grid", "subsample"]

#: The runs of a reproduction: (case, controller, params) → result or error message.
Runs = dict[RunKey, SimResult | str]


def _combos(runs: Runs, case: str) -> list[tuple[str, str, SimResult | str]]:
    return [(c, p, r) for (k, c, p), r in runs.items() if k == case]


def _label(c: str, p: str) -> str:
    return f"{c}, params={p}"


def run_grid(
    case: str,
    runs: Runs,
    draw: Callable[[Any, SimResult, str], None],
    *,
    rows: int = 1,
    projection: str | None = None,
    size: tuple[float, float] = (3.6, 3.0),
) -> Any:
    """One column per controller × params, ``rows`` panels each: ``draw(ax, result, title)``
    (``draw`` gets a list of axes when ``rows > 1``)."""
    combos = _combos(runs, case)
    fig = new_figure(size[0] * len(combos), size[1] * rows)
    for j, (c, p, r) in enumerate(combos):
        axes = [
            fig.add_subplot(
                rows, len(combos), j + 1 + i * len(combos), projection=projection if i == 0 else None
            )
            for i in range(rows)
        ]
        if isinstance(r, str):
            axes[0].text(
                0.5,
                0.5,
                f"{_label(c, p)}\nfailed:\n{r[:80]}",
                ha="center",
                va="center",
                fontsize=7,
                transform=axes[0].transAxes,
            )
            continue
        draw(axes if rows > 1 else axes[0], r, _label(c, p))
    return fig


def subsample(t: np.ndarray, n: int = 2500) -> slice:
    """A slice of the rows of a log with times ``t`` (N,) keeping about ``n`` of them (for drawing)."""
    return slice(None, None, max(1, t.size // n))


def _trace(ax: Any, r: SimResult, title: str) -> None:
    s = subsample(r.log["t"])
    trace_3d(ax, r.log["tool_pos"][s], r.log["tool_pos_d"][s], title)


def _errors(ax: Any, r: SimResult, title: str) -> None:
    s = subsample(r.log["t"])
    error_history(ax, r.log["t"][s], r.log["e"][s], title)


def _final_window(r: SimResult) -> tuple[float, float]:
    T = float(r.log["t"][-1])
    return 0.75 * T, T + 1.0


def _error_rows(runs: Runs, case: str) -> list[tuple[Any, ...]]:
    out: list[tuple[Any, ...]] = []
    for c, p, r in _combos(runs, case):
        if isinstance(r, str):
            out.append((c, p, "failed", "—", "—", "—", r[:60]))
            continue
        first = error_window(r, 0.0, 1.0)
        final = error_window(r, *_final_window(r))
        out.append(
            (
                c,
                p,
                first,
                final,
                float(r.metrics["final_position_error_m"]),
                bool(r.metrics["stable"]),
                int(r.metrics.get("saturation_episodes", 0)),
            )
        )
    return out


ERROR_COLUMNS = (
    "controller",
    "params",
    "max |e| first 1 s [rad]",
    "max |e| last quarter [rad]",
    "final position error [m]",
    "stable",
    "saturation episodes",
)


def _verdict(rows: list[tuple[Any, ...]], threshold: float, what: str) -> tuple[str, str]:
    """(verdict, why) from the ``_error_rows``: every run stable with its final error below
    ``threshold`` → reproduced (better if 10× below); the runs that are not, named."""
    good = [r for r in rows if isinstance(r[3], float) and r[5] and r[3] < threshold]
    bad = [r for r in rows if r not in good]
    if not bad:
        best = max(r[3] for r in good)
        if best < 0.1 * threshold:
            return (
                "better",
                f"every run ends below {best:.1e} rad, {threshold / best:.0f}× under the thesis' {what}.",
            )
        return "reproduced", f"every run ends below the thesis' {what} ({best:.1e} rad at most)."
    names = "; ".join(
        f"{r[0]} with params={r[1]}: "
        + (f"{r[3]:.1e} rad" if isinstance(r[3], float) else "failed")
        + (f" ({r[6]} saturation episodes)" if isinstance(r[6], int) and r[6] else "")
        for r in bad
    )
    fine = "; ".join(f"{r[0]} with params={r[1]} reaches it ({r[3]:.1e} rad)" for r in good)
    return "differs", f"not every run reaches the thesis' {what}: {names}" + (f"; {fine}." if fine else ".")


def _saturation_note(rows: list[tuple[Any, ...]]) -> str:
    sat = [r for r in rows if isinstance(r[6], int) and r[6] > 0]
    if not sat:
        return ""
    return (
        "Saturation episodes are periods at a joint's effort limit. With params=thesis the wrist is "
        "heavier (Table 3-2's centres with KUKA's masses: 2.02 N·m of gravity on arm joint 4 with the wrist "
        "horizontal, eq. (66)'s entry, against its 2 N·m effort limit; KUKA's centres give 1.33 N·m), so "
        "the wrist has little or no torque left for the motion — a limit the thesis' simulation does not "
        "mention."
    )


def _circle_entries(runs: Runs, case: str, keys: tuple[str, str], diameter: str) -> list[Entry]:
    rows = _error_rows(runs, case)
    verdict, why = _verdict(rows, 1e-4, "final error of 1e-4")
    entries = []
    if case == "circle20":
        entries.append(
            Entry(
                keys[0],
                f"{diameter} Cartesian trace history",
                '"the end-effector in blue stabilizes along the desired circle path in red very '
                'well" (axes in '
                "2 mm steps).",
                ("controller", "params", "final position error [m]", "stable"),
                [(r[0], r[1], r[4], r[5]) for r in rows],
                verdict,
                why,
                figures={"fig_4_3_trace.png": run_grid(case, runs, _trace, projection="3d")},
            )
        )
        entries.append(
            Entry(
                keys[1],
                "error state history",
                'joint error "begins at something less than .005 and attenuates to something much less than '
                '.0001", disturbed once a revolution near the workspace limit.',
                ERROR_COLUMNS,
                rows,
                verdict,
                why,
                figures={"fig_4_4_errors.png": run_grid(case, runs, _errors)},
                notes=_saturation_note(rows),
            )
        )
        return entries

    def both(axes: list[Any], r: SimResult, title: str) -> None:
        _trace(axes[0], r, title)
        _errors(axes[1], r, "joint error")

    name = f"fig_{keys[0][5:].replace('-', '_')}_trace_errors.png"
    claim = (
        'a 90 mm circle, faster, weights "purposely perturbed": errors emerge and the controller '
        "corrects them (gains chosen empirically)."
        if case == "circle90"
        else '"magnitudes greater than the line trace … it was simply not possible for the controller to '
        'maintain stability with a static network".'
    )
    entries.append(
        Entry(
            keys[0],
            f"{diameter} circle tracing: (a) xyz position, (b) joint state error",
            claim,
            ERROR_COLUMNS,
            rows,
            verdict,
            why,
            figures={name: run_grid(case, runs, both, rows=2, projection="3d")},
            notes=_saturation_note(rows),
        )
    )
    return entries


def _weights_entry(runs: Runs) -> Entry:
    combos = _combos(runs, "circle90")
    fig = new_figure(3.0 * len(SUBNETS), 2.4 * max(1, len(combos)))
    rows: list[tuple[Any, ...]] = []
    for i, (c, p, r) in enumerate(combos):
        groups = (
            None
            if isinstance(r, str)
            else weight_groups(r.log["weights"], r.log["e"].shape[1], subnet_layout(c, "yaw", p))
        )
        if groups is None or isinstance(r, str):
            ax = fig.add_subplot(len(combos), 1, i + 1)
            ax.text(
                0.5,
                0.5,
                f"{_label(c, p)}: " + (r[:80] if isinstance(r, str) else "no per-subnet weights logged"),
                ha="center",
                va="center",
                fontsize=7,
                transform=ax.transAxes,
            )
            ax.set_axis_off()
            rows.append((c, p, "—", "—", "—"))
            continue
        t_w = r.log["t_w"] if "t_w" in r.log else np.arange(r.log["weights"].shape[0])
        for j, name in enumerate(SUBNETS):
            ax = fig.add_subplot(len(combos), len(SUBNETS), i * len(SUBNETS) + j + 1)
            error_history(
                ax, t_w, groups[name], f"({'abcd'[j]}) {name}, {_label(c, p)}", ylabel="Σ weights per joint"
            )
        w = r.log["weights"]
        scale = max(float(np.linalg.norm(w[0])), 1e-300)
        total = float(np.linalg.norm(w[-1] - w[0])) / scale
        half = w[w.shape[0] // 2 :]
        late = float(np.linalg.norm(half[-1] - half[0])) / scale
        rows.append((c, p, total, late, bool(r.metrics["stable"])))
    settled = [r for r in rows if isinstance(r[2], float) and r[4] and r[3] <= 0.5 * r[2]]
    verdict = "reproduced" if settled and len(settled) == len(rows) else "differs"
    why = (
        "the perturbed weights move and settle (the second half of the run changes them less than half as "
        "much as the whole run) in every run; as in the thesis they need not reach the true values."
        if verdict == "reproduced"
        else "not every run's weights settle: "
        + ", ".join(
            f"{r[0]}/{r[1]}" + (" (the run went unstable)" if r[4] is False else "")
            for r in rows
            if r not in settled
        )
        + (
            f"; {', '.join(f'{r[0]}/{r[1]}' for r in settled)} settle (the second half changes them less "
            "than half as much as the whole run)"
            if settled
            else ""
        )
        + "."
    )
    return Entry(
        "Fig. 4-6",
        "basis weights: (a) friction, (b) gravity, (c) inertia, (d) Coriolis",
        'each weight matrix "condensed into six values representing the six joints", evolving from their '
        'perturbed values as the controller "corrects and guides these values".',
        ("controller", "params", "|Δw| / |w₀| over the run", "|Δw| / |w₀| over the second half", "stable"),
        rows,
        verdict,
        why,
        figures={"fig_4_6_weights.png": fig},
        notes=(
            "`thesis-fln` keeps one weight matrix per subnet, each summed over its basis rows per joint as "
            "the thesis did. For the regressor law (`adaptive`) the inertia, Coriolis and gravity subnets "
            "share one physical parameter vector: panel (c) sums each body's inertia entries, (d) is the "
            "same weights (shared), (b) each body's mass and first moments, (a) each joint's viscous + "
            "Coulomb weights. Joint 1 is the platform's yaw."
        ),
    )


def _line_entry(runs: Runs) -> Entry:
    def both(axes: list[Any], r: SimResult, title: str) -> None:
        s = subsample(r.log["t"])
        trace_xyz(axes[0], r.log["t"][s], r.log["tool_pos"][s], r.log["tool_pos_d"][s], title)
        _errors(axes[1], r, "joint error")

    rows: list[tuple[Any, ...]] = []
    for case, weights in (("line300-nominal", "ideal"), ("line300", "50 % error")):
        for c, p, r in _combos(runs, case):
            if isinstance(r, str):
                rows.append((c, p, weights, "failed", "—", "—", "—"))
                continue
            yz = float(np.abs(r.log["tool_pos_d"][:, 1:] - r.log["tool_pos"][:, 1:]).max())
            travel = float(np.abs(r.log["tool_pos_d"][-1, 0] - r.log["tool_pos_d"][0, 0]))
            final = error_window(r, *_final_window(r))
            rows.append((c, p, weights, travel, yz, final, bool(r.metrics["stable"])))

    def worst(weights: str) -> float:
        return max((r[4] for r in rows if r[2] == weights and isinstance(r[4], float)), default=float("nan"))

    stable = all(r[6] is True for r in rows)
    ideal, perturbed = worst("ideal"), worst("50 % error")
    if stable and ideal < 1e-6:
        verdict = "reproduced"
        why = (f"with ideal initial weights y and z stay within {ideal:.1e} m of the line (the thesis: "
               f"0.14 µm); with 50 % parameter error (the scenario's default) {perturbed:.1e} m while the "
               "weights learn.")  # fmt: skip
    elif stable:
        verdict = "differs"
        why = (f"every run is stable and x travels the line, but y and z leave it by up to {ideal:.1e} m "
               f"with ideal initial weights ({perturbed:.1e} m with 50 % error), not 0.14 µm: our plant "
               "has the joints' friction and effort limits, the controller learns.")  # fmt: skip
    else:
        verdict, why = "differs", "not every run follows the line: " + ", ".join(
            f"{r[0]}/{r[1]} ({r[2]})" for r in rows if r[6] is not True) + "."  # fmt: skip
    return Entry(
        "Fig. 4-9",
        "line tracing: (a) xyz position, (b) joint state error",
        'x moves almost 300 mm, "extremely little motion … on any other axis": y and z errors about '
        "0.14 µm; the error does not converge as closely as expected and diverges in the final second near "
        "the workspace limit.",
        (
            "controller",
            "params",
            "initial weights",
            "x travel [m]",
            "max y, z error [m]",
            "max |e| last quarter [rad]",
            "stable",
        ),
        rows,
        verdict,
        why,
        figures={"fig_4_9_line.png": run_grid("line300", runs, both, rows=2)},
    )


def layout_entry() -> Entry:
    """Figs. 4-7, 4-8: the Simulink layouts (block diagrams, nothing to measure)."""
    return Entry(
        "Figs. 4-7, 4-8",
        "line tracing Simulink layout, condensed control layout",
        "block diagrams: trajectory → joint-space translator (kinematics, Jacobian) → control block → "
        "five-joint dynamics and integrators.",
        (),
        [],
        "reproduced",
        "the same signal path in code: a Cartesian reference (control.core.trajectories) → JacobianGuidance "
        "(eqs. (13), (21), (22)) → the controller (τ = Ŵᵀφ + K_v r) → the plant, in "
        "control.sim.simulation.simulate; there is no number to compare.",
    )


def _frantic_entry(runs: Runs) -> Entry:
    def draw(ax: Any, r: SimResult, title: str) -> None:
        s = subsample(r.log["t"])
        error_history(ax, r.log["t"][s], r.log["e"][s], title, offset=0.2, ylabel="joint error + 0.2 k [rad]")

    rows: list[tuple[Any, ...]] = []
    for c, p, r in _combos(runs, "frantic"):
        if isinstance(r, str):
            rows.append((c, p, "failed", "—", "—", r[:50]))
            continue
        e = r.log["e"]
        rows.append((c, p, float(np.abs(e).max()), float(np.sqrt(np.mean(e**2))), bool(r.metrics["stable"]),
                     int(r.metrics.get("saturation_episodes", 0))))  # fmt: skip
    unstable = [f"{r[0]} with params={r[1]}" + (f" ({r[5]} saturation episodes)" if isinstance(r[5], int)
                                                 else "") for r in rows if r[4] is not True]  # fmt: skip
    stable = [f"{r[0]}/{r[1]}" for r in rows if r[4] is True]
    peaks = [r[2] for r in rows if r[4] is True]
    why = (
        "ours is a simulation of the excitation, not the hardware's data: "
        + (f"{', '.join(stable)} stay stable as the robot did (max |e| {min(peaks):.1e}…{max(peaks):.1e} "
           "rad, against the thesis' 0.2 rad trace offsets)" if stable else "no run stays stable")
        + (f"; not {', '.join(unstable)} (the wrist's effort limit, see Fig. 4-4)" if unstable else "")
        + "; the hardware's shudder (friction the model lacks) is beyond a simulation with the model's own "
        "friction law."
    )  # fmt: skip
    return Entry(
        "Fig. 4-16",
        "adaptive demo error state history, traces offset",
        'the only hardware data: error traces offset by 0.2, "admittedly disappointing", yet "the '
        'manipulator never goes unstable"; it "stumbled and shuddered" (unmodelled friction).',
        ("controller", "params", "max |e| [rad]", "rms e [rad]", "stable", "saturation episodes"),
        rows,
        "differs",
        why,
        figures={"fig_4_16_frantic.png": run_grid("frantic", runs, draw, size=(3.6, 3.4))},
    )


def closed_loop_entries(runs: Runs, cases: Sequence[str] | None = None) -> dict[str, list[Entry]]:
    """The entries of each case run (``circle20`` → Figs. 4-3, 4-4; ``circle90`` → 4-5, 4-6;
    ``line300`` → 4-9; ``flatcircle`` → 4-10; ``frantic`` → 4-16), by case."""
    have = {k for k, _, _ in runs}
    out: dict[str, list[Entry]] = {}
    if "circle20" in have:
        out["circle20"] = _circle_entries(runs, "circle20", ("Fig. 4-3", "Fig. 4-4"), "20 mm")
    if "circle90" in have:
        out["circle90"] = [
            *_circle_entries(runs, "circle90", ("Fig. 4-5", ""), "90 mm"),
            _weights_entry(runs),
        ]
    if "line300" in have or "line300-nominal" in have:
        out["line300"] = [_line_entry(runs)]
    if "flatcircle" in have:
        out["flatcircle"] = _circle_entries(runs, "flatcircle", ("Fig. 4-10", ""), "flat")
    if "frantic" in have:
        out["frantic"] = [_frantic_entry(runs)]
    return out
