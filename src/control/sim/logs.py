"""Reading simulation logs for playback and plots: one checked view of every log layout.

Two layouts exist:

* **closed loop** (:func:`control.experiments.scenarios.save`, ``youbot simulate <scenario> --out DIR``):
  ``t`` (n,) [s]; ``q``, ``dq``, ``q_d``, ``dq_d``, ``ddq_d``, ``e`` (n, nv) [rad, rad/s, rad/s²];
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

Every problem is a :class:`youbot_model.exceptions.LogError` naming the file and the field.
"""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from youbot_model.exceptions import LogError

__all__ = ["FIELD_INFO", "Log", "jsonable", "load_log"]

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
#: Fields with one row per sample of ``t`` and their trailing shape ("nv" = one column per joint).
_PER_SAMPLE: dict[str, tuple[object, ...]] = {
    "q": ("nv",), "dq": ("nv",), "q_d": ("nv",), "dq_d": ("nv",), "ddq_d": ("nv",), "e": ("nv",),
    "tau": ("nv",), "tool_pos": (3,), "tool_pos_d": (3,), "tool_rot": (3, 3), "tool_rot_d": (3, 3),
    "position_error": (3,), "orientation_error": (3,), "base_pose": (3,), "status": (),
}  # fmt: skip
_BASE_BY_NV = {5: "fixed", 6: "yaw", 8: "planar"}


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
                 notes: tuple[str, ...] = ()):  # fmt: skip
        self.path = path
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
        self.nv = int(q.shape[1])
        self._check_rows()
        if not np.all(np.diff(t[np.isfinite(t)]) > 0):
            self._fail("t", "the sample times are not increasing")
        self.joint_names = self._joint_names()
        self.base, self.params = self._variant()
        self._robot: pin.RobotWrapper | None = None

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

    # ---------------------------------------------------------------- model
    def robot(self) -> pin.RobotWrapper:
        """The youBot variant of this log, with its visual geometry (cached)."""
        if self._robot is None:
            self._robot = ym.load(self.base, self.params)
        return self._robot

    def configurations(self, model: pin.Model, q: np.ndarray | None = None) -> np.ndarray:
        """The logged joint positions as full configurations of ``model`` (rows, model.nq) [rad]:
        the log's columns placed by joint name, the other joints at the neutral configuration."""
        q = self.arrays["q"] if q is None else q
        out = np.tile(pin.neutral(model), (q.shape[0], 1))
        for col, name in enumerate(self.joint_names):
            if not model.existJointName(name):
                self._fail("joint_names", f"joint {name!r} is not in the {self.base!r} model "
                                          f"(joints: {', '.join(list(model.names)[1:])})")  # fmt: skip
            j = model.joints[model.getJointId(name)]
            if j.nq != 1:
                self._fail("joint_names", f"joint {name!r} has {j.nq} coordinates; expected 1")
            out[:, j.idx_q] = q[:, col]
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
        n = self.arrays["t"].shape[0]
        for name, tail in _PER_SAMPLE.items():
            a = self.arrays.get(name)
            if a is None:
                continue
            want = tuple(self.nv if d == "nv" else d for d in tail)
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
        if "effort_limit" in self.arrays and self.arrays["effort_limit"].shape != (self.nv,):
            got = self.arrays["effort_limit"].shape
            self._fail("effort_limit", f"expected shape ({self.nv},), got {got}")

    def _joint_names(self) -> tuple[str, ...]:
        stored = self.arrays.get("joint_names")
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


def load_log(source: object, *, topic: str | None = None, convention: str = "youbot_description",
             check: bool = False, force: bool = False) -> Log:  # fmt: skip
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

    Raises:
        LogError: no such file, not a readable archive (e.g. truncated), a missing or
            inconsistent field (the message names it), a failed check.
    """
    if isinstance(source, Log):
        return source
    options = {"topic": topic, "convention": convention, "check": check, "force": force}
    if isinstance(source, (str, Path)):
        return _read(Path(source), options)
    if isinstance(source, Mapping):
        arrays = {k: np.asarray(v) for k, v in source.items()}
        if not any(k in arrays for k in _SIMULATED):
            return _recording(arrays, None, arrays, {}, options)
        return _simulated(arrays, None, {}, convention)
    log, metrics = getattr(source, "log", None), getattr(source, "metrics", None)
    if isinstance(log, Mapping):
        return _simulated({k: np.asarray(v) for k, v in log.items()}, None, dict(metrics or {}), convention)
    raise LogError(f"expected a log file, a folder, a simulation result or a dict of arrays, got "
                   f"{type(source).__name__}")  # fmt: skip


def _simulated(arrays: dict[str, np.ndarray], path: Path | None, metrics: dict[str, Any],
               convention: str) -> Log:  # fmt: skip
    if convention != "youbot_description":
        raise LogError(f"convention {convention!r} applies to recordings; a simulation log is in the "
                       "youbot_description convention", path, "q")  # fmt: skip
    return Log(arrays, path, metrics)


def _recording(source: object, path: Path | None, arrays: Mapping[str, np.ndarray], metrics: dict[str, Any],
               options: dict[str, Any]) -> Log:  # fmt: skip
    """A recording read by the identification's reader, checked, with its tool path."""
    from youbot_model.identify import enforce, limit_problems, read_joint_states

    if isinstance(source, Mapping):
        source = {k: v for k, v in source.items() if k in ("t", "q", "dq", "tau", "joint_names")}
    js = read_joint_states(source, topic=options["topic"], convention=options["convention"],
                           force=options["force"], check=options["check"])  # fmt: skip
    fields = {"t": js.t, "q": js.q, "joint_names": np.array(js.joint_names)}
    fields.update({k: a for k, a in (("dq", js.dq), ("tau", js.tau)) if a is not None})
    fields.update({k: np.asarray(arrays[k]) for k in _RECORDING_META if k in arrays})
    log = Log(fields, path, metrics, js.notes)
    if options["check"]:
        problems = limit_problems(js.t, js.q, js.joint_names, log.robot().model, js.source,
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
    arrays: dict[str, np.ndarray] = {}
    try:
        with np.load(path, allow_pickle=False) as npz:
            for name in npz.files:
                try:
                    arrays[name] = npz[name]
                except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError) as exc:
                    raise LogError(f"unreadable ({type(exc).__name__}: {exc}) — truncated or corrupt file",
                                   path, name) from exc  # fmt: skip
    except LogError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError) as exc:
        raise LogError(f"not a readable .npz archive ({type(exc).__name__}: {exc}) — truncated or not a log",
                       path) from exc  # fmt: skip
    metrics: dict[str, Any] = {}
    result = path.parent / "result.json"
    if result.is_file():
        try:
            metrics = json.loads(result.read_text())
        except (OSError, ValueError):
            metrics = {}
    metrics = metrics if isinstance(metrics, dict) else {}
    if not any(k in arrays for k in _SIMULATED):
        return _recording(path, path, arrays, metrics, options)
    return _simulated(arrays, path, metrics, options["convention"])
