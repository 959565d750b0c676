"""The thesis' controller beside ours: ``thesis-fln`` and the regressor law, side by side.

Three measures, each from the code that owns it:

* tracking: the scenarios ``circle20``, ``circle90``, ``line300`` and ``frantic``
  (:data:`CASES`) on both plants (:data:`PLANTS`) with a ±50 % parameter error
  (``perturb=0.5``, seed 0, params=kuka), run by
  :func:`control.experiments.scenarios.run_scenario` for each controller of :data:`COMPARED`:
  the final and the maximum joint error [rad] (the largest |q_d − q| over every joint in the last
  quarter of the run, and over the whole run), stability and saturation episodes
  (:func:`run_beside`); ``quick`` runs only :data:`QUICK_RUNS`, short;
* size: the number of weights of each controller, and of those that adapt (adaptation gain
  > 0), read from the controller objects for the arm of each scenario (:func:`parameter_counts`);
* step time: the benchmark's own measurement,
  :func:`control.experiments.bench.fast.time_controller_steps` (the median time of one control
  step and of the torque alone [µs], regressor law compiled and on the Python code, thesis-fln
  in numpy, one after the other in one run; :func:`step_times`).

:func:`beside_entry` turns them into the page's entry, with a one-line verdict.  Nothing here
writes files.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

import youbot_model as ym
from control.experiments.bench.cases import Case
from control.experiments.bench.fast import time_controller_steps
from control.experiments.bench.machine import machine
from control.experiments.controllers import make_controller
from control.experiments.reproduction.closed_loop import QUICK_DURATION, error_window, quiet
from control.experiments.reproduction.entry import Entry, markdown_table
from control.experiments.scenarios import get, run_scenario
from youbot_model.exceptions import YoubotError

__all__ = [
    "CASES",
    "COLUMNS",
    "COMPARED",
    "KEY",
    "PARAMS",
    "PERTURB",
    "PLANTS",
    "QUICK_RUNS",
    "STEP_REPEAT",
    "Beside",
    "Count",
    "RunRow",
    "StepRow",
    "beside_entry",
    "parameter_counts",
    "reproduce_beside",
    "run_beside",
    "step_times",
]

#: The entry's key (its heading and summary row).
KEY = "The thesis' controller beside ours"
#: The two controllers: the thesis' functional-link network, then the regressor law.
COMPARED = ("thesis-fln", "adaptive")
#: The scenarios run (each with its own duration and arm).
CASES = ("circle20", "circle90", "line300", "frantic")
#: The plants every scenario runs on.
PLANTS = ("pinocchio", "mujoco")
#: The controllers' parameter error (every parameter scaled by a seeded factor in [0.5, 1.5]).
PERTURB = 0.5
#: The plant's parameter set.
PARAMS = "kuka"
#: The (scenario, plant) runs of ``quick`` (each :data:`QUICK_DURATION` s, both controllers).
QUICK_RUNS = (("line300", "pinocchio"),)
#: (calls, warm-up calls) per timed quantity: full (the benchmark's defaults), quick.
STEP_REPEAT = {"full": (5000, 200), "quick": (20, 3)}


#: The columns of the runs' table.
COLUMNS = ("scenario", "joints", "plant", "controller", "max |e| last quarter [rad]", "max |e| [rad]",
           "stable", "saturation episodes")  # fmt: skip


class RunRow(NamedTuple):
    """One run's numbers (``error``: the message of a run that raised, the numbers then nan)."""

    case: str
    joints: int
    plant: str
    controller: str
    duration_s: float
    final_error_rad: float
    max_error_rad: float
    stable: bool
    saturation_episodes: int
    error: str | None = None


class Count(NamedTuple):
    """A controller's size on one arm: its weights and those with an adaptation gain > 0."""

    joints: int
    controller: str
    weights: int
    adapting: int


class StepRow(NamedTuple):
    """The median times [µs] of one controller on one arm (:func:`time_controller_steps`): the
    control step in wall time and in this thread's CPU time (without the preemption by other
    jobs), the torque alone in wall time."""

    joints: int
    controller: str
    code: str
    step_us: float
    step_cpu_us: float
    torque_us: float


class Beside(NamedTuple):
    """Everything of the entry: runs, counts, step times, the machine they were timed on."""

    runs: list[RunRow]
    counts: list[Count]
    steps: list[StepRow]
    machine: dict[str, Any]
    quick: bool
    repeat: int


def _bases() -> list[str]:
    """The youBot variants of :data:`CASES`, fewest joints first."""
    bases = dict.fromkeys(get(c).base for c in CASES)
    return sorted(bases, key=lambda base: ym.load(base, PARAMS).model.nv)


