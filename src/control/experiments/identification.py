"""The identification's acceptance experiment: synthetic logs of a perturbed robot along ``frantic``.

:func:`synthesize` writes the data that ``youbot identify --synthesize DIR`` identifies: a true
robot whose inertial parameters and friction differ from nominal by up to ``perturb``
(:func:`youbot_model.identify.perturbed_robot`), driven along the ``frantic`` excitation
(:func:`control.experiments.scenarios.frantic_reference`; seed 0 for ``train.npz``, seed 1 for the
held-out ``holdout.npz``), its torques by inverse dynamics plus Gaussian noise of ``noise`` times
each joint's effort limit (:func:`youbot_model.identify.synthetic_log`), and the true parameters
stored beside them (:func:`youbot_model.identify.truth_arrays`).

:func:`record` writes the same two logs from an engine instead
(:func:`control.experiments.recordings.record_excitation`: MuJoCo, the URDF's damping and friction
loss, a true stiction; or the Pinocchio plant), driven along ``frantic`` (seeds 0 and 1), or the
training run along a designed excitation (:func:`control.core.trajectories.load_trajectory`) and
the held-out run along ``frantic`` seed 1: a held-out trajectory the fit has never seen.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import youbot_model as ym
from control.experiments.recordings import record_excitation, write_recording
from control.experiments.scenarios import frantic_reference
from youbot_model import identify as idf
from youbot_model.exceptions import OptionError

__all__ = ["RUNS", "SOURCES", "SyntheticLog", "record", "synthesize"]

#: Where ``youbot identify --synthesize`` takes its torques from: inverse dynamics of a perturbed
#: robot (:func:`synthesize`), or an engine's closed-loop run of the URDF's robot (:func:`record`).
SOURCES = ("inverse-dynamics", "mujoco", "pinocchio")

#: (name, seed of the frantic excitation, offset of the noise seed from the robot's seed).
RUNS = (("train", 0, 10), ("holdout", 1, 20))


class SyntheticLog(NamedTuple):
    """One log written by :func:`synthesize`.

    Attributes:
        name: ``"train"`` or ``"holdout"``.
        path: the ``.npz`` file written (``t``, ``q``, ``dq``, ``tau``, ``tau_noise_std``, ...
            and the true parameters, :func:`youbot_model.identify.stored_truth`).
        samples: number of samples (at 1 kHz).
        reference_seed: seed of the frantic excitation.
        noise_seed: seed of the torque noise.
    """

    name: str
    path: Path
    samples: int
    reference_seed: int
    noise_seed: int


def synthesize(out: Path, perturb: float = 0.5, noise: float = 0.01, seed: int = 3,
               duration: float = 30.0) -> list[SyntheticLog]:  # fmt: skip
    """Write ``out/train.npz`` and ``out/holdout.npz`` (module docstring); ``out`` is created.

    Args:
        out: the directory to write into.
        perturb: parameter error fraction of the true robot (0.5: up to ±50 %).
        noise: torque noise standard deviation, a fraction of each joint's effort limit.
        seed: seed of the true robot (the noise: ``seed + 10`` and ``seed + 20``).
        duration: length of each run [s].

    Returns:
        The two logs, train first.
    """
    model = ym.load("fixed").model
    true = idf.perturbed_robot(model, perturb, seed)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    truth = idf.truth_arrays(true)
    logs = []
    for name, ref_seed, offset in RUNS:
        log = idf.synthetic_log(true, frantic_reference(model, seed=ref_seed), duration, noise=noise,
                                seed=seed + offset)  # fmt: skip
        path = write_recording({**log, **truth}, out / f"{name}.npz")
        logs.append(SyntheticLog(name, path, int(log["t"].size), ref_seed, seed + offset))
    return logs


def record(out: Path, plant: str = "mujoco", noise: float = 0.01, seed: int = 3, duration: float = 30.0,
           excitation: str | Path | None = None) -> list[SyntheticLog]:  # fmt: skip
    """Write ``out/train.npz`` and ``out/holdout.npz`` recorded on an engine (module docstring).

    Args:
        out: the directory to write into (created).
        plant: ``"mujoco"`` or ``"pinocchio"``.
        noise: torque noise standard deviation, a fraction of each joint's effort limit.
        seed: the noise's seeds are ``seed + 10`` and ``seed + 20``.
        duration: length of each run [s].
        excitation: a designed excitation's CSV (``youbot identify design``) for the training
            run (the held-out run follows ``frantic`` seed 1), or None for ``frantic`` seeds 0 and 1.

    Returns:
        The two logs, train first (``reference_seed`` −1 for the designed excitation).

    Raises:
        OptionError: an excitation of another joint count than the youBot's.
        LogError: an unreadable excitation file.
    """
    robot = ym.load("fixed")
    table = None
    if excitation is not None:
        from control.core.trajectories import load_trajectory

        table = load_trajectory(excitation)
        if table.n != robot.model.nv:
            raise OptionError(f"excitation {excitation}: a trajectory of {table.n} joints, the youBot has "
                              f"{robot.model.nv}")  # fmt: skip
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    logs = []
    for name, ref_seed, offset in RUNS:
        designed = table is not None and name == "train"
        reference = table if designed else None
        rec = record_excitation(robot, reference, duration, plant=plant, noise=noise, seed=seed + offset,
                                reference_seed=ref_seed)  # fmt: skip
        path = write_recording(rec, out / f"{name}.npz")
        logs.append(SyntheticLog(name, path, int(rec["t"].size), -1 if designed else ref_seed, seed + offset))
    return logs
