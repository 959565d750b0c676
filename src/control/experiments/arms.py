"""Tracking on any arm with the default controller, no hand tuning: the any-arm acceptance.

:func:`track_arm` runs the closed loop a user would write for an arm that is not the youBot:
the controller is ``AdaptiveController(model, init=believed, period=T)`` with nothing else set
(its gains follow from the believed model and the period, :mod:`control.core.arm_gains`), the
believed model has every body's inertial parameters off by up to ``perturb`` (±50 % by default,
:func:`youbot_model.perturbed_model`) and every joint's viscous and Coulomb coefficients off by
as much (:func:`believed_model`; the controller starts with no friction weights and learns
them, but its feedback and friction sizes come from these coefficients), the plant is the true
arm (Pinocchio or MuJoCo), and the reference is the joint-space excitation of ``frantic`` on that arm
(:func:`control.experiments.setups.frantic_reference`: five harmonics of a 10 s period, |q̇| at
most min(1 rad/s, half the velocity limit), |q̈| ≤ 3 rad/s², 10 % of every range kept free).

The verdict compares the largest joint error over the last ``window`` seconds, a
configuration difference (``pinocchio.difference``, so continuous joints wrap), with
:data:`TRACKING_BOUND`, and requires every torque finite and within the effort limits.
``youbot acceptance --robot NAME ...`` prints these runs as a table.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.experiments.setups import frantic_reference
from control.sim.plants import KINDS, make_plant
from control.sim.simulation import SimConfig, simulate
from youbot_model.exceptions import OptionError, UnknownNameError

__all__ = ["ARMS", "TRACKING_BOUND", "arm_label", "believed_model", "track_arm", "tracking_row"]

#: The example-robot-data arms of the acceptance (any name or URDF of :func:`youbot_model.load_robot`
#: works the same).
ARMS = ("ur5", "panda", "xarm7", "so100")
#: The largest joint error [rad] allowed over the last ``window`` seconds.
TRACKING_BOUND = 2e-3


def arm_label(robot: Any) -> str:
    """A short name of ``robot`` for tables: its example-robot-data name, URDF stem or model name."""
    return str(getattr(robot, "robot_name", None) or robot.model.name)


def believed_model(model: pin.Model, perturb: float, seed: int = 0) -> pin.Model:
    """``model`` with every body's inertial parameters (:func:`youbot_model.perturbed_model`) and
    every joint's viscous [N·m·s/rad] and Coulomb [N·m] coefficients scaled by seeded factors in
    [1 − perturb, 1 + perturb]; ``model`` itself for ``perturb = 0``."""
    if perturb == 0:
        return model
    believed = ym.perturbed_model(model, perturb, seed)
    rng = np.random.default_rng([seed, 1])
    believed.damping = model.damping * rng.uniform(1 - perturb, 1 + perturb, model.nv)
    believed.friction = model.friction * rng.uniform(1 - perturb, 1 + perturb, model.nv)
    return believed


def track_arm(
    robot: str | Path | pin.RobotWrapper,
    plant: str = "pinocchio",
    *,
    period: float = 1e-3,
    duration: float = 60.0,
    window: float = 10.0,
    perturb: float = 0.5,
    seed: int = 0,
    tool: str | None = None,
    keep_log: bool = False,
    **controller_options: Any,
) -> dict[str, Any]:
    """One closed-loop run of the default adaptive controller on ``robot`` (module docstring).

    Args:
        robot: a name or URDF of :func:`youbot_model.load_robot`, or a ``RobotWrapper``.
        plant: ``"pinocchio"`` or ``"mujoco"``.
        period: control period T [s] (the controller is built for it).
        duration: simulated time [s]; window: the final stretch [s] the error is judged on.
        perturb: largest relative error of the believed inertial parameters and friction
            coefficients (0: exact; :func:`believed_model`).
        seed: of the perturbation and of the excitation.
        tool: tool frame (None: the robot's default).
        keep_log: also return the run's log (key ``"log"``: the arrays of
            :class:`~control.sim.simulation.SimResult`).
        **controller_options: fields of :class:`~control.core.adaptive.AdaptiveOptions`
            (none for the acceptance; ``nn_hidden`` where a plant's stiction needs the learned
            residual subnet).

    Returns:
        The simulation's metrics plus ``robot``, ``plant``, ``nv``, ``error_window_rad`` (the
        largest |q_d ⊖ q| over the window [rad]), ``error_window_per_joint_rad``, ``bandwidth_rad_s``,
        ``sampled_spectral_radius`` and ``passed``.

    Raises:
        UnknownNameError: an unknown plant, robot or tool frame; OptionError: a window not inside
        the duration.
    """
    if plant not in KINDS:
        raise UnknownNameError("plant", plant, KINDS)
    if not (0.0 < window <= duration):
        raise OptionError(f"window: expected a time in (0, duration = {duration:g}] s, got {window!r}")
    rob: Any = robot if not isinstance(robot, (str, Path)) else ym.load_robot(robot, tool=tool)
    tool = ym.tool_frame(rob, tool)
    model = rob.model
    believed = believed_model(model, perturb, seed)
    ctrl = AdaptiveController(model, init=believed, period=period, **controller_options)
    ref = frantic_reference(model, seed)
    t0 = time.perf_counter()
    result = simulate(make_plant(plant, rob, tool_frame=tool), ctrl, ref,
                      SimConfig(duration=duration, period=period, seed=seed, progress=False),
                      q0=ref.sample(0.0).q, dq0=np.zeros(model.nv))  # fmt: skip
    wall = time.perf_counter() - t0
    log, metrics = result.log, dict(result.metrics)
    last = log["t"] >= log["t"][-1] - window
    per_joint = np.abs(log["e"][last]).max(axis=0)
    err = float(per_joint.max())
    ok = (bool(metrics["stable"]) and err < TRACKING_BOUND and metrics["torque_limit_violations"] == 0
          and metrics["non_finite_torques"] == 0)  # fmt: skip
    metrics.update(robot=arm_label(rob), plant=plant, nv=int(model.nv), tool_frame=tool,
                   error_window_rad=err, error_window_per_joint_rad=per_joint.tolist(),
                   window_s=float(window),
                   bandwidth_rad_s=float(ctrl.gains.bandwidth),
                   sampled_spectral_radius=float(ctrl.arm_gains.spectral_radius),
                   compiled=bool(ctrl.compiled), wall_time_s=wall, passed=ok,
                   controller_options=dict(controller_options))  # fmt: skip
    if keep_log:
        metrics["log"] = log
    return metrics


def tracking_row(m: dict[str, Any]) -> str:
    """One Markdown table row of :func:`track_arm`'s metrics: arm, plant, joints, error over the
    window [rad], worst joint, max τ/limit, saturation episodes, sampled spectral radius, verdict."""
    worst = int(np.argmax(m["error_window_per_joint_rad"])) + 1
    opts = ", ".join(f"{k}={v}" for k, v in m["controller_options"].items()) or "defaults"
    return (f"| {m['robot']} | {m['plant']} | {m['nv']} | {m['error_window_rad']:.2e} | {worst} | "
            f"{m['max_torque_ratio']:.3f} | {m['saturation_episodes']} | "
            f"{m['sampled_spectral_radius']:.4f} | "
            f"{opts} | {'pass' if m['passed'] else 'FAIL'} |")  # fmt: skip