def run_beside(quick: bool = False) -> list[RunRow]:
    """Run :data:`CASES` × :data:`PLANTS` × :data:`COMPARED` (``quick``: :data:`QUICK_RUNS`, each
    :data:`QUICK_DURATION` s), keeping each run's numbers only (not its log)."""
    pairs = QUICK_RUNS if quick else tuple((c, p) for c in CASES for p in PLANTS)
    out = []
    for case, plant in pairs:
        joints = ym.load(get(case).base, PARAMS).model.nv
        duration = QUICK_DURATION if quick else float(get(case).duration)
        for c in COMPARED:
            run = functools.partial(run_scenario, case, plant=plant, controller=c, perturb=PERTURB,
                                    params=PARAMS, duration=duration, progress=False)  # fmt: skip
            try:
                result = quiet(run)
            except (YoubotError, ArithmeticError, np.linalg.LinAlgError) as exc:
                nan = math.nan
                out.append(RunRow(case, joints, plant, c, duration, nan, nan, False, 0,
                                  f"{type(exc).__name__}: {exc}"))  # fmt: skip
                continue
            m, t_end = result.metrics, float(result.log["t"][-1])
            final = error_window(result, 0.75 * t_end, t_end + 1.0)
            out.append(RunRow(case, joints, plant, c, duration, final, float(m["max_joint_error_rad"]),
                              bool(m["stable"]), int(m.get("saturation_episodes", 0))))  # fmt: skip
    return out


def parameter_counts() -> list[Count]:
    """The weights of each controller of :data:`COMPARED` (``weights_vector``) and those that adapt
    (``gamma_vector > 0``), on the arm of each scenario of :data:`CASES`."""
    out = []
    for base in _bases():
        model = ym.load(base, PARAMS).model
        for c in COMPARED:
            ctrl = make_controller(c, model, model, 1e-3, False)
            w, g = np.asarray(ctrl.weights_vector), np.asarray(ctrl.gamma_vector)
            out.append(Count(model.nv, c, int(w.size), int(np.count_nonzero(g > 0))))
    return out


def step_times(quick: bool = False) -> tuple[list[StepRow], int]:
    """(the median step and torque times [µs] of both controllers on the arm of each scenario,
    the calls per quantity), measured by :func:`time_controller_steps`."""
    n, warmup = STEP_REPEAT["quick" if quick else "full"]
    rows = []
    for base in _bases():
        case = Case(base, False, 64 if quick else 1000)
        t = time_controller_steps(case, n, warmup)
        compiled = "compiled" if case.ctrl.compiled else "Python (no compiled kernel)"
        for controller, code, suffix, step_key in (
            ("adaptive", compiled, "", "control_step_composed"),
            ("adaptive", "Python", "_python", "control_step_python"),
            ("thesis-fln", "numpy", "_thesis_fln", "control_step_thesis_fln"),
        ):
            if step_key in t:
                step = t[step_key]
                rows.append(StepRow(case.nv, controller, code, step["median_us"], step["cpu_median_us"],
                                    t[f"torque{suffix}"]["median_us"]))  # fmt: skip
    return rows, n


def reproduce_beside(quick: bool = False) -> Beside:
    """The runs, the counts and the step times (:func:`run_beside`, :func:`parameter_counts`,
    :func:`step_times`) with the machine the times were measured on."""
    runs = run_beside(quick)
    counts = parameter_counts()
    steps, n = step_times(quick)
    return Beside(runs, counts, steps, machine(), quick, n)


def _geomean(x: Sequence[float]) -> float:
    return math.exp(sum(math.log(v) for v in x) / len(x)) if x else math.nan


def _count(b: Beside, joints: int, controller: str, field: str) -> float:
    """``field`` (``"weights"`` or ``"adapting"``) of ``controller`` on ``joints`` joints (nan: none)."""
    hits = [float(getattr(c, field)) for c in b.counts if (c.joints, c.controller) == (joints, controller)]
    return hits[0] if hits else math.nan


def _step(b: Beside, joints: int, controller: str, code: str) -> float:
    """The median CPU time [µs] of a control step of ``controller`` in ``code`` on ``joints`` joints
    (nan: none)."""
    hits = [s.step_cpu_us for s in b.steps if (s.joints, s.controller, s.code) == (joints, controller, code)]
    return hits[0] if hits else math.nan


