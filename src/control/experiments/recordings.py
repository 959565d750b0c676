"""Recordings as a real arm makes them: an engine's run along an excitation, with torque noise.

:func:`record_excitation` is the generator of the identification experiments on an independent
engine: the plant (MuJoCo by default, the URDF's damping and friction loss — a true stiction —
or the Pinocchio plant, optionally with Stribeck friction) is driven along a joint-space
reference (the ``frantic`` excitation of a seed, a designed excitation, any reference with
``sample(t)``) by a plain PD + bias controller of the *nominal* model, exactly as a user drives
a real arm to record it:

.. math::

    \\tau = \\hat M(q)\\,(\\ddot q_d + 2\\zeta\\omega\\,\\dot e + \\omega^2 e)
            + \\hat c(q, \\dot q) + \\hat g(q) + \\hat d \\odot \\dot q_d
            + \\hat f \\odot \\tanh(\\dot q_d / w)

(:class:`~control.core.baselines.ComputedTorque` with friction feed-forward; ``ω`` =
:data:`RECORDING_BANDWIDTH`, ``w`` = :data:`FEEDFORWARD_WIDTH`).  The recorded torque is the
commanded one plus white Gaussian noise of ``noise`` times each joint's effort limit (the torque
sensor's, or the motor current's, noise); positions and velocities are the plant's.  Nothing of
the identification is used: the recording knows the engine, not the model being fitted.

:func:`write_recording` writes it as the documented CSV (``t, q1.., dq1.., tau1..``,
:func:`youbot_model.identify.save_csv`) or as a ``.npz`` that also holds ``tau_noise_std`` (the
noise floor the identification report compares with).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.baselines import ComputedTorque
from control.experiments.setups import frantic_reference
from control.sim.plants import KINDS, make_plant
from control.sim.simulation import SimConfig, simulate
from youbot_model import identify as idf
from youbot_model.exceptions import OptionError, UnknownNameError
from youbot_model.files import atomic_path
from youbot_model.validation import as_positive, as_seed

__all__ = ["FEEDFORWARD_WIDTH", "RECORDING_BANDWIDTH", "record_excitation", "write_recording"]

#: Bandwidth ω [rad/s] of the recording controller's PD.
RECORDING_BANDWIDTH = 60.0
#: Width w [rad/s] of the recording controller's friction feed-forward tanh(q̇_d / w).
FEEDFORWARD_WIDTH = 0.01


def record_excitation(
    robot: pin.RobotWrapper | None = None,
    reference: Any = None,
    duration: float = 40.0,
    *,
    plant: str = "mujoco",
    noise: float = 0.01,
    seed: int = 0,
    reference_seed: int = 0,
    period: float = 1e-3,
    plant_options: dict[str, Any] | None = None,
) -> dict[str, np.ndarray]:
    """A recording of ``robot`` driven along ``reference`` on an engine (module docstring).

    Args:
        robot: the arm (default the fixed-base youBot, ``youbot_model.load("fixed")``).
        reference: a joint-space reference with ``sample(t)`` (default
            :func:`~control.experiments.setups.frantic_reference` of ``reference_seed``); the
            run starts at rest at ``reference.sample(0).q``.
        duration: recorded time [s] > 0.
        plant: ``"mujoco"`` (default) or ``"pinocchio"``.
        noise: torque noise standard deviation, a fraction (>= 0) of each joint's effort limit.
        seed: seed of the torque noise.
        reference_seed: seed of the default ``frantic`` excitation.
        period: control (= sample) period [s].
        plant_options: passed to :func:`control.sim.plants.make_plant` (e.g.
            ``{"friction": "stribeck"}`` on the Pinocchio plant).

    Returns:
        ``{"t" (N,) [s], "q" (N, n) [rad], "dq" (N, n) [rad/s], "tau" (N, n) [N·m] (with noise),
        "tau_noise_std" (n,) [N·m]}``, what :func:`youbot_model.identify.load_recording` reads.

    Raises:
        UnknownNameError: an unknown plant.
        OptionError: a negative noise, a bad duration or period.
    """
    if plant not in KINDS:
        raise UnknownNameError("plant", plant, KINDS)
    duration = as_positive(duration, "duration", "s")
    period = as_positive(period, "period", "s")
    if not (isinstance(noise, (int, float)) and not isinstance(noise, bool) and 0.0 <= noise < np.inf):
        raise OptionError(f"noise: expected a fraction >= 0 of the effort limit, got {noise!r}")
    robot = ym.load("fixed") if robot is None else robot
    model = robot.model
    if reference is None:
        reference = frantic_reference(model, as_seed(reference_seed, "reference_seed"))
    ctrl = ComputedTorque(model, RECORDING_BANDWIDTH, friction=True, coulomb_width=FEEDFORWARD_WIDTH)
    start = reference.sample(0.0)
    result = simulate(make_plant(plant, robot, **(plant_options or {})), ctrl, reference,
                      SimConfig(duration=duration, period=period, seed=as_seed(seed, "seed")),
                      q0=start.q, dq0=np.zeros(model.nv))  # fmt: skip
    log = result.log
    std = float(noise) * np.asarray(model.effortLimit, dtype=float)
    rng = np.random.default_rng([seed, 7])
    tau = np.asarray(log["tau"], dtype=float) + rng.standard_normal(log["tau"].shape) * std
    return {"t": np.asarray(log["t"], dtype=float), "q": np.asarray(log["q"], dtype=float),
            "dq": np.asarray(log["dq"], dtype=float), "tau": tau, "tau_noise_std": std}  # fmt: skip


def write_recording(recording: dict[str, np.ndarray], path: str | Path) -> Path:
    """Write a recording as the documented CSV (``.csv``) or as ``.npz`` (which keeps every array,
    e.g. ``tau_noise_std``), atomically.

    Raises:
        OptionError: ``path`` is neither a ``.csv`` nor a ``.npz`` file name.
    """
    path = Path(path)
    if path.suffix not in (".csv", ".npz"):
        raise OptionError(f"path: expected a .csv or .npz file name, got {str(path)!r}")
    with atomic_path(path) as tmp:
        if path.suffix == ".csv":
            idf.save_csv(recording, tmp)
        else:
            arrays: dict[str, Any] = dict(recording)
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **arrays)
    return path
