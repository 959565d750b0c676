"""Thesis-style figures of a simulation log (matplotlib, Agg; PNG and optionally SVG).

::

    from control.viz.plots import plot_log
    files = plot_log("out/demo/log.npz", "out/demo/plots", formats=("png", "svg"))

One figure per file (only those the log has the fields for), each written atomically (a
temporary file in the same folder, then ``os.replace``: an interrupted write leaves the previous
file as it was, never half a figure):

=====================  ===================================================================
file                   what (world frame; positions in mm as in the thesis, else SI)
=====================  ===================================================================
``tool_path_3d``       the tool path against the desired one in 3-D (thesis Fig. 4-3)
``tool_path_xyz``      x, y, z of both against time, and the position error (Fig. 4-5a)
``joint_error``        |q_d − q| per joint on a log scale (Figs. 4-4, 4-5b); for kinematic logs
                       the position and orientation error norms
``weights``            the adaptive weights per subnet (Fig. 4-6), see below
``subnet_torques``     the torque of each subnet (inertia, Coriolis, gravity, friction,
                       feedback) per joint
``torques``            each joint's torque against its ±effort limit
``summary``            one sheet with the main panels and the run's numbers
=====================  ===================================================================

Weights (``weights``): the log's weight vector is ``[π (10 per body, Pinocchio's order
m, mc_x, mc_y, mc_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz); d_1..d_nv; f_1..f_nv]`` for the shared
structure, with three copies of π (inertia, Coriolis, gravity subnets) for ``"subnets"``.  The
inertial parameters are grouped by kind — mass, first moment m·c, rotational inertia — and shown
per body as the relative error against the true (plant) parameters of the log's model variant,
``‖π̂_g − π_g‖ / max(‖π_g‖, floor_g)`` with the floors 0.05 kg, 2e-3 kg·m, 2e-5 kg·m² (those of
:func:`control.core.gains.parameter_scales`); the friction weights d̂ [N·m·s/rad] and f̂ [N·m] are shown
as they are, the true values dashed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from control.sim.logs import Log, load_log
from youbot_model import dynamics
from youbot_model.exceptions import LogError, OptionError, UnknownNameError
from youbot_model.files import atomic_path

if TYPE_CHECKING:  # matplotlib is imported when a figure is made (``youbot`` starts faster)
    from matplotlib.figure import Figure

__all__ = ["FIGURES", "plot_log"]

FIGURES = ("tool_path_3d", "tool_path_xyz", "joint_error", "weights", "subnet_torques", "torques", "summary")
FORMATS = ("png", "svg", "pdf")
ACTUAL, DESIRED = "#1f77b4", "#d62728"
SUBNETS = ("inertia", "coriolis", "gravity", "friction", "feedback")
#: (label, parameter columns within a body's 10, floor of the relative error's denominator)
KINDS = (("mass m", [0], 0.05, "kg"), ("first moment m·c", [1, 2, 3], 2e-3, "kg·m"),
         ("rotational inertia I", [4, 5, 6, 7, 8, 9], 2e-5, "kg·m²"))  # fmt: skip
MAX_POINTS = 3000
DPI = 110


def plot_log(log_or_path: object, out_dir: str | Path, formats: Sequence[str] = ("png",),
             figures: Sequence[str] = FIGURES) -> list[Path]:  # fmt: skip
    """Write the figures of a log (module docstring) into ``out_dir``.

    Args:
        log_or_path: anything :func:`control.sim.logs.load_log` reads (a ``log.npz``, its folder,
            a result, a dict of arrays).
        out_dir: folder for the files (created).
        formats: any of ``"png"``, ``"svg"``, ``"pdf"``.
        figures: which of :data:`FIGURES` (default all; those the log has no fields for are
            left out).

    Returns:
        The files written, in :data:`FIGURES` order (each figure in each format).

    Raises:
        LogError: the log lacks ``t`` and ``q`` (the minimum) or is malformed, its first joint
            positions are not finite, or it has the fields of none of ``figures``.
        OptionError: an unknown format.
        UnknownNameError: an unknown figure.
    """
    formats = tuple(formats)
    for f in formats:
        if f not in FORMATS:
            raise OptionError(f"format: expected one of {', '.join(FORMATS)}, got {f!r}")
    if not formats:
        raise OptionError("formats: give at least one of " + ", ".join(FORMATS))
    for f in figures:
        if f not in FIGURES:
            raise UnknownNameError("figure", f, FIGURES)
    log = load_log(log_or_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    m = log.finite_samples("q")
    if m == 0:
        raise LogError(f"no figure to draw: the first sample (t = {float(log.t[0])!r} s) already holds a "
                       "non-finite time or joint position", log.path, "q")  # fmt: skip
    written: list[Path] = []
    for name in FIGURES:
        if name not in figures:
            continue
        fig = _BUILDERS[name](log, m)
        if fig is None:
            continue
        _lean(fig)
        for fmt in formats:
            path = out / f"{name}.{fmt}"
            with atomic_path(path) as tmp:  # a temporary file beside it, then os.replace
                fig.savefig(tmp, dpi=DPI, format=fmt)
            written.append(path)
    if not written:
        raise LogError(f"no figure to draw: this {log.kind} log lacks the fields of {', '.join(figures)} "
                       f"(it holds: {', '.join(sorted(log.arrays))})", log.path)  # fmt: skip
    return written


# ------------------------------------------------------------------------- helpers


def _figure(w: float, h: float, left: float = 0.85, right: float = 0.25, top: float = 0.55,
            bottom: float = 0.55, wspace: float = 0.3, hspace: float = 0.35) -> Figure:  # fmt: skip
    """A figure of w × h inches with fixed margins [inch] (a fixed layout: matplotlib's
    constrained layout would draw every figure twice)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h,
                        wspace=wspace, hspace=hspace)  # fmt: skip
    return fig


