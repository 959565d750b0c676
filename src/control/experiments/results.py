"""A run's files: ``DIR/log.npz`` (the arrays) and ``DIR/result.json`` (the metrics).

:func:`save` writes a closed-loop :class:`~control.sim.simulation.SimResult` with the youBot
variant's metadata (joint names, base, parameter set, gripper), which
:func:`control.sim.logs.load_log` reads back; :func:`write_run` writes any log and metrics as
they are (a kinematic run's log carries its own ``joint_names``).  The metrics go through
:func:`control.sim.logs.jsonable` (non-finite numbers as strings).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from control.sim.logs import jsonable
from control.sim.simulation import SimResult
from youbot_model.files import atomic_path, atomic_write_text

__all__ = ["save", "write_run"]


def write_run(out: str | Path, log: dict[str, Any], metrics: dict[str, Any]) -> None:
    """Write ``out/log.npz`` (``log``, compressed) and ``out/result.json`` (``metrics``),
    creating the directory ``out``; each file is written atomically
    (:mod:`youbot_model.files`: the previous file or the new one, never a truncated one).

    Raises:
        OSError: ``out`` cannot be created or written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "log.npz") as tmp:
        np.savez_compressed(tmp, **log)
    atomic_write_text(out / "result.json", json.dumps(jsonable(metrics), indent=1) + "\n")


def save(result: SimResult, out: str | Path, robot: pin.RobotWrapper) -> None:
    """Write ``out/log.npz`` (arrays + variant metadata of ``robot``) and ``out/result.json``
    (metrics) of a closed-loop run.  A robot without a youBot ``variant`` (another arm,
    ``youbot_model.load_robot``) writes its joint names and ``robot`` (its name).

    Raises:
        OSError: ``out`` cannot be created or written."""
    meta: dict[str, Any] = {"joint_names": np.array(list(robot.model.names)[1:])}
    variant = getattr(robot, "variant", None)
    if variant is not None:
        meta.update(base=variant.base, params=variant.params, gripper=variant.gripper)
    else:
        meta["robot"] = str(getattr(robot, "robot_name", None) or robot.model.name)
    write_run(out, {**result.log, **meta}, result.metrics)
