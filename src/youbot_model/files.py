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

An interrupted writer leaves the previous target and no temporary: the steps that create a
temporary and those that swap it in run as critical sections
(:func:`youbot_model.lifetime.deferred_signals`: a SIGINT or SIGTERM is delivered after them),
and a temporary is deleted when the writing is interrupted.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from youbot_model.lifetime import deferred_signals

__all__ = ["atomic_directory", "atomic_path", "atomic_write_bytes", "atomic_write_text"]


def _umask() -> int:
    """This process' file-creation mask (read by setting it and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _file_mode(path: Path, new: int = 0o666) -> int:
    """The permission bits ``path`` written anew gets: those of the file or folder it replaces,
    or a new one's (``new`` less the umask, as ``open`` and ``mkdir`` give) — not the 0600 / 0700
    of ``mkstemp`` / ``mkdtemp``."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        return new & ~_umask()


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
    tmp: Path | None = None
    try:  # a signal deferred while the temporary was made is raised inside this `try`: it is deleted
        with deferred_signals():  # the temporary exists only once `tmp` names it
            fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
            tmp = Path(name)
            try:
                os.fchmod(fd, _file_mode(path))
            finally:
                os.close(fd)
        yield tmp
        with deferred_signals():
            os.replace(tmp, path)
    except BaseException:
        if tmp is not None:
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
    tmp: Path | None = None
    try:  # a signal deferred while the temporary was made is raised inside this `try`: it is deleted
        with deferred_signals():
            tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
            tmp.chmod(_file_mode(path, 0o777))
        yield tmp
    except BaseException:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    # the swap as a whole: a signal in between would leave no folder at `path`, or a stray ".old"
    with deferred_signals():
        try:
            old = None
            if path.is_dir():
                old = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".old"))
                os.replace(path, old)
            os.replace(tmp, path)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        if old is not None:
            for entry in old.iterdir():  # a user's files come over; the writer's stale ones do not
                if entry.name not in owned and not (path / entry.name).exists():
                    os.replace(entry, path / entry.name)
            shutil.rmtree(old, ignore_errors=True)
