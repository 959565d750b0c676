"""Gain maps: sweeps of the adaptive controller's gains over a scenario (``tools/sweep.py``).

The thesis found its stable band of control gains by trial and error.  A sweep runs a grid
(:func:`grid`) or a seeded random sample (:func:`random_design`) of

=================  ======================================================================
axis               meaning
=================  ======================================================================
bandwidth_rad_s    ω [rad/s] of the joint error dynamics (:func:`control.core.gains.design_gains`)
zeta               damping ratio ζ ≥ 1; it sets Λ = λI: λ = ω(ζ − √(ζ²−1)), k = ω(ζ + √(ζ²−1))
gamma              adaptation gain γ (Γ = γ diag(s²); the friction weights' γ_F too)
kappa              e-modification κ (thesis App. B)
period_s           control period T [s] (the gains are designed for it, the loop runs at it)
perturb            parameter error p: every inertial parameter of the controller off by a
                   seeded factor in [1 − p, 1 + p]; p = 0: the controller knows the model
gains              ``"inertia"`` (K_v = k M̂(q), the toolkit's design), ``"diagonal"``
                   (K_v = k diag M̂(q), joint by joint) or ``"constant"`` (K_v = k diag M̂(q₀),
                   joint by joint with constant gains tuned at the start pose q₀)
scenario, plant    a scenario of :mod:`control.experiments.scenarios` (run short, ``duration_s``) and
                   the plant (``pinocchio`` or ``mujoco``)
seed               seed of the perturbation (and of the simulation)
=================  ======================================================================

over one scenario under the adaptive controller, and records one row per run in a CSV table
(:data:`COLUMNS`), appended and flushed as each run finishes; a sweep started again on the
same table skips the runs already in it (each run's id is a hash of its parameters,
:attr:`RunSpec.run_id`), so an interrupted sweep resumes where it stopped.  Runs go to local
processes (``workers``) or to an existing Dask cluster (``scheduler="tcp://HOST:PORT"``).
:func:`plot_maps` draws the maps and :func:`summarize` finds the stable band of bandwidths.

A run is *stable* when the simulation completed (finite, the joint error stayed below
``divergence_rad``) and the torque does not chatter: ``torque_chatter`` — the RMS of the
torque's second difference over the second half of the run, divided by 4 × the effort limit,
worst joint — stays below ``chatter_limit``.  The second condition matters: the torques saturate
at the effort limits, so a sampled loop whose linear part is unstable does not run away; it
settles into a period-2 oscillation between the limits (a buzz on hardware) with a joint error
of only millimetres.  A period-2 oscillation of amplitude A gives ``torque_chatter = A /
limit``; smooth motion gives ~1e-3 or less.

::

    from control.experiments import sweep
    specs = sweep.grid({"bandwidth_rad_s": sweep.Span(5, 2000, 25), "perturb": (0.0, 0.5)})
    result = sweep.run_sweep(specs, "out/sweep/runs.csv", workers=2)
    sweep.plot_maps(result.rows, "out/sweep")
    sweep.summarize(result.rows)["ratios"]
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from control.apps.parser import arg_type as _arg_type
from youbot_model.exceptions import OptionError, UnknownNameError
from control.apps.parser import USER_ERRORS, ToolParser, report_user_error

__all__ = [
    "AXES",
    "COLUMNS",
    "DEFAULT_AXES",
    "GAINS",
    "RESULTS",
    "RunSpec",
    "Span",
    "SweepResult",
    "grid",
    "main",
    "parse_values",
    "plot_maps",
    "random_design",
    "read_table",
    "run_one",
    "run_sweep",
    "summarize",
]

#: The feedback shapes a sweep compares.
GAINS = ("inertia", "diagonal", "constant")

#: The swept axes, in the order of the table's columns and of :func:`grid`'s loops.
AXES = ("scenario", "plant", "gains", "bandwidth_rad_s", "zeta", "gamma", "kappa", "period_s", "perturb",
        "seed")  # fmt: skip
#: Settings of every run (one value per sweep; part of the run id).
SETTINGS = ("duration_s", "divergence_rad", "chatter_limit")
#: What a run reports, after its parameters.
RESULTS = ("lambda_1_s", "kv_1_s", "stable", "completed", "simulated_s", "final_joint_error_rad",
           "max_joint_error_rad", "max_torque_ratio", "torque_chatter", "wall_time_s", "error")  # fmt: skip
#: The table's columns.
COLUMNS = ("run_id", *AXES, *SETTINGS, *RESULTS)

_TYPES: dict[str, type] = {"scenario": str, "plant": str, "gains": str, "seed": int, "stable": bool,
                           "completed": bool, "error": str, "run_id": str}  # fmt: skip
#: Numeric axes that can be the second axis of a map.
MAP_AXES = ("perturb", "zeta", "gamma", "kappa", "seed")
#: Axes drawn on a logarithmic scale, and whose ``LO:HI:N`` ranges are geometric by default.
_LOG_AXES = ("bandwidth_rad_s", "gamma", "kappa", "period_s")


@dataclass(frozen=True)
class Span:
    """A numeric range of an axis.

    In a grid, ``n`` values from ``lo`` to ``hi`` (geometric when ``log``, else evenly spaced);
    in a random design, values drawn from [lo, hi] (log-uniform when ``log``; ``n`` ignored).
    """

    lo: float
    hi: float
    n: int = 0
    log: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo <= self.hi):
            raise OptionError(f"range: expected finite LO <= HI, got {self.lo!r}:{self.hi!r}")
        if self.log and self.lo <= 0:
            raise OptionError(f"range: a geometric range needs LO > 0, got {self.lo!r}")

    def values(self) -> tuple[float, ...]:
        """The grid's values (rounded to 12 significant digits)."""
        if self.n < 1:
            raise OptionError(f"range {self.lo:g}:{self.hi:g}: a grid needs a count of values, LO:HI:N")
        if self.n == 1:
            return (_canon(self.lo),)
        v = np.geomspace(self.lo, self.hi, self.n) if self.log else np.linspace(self.lo, self.hi, self.n)
        return tuple(_canon(x) for x in v)

    def draw(self, rng: np.random.Generator) -> float:
        """One random value (6 significant digits)."""
        if self.log:
            x = math.exp(rng.uniform(math.log(self.lo), math.log(self.hi)))
        else:
            x = rng.uniform(self.lo, self.hi)
        return float(f"{x:.6g}")


