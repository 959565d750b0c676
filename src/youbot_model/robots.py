"""Any serial robot for Pinocchio: load one by name or URDF, its tool frame, a planar base.

The toolkit's classes work on any Pinocchio model; the youBot is one robot among others::

    robot = youbot_model.load_robot("ur5")            # example-robot-data, found offline
    robot = youbot_model.load_robot("arm.urdf", tool="flange", package_dirs=["~/ws/src"])
    youbot_model.tool_frame(robot)                    # "tool0" for the UR5
    mobile = youbot_model.with_planar_base(robot)     # + base_x, base_y, base_yaw (nv 6 -> 9)

* :func:`load_robot`: ``"youbot"`` (:func:`youbot_model.load`), the name of a robot of the
  installed example-robot-data distribution (:func:`example_robots`: every
  ``*_description/urdf/*.urdf`` of its robots folder, by file stem) or a URDF path whose
  ``package://`` URIs are resolved against the given package directories, the URDF's folder and
  the example-robot-data share folder.
* :func:`tool_frame`: the one rule every model-taking class of the toolkit uses for its default
  tool frame.
* :func:`with_planar_base`: the youBot's mobile-base augmentation (prismatic x, prismatic y,
  revolute z, thesis Table 3-1) in front of any model.

Units: SI (m, rad, kg, kg·m²); frames are Pinocchio's (world = the model's universe).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from youbot_model.conventions import TOOL_FRAME
from youbot_model.description import EXAMPLE_ROBOTS, example_robots_dir, load, load_urdf, lock_joints
from youbot_model.exceptions import DescriptionError, OptionError, UnknownNameError
from youbot_model.models import as_model

__all__ = [
    "BASE_BODY_INERTIA",
    "PLANAR_BASE_JOINTS",
    "YOUBOT",
    "ExampleRobot",
    "PlanarJoint",
    "example_robots",
    "load_robot",
    "robot_names",
    "tool_frame",
    "with_planar_base",
]

#: The name :func:`load_robot` maps to :func:`youbot_model.load` (the youBot, fingers locked).
YOUBOT = "youbot"


class ExampleRobot(NamedTuple):
    """A robot of example-robot-data: its URDF and the joints locked at zero by default."""

    urdf: Path
    lock: tuple[str, ...]


@functools.lru_cache(maxsize=1)
def _example_table() -> dict[str, ExampleRobot]:
    try:
        root = example_robots_dir()
    except DescriptionError:
        return {}
    table: dict[str, ExampleRobot] = {}
    files = sorted(root.glob("*_description/urdf/*.urdf"))
    for path in files:  # the file stems first, then "_robot"-less aliases (ur10_robot -> ur10)
        table.setdefault(path.stem, ExampleRobot(path, ()))
    for path in files:
        if path.stem.endswith("_robot"):
            table.setdefault(path.stem[: -len("_robot")], ExampleRobot(path, ()))
    for name, (rel, lock) in EXAMPLE_ROBOTS.items():  # the curated entries win (panda's fingers)
        if (root / rel).is_file():
            table[name] = ExampleRobot(root / rel, tuple(lock))
    return table


def example_robots() -> dict[str, ExampleRobot]:
    """Name → :class:`ExampleRobot` of every URDF of the installed example-robot-data (no network).

    Built from the robots folder (:func:`youbot_model.example_robots_dir`): each
    ``*_description/urdf/*.urdf`` by its file stem (``"panda"``, ``"xarm7"``, ``"so100"``,
    ``"double_pendulum_continuous"``), a stem ending in ``_robot`` also without it
    (``"ur10"``), and the curated :data:`youbot_model.description.EXAMPLE_ROBOTS` entries
    (``"ur5"``; ``"panda"`` with its two finger joints locked).  Empty when example-robot-data
    is not installed.  Returns a copy.
    """
    return dict(_example_table())


def robot_names() -> tuple[str, ...]:
    """Every name :func:`load_robot` accepts: ``"youbot"``, then the example robots, sorted."""
    return (YOUBOT, *sorted(_example_table()))


def _share_dirs() -> list[str]:
    """The folder that ``package://example-robot-data/...`` URIs are relative to (if installed)."""
    try:
        return [str(example_robots_dir().parent.parent)]
    except DescriptionError:
        return []


def _is_path(x: object) -> bool:
    if isinstance(x, Path):
        return True
    return isinstance(x, str) and (x.endswith((".urdf", ".xml")) or "/" in x or os.sep in x)


def load_robot(
    name_or_urdf: str | Path,
    tool: str | None = None,
    lock: Sequence[str] = (),
    package_dirs: Iterable[str | Path] = (),
    *,
    geometry: bool = False,
    check_physical: bool = True,
) -> pin.RobotWrapper:
    """Load a robot by name or URDF into a ``pinocchio.RobotWrapper``.

    Args:
        name_or_urdf: ``"youbot"`` (:func:`youbot_model.load`: 5-joint arm, KUKA numbers,
            fingers locked), a name of :func:`robot_names` (example-robot-data, e.g. ``"ur5"``,
            ``"panda"``, ``"xarm7"``, ``"so100"``, ``"double_pendulum_continuous"``), or the path
            of a URDF file (a ``Path``, or a string ending in ``.urdf`` or holding a ``/``).
        tool: the tool frame (must be a frame of the model); default :func:`tool_frame`'s rule:
            ``gripper_tip`` when the model has it, else the model's last frame.
        lock: joints to lock at zero (removed from the dynamic model), in addition to a named
            robot's default ones (panda's fingers).
        package_dirs: folders that ``package://NAME/...`` URIs are resolved against (the URI
            names ``DIR/NAME/...``), before the URDF's own folder and the example-robot-data
            share folder.  Only the geometry reads the meshes.
        geometry: also build the collision and visual models (the meshes must be found); the
            default (False) builds the dynamics only, so a missing mesh does not matter.  The
            youBot always has its geometry (boxes and cylinders, no meshes).
        check_physical: refuse a body with a non-positive mass or an invalid inertia and
            inverted limits (:func:`youbot_model.load_urdf`).

    Returns:
        The RobotWrapper, with the attributes ``tool_frame`` (the resolved tool frame),
        ``urdf`` (the URDF file, a ``Path``) and ``robot_name`` (the name given, or the file's
        stem); the youBot also has its ``variant``.

    Raises:
        UnknownNameError: an unknown robot name (lists :func:`robot_names`), tool frame (lists
            the model's frames) or joint of ``lock``.
        DescriptionError: the URDF is missing or not loadable, or a mesh is missing with
            ``geometry=True``.
        ParameterError: a physically invalid body (with ``check_physical``).
    """
    lock = tuple(lock)
    if not all(isinstance(j, str) for j in lock):
        raise OptionError(f"lock: expected joint names, got {lock!r}")
    if isinstance(name_or_urdf, str) and name_or_urdf == YOUBOT:
        robot = load()
        if lock:
            variant = robot.variant
            robot = lock_joints(robot, lock)
            robot.model.name = YOUBOT
            robot.variant = variant
        return _finish(robot, tool, robot.variant.urdf, YOUBOT)
    if _is_path(name_or_urdf):
        path = Path(name_or_urdf).expanduser()
        label = path.stem
        default_lock: tuple[str, ...] = ()
    elif isinstance(name_or_urdf, str):
        entry = _example_table().get(name_or_urdf)
        if entry is None:
            raise UnknownNameError("robot", name_or_urdf, robot_names())
        path, default_lock, label = entry.urdf, entry.lock, name_or_urdf
    else:
        raise OptionError(f"robot: expected a robot name or a URDF path, got {type(name_or_urdf).__name__}")
    dirs = [str(Path(d).expanduser()) for d in package_dirs]
    dirs += [str(path.parent), *_share_dirs()]
    joints = tuple(dict.fromkeys((*default_lock, *lock)))
    robot = load_urdf(path, fixed_joints=joints, geometry=geometry, check_physical=check_physical,
                      package_dirs=dirs)  # fmt: skip
    return _finish(robot, tool, path, label)


def _finish(robot: pin.RobotWrapper, tool: str | None, path: Path, label: str) -> pin.RobotWrapper:
    robot.tool_frame = tool_frame(robot.model, tool)
    robot.urdf = Path(path)
    robot.robot_name = label
    return robot


def tool_frame(robot_or_model: object, tool: str | None = None) -> str:
    """The tool frame of a model: the default of every model-taking class of the toolkit.

    Args:
        robot_or_model: a ``pinocchio.Model`` or ``pinocchio.RobotWrapper``.
        tool: the frame asked for, or None for the default.

    Returns:
        ``tool`` when given (it must be a frame of the model); else the RobotWrapper's
        ``tool_frame`` attribute (:func:`load_robot` sets it); else ``gripper_tip``
        (:data:`youbot_model.TOOL_FRAME`) when the model has it; else the model's last frame
        (``tool0`` for the UR5, ``panda_hand_tcp`` for the panda).

    Raises:
        UnknownNameError: ``tool`` (or the wrapper's ``tool_frame``) is not a frame of the
            model; the message lists the model's frames.
        OptionError: ``robot_or_model`` is neither a Model nor a RobotWrapper.
    """
    model = as_model(robot_or_model, "robot")
    if tool is None and not isinstance(robot_or_model, pin.Model):
        tool = getattr(robot_or_model, "tool_frame", None)
    if tool is not None:
        if not isinstance(tool, str) or not model.existFrame(tool):
            raise UnknownNameError("frame", tool, [f.name for f in model.frames])
        return tool
    if model.existFrame(TOOL_FRAME):
        return TOOL_FRAME
    return str(model.frames[len(model.frames) - 1].name)


# ------------------------------------------------------------------------------ planar base


class PlanarJoint(NamedTuple):
    """One joint of the planar base: its name, type and limits (the youBot's planar URDF)."""

    name: str
    joint: type
    lower: float
    upper: float
    effort: float
    velocity: float


#: The joints :func:`with_planar_base` can add, by key: ``x`` and ``y`` prismatic along the world
#: x and y axes [m] (±10 m, 200 N, 0.8 m/s), ``yaw`` revolute about the world z axis [rad]
#: (±2π, 50 N·m, 1.5 rad/s): the youBot's ``base_x``, ``base_y``, ``base_yaw``.
PLANAR_BASE_JOINTS: dict[str, PlanarJoint] = {
    "x": PlanarJoint("base_x", pin.JointModelPX, -10.0, 10.0, 200.0, 0.8),
    "y": PlanarJoint("base_y", pin.JointModelPY, -10.0, 10.0, 200.0, 0.8),
    "yaw": PlanarJoint("base_yaw", pin.JointModelRZ, -2 * math.pi, 2 * math.pi, 50.0, 1.5),
}
#: The inertia of an intermediate body of the planar base (``base_x_link``, ``base_y_link``):
#: 1 g and 1e-6 kg·m² about its origin, as the youBot's planar URDF has them.
BASE_BODY_INERTIA = pin.Inertia(0.001, np.zeros(3), 1e-6 * np.eye(3))


def with_planar_base(model_or_robot: object, joints: Sequence[str] = ("x", "y", "yaw")) -> object:
    """``model_or_robot`` mounted on a planar base: the mobile-base augmentation of any model.

    The joints of ``joints`` (keys of :data:`PLANAR_BASE_JOINTS`, in the order given; default
    prismatic x, prismatic y, revolute z: the youBot's ``base_x``, ``base_y``, ``base_yaw``)
    are added in front of the model's first joint, at the world origin; the model's universe
    (its world-fixed bodies, whose inertia Pinocchio keeps on the universe: the youBot's
    platform, the UR5's base link) becomes the last added body, the other added bodies carry
    :data:`BASE_BODY_INERTIA` (as does the last one when the world-fixed bodies are massless).
    Each added joint has a joint frame of its name and a body frame ``<name>_link``.  The
    kinematics and dynamics are those of the youBot's planar variant for the youBot
    (``with_planar_base(load())`` and ``load("planar")`` agree on M, g and the tool pose).

    Args:
        model_or_robot: a ``pinocchio.Model`` or ``pinocchio.RobotWrapper``.
        joints: which base joints, e.g. ``("yaw",)`` for the youBot's ``yaw`` variant.

    Returns:
        A new ``pinocchio.Model`` (nv + len(joints)) for a Model; for a RobotWrapper a new
        RobotWrapper (collision and visual geometry carried over) with the same ``tool_frame``.

    Raises:
        UnknownNameError: a key not in :data:`PLANAR_BASE_JOINTS`.
        OptionError: no key, a repeated one, or a joint or frame name the model already has.
    """
    arm = as_model(model_or_robot, "model_or_robot")
    keys = tuple(joints) if not isinstance(joints, str) else (joints,)
    for key in keys:
        if key not in PLANAR_BASE_JOINTS:
            raise UnknownNameError("planar base joint", key, PLANAR_BASE_JOINTS)
    if not keys or len(set(keys)) != len(keys):
        raise OptionError(f"joints: expected distinct keys of {tuple(PLANAR_BASE_JOINTS)}, got {keys!r}")
    base = pin.Model()
    base.name = arm.name
    parent, frame = 0, 0
    for k, key in enumerate(keys):
        spec = PLANAR_BASE_JOINTS[key]
        for name in (spec.name, f"{spec.name}_link"):
            if arm.existJointName(name) or arm.existFrame(name):
                raise OptionError(f"the model already has a joint or frame named {name!r}")
        parent = base.addJoint(parent, spec.joint(), pin.SE3.Identity(), spec.name)
        last = k == len(keys) - 1
        if not last or not arm.inertias[0].mass > 0.0:  # the last body: the arm's world-fixed bodies
            base.appendBodyToJoint(parent, BASE_BODY_INERTIA, pin.SE3.Identity())
        frame = base.addJointFrame(parent, frame)
        frame = base.addBodyFrame(f"{spec.name}_link", parent, pin.SE3.Identity(), frame)
    robot: Any = model_or_robot if not isinstance(model_or_robot, pin.Model) else None
    if robot is not None and isinstance(getattr(robot, "collision_model", None), pin.GeometryModel):
        model, collision = pin.appendModel(base, arm, pin.GeometryModel(), robot.collision_model, frame,
                                           pin.SE3.Identity())  # fmt: skip
        _, visual = pin.appendModel(base, arm, pin.GeometryModel(), robot.visual_model, frame,
                                    pin.SE3.Identity())  # fmt: skip
    else:
        model = pin.appendModel(base, arm, frame, pin.SE3.Identity())
        collision, visual = pin.GeometryModel(), pin.GeometryModel()
    for key in keys:
        spec = PLANAR_BASE_JOINTS[key]
        jid = model.getJointId(spec.name)
        iq, iv = model.joints[jid].idx_q, model.joints[jid].idx_v
        model.lowerPositionLimit[iq], model.upperPositionLimit[iq] = spec.lower, spec.upper
        model.effortLimit[iv], model.velocityLimit[iv] = spec.effort, spec.velocity
        model.damping[iv] = model.friction[iv] = 0.0
    if robot is None:
        return model
    out = pin.RobotWrapper(model, collision, visual)
    out.tool_frame = tool_frame(robot)
    return out
