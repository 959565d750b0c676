"""The input of the identification: a logged run read from ``log.npz``, a CSV, a ROS bag or a mapping.

:func:`load_recording` reads our ``log.npz`` (``youbot simulate ... --out DIR``, or
:func:`~youbot_model.identify.synthetic.synthetic_log` saved with ``numpy.savez``), a CSV
recorded from a real arm (the columns of :data:`CSV_COLUMNS`), a ``rostopic echo -p`` CSV or a
ROS 1 / ROS 2 bag of ``sensor_msgs/JointState`` (:mod:`youbot_model.identify.ros`) or an
in-memory mapping, checks shapes, finiteness, sample times and (given a model) the joint limits
(:mod:`youbot_model.identify.checks`), and returns a :class:`Recording` (SI units);
:func:`read_joint_states` reads the same sources without requiring torques (what a playback
needs); :func:`save_csv` writes the CSV it reads.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from youbot_model.conventions import ARM_JOINTS
from youbot_model.exceptions import LogError
from youbot_model.identify.checks import (
    convert_convention,
    enforce,
    increasing_order,
    limit_problems,
    time_problems,
)
from youbot_model.identify.files import (
    check_csv_row,
    csv_columns,
    read_csv_rows,
    read_npz,
    real_array,
    reason,
)
from youbot_model.identify.ros import JointStates, bag_path, is_rostopic_csv, read_bag, read_rostopic_csv

__all__ = ["CSV_COLUMNS", "CSV_TIME", "Recording", "load_recording", "read_joint_states", "save_csv"]


class Recording(NamedTuple):
    """A logged run, as read (SI units, joint space of the fixed-base arm).

    Attributes:
        t: sample times (N,) [s], increasing.
        q: joint positions (N, n) [rad].
        dq: joint velocities (N, n) [rad/s], or None (then derived from the filtered ``q``).
        tau: measured joint torques (N, n) [N·m].
        joint_names: names of the n columns.
        source: where it came from (a path, or ``"<memory>"``), for messages.
        noise_std: the torque noise's standard deviation per joint [N·m] when known
            (synthetic logs store it as ``tau_noise_std``), else None.
        notes: warnings about the recording (problems let through with ``force``).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray | None
    tau: np.ndarray
    joint_names: tuple[str, ...]
    source: str = "<memory>"
    noise_std: np.ndarray | None = None
    notes: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])


#: CSV spellings accepted per joint i (1-based) with name J (e.g. arm_joint_1): quantity -> forms.
CSV_COLUMNS = {
    "q": ("q{i}", "{J}_position"),
    "dq": ("dq{i}", "{J}_velocity"),
    "tau": ("tau{i}", "{J}_effort"),
}
#: CSV names accepted for the time column [s].
CSV_TIME = ("t", "time")