#: The default sweep: the acceptance sweep's axes except the parameter error (one value).
DEFAULT_AXES: dict[str, Any] = {
    "scenario": ("frantic",),
    "plant": ("pinocchio",),
    "gains": ("inertia", "diagonal"),
    "bandwidth_rad_s": Span(5.0, 2000.0, 25),
    "zeta": (1.0,),
    "gamma": (200.0,),
    "kappa": (1e-8,),
    "period_s": (1e-3, 2.5e-3),
    "perturb": (0.5,),
    "seed": (0,),
}
DEFAULT_SETTINGS = {"duration_s": 2.0, "divergence_rad": 1.0, "chatter_limit": 0.05}


def _canon(x: float) -> float:
    return float(f"{float(x):.12g}")


@dataclass(frozen=True)
class RunSpec:
    """One run's parameters (see the module docstring); ``run_id`` identifies it."""

    scenario: str = "frantic"
    plant: str = "pinocchio"
    gains: str = "inertia"
    bandwidth_rad_s: float = 150.0
    zeta: float = 1.0
    gamma: float = 200.0
    kappa: float = 1e-8
    period_s: float = 1e-3
    perturb: float = 0.5
    seed: int = 0
    duration_s: float = 2.0
    divergence_rad: float = 1.0
    chatter_limit: float = 0.05

    @property
    def run_id(self) -> str:
        """16 hex digits of the SHA-256 of the parameters: the same run has the same id in
        every sweep, on every machine."""
        text = json.dumps(dataclasses.asdict(self), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def params(self) -> dict[str, Any]:
        """``run_id`` and the parameters, as the first columns of the run's row."""
        return {"run_id": self.run_id, **dataclasses.asdict(self)}


# ------------------------------------------------------------------------------- design


def _choices(axis: str) -> tuple[str, ...]:
    from control.experiments.scenarios import PLANTS, SCENARIOS

    return {"scenario": tuple(SCENARIOS), "plant": PLANTS, "gains": GAINS}[axis]


def _check_value(axis: str, v: Any) -> Any:
    """``v`` as the axis' type, or :class:`OptionError` / :class:`UnknownNameError`."""
    if axis in ("scenario", "plant", "gains"):
        if v not in _choices(axis):
            raise UnknownNameError(axis, v, _choices(axis))
        return str(v)
    if axis == "seed":
        if isinstance(v, float) and v.is_integer():
            v = int(v)
        if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= 0):
            raise OptionError(f"seed: expected an integer >= 0, got {v!r}")
        return int(v)
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise OptionError(f"{axis}: expected a number, got {v!r}") from None
    rules = {
        "bandwidth_rad_s": (x > 0, "a positive bandwidth [rad/s]"),
        "zeta": (x >= 1, "a damping ratio >= 1"),
        "gamma": (x >= 0, "an adaptation gain >= 0"),
        "kappa": (x >= 0, "an e-modification kappa >= 0"),
        "period_s": (1e-5 <= x <= 0.1, "a control period in [1e-05, 0.1] s"),
        "perturb": (0 <= x <= 0.9, "a parameter error fraction in [0, 0.9]"),
        "duration_s": (x > 0, "a positive duration [s]"),
        "divergence_rad": (x > 0, "a positive joint error bound [rad]"),
        "chatter_limit": (x > 0, "a positive chatter bound (fraction of the effort limit)"),
    }
    ok, expected = rules[axis]
    if not (math.isfinite(x) and ok):
        raise OptionError(f"{axis}: expected {expected}, got {v!r}")
    return _canon(x)


