"""Drawing helpers of the reproduction figures (matplotlib, no display, nothing written).

The figures follow the thesis' drawings: Cartesian traces in millimetres (desired red, actual
blue), joint error histories one line per joint, error traces offset per joint (Fig. 4-16).  A
figure is returned to the caller, who saves it (the ``youbot reproduce`` command).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["JOINT_COLORS", "error_history", "new_figure", "trace_3d", "trace_xyz"]

#: One colour per joint, base to wrist (as the thesis' legends: "from base to wrist").
JOINT_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")


def new_figure(width: float, height: float) -> Any:
    """A matplotlib ``Figure`` of width × height [inch] on the Agg canvas (no display needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def trace_3d(ax: Any, p: np.ndarray, p_d: np.ndarray, title: str) -> None:
    """The Cartesian trace of the tool, actual ``p`` (blue) over desired ``p_d`` (red), both
    (N, 3) [m], drawn in millimetres on a 3-D axes (the thesis' Figs. 4-3, 4-5a, 4-11, 4-14)."""
    a, d = 1e3 * np.asarray(p), 1e3 * np.asarray(p_d)
    ax.plot(d[:, 0], d[:, 1], d[:, 2], color="red", lw=1.6, label="desired")
    ax.plot(a[:, 0], a[:, 1], a[:, 2], color="blue", lw=0.8, label="actual")
    from matplotlib.ticker import ScalarFormatter

    for k, axis in enumerate((ax.xaxis, ax.yaxis, ax.zaxis)):
        axis.set_major_formatter(ScalarFormatter(useOffset=False))
        lo = min(float(np.nanmin(a[:, k])), float(np.nanmin(d[:, k])))
        hi = max(float(np.nanmax(a[:, k])), float(np.nanmax(d[:, k])))
        if hi - lo < 4.0:  # at least the thesis' 2 mm grid steps either side
            mid = 0.5 * (lo + hi)
            (ax.set_xlim, ax.set_ylim, ax.set_zlim)[k](mid - 2.0, mid + 2.0)
    ax.set_xlabel("x [mm]", fontsize=7)
    ax.set_ylabel("y [mm]", fontsize=7)
    ax.set_zlabel("z [mm]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=6, loc="upper left")


def trace_xyz(ax: Any, t: np.ndarray, p: np.ndarray, p_d: np.ndarray, title: str) -> None:
    """x, y, z of the tool against time, actual (solid) and desired (dashed) [mm] (Fig. 4-9a)."""
    for k, name in enumerate("xyz"):
        ax.plot(t, 1e3 * p_d[:, k], "--", color=JOINT_COLORS[k], lw=1.2)
        ax.plot(t, 1e3 * p[:, k], color=JOINT_COLORS[k], lw=0.8, label=name)
    ax.set_xlabel("t [s]", fontsize=7)
    ax.set_ylabel("position [mm]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=6, loc="upper right")


def error_history(
    ax: Any,
    x: np.ndarray,
    e: np.ndarray,
    title: str,
    *,
    names: Sequence[str] | None = None,
    offset: float = 0.0,
    xlabel: str = "t [s]",
    ylabel: str = "joint error [rad]",
    log: bool = False,
    dots: bool = False,
) -> None:
    """One line per joint of the error ``e`` (N, n) against ``x`` (N,) (Figs. 4-4, 4-5b, 4-12).

    Args:
        offset: trace k is drawn at ``e[:, k] + k · offset`` (Fig. 4-16: 0.2).
        log: plot ``|e|`` on a logarithmic axis (errors of 1e-12 … 1e-6).
        dots: one dot per sample instead of lines (for errors that jump between samples).
    """
    e = np.asarray(e)
    if names is None:  # the six-joint simulation's joint 1 is the platform's yaw
        names = [
            f"joint {k + 1}" + (" (yaw)" if k == 0 and e.shape[1] == 6 else "") for k in range(e.shape[1])
        ]
    for k in range(e.shape[1]):
        y = np.abs(e[:, k]) if log else e[:, k] + k * offset
        style = {"ls": "none", "marker": ".", "ms": 1.5} if dots else {"lw": 0.7}
        ax.plot(x, y, color=JOINT_COLORS[k % len(JOINT_COLORS)], label=names[k], **style)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel, fontsize=7)
    ax.set_ylabel(ylabel, fontsize=7)
    ax.tick_params(labelsize=6)
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=6, ncol=2, loc="upper right")
