"""Synthetic identification data: a perturbed "true" robot and its inverse-dynamics log.

The acceptance experiment of the identification: :func:`perturbed_robot` is a robot whose
inertial parameters and friction are off nominal by a seeded fraction, :func:`synthetic_log` its
torques along a joint trajectory with Gaussian noise, and :func:`truth_arrays` /
:func:`stored_truth` the true parameters stored beside such a log in a ``.npz`` file (so that a
report can compare the estimate with them).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from youbot_model import dynamics
from youbot_model.exceptions import OptionError
from youbot_model.identify.preprocessing import COULOMB_WIDTH

__all__ = ["TRUTH_FIELDS", "perturbed_robot", "stored_truth", "synthetic_log", "truth_arrays"]

#: The fields of a ``.npz`` log holding the true parameters (:func:`truth_arrays`).
TRUTH_FIELDS = ("true_parameters", "true_friction")


def perturbed_robot(model: pin.Model, fraction: float, seed: int = 0) -> pin.Model:
    """A "true" robot: :func:`youbot_model.perturb.perturbed_model` (mass, lever and inertia of
    every body scaled by seeded factors in [1 − fraction, 1 + fraction]) with its viscous and
    Coulomb friction scaled the same way (seeded by ``seed + 1000``)."""
    from youbot_model.perturb import perturbed_model

    true = perturbed_model(model, fraction, seed)
    rng = np.random.default_rng(seed + 1000)
    p = float(fraction)
    true.damping = model.damping * rng.uniform(1 - p, 1 + p, model.nv)
    true.friction = model.friction * rng.uniform(1 - p, 1 + p, model.nv)
    return true


def synthetic_log(
    model: pin.Model,
    reference: Any,
    duration: float,
    rate: float = 1000.0,
    noise: float = 0.01,
    seed: int = 0,
    coulomb_width: float = COULOMB_WIDTH,
) -> dict[str, np.ndarray]:
    """Inverse-dynamics data of ``model`` along a joint trajectory, with Gaussian torque noise.

    ``τ = RNEA(q, q̇, q̈) + d ⊙ q̇ + f ⊙ tanh(q̇/w) + ε``, ``ε ~ N(0, (noise · effort_j)²)``
    independent per sample and joint, with ``d, f = model.damping, model.friction`` and the
    effort limits ``model.effortLimit`` [N·m].

    Args:
        model: the true robot.
        reference: a joint trajectory with ``sample_many(times) -> (q, dq, ddq)`` (e.g.
            ``control.experiments.scenarios.frantic_reference(model, seed)``).
        duration: length [s]; rate: sampling rate [Hz].
        noise: noise standard deviation as a fraction of each joint's effort limit.
        seed: seed of the noise.

    Returns:
        A log mapping (``numpy.savez`` it, or pass it to :func:`~youbot_model.identify.fit.identify`):
        ``t``, ``q``, ``dq``,
        ``tau``, ``tau_noise_std`` (n,) [N·m], ``effort_limit``, ``joint_names``.
    """
    if not (math.isfinite(duration) and duration > 0 and math.isfinite(rate) and rate > 0):
        raise OptionError(f"duration, rate: expected positive numbers, got {duration!r}, {rate!r}")
    if not (math.isfinite(noise) and noise >= 0):
        raise OptionError(f"noise: expected a fraction >= 0, got {noise!r}")
    t = np.arange(round(duration * rate) + 1) / rate
    q, dq, ddq = reference.sample_many(t)
    data = model.createData()
    tau = np.array([dynamics.inverse_dynamics(model, data, a, b, c)
                    for a, b, c in zip(q, dq, ddq, strict=True)])  # fmt: skip
    tau += model.damping * dq + model.friction * np.tanh(dq / coulomb_width)
    std = noise * np.asarray(model.effortLimit, dtype=float)
    tau += np.random.default_rng(seed).standard_normal(tau.shape) * std
    return {"t": t, "q": np.asarray(q), "dq": np.asarray(dq), "tau": tau, "tau_noise_std": std,
            "effort_limit": np.asarray(model.effortLimit, dtype=float),
            "joint_names": np.array(list(model.names)[1:])}  # fmt: skip


def truth_arrays(model: pin.Model) -> dict[str, np.ndarray]:
    """The true parameters of a robot, to store beside its log (``numpy.savez(path, **log,
    **truth_arrays(model))``): ``true_parameters`` (10 nb,) [kg, kg·m, kg·m²]
    (:func:`youbot_model.dynamics.parameter_vector`) and ``true_friction`` ``[d; f]`` (2n,)
    [N·m·s/rad, N·m] (:func:`youbot_model.dynamics.friction_parameters`)."""
    return {"true_parameters": dynamics.parameter_vector(model),
            "true_friction": dynamics.friction_parameters(model)}  # fmt: skip


def stored_truth(path: str | Path) -> tuple[np.ndarray, np.ndarray] | None:
    """The true ``(parameters, friction)`` stored in a ``.npz`` log by :func:`truth_arrays`, or
    None (not a ``.npz`` file, or no true parameters in it)."""
    if not str(path).endswith(".npz"):
        return None
    with np.load(path) as z:
        if all(k in z.files for k in TRUTH_FIELDS):
            return z[TRUTH_FIELDS[0]], z[TRUTH_FIELDS[1]]
    return None
