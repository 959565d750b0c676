"""Running the faults: one row of a matrix (:func:`run_fault`) and every fault × plant
(:func:`run_matrix`), each row with its metrics, bound, outcome and verdict.

A row passes when its measure is within its bound, its outcome (stable / safe-hold / raised /
unstable) is the expected one, it has no non-finite torque and no torque or position beyond its
limit, and the SafeController counted exactly the events the fault injects.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.safety import SafeController
from control.experiments import scenarios
from control.experiments.faults.bounds import Context
from control.experiments.faults.catalogue import (
    DURATION,
    FAULTS,
    PERIOD,
    PERTURB,
    PLANTS,
    Fault,
    Matrix,
    faults_of,
    get_matrix,
)
from control.experiments.faults.criterion import a_priori
from control.experiments.faults.loop import sampled_loop
from control.sim.simulation import SimConfig, SimResult, simulate
from youbot_model.dynamics import symmetrised
from youbot_model.exceptions import OptionError, SafetyError, UnknownNameError
from youbot_model.perturb import perturbed_model
from youbot_model.validation import as_seed

__all__ = ["FaultRun", "run_fault", "run_matrix", "simulate_fault"]


class FaultRun(NamedTuple):
    """One simulation of a fault (:func:`simulate_fault`).

    Attributes:
        result: the simulation's result (None when the SafeController raised).
        safety: the SafeController of the run (its counters, the governed reference).
        error: the :class:`~youbot_model.exceptions.SafetyError` that stopped the run, or None.
        robot: the plant's robot (the truth); believed: the controller's model.
        reference: the joint reference the run tracked (the fault's).
        wall: the run's wall time [s].
    """

    result: SimResult | None
    safety: SafeController
    error: SafetyError | None
    robot: pin.RobotWrapper
    believed: pin.Model
    reference: Any
    wall: float


def simulate_fault(fault: Fault, plant: str, duration: float, seed: int, matrix: Matrix,
                   bandwidth: float) -> FaultRun:  # fmt: skip
    """Simulate ``fault`` on ``plant`` for ``duration`` [s] under the matrix's task, the adaptive
    controller of bandwidth ``bandwidth`` [rad/s] wrapped in a SafeController; the log gains
    ``q_d_governed`` (the reference after the governor, per period)."""
    from control.sim.plants import make_plant

    robot = ym.load("fixed", "kuka")
    base = matrix.reference(robot.model)
    q0 = base.q0.copy()
    believed = perturbed_model(robot.model, PERTURB, seed)
    inner = scenarios.make_controller("adaptive", robot.model, believed, PERIOD, False, bandwidth, plant)
    safe = SafeController(inner, believed, **fault.safety)
    p = make_plant(plant, robot)
    p.friction_scale = fault.friction_scale
    ref = fault.reference(base, robot.model, matrix) if fault.reference else base
    cfg = SimConfig(duration=duration, period=PERIOD, seed=seed, progress=False, **fault.sim)
    hooks = {"sensor": fault.sensor(robot.model) if fault.sensor else None,
             "actuator": fault.actuator(robot.model) if fault.actuator else None}  # fmt: skip
    governed: list[np.ndarray] = []
    nan = np.full((3, robot.model.nv), np.nan)

    def record(t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> None:
        governed.append(nan if safe.reference is None else np.array(safe.reference))

    t0 = time.perf_counter()
    try:
        res, err = simulate(p, safe, ref, cfg, q0=q0, dq0=np.zeros(robot.model.nv), on_step=record,
                            **hooks), None  # fmt: skip
    except SafetyError as exc:
        res, err = None, exc
    if res is not None:
        res.log["q_d_governed"] = np.array(governed)
    return FaultRun(res, safe, err, robot, believed, ref, time.perf_counter() - t0)


def _completed(run: FaultRun) -> SimResult:
    """The result of a run that completed (one that raised has no log to measure)."""
    if run.result is None:
        raise ValueError(f"the run stopped with {run.error!r}: it has no log to measure")
    return run.result


def _log_metrics(run: FaultRun) -> dict[str, Any]:
    """Figures measured from the log (independent of the SafeController's own counters)."""
    result = _completed(run)
    log, m = result.log, result.metrics
    model = run.robot.model
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    q, q_d = log["q"], log["q_d"]
    gov = log["q_d_governed"][: len(q)]  # (n, 3, nv): q_d, dq_d, ddq_d after the governor
    q_g = gov[:, 0]
    keys = ("stable", "duration_s", "max_joint_error_rad", "final_joint_error_rad", "max_torque_ratio",
            "non_finite_torques", "torque_limit_violations")
    out = {k: m[k] for k in keys}
    out["torque_limit_violations"] = int(np.count_nonzero(np.abs(log["tau"]) > log["effort_limit"]))
    out["max_governed_error_rad"] = float(np.nanmax(np.abs(q_g - q)))
    raw = np.stack([q_d, log["dq_d"], log["ddq_d"]], axis=1)
    out["governed_reference_samples"] = int(np.count_nonzero(np.any(gov != raw, axis=(1, 2))
                                                             & np.isfinite(q_g).all(axis=1)))
    out["position_limit_violations"] = int(np.count_nonzero((q < lo) | (q > hi)))
    out["max_limit_excursion_rad"] = float(max(0.0, (lo - q).max(), (q - hi).max()))
    out["periods"] = len(log["t"])
    if "dropped_samples" in m:
        out["dropped_samples"] = m["dropped_samples"]
    return out


def _context(run: FaultRun, ref_run: FaultRun, duration: float) -> Context:
    model = run.robot.model
    times = np.arange(0.0, duration, PERIOD)
    ref = run.reference
    if hasattr(ref, "sample_many"):
        s = ref.sample_many(times)
        Q, DQ, DDQ = s.q, s.dq, s.ddq
    else:
        samples = [ref.sample(float(t)) for t in times]
        Q, DQ, DDQ = (np.array([getattr(x, f) for x in samples]) for f in ("q", "dq", "ddq"))
    ref_result = _completed(ref_run)
    log = ref_result.log
    tau, qs = log["tau"], log["q"]
    data = model.createData()
    du = 0.0
    for i in range(1, len(tau)):
        M = symmetrised(pin.crba(model, data, qs[i]))
        du = max(du, float(np.abs(np.linalg.solve(M, tau[i] - tau[i - 1])).max()))
    lam, k = float(run.safety.controller.gains.lam), float(run.safety.controller.gains.kv)
    e_ref = ref_result.metrics["max_joint_error_rad"]
    return Context(model, run.believed, sampled_loop(lam, k, PERIOD), PERIOD, duration, times, Q, DQ, DDQ,
                   e_ref, du, run.safety, log)  # fmt: skip


def run_fault(fault: Fault | str, plant: str, duration: float = DURATION, seed: int = 0,
              reference_run: FaultRun | None = None, matrix: Matrix | str = "primary",
              bandwidth: float | None = None) -> dict[str, Any]:  # fmt: skip
    """One row of the matrix: the fault on the plant, its metrics, bound, outcome and verdict.

    Args:
        fault: a :class:`~control.experiments.faults.catalogue.Fault` or its name in ``FAULTS``
            (as ``faults_of`` the matrix).
        plant: ``"pinocchio"`` or ``"mujoco"``.
        duration: simulated time [s] (the fault times of ``FAULTS`` assume ≥ 7 s).
        seed: seed of the perturbed model, noise and jitter.
        reference_run: the fault-free run on this plant (computed when not given).
        matrix: ``"primary"`` or ``"stress"`` (``MATRICES``), or a ``Matrix``.
        bandwidth: ω [rad/s] (default: the matrix's, or its a-priori choice,
            :func:`~control.experiments.faults.criterion.a_priori`).

    Returns:
        a JSON-ready dict: ``fault``, ``plant``, ``outcome`` (stable / safe-hold / raised /
        unstable), ``expected``, ``measure``, ``measured`` [rad], ``bound`` [rad], ``reason``,
        the log's figures (non-finite torques, torque- and position-limit violations, ...), the
        SafeController's counters, ``expected_events`` and ``passed``.
    """
    matrix = get_matrix(matrix)
    seed = as_seed(seed)
    if isinstance(fault, str):
        if fault not in FAULTS:
            raise UnknownNameError("fault", fault, FAULTS)
        fault = faults_of(matrix)[fault]
    if bandwidth is None:
        bandwidth = matrix.bandwidth or a_priori(matrix, seed, [fault.name])["bandwidth"]
    if plant not in PLANTS:
        raise UnknownNameError("plant", plant, PLANTS)
    if not (math.isfinite(duration) and duration > 0):
        raise OptionError(f"duration: expected a positive time [s], got {duration!r}")
    run = simulate_fault(fault, plant, duration, seed, matrix, bandwidth)
    row: dict[str, Any] = {"fault": fault.name, "plant": plant, "description": fault.description,
                           "expected": fault.expect, "duration_s": duration, "period_s": PERIOD,
                           "bandwidth": bandwidth, "wall_time_s": run.wall}  # fmt: skip
    row.update(run.safety.metrics())
    checks: list[str] = []
    if run.error is not None:
        ev = run.error.event
        row.update(outcome="raised", raised_t_s=ev.t, raised_kind=ev.kind, raised_joint=ev.joint,
                   non_finite_torques=0, torque_limit_violations=0, position_limit_violations=0,
                   measure=None, measured=None, bound=None,
                   reason=f"none: the run stops with SafetyError ({ev.kind} at t = {ev.t:.4g} s)")
    else:
        row.update(_log_metrics(run))
        holds = run.safety.counts["hold"]
        row["outcome"] = ("unstable" if not row["stable"] else "safe-hold" if holds else "stable")
        row["measure"], row["measured"] = fault.measure, row[fault.measure]
        if fault.bound is not None:
            if reference_run is None:
                reference_run = simulate_fault(FAULTS["none"], plant, duration, seed, matrix, bandwidth)
            ctx = _context(run, reference_run, duration)
            b, reason = fault.bound(ctx, fault)
            row["bound"], row["reason"], row["e_ref"] = b, reason, ctx.e_ref
            if not row["measured"] <= b:
                sat = row["safety_torque_clamp"]
                checks.append(f"{fault.measure} {row['measured']:.3g} > bound {b:.3g}"
                              + (f" (the demand saturated in {sat} periods)" if sat else ""))
        else:
            row["bound"], row["reason"] = None, "the reference run: e_ref, no bound"
        for key in ("non_finite_torques", "torque_limit_violations", "position_limit_violations"):
            if row[key]:
                checks.append(f"{key} = {row[key]}")
    if row["outcome"] != fault.expect:
        checks.append(f"outcome {row['outcome']} (expected {fault.expect})")
    if fault.events is not None and run.result is not None:
        exp = fault.events(row["periods"])
        row["expected_events"] = exp
        for key, n in exp.items():
            got = row.get(key, row.get(f"safety_{key}"))
            if got != n:
                checks.append(f"{key} = {got} (expected {n})")
    row["failures"] = checks
    row["passed"] = not checks
    return row


def run_matrix(faults: Sequence[str] | None = None, plants: Sequence[str] | None = None,
               duration: float = DURATION, seed: int = 0, progress: Callable[[dict], None] | None = None,
               matrix: Matrix | str = "primary", criterion: dict[str, Any] | None = None
               ) -> list[dict[str, Any]]:  # fmt: skip
    """Every fault × plant (default all of ``FAULTS`` × ``PLANTS``) of ``matrix``: the rows
    of :func:`run_fault`, the fault-free run of each plant computed once; each row carries the
    fault's a-priori figures (``apriori_demand_ratio``, ``apriori_joint``, ``apriori_velocity_ratio``;
    ``criterion``: :func:`~control.experiments.faults.criterion.a_priori`, computed when not given).
    ``progress`` is called with each row as it is done."""
    matrix = get_matrix(matrix)
    seed = as_seed(seed)
    names = list(FAULTS) if not faults else list(faults)
    for n in names:
        if n not in FAULTS:
            raise UnknownNameError("fault", n, FAULTS)
    if criterion is None:
        criterion = a_priori(matrix, seed, names)
    w = criterion["bandwidth"]
    table = faults_of(matrix)
    rows = []
    for plant in plants or PLANTS:
        if plant not in PLANTS:
            raise UnknownNameError("plant", plant, PLANTS)
        ref = simulate_fault(table["none"], plant, duration, seed, matrix, w)
        for n in names:
            row = run_fault(table[n], plant, duration, seed, reference_run=ref, matrix=matrix, bandwidth=w)
            c = criterion["faults"].get(n)
            if c is not None:
                row.update(apriori_demand_ratio=c["demand_ratio"], apriori_joint=c["joint"],
                           apriori_velocity_ratio=c["velocity_ratio"])  # fmt: skip
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows
