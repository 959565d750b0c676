"""Reading simulation logs for playback and plots: one checked view of every log layout.

Two layouts exist:

* **closed loop** (:func:`control.experiments.scenarios.save`, ``youbot simulate <scenario> --out DIR``):
  ``t`` (n,) [s]; ``q``, ``q_d`` (n, nq) [rad] (configurations: ``nq = nv`` but for continuous
  joints, ``(cos θ, sin θ)``), ``dq``, ``dq_d``, ``ddq_d``, ``e = q_d ⊖ q`` (n, nv) [rad, rad/s, rad/s²];
  ``tau`` and ``tau_<subnet>`` (n, nv) [N·m]; ``tool_pos``, ``tool_pos_d`` (n, 3) [m] and
  ``tool_rot``, ``tool_rot_d`` (n, 3, 3), world frame; ``status`` (n,); ``t_w`` (m,) [s] and
  ``weights`` (m, P); ``effort_limit`` (nv,) [N·m]; ``joint_names`` (nv,); ``base``, ``params``,
  ``gripper`` (the model variant).
* **kinematic** (:mod:`control.experiments.kinematic`, ``youbot simulate kinematic-circle --out DIR``):
  ``t``; ``q``, ``dq`` of the solved joints; ``p``, ``R`` (tool pose), ``p_d``, ``R_d``
  (desired), world frame; ``position_error`` (n, 3) [m]; ``orientation_error`` (n, 3) [rad];
  ``joint_names``; ``base_pose`` (n, 3) [m, m, rad] for a moving base.  :func:`load_log` renames
  ``p``, ``R``, ``p_d``, ``R_d`` to ``tool_pos``, ``tool_rot``, ``tool_pos_d``, ``tool_rot_d``.

* **recording** (a real robot's run, or any log without a tool path or a reference): ``t`` (n,)
  [s], ``q`` (n, nv) [rad], optional ``dq`` [rad/s] and ``tau`` [N·m]; a ``.npz`` file with just
  these fields, a CSV, a ``rostopic echo -p`` CSV or a ROS 1 / ROS 2 bag of
  ``sensor_msgs/JointState`` — read by :func:`youbot_model.identify.read_joint_states`, the
  identification's reader (joints by name, times from the header stamps, optional checks of the
  sample times and the joint limits and the thesis angle convention).  :func:`load_log` adds the
  tool path ``tool_pos``, ``tool_rot`` by forward kinematics of the model's tool frame
  (:func:`youbot_model.tool_frame`); a recording has no reference (no ``tool_pos_d``, ``q_d``).

The model variant is the log's ``base``/``params`` when present; otherwise ``base`` follows from
the joint names (``base_x`` → ``"planar"``, ``base_yaw`` → ``"yaw"``, else ``"fixed"``) or, with
no names either, from the number of joints (5, 6, 8), and ``params`` is ``"kuka"``.

Another arm: ``load_log(..., robot=)`` (a name or URDF of :func:`youbot_model.load_robot`, or a
RobotWrapper) is the model the log is drawn and its forward kinematics computed with, instead of
the youBot variant; a log written by :func:`control.experiments.scenarios.run_scenario` on another
arm records its ``robot`` name, which is used when it is one of :func:`youbot_model.robot_names`.
An arm other than the youBot is drawn with :func:`link_geometry` (a cylinder along every link, from
the joint placements; no meshes).

Every problem is a :class:`youbot_model.exceptions.LogError` naming the file and the field.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin

import youbot_model as ym
from youbot_model.exceptions import LogError, NonFiniteError, OptionError
from youbot_model.models import as_model
from youbot_model.robots import YOUBOT

__all__ = ["FIELD_INFO", "LINK_COLOR", "Log", "jsonable", "link_geometry", "load_log"]

#: What each field holds (for error messages): description, unit, shape.
FIELD_INFO: dict[str, str] = {
    "t": "sample times [s], shape (n,)",
    "q": "joint positions [rad], shape (n, nv)",
    "dq": "joint velocities [rad/s], shape (n, nv)",
    "q_d": "desired joint positions [rad], shape (n, nv)",
    "e": "joint errors q_d - q [rad], shape (n, nv)",
    "tau": "joint torques [N*m], shape (n, nv)",
    "tool_pos": "tool position in the world [m], shape (n, 3)",
    "tool_pos_d": "desired tool position in the world [m], shape (n, 3)",
    "tool_rot": "tool orientation in the world, shape (n, 3, 3)",
    "tool_rot_d": "desired tool orientation in the world, shape (n, 3, 3)",
    "t_w": "times of the logged weights [s], shape (m,)",
    "weights": "adaptive weights, shape (m, P)",
    "effort_limit": "torque limits [N*m], shape (nv,)",
    "joint_names": "names of the logged joints, shape (nv,)",
    "position_error": "tool position error p_d - p [m], shape (n, 3)",
    "base_pose": "moving base pose (x [m], y [m], yaw [rad]), shape (n, 3)",
}

def jsonable(x: Any) -> Any:
    """``x`` made writable by ``json.dumps(..., allow_nan=False)``: the one JSON sanitiser of the
    toolkit's result files.

    Mappings become dicts with string keys, tuples and lists become lists, numpy arrays become
    (nested) lists, numpy scalars become Python ones, and non-finite floats become the strings
    ``"inf"``, ``"-inf"`` and ``"nan"`` (JSON has no such numbers).  Everything else is returned
    as it is.
    """
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return x


_KINEMATIC_RENAMES = {"p": "tool_pos", "R": "tool_rot", "p_d": "tool_pos_d", "R_d": "tool_rot_d"}
#: A log holding none of these is a recording (no tool path and no reference).
_SIMULATED = ("tool_pos", "tool_rot", "p", "R", "tool_pos_d", "p_d", "q_d", "e")
#: The fields of a recording taken over from a ``.npz`` file besides t, q, dq, tau, joint_names.
_RECORDING_META = ("base", "params", "effort_limit")
#: Fields with one row per sample of ``t`` and their trailing shape ("nv" = one column per joint,
#: "nq" = per configuration coordinate: two for a continuous joint).
_PER_SAMPLE: dict[str, tuple[object, ...]] = {
    "q": ("nq",), "dq": ("nv",), "q_d": ("nq",), "dq_d": ("nv",), "ddq_d": ("nv",), "e": ("nv",),
    "tau": ("nv",), "tool_pos": (3,), "tool_pos_d": (3,), "tool_rot": (3, 3), "tool_rot_d": (3, 3),
    "position_error": (3,), "orientation_error": (3,), "base_pose": (3,), "status": (),
}  # fmt: skip
_BASE_BY_NV = {5: "fixed", 6: "yaw", 8: "planar"}
#: Fields that must hold real numbers (besides ``tau_<subnet>``): text or complex numbers refused.
_NUMERIC = frozenset(("t", "t_w", "weights", "effort_limit", "p", "R", "p_d", "R_d", *_PER_SAMPLE))


class Log:
    """A checked simulation log (SI units, world frame); build it with :func:`load_log`.

    Attributes:
        arrays: the fields (closed-loop names, see the module docstring).
        path: the file it was read from, if any.
        kind: ``"closed-loop"``, ``"kinematic"`` or ``"recording"``.
        base, params: the model variant (see the module docstring).
        joint_names: names of the columns of ``q`` (nv,).
        metrics: the run's metrics (``result.json`` beside the file, or the result's), maybe empty.
        notes: warnings about a recording (checks let through with ``force``).
    """

    def __init__(self, arrays: dict[str, np.ndarray], path: Path | None, metrics: dict[str, Any],
                 notes: tuple[str, ...] = (), robot: pin.RobotWrapper | None = None):  # fmt: skip
        self.path = path
        self._given = robot
        self.metrics = dict(metrics)
        self.notes = tuple(notes)
        recording = not any(k in arrays for k in _SIMULATED)
        self.arrays = {_KINEMATIC_RENAMES.get(k, k): v for k, v in arrays.items()}
        self.kind = "kinematic" if "p" in arrays and "tool_pos" not in arrays else \
            "recording" if recording else "closed-loop"
        self._where = str(path) if path is not None else "log"
        self.require("t", "q")
        t, q = self.arrays["t"], self.arrays["q"]
        if t.ndim != 1 or t.size < 1:
            self._fail("t", f"expected a non-empty vector of times [s], got shape {t.shape}")
        if q.ndim != 2 or q.shape[1] < 1:
            self._fail("q", f"expected {FIELD_INFO['q']}, got shape {q.shape}")
        #: configuration coordinates (columns of q) and joints (columns of dq, tau, e): they differ
        #: with continuous joints
        self.nq = int(q.shape[1])
        self.nv = next((int(a.shape[1]) for a in map(self.arrays.get, ("dq", "tau", "e"))
                        if a is not None and a.ndim == 2), self.nq)  # fmt: skip
        self._check_rows()
        if not np.all(np.diff(t[np.isfinite(t)]) > 0):
            self._fail("t", "the sample times are not increasing")
        self.joint_names = self._joint_names()
        self.base, self.params = self._variant()
        self._robot: pin.RobotWrapper | None = None
        if robot is not None:
            self._robot = _drawable(robot)
            self.configurations(self._robot.model, self.arrays["q"][:1])  # the joints, by name

    # ---------------------------------------------------------------- access
    def __contains__(self, key: str) -> bool:
        return key in self.arrays

    def __getitem__(self, key: str) -> np.ndarray:
        self.require(key)
        return self.arrays[key]

    def get(self, key: str, default: Any = None) -> Any:
        return self.arrays.get(key, default)

    @property
    def t(self) -> np.ndarray:
        """Sample times (n,) [s]."""
        return self.arrays["t"]

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.arrays["t"].size)

    @property
    def title(self) -> str:
        """A short label: scenario, controller and plant when known, else the file name."""
        m = self.metrics
        parts = [str(m[k]) for k in ("scenario", "controller", "plant") if k in m]
        if parts:
            return " / ".join(parts)
        if self.path is None:
            return "log"
        return self.path.name if self.kind == "recording" else self.path.parent.name

    def require(self, *fields: str, purpose: str = "") -> None:
        """Raise :class:`LogError` naming the first of ``fields`` that the log lacks."""
        for f in fields:
            if f not in self.arrays:
                what = f" ({FIELD_INFO[f]})" if f in FIELD_INFO else ""
                need = f", needed {purpose}" if purpose else ""
                held = ", ".join(sorted(self.arrays)) or "nothing"
                self._fail(f, f"missing{what}{need}; the file holds: {held}")

    def finite_samples(self, *fields: str) -> int:
        """Number of leading samples whose ``t`` and ``fields`` are all finite (an unstable run's
        log ends with non-finite rows)."""
        ok = np.isfinite(self.t)
        for f in fields:
            a = self[f]
            ok &= np.isfinite(a.reshape(a.shape[0], -1)).all(axis=1)
        bad = np.flatnonzero(~ok)
        return int(bad[0]) if bad.size else self.n

    def check_finite(self, *fields: str, purpose: str = "") -> None:
        """Raise :class:`~youbot_model.exceptions.NonFiniteError` naming the first sample (index
        and time [s]) whose ``t`` or ``fields`` hold a NaN or an infinity, and its joint (the
        column's name, for a field with one column per joint), instead of stopping there without
        a word.  The message reads ``PATH: field 'q': non-finite value at sample K of N (t = T s),
        joint NAME; PURPOSE``."""
        k = self.finite_samples(*fields)
        if k >= self.n:
            return
        bad = next((f for f in fields if not np.isfinite(self[f][k]).all()), "t")
        joint = ""
        if bad != "t":
            row = np.asarray(self[bad][k]).reshape(-1)
            j = int(np.flatnonzero(~np.isfinite(row))[0])
            names = self.joint_names if row.size == len(self.joint_names) else ()
            joint = f", joint {names[j]} (column {j})" if names else f", column {j}"
        need = f"; {purpose}" if purpose else ""
        where = ": ".join(p for p in (None if self.path is None else str(self.path), f"field '{bad}'") if p)
        raise NonFiniteError(f"{where}: non-finite value at sample {k} of {self.n} (t = {float(self.t[k])!r} "
                             f"s){joint}{need}")  # fmt: skip

    # ---------------------------------------------------------------- model
    def robot(self) -> pin.RobotWrapper:
        """The model of this log with its visual geometry (cached): the robot given to
        :func:`load_log`, else the robot the log records (``robot``, when it is a name of
        :func:`youbot_model.robot_names`; tool frame ``tool_frame`` of its metrics), else the
        youBot variant (``base``, ``params``).  An arm other than the youBot carries
        :func:`link_geometry` as its visual model."""
        if self._robot is None:
            name = self._meta("robot")
            if name is not None and name != YOUBOT and name in ym.robot_names():
                tool = self._meta("tool_frame")
                robot = ym.load_robot(name)
                self._robot = _drawable(ym.load_robot(name, tool=tool) if tool is not None and
                                        robot.model.existFrame(tool) else robot)  # fmt: skip
            else:
                self._robot = ym.load(self.base, self.params)
        return self._robot

    @property
    def model_label(self) -> str:
        """The model's name for messages: ``'ur5' robot`` for another arm, ``'fixed' model`` for
        the youBot."""
        robot = self._robot
        if robot is not None and getattr(robot, "variant", None) is None:
            return f"{getattr(robot, 'robot_name', None) or robot.model.name!r} robot"
        return f"{self.base!r} model"

    def configurations(self, model: pin.Model, q: np.ndarray | None = None) -> np.ndarray:
        """The logged joint positions as full configurations of ``model`` (rows, model.nq) [rad]:
        the log's columns placed by joint name (one per joint, two for a continuous joint's
        ``(cos θ, sin θ)``, or its angle [rad] in a log of one column per joint), the other
        joints at the neutral configuration."""
        q = self.arrays["q"] if q is None else q
        out = np.tile(pin.neutral(model), (q.shape[0], 1))
        col = 0
        for name in self.joint_names:
            if not model.existJointName(name):
                recorded = self._meta("robot")
                hint = f"; the log is of the robot {recorded!r}: give its model (--robot)" if recorded else ""
                self._fail("joint_names", f"joint {name!r} is not in the {self.model_label} "
                                          f"(joints: {', '.join(list(model.names)[1:])}){hint}")  # fmt: skip
            j = model.joints[model.getJointId(name)]
            angle = j.nq == 2 and self.nq == self.nv  # a continuous joint logged as its angle [rad]
            width = 1 if angle else j.nq
            if j.nv != 1 or j.nq > 2 or col + width > q.shape[1]:
                self._fail("joint_names", f"joint {name!r} has {j.nq} coordinates; expected 1 "
                                          "(2: continuous)")  # fmt: skip
            if angle:
                out[:, j.idx_q], out[:, j.idx_q + 1] = np.cos(q[:, col]), np.sin(q[:, col])
            else:
                out[:, j.idx_q:j.idx_q + j.nq] = q[:, col:col + j.nq]
            col += width
        return out

    def fill_tool_path(self) -> Log:
        """Add ``tool_pos`` (n, 3) [m] and ``tool_rot`` (n, 3, 3), world frame, by forward
        kinematics of the model's tool frame (:func:`youbot_model.tool_frame`) where the log lacks
        them (a recording); samples with non-finite positions get NaN.  Returns the log."""
        if "tool_pos" in self.arrays and "tool_rot" in self.arrays:
            return self
        robot = self.robot()
        model = robot.model
        data = model.createData()
        frame = model.getFrameId(ym.tool_frame(robot))
        qs = self.configurations(model)
        pos, rot = np.full((self.n, 3), np.nan), np.full((self.n, 3, 3), np.nan)
        for k in np.flatnonzero(np.isfinite(qs).all(axis=1)):
            pin.forwardKinematics(model, data, qs[k])
            M = pin.updateFramePlacement(model, data, frame)
            pos[k], rot[k] = M.translation, M.rotation
        self.arrays.setdefault("tool_pos", pos)
        self.arrays.setdefault("tool_rot", rot)
        return self

    # ---------------------------------------------------------------- checks
    def _fail(self, field: str, problem: str) -> None:
        raise LogError(problem, self.path if self.path is not None else None, field)

    def _check_rows(self) -> None:
        for name, values in self.arrays.items():
            if (name in _NUMERIC or name.startswith("tau_")) and values.dtype.kind not in "iuf":
                kind = {"U": "text", "S": "bytes", "c": "complex numbers", "b": "booleans"}.get(
                    values.dtype.kind, "not numbers")  # fmt: skip
                self._fail(name, f"expected real numbers, got an array of dtype {values.dtype.str} ({kind})")
        n = self.arrays["t"].shape[0]
        for name, tail in _PER_SAMPLE.items():
            a = self.arrays.get(name)
            if a is None:
                continue
            want = tuple(self.nv if d == "nv" else self.nq if d == "nq" else d for d in tail)
            if a.ndim < 1 or a.shape[0] != n:
                rows = a.shape[0] if a.ndim else 0
                self._fail(name, f"has {rows} rows, expected {n} (one per entry of 't') — truncated or "
                                 "inconsistent log")  # fmt: skip
            if tuple(a.shape[1:]) != want:
                self._fail(name, f"expected shape ({n}, {', '.join(map(str, want))}), got {a.shape}".replace(
                    ", )", ")"))  # fmt: skip
        if "weights" in self.arrays:
            w, tw = self.arrays["weights"], self.arrays.get("t_w")
            if w.size and (tw is None or w.ndim != 2 or w.shape[0] != tw.shape[0]):
                self._fail("weights", f"expected one row per entry of 't_w', got shape {w.shape} and "
                                      f"t_w {None if tw is None else tw.shape}")  # fmt: skip
        if "effort_limit" in self.arrays:
            limit = self.arrays["effort_limit"]
            if limit.shape != (self.nv,):
                self._fail("effort_limit", f"expected shape ({self.nv},), got {limit.shape}")
            bad = np.flatnonzero(~(limit > 0))  # NaN too; inf: no limit
            if bad.size:
                self._fail("effort_limit", f"expected torque limits > 0 [N*m] (inf: none), got "
                                           f"{float(limit[bad[0]])!r} for joint {int(bad[0])}")  # fmt: skip

    def _joint_names(self) -> tuple[str, ...]:
        stored = self.arrays.get("joint_names")
        if stored is None and self._given is not None:
            names = tuple(list(self._given.model.names)[1:])
            if len(names) != self.nv:
                self._fail("joint_names", f"missing, and the robot has {len(names)} joints, the log "
                                          f"{self.nv}")  # fmt: skip
            return names
        if stored is None:
            base = self._meta("base")
            if base is None and self.nv not in _BASE_BY_NV:
                self._fail("joint_names", f"missing, and {self.nv} joints do not tell the variant "
                                          f"(5, 6 or 8 joints do)")  # fmt: skip
            model = ym.load(base or _BASE_BY_NV[self.nv], self._meta("params") or "kuka").model
            if model.nv != self.nv:
                self._fail("joint_names", f"missing, and the {base!r} model has {model.nv} joints, "
                                          f"the log {self.nv}")  # fmt: skip
            return tuple(list(model.names)[1:])
        names = tuple(str(x) for x in np.asarray(stored).ravel())
        if len(names) != self.nv:
            self._fail("joint_names", f"{len(names)} names for {self.nv} columns of 'q'")
        return names

    def _meta(self, key: str) -> str | None:
        v = self.arrays.get(key)
        if v is not None:
            if np.asarray(v).size != 1:
                self._fail(key, f"expected one name, got an array of shape {np.shape(v)}")
            return str(np.asarray(v).item())
        v = self.metrics.get(key)
        return None if v is None else str(v)

    def _variant(self) -> tuple[str, str]:
        base = self._meta("base")
        if base is None:
            names = set(self.joint_names)
            base = "planar" if "base_x" in names else "yaw" if "base_yaw" in names else "fixed"
        if base not in ym.BASES:
            self._fail("base", f"unknown model variant {base!r}; expected one of {', '.join(ym.BASES)}")
        return base, self._meta("params") or "kuka"


# ------------------------------------------------------------------ drawing another arm

#: Colours (r, g, b, alpha in [0, 1]) of :func:`link_geometry`: the links, the joints.
LINK_COLOR = (0.95, 0.55, 0.15, 1.0)
_JOINT_COLOR = (0.25, 0.25, 0.28, 1.0)
_PRIMITIVES = ("Box", "Cylinder", "Sphere")


def link_geometry(model_or_robot: object, tool: str | None = None,
                  radius: float | None = None) -> pin.GeometryModel:  # fmt: skip
    """Simple visual geometry of any model, from its joint placements (no meshes).

    A cylinder along every link: from each joint's origin to the origin of each child joint (the
    universe's one from the world origin to the first joint) and to the ``tool`` frame, attached
    to the parent joint; at every joint a darker cylinder along its axis (revolute), a cube
    (prismatic) or a sphere (any other).

    Args:
        model_or_robot: a ``pinocchio.Model`` or ``pinocchio.RobotWrapper``.
        tool: the tool frame the last link reaches (default :func:`youbot_model.tool_frame`'s).
        radius: of the link cylinders [m]; default 3 % of the summed link lengths, within
            [5 mm, 40 mm].

    Returns:
        A ``pinocchio.GeometryModel`` of coal boxes, cylinders and spheres (axis z of each
        cylinder along its link), placed in the joint frames, coloured :data:`LINK_COLOR`.
    """
    tool = ym.tool_frame(model_or_robot, tool)
    model = as_model(model_or_robot, "model_or_robot")
    segments: list[tuple[int, np.ndarray, str]] = []  # (joint, end point in the joint frame [m], name)
    for j in range(1, model.njoints):
        end = np.array(model.jointPlacements[j].translation)
        segments.append((int(model.parents[j]), end, model.names[j]))
    f = model.frames[model.getFrameId(tool)]
    segments.append((int(f.parentJoint), np.array(f.placement.translation), tool))
    total = sum(float(np.linalg.norm(e)) for _, e, _ in segments)
    r = float(radius) if radius is not None else min(0.04, max(0.005, 0.03 * total))
    frame_of = {0: 0}
    for k, fr in enumerate(model.frames):
        if fr.type == pin.FrameType.JOINT:
            frame_of.setdefault(int(fr.parentJoint), k)
    geom = pin.GeometryModel()

    def add(name: str, joint: int, placement: pin.SE3, shape: Any, color: tuple[float, ...]) -> None:
        g = pin.GeometryObject(name, joint, frame_of.get(joint, 0), placement, shape)
        g.meshColor = np.array(color)
        geom.addGeometryObject(g)

    z = np.array([0.0, 0.0, 1.0])
    for joint, end, name in segments:
        length = float(np.linalg.norm(end))
        if length < 1e-6:
            continue
        R = pin.Quaternion.FromTwoVectors(z, end / length).matrix()
        add(f"link_to_{name}", joint, pin.SE3(R, 0.5 * end), coal.Cylinder(r, length), LINK_COLOR)
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    for j in range(1, model.njoints):
        S = np.asarray(data.joints[j].S).reshape(6, -1)
        if S.shape[1] == 1 and np.linalg.norm(S[3:, 0]) > 0.5:  # revolute: along its axis
            R = pin.Quaternion.FromTwoVectors(z, S[3:, 0] / np.linalg.norm(S[3:, 0])).matrix()
            add(f"joint_{model.names[j]}", j, pin.SE3(R, np.zeros(3)), coal.Cylinder(1.3 * r, 3.0 * r),
                _JOINT_COLOR)  # fmt: skip
        elif S.shape[1] == 1:
            add(f"joint_{model.names[j]}", j, pin.SE3.Identity(), coal.Box(2.4 * r, 2.4 * r, 2.4 * r),
                _JOINT_COLOR)  # fmt: skip
        else:
            add(f"joint_{model.names[j]}", j, pin.SE3.Identity(), coal.Sphere(1.4 * r), _JOINT_COLOR)
    return geom


def _drawable(robot: pin.RobotWrapper) -> pin.RobotWrapper:
    """``robot`` if its visual model is boxes, cylinders and spheres (the youBot's), else the same
    model with :func:`link_geometry` (a new wrapper: ``tool_frame``, ``robot_name``, ``urdf`` kept)."""
    visual = getattr(robot, "visual_model", None)
    if getattr(robot, "variant", None) is not None or (
            isinstance(visual, pin.GeometryModel) and visual.ngeoms > 0
            and all(type(g.geometry).__name__ in _PRIMITIVES for g in visual.geometryObjects)):  # fmt: skip
        return robot
    collision = getattr(robot, "collision_model", None)
    collision = collision if isinstance(collision, pin.GeometryModel) else pin.GeometryModel()
    tool = ym.tool_frame(robot)
    out = pin.RobotWrapper(robot.model, collision, link_geometry(robot.model, tool))
    out.tool_frame = tool
    out.robot_name = str(getattr(robot, "robot_name", None) or robot.model.name)
    out.urdf = getattr(robot, "urdf", None)
    return out


def load_log(source: object, *, topic: str | None = None, convention: str = "youbot_description",
             check: bool = False, force: bool = False, robot: object = None) -> Log:  # fmt: skip
    """A :class:`Log` from a file, a folder, a result or a dict of arrays.

    Args:
        source: a ``log.npz`` path, a folder holding ``log.npz`` (and ``result.json``), a
            recording (a CSV, a ``rostopic echo -p`` CSV, a ROS 1 ``.bag`` or a ROS 2 bag
            directory; a ``.npz`` or a mapping with only ``t``, ``q``, ``dq``, ``tau``), a
            :class:`~control.sim.simulation.SimResult` or
            :class:`~control.experiments.kinematic.KinematicResult` (``.log`` and ``.metrics``), a
            mapping of arrays, or a :class:`Log` (returned as is).
        topic: the JointState topic of a bag (default: its only one).
        convention: the angle convention of a recording
            (:data:`youbot_model.identify.CONVENTIONS`); a simulation log is always in
            ``"youbot_description"``.
        check: check a recording's sample times and joint limits
            (:mod:`youbot_model.identify.checks`); simulation logs are not checked.
        force: with ``check``, let the problems through as warnings (:attr:`Log.notes`).
        robot: the model of the log instead of the youBot variant it implies (:meth:`Log.robot`):
            a name or URDF of :func:`youbot_model.load_robot` or a ``pinocchio.RobotWrapper`` (its
            ``tool_frame`` is the tool of a recording's forward kinematics); the log's joints must
            be joints of it (by name; a log without names: its joints, in order).  None or
            ``"youbot"``: the model the log implies.  A Log passed in is returned as it is.

    Raises:
        LogError: no such file, not a readable archive (e.g. truncated), a missing or
            inconsistent field (the message names it), a failed check, a joint the robot lacks.
        UnknownNameError, DescriptionError: ``robot`` is not a known name or a loadable URDF.
    """
    if isinstance(source, Log):
        return source
    options = {"topic": topic, "convention": convention, "check": check, "force": force,
               "robot": _robot_of(robot)}  # fmt: skip
    if isinstance(source, (str, Path)):
        return _read(Path(source), options)
    if isinstance(source, Mapping):
        arrays = {k: np.asarray(v) for k, v in source.items()}
        if not any(k in arrays for k in _SIMULATED):
            return _recording(arrays, None, arrays, {}, options)
        return _simulated(arrays, None, {}, options)
    log, metrics = getattr(source, "log", None), getattr(source, "metrics", None)
    if isinstance(log, Mapping):
        return _simulated({k: np.asarray(v) for k, v in log.items()}, None, dict(metrics or {}), options)
    raise LogError(f"expected a log file, a folder, a simulation result or a dict of arrays, got "
                   f"{type(source).__name__}")  # fmt: skip


def _robot_of(robot: object) -> pin.RobotWrapper | None:
    """The RobotWrapper of :func:`load_log`'s ``robot`` argument (None: the log's own model)."""
    if robot is None or (isinstance(robot, str) and robot == YOUBOT):
        return None
    if isinstance(robot, (str, Path)):
        return ym.load_robot(robot)
    if not isinstance(getattr(robot, "model", None), pin.Model):
        raise OptionError(f"robot: expected a robot name, a URDF path or a RobotWrapper, got "
                             f"{type(robot).__name__}")  # fmt: skip
    return robot


def _simulated(arrays: dict[str, np.ndarray], path: Path | None, metrics: dict[str, Any],
               options: dict[str, Any]) -> Log:  # fmt: skip
    convention = options["convention"]
    if convention != "youbot_description":
        raise LogError(f"convention {convention!r} applies to recordings; a simulation log is in the "
                       "youbot_description convention", path, "q")  # fmt: skip
    return Log(arrays, path, metrics, robot=options["robot"])


def _recording(source: object, path: Path | None, arrays: Mapping[str, np.ndarray], metrics: dict[str, Any],
               options: dict[str, Any]) -> Log:  # fmt: skip
    """A recording read by the identification's reader, checked, with its tool path."""
    from youbot_model.identify import enforce, limit_problems, read_joint_states

    if isinstance(source, Mapping):
        source = {k: v for k, v in source.items() if k in ("t", "q", "dq", "tau", "joint_names")}
    robot = options["robot"]
    wanted = None if robot is None else tuple(list(robot.model.names)[1:])  # CSV and ROS columns by name
    js = read_joint_states(source, wanted, topic=options["topic"], convention=options["convention"],
                           force=options["force"], check=options["check"])  # fmt: skip
    names = js.joint_names
    if wanted is not None and "joint_names" not in arrays and len(names) == len(wanted):
        names = wanted  # a .npz or mapping without names: the robot's joints, in order
    fields = {"t": js.t, "q": js.q, "joint_names": np.array(names)}
    fields.update({k: a for k, a in (("dq", js.dq), ("tau", js.tau)) if a is not None})
    fields.update({k: np.asarray(arrays[k]) for k in _RECORDING_META if k in arrays})
    log = Log(fields, path, metrics, js.notes, robot=robot)
    if options["check"]:
        problems = limit_problems(js.t, js.q, names, log.robot().model, js.source,
                                  options["convention"])  # fmt: skip
        log.notes += enforce(problems, options["force"])
    return log.fill_tool_path()


def _read(path: Path, options: dict[str, Any]) -> Log:
    from youbot_model.identify import bag_path

    bag = bag_path(path)
    if (bag is not None and bag.exists()) or path.suffix == ".csv":
        return _recording(path, path, {}, {}, options)
    if path.is_dir():
        path = path / "log.npz"
    if not path.is_file():
        raise LogError("no such log file", path)
    from youbot_model.identify.files import read_npz

    arrays = read_npz(path)
    metrics: dict[str, Any] = {}
    result = path.parent / "result.json"
    if result.is_file():
        try:
            metrics = json.loads(result.read_text())
        except (OSError, ValueError, RecursionError):
            metrics = {}
    metrics = metrics if isinstance(metrics, dict) else {}
    if not any(k in arrays for k in _SIMULATED):
        return _recording(path, path, arrays, metrics, options)
    return _simulated(arrays, path, metrics, options)
