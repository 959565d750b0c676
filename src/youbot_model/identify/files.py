"""Reading the bytes of a recording: ``.npz`` archives and CSV rows, every failure a :class:`LogError`.

:func:`read_npz` reads every array of a ``.npz`` archive (no pickles) and refuses anything else
(a ``.npy`` array renamed ``.npz``, a truncated or corrupt file) naming the file and the field;
:func:`real_array` refuses a field that is not an array of real numbers (text, complex numbers,
booleans, objects) instead of converting it;
:func:`read_csv_rows` reads a UTF-8 CSV (a byte-order mark dropped), :func:`csv_columns` maps a
header to column indices refusing a name given twice, and :func:`check_csv_row` refuses a data
row whose number of values differs from the header's, naming the line.
"""

from __future__ import annotations

import csv
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

from youbot_model.exceptions import LogError

__all__ = ["NPZ_ERRORS", "check_csv_row", "csv_columns", "read_csv_rows", "read_npz", "real_array", "reason"]


#: What ``numpy.load`` raises for a file that is not a readable archive (zip, zlib, npy header).
NPZ_ERRORS = (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError, OSError, ValueError,
              KeyError, NotImplementedError, RuntimeError, SyntaxError, TypeError, struct.error,
              OverflowError)  # fmt: skip


def read_npz(path: str | Path) -> dict[str, np.ndarray]:
    """The arrays of a ``.npz`` archive (no pickled objects), every one read in full.

    Raises:
        LogError: not a ``.npz`` archive (a ``.npy`` array renamed, a truncated or corrupt file,
            any other file), naming the file and, for an unreadable member, the field.
    """
    path = Path(path)
    try:
        loaded = np.load(path, allow_pickle=False)
    except (*NPZ_ERRORS, MemoryError) as exc:
        raise LogError(f"not a readable .npz archive ({reason(exc)}) — truncated, corrupt or not a log",
                       path) from None  # fmt: skip
    if not isinstance(loaded, np.lib.npyio.NpzFile):
        raise LogError("a single .npy array, not a .npz archive of named fields (t, q, ...): save it "
                       "with numpy.savez(path, t=..., q=...)", path)  # fmt: skip
    arrays: dict[str, np.ndarray] = {}
    with loaded as npz:
        for name in npz.files:
            try:
                arrays[name] = npz[name]
            except (*NPZ_ERRORS, MemoryError) as exc:
                raise LogError(f"unreadable ({reason(exc)}) — truncated or corrupt file", path,
                               name) from None  # fmt: skip
    return arrays


def reason(exc: BaseException) -> str:
    """One short line about ``exc`` for a message: its class and its first 200 characters."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text[:200]}" if text else type(exc).__name__


def read_csv_rows(path: str | Path) -> list[list[str]]:
    """The rows of a CSV file (UTF-8, an initial byte-order mark dropped), trailing empty rows
    dropped.

    Raises:
        LogError: unreadable: not UTF-8 text, a NUL byte, a field too large.
    """
    try:
        with Path(path).open(newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise LogError(f"not a readable CSV file: {reason(exc)}", path) from None
    while rows and not rows[-1]:
        rows.pop()
    return rows


def csv_columns(header: list[str], path: str | Path) -> dict[str, int]:
    """The columns of a CSV header row (names stripped) → their index.

    Raises:
        LogError: a name appears twice (which column is meant would be a guess), naming it.
    """
    col: dict[str, int] = {}
    for k, h in enumerate(h.strip() for h in header):
        if h and h in col:
            raise LogError(f"line 1: column {h!r} appears twice (columns {col[h] + 1} and {k + 1})", path, h)
        col.setdefault(h, k)
    return col


def check_csv_row(row: list[str], width: int, line: int, path: str | Path) -> None:
    """Refuse a CSV data row (1-based ``line``) of another number of values than the header's."""
    if len(row) != width:
        raise LogError(f"line {line}: expected {width} values (one per header column), got {len(row)}", path)


def real_array(value: object, where: object, field: str) -> np.ndarray:
    """``value`` as a float array, when it is an array of real numbers (integers or floats).

    Text (even ``"1.5"``), complex numbers (whose imaginary part a conversion would drop),
    booleans and objects are refused rather than converted.

    Raises:
        LogError: naming ``where`` (the file) and ``field``, with the dtype found.
    """
    a = np.asarray(value)
    if a.dtype.kind not in "iuf":
        raise LogError(f"expected real numbers (integers or floats), got an array of dtype {a.dtype.str} "
                       f"({_KINDS.get(a.dtype.kind, 'not numbers')})", where, field)  # fmt: skip
    return a.astype(float, copy=False)


_KINDS = {"U": "text", "S": "bytes", "c": "complex numbers", "b": "booleans", "O": "Python objects",
          "M": "dates", "m": "time spans", "V": "raw records"}
