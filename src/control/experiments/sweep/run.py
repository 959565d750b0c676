"""One run of a sweep (:func:`run_one`): the scenario, short, under the adaptive controller with the
run's gains, and its row of the table.

A run is *stable* when the simulation completed (finite, the joint error stayed below
``divergence_rad``) and the torque does not chatter: :func:`torque_chatter` — the RMS of the
torque's second difference over the second half of the run, divided by 4 × the effort limit,
worst joint — stays below ``chatter_limit``.  The second condition matters: the torques saturate
at the effort limits, so a sampled loop whose linear part is unstable does not run away; it
settles into a period-2 oscillation between the limits (a buzz on hardware) with a joint error
of only millimetres.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pinocchio as pin

from control.experiments.sweep.design import RESULTS, RunSpec, canonical
from youbot_model.conventions import TOOL_FRAME

__all__ = ["check_spec", "make_sweep_controller", "run_one", "torque_chatter"]


def make_sweep_controller(spec: RunSpec, model: pin.Model, believed: pin.Model) -> Any:
    """The adaptive controller of a run: the scenario's controller options
    (:func:`control.experiments.scenarios.make_controller`) with the run's gains; joint-by-joint feedback
    through the controller's ``shaping`` option (``"diagonal"`` or ``"constant"``)."""
    from control.experiments.scenarios import make_controller

    opts: dict[str, Any] = {"zeta": spec.zeta, "gamma": spec.gamma, "gamma_friction": spec.gamma,
                            "kappa": spec.kappa, "record_subnets": False, "shaping": spec.gains}  # fmt: skip
    return make_controller("adaptive", model, believed, spec.period_s, spec.perturb == 0.0,
                           spec.bandwidth_rad_s, spec.plant, **opts)  # fmt: skip


def torque_chatter(tau: np.ndarray, t: np.ndarray, limit: np.ndarray) -> float:
    """max over joints of RMS(Δ²τ) / (4 limit) over the second half of the run: ~1e-3 or less for
    smooth motion, A / limit for a period-2 oscillation of amplitude A (``tau`` (n, nv) [N·m] at
    the times ``t`` (n,) [s], ``limit`` (nv,) [N·m])."""
    sel = tau[t >= t[-1] / 2] if t.size else tau
    if sel.shape[0] < 3:
        sel = tau
    if sel.shape[0] < 3:
        return 0.0
    d2 = np.diff(sel, 2, axis=0)
    return float(np.max(np.sqrt(np.mean(d2 * d2, axis=0)) / (4.0 * limit)))


def check_spec(spec: RunSpec) -> None:
    """Check the options of a run before any run starts (cheap: no model is loaded): the
    scenario's name, the gains' split of the bandwidth and the simulation's settings
    (:class:`control.sim.simulation.SimConfig`: duration, period, divergence bound).

    Raises:
        OptionError, UnknownNameError: the value that :func:`run_one` would record as the run's
        error, with the run's parameters named.
    """
    from control.core.gains import split_bandwidth
    from control.experiments import scenarios
    from control.sim.simulation import SimConfig
    from youbot_model.exceptions import OptionError

    scenarios.get(spec.scenario)
    try:
        split_bandwidth(spec.bandwidth_rad_s, spec.zeta)
        SimConfig(duration=spec.duration_s, period=spec.period_s, seed=spec.seed,
                  divergence=spec.divergence_rad, progress=False)  # fmt: skip
    except ValueError as exc:  # OptionError, or a value the gains reject
        raise OptionError(f"{exc} (run {spec.run_id}: {spec.gains} gains, bandwidth "
                          f"{spec.bandwidth_rad_s:g} rad/s, period {spec.period_s:g} s)") from None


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
        row["lambda_1_s"], row["kv_1_s"] = canonical(lam), canonical(k)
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

        guidance = JacobianGuidance(robot.model, TOOL_FRAME)
    config = SimConfig(duration=spec.duration_s, period=spec.period_s, seed=spec.seed,
                       divergence=spec.divergence_rad, disturbances=setup.disturbances, progress=False,
                       weight_log_every=10**9)  # fmt: skip
    res = simulate(make_plant(spec.plant, robot), ctrl, setup.reference, config, guidance=guidance,
                   q0=setup.q0, dq0=setup.dq0)  # fmt: skip
    log, m = res.log, res.metrics
    t, e = log["t"], np.abs(log["e"])
    last = t >= t[-1] - spec.duration_s / 4 if t.size else np.zeros(0, dtype=bool)
    final = float(e[last].max()) if last.any() else math.nan
    chatter = torque_chatter(log["tau"], t, log["effort_limit"]) if t.size else math.nan
    completed = bool(m["stable"])
    stable = bool(completed and math.isfinite(final) and m["max_joint_error_rad"] < spec.divergence_rad
                  and math.isfinite(chatter) and chatter < spec.chatter_limit)  # fmt: skip
    return {"stable": stable, "completed": completed, "simulated_s": canonical(m["duration_s"]),
            "final_joint_error_rad": final, "max_joint_error_rad": float(m["max_joint_error_rad"]),
            "max_torque_ratio": float(m["max_torque_ratio"]), "torque_chatter": chatter}  # fmt: skip
