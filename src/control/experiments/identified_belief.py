"""Identify, then control: the identified model as the adaptive controller's belief, on MuJoCo.

:func:`compare_beliefs` is the loop a user runs on a real arm, with MuJoCo as the arm (its
friction loss a true stiction, which the identified viscous + Coulomb model only approximates):

1. record two excitation runs (:func:`control.experiments.recordings.record_excitation`: the
   ``frantic`` excitations of reference seeds 0 and 1, torque noise 1 % of each effort limit,
   noise seeds 0 and 1);
2. identify the first, the second held out (:func:`youbot_model.identify.identify`), and write
   the identified parameter file (:func:`youbot_model.identify.write_params`);
3. run ``frantic`` on the MuJoCo plant (the kuka parameters: the truth the recordings came from)
   with the adaptive controller, once believing the identified file
   (:func:`~control.experiments.scenarios.run_scenario` ``belief=``: unperturbed,
   ``friction_init="identified"``, the file's Coulomb width) and once believing the nominal
   model with every inertial parameter and every viscous and Coulomb coefficient off by up to
   ±``perturb`` (:func:`control.experiments.arms.believed_model`, 50 % by default), the same
   controller otherwise (its friction weights start from that belief's coefficients, the same
   Coulomb width); and, for reference, the scenario's default run (±50 % inertial error,
   friction weights from zero);
4. report the tracking error over time, ``‖e(t)‖`` the Euclidean norm of the joint error
   ``e = q_d ⊖ q`` [rad]: its RMS over time and its maximum over the first ``early`` seconds
   (what a good belief buys: the adaptation has not learned yet) and the last ``late`` seconds
   (after learning), and the ratios ±50 % / identified.

:func:`comparison_table` prints the result as a Markdown table; ``belief_comparison(...)`` is
the two together for a command line.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

import youbot_model as ym
from control.experiments.arms import believed_model
from control.experiments.recordings import record_excitation, write_recording
from control.experiments.scenarios import run_scenario
from youbot_model.exceptions import OptionError

__all__ = ["EARLY", "LATE", "belief_comparison", "compare_beliefs", "comparison_table", "error_window"]

#: The first seconds of a run [s] over which the beliefs are compared before learning.
EARLY = 5.0
#: The last seconds of a run [s] over which they are compared after learning.
LATE = 10.0


def error_window(t: np.ndarray, e: np.ndarray, start: float, stop: float) -> tuple[float, float]:
    """``(RMS over time, max)`` [rad] of the joint-error norm ``‖e(t)‖`` over ``start <= t <= stop``.

    Args:
        t: (N,) times [s]; e: (N, n) joint errors [rad].

    Raises:
        OptionError: no sample in the window.
    """
    sel = (t >= start) & (t <= stop)
    if not np.any(sel):
        raise OptionError(f"no sample in [{start:g}, {stop:g}] s")
    norm = np.linalg.norm(np.asarray(e, dtype=float)[sel], axis=1)
    return float(np.sqrt(np.mean(norm**2))), float(norm.max())


def _run_metrics(result: Any, effort: np.ndarray, early: float, late: float) -> dict[str, Any]:
    log, m = result.log, result.metrics
    t, e, tau = np.asarray(log["t"]), np.asarray(log["e"]), np.asarray(log["tau"])
    rms_e, max_e = error_window(t, e, 0.0, early)
    rms_l, max_l = error_window(t, e, t[-1] - late, t[-1])
    finite = bool(np.all(np.isfinite(tau)))
    within = finite and bool(np.all(np.abs(tau) <= effort * (1.0 + 1e-12)))
    return {"early_rms_rad": rms_e, "early_max_rad": max_e, "late_rms_rad": rms_l, "late_max_rad": max_l,
            "stable": bool(m["stable"]), "torques_finite": finite, "torques_within_limits": within,
            "max_torque_ratio": float(m["max_torque_ratio"]), "belief": m.get("belief"),
            "perturb": m.get("perturb")}  # fmt: skip


def compare_beliefs(
    out: str | Path,
    *,
    recording_duration: float = 40.0,
    duration: float = 60.0,
    noise: float = 0.01,
    perturb: float = 0.5,
    seed: int = 0,
    early: float = EARLY,
    late: float = LATE,
    default_run: bool = True,
    identify_options: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The identify-then-control comparison of the module docstring.

    Args:
        out: folder for ``train.npz``, ``holdout.npz`` and ``identified.yaml`` (created).
        recording_duration: length of each recording [s].
        duration: length of each ``frantic`` run [s] (> ``early`` and >= ``late``).
        noise: torque noise of the recordings, a fraction of each effort limit.
        perturb: the error of the non-identified belief (±fraction of every parameter).
        seed: seed of that perturbation and of the runs.
        early, late: the windows [s] at the start and the end of a run.
        default_run: also run the scenario's default (±``perturb`` inertial error, friction
            weights from zero).
        identify_options: extra keyword arguments of :func:`youbot_model.identify.identify`
            (default ``friction="auto"``: the model selected on the held-out recording).

    Returns:
        ``{"identified": metrics, "perturbed": metrics[, "default": metrics], "ratios": {...},
        "params": path, "settings": {...}}``; a run's metrics: ``early_rms_rad``,
        ``early_max_rad``, ``late_rms_rad``, ``late_max_rad``, ``stable``, ``torques_finite``,
        ``torques_within_limits``, ``max_torque_ratio``; the ratios are ±perturb / identified.

    Raises:
        OptionError: windows that do not fit the duration; as the steps it runs.
    """
    from youbot_model import identify as idf

    if not (0.0 < early < duration and 0.0 < late <= duration):
        raise OptionError(f"windows: expected 0 < early < duration and 0 < late <= duration, got early = "
                          f"{early!r}, late = {late!r}, duration = {duration!r}")  # fmt: skip
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    robot = ym.load("fixed")
    files = []
    for k in (0, 1):  # (a) two recordings of different excitations and noise
        rec = record_excitation(robot, duration=recording_duration, plant="mujoco", noise=noise, seed=k,
                                reference_seed=k)  # fmt: skip
        files.append(write_recording(rec, folder / ("train.npz" if k == 0 else "holdout.npz")))
    options = {"friction": "auto", **(identify_options or {})}  # the friction model selected on files[1]
    result = idf.identify(files[0], holdout=files[1], **options)  # (b)
    params = idf.write_params(result, folder / "identified.yaml")
    width = float(result.settings.coulomb_width)
    common: dict[str, Any] = dict(plant="mujoco", controller="adaptive", duration=duration, seed=seed)
    effort = np.asarray(robot.model.effortLimit, dtype=float)
    runs = {"identified": run_scenario("frantic", belief=params, **common),  # (c)
            "perturbed": run_scenario("frantic", belief=believed_model(robot.model, perturb, seed),
                                      controller_options={"coulomb_width": width}, **common)}  # fmt: skip
    if default_run:
        runs["default"] = run_scenario("frantic", perturb=perturb, **common)
    report: dict[str, Any] = {k: _run_metrics(r, effort, early, late) for k, r in runs.items()}  # (d)
    ident, pert = report["identified"], report["perturbed"]
    keys = ("early_rms_rad", "early_max_rad", "late_rms_rad", "late_max_rad")
    report["ratios"] = {k: (pert[k] / ident[k] if ident[k] > 0 else math.inf) for k in keys}
    report["params"] = str(params)
    report["settings"] = {"recording_duration_s": recording_duration, "duration_s": duration, "noise": noise,
                          "perturb": perturb, "seed": seed, "early_s": early, "late_s": late,
                          "coulomb_width_rad_s": width,
                          "friction_model": str(getattr(getattr(result, "friction_model", None), "name", ""))
                          }  # fmt: skip
    return report


