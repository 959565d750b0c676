"""The sweep's table: one CSV row per run (:data:`~control.experiments.sweep.design.COLUMNS`),
appended and flushed as each run finishes (:class:`TableWriter`), read back typed
(:func:`read_table`).

A sweep started again on the same table skips the runs already in it (each run's id is a hash
of its parameters), so an interrupted sweep resumes where it stopped; a line cut off by the
interruption is dropped when the table is read.

One sweep at a time writes a table: :class:`TableLock` holds an exclusive ``fcntl.flock`` on
``TABLE.lock`` beside it (the holder's pid written in it) for as long as the sweep runs; a second
sweep on the same table gets :class:`TableBusyError` at once instead of running the same runs
again.  Each row is appended with a single ``write`` on a file opened ``O_APPEND``, so a signal
never leaves half a row behind a complete one.
"""

from __future__ import annotations

import csv
import fcntl
import io
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from control.experiments.sweep.design import COLUMNS
from youbot_model.exceptions import OptionError
from youbot_model.files import atomic_write_text

__all__ = ["TableBusyError", "TableError", "TableLock", "TableWriter", "format_value", "read_table",
           "table_line"]

_TYPES: dict[str, type] = {"scenario": str, "plant": str, "gains": str, "seed": int, "stable": bool,
                           "completed": bool, "error": str, "run_id": str}  # fmt: skip


def format_value(v: Any) -> str:
    """A value as the table writes it: ``true``/``false``, a float's ``repr`` (exact), else ``str``."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _parse(column: str, text: str) -> Any:
    kind = _TYPES.get(column, float)
    if kind is bool:
        if text not in ("true", "false"):
            raise ValueError(text)
        return text == "true"
    return kind(text)


def table_line(row: Mapping[str, Any]) -> str:
    """The CSV line (with its newline) of a row: its :data:`COLUMNS`, formatted by
    :func:`format_value`."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([format_value(row[c]) for c in COLUMNS])
    return buf.getvalue()


class TableError(OptionError):
    """A table file that is not a sweep table of this version (other columns)."""


def read_table(path: str | Path, repair: bool = False) -> list[dict[str, Any]]:
    """The rows of a sweep table, typed (a missing file: no rows).

    A line cut off by an interruption (no newline at its end, or a wrong number of fields) is
    dropped, and so is a second row of a run id; with ``repair`` the file is then rewritten
    without them (atomically), ready to be appended to.

    Raises:
        TableError: the file is not UTF-8 text, holds a NUL byte, or its header is not
            :data:`COLUMNS` (a file of one line cut short must be the start of the header).
    """
    path = Path(path)
    if not path.exists() or path.stat().st_size == 0:
        return []
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise TableError(f"{path}: not a sweep table (not UTF-8 text: byte {exc.start} is "
                         f"{data[exc.start:exc.start + 1]!r}); use another --table") from None
    if "\x00" in text:
        raise TableError(f"{path}: not a sweep table (a NUL byte); use another --table")
    clean = text.endswith("\n")
    lines = text.splitlines(keepends=True)
    if not clean:  # the last line was being written when the sweep stopped
        lines = lines[:-1]
    header_line = table_line(dict(zip(COLUMNS, COLUMNS, strict=True)))
    if not lines and not header_line.startswith(text):  # not even the start of a header
        raise TableError(f"{path}: not a sweep table (its first line is not a table's header: "
                         f"{text[:40]!r}); use another --table")  # fmt: skip
    rows, seen = [], set()
    try:
        header = next(csv.reader(lines[:1]), None)
    except csv.Error as exc:
        raise TableError(f"{path}: not a sweep table ({exc}); use another --table") from None
    if header is None:
        if not clean and repair:
            path.write_text("", encoding="utf-8")
        return []
    if tuple(header) != COLUMNS:
        raise TableError(f"{path}: not a sweep table of this version (its columns differ); "
                         "use another --table")  # fmt: skip
    for fields in _records(lines[1:]):
        try:
            if len(fields) != len(COLUMNS):
                raise ValueError("fields")
            row = {c: _parse(c, f) for c, f in zip(COLUMNS, fields, strict=True)}
        except ValueError:
            clean = False
            continue
        if row["run_id"] in seen:
            clean = False
            continue
        seen.add(row["run_id"])
        rows.append(row)
    if repair and not clean:
        atomic_write_text(path, header_line + "".join(table_line(r) for r in rows))
    return rows


def _records(lines: list[str]) -> Iterator[list[str]]:
    """The CSV records of ``lines``; one that the reader refuses (a field over its size limit) is
    an empty record (dropped as a cut-off line)."""
    reader = csv.reader(lines)
    while True:
        try:
            yield next(reader)
        except StopIteration:
            return
        except csv.Error:
            yield []


class TableBusyError(OptionError):
    """Another sweep holds the table's lock (it is being written)."""


class TableLock:
    """An exclusive, non-blocking lock on a table: ``fcntl.flock`` on ``TABLE.lock`` beside it.

    Use as a context manager (or :meth:`acquire` / :meth:`release`).  The lock file stays (it
    holds the pid of the last holder); the lock goes with the process, however it ends.

    Raises:
        TableBusyError: another process holds the lock (the message names the table and its pid).
    """

    def __init__(self, table: str | Path):
        self.table = Path(table)
        self.path = self.table.with_name(self.table.name + ".lock")
        self.fd: int | None = None

    def acquire(self) -> None:
        """Take the lock, or raise :class:`TableBusyError` at once."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
            os.close(fd)
            raise TableBusyError(f"table {self.table} is being written by another sweep "
                                 f"(pid {holder})") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        self.fd = fd

    def release(self) -> None:
        """Let the lock go (closing the lock file)."""
        if self.fd is not None:
            fd, self.fd = self.fd, None
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)

    def __enter__(self) -> TableLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


class TableWriter:
    """Appends rows to the table, one line each in a single ``write`` (``O_APPEND``; the header
    first on a new file)."""

    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        new = not path.exists() or path.stat().st_size == 0
        self.fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)  # closed by close()
        if new:
            self._append(table_line(dict(zip(COLUMNS, COLUMNS, strict=True))))

    def _append(self, line: str) -> None:
        data = line.encode("utf-8")
        while data:  # a regular file takes it in one write; loop only for a short write
            data = data[os.write(self.fd, data):]

    def write(self, row: Mapping[str, Any]) -> None:
        """Append the row's line (it is in the file when this returns)."""
        self._append(table_line(row))

    def close(self) -> None:
        """Close the file."""
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1
