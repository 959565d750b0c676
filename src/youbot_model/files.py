"""Writing output files so that an interruption never leaves a truncated or mixed result.

Every writer here puts its bytes into a temporary file in the target's folder and then
``os.replace``-s it onto the target: a reader sees the previous file or the new one, never a part
of one.  :func:`atomic_path` does the same for writers that want a path (``numpy.savez``,
``matplotlib``'s ``savefig``).  :func:`atomic_directory` does it for a folder of files written
together (a run's log, metrics, plots and playback): the files go into a fresh temporary folder
next to the target; when they are all written, the old folder is renamed away, the new one renamed
in and the old one deleted.  Entries of the old folder that the new one does not have and that are
not among the writer's own names (``owned``) are moved over after the swap, so files a user kept
there survive; the writer's own stale files do not.

An interrupted writer leaves only a hidden temporary (``.NAME.*.tmp``) beside the target.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

__all__ = ["atomic_directory", "atomic_path", "atomic_write_bytes", "atomic_write_text"]


def _temporary(path: Path) -> Path:
    """A new empty temporary file in ``path``'s folder (created with mode 0600, closed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    return Path(name)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path to write ``path`` through: on a normal exit the temporary file replaces
    ``path`` (``os.replace``), on an exception it is deleted and ``path`` is left as it was.

    The temporary path keeps ``path``'s suffix (``.tmp`` is put before it), so writers that pick a
    format by the suffix (``savefig``) or add one (``numpy.savez`` adds ``.npz`` when missing)
    write where they are told.

    Args:
        path: the file to write (its folder is created).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (a temporary file in the same folder, flushed to
    disk, then ``os.replace``); ``path``'s folder is created."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())


def atomic_write_text(path: str | Path, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_write_bytes` of the encoded text)."""
    atomic_write_bytes(path, text.encode(encoding))


@contextlib.contextmanager
def atomic_directory(path: str | Path, owned: Iterable[str] = ()) -> Iterator[Path]:
    """A fresh temporary folder to write the folder ``path`` through, swapped in as a whole.

    On a normal exit: the old folder is renamed away (``.NAME.*.old``), the new one renamed to
    ``path``, the entries of the old one that the new one lacks and whose names are not in
    ``owned`` moved into it, and the old one deleted.  On an exception the temporary folder is
    deleted and ``path`` is left as it was.

    Args:
        path: the output folder (its parent is created).
        owned: the names of the entries this writer makes (its stale ones are not carried over).

    Raises:
        NotADirectoryError: ``path`` exists and is not a folder (it is left alone).
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise NotADirectoryError(f"{path}: exists and is not a folder")
    path.parent.mkdir(parents=True, exist_ok=True)
    owned = set(owned)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if path.is_dir():
        old = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".old"))
        os.replace(path, old)
    os.replace(tmp, path)
    if old is not None:
        for entry in old.iterdir():  # a user's files come over; the writer's stale ones do not
            if entry.name not in owned and not (path / entry.name).exists():
                os.replace(entry, path / entry.name)
        shutil.rmtree(old, ignore_errors=True)
