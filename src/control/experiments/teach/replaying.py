"""Steps 3 and 4 of teach and repeat: the taught trajectory replayed by a controller, and the report.

:func:`replay` tracks a :class:`~control.experiments.teach.TaughtTrajectory` from its first pose
at rest; :func:`replay_errors` compares the replay with the trajectory and with the recording;
:func:`repeat` smooths a recording and replays it; :func:`run_teach` is the ``teach`` scenario
(record, smooth, replay).  Units: SI (rad, m, s), world frame.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.experiments.controllers import make_controller
from control.experiments.teach.budget import BYTES_PER_SAMPLE, MEMORY_BUDGET, check_memory
from control.experiments.teach.guiding import TEACH_DURATION, record_hand_guided
from control.experiments.teach.smoothing import (
    ACCELERATION_LIMIT,
    CUTOFF,
    KNOT_SPACING,
    POSITION_MARGIN,
    Limits,
    TaughtTrajectory,
    limit_margins,
    smooth_within_limits,
)
from control.sim.plants import make_plant
from control.sim.simulation import SimConfig, SimResult, simulate
from youbot_model.conventions import TOOL_FRAME
from youbot_model.exceptions import OptionError, ShapeError
from youbot_model.perturb import perturbed_model

__all__ = ["SETTLE", "repeat", "replay", "replay_errors", "run_teach"]

#: Time [s] the replay runs on after the trajectory's end (the arm settles on the last pose).
SETTLE = 0.5


def replay(traj: TaughtTrajectory, robot: pin.RobotWrapper, plant: str = "pinocchio", period: float = 1e-3,
           perturb: float = 0.5, seed: int = 0, controller: str = "adaptive", bandwidth: float = 150.0,
           progress: bool | None = False, memory_budget: float = MEMORY_BUDGET, **sim_options: Any
           ) -> SimResult:  # fmt: skip
    """Track ``traj`` from its first pose at rest, for its duration + :data:`SETTLE` s.

    Args:
        traj: the :class:`TaughtTrajectory` (joint space [rad]).
        robot: the youBot variant (plant and controller model).
        plant: ``"pinocchio"`` or ``"mujoco"``; period: control period [s]; seed: of the
            perturbation and the simulation.
        perturb: the controller's parameter error p (each parameter × a factor in [1 − p, 1 + p]).
        controller: a name of :data:`control.experiments.controllers.CONTROLLERS` (default the adaptive one).
        bandwidth: ω [rad/s] of the gain design.
        memory_budget: the bound [bytes] on the replay's estimated memory
            (:mod:`~control.experiments.teach.budget`; ``math.inf``: none), checked before the run:
            OptionError beyond it.
        **sim_options: more :class:`SimConfig` fields (jitter, noise_q, ...).
    """
    model = robot.model
    if traj.nv != model.nv:
        raise ShapeError(f"trajectory: {traj.nv} joints for a {model.nv}-joint model")
    try:
        perturb = float(perturb)
    except (TypeError, ValueError):
        raise OptionError(f"perturb: expected a fraction in [0, 0.9], got {perturb!r}") from None
    if not 0.0 <= perturb <= 0.9:  # False for NaN
        raise OptionError(f"perturb: expected a fraction in [0, 0.9], got {perturb!r}")
    believed = perturbed_model(model, perturb, seed) if perturb > 0 else model
    # make_controller checks the period
    ctrl = make_controller(controller, model, believed, period, perturb == 0.0, bandwidth, plant)
    run = traj.duration + SETTLE
    check_memory(run / period, BYTES_PER_SAMPLE, f"replay of {run:.6g} s (time scale {traj.scale:.4g}) at "
                 f"period {period:g} s (control periods)", memory_budget)  # fmt: skip
    config = SimConfig(duration=traj.duration + SETTLE, period=period, seed=seed, progress=progress,
                       memory_budget=memory_budget, **sim_options)  # fmt: skip
    return simulate(make_plant(plant, robot), ctrl, traj, config, q0=traj.sample(0.0).q)


def _tool_positions(model: pin.Model, Q: np.ndarray) -> np.ndarray:
    data, fid = model.createData(), model.getFrameId(TOOL_FRAME)
    out = np.empty((len(Q), 3))
    for i, q in enumerate(Q):
        pin.forwardKinematics(model, data, q)
        out[i] = pin.updateFramePlacement(model, data, fid).translation
    return out


def replay_errors(model: pin.Model, t_rec: np.ndarray, q_rec: np.ndarray, traj: TaughtTrajectory,
                  result: SimResult) -> dict[str, float]:  # fmt: skip
    """The replay's numbers (:mod:`control.experiments.teach`, step 4).

    ``replay_*_joint_error_rad``: |q_d − q| of the replay (max over joints and time, RMS over
    all); ``replay_*_tool_error_m``: |p_d − p|, p_d the tool at q_d; ``smoothing_*_deviation_m``:
    the trajectory's tool path against the recorded one at the same (unscaled) time;
    ``path_*_error_m``: the replayed tool path against the recorded one (at t = k (t_rec − t_0)),
    both effects together.  Every sample of the replay counts (settling included).
    """
    log = result.log
    e = log["e"]
    ep = np.linalg.norm(log["tool_pos_d"] - log["tool_pos"], axis=1)
    stride = max(1, len(t_rec) // 2000)  # the FK of ≤ 2000 recorded samples
    tr, qr = t_rec[::stride], q_rec[::stride]
    p_rec = _tool_positions(model, qr)
    tau = traj.scale * (tr - traj.start_time)
    p_traj = _tool_positions(model, traj.sample_many(tau).q)
    idx = np.clip(np.searchsorted(log["t"], tau), 0, len(log["t"]) - 1)
    p_rep = log["tool_pos"][idx]
    dev, path = np.linalg.norm(p_traj - p_rec, axis=1), np.linalg.norm(p_rep - p_rec, axis=1)
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))  # noqa: E731
    return {"replay_max_joint_error_rad": float(np.abs(e).max()), "replay_rms_joint_error_rad": rms(e),
            "replay_max_tool_error_m": float(ep.max()), "replay_rms_tool_error_m": rms(ep),
            "smoothing_max_deviation_m": float(dev.max()), "smoothing_rms_deviation_m": rms(dev),
            "path_max_error_m": float(path.max()), "path_rms_error_m": rms(path)}  # fmt: skip


def repeat(t_rec: np.ndarray, q_rec: np.ndarray, robot: pin.RobotWrapper, plant: str = "pinocchio",
           period: float = 1e-3, perturb: float = 0.5, seed: int = 0, limits: Limits | None = None,
           cutoff: float = CUTOFF, knot_spacing: float = KNOT_SPACING, margin: float = POSITION_MARGIN,
           memory_budget: float = MEMORY_BUDGET, **options: Any
           ) -> tuple[SimResult, TaughtTrajectory]:  # fmt: skip
    """Smooth a recording ``(t_rec [s], q_rec [rad])`` and replay it (steps 2–4): the replay's
    :class:`SimResult` (metrics: the run's, :func:`replay_errors`, the time scale, the limits used,
    and :func:`limit_margins` against the *model's* limits — its position and velocity limits and
    :data:`~control.experiments.teach.ACCELERATION_LIMIT` —, so that a ratio ≤ 1 means within what
    the robot allows, whatever ``limits`` were given) and the trajectory.

    ``limits`` (default :meth:`Limits.of` the model) may only tighten the model's limits
    (OptionError otherwise); ``memory_budget`` [bytes] bounds the smoothing's and the replay's
    estimated memory (:mod:`~control.experiments.teach.budget`), checked before each.
    """
    model = robot.model
    allowed = Limits.of(model)
    limits = allowed if limits is None else Limits.checked(limits, model.nv)
    if not limits.within(allowed):
        v = np.array2string(allowed.velocity, precision=4)
        raise OptionError(f"limits: expected limits within the model's (positions inside its range, velocity "
                          f"at most {v} rad/s, acceleration at most {ACCELERATION_LIMIT:g} rad/s²): a given "
                          "limit may only tighten them")  # fmt: skip
    traj = smooth_within_limits(t_rec, q_rec, limits, cutoff, knot_spacing, margin,
                                memory_budget=memory_budget)  # fmt: skip
    res = replay(traj, robot, plant, period, perturb, seed, memory_budget=memory_budget, **options)
    metrics = {**res.metrics, **replay_errors(model, t_rec, q_rec, traj, res),
               "time_scale": traj.scale, "trajectory_duration_s": traj.duration,
               "recording_duration_s": float(t_rec[-1] - t_rec[0]), "cutoff_Hz": cutoff,
               "knot_spacing_s": knot_spacing, "position_margin_kept_rad": margin,
               "velocity_limit_rad_s": limits.velocity.tolist(),
               "acceleration_limit_rad_s2": limits.acceleration.tolist(),
               "model_velocity_limit_rad_s": allowed.velocity.tolist(),
               "model_acceleration_limit_rad_s2": allowed.acceleration.tolist(),
               "squeeze": traj.squeeze.tolist(), **limit_margins(traj, allowed)}  # fmt: skip
    return SimResult(res.log, metrics), traj


def run_teach(plant: str = "pinocchio", controller: str = "adaptive", period: float = 1e-3,
              jitter: float = 0.0, duration: float | None = None, perturb: float = 0.5, seed: int = 0,
              params: str = "kuka", progress: bool | None = False, **sim_options: Any
              ) -> SimResult:  # fmt: skip
    """The ``teach`` scenario: record ``duration`` s (default :data:`TEACH_DURATION`) of hand
    guiding, then smooth and replay under ``controller`` (weights off by ``perturb``; ``jitter``
    [s] and ``sim_options`` for the replay's :class:`SimConfig`).  The result's log is the
    replay's, plus the recording as ``record_t``, ``record_q``, ``hand_force``, ``hand_point``;
    its metrics the replay's plus ``hand_*`` of the recording."""
    robot = ym.load("fixed", params)
    rec = record_hand_guided(robot, plant, duration=duration or TEACH_DURATION, period=period, seed=seed,
                             progress=progress, jitter=jitter,
                             memory_budget=sim_options.get("memory_budget", MEMORY_BUDGET))  # fmt: skip
    t_rec, q_rec = rec.log["t"], rec.log["q"]
    res, _ = repeat(t_rec, q_rec, robot, plant, period, perturb, seed, controller=controller, jitter=jitter,
                    progress=progress, **sim_options)  # fmt: skip
    log = {**res.log, "record_t": t_rec, "record_q": q_rec, "hand_force": rec.log["hand_force"],
           "hand_point": rec.log["hand_point"]}  # fmt: skip
    rm = rec.metrics
    metrics = {**res.metrics, "record_stable": rm["stable"],
               **{k: rm[k] for k in ("hand_stiffness_N_per_m", "hand_damping_Ns_per_m", "hand_peak_force_N")}}
    return SimResult(log, metrics)