def _verdict(b: Beside) -> tuple[str, str]:
    fln, ada = COMPARED
    by = {(r.case, r.plant, r.controller): r for r in b.runs}
    pairs = [(by[(c, p, fln)], by[(c, p, ada)]) for c, p, k in by if k == fln and (c, p, ada) in by]
    both = [(f, a) for f, a in pairs if f.stable and a.stable and min(f.final_error_rad, a.final_error_rad)]
    ratios = [f.final_error_rad / a.final_error_rad for f, a in both]
    stable_f, stable_a = sum(f.stable for f, _ in pairs), sum(a.stable for _, a in pairs)
    joints = sorted({c.joints for c in b.counts})
    def per_arm(ratio: Any, digits: int) -> str:
        return ", ".join(f"{ratio(j):.{digits}f}× ({j} joints)" for j in joints)

    weights = per_arm(lambda j: _count(b, j, fln, "weights") / _count(b, j, ada, "weights"), 0)
    adapting = per_arm(lambda j: _count(b, j, fln, "adapting") / _count(b, j, ada, "adapting"), 0)
    compiled = next((r.code for r in b.steps if r.controller == ada and r.code != "Python"), "compiled")
    step = per_arm(lambda j: _step(b, j, fln, "numpy") / _step(b, j, ada, compiled), 1)
    step_py = per_arm(lambda j: _step(b, j, fln, "numpy") / _step(b, j, ada, "Python"), 1)
    g = _geomean(ratios)
    if ratios:
        lo, hi = min(ratios), max(ratios)
        within = abs(g - 1.0) * 100.0
        acc = (f"on the {len(both)} of {len(pairs)} runs that both keep stable thesis-fln's joint error in "
               f"the last quarter of the run is {lo:.3g}–{hi:.3g}× the regressor law's (geometric mean "
               f"{g:.2f}: "
               + (f"as accurate within {within:.1f} %" if within < 10.0 else
                  f"{'less' if g > 1 else 'more'} accurate by {within:.0f} %") + ")")  # fmt: skip
    else:
        acc = "no run keeps both controllers stable"
    stab = f"stable runs: thesis-fln {stable_f}/{len(pairs)}, the regressor law {stable_a}/{len(pairs)}"
    why = (f"{acc}; {stab}; thesis-fln carries {weights} the regressor law's parameters ({adapting} of "
           f"the adapting ones) and takes {step} the CPU time per control step of the regressor law "
           f"({compiled}; {step_py} that of its Python code).")  # fmt: skip
    as_good = bool(ratios) and g >= 1.0 / 1.1 and stable_a >= stable_f
    return ("better" if as_good else "differs"), why


def _machine_note(mi: dict[str, Any]) -> str:
    v = mi.get("versions", {})
    return (f"{mi.get('cpu')}, {mi.get('cores')} cores ({mi.get('usable_cores')} usable), load average "
            f"{mi.get('load_average')}, Python {v.get('python')}, NumPy {v.get('numpy')}, Pinocchio "
            f"{v.get('pinocchio')}")  # fmt: skip


def beside_entry(b: Beside) -> Entry:
    """The page's entry of :func:`reproduce_beside`'s numbers (runs as the table; counts and step
    times as tables in the notes; the verdict line)."""
    rows: list[tuple[Any, ...]] = []
    for r in b.runs:
        if r.error is not None:
            rows.append((r.case, r.joints, r.plant, r.controller, "failed", "—", "no", "—"))
        else:
            rows.append((r.case, r.joints, r.plant, r.controller, r.final_error_rad, r.max_error_rad,
                         r.stable, r.saturation_episodes))  # fmt: skip
    counts = markdown_table(("joints", "controller", "weights", "adapting weights"),
                            [tuple(c) for c in b.counts])  # fmt: skip
    steps = markdown_table(("joints", "controller", "code", "control step (guidance + torque) [µs]",
                            "control step, CPU time [µs]", "torque alone [µs]"),
                           [tuple(s) for s in b.steps])  # fmt: skip
    if b.quick:
        which = ("**Quick run**: only " + ", ".join(f"{c} on the {p} plant" for c, p in QUICK_RUNS)
                 + f", {QUICK_DURATION:g} s per controller (the full page runs {', '.join(CASES)} on "
                 f"{' and '.join(PLANTS)} for the scenarios' durations); the step times are "
                 f"{b.repeat} calls each: a check that the code runs, not a measurement.")  # fmt: skip
    else:
        which = (f"Every scenario for its own duration on both plants ({', '.join(PLANTS)}), "
                 f"params={PARAMS}, perturb={PERTURB:g} (seed 0) for both controllers; the final error is "
                 "the largest |q_d − q| of the last quarter of the run.")  # fmt: skip
    errors = [f"{r.case}/{r.plant}/{r.controller}: {r.error}" for r in b.runs if r.error]
    notes = "\n\n".join(
        [
            which + (" Failed runs: " + "; ".join(errors) if errors else ""),
            "**Parameters**, read from the controller objects (`weights_vector`; adapting: adaptation "
            "gain > 0) for the arm of each scenario (5 joints: line300, frantic; 6 joints with the "
            "platform's yaw: circle20, circle90):",
            counts,
            f"**Step time**, measured by the benchmark's code (`time_controller_steps` of "
            f"`control.experiments.bench`, as in `youbot bench`): median of {b.repeat} calls each in "
            "wall time, and in this thread's CPU time (the code's own cost, without the preemption by "
            "other jobs of a shared machine: the verdict's ratios), one controller after the other in "
            "one run, on the benchmark's cycle of states near the circles' start pose, both controllers "
            "starting from the same ±50 % belief; machine: "
            f"{_machine_note(b.machine)}.",
            steps,
        ]
    )
    verdict, why = _verdict(b)
    return Entry(
        KEY,
        "tracking error, parameters and step time of thesis-fln and the regressor law",
        'four subnets "processed independently", each basis set "capable of perfectly replicating the '
        'properties of the dynamic model" (ε_s = 0), a method that "can be applied to rapidly quantify and '
        'deploy manipulators of serial joint chains"; the thesis counts neither its weights nor the time '
        "of a step.",
        COLUMNS,
        rows,
        verdict,
        why,
        notes=notes,
    )