def _axes(axes: Mapping[str, Any] | None) -> dict[str, Any]:
    out = dict(DEFAULT_AXES)
    for name, values in (axes or {}).items():
        if name not in AXES:
            raise UnknownNameError("axis", name, AXES)
        if isinstance(values, (str, int, float)):
            values = (values,)
        out[name] = values
    return out


def _settings(settings: Mapping[str, Any]) -> dict[str, float]:
    out = dict(DEFAULT_SETTINGS)
    for name, v in settings.items():
        if name not in SETTINGS:
            raise UnknownNameError("setting", name, SETTINGS)
        out[name] = _check_value(name, v)
    return out


def _unique(specs: Iterable[RunSpec]) -> list[RunSpec]:
    seen: set[str] = set()
    out = []
    for s in specs:
        if s.run_id not in seen:
            seen.add(s.run_id)
            out.append(s)
    return out


def grid(axes: Mapping[str, Any] | None = None, **settings: Any) -> list[RunSpec]:
    """Every combination of the axes' values, in a fixed order (:data:`AXES`, last fastest).

    Args:
        axes: per axis of :data:`AXES`, a sequence of values or a :class:`Span` (with a count);
            the axes not given take :data:`DEFAULT_AXES`.
        **settings: ``duration_s``, ``divergence_rad``, ``chatter_limit`` (default
            :data:`DEFAULT_SETTINGS`).

    Raises:
        OptionError, UnknownNameError: a value outside its axis' range, an unknown name.
    """
    ax, st = _axes(axes), _settings(settings)
    lists = []
    for name in AXES:
        values = ax[name].values() if isinstance(ax[name], Span) else tuple(ax[name])
        if not values:
            raise OptionError(f"{name}: no values")
        lists.append([_check_value(name, v) for v in values])
    combos = itertools.product(*lists)
    return _unique(RunSpec(**dict(zip(AXES, combo, strict=True)), **st) for combo in combos)


def random_design(n: int, axes: Mapping[str, Any] | None = None, seed: int = 0,
                  **settings: Any) -> list[RunSpec]:  # fmt: skip
    """``n`` runs drawn with ``numpy.random.default_rng(seed)``: a :class:`Span` axis from its
    range (log-uniform when geometric), a sequence axis uniformly among its values.  The same
    arguments give the same runs; duplicates are dropped (so fewer than ``n`` may remain)."""
    if not (isinstance(n, int) and n >= 1):
        raise OptionError(f"sample: expected a number of runs >= 1, got {n!r}")
    ax, st = _axes(axes), _settings(settings)
    for name in AXES:  # check the values and ranges before drawing
        vals = ax[name]
        if isinstance(vals, Span):
            if name in ("scenario", "plant", "gains"):
                raise OptionError(f"{name}: expected names, got a numeric range")
            _check_value(name, vals.lo)
            _check_value(name, vals.hi)
        elif not tuple(vals):
            raise OptionError(f"{name}: no values")
        else:
            ax[name] = [_check_value(name, v) for v in vals]
    rng = np.random.default_rng(seed)
    specs = []
    for _ in range(n):
        row = {}
        for name in AXES:
            vals = ax[name]
            if isinstance(vals, Span):
                v = vals.draw(rng)
                row[name] = round(v) if name == "seed" else _check_value(name, v)
            else:
                row[name] = vals[int(rng.integers(len(vals)))]
        specs.append(RunSpec(**row, **st))
    return _unique(specs)


def parse_values(text: str, axis: str) -> tuple[Any, ...] | Span:
    """An axis' values from the command line: ``a,b,c`` (a list), ``LO:HI:N`` (N values,
    geometric for bandwidth, gamma, kappa and period, else even), ``LO:HI:N:log`` or
    ``LO:HI:N:lin`` (explicit spacing); ``LO:HI`` is a range for ``--sample``."""
    text = text.strip()
    if axis in ("scenario", "plant", "gains"):
        return tuple(x.strip() for x in text.split(",") if x.strip())
    if ":" in text:
        parts = text.split(":")
        spacing = None
        if parts[-1] in ("log", "lin"):
            spacing = parts.pop()
        if len(parts) not in (2, 3):
            raise OptionError(f"{axis}: expected LO:HI[:N[:log|lin]], got {text!r}")
        try:
            lo, hi = float(parts[0]), float(parts[1])
            n = int(parts[2]) if len(parts) == 3 else 0
        except ValueError:
            raise OptionError(f"{axis}: expected LO:HI[:N[:log|lin]], got {text!r}") from None
        if len(parts) == 3 and n < 1:
            raise OptionError(f"{axis}: expected a count N >= 1 in LO:HI:N, got {text!r}")
        log = (axis in _LOG_AXES) if spacing is None else spacing == "log"
        for v in (lo, hi):
            _check_value(axis, v)
        if log and lo <= 0:
            raise OptionError(f"{axis}: a geometric range needs LO > 0, got {text!r}")
        return Span(lo, hi, n, log)
    out = []
    for x in text.split(","):
        try:
            v = int(x) if axis == "seed" else float(x)
        except ValueError:
            raise OptionError(f"{axis}: expected numbers, got {text!r}") from None
        out.append(_check_value(axis, v))
    return tuple(out)


