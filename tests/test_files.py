"""The atomic writers of :mod:`youbot_model.files`: the target is the old file or the new one,
and a written file gets the permissions ``open`` / ``mkdir`` would give it, not ``mkstemp``'s
0600 / ``mkdtemp``'s 0700."""

from __future__ import annotations

import os
import signal
import tempfile

import pytest

from youbot_model import files
from youbot_model.files import atomic_directory, atomic_path, atomic_write_text


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _mode(path) -> int:
    return os.stat(path).st_mode & 0o7777


def test_a_new_file_gets_the_umasks_mode_and_a_replaced_one_keeps_its_own(tmp_path, umask_022):
    target = tmp_path / "out" / "a.txt"
    atomic_write_text(target, "one")
    assert target.read_text() == "one" and _mode(target) == 0o644  # 0666 & ~022
    target.chmod(0o640)
    atomic_write_text(target, "two")
    assert target.read_text() == "two" and _mode(target) == 0o640
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.txt"]  # no temporary left


def test_a_new_folder_gets_the_umasks_mode_and_keeps_a_users_file(tmp_path, umask_022):
    run = tmp_path / "run"
    with atomic_directory(run) as d:
        (d / "log.txt").write_text("1")
    assert _mode(run) == 0o755 and (run / "log.txt").read_text() == "1"
    (run / "notes.md").write_text("mine")
    run.chmod(0o750)
    with atomic_directory(run, owned=["log.txt"]) as d:
        (d / "log.txt").write_text("2")
    assert _mode(run) == 0o750
    assert (run / "log.txt").read_text() == "2" and (run / "notes.md").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary or old folder left


def test_an_interrupted_writer_leaves_the_previous_file(tmp_path):
    target = tmp_path / "a.npz"
    target.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            assert tmp.suffix == ".npz" and tmp.parent == tmp_path
            tmp.write_bytes(b"half")
            raise KeyboardInterrupt
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz"]


class Terminated(Exception):
    """What the test's SIGTERM handler raises."""


@pytest.fixture
def handlers():
    """SIGINT with Python's default handler (KeyboardInterrupt), SIGTERM raising
    :class:`Terminated`; the handlers in force before are put back afterwards."""
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def terminate(signum, frame):
        raise Terminated(signum)

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        for s, h in before.items():
            signal.signal(s, h)


def _signalled_after(real, sig):
    """``real`` (mkstemp / mkdtemp), then ``sig`` sent to this process: it arrives while the
    temporary is being made, once the temporary exists."""

    def make(*args, **kwargs):
        out = real(*args, **kwargs)
        os.kill(os.getpid(), sig)
        return out

    return make


def test_a_sigint_while_the_temporary_file_is_made_leaves_no_temporary(tmp_path, monkeypatch, handlers):
    target = tmp_path / "x.txt"
    target.write_text("old\n")
    monkeypatch.setattr(files.tempfile, "mkstemp", _signalled_after(tempfile.mkstemp, signal.SIGINT))
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(target, "new\n")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.txt"]  # no .x.*.tmp.txt


def test_a_sigterm_while_the_temporary_folder_is_made_leaves_no_temporary(tmp_path, monkeypatch, handlers):
    out = tmp_path / "out"
    out.mkdir()
    (out / "log.txt").write_text("old\n")
    monkeypatch.setattr(files.tempfile, "mkdtemp", _signalled_after(tempfile.mkdtemp, signal.SIGTERM))
    written = []
    with pytest.raises(Terminated):
        with atomic_directory(out, owned=["log.txt"]) as d:
            written.append(d)  # never reached: the signal is raised before the body
            (d / "log.txt").write_text("new\n")
    assert written == []
    assert (out / "log.txt").read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no .out.*.tmp
