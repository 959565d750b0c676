"""The design of a sweep: the axes, one run's parameters (:class:`RunSpec`), a grid
(:func:`grid`) or a seeded random sample (:func:`random_design`) of them, and the axes' values
as the command line writes them (:func:`parse_values`).

Every value is checked against its axis' range and rounded (:func:`canonical`) before it becomes
part of a run, so a run's id (:attr:`RunSpec.run_id`, a hash of its parameters) is the same in
every sweep, on every machine.

A design is held to a budget before it is built (:func:`check_design`): at most
:data:`MAX_RUNS` runs (a grid's size is the product of its axes' lengths, computed without
listing the grid; ``--sample N`` is N) and an estimated run time (:func:`estimated_seconds`, on
one CPU) of at most :data:`TIME_BUDGET`; ``force=True`` (the tool's ``--force``) goes past both.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from youbot_model.budget import format_count, format_duration
from youbot_model.exceptions import OptionError, UnknownNameError

__all__ = ["AXES", "COLUMNS", "DEFAULT_AXES", "DEFAULT_SETTINGS", "GAINS", "LOG_AXES", "MAP_AXES", "MAX_RUNS",
           "MAX_SPAN_COUNT", "RESULTS", "RUN_COST_S", "SETTINGS", "STEP_COST_S", "TIME_BUDGET", "RunSpec",
           "Span", "canonical", "check_design", "design_size", "estimated_seconds", "grid", "parse_values",
           "random_design", "unique_specs"]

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

#: Numeric axes that can be the second axis of a map.
MAP_AXES = ("perturb", "zeta", "gamma", "kappa", "seed")
#: Axes drawn on a logarithmic scale, and whose ``LO:HI:N`` ranges are geometric by default.
LOG_AXES = ("bandwidth_rad_s", "gamma", "kappa", "period_s")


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
            return (canonical(self.lo),)
        v = np.geomspace(self.lo, self.hi, self.n) if self.log else np.linspace(self.lo, self.hi, self.n)
        return tuple(canonical(x) for x in v)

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


def canonical(x: float) -> float:
    """``x`` rounded to 12 significant digits: the one spelling of a value in run ids and tables
    (so that ``0.0025`` and ``2.5e-3`` are the same run)."""
    return float(f"{float(x):.12g}")


@dataclass(frozen=True)
class RunSpec:
    """One run's parameters (the axes of :mod:`control.experiments.sweep` and the
    settings); ``run_id`` identifies it."""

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


def _choices(axis: str) -> tuple[str, ...]:
    from control.experiments.scenarios import SCENARIOS
    from control.sim.plants import KINDS

    return {"scenario": tuple(SCENARIOS), "plant": KINDS, "gains": GAINS}[axis]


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
    return canonical(x)


def _axes(axes: Mapping[str, Any] | None) -> dict[str, Any]:
    out = dict(DEFAULT_AXES)
    for name, values in (axes or {}).items():
        if name not in AXES:
            raise UnknownNameError("axis", name, AXES)
        if isinstance(values, (str, int, float)):
            values = (values,)
        out[name] = values
    return out


def _settings(settings: Mapping[str, Any]) -> dict[str, Any]:
    """The settings (floats) as keyword arguments of :class:`RunSpec`."""
    out: dict[str, Any] = dict(DEFAULT_SETTINGS)
    for name, v in settings.items():
        if name not in SETTINGS:
            raise UnknownNameError("setting", name, SETTINGS)
        out[name] = _check_value(name, v)
    return out


# ------------------------------------------------------------------------------- budget

#: Most runs a design may have (checked before it is built; ``force`` goes past it).
MAX_RUNS = 100_000
#: Most estimated run time [s] of a design, on one CPU (24 h; ``force`` goes past it).
TIME_BUDGET = 86400.0
#: Most values of one grid axis, ``LO:HI:N`` (checked by :func:`parse_values`): listing 1e9 values
#: already takes 8 GB of float64, far past the memory budget, and the run budget refuses much
#: fewer unless ``force``; a larger N is a typo (and a count of hundreds of digits overflows a float).
MAX_SPAN_COUNT = 10**9
#: Estimated time of one control period of a run [s]: the Pinocchio plant with the adaptive
#: controller took 130–280 µs per period (2 s runs, 1 and 2.5 ms, inertia and diagonal gains,
#: on a loaded 2-core machine); MuJoCo about twice that.
STEP_COST_S = 2e-4
#: Estimated fixed time of one run [s] (the model, the controller and its gains).
RUN_COST_S = 0.05


def _axis_size(values: Any) -> int:
    """How many values an axis has in a grid (a :class:`Span`'s count, without listing it)."""
    if isinstance(values, Span):
        return max(int(values.n), 0)
    if isinstance(values, (str, int, float)):
        return 1
    return len(tuple(values))


def design_size(axes: Mapping[str, Any] | None = None, sample: int | None = None) -> int:
    """The number of runs of a design before duplicates are dropped: ``sample`` (a random
    design), else the grid's size, the product of its axes' lengths (:data:`DEFAULT_AXES` for
    those not given), computed without listing the grid."""
    if sample is not None:
        return int(sample)
    return math.prod(_axis_size(v) for v in _axes(axes).values())


def _mean_inverse_period(values: Any) -> float:
    """The mean of 1/T [1/s] over the period axis' values: of a list, of a grid's values, or
    of the distribution a random design draws a :class:`Span` from."""
    if not isinstance(values, Span):
        vals = (values,) if isinstance(values, (int, float)) else tuple(values)
        return sum(1.0 / float(v) for v in vals) / len(vals) if vals else 0.0
    lo, hi = float(values.lo), float(values.hi)
    if not (math.isfinite(lo) and lo > 0 and hi >= lo):
        return math.inf
    if hi == lo:
        return 1.0 / lo
    return (1.0 / lo - 1.0 / hi) / math.log(hi / lo) if values.log else math.log(hi / lo) / (hi - lo)


def estimated_seconds(axes: Mapping[str, Any] | None = None, sample: int | None = None,
                      duration_s: float = DEFAULT_SETTINGS["duration_s"]) -> float:  # fmt: skip
    """The design's estimated run time [s] on one CPU: runs × (:data:`RUN_COST_S` +
    ``duration_s`` × mean(1/T) × :data:`STEP_COST_S`), the mean over the period axis (its grid
    values, or the distribution ``sample`` draws from)."""
    ax = _axes(axes)
    inverse = _mean_inverse_period(ax["period_s"])
    return design_size(axes, sample) * (RUN_COST_S + float(duration_s) * inverse * STEP_COST_S)


def check_design(axes: Mapping[str, Any] | None = None, sample: int | None = None, force: bool = False,
                 **settings: Any) -> None:  # fmt: skip
    """Refuse a design over the budget before it is built: more than :data:`MAX_RUNS` runs,
    or an estimated run time (:func:`estimated_seconds`) above :data:`TIME_BUDGET`.

    Args:
        axes: the axes as :func:`grid` takes them; sample: the runs of a random design (None: the
            grid).
        force: go past the budget (the tool's ``--force``).
        **settings: ``duration_s`` (default :data:`DEFAULT_SETTINGS`) and the other settings.

    Raises:
        OptionError: the count or the time over the budget; the message gives both figures and
            the budget.
    """
    if force:
        return
    n = design_size(axes, sample)
    what = f"--sample {format_count(n)}" if sample is not None else "the grid"
    if n > MAX_RUNS:
        raise OptionError(f"{what}: {format_count(n, exact_below=1e6)} runs, more than the budget of "
                          f"{MAX_RUNS} runs (--force goes past it)")  # fmt: skip
    duration = float(settings.get("duration_s", DEFAULT_SETTINGS["duration_s"]))
    seconds = estimated_seconds(axes, sample, duration)
    if not seconds <= TIME_BUDGET:
        raise OptionError(f"{what}: {format_count(n)} runs of duration {duration:g} s are estimated at "
                          f"{format_duration(seconds)} of run time (one CPU), more than the "
                          f"{format_duration(TIME_BUDGET)} budget (--force goes past it)")  # fmt: skip


def unique_specs(specs: Iterable[RunSpec]) -> list[RunSpec]:
    """``specs`` without repeated runs (the same :attr:`RunSpec.run_id`), in their order."""
    seen: set[str] = set()
    out = []
    for s in specs:
        if s.run_id not in seen:
            seen.add(s.run_id)
            out.append(s)
    return out


def grid(axes: Mapping[str, Any] | None = None, force: bool = False, **settings: Any) -> list[RunSpec]:
    """Every combination of the axes' values, in a fixed order (:data:`AXES`, last fastest).

    Args:
        axes: per axis of :data:`AXES`, a sequence of values or a :class:`Span` (with a count);
            the axes not given take :data:`DEFAULT_AXES`.
        force: go past the budget of :func:`check_design` (checked first).
        **settings: ``duration_s``, ``divergence_rad``, ``chatter_limit`` (default
            :data:`DEFAULT_SETTINGS`).

    Raises:
        OptionError, UnknownNameError: a value outside its axis' range, an unknown name, a
            design over the budget.
    """
    ax, st = _axes(axes), _settings(settings)
    check_design(axes, force=force, **st)
    lists = []
    for name in AXES:
        values = ax[name].values() if isinstance(ax[name], Span) else tuple(ax[name])
        if not values:
            raise OptionError(f"{name}: no values")
        lists.append([_check_value(name, v) for v in values])
    combos = itertools.product(*lists)
    return unique_specs(RunSpec(**dict(zip(AXES, combo, strict=True)), **st) for combo in combos)


def random_design(n: int, axes: Mapping[str, Any] | None = None, seed: int = 0, force: bool = False,
                  **settings: Any) -> list[RunSpec]:  # fmt: skip
    """``n`` runs drawn with ``numpy.random.default_rng(seed)``: a :class:`Span` axis from its
    range (log-uniform when geometric), a sequence axis uniformly among its values.  The same
    arguments give the same runs; duplicates are dropped (so fewer than ``n`` may remain).
    The budget of :func:`check_design` is checked first (``force`` goes past it)."""
    if isinstance(n, bool) or not (isinstance(n, int) and n >= 1):
        raise OptionError(f"sample: expected a number of runs >= 1, got {n!r}")
    ax, st = _axes(axes), _settings(settings)
    check_design(axes, sample=n, force=force, **st)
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
        row: dict[str, Any] = {}
        for name in AXES:
            vals = ax[name]
            if isinstance(vals, Span):
                v = vals.draw(rng)
                row[name] = round(v) if name == "seed" else _check_value(name, v)
            else:
                row[name] = vals[int(rng.integers(len(vals)))]
        specs.append(RunSpec(**row, **st))
    return unique_specs(specs)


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
        if n > MAX_SPAN_COUNT:
            raise OptionError(f"{axis}: expected a count N of at most {MAX_SPAN_COUNT} in "
                              f"LO:HI:N, got N = {format_count(n)}")  # fmt: skip
        log = (axis in LOG_AXES) if spacing is None else spacing == "log"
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