def load_recording(source: object, joint_names: tuple[str, ...] | None = None, *, topic: str | None = None,
                   convention: str = "youbot_description", model: pin.Model | None = None,
                   force: bool = False) -> Recording:  # fmt: skip
    """Read a logged run from a file or a mapping, check it, or pass a Recording through.

    ``.npz`` (``control.experiments.scenarios.save``,
    :func:`~youbot_model.identify.synthetic.synthetic_log`): arrays ``t`` (N,) [s], ``q``,
    ``dq``, ``tau`` (N, n) [rad, rad/s, N·m]; optional ``joint_names`` (n,) and ``tau_noise_std``
    (n,) [N·m].  A mapping (e.g. ``SimResult.log``) is read the same way.

    ``.csv``: one header row, then one row per sample, comma-separated numbers.  Columns (any
    order, names case-sensitive, other columns ignored):

    * time: ``t`` or ``time`` [s];
    * per joint i = 1..n: position ``q{i}`` [rad], velocity ``dq{i}`` [rad/s] (optional: without
      it every velocity is derived from the filtered positions), torque ``tau{i}`` [N·m]; or the
      same with the joint's name, ``arm_joint_{i}_position``, ``arm_joint_{i}_velocity``,
      ``arm_joint_{i}_effort`` (the fields of a ROS ``sensor_msgs/JointState``).

    The number of joints n is the largest i with a position column; positions and torques are
    required for every joint, velocities for all or none.

    ROS recordings of ``sensor_msgs/JointState`` (:mod:`youbot_model.identify.ros`): a
    ``rostopic echo -p`` CSV (header ``%time,field.header.stamp,...``), a ROS 1 ``.bag``, a ROS 2
    bag directory (sqlite3 ``.db3`` or ``.mcap`` storage); the joints ``joint_names`` (default:
    the model's, else :data:`~youbot_model.conventions.ARM_JOINTS`) are picked by name; times
    from the header stamps [ns], counted from the first sample.

    Checks (:mod:`youbot_model.identify.checks`; a :class:`LogError`, or with ``force`` a
    warning in :attr:`Recording.notes`): the sample times (period, order, duplicates, gaps; with
    ``force`` the samples are sorted by time and repeated stamps dropped) and, given ``model``,
    the joint limits.  A Recording passed in is only checked for shapes and increasing times.

    Args:
        source: path (``str`` or ``Path``), a mapping of arrays, or a :class:`Recording`.
        joint_names: names for the CSV name forms (default ``arm_joint_1`` …), the joints to
            pick from ROS recordings.
        topic: the JointState topic of a bag (default: its only one).
        convention: the angle convention of the file (:data:`~youbot_model.identify.checks.CONVENTIONS`);
            ``"thesis"`` angles are converted to the models' ``"youbot_description"`` ones.
        model: the robot whose joint limits the positions must respect (None: not checked).
        force: let the checks' problems through as warnings.

    Raises:
        LogError: a missing file or field, unreadable content, wrong shapes, non-finite values,
            times that do not increase, a failed check; the message names the file and the field.
    """
    if isinstance(source, Recording):
        return _checked(source)
    js, noise = _read(source, joint_names, topic, model)
    js = _inspect(js, model, convention, force, check=True)
    if js.tau is None:
        raise LogError("missing joint torques (efforts) [N*m], needed for the identification", js.source,
                       "tau")  # fmt: skip
    return _checked(Recording(js.t, js.q, js.dq, js.tau, js.joint_names, js.source, noise, js.notes))


def read_joint_states(source: object, joint_names: tuple[str, ...] | None = None, *, topic: str | None = None,
                      convention: str = "youbot_description", model: pin.Model | None = None,
                      force: bool = False, check: bool = True) -> JointStates:  # fmt: skip
    """A recorded joint trajectory from any source :func:`load_recording` reads, torques optional.

    The same reading and checks as :func:`load_recording` (``check=False``: only the shapes,
    finiteness and increasing times, and the convention's conversion), but ``tau`` and ``dq``
    may be None: a bare ``(t, q)`` recording is enough (e.g. for a playback).

    Raises:
        LogError: as :func:`load_recording`.
    """
    if isinstance(source, JointStates):
        js = source
    elif isinstance(source, Recording):
        js = JointStates(source.t, source.q, source.dq, source.tau, source.joint_names, source.source,
                         source.notes)  # fmt: skip
    else:
        js = _read(source, joint_names, topic, model)[0]
    return _inspect(js, model, convention, force, check)


def _read(source: object, joint_names: tuple[str, ...] | None, topic: str | None,
          model: pin.Model | None) -> tuple[JointStates, np.ndarray | None]:  # fmt: skip
    """The recording as read (shapes and finiteness checked) and its noise std [N*m] if stored."""
    if isinstance(source, Mapping):
        return _from_arrays(source, "<memory>")
    if not isinstance(source, (str, Path)):
        raise LogError(f"expected a path, a mapping of arrays or a Recording, got {type(source).__name__}")
    path = Path(source)
    wanted = joint_names or (tuple(model.names)[1:] if model is not None else ARM_JOINTS)
    bag = bag_path(path)
    if bag is not None and bag.exists():
        return _shapes(read_bag(path, wanted, topic)), None
    if path.is_dir() and (path / "log.npz").is_file():
        path = path / "log.npz"
    if not path.is_file():
        raise LogError("no such log file", path)
    if path.suffix == ".npz":
        return _from_arrays(read_npz(path), str(path))
    if path.suffix == ".csv":
        header = _csv_header(path)
        if is_rostopic_csv(header):
            return _shapes(read_rostopic_csv(path, wanted)), None
        return _read_csv(path, joint_names), None
    raise LogError(f"unknown log format {path.suffix!r}; expected .npz, .csv, .bag or a ROS 2 bag directory",
                   path)  # fmt: skip