# ------------------------------------------------------------------------------ one run


def make_sweep_controller(spec: RunSpec, model, believed):
    """The adaptive controller of a run: the scenario's controller options
    (:func:`control.experiments.scenarios.make_controller`) with the run's gains; joint-by-joint feedback
    through the controller's ``shaping`` option (``"diagonal"`` or ``"constant"``)."""
    from control.experiments.scenarios import make_controller

    opts = {"zeta": spec.zeta, "gamma": spec.gamma, "gamma_friction": spec.gamma, "kappa": spec.kappa,
            "record_subnets": False, "shaping": spec.gains}  # fmt: skip
    return make_controller("adaptive", model, believed, spec.period_s, spec.perturb == 0.0,
                           spec.bandwidth_rad_s, spec.plant, **opts)  # fmt: skip


def _chatter(tau: np.ndarray, t: np.ndarray, limit: np.ndarray) -> float:
    """max over joints of RMS(Δ²τ) / (4 limit) over the second half of the run."""
    sel = tau[t >= t[-1] / 2] if t.size else tau
    if sel.shape[0] < 3:
        sel = tau
    if sel.shape[0] < 3:
        return 0.0
    d2 = np.diff(sel, 2, axis=0)
    return float(np.max(np.sqrt(np.mean(d2 * d2, axis=0)) / (4.0 * limit)))


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run one point of a sweep and return its row (:data:`COLUMNS`).

    Never raises for the run itself: an exception is recorded as an unstable run with the
    message in ``error`` (its results NaN)."""
    from control.core.gains import split_bandwidth

    t0 = time.perf_counter()
    row: dict[str, Any] = spec.params()
    row.update({k: math.nan for k in RESULTS})
    row.update(stable=False, completed=False, error="")
    try:
        lam, k = split_bandwidth(spec.bandwidth_rad_s, spec.zeta)
        row["lambda_1_s"], row["kv_1_s"] = _canon(lam), _canon(k)
        row.update(_simulate(spec))
    except Exception as exc:  # a failed run is a result (unstable), not a crashed sweep
        message = " ".join(f"{type(exc).__name__}: {exc}".split())
        row.update(stable=False, error=message[:500])
    row["wall_time_s"] = round(time.perf_counter() - t0, 4)
    return row


def _simulate(spec: RunSpec) -> dict[str, Any]:
    import youbot_model as ym
    from control.experiments import scenarios
    from control.sim.plants import make_plant
    from control.sim.simulation import SimConfig, simulate
    from youbot_model.perturb import perturbed_model

    sc = scenarios.get(spec.scenario)
    robot = ym.load(sc.base)
    setup = sc.build(robot)
    believed = perturbed_model(robot.model, spec.perturb, spec.seed) if spec.perturb > 0 else robot.model
    ctrl = make_sweep_controller(spec, robot.model, believed)
    guidance = None
    if setup.cartesian:
        from control.core.guidance import JacobianGuidance

        guidance = JacobianGuidance(robot.model, scenarios.TOOL)
    config = SimConfig(duration=spec.duration_s, period=spec.period_s, seed=spec.seed,
                       divergence=spec.divergence_rad, disturbances=setup.disturbances, progress=False,
                       weight_log_every=10**9)  # fmt: skip
    res = simulate(make_plant(spec.plant, robot), ctrl, setup.reference, config, guidance=guidance,
                   q0=setup.q0, dq0=setup.dq0)  # fmt: skip
    log, m = res.log, res.metrics
    t, e = log["t"], np.abs(log["e"])
    last = t >= t[-1] - spec.duration_s / 4 if t.size else np.zeros(0, dtype=bool)
    final = float(e[last].max()) if last.any() else math.nan
    chatter = _chatter(log["tau"], t, log["effort_limit"]) if t.size else math.nan
    completed = bool(m["stable"])
    stable = bool(completed and math.isfinite(final) and m["max_joint_error_rad"] < spec.divergence_rad
                  and math.isfinite(chatter) and chatter < spec.chatter_limit)  # fmt: skip
    return {"stable": stable, "completed": completed, "simulated_s": _canon(m["duration_s"]),
            "final_joint_error_rad": final, "max_joint_error_rad": float(m["max_joint_error_rad"]),
            "max_torque_ratio": float(m["max_torque_ratio"]), "torque_chatter": chatter}  # fmt: skip


# -------------------------------------------------------------------------------- table


def _format(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _parse(column: str, text: str) -> Any:
    kind = _TYPES.get(column, float)
    if kind is bool:
        if text not in ("true", "false"):
            raise ValueError(text)
        return text == "true"
    return kind(text)


def _line(row: Mapping[str, Any]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_format(row[c]) for c in COLUMNS])
    return buf.getvalue()


class TableError(OptionError):
    """A table file that is not a sweep table of this version (other columns)."""


def read_table(path: str | Path, repair: bool = False) -> list[dict[str, Any]]:
    """The rows of a sweep table, typed (a missing file: no rows).

    A line cut off by an interruption (no newline at its end, or a wrong number of fields) is
    dropped, and so is a second row of a run id; with ``repair`` the file is then rewritten
    without them (atomically), ready to be appended to.

    Raises:
        TableError: the header is not :data:`COLUMNS`.
    """
    path = Path(path)
    if not path.exists() or path.stat().st_size == 0:
        return []
    with open(path, encoding="utf-8", newline="") as f:
        text = f.read()
    clean = text.endswith("\n")
    lines = text.splitlines(keepends=True)
    if not clean:  # the last line was being written when the sweep stopped
        lines = lines[:-1]
    rows, seen = [], set()
    header = next(csv.reader(lines[:1]), None)
    if header is None:
        if not clean and repair:
            path.write_text("", encoding="utf-8")
        return []
    if tuple(header) != COLUMNS:
        raise TableError(f"{path}: not a sweep table of this version (its columns differ); "
                         "use another --table")  # fmt: skip
    for fields in csv.reader(lines[1:]):
        try:
            if len(fields) != len(COLUMNS):
                raise ValueError("fields")
            row = {c: _parse(c, f) for c, f in zip(COLUMNS, fields, strict=True)}
        except ValueError:
            clean = False
            continue
        if row["run_id"] in seen:
            clean = False
            continue
        seen.add(row["run_id"])
        rows.append(row)
    if repair and not clean:
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(_line(dict(zip(COLUMNS, COLUMNS, strict=True))) + "".join(_line(r) for r in rows),
                       encoding="utf-8")  # fmt: skip
        os.replace(tmp, path)
    return rows


class _Writer:
    """Appends rows to the table, one flushed line each (the header first on a new file)."""

    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        new = not path.exists() or path.stat().st_size == 0
        self.f = open(path, "a", encoding="utf-8", newline="")  # closed by close()
        if new:
            self.f.write(_line(dict(zip(COLUMNS, COLUMNS, strict=True))))
            self.f.flush()

    def write(self, row: Mapping[str, Any]) -> None:
        self.f.write(_line(row))
        self.f.flush()

    def close(self) -> None:
        self.f.close()


# ---------------------------------------------------------------------------- executors


class SweepResult(NamedTuple):
    """What :func:`run_sweep` did.

    Attributes:
        rows: the design's rows found in the table (earlier and new), sorted by run id.
        ran: runs completed and written by this call.
        skipped: runs already in the table.
        pending: runs of the design not in the table (``limit`` reached, or lost).
        lost: runs whose execution failed outside the run (a worker died): not written, so
            a new sweep on the table runs them again.
    """

    rows: list[dict[str, Any]]
    ran: int
    skipped: int
    pending: int
    lost: int


def run_sweep(
    specs: Sequence[RunSpec],
    table: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    limit: int | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> SweepResult:
    """Run the design's runs that the table lacks, appending each row as it finishes.

    Args:
        specs: the design (:func:`grid`, :func:`random_design`).
        table: the CSV file (created with its header; an existing one is resumed).
        workers: local processes (default ``os.cpu_count()``; 1 runs in this process).
        scheduler: the address of a running Dask scheduler (``tcp://HOST:PORT``): the runs are
            submitted to its workers instead (they need this package installed).
        progress: show a tqdm progress bar (None: on a terminal).
        limit: run at most this many new runs (the rest stay pending).
        on_row: called with each new row after it is written.

    Raises:
        TableError: the table is not a sweep table.  Exceptions of ``on_row`` and
        ``KeyboardInterrupt`` stop the sweep after the rows already written (the pending
        local runs are cancelled).
    """
    table = Path(table)
    specs = _unique(specs)
    done = {r["run_id"] for r in read_table(table, repair=True)}
    todo = [s for s in specs if s.run_id not in done]
    skipped = len(specs) - len(todo)
    if limit is not None:
        todo = todo[:max(int(limit), 0)]
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, int) and workers >= 1):
        raise OptionError(f"workers: expected an integer >= 1, got {workers!r}")
    from tqdm import tqdm

    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(total=len(specs), initial=skipped, unit="run", disable=not show, dynamic_ncols=True,
               desc=f"sweep -> {table.name}")  # fmt: skip
    writer = _Writer(table)
    counts = {"ran": 0, "lost": 0}

    def accept(row: dict[str, Any]) -> None:
        writer.write(row)
        counts["ran"] += 1
        bar.update(1)
        if on_row is not None:
            on_row(row)

    try:
        if not todo:
            pass
        elif scheduler is not None:
            counts["lost"] = _run_dask(todo, scheduler, accept)
        elif workers == 1:
            for s in todo:
                accept(run_one(s))
        else:
            counts["lost"] = _run_processes(todo, workers, accept)
    finally:
        writer.close()
        bar.close()
    ids = {s.run_id for s in specs}
    rows = sorted((r for r in read_table(table) if r["run_id"] in ids), key=lambda r: r["run_id"])
    return SweepResult(rows, counts["ran"], skipped, len(specs) - len(rows), counts["lost"])


def _ignore_sigint() -> None:
    """Worker processes leave Ctrl-C to the sweep, which cancels the pending runs and keeps
    the rows written (a worker hit by SIGINT would print a traceback and break the pool)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_processes(todo: Sequence[RunSpec], workers: int, accept: Callable[[dict], None]) -> int:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    lost = 0
    # "spawn": fresh interpreters, safe whatever threads this process runs (a Dask client, tqdm)
    pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)), initializer=_ignore_sigint,
                               mp_context=multiprocessing.get_context("spawn"))  # fmt: skip
    try:
        futures = [pool.submit(run_one, s) for s in todo]
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception:  # the worker died (BrokenProcessPool): the run stays pending
                lost += 1
                continue
            accept(row)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return lost