def _pick(n: int, limit: int = MAX_POINTS) -> np.ndarray:
    """Indices of at most ``limit`` evenly spread samples of ``n`` (first and last kept)."""
    if n <= limit:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, limit).round().astype(int))


def _envelope(t: np.ndarray, y: np.ndarray, limit: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) reduced to at most ``limit`` buckets, keeping each bucket's maximum (y (n,) or
    (n, k)): peaks survive the decimation, which matters on a log scale."""
    n = t.size
    if n <= limit:
        return t, y
    edges = np.linspace(0, n, limit + 1).astype(int)
    tt = t[edges[:-1]]
    yy = np.maximum.reduceat(y, edges[:-1], axis=0)
    return tt, yy


def _lean(fig: Figure) -> Figure:
    """No minor ticks on log axes (the decades stay labelled, the grid is on them): a log axis
    otherwise carries ~8 minor ticks per decade, and tick layout is most of the drawing time."""
    from matplotlib.ticker import NullLocator

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() == "log":
                axis.set_minor_locator(NullLocator())
    return fig


def _positive(y: np.ndarray, floor: float = 1e-14) -> np.ndarray:
    return np.where(np.isfinite(y), np.maximum(y, floor), np.nan)


def _joint_labels(log: Log) -> list[str]:
    return [n.replace("arm_joint_", "joint ") for n in log.joint_names]


def _colors(n: int) -> list:
    import matplotlib as mpl

    cmap = mpl.colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def _has_paths(log: Log, m: int) -> bool:
    """The log has both tool paths, each with a finite point among its first ``m`` samples."""
    return all(k in log and np.isfinite(log[k][:m]).all(axis=1).any() for k in ("tool_pos", "tool_pos_d"))


# ------------------------------------------------------------------------- panels


def _path3d_panel(ax, log: Log, m: int) -> None:
    p, pd = log["tool_pos"][:m] * 1e3, log["tool_pos_d"][:m] * 1e3
    i = _pick(m)
    ax.plot(*pd[i].T, color=DESIRED, lw=1.2, ls="--", label="desired")
    ax.plot(*p[i].T, color=ACTUAL, lw=0.9, label="actual")
    ax.scatter(*p[0], color="k", s=12, label="start")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    ax.legend(loc="upper left", fontsize=8)
    lo, hi = np.nanmin(np.vstack((p, pd)), axis=0), np.nanmax(np.vstack((p, pd)), axis=0)
    c, r = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 1.0)
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)


def _position_error_panel(ax, log: Log, m: int) -> None:
    t = log.t[:m]
    err = np.linalg.norm(log["tool_pos_d"][:m] - log["tool_pos"][:m], axis=1) * 1e3
    tt, ee = _envelope(t, err)
    ax.semilogy(tt, _positive(ee), color="k", lw=0.9)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("‖p_d − p‖ [mm]")
    ax.grid(True, which="major", alpha=0.3)


def _joint_error_panel(ax, log: Log, m: int) -> bool:
    t = log.t[:m]
    if "e" in log:
        tt, ee = _envelope(t, np.abs(log["e"][:m]))
        for k, (lab, col) in enumerate(zip(_joint_labels(log), _colors(log.nv), strict=True)):
            ax.semilogy(tt, _positive(ee[:, k]), color=col, lw=0.8, label=lab)
        ax.set_ylabel("joint error |q_d − q| [rad]")
        ax.legend(fontsize=7, ncol=2, loc="upper right")
    elif "position_error" in log:
        tt, pe = _envelope(t, np.linalg.norm(log["position_error"][:m], axis=1))
        ax.semilogy(tt, _positive(pe), color=ACTUAL, lw=0.9, label="position ‖p_d − p‖ [m]")
        if "orientation_error" in log:
            tt, oe = _envelope(t, np.linalg.norm(log["orientation_error"][:m], axis=1))
            ax.semilogy(tt, _positive(oe), color=DESIRED, lw=0.9, label="orientation ‖log(R_d Rᵀ)‖ [rad]")
        ax.set_ylabel("task error [m] / [rad]")
        ax.legend(fontsize=7, loc="upper right")
    else:
        return False
    ax.set_xlabel("time [s]")
    ax.grid(True, which="major", alpha=0.3)
    return True


def _torque_ratio_panel(ax, log: Log, m: int) -> None:
    t = log.t[:m]
    ratio = np.abs(log["tau"][:m]) / log["effort_limit"] * 100.0
    tt, rr = _envelope(t, ratio)
    for k, (lab, col) in enumerate(zip(_joint_labels(log), _colors(log.nv), strict=True)):
        ax.plot(tt, rr[:, k], color=col, lw=0.7, label=lab)
    ax.axhline(100.0, color="r", ls="--", lw=1.0, label="limit")
    top = max(100.0, float(np.nanmax(rr)) if rr.size else 100.0)
    ax.set_ylim(0, top * 1.3)  # room for the legend above the limit
    ax.legend(fontsize=7, ncol=4, loc="upper center")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|τ| / effort limit [%]")
    ax.grid(True, alpha=0.3)


# ------------------------------------------------------------------------- weights


class _WeightLayout:
    """The weights' layout against the true parameters of the log's model variant."""

    def __init__(self, log: Log):
        model = log.robot().model
        self.pi = dynamics.parameter_vector(model)
        self.friction = np.concatenate([model.damping, model.friction])
        self.nb = self.pi.size // 10
        self.body_labels = [n.replace("arm_joint_", "link ") for n in list(model.names)[1:]]
        w = log["weights"]
        nv = log.nv
        inertial = w.shape[1] - 2 * nv
        self.copies = inertial // self.pi.size if inertial > 0 and inertial % self.pi.size == 0 else 0
        if self.copies not in (1, 3) or nv != model.nv:
            self.copies = 0


def _weights_figure(log: Log, m: int) -> Figure | None:
    if "weights" not in log or "t_w" not in log or log["weights"].size == 0:
        return None
    w, tw = log["weights"], log["t_w"]
    lay = _WeightLayout(log)
    if lay.copies == 0:  # unknown layout: the relative change of the whole vector
        fig = _figure(7, 4)
        ax = fig.add_subplot()
        rel = np.linalg.norm(w - w[0], axis=1) / max(float(np.linalg.norm(w[0])), 1e-300)
        ax.plot(tw, rel, color="k")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("‖ŵ(t) − ŵ(0)‖ / ‖ŵ(0)‖ [1]")
        ax.set_title(f"adaptive weights ({w.shape[1]} values, layout not recognised)")
        return fig
    rows = lay.copies + 1
    fig = _figure(14, 3.2 * rows, left=0.8, top=0.75, wspace=0.32, hspace=0.45)
    axes = fig.subplots(rows, 3, squeeze=False)
    names = ["shared π"] if lay.copies == 1 else ["inertia subnet", "Coriolis subnet", "gravity subnet"]
    cols = _colors(lay.nb)
    P = lay.pi.size
    for c in range(lay.copies):
        est = w[:, c * P:(c + 1) * P].reshape(len(tw), lay.nb, 10)
        true = lay.pi.reshape(lay.nb, 10)
        for kcol, (label, idx, floor, unit) in enumerate(KINDS):
            ax = axes[c, kcol]
            err = np.linalg.norm(est[:, :, idx] - true[None, :, idx], axis=2)
            den = np.maximum(np.linalg.norm(true[:, idx], axis=1), floor)
            for b in range(lay.nb):
                ax.semilogy(tw, _positive(err[:, b] / den[b], 1e-8), color=cols[b], lw=0.9,
                            label=lay.body_labels[b])  # fmt: skip
            ax.set_title(f"{names[c]}: {label}", fontsize=9)
            ax.set_ylabel(f"‖est. − true‖ / max(‖true‖, {floor:g} {unit}) [1]", fontsize=8)
            ax.set_xlabel("time [s]")
            ax.grid(True, which="major", alpha=0.3)
        axes[c, 0].legend(fontsize=7, ncol=2)
    fr = w[:, -2 * log.nv:]
    jcols = _colors(log.nv)
    for kcol, (label, unit, sl) in enumerate((("viscous friction d̂", "N·m·s/rad", slice(0, log.nv)),
                                              ("Coulomb friction f̂", "N·m", slice(log.nv, 2 * log.nv)))):
        ax = axes[-1, kcol]
        for k, lab in enumerate(_joint_labels(log)):
            ax.plot(tw, fr[:, sl][:, k], color=jcols[k], lw=0.9, label=lab)
            ax.axhline(lay.friction[sl][k], color=jcols[k], ls=":", lw=0.8)
        ax.set_title(f"friction: {label} (dotted: true)", fontsize=9)
        ax.set_ylabel(f"{label} [{unit}]", fontsize=8)
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].legend(fontsize=7, ncol=2)
    ax = axes[-1, 2]
    ax.plot(tw, _scaled_error(w, lay), color="k", lw=1.0)
    ax.set_ylim(bottom=0)
    ax.set_title("all inertial parameters", fontsize=9)
    ax.set_ylabel("RMS of (π̂ − π) / max(|π|, floor) [1]", fontsize=8)
    ax.set_xlabel("time [s]")
    ax.grid(True, which="major", alpha=0.3)
    shared = " (one π shared by the inertia, Coriolis and gravity subnets)" if lay.copies == 1 else ""
    fig.suptitle(f"{log.title}: adaptive weights against the true parameters{shared} — thesis Fig. 4-6")
    return fig


def _scaled_error(w: np.ndarray, lay: _WeightLayout) -> np.ndarray:
    """RMS over all inertial weights of (π̂ − π) / max(|π|, floor) per logged time."""
    floors = np.tile(np.array([k[2] for k in KINDS])[[0, 1, 1, 1, 2, 2, 2, 2, 2, 2]], lay.nb)
    scale = np.maximum(np.abs(lay.pi), floors)
    est = w[:, :lay.copies * lay.pi.size].reshape(w.shape[0], lay.copies, lay.pi.size)
    return np.sqrt(np.mean(((est - lay.pi) / scale) ** 2, axis=(1, 2)))


# ------------------------------------------------------------------------- figures


def _tool_path_3d(log: Log, m: int) -> Figure | None:
    if not _has_paths(log, m):
        return None
    fig = _figure(7, 6, left=0.2, right=0.3, top=0.5, bottom=0.3)
    ax = fig.add_subplot(projection="3d")
    _path3d_panel(ax, log, m)
    ax.set_title(f"{log.title}: tool path, world frame (thesis Fig. 4-3)")
    return fig


def _tool_path_xyz(log: Log, m: int) -> Figure | None:
    if not _has_paths(log, m):
        return None
    fig = _figure(9, 8, hspace=0.12)
    axes = fig.subplots(4, 1, sharex=True)
    t = log.t[:m]
    i = _pick(m)
    p, pd = log["tool_pos"][:m] * 1e3, log["tool_pos_d"][:m] * 1e3
    for k, axis in enumerate("xyz"):
        ax = axes[k]
        ax.plot(t[i], pd[i, k], color=DESIRED, ls="--", lw=1.2, label="desired")
        ax.plot(t[i], p[i, k], color=ACTUAL, lw=0.9, label="actual")
        ax.set_ylabel(f"{axis} [mm]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    _position_error_panel(axes[3], log, m)
    axes[0].set_title(f"{log.title}: tool position, world frame (thesis Fig. 4-5a)")
    return fig


def _joint_error(log: Log, m: int) -> Figure | None:
    fig = _figure(9, 4.5, left=0.9)
    ax = fig.add_subplot()
    if not _joint_error_panel(ax, log, m):
        return None
    ax.set_title(f"{log.title}: error history (thesis Figs. 4-4, 4-5b)")
    return fig


def _subnet_torques(log: Log, m: int) -> Figure | None:
    present = [s for s in SUBNETS if f"tau_{s}" in log]
    if not present:
        return None
    fig = _figure(12, 2.2 * len(present), hspace=0.12)
    axes = fig.subplots(len(present), 1, sharex=True, squeeze=False)[:, 0]
    t = log.t[:m]
    i = _pick(m)
    cols = _colors(log.nv)
    for ax, s in zip(axes, present, strict=True):
        y = log[f"tau_{s}"][:m]
        for k, lab in enumerate(_joint_labels(log)):
            ax.plot(t[i], y[i, k], color=cols[k], lw=0.8, label=lab)
        ax.set_ylabel(f"{'Coriolis' if s == 'coriolis' else s} [N·m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=min(log.nv, 8), loc="upper right")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(f"{log.title}: torque of each subnet "
                      "(τ = inertia + Coriolis + gravity + friction + feedback)")  # fmt: skip
    return fig


def _torques(log: Log, m: int) -> Figure | None:
    if "tau" not in log:
        return None
    nv = log.nv
    ncol = 3 if nv > 4 else nv
    nrow = math.ceil(nv / ncol)
    fig = _figure(4.2 * ncol, 2.6 * nrow + 0.5, left=0.8, top=0.75, wspace=0.35, hspace=0.4)
    axes = fig.subplots(nrow, ncol, squeeze=False, sharex=True).ravel()
    t = log.t[:m]
    tt, hi = _envelope(t, log["tau"][:m])
    _, lo = _envelope(t, -log["tau"][:m])
    lim = log.get("effort_limit")
    for k, lab in enumerate(log.joint_names):
        ax = axes[k]
        ax.fill_between(tt, -lo[:, k], hi[:, k], color=ACTUAL, lw=0.6, alpha=0.8)
        limited = lim is not None and math.isfinite(lim[k])  # inf: no limit
        if limited:
            for sgn in (1, -1):
                ax.axhline(sgn * lim[k], color="r", ls="--", lw=1.0)
        ax.set_title(lab + (f"  (limit ±{lim[k]:g} N·m)" if limited else ""), fontsize=9)
        ax.set_ylabel("τ [N·m]")
        ax.grid(True, alpha=0.3)
    for ax in axes[nv:]:
        ax.set_visible(False)
    for ax in axes[max(0, nv - ncol):nv]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"{log.title}: joint torques and their limits (red dashed)")
    return fig


def _summary(log: Log, m: int) -> Figure | None:
    fig = _figure(16, 9, left=0.75, right=0.2, top=0.7, bottom=0.55, wspace=0.3, hspace=0.3)
    grid = fig.add_gridspec(2, 3)
    if _has_paths(log, m):
        _path3d_panel(fig.add_subplot(grid[0, 0], projection="3d"), log, m)
        _position_error_panel(fig.add_subplot(grid[0, 1]), log, m)
        fig.axes[-1].set_title("tool position error", fontsize=10)
        fig.axes[0].set_title("tool path, world frame", fontsize=10)
    ax = fig.add_subplot(grid[0, 2])
    if _joint_error_panel(ax, log, m):
        ax.set_title("joint error", fontsize=10)
    else:
        ax.set_visible(False)
    if "tau" in log and "effort_limit" in log:
        ax = fig.add_subplot(grid[1, 0])
        _torque_ratio_panel(ax, log, m)
        ax.set_title("torque against the limits", fontsize=10)
    if "weights" in log and "t_w" in log and log["weights"].size:
        lay = _WeightLayout(log)
        if lay.copies:
            ax = fig.add_subplot(grid[1, 1])
            w, tw = log["weights"], log["t_w"]
            P = lay.pi.size
            est = w[:, :P].reshape(len(tw), lay.nb, 10)
            true = lay.pi.reshape(lay.nb, 10)
            for (label, idx, floor, _unit), ls in zip(KINDS, ("-", "--", ":"), strict=True):
                err = np.linalg.norm(est[:, :, idx] - true[None, :, idx], axis=2)
                den = np.maximum(np.linalg.norm(true[:, idx], axis=1), floor)
                ax.semilogy(tw, _positive(np.sqrt(np.mean((err / den) ** 2, axis=1)), 1e-8), ls=ls,
                            color="k", label=label)  # fmt: skip
            ax.set_xlabel("time [s]")
            ax.set_ylabel("RMS over bodies of error / max(‖true‖, floor) [1]", fontsize=8)
            ax.set_title("inertial weights against the true parameters", fontsize=10)
            ax.legend(fontsize=8)
            ax.grid(True, which="major", alpha=0.3)
    ax = fig.add_subplot(grid[1, 2])
    ax.axis("off")
    ax.text(0.0, 1.0, _metrics_text(log), family="monospace", fontsize=9, va="top", transform=ax.transAxes)
    fig.suptitle(f"{log.title}  ({log.base} base, {log.nv} joints, {log.params} parameters)", fontsize=13)
    return fig


def _metrics_text(log: Log) -> str:
    m = log.metrics
    rows = []
    spec = (("final_joint_error_rad", "final joint error", "{:.3g} rad"),
            ("max_joint_error_rad", "max joint error", "{:.3g} rad"),
            ("final_position_error_m", "final position error", "{:.3g} m"),
            ("max_position_error_m", "max position error", "{:.3g} m"),
            ("max_torque_ratio", "max |τ| / limit", "{:.1%}"),
            ("torque_limit_violations", "limit violations", "{}"),
            ("realtime_factor", "real-time factor", "{:.3g}"),
            ("wall_time_s", "simulation wall time", "{:.3g} s"),
            ("duration_s", "simulated time", "{:.3g} s"),
            ("stable", "stable", "{}"))  # fmt: skip
    for key, label, fmt in spec:
        v = m.get(key)
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            continue
        rows.append(f"{label:<22} {fmt.format(v)}")
    for key in ("scenario", "plant", "controller", "perturb", "seed"):
        if key in m:
            rows.append(f"{key:<22} {m[key]}")
    if not rows:
        t = log.t
        rows.append(f"{'samples':<22} {log.n}")
        rows.append(f"{'time span':<22} {t[0]:.3g} … {t[-1]:.3g} s")
    return "\n".join(rows)


_BUILDERS = {
    "tool_path_3d": _tool_path_3d,
    "tool_path_xyz": _tool_path_xyz,
    "joint_error": _joint_error,
    "weights": _weights_figure,
    "subnet_torques": _subnet_torques,
    "torques": _torques,
    "summary": _summary,
}
