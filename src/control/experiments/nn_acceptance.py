"""Acceptance runs of the learned residual subnet: regressor-only vs ``adaptive-nn``.

``frantic`` with ±50 % parameter error and the rich friction (Stribeck on the Pinocchio plant,
MuJoCo's friction loss = true stiction), at 1 ms: the regressor-only controller (``adaptive``)
vs the one with the learned subnet (``adaptive-nn``), plant by plant
(:func:`acceptance_rows`).  "Final" error: max |q_d − q| over all joints in the last
:data:`FINAL_WINDOW` s (one period of the excitation) [rad] (:func:`final_error`).  The subnet
passes on a plant when the ratio regressor-only / with NN of the final errors is at least
:data:`REQUIRED_RATIO` (:func:`error_ratio`).  :func:`long_run` is a long ``adaptive-nn`` run with
the NN weight norms sampled along it; :func:`check_nn_options` refuses bad ``nn_*`` options before
any run.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

import youbot_model as ym
from control.experiments.scenarios import get, make_controller, run_scenario
from control.sim.plants import make_plant
from control.sim.simulation import SimConfig, simulate
from youbot_model.perturb import perturbed_model

__all__ = [
    "FINAL_WINDOW",
    "REQUIRED_RATIO",
    "acceptance_rows",
    "check_nn_options",
    "error_ratio",
    "final_error",
    "long_run",
]

FINAL_WINDOW = 10.0  # [s]: one period of the frantic excitation
REQUIRED_RATIO = 2.0  # the learned subnet must at least halve the final error


def final_error(result: Any, window: float = FINAL_WINDOW) -> tuple[float, list[float]]:
    """(max |e| over the last ``window`` s [s] and all joints [rad], the same per joint [rad]) of
    a run's result (its log's ``t`` and ``e``)."""
    t, e = result.log["t"], np.abs(result.log["e"])
    last = t >= t[-1] - window
    per = e[last].max(axis=0)
    return float(per.max()), per.tolist()


def error_ratio(without: float, with_nn: float) -> tuple[float | None, bool, str]:
    """(ratio of the final errors [rad] regressor-only / with NN, whether it passes, its text).

    A zero error with the NN makes the ratio infinite (a pass when the regressor-only error is
    not zero too); both zero (e.g. a run shorter than one control period) leave it undefined:
    ``None`` (JSON null), a failure, since nothing was shown."""
    if with_nn > 0:
        ratio = without / with_nn
        return ratio, ratio >= REQUIRED_RATIO, f"{ratio:.2f}"
    if without > 0:
        return math.inf, True, "inf (zero final error with the NN)"
    return None, False, "undefined (both final errors are exactly 0: run longer)"


def acceptance_rows(plants: list[str], duration: float, options: dict | None,
                    seed: int = 0) -> Iterator[dict[str, Any]]:  # fmt: skip
    """The acceptance runs, each row as it is done: per plant, one row per controller
    (``plant``, ``controller``, ``final_error_rad``, ``per_joint_rad``, ``stable``,
    ``max_torque_ratio``, ``wall_s``), then the plant's ratio row (``plant``, ``ratio`` — None
    when infinite or undefined —, ``ratio_text``, ``passed``).

    Args:
        plants: ``"pinocchio"`` and/or ``"mujoco"``.
        duration: simulated time per run [s].
        options: ``nn_*`` options of ``adaptive-nn`` over
            :data:`control.experiments.scenarios.NN_OPTIONS`.
        seed: seed of the ±50 % parameter perturbation.
    """
    for plant in plants:
        errors = []
        for kind in ("adaptive", "adaptive-nn"):
            t0 = time.perf_counter()
            res = run_scenario("frantic", plant=plant, controller=kind, perturb=0.5, duration=duration,
                               rich_friction=True, seed=seed,
                               controller_options=options if kind == "adaptive-nn" else None)  # fmt: skip
            fe, per = final_error(res)
            errors.append(fe)
            yield {"plant": plant, "controller": kind, "final_error_rad": fe, "per_joint_rad": per,
                   "stable": res.metrics["stable"], "max_torque_ratio": res.metrics["max_torque_ratio"],
                   "wall_s": time.perf_counter() - t0}  # fmt: skip
        ratio, passed, text = error_ratio(errors[0], errors[1])
        yield {"plant": plant, "ratio": ratio if ratio is not None and math.isfinite(ratio) else None,
               "ratio_text": text, "passed": passed}  # JSON: inf and undefined are null


def long_run(duration: float, options: dict | None,
             plant: str = "pinocchio") -> tuple[np.ndarray, list[float], float, bool]:  # fmt: skip
    """A long ``adaptive-nn`` run (rich friction, ±50 % parameter error, 1 ms).

    Returns:
        ``(norms, windows, wall, stable)``: the NN weight norms every 0.1 s, rows
        ``(t [s], ‖Ŵ‖_F, ‖V̂‖_F, ‖regressor weights‖)`` (empty without an NN); the max |e| [rad]
        per :data:`FINAL_WINDOW` s window; the wall time [s]; whether the run was stable.
    """
    sc = get("frantic")
    robot = ym.load(sc.base, "kuka")
    setup = sc.build(robot)
    ctrl = make_controller("adaptive-nn", robot.model, perturbed_model(robot.model, 0.5, 0), 1e-3, False,
                           sc.bandwidth, plant, **(options or {}))  # fmt: skip
    plant_obj = make_plant(plant, robot, **({"friction": "stribeck"} if plant == "pinocchio" else {}))
    norms: list[tuple[float, float, float, float]] = []
    count = [0]

    def watch(t, q, dq, tau):
        count[0] += 1
        if count[0] % 100 == 0 and ctrl.nn_W is not None:  # (nn_hidden=0: the regressor-only law)
            norms.append((t, float(np.linalg.norm(ctrl.nn_W)), float(np.linalg.norm(ctrl.nn_V)),
                          float(np.linalg.norm(ctrl.weights_vector))))  # fmt: skip

    t0 = time.perf_counter()
    cfg = SimConfig(duration=duration, period=1e-3, log_every=10, weight_log_every=10**9, progress=False)
    res = simulate(plant_obj, ctrl, setup.reference, cfg, q0=setup.q0, dq0=setup.dq0, on_step=watch)
    wall = time.perf_counter() - t0
    t, e = res.log["t"], np.abs(res.log["e"]).max(axis=1)
    starts = np.arange(0.0, duration, FINAL_WINDOW)
    windows = [float(e[(t >= a) & (t < a + FINAL_WINDOW)].max()) for a in starts]
    return np.array(norms), windows, wall, res.metrics["stable"]


def check_nn_options(options: dict | None) -> None:
    """Build one ``adaptive-nn`` controller with ``options`` (over NN_OPTIONS): a bad option
    raises its :class:`~youbot_model.exceptions.YoubotError` before any run."""
    model = ym.load("fixed", "kuka").model
    make_controller("adaptive-nn", model, model, 1e-3, False, **(options or {}))
