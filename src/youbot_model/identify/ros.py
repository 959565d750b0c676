"""Recordings of ``sensor_msgs/JointState`` from ROS: bags and ``rostopic echo -p`` CSV files.

Readers (each returns :class:`JointStates`, SI units: s, rad, rad/s, N·m):

* :func:`read_bag`: a ROS 1 ``.bag`` file or a ROS 2 bag (the directory holding
  ``metadata.yaml`` and the ``.db3`` sqlite3 or ``.mcap`` storage; the storage file or
  ``metadata.yaml`` itself names the same bag), read with ``rosbags.highlevel.AnyReader``;
  ``topic`` selects the topic (default: the only ``JointState`` topic of the bag);
* :func:`read_rostopic_csv`: ``rostopic echo -p /joint_states > file.csv``: columns ``%time``
  (receive time [ns]), ``field.header.stamp`` [ns], ``field.name0..K``, ``field.position0..K``,
  ``field.velocity0..K``, ``field.effort0..K`` (velocity and effort may be absent).

Joints are matched by name (the names travel in every message, in any order); the messages that
hold all the wanted joints are used, other joints in them are ignored, and a wanted joint that
no message names is an error listing the names present.  Velocities and efforts are kept when
every used message has them.  Time is the header stamp [ns], or the receive time when any header
stamp is zero (a publisher that leaves the stamp unset), counted from the first sample.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from youbot_model.exceptions import LogError
from youbot_model.identify.files import csv_columns, read_csv_rows

__all__ = [
    "JOINT_STATE_TYPES",
    "JointStates",
    "bag_path",
    "is_rostopic_csv",
    "read_bag",
    "read_rostopic_csv",
]

#: The message type names of ``sensor_msgs/JointState`` (rosbags spells ROS 1 types the ROS 2 way).
JOINT_STATE_TYPES = ("sensor_msgs/msg/JointState", "sensor_msgs/JointState")


class JointStates(NamedTuple):
    """A recorded joint trajectory as read, in SI units, one column per wanted joint.

    Attributes:
        t: sample times (N,) [s] (from the first sample for ROS recordings).
        q: joint positions (N, n) [rad] (or [m] for a prismatic joint).
        dq: joint velocities (N, n) [rad/s], or None when not recorded.
        tau: joint torques (efforts) (N, n) [N·m], or None when not recorded.
        joint_names: the names of the n columns.
        source: where it came from (a path, or ``"<memory>"``), for messages.
        notes: warnings about the recording (problems let through with ``force``).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray | None
    tau: np.ndarray | None
    joint_names: tuple[str, ...]
    source: str = "<memory>"
    notes: tuple[str, ...] = ()


class _Message(NamedTuple):
    """One JointState message: receive time and header stamp [ns], names and the three arrays."""

    received: int
    stamp: int
    names: tuple[str, ...]
    position: Sequence[float]
    velocity: Sequence[float]
    effort: Sequence[float]


def bag_path(path: str | Path) -> Path | None:
    """The bag a path names, or None when it is not one: a ``.bag`` file (ROS 1); a directory
    holding ``metadata.yaml`` (ROS 2), or that ``metadata.yaml``, ``.db3`` or ``.mcap`` file in it."""
    p = Path(path)
    if p.suffix == ".bag":
        return p
    if p.is_dir() and (p / "metadata.yaml").is_file():
        return p
    in_bag = p.name == "metadata.yaml" or p.suffix in (".db3", ".mcap")
    if in_bag and (p.parent / "metadata.yaml").is_file():
        return p.parent
    return None


def _assemble(messages: Iterable[_Message], wanted: Sequence[str], where: str, what: str) -> JointStates:
    """The columns of ``wanted`` from the messages that name them all."""
    wanted = tuple(wanted)
    present: dict[str, None] = {}
    rows: list[_Message] = []
    cols: list[list[int]] = []
    cache: dict[tuple[str, ...], list[int] | None] = {}
    total = 0
    for m in messages:
        total += 1
        if m.names not in cache:
            index = {n: k for k, n in enumerate(m.names)}
            present.update(dict.fromkeys(m.names))
            cache[m.names] = [index[n] for n in wanted] if all(n in index for n in wanted) else None
        c = cache[m.names]
        if c is not None and len(m.position) == len(m.names):
            rows.append(m)
            cols.append(c)
    if not rows:
        if total == 0:
            raise LogError(f"no {what} messages", where)
        missing = [n for n in wanted if n not in present]
        names = ", ".join(present) or "none"
        if missing:
            raise LogError(f"missing joint(s) {', '.join(missing)}; the {total} {what} messages name: "
                           f"{names}", where, "joint_names")  # fmt: skip
        raise LogError(f"no message holds all of {', '.join(wanted)} with a position each; the messages "
                       f"name: {names}", where, "joint_names")  # fmt: skip
    stamps = np.array([m.stamp for m in rows], dtype=np.int64)
    received = np.array([m.received for m in rows], dtype=np.int64)
    ns = stamps if np.all(stamps != 0) else received
    t = (ns - ns[0]).astype(float) * 1e-9

    def column(field: str) -> np.ndarray | None:
        values = [getattr(m, field) for m in rows]
        if not all(len(v) == len(m.names) for v, m in zip(values, rows, strict=True)):
            return None
        return np.array([np.asarray(v, dtype=float)[c] for v, c in zip(values, cols, strict=True)])

    q = column("position")
    assert q is not None  # every kept row has one position per name
    return JointStates(t, q, column("velocity"), column("effort"), wanted, where)


