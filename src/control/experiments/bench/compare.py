"""Side by side: this toolkit's benchmark against another checkout's, interleaved in one run.

This machine's speed drifts (other jobs, the hypervisor), so two benchmarks run minutes apart do
not compare.  :func:`side_by_side` runs ``tools/bench.py --json`` of a *baseline* checkout (its
``src`` first on ``PYTHONPATH``, its compiled extension built in place) and ``youbot bench --json``
of this installation alternately, ``rounds`` times each (baseline, current, baseline, current,
...), each in a fresh interpreter, so both see the same machine.  :func:`compare` takes, for
every median time per call (the ``*_us_median`` keys both reports have), the median over the
rounds and the ratio current / baseline: below 1 is faster.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from statistics import median
from typing import Any, NamedTuple

from youbot_model.exceptions import OptionError

__all__ = ["Comparison", "Reports", "compare", "render_comparison", "side_by_side"]


class Comparison(NamedTuple):
    """One quantity: the median over the rounds of its median time per call [µs] on the baseline
    and on the current code, and their ratio (current / baseline; below 1 is faster)."""

    key: str
    baseline_us: float
    current_us: float

    @property
    def ratio(self) -> float:
        return self.current_us / self.baseline_us


def _bench(cmd: list[str], env: dict[str, str], cwd: Path, extra: Sequence[str]) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.json"
        subprocess.run([*cmd, "--json", str(out), *extra], env=env, cwd=cwd, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
        return dict(json.loads(out.read_text()))


Reports = list[dict[str, Any]]


def side_by_side(baseline: str | Path, rounds: int = 3, extra: Sequence[str] = (),
                 log: Callable[[str], None] | None = None) -> tuple[Reports, Reports]:
    """(baseline reports, current reports): ``rounds`` benchmarks of each, interleaved.

    Args:
        baseline: the root of another checkout of this toolkit (it has ``tools/bench.py`` and
            ``src/``, with the compiled extension built in place).
        rounds: benchmarks of each side (>= 1).
        extra: further ``bench`` options for both sides (e.g. ``["--repeat", "2000"]``).
        log: called with one line per finished benchmark.

    Raises:
        OptionError: ``baseline`` is not such a checkout, or ``rounds`` < 1.
    """
    root = Path(baseline).resolve()
    if not (root / "tools" / "bench.py").is_file() or not (root / "src").is_dir():
        raise OptionError(f"--against: expected the root of a checkout of this toolkit (with tools/bench.py "
                          f"and src/), got {str(baseline)!r}")  # fmt: skip
    if rounds < 1:
        raise OptionError(f"rounds: expected at least 1, got {rounds}")
    base_env = {**os.environ, "PYTHONPATH": str(root / "src")}
    here_env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    old, new = [], []
    for i in range(rounds):
        old.append(_bench([sys.executable, str(root / "tools" / "bench.py")], base_env, root, extra))
        if log:
            log(f"round {i + 1}/{rounds}: baseline done")
        new.append(_bench([sys.executable, "-m", "control.apps", "bench"], here_env, Path.cwd(), extra))
        if log:
            log(f"round {i + 1}/{rounds}: current done")
    return old, new


def compare(baseline: Sequence[dict[str, Any]], current: Sequence[dict[str, Any]]) -> list[Comparison]:
    """Every ``*_us_median`` quantity that all reports of both sides have, in the current
    reports' order, with the median over the rounds."""
    keys = [k for k, v in current[0].items() if k.endswith("_us_median") and isinstance(v, (int, float))]
    keys = [k for k in keys if all(isinstance(r.get(k), (int, float)) for r in (*baseline, *current))]
    return [Comparison(k, float(median(r[k] for r in baseline)), float(median(r[k] for r in current)))
            for k in keys]  # fmt: skip


def render_comparison(rows: Sequence[Comparison], rounds: int) -> str:
    """The comparison as a text table, with the largest ratio of the control steps last."""
    width = max(len(r.key) for r in rows)
    lines = [f"median time per call [us], median of {rounds} interleaved rounds; ratio = current/baseline",
             f"  {'quantity':<{width}}  {'baseline':>9}  {'current':>9}  {'ratio':>6}"]  # fmt: skip
    lines += [f"  {r.key:<{width}}  {r.baseline_us:>9.2f}  {r.current_us:>9.2f}  {r.ratio:>6.3f}"
              for r in rows]
    steps = [r for r in rows if "control_step" in r.key]
    if steps:
        worst = max(steps, key=lambda r: r.ratio)
        lines.append(f"slowest control-step ratio: {worst.ratio:.3f} ({worst.key})")
    lines.append(f"geometric mean of all ratios: {_geomean([r.ratio for r in rows]):.3f}")
    return "\n".join(lines)


def _geomean(x: Sequence[float]) -> float:
    import math

    return math.exp(sum(math.log(v) for v in x) / len(x))
