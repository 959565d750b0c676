"""The sweep's table: one CSV row per run (:data:`~control.experiments.sweep.design.COLUMNS`),
appended and flushed as each run finishes (:class:`TableWriter`), read back typed
(:func:`read_table`).

A sweep started again on the same table skips the runs already in it (each run's id is a hash
of its parameters), so an interrupted sweep resumes where it stopped; a line cut off by the
interruption is dropped when the table is read.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from control.experiments.sweep.design import COLUMNS
from youbot_model.exceptions import OptionError

__all__ = ["TableError", "TableWriter", "format_value", "read_table", "table_line"]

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
        TableError: the header is not :data:`COLUMNS`.
    """
    path = Path(path)
    if not path.exists() or path.stat().st_size == 0:
        return []
    with open(path, encoding="utf-8", newline="") as f:
        text = f.read()
    clean = text.endswith("\n")
    lines = text.splitlines(keepends=True)
    if not clean:  # the last line was being written when the sweep stopped
        lines = lines[:-1]
    rows, seen = [], set()
    header = next(csv.reader(lines[:1]), None)
    if header is None:
        if not clean and repair:
            path.write_text("", encoding="utf-8")
        return []
    if tuple(header) != COLUMNS:
        raise TableError(f"{path}: not a sweep table of this version (its columns differ); "
                         "use another --table")  # fmt: skip
    for fields in csv.reader(lines[1:]):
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
        tmp = path.with_name(path.name + ".tmp")
        header_line = table_line(dict(zip(COLUMNS, COLUMNS, strict=True)))
        tmp.write_text(header_line + "".join(table_line(r) for r in rows), encoding="utf-8")
        os.replace(tmp, path)
    return rows


class TableWriter:
    """Appends rows to the table, one flushed line each (the header first on a new file)."""

    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        new = not path.exists() or path.stat().st_size == 0
        self.f = open(path, "a", encoding="utf-8", newline="")  # closed by close()
        if new:
            self.f.write(table_line(dict(zip(COLUMNS, COLUMNS, strict=True))))
            self.f.flush()

    def write(self, row: Mapping[str, Any]) -> None:
        """Append the row's line and flush it."""
        self.f.write(table_line(row))
        self.f.flush()

    def close(self) -> None:
        """Close the file."""
        self.f.close()
