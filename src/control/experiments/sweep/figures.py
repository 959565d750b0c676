"""The gain maps of a sweep's rows as PNG files (:func:`plot_maps`): the final joint error over
bandwidth × a second axis for each (gains, period), and the stable fraction against bandwidth.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from control.experiments.sweep.design import MAP_AXES
from control.experiments.sweep.report import (
    bandwidth_cells,
    default_map_axis,
    group_rows,
    stable_by_bandwidth,
    y_cells,
)
from youbot_model.exceptions import UnknownNameError
from youbot_model.files import atomic_path

__all__ = ["DPI", "GAIN_COLORS", "plot_maps"]


#: The figures' resolution [dots per inch].
DPI = 110
#: The colour of each gains' line in ``stable_fraction.png``.
GAIN_COLORS = {"inertia": "#1f77b4", "diagonal": "#d62728", "constant": "#ff7f0e"}


def _figure(w: float, h: float, left: float = 0.85, right: float = 0.25, top: float = 0.55,
            bottom: float = 0.55):  # fmt: skip
    """A figure of w × h inches with fixed margins [inch] (as :mod:`control.viz.plots`)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h)
    return fig


def _ms(period: float) -> str:
    return f"{period * 1e3:g}ms"


def plot_maps(rows: Sequence[Mapping[str, Any]], out_dir: str | Path,
              y_axis: str | None = None) -> list[Path]:  # fmt: skip
    """The gain maps of a sweep's rows, as PNG files in ``out_dir``:

    * ``error_map_<gains>_<period>ms.png`` for each (gains, period): the final joint error
      (log colour scale, shared by all maps) over bandwidth × ``y_axis`` (default
      :func:`default_map_axis`; one row when no other axis varies).  A cell with several runs
      (other axes varied) shows the worst final error of its stable runs; "×" marks a cell
      with an unstable run, grey a cell with no stable run.
    * ``stable_fraction.png``: the fraction of stable runs against bandwidth, one line per
      (gains, period).

    Returns:
        The files written.
    """
    from matplotlib.colors import LogNorm

    rows = list(rows)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not rows:
        return []
    y_axis = default_map_axis(rows) if y_axis is None else y_axis
    if y_axis is not None and y_axis not in MAP_AXES:
        raise UnknownNameError("map axis", y_axis, MAP_AXES)
    cells = bandwidth_cells([r["bandwidth_rad_s"] for r in rows])
    edges = cells.edges
    errs = [r["final_joint_error_rad"] for r in rows if r["stable"] and r["final_joint_error_rad"] > 0]
    lo, hi = (min(errs), max(errs)) if errs else (1e-6, 1.0)
    norm = LogNorm(vmin=lo, vmax=max(hi, lo * 10))
    y_index, y_labels = y_cells([r[y_axis] for r in rows], y_axis) if y_axis else (lambda v: 0, [""])
    written = []
    for (gains, period), group in group_rows(rows, "gains", "period_s").items():
        nx, ny = edges.size - 1, len(y_labels)
        val = np.full((ny, nx), np.nan)
        n_all, n_ok = np.zeros((ny, nx), int), np.zeros((ny, nx), int)
        for r in group:
            i = y_index(r[y_axis]) if y_axis else 0
            j = int(cells.cell_index(r["bandwidth_rad_s"]))
            n_all[i, j] += 1
            if r["stable"]:
                n_ok[i, j] += 1
                v = r["final_joint_error_rad"]
                val[i, j] = v if not np.isfinite(val[i, j]) else max(val[i, j], v)
        left = 0.55 + 0.075 * max(len(t) for t in y_labels)
        fig = _figure(8.0, 1.8 + 0.45 * max(ny, 2), left=left, right=1.3, top=0.75, bottom=0.55)
        ax = fig.add_subplot()
        yedges = np.arange(ny + 1) - 0.5
        grey = np.where((n_all > 0) & (n_ok == 0), 1.0, np.nan)
        ax.pcolormesh(edges, yedges, grey, cmap="Greys", vmin=0, vmax=4, shading="flat")
        mesh = ax.pcolormesh(edges, yedges, np.where(val > 0, val, np.nan), cmap="viridis", norm=norm,
                             shading="flat")  # fmt: skip
        for i, j in zip(*np.nonzero(n_ok < n_all), strict=True):
            ax.text(math.sqrt(edges[j] * edges[j + 1]), i, "×", ha="center", va="center", fontsize=9)
        ax.set_xscale("log")
        ax.set_xlim(edges[0], edges[-1])
        ax.set_yticks(range(ny))
        ax.set_yticklabels(y_labels)
        ax.set_ylabel(y_axis or "")
        ax.set_xlabel("bandwidth ω [rad/s]")
        shape = "K_v = k M̂(q)" if gains == "inertia" else "K_v = k diag M̂(q)"
        sc = ", ".join(sorted({f"{r['scenario']}/{r['plant']}" for r in group}))
        ax.set_title(f"{gains} gains ({shape}), T = {period * 1e3:g} ms, {sc}\nfinal joint error "
                     "(×: a run unstable; grey: no run stable)", fontsize=9)  # fmt: skip
        cb = fig.colorbar(mesh, ax=ax, pad=0.02, fraction=0.05)
        cb.set_label("final |q_d − q| [rad]", fontsize=8)
        path = out / f"error_map_{gains}_{_ms(period)}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=DPI)
        written.append(path)
    fig = _figure(8.0, 4.5, left=0.9, right=0.3, top=0.5, bottom=0.6)
    ax = fig.add_subplot()
    styles = ["-", "--", ":", "-."]
    periods = sorted({r["period_s"] for r in rows})
    for (gains, period), group in group_rows(rows, "gains", "period_s").items():
        c, frac, _ = stable_by_bandwidth(group, cells)
        color = GAIN_COLORS.get(gains, "k")
        ax.plot(c, frac, color=color, ls=styles[periods.index(period) % 4], marker="o", ms=3, lw=1.2,
                label=f"{gains}, T = {period * 1e3:g} ms")  # fmt: skip
    ax.set_xscale("log")
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("bandwidth ω [rad/s]")
    ax.set_ylabel("stable runs [fraction]")
    ax.set_title("stable fraction: inertia-shaped K_v = k M̂(q) against joint-by-joint k diag M̂",
                 fontsize=9)  # fmt: skip
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    path = out / "stable_fraction.png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=DPI)
    written.append(path)
    return written