def _inspect(js: JointStates, model: pin.Model | None, convention: str, force: bool,
             check: bool) -> JointStates:  # fmt: skip
    """The convention's conversion, then the checks (module docstring)."""
    q, dq, tau = convert_convention(js.q, js.dq, js.tau, js.joint_names, convention, js.source)
    t, notes = js.t, list(js.notes)
    if check:
        notes += enforce(time_problems(t, js.source), force)
        if force and not np.all(np.diff(t) > 0):
            keep = increasing_order(t)
            notes.append(f"{js.source}: sorted by time, {t.size - keep.size} repeated sample(s) dropped")
            t, q = t[keep], q[keep]
            dq, tau = (None if a is None else a[keep] for a in (dq, tau))
        if model is not None:
            notes += enforce(limit_problems(t, q, js.joint_names, model, js.source, convention), force)
    out = JointStates(t, q, dq, tau, js.joint_names, js.source, tuple(notes))
    _increasing(out.t, out.source)
    return out


def _csv_header(path: Path) -> list[str]:
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            return [h.strip() for h in next(csv.reader(fh), [])]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise LogError(f"not a readable CSV file: {reason(exc)}", path) from None


def _from_arrays(arrays: Mapping[str, Any], where: str) -> tuple[JointStates, np.ndarray | None]:
    for key in ("t", "q"):
        if key not in arrays:
            raise LogError("missing field", where, key)
    t, q = real_array(arrays["t"], where, "t"), real_array(arrays["q"], where, "q")
    dq, tau = (None if arrays.get(k) is None else real_array(arrays[k], where, k) for k in ("dq", "tau"))
    noise = arrays.get("tau_noise_std")
    noise = None if noise is None else real_array(noise, where, "tau_noise_std").reshape(-1)
    n = q.shape[1] if q.ndim == 2 else 0
    names = arrays.get("joint_names")
    names = tuple(str(s) for s in np.asarray(names).reshape(-1)) if names is not None else _names(n)
    js = _shapes(JointStates(t, q, dq, tau, names, where))
    if noise is not None and (noise.shape != (n,) or not np.all(np.isfinite(noise)) or np.any(noise < 0)):
        raise LogError(f"expected {n} finite values >= 0 [N*m], got {noise}", where, "tau_noise_std")
    return js, noise


def _names(n: int) -> tuple[str, ...]:
    return tuple(f"arm_joint_{i}" for i in range(1, n + 1))


def _shapes(r: JointStates) -> JointStates:
    """Shape and finiteness checks of a recording (LogError naming the field)."""
    where = r.source
    if r.t.ndim != 1 or r.t.size < 2:
        raise LogError(f"expected a vector of at least 2 sample times [s], got shape {r.t.shape}", where, "t")
    N = r.t.size
    if r.q.ndim != 2 or r.q.shape[0] != N or r.q.shape[1] < 1:
        raise LogError(f"expected positions [rad] of shape ({N}, n), got shape {r.q.shape}", where, "q")
    n = r.q.shape[1]
    for name, a, unit in (("dq", r.dq, "rad/s"), ("tau", r.tau, "N*m")):
        if a is not None and a.shape != (N, n):
            raise LogError(f"expected shape ({N}, {n}) [{unit}], got shape {a.shape}", where, name)
    for name, a in (("t", r.t), ("q", r.q), ("dq", r.dq), ("tau", r.tau)):
        if a is not None and not np.all(np.isfinite(a)):
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
            k, col = bad[0], (f", column {bad[1]}" if len(bad) > 1 else "")
            when = f" (t = {float(r.t[k])!r} s)" if name != "t" else ""
            raise LogError(f"non-finite value {float(a[bad])!r} at sample {k}{col}{when}", where, name)
    if len(r.joint_names) != n:
        raise LogError(f"expected {n} joint names, got {len(r.joint_names)}", where, "joint_names")
    return r