def comparison_table(report: dict[str, Any]) -> str:
    """A Markdown table of :func:`compare_beliefs`' report: one row per belief, the error windows
    [rad], stability and torque checks, then the ratios ±perturb / identified."""
    s = report["settings"]
    names = {"identified": "identified file",
             "perturbed": f"nominal ±{100 * s['perturb']:g} % (inertia and friction)",
             "default": f"scenario default (±{100 * s['perturb']:g} % inertia, friction from 0)"}  # fmt: skip
    head = (f"| belief | RMS ‖e‖, first {s['early_s']:g} s | max ‖e‖, first {s['early_s']:g} s | "
            f"RMS ‖e‖, last {s['late_s']:g} s | max ‖e‖, last {s['late_s']:g} s | stable | "
            "τ finite, in limits |")
    lines = [head, "|---|---|---|---|---|---|---|"]
    for key in ("identified", "perturbed", "default"):
        if key not in report:
            continue
        r = report[key]
        ok = "yes" if r["torques_finite"] and r["torques_within_limits"] else "NO"
        stable = "yes" if r["stable"] else "NO"
        lines.append(f"| {names[key]} | {r['early_rms_rad']:.2e} | {r['early_max_rad']:.2e} | "
                     f"{r['late_rms_rad']:.2e} | {r['late_max_rad']:.2e} | {stable} | {ok} |")
    q = report["ratios"]
    lines.append(f"| ratio ±{100 * s['perturb']:g} % / identified | {q['early_rms_rad']:.2f} | "
                 f"{q['early_max_rad']:.2f} | {q['late_rms_rad']:.2f} | {q['late_max_rad']:.2f} | | |")
    return "\n".join(lines)


def belief_comparison(out: str | Path, **options: Any) -> str:
    """:func:`compare_beliefs` then :func:`comparison_table` (for a command line: print it)."""
    return comparison_table(compare_beliefs(out, **options))
