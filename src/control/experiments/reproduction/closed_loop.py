"""The thesis' closed-loop simulations (Figs. 4-3…4-10, 4-16), run for the reproduction.

Each case is a scenario of :mod:`control.experiments.scenarios` (``circle20``, ``circle90``,
``line300``, ``flatcircle``, ``frantic``) run for every controller and parameter set asked for
(:func:`run_closed_loop`).  A run that raises is kept as its error message.  Units: SI (rad, m, s).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from control.experiments.scenarios import run_scenario
from control.sim.simulation import SimResult
from youbot_model.exceptions import YoubotError

__all__ = [
    "CASES",
    "QUICK_DURATION",
    "RunKey",
    "error_window",
    "quiet",
    "run_closed_loop",
]

#: The closed-loop cases: name → (scenario, full duration [s] (the scenario's own), parameter
#: error of the controller (None: the scenario's own)).  ``line300-nominal`` is the line with the
#: weights at their ideal values.
CASES: dict[str, tuple[str, float, float | None]] = {
    "circle20": ("circle20", 15.0, None),
    "circle90": ("circle90", 15.0, None),
    "line300": ("line300", 5.0, None),
    "line300-nominal": ("line300", 5.0, 0.0),
    "flatcircle": ("flatcircle", 13.0, None),
    "frantic": ("frantic", 60.0, None),
}
#: The duration [s] of every case with ``quick``.
QUICK_DURATION = 1.5
#: A run's key: (case, controller, params).
RunKey = tuple[str, str, str]


def quiet(fn: Callable[[], Any]) -> Any:
    """``fn()`` with the runs' warnings (saturation, reachability) silenced: they are in the metrics."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn()


def run_closed_loop(
    controllers: Sequence[str],
    params_sets: Sequence[str],
    quick: bool = False,
    cases: Sequence[str] | None = None,
) -> dict[RunKey, SimResult | str]:
    """Run every case for every controller and parameter set.

    Returns:
        (case, controller, params) → the :class:`SimResult`, or the error message of a run that
        raised a :class:`YoubotError` or a numerical error.
    """
    out: dict[RunKey, SimResult | str] = {}
    for case in cases or list(CASES):
        scenario, full, perturb = CASES[case]
        duration = QUICK_DURATION if quick else full
        for c in controllers:
            for p in params_sets:
                run = functools.partial(run_scenario, scenario, controller=c, params=p, duration=duration,
                                        perturb=perturb)  # fmt: skip
                try:
                    out[(case, c, p)] = quiet(run)
                except (YoubotError, ArithmeticError, np.linalg.LinAlgError) as exc:
                    out[(case, c, p)] = f"{type(exc).__name__}: {exc}"
    return out


def error_window(result: SimResult, start: float, end: float) -> float:
    """max |q_d − q| [rad] over every joint for ``start ≤ t < end`` [s] (nan when empty)."""
    t, e = result.log["t"], result.log["e"]
    sel = (t >= start) & (t < end)
    return float(np.abs(e[sel]).max()) if sel.any() else float("nan")