def _increasing(t: np.ndarray, where: str) -> None:
    if not np.all(np.diff(t) > 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        a, b = float(t[k]), float(t[k + 1])
        raise LogError(f"sample times do not increase at sample {k + 1} ({a!r} -> {b!r} s)",
                       where, "t")  # fmt: skip


def _checked(r: Recording) -> Recording:
    """Shape, finiteness and time checks of a recording (LogError naming the field)."""
    _shapes(JointStates(r.t, r.q, r.dq, r.tau, r.joint_names, r.source))
    _increasing(r.t, r.source)
    n = r.q.shape[1]
    if r.noise_std is not None and (r.noise_std.shape != (n,) or not np.all(np.isfinite(r.noise_std))
                                    or np.any(r.noise_std < 0)):  # fmt: skip
        raise LogError(f"expected {n} finite values >= 0 [N*m], got {r.noise_std}", r.source, "tau_noise_std")
    return r


def _read_csv(path: Path, joint_names: tuple[str, ...] | None) -> JointStates:
    rows = read_csv_rows(path)
    if len(rows) < 2:
        raise LogError("expected a header row and at least one data row", path)
    header = [h.strip() for h in rows[0]]
    col = csv_columns(rows[0], path)
    tcol = next((c for c in CSV_TIME if c in col), None)
    if tcol is None:
        raise LogError(f"no time column ({' or '.join(CSV_TIME)}); header: {header}", path, "t")
    names = joint_names or _names(max(len(header), 1))

    def column(kind: str, i: int) -> str | None:
        for form in CSV_COLUMNS[kind]:
            name = form.format(i=i, J=names[i - 1] if i <= len(names) else f"arm_joint_{i}")
            if name in col:
                return name
        return None

    n = 0
    while column("q", n + 1) is not None:
        n += 1
    if n == 0:
        raise LogError(f"no position column (q1 or {names[0]}_position); header: {header}", path, "q1")
    cols: dict[str, list[str | None]] = {k: [column(k, i) for i in range(1, n + 1)] for k in CSV_COLUMNS}
    present = {k: [c is not None for c in cols[k]] for k in ("dq", "tau")}
    for kind in ("tau", "dq"):
        if any(present[kind]) and not all(present[kind]):
            missing = [CSV_COLUMNS[kind][0].format(i=i + 1) for i, p in enumerate(present[kind]) if not p]
            problem = (f"velocities must be given for all joints or none; missing {', '.join(missing)}"
                       if kind == "dq" else f"missing column(s) {', '.join(missing)} (n = {n} joints): "
                       "torques must be given for all joints or none")  # fmt: skip
            raise LogError(problem, path, missing[0])
    has = {k: all(present[k]) for k in ("dq", "tau")}
    wanted = [tcol, *cols["q"], *(cols["dq"] if has["dq"] else []), *(cols["tau"] if has["tau"] else [])]
    idx = [col[c] for c in wanted]  # type: ignore[index]
    data = np.empty((len(rows) - 1, len(idx)))
    for r, row in enumerate(rows[1:]):
        check_csv_row(row, len(header), r + 2, path)
        for c, k in enumerate(idx):
            try:
                data[r, c] = float(row[k])
            except ValueError:
                raise LogError(f"line {r + 2}: not a number: {row[k]!r}", path, wanted[c]) from None
    q = data[:, 1 : 1 + n]
    dq = data[:, 1 + n : 1 + 2 * n] if has["dq"] else None
    tau = data[:, -n:] if has["tau"] else None
    return _shapes(JointStates(data[:, 0], q, dq, tau, tuple(names[:n]), str(path)))


def save_csv(recording: object, path: str | Path) -> Path:
    """Write a recording as the CSV that :func:`load_recording` reads (``t, q1.., dq1.., tau1..``).

    Numbers are written with 17 significant digits (exact round trip).
    """
    r = load_recording(recording)
    n = r.n
    header = ["t", *[f"q{i}" for i in range(1, n + 1)]]
    parts = [r.t[:, None], r.q]
    if r.dq is not None:
        header += [f"dq{i}" for i in range(1, n + 1)]
        parts.append(r.dq)
    header += [f"tau{i}" for i in range(1, n + 1)]
    parts.append(r.tau)
    path = Path(path)
    np.savetxt(path, np.hstack(parts), delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    return path
