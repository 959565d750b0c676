"""The analysis of a sweep's rows: the stable band of bandwidths per (gains, period) and
inertia's ratios to the joint-by-joint shapings (:func:`summarize`, printed by
:func:`summary_text`), and the binning of the rows that the maps share
(:func:`bandwidth_cells`, :func:`y_cells`, :func:`group_rows`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from control.experiments.sweep.design import GAINS, LOG_AXES, MAP_AXES
from control.experiments.sweep.table import format_value

__all__ = ["BandwidthCells", "bandwidth_cells", "default_map_axis", "group_rows", "stable_by_bandwidth",
           "summarize", "summary_text", "y_cells"]


def group_rows(rows: Sequence[Mapping[str, Any]], *keys: str) -> dict[tuple, list[Mapping[str, Any]]]:
    """Rows grouped by the values of ``keys``, sorted (gains in the order of :data:`GAINS`)."""
    out: dict[tuple, list] = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    order = {g: i for i, g in enumerate(GAINS)}

    def rank(item: tuple) -> tuple:
        return tuple((order.get(v, len(GAINS)), v) if k == "gains" else v
                     for k, v in zip(keys, item[0], strict=True))  # fmt: skip

    return dict(sorted(out.items(), key=rank))


class BandwidthCells(NamedTuple):
    """The bandwidth cells of the maps and bands: ``edges`` (n + 1) and ``labels`` (n), the
    bandwidth a cell stands for."""

    edges: np.ndarray
    labels: np.ndarray

    def cell_index(self, bandwidth: object) -> np.ndarray:
        """The cell index of each bandwidth [rad/s] (clipped to the first and last cell)."""
        i = np.searchsorted(self.edges, np.asarray(bandwidth, dtype=np.float64), side="right") - 1
        return np.clip(i, 0, self.labels.size - 1)


def bandwidth_cells(values: Sequence[float], max_unique: int = 40, n_bins: int = 20) -> BandwidthCells:
    """One cell per grid value (edges at the geometric mid-points between them), or ``n_bins``
    log bins labelled by their geometric centres when there are more than ``max_unique``
    values (random designs)."""
    u = np.unique(np.asarray(values, dtype=np.float64))
    if u.size > max_unique:
        edges = np.geomspace(u[0], u[-1] * (1 + 1e-12), n_bins + 1)
        return BandwidthCells(edges, np.sqrt(edges[1:] * edges[:-1]))
    if u.size == 1:
        return BandwidthCells(np.array([u[0] / 1.2, u[0] * 1.2]), u)
    mid = np.sqrt(u[1:] * u[:-1])
    return BandwidthCells(np.concatenate([[u[0] ** 2 / mid[0]], mid, [u[-1] ** 2 / mid[-1]]]), u)


def _band(centers: np.ndarray, stable: np.ndarray) -> dict[str, Any]:
    """The longest contiguous stretch of stable cells (ties: the lower one)."""
    best, start = (0, 0, -1), None
    for i, ok in enumerate([*stable.tolist(), False]):
        if ok and start is None:
            start = i
        elif not ok and start is not None:
            if i - start > best[0]:
                best = (i - start, start, i - 1)
            start = None
    out: dict[str, Any] = {"stable_bandwidths_rad_s": [float(c) for c, ok in zip(centers, stable, strict=True)
                                                       if ok]}  # fmt: skip
    if best[0] == 0:
        return {**out, "band_rad_s": None, "span": None, "decades": None, "width_rad_s": None,
                "lower_edge_at_grid_min": None, "upper_edge_at_grid_max": None,
                "first_unstable_above_rad_s": None, "last_unstable_below_rad_s": None}  # fmt: skip
    lo, hi = float(centers[best[1]]), float(centers[best[2]])
    above = float(centers[best[2] + 1]) if best[2] + 1 < centers.size else None
    below = float(centers[best[1] - 1]) if best[1] > 0 else None
    return {**out, "band_rad_s": [lo, hi], "span": hi / lo, "decades": math.log10(hi / lo),
            "width_rad_s": hi - lo, "lower_edge_at_grid_min": best[1] == 0,
            "upper_edge_at_grid_max": best[2] == centers.size - 1, "first_unstable_above_rad_s": above,
            "last_unstable_below_rad_s": below}  # fmt: skip


def stable_by_bandwidth(rows: Sequence[Mapping[str, Any]],
                        cells: BandwidthCells) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """(bandwidths [rad/s] of the cells with runs, their stable fraction, whether all are stable)."""
    idx = cells.cell_index([r["bandwidth_rad_s"] for r in rows])
    ok = np.array([bool(r["stable"]) for r in rows], dtype=float)
    n = np.bincount(idx, minlength=cells.labels.size)
    s = np.bincount(idx, weights=ok, minlength=cells.labels.size)
    keep = n > 0
    frac = s[keep] / n[keep]
    return cells.labels[keep], frac, frac == 1.0


def y_cells(values: Sequence[float], axis: str, max_unique: int = 12,
            n_bins: int = 8) -> tuple[Callable[[float], int], list[str]]:  # fmt: skip
    """(value -> row index, row labels) of a map's second axis: one row per value, or
    ``n_bins`` bins (geometric for the log axes when positive) when there are more than
    ``max_unique`` values (random designs)."""
    u = sorted(set(values))
    if len(u) <= max_unique:
        where = {v: i for i, v in enumerate(u)}
        return where.__getitem__, [f"{v:g}" for v in u]
    lo, hi = float(u[0]), float(u[-1])
    geometric = axis in LOG_AXES and lo > 0
    edges = np.geomspace(lo, hi, n_bins + 1) if geometric else np.linspace(lo, hi, n_bins + 1)

    def index(v: float) -> int:
        return int(np.clip(np.searchsorted(edges, v, side="right") - 1, 0, n_bins - 1))

    def num(v: float) -> str:
        return f"{v:.0f}" if 100 <= abs(v) < 1e5 else f"{v:.3g}"

    return index, [f"{num(a)}–{num(b)}" for a, b in itertools.pairwise(edges)]


def default_map_axis(rows: Sequence[Mapping[str, Any]]) -> str | None:
    """The first axis of :data:`MAP_AXES` with more than one value in the rows (None: none)."""
    for a in MAP_AXES:
        if len({r[a] for r in rows}) > 1:
            return a
    return None


def summarize(rows: Sequence[Mapping[str, Any]], by: str | None = None) -> dict[str, Any]:
    """The stable band of bandwidths per (gains, period), and inertia's ratios to the others.

    A bandwidth (grid value, or log bin of a random design) counts as stable for a (gains,
    period) when *every* run there is stable (over all other axes).  The band is the longest
    contiguous stretch of stable bandwidths, [lo, hi]; its ``span`` is hi/lo (the width on a log
    axis, 10**decades), ``width_rad_s`` is hi − lo.  ``ratios``: one entry per period and
    joint-by-joint shaping ``versus`` (``"diagonal"``, ``"constant"``) in the rows: inertia's
    span over theirs (the main figure), widths and the difference of decades.  ``by``: an axis
    of :data:`MAP_AXES` whose values also get a band each (default :func:`default_map_axis`).
    """
    rows = [r for r in rows]
    out: dict[str, Any] = {"n_runs": len(rows), "n_stable": sum(bool(r["stable"]) for r in rows),
                           "n_errors": sum(bool(r["error"]) for r in rows), "bands": [],
                           "ratios": []}  # fmt: skip
    if not rows:
        return out
    by = default_map_axis(rows) if by is None else by
    cells = bandwidth_cells([r["bandwidth_rad_s"] for r in rows])
    out["bandwidth_grid_rad_s"] = [float(c) for c in cells.labels]
    out["by"] = by
    spans: dict[tuple, dict] = {}
    for (gains, period), group in group_rows(rows, "gains", "period_s").items():
        centers, _, ok = stable_by_bandwidth(group, cells)
        entry = {"gains": gains, "period_s": period, "n_runs": len(group), **_band(centers, ok)}
        if by is not None:
            entry[f"by_{by}"] = {}
            for (value,), sub in group_rows(group, by).items():
                c2, _, ok2 = stable_by_bandwidth(sub, cells)
                sub_band = _band(c2, ok2)
                entry[f"by_{by}"][format_value(value)] = {"band_rad_s": sub_band["band_rad_s"],
                                                          "span": sub_band["span"]}  # fmt: skip
        out["bands"].append(entry)
        spans[(gains, period)] = entry
    for period, versus in itertools.product(sorted({r["period_s"] for r in rows}), GAINS[1:]):
        a, b = spans.get(("inertia", period)), spans.get((versus, period))
        if a is None or b is None:
            continue
        ratio = {"period_s": period, "versus": versus, "inertia_band_rad_s": a["band_rad_s"],
                 f"{versus}_band_rad_s": b["band_rad_s"], "span_ratio": None, "width_ratio": None,
                 "decades_difference": None}  # fmt: skip
        if a["span"] is not None and b["span"] is not None:
            ratio["span_ratio"] = a["span"] / b["span"]
            ratio["decades_difference"] = a["decades"] - b["decades"]
            if b["width_rad_s"] > 0:
                ratio["width_ratio"] = a["width_rad_s"] / b["width_rad_s"]
            elif a["width_rad_s"] > 0:
                ratio["width_ratio"] = math.inf
        elif a["span"] is not None:
            ratio["span_ratio"] = ratio["width_ratio"] = math.inf
        out["ratios"].append(ratio)
    return out

def summary_text(summary: dict[str, Any]) -> str:
    """:func:`summarize`'s result as the lines ``youbot sweep`` prints: the counts, each (gains,
    period)'s stable band and span, and inertia's span ratio to the others."""
    lines = [f"  {summary['n_runs']} runs, {summary['n_stable']} stable, {summary['n_errors']} raised"]
    for b in summary["bands"]:
        band = b["band_rad_s"]
        edge = ", lower edge = grid min" if b["lower_edge_at_grid_min"] else ""
        text = "none" if band is None else f"{band[0]:.4g} .. {band[1]:.4g} rad/s (span {b['span']:.3g}x"
        text += f"{edge})" if band is not None else ""
        lines.append(f"  {b['gains']:<8} T = {b['period_s'] * 1e3:g} ms: stable band {text}")
    for r in summary["ratios"]:
        s = r["span_ratio"]
        lines.append(f"  T = {r['period_s'] * 1e3:g} ms: inertia/{r['versus']} span ratio "
                     f"{'n/a' if s is None else f'{s:.3g}'}")  # fmt: skip
    return "\n".join(lines)