def _run_dask(todo: Sequence[RunSpec], scheduler: str, accept: Callable[[dict], None]) -> int:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise OptionError("--scheduler needs Dask: pip install 'dask[distributed]'") from None
    try:
        client = Client(scheduler, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise OptionError(f"cannot connect to the Dask scheduler {scheduler}: {exc}") from None
    lost = 0
    futures = []
    try:
        futures = [client.submit(run_one, s, key=f"youbot-sweep-{s.run_id}", pure=False) for s in todo]
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception:  # a worker died or the task could not run: the run stays pending
                lost += 1
                continue
            finally:
                fut.release()
            accept(row)
    finally:
        client.cancel([f for f in futures if not f.done()])
        client.close()
    return lost


# ----------------------------------------------------------------------------- analysis


def _groups(rows: Sequence[Mapping[str, Any]], *keys: str) -> dict[tuple, list[Mapping[str, Any]]]:
    """Rows grouped by the values of ``keys``, sorted (gains in the order of :data:`GAINS`)."""
    out: dict[tuple, list] = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    order = {g: i for i, g in enumerate(GAINS)}

    def rank(item: tuple) -> tuple:
        return tuple((order.get(v, len(GAINS)), v) if k == "gains" else v
                     for k, v in zip(keys, item[0], strict=True))  # fmt: skip

    return dict(sorted(out.items(), key=rank))


class _Cells(NamedTuple):
    """The bandwidth cells of the maps and bands: ``edges`` (n + 1) and ``labels`` (n), the
    bandwidth a cell stands for."""

    edges: np.ndarray
    labels: np.ndarray

    def index(self, bandwidth: object) -> np.ndarray:
        i = np.searchsorted(self.edges, np.asarray(bandwidth, dtype=np.float64), side="right") - 1
        return np.clip(i, 0, self.labels.size - 1)


def _bandwidth_cells(values: Sequence[float], max_unique: int = 40, n_bins: int = 20) -> _Cells:
    """One cell per grid value (edges at the geometric mid-points between them), or ``n_bins``
    log bins labelled by their geometric centres when there are more than ``max_unique``
    values (random designs)."""
    u = np.unique(np.asarray(values, dtype=np.float64))
    if u.size > max_unique:
        edges = np.geomspace(u[0], u[-1] * (1 + 1e-12), n_bins + 1)
        return _Cells(edges, np.sqrt(edges[1:] * edges[:-1]))
    if u.size == 1:
        return _Cells(np.array([u[0] / 1.2, u[0] * 1.2]), u)
    mid = np.sqrt(u[1:] * u[:-1])
    return _Cells(np.concatenate([[u[0] ** 2 / mid[0]], mid, [u[-1] ** 2 / mid[-1]]]), u)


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


def _stable_by_bandwidth(rows: Sequence[Mapping[str, Any]], cells: _Cells):
    """(bandwidths of the cells with runs, their stable fraction, whether all are stable)."""
    idx = cells.index([r["bandwidth_rad_s"] for r in rows])
    ok = np.array([bool(r["stable"]) for r in rows], dtype=float)
    n = np.bincount(idx, minlength=cells.labels.size)
    s = np.bincount(idx, weights=ok, minlength=cells.labels.size)
    keep = n > 0
    frac = s[keep] / n[keep]
    return cells.labels[keep], frac, frac == 1.0


def _y_cells(values: Sequence[float], axis: str, max_unique: int = 12, n_bins: int = 8):
    """(value -> row index, row labels) of a map's second axis: one row per value, or
    ``n_bins`` bins (geometric for the log axes when positive) when there are more than
    ``max_unique`` values (random designs)."""
    u = sorted(set(values))
    if len(u) <= max_unique:
        where = {v: i for i, v in enumerate(u)}
        return where.__getitem__, [f"{v:g}" for v in u]
    lo, hi = float(u[0]), float(u[-1])
    geometric = axis in _LOG_AXES and lo > 0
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
    cells = _bandwidth_cells([r["bandwidth_rad_s"] for r in rows])
    out["bandwidth_grid_rad_s"] = [float(c) for c in cells.labels]
    out["by"] = by
    spans: dict[tuple, dict] = {}
    for (gains, period), group in _groups(rows, "gains", "period_s").items():
        centers, _, ok = _stable_by_bandwidth(group, cells)
        entry = {"gains": gains, "period_s": period, "n_runs": len(group), **_band(centers, ok)}
        if by is not None:
            entry[f"by_{by}"] = {}
            for (value,), sub in _groups(group, by).items():
                c2, _, ok2 = _stable_by_bandwidth(sub, cells)
                b = _band(c2, ok2)
                entry[f"by_{by}"][_format(value)] = {"band_rad_s": b["band_rad_s"], "span": b["span"]}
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


# -------------------------------------------------------------------------------- plots


DPI = 110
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
    cells = _bandwidth_cells([r["bandwidth_rad_s"] for r in rows])
    edges = cells.edges
    errs = [r["final_joint_error_rad"] for r in rows if r["stable"] and r["final_joint_error_rad"] > 0]
    lo, hi = (min(errs), max(errs)) if errs else (1e-6, 1.0)
    norm = LogNorm(vmin=lo, vmax=max(hi, lo * 10))
    y_index, y_labels = _y_cells([r[y_axis] for r in rows], y_axis) if y_axis else (lambda v: 0, [""])
    written = []
    for (gains, period), group in _groups(rows, "gains", "period_s").items():
        nx, ny = edges.size - 1, len(y_labels)
        val = np.full((ny, nx), np.nan)
        n_all, n_ok = np.zeros((ny, nx), int), np.zeros((ny, nx), int)
        for r in group:
            i = y_index(r[y_axis]) if y_axis else 0
            j = int(cells.index(r["bandwidth_rad_s"]))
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
        fig.savefig(path, dpi=DPI)
        written.append(path)
    fig = _figure(8.0, 4.5, left=0.9, right=0.3, top=0.5, bottom=0.6)
    ax = fig.add_subplot()
    styles = ["-", "--", ":", "-."]
    periods = sorted({r["period_s"] for r in rows})
    for (gains, period), group in _groups(rows, "gains", "period_s").items():
        c, frac, _ = _stable_by_bandwidth(group, cells)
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
    fig.savefig(path, dpi=DPI)
    written.append(path)
    return written


# --------------------------------------------------------------------------------- tool




_positive_int = _arg_type(int, lambda v: v > 0, "a positive integer")
_nonneg_int = _arg_type(int, lambda v: v >= 0, "an integer >= 0")
_positive_float = _arg_type(float, lambda v: math.isfinite(v) and v > 0, "a positive number")

_FLAGS = {"scenario": "--scenario", "plant": "--plant", "gains": "--gains", "bandwidth_rad_s": "--bandwidth",
          "zeta": "--zeta", "gamma": "--gamma", "kappa": "--kappa", "period_s": "--period",
          "perturb": "--perturb", "seed": "--seed"}  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    p = ToolParser(prog="sweep", description="Gain maps: sweep the adaptive controller's gains over a "
                "scenario, record stability and final error per run, draw the maps.")  # fmt: skip
    axes = p.add_argument_group("swept axes (a,b,c = values; LO:HI:N = N values, geometric for "
                                "bandwidth/gamma/kappa/period; add :lin or :log to choose)")  # fmt: skip
    axes.add_argument("--scenario", default="frantic", help="scenario name(s) (default frantic)")
    axes.add_argument("--plant", default="pinocchio", help="pinocchio and/or mujoco (default pinocchio)")
    axes.add_argument("--gains", default="inertia,diagonal",
                      help="inertia, diagonal and/or constant (default inertia,diagonal)")
    axes.add_argument("--bandwidth", default="5:2000:25", help="ω [rad/s] (default 5:2000:25)")
    axes.add_argument("--zeta", default="1", help="damping ratio ζ >= 1, sets Λ (default 1)")
    axes.add_argument("--gamma", default="200", help="adaptation gain γ (default 200)")
    axes.add_argument("--kappa", default="1e-8", help="e-modification κ (default 1e-8)")
    axes.add_argument("--period", default="0.001,0.0025", help="control period T [s] (default 0.001,0.0025)")
    axes.add_argument("--perturb", default="0.5", help="parameter error fraction in [0, 0.9] (default 0.5)")
    axes.add_argument("--seed", default="0", help="seed of the perturbation (default 0)")
    p.add_argument("--duration", type=_positive_float, default=DEFAULT_SETTINGS["duration_s"],
                   help="simulated seconds per run (default 2)")  # fmt: skip
    p.add_argument("--divergence", type=_positive_float, default=DEFAULT_SETTINGS["divergence_rad"],
                   help="joint error [rad] that stops a run as unstable (default 1)")  # fmt: skip
    p.add_argument("--chatter", type=_positive_float, default=DEFAULT_SETTINGS["chatter_limit"],
                   help="torque chatter bound, fraction of the effort limit (default 0.05)")  # fmt: skip
    p.add_argument("--sample", type=_positive_int, metavar="N",
                   help="a random design of N runs instead of the grid (drawn from the LO:HI ranges)")
    p.add_argument("--design-seed", type=_nonneg_int, default=0, help="seed of --sample (default 0)")
    p.add_argument("--workers", type=_positive_int, default=None,
                   help="local processes (default: the number of CPUs; 1 = in this process)")  # fmt: skip
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask cluster instead")
    p.add_argument("--limit", type=_nonneg_int, help="run at most N new runs now (resume later)")
    p.add_argument("--out", default="out/sweep", help="directory of the maps and summary (default out/sweep)")
    p.add_argument("--table", help="the CSV table (default OUT/runs.csv); an existing one is resumed")
    p.add_argument("--map-y", choices=MAP_AXES, help="second axis of the maps (default: the first varied)")
    p.add_argument("--no-maps", action="store_true", help="only run; no maps, no summary")
    p.add_argument("--dry-run", action="store_true", help="print the number of runs and stop")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _design(args: argparse.Namespace) -> list[RunSpec]:
    axes = {axis: parse_values(getattr(args, flag[2:]), axis) for axis, flag in _FLAGS.items()}
    settings = {"duration_s": args.duration, "divergence_rad": args.divergence, "chatter_limit": args.chatter}
    if args.sample:
        return random_design(args.sample, axes, seed=args.design_seed, **settings)
    return grid(axes, **settings)


def _jsonable(x: Any) -> Any:
    """``x`` with non-finite floats as strings ("inf") and numpy scalars as Python ones."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return x


def _report(summary: dict[str, Any]) -> str:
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


def main(argv: list[str] | None = None) -> int:
    """``tools/sweep.py``: exit status 0 when every run of the design is in the table, 1 when
    some are pending (``--limit``, or runs lost with a worker), 2 for a user error, 130 when
    interrupted (the table keeps the rows written: run the same command again to resume)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # usage errors: argparse printed one line; --help: 0
        return int(exc.code or 0)
    try:
        specs = _design(args)
        table = Path(args.table) if args.table else Path(args.out) / "runs.csv"
        if args.dry_run:
            print(f"{len(specs)} runs; table {table}")
            return 0
        try:
            res = run_sweep(specs, table, workers=args.workers, scheduler=args.scheduler,
                            progress=False if args.no_progress else None, limit=args.limit)  # fmt: skip
        except KeyboardInterrupt:
            n = len(read_table(table))
            print(f"sweep: interrupted; {table} holds {n} rows: run the same command again to resume",
                  file=sys.stderr)  # fmt: skip
            return 130
        print(f"sweep: {len(specs)} runs: {res.ran} run now, {res.skipped} already in {table}, "
              f"{res.pending} pending" + (f" ({res.lost} lost with their worker)" if res.lost else ""))
        if not args.no_maps and res.rows:
            summary = summarize(res.rows, by=args.map_y)
            files = plot_maps(res.rows, args.out, y_axis=args.map_y)
            path = Path(args.out) / "summary.json"
            path.write_text(json.dumps(_jsonable(summary), indent=1, allow_nan=False) + "\n")
            print(_report(summary))
            print(f"  maps: {', '.join(str(f) for f in files)}; summary: {path}")
        return 0 if res.pending == 0 else 1
    except USER_ERRORS as exc:
        return report_user_error("sweep", exc)