# ----------------------------------------------------------------------------- bags


def _topics_text(topics: dict[str, str]) -> str:
    return ", ".join(f"{k} ({v})" for k, v in sorted(topics.items())) or "none"


def read_bag(path: str | Path, joint_names: Sequence[str], topic: str | None = None) -> JointStates:
    """The ``sensor_msgs/JointState`` messages of a ROS 1 or ROS 2 bag (module docstring).

    Args:
        path: a ``.bag`` file, a ROS 2 bag directory, or its ``metadata.yaml`` / storage file.
        joint_names: the joints to read, in the order of the columns returned.
        topic: the topic to read (default: the bag's only JointState topic).

    Raises:
        LogError: not a readable bag; no such topic, or not a JointState one; no JointState
            topic, or several and no ``topic``; a missing joint (the message lists the names
            present and the bag's topics).
    """
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.serde import SerdeError
    from rosbags.typesys import Stores, get_typestore
    from rosbags.typesys.base import TypesysError

    where = str(path)
    bag = bag_path(path)
    if bag is None or not bag.exists():
        raise LogError("no such bag (a .bag file, or a ROS 2 bag directory with metadata.yaml)", where)
    store = get_typestore(Stores.ROS1_NOETIC if bag.suffix == ".bag" else Stores.ROS2_HUMBLE)
    errors = (AnyReaderError, Reader1Error, Reader2Error, SerdeError, TypesysError, OSError, ValueError,
              KeyError, EOFError, struct.error)  # fmt: skip
    try:
        with AnyReader([bag], default_typestore=store) as reader:
            topics = {c.topic: c.msgtype for c in reader.connections}
            joint_topics = sorted({c.topic for c in reader.connections if c.msgtype in JOINT_STATE_TYPES})
            if topic is not None:
                if topic not in topics:
                    raise LogError(f"no topic {topic!r}; the bag holds {_topics_text(topics)}", where,
                                   "topic")  # fmt: skip
                if topics[topic] not in JOINT_STATE_TYPES:
                    raise LogError(f"topic {topic!r} is {topics[topic]}, not sensor_msgs/JointState", where,
                                   "topic")  # fmt: skip
            elif len(joint_topics) != 1:
                what = "no sensor_msgs/JointState topic" if not joint_topics else \
                    f"{len(joint_topics)} sensor_msgs/JointState topics; choose one with --topic"
                raise LogError(f"{what}; the bag holds {_topics_text(topics)}", where, "topic")
            else:
                topic = joint_topics[0]
            conns = [c for c in reader.connections if c.topic == topic]

            def messages() -> Iterable[_Message]:
                for conn, received, raw in reader.messages(connections=conns):
                    m: Any = reader.deserialize(raw, conn.msgtype)
                    s = m.header.stamp
                    yield _Message(int(received), int(s.sec) * 1_000_000_000 + int(s.nanosec),
                                   tuple(m.name), m.position, m.velocity, m.effort)

            return _assemble(messages(), joint_names, where, f"sensor_msgs/JointState ({topic})")
    except LogError:
        raise
    except errors as exc:
        raise LogError(f"not a readable bag ({type(exc).__name__}: {exc})", where) from exc


# ----------------------------------------------------------------------------- rostopic CSV


def is_rostopic_csv(header: Sequence[str]) -> bool:
    """Whether a CSV header is that of ``rostopic echo -p`` of a JointState topic."""
    return "%time" in header and "field.position0" in header


def _integer(text: str) -> int:
    """A time in nanoseconds: an integer, or a float in scientific notation."""
    try:
        return int(text)
    except ValueError:
        return int(float(text))


def read_rostopic_csv(path: str | Path, joint_names: Sequence[str]) -> JointStates:
    """A ``rostopic echo -p`` CSV of ``sensor_msgs/JointState`` (module docstring).

    Args:
        path: the CSV file.
        joint_names: the joints to read, in the order of the columns returned.

    Raises:
        LogError: unreadable, missing columns, a row of the wrong length or with a value that is
            not a number (naming the line and the column), a missing joint.
    """
    where = str(path)
    rows = read_csv_rows(path)
    if len(rows) < 2:
        raise LogError("expected a header row and at least one data row", where)
    header = [h.strip() for h in rows[0]]
    col = csv_columns(header, where)

    def indexed(prefix: str) -> list[int]:
        out: list[int] = []
        while f"{prefix}{len(out)}" in col:
            out.append(col[f"{prefix}{len(out)}"])
        return out

    names, pos, vel, eff = (indexed(f"field.{f}") for f in ("name", "position", "velocity", "effort"))
    if not names:
        raise LogError("no joint name columns (field.name0 ...): record with the names (no --nostr)", where,
                       "field.name0")  # fmt: skip
    stamp = col.get("field.header.stamp")

    def messages() -> Iterable[_Message]:
        for r, row in enumerate(rows[1:], start=2):
            if len(row) != len(header):
                raise LogError(f"line {r}: expected {len(header)} values, got {len(row)} (the messages "
                               "change size: record one publisher per file)", where)  # fmt: skip
            try:
                received = _integer(row[col["%time"]])
                stamped = 0 if stamp is None else _integer(row[stamp])
                values = [[float(row[k]) for k in ks] for ks in (pos, vel, eff)]
            except ValueError as exc:
                raise LogError(f"line {r}: not a number ({exc})", where) from None
            yield _Message(received, stamped, tuple(row[k] for k in names), *values)

    return _assemble(messages(), joint_names, where, "rostopic JointState")
