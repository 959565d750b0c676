"""Real signals on real ``youbot sweep`` processes: at seeded random moments after the sweep has
begun (its pid is in the table's lock file), SIGINT to the process group (Ctrl-C, sometimes twice)
or SIGTERM to the sweep alone (``kill PID``).

Every interrupt must end the sweep within seconds with exit status 130 (SIGINT) or 143 (SIGTERM)
and one line on stderr, leave no process behind (every descendant seen while it ran is gone
afterwards: read from /proc, no psutil), and leave the table with no duplicate and no truncated
row.  The same table is used by every interrupt, so the later sweeps resume the earlier ones.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from control.experiments.sweep import COLUMNS, read_table
from procs import alive

pytestmark = pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")

SRC = str(Path(__file__).resolve().parents[1] / "src")
ROOT = Path(__file__).resolve().parents[1]

#: Interrupts per tool (the sweep's test runs twice as many); 20 for the acceptance run by hand.
INTERRUPTS = int(os.environ.get("YOUBOT_SIGNAL_INTERRUPTS", "2"))

#: a design of 2 × max(2000, 500 × INTERRUPTS) runs.  The sweeps of the interrupt test run at most
#: 2 s each (their delay), 2 × INTERRUPTS of them: at the ~200 rows/s two workers write on a shared
#: 2-core machine they write ~800 rows per interrupt, well below the 1000 per interrupt the design
#: holds, so a sweep ends only when it is interrupted (the table never fills up: no "finished first")
SWEEP = ["sweep", "--bandwidth", f"5:2000:{max(2000, 500 * INTERRUPTS)}", "--gains", "inertia,diagonal",
         "--period", "0.001", "--perturb", "0", "--duration", "0.05",
         "--no-progress", "--no-maps"]  # fmt: skip


def descendants(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (``/proc/PID/task/*/children``, recursively)."""
    out: set[int] = set()
    todo = [pid]
    while todo:
        p = todo.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = (task / "children").read_text().split()
            except OSError:
                continue
            for k in map(int, kids):
                if k not in out:
                    out.add(k)
                    todo.append(k)
    return out


def _holds_lock(table: Path, pid: int) -> bool:
    try:
        return table.with_name(table.name + ".lock").read_text().strip() == str(pid)
    except OSError:
        return False


def _watch(proc: subprocess.Popen, delay: float, seen: set[int]) -> None:
    """Let ``proc`` run ``delay`` [s] (or until it ends), adding its live descendants to ``seen``."""
    deadline = time.monotonic() + delay
    while time.monotonic() < deadline and proc.poll() is None:
        seen |= descendants(proc.pid)
        time.sleep(0.02)
    seen |= descendants(proc.pid)


def _end(proc: subprocess.Popen, seen: set[int], counts: dict, what: str, timeout: float) -> bytes:
    """Wait for the interrupted ``proc`` (it must end within ``timeout`` [s]) and for every
    descendant ``seen`` while it ran (within 5 s); kill and fail on any left.  Counts the
    children seen and left; returns ``proc``'s stderr."""
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"{what}: hung after the signal")
    gone_by = time.monotonic() + 5.0
    while time.monotonic() < gone_by and any(alive(p) for p in seen):
        time.sleep(0.05)
    left = [p for p in seen if alive(p)]
    for p in left:
        os.kill(p, signal.SIGKILL)
    counts["children_seen"] += len(seen)
    counts["children_left"] += len(left)
    assert not left, f"{what}: processes left behind: {left}"
    return err


def check_table(path: Path) -> int:
    """The table has a header, complete lines only, the right fields, no duplicate run id: its
    number of rows."""
    if not path.exists():
        return 0
    text = path.read_text(encoding="utf-8")
    assert text == "" or text.endswith("\n"), "a truncated last row"
    lines = list(csv.reader(text.splitlines()))
    if not lines:
        return 0
    assert tuple(lines[0]) == COLUMNS
    ids = [fields[0] for fields in lines[1:]]
    assert all(len(fields) == len(COLUMNS) for fields in lines[1:]), "a row with missing fields"
    assert len(ids) == len(set(ids)), "duplicate rows"
    assert len(read_table(path)) == len(ids)  # every row parses
    return len(ids)


def test_interrupted_sweeps_leave_no_child_and_a_consistent_table(tmp_path):
    rng = random.Random(20261221)
    table = tmp_path / "runs.csv"
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    counts = {"interrupts": 0, "sigint": 0, "sigterm": 0, "double": 0, "children_seen": 0,
              "children_left": 0, "finished_first": 0, "raced": 0}  # fmt: skip
    t_start = time.monotonic()
    for i in range(2 * INTERRUPTS):
        sig = signal.SIGINT if i % 2 == 0 else signal.SIGTERM
        double = sig == signal.SIGINT and i % 4 == 0
        workers = 2 if i % 3 else 1  # a pool of two workers, or the runs in the sweep's process
        delay = rng.uniform(0.0, 1.0 if workers == 1 else 2.0)
        proc = subprocess.Popen([sys.executable, "-m", "control.apps", *SWEEP, "--workers", str(workers),
                                 "--out", str(tmp_path),
                                 "--table", str(table)], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, start_new_session=True)  # fmt: skip
        seen: set[int] = set()
        started = time.monotonic() + 30  # the sweep has begun once its pid is in the lock file
        while time.monotonic() < started and proc.poll() is None and not _holds_lock(table, proc.pid):
            time.sleep(0.01)
        _watch(proc, delay, seen)
        sent = proc.poll() is None  # a signal is sent only to a sweep still running
        if sent:
            if sig == signal.SIGINT:
                os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole foreground group
                if double:
                    time.sleep(rng.uniform(0.0, 0.3))
                    os.killpg(proc.pid, signal.SIGINT)
            else:
                os.kill(proc.pid, signal.SIGTERM)  # `kill PID`: the sweep alone
        err = _end(proc, seen, counts, f"sweep {i} ({sig.name})", timeout=30)
        text = err.decode()
        if not sent:  # it had ended before the signal was due
            counts["finished_first"] += 1
            assert proc.returncode in (0, 1), text
        elif proc.returncode in (0, 1):  # it ended as the signal was sent: allowed silently, and rarely
            counts["raced"] += 1
            assert text.strip() == "", (i, sig.name, proc.returncode, text)
        else:
            counts["interrupts"] += 1
            counts["sigint" if sig == signal.SIGINT else "sigterm"] += 1
            counts["double"] += double
            assert proc.returncode == 128 + sig, (i, sig.name, proc.returncode, text)
            assert len(text.strip().splitlines()) == 1, text
            assert "interrupted" in text and str(table) in text
        check_table(table)
    rows = check_table(table)
    print(f"\nsignals: {counts}, rows {rows}, {time.monotonic() - t_start:.1f} s")
    assert counts["raced"] <= max(1, 2 * INTERRUPTS // 10), counts
    # the design outlasts every sweep (see SWEEP): all but the raced ones are interrupted; 3/4 leaves
    # room for a machine several times faster than the shared one before the table can fill up
    assert counts["interrupts"] >= 2 * INTERRUPTS * 3 // 4, counts
    assert counts["children_seen"] > 0
    assert rows > 0  # rows were written between the interrupts (and checked after each)


def test_a_second_sweep_on_a_locked_table_exits_2_with_one_line(tmp_path):
    table = tmp_path / "runs.csv"
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    args = [sys.executable, "-m", "control.apps", *SWEEP, "--workers", "1", "--out", str(tmp_path),
            "--table", str(table)]  # fmt: skip
    first = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             start_new_session=True)  # fmt: skip
    try:
        lock = table.with_name(table.name + ".lock")
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not (table.exists() and table.stat().st_size > 0):
            time.sleep(0.05)
        assert lock.exists()
        second = subprocess.run(args, env=env, capture_output=True, text=True, timeout=60)
        assert second.returncode == 2, second.stderr
        expected = f"youbot sweep: error: table {table} is being written by another sweep (pid {first.pid})"
        assert second.stderr.strip() == expected
    finally:
        os.killpg(first.pid, signal.SIGINT)
        first.communicate(timeout=30)
    assert first.returncode == 130
    check_table(table)


def _no_temporaries(root: Path) -> None:
    left = [str(p) for p in root.rglob(".*") if ".tmp" in p.name or p.name.endswith(".old")]
    assert not left, f"temporaries left: {left}"


def _complete(d: Path, files: tuple[str, ...]) -> None:
    """The folder ``d`` is there with every file complete and readable (the previous output
    intact or the new one whole, never a half-written folder or none)."""
    assert d.is_dir(), f"{d} is gone"
    for f in files:
        path = d / f
        assert path.is_file(), f"{path} missing: a half-written folder"
        if f.endswith(".npz"):
            with np.load(path) as z:
                assert "t" in z.files
        elif f.endswith(".json"):
            json.loads(path.read_text())
        elif f.endswith(".yaml"):
            assert yaml.safe_load(path.read_text())
        else:
            assert path.read_text().endswith("\n")


def handles_sigterm(pid: int) -> bool:
    """``pid`` catches SIGTERM (``SigCgt`` of /proc/PID/status): the ``youbot`` entry has
    installed its handlers.  Before that the interpreter is still starting (runpy, site), where no
    Python program can catch a signal; from then on every signal must end the tool cleanly."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = next((int(line.split()[1], 16) for line in status.splitlines() if line.startswith("SigCgt:")), 0)
    return bool(caught >> (signal.SIGTERM - 1) & 1)


def _installed(proc: subprocess.Popen, by: float) -> float:
    """Wait (until the monotonic time ``by``) for ``proc`` to install its signal handlers, or to
    end; the monotonic time it did."""
    while time.monotonic() < by and proc.poll() is None and not handles_sigterm(proc.pid):
        time.sleep(0.002)
    return time.monotonic()


def _send(pid: int, sig: int) -> None:
    """SIGINT as a terminal's Ctrl-C (to the whole process group), SIGTERM as ``kill PID``."""
    with contextlib.suppress(ProcessLookupError):
        if sig == signal.SIGINT:
            os.killpg(pid, sig)
        else:
            os.kill(pid, sig)


#: tool -> (argv after ``youbot``, {out} the test's folder; the outputs, folder -> files).
TOOLS = {
    "simulate": (["simulate", "hold", "--duration", "0.3", "--out", "{out}/run"],
                 {"run": ("log.npz", "result.json")}),
    "faults": (["faults", "--matrix", "primary", "--fault", "none", "--plant", "pinocchio", "--duration", "7",
                "--out", "{out}/faults"], {"faults": ("faults.json", "faults.md", "events.log")}),
    "teach": (["teach", "record", "--duration", "0.3", "--out", "{out}/rec"],
              {"rec": ("log.npz", "result.json")}),
    "identify": (["identify", "--synthesize", "{out}/syn", "--duration", "2", "--out", "{out}/id.yaml",
                  "--json", "{out}/id.json"],
                 {"syn": ("train.npz", "holdout.npz"), ".": ("id.yaml", "id.json")}),
    "play": (["play", "{out}/src/log.npz"], {}),  # serves until interrupted; the log: a short simulation's
}  # fmt: skip


@pytest.mark.parametrize("tool", sorted(TOOLS))
def test_every_tool_stops_on_a_signal_with_one_line_and_no_child(tool, tmp_path):
    """A first run writes the outputs; then each interrupt, at a random moment of a new run (from
    the moment the handlers are installed: while importing, running or writing), must end it with
    128 + signal and one line, no process left, the outputs complete, no temporary left."""
    argv, outputs = TOOLS[tool]
    serves = tool == "play"
    rng = random.Random(f"signals-{tool}")
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    cmd = [sys.executable, "-m", "control.apps", *(a.replace("{out}", str(tmp_path)) for a in argv)]
    first = ([sys.executable, "-m", "control.apps", "simulate", "hold", "--duration", "0.2", "--out",
              str(tmp_path / "src")] if serves else cmd)  # fmt: skip
    done = subprocess.Popen(first, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = _installed(done, time.monotonic() + 60)
    _, first_err = done.communicate(timeout=300)
    wall = time.monotonic() - t0  # from the handlers' installation to the end: the window of a signal
    assert done.returncode in (0, 1), first_err.decode()
    counts = {"interrupts": 0, "finished_first": 0, "raced": 0, "children_seen": 0, "children_left": 0}
    for i in range(INTERRUPTS):
        sig = signal.SIGINT if i % 2 == 0 else signal.SIGTERM
        double = i % 4 >= 2
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE if serves else subprocess.DEVNULL,
                                stderr=subprocess.PIPE, start_new_session=True)  # fmt: skip
        seen: set[int] = set()
        t0 = _installed(proc, time.monotonic() + 30)
        if serves:  # interrupt while it serves: after the URL line (the server child is up)
            assert proc.stdout is not None
            for line in proc.stdout:
                seen |= descendants(proc.pid)
                if line.startswith(b"open "):
                    break
            delay = rng.uniform(0.0, 0.5)
        elif i == INTERRUPTS - 1 and counts["interrupts"] == 0:  # at least one lands within the run
            delay = rng.uniform(0.0, 0.5 * wall)
        else:  # up to a little longer than the first run took: some runs finish first
            delay = rng.uniform(0.0, 1.2 * wall)
        _watch(proc, delay, seen)
        sent = proc.poll() is None  # a signal is sent only to a run still going
        if not sent:  # the machine is faster now than for the first run: aim earlier
            wall = min(wall, time.monotonic() - t0)
        else:
            _send(proc.pid, sig)
            if double:
                time.sleep(rng.uniform(0.0, 0.2))
                _send(proc.pid, sig)
        err = _end(proc, seen, counts, f"{tool} {i} ({sig.name})", timeout=60)
        text = err.decode()
        assert "Traceback" not in text, text
        if not sent:  # it had ended before the signal was due
            counts["finished_first"] += 1
            assert proc.returncode in (0, 1), text
        elif proc.returncode in (0, 1) and not serves:  # it ended as the signal was sent: silently
            counts["raced"] += 1
            assert text.strip() == "", (tool, i, sig.name, proc.returncode, text)
        else:
            counts["interrupts"] += 1
            assert proc.returncode == 128 + sig, (tool, i, sig.name, proc.returncode, text)
            assert text.strip().splitlines() == [f"youbot {tool}: interrupted ({sig.name})"], text
        for folder, files in outputs.items():
            _complete(tmp_path / folder, files)
        _no_temporaries(tmp_path)
    print(f"\nsignals {tool}: {counts} (first run {wall:.1f} s)")
    # "raced": the signal came as the work was done (the entry ignores signals once the command
    # has returned, so that a finished run is not killed while the interpreter exits) -- a run
    # whose random moment fell at its very end.  A tool that ignores the signal, or maps it to
    # exit 1, is "raced" every time: most sent signals must interrupt.
    assert counts["raced"] <= max(1, 3 * INTERRUPTS // 10), counts
    assert counts["interrupts"] >= max(1, INTERRUPTS // 2) or INTERRUPTS == 0, counts
    if serves:  # every run was interrupted while serving, and the server child was seen, and is gone
        assert counts["interrupts"] == INTERRUPTS and counts["children_seen"] >= INTERRUPTS


@pytest.fixture
def restore_handlers():
    """The SIGINT / SIGTERM handlers in force before the test are put back after it, whatever
    the test does to them and however it ends."""
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in before.items():
            if h is not None:
                signal.signal(s, h)


def test_a_signal_inside_a_critical_section_is_raised_at_its_end(restore_handlers):
    from control.apps.signals import Interrupted, critical_section, interrupt_on_signals

    steps = []
    with pytest.raises(Interrupted) as caught:
        with interrupt_on_signals():
            with critical_section():
                os.kill(os.getpid(), signal.SIGTERM)
                for _ in range(1000):  # bytecodes where the handler would run
                    pass
                steps.append("after the signal")
            steps.append("after the section")
    assert steps == ["after the signal"]
    assert caught.value.signum == signal.SIGTERM


def test_a_signal_during_a_folder_swap_leaves_the_new_folder_whole(tmp_path, monkeypatch, restore_handlers):
    """The SIGTERM lands between the two renames of the swap (the old folder moved away, the new
    one not yet in): the swap still completes, the signal is raised after it."""
    from control.apps.signals import Interrupted, interrupt_on_signals
    from youbot_model import files

    out = tmp_path / "run"
    out.mkdir()
    (out / "result.json").write_text("old\n")
    real = os.replace
    calls = []

    def replace(a, b):
        calls.append(b)
        real(a, b)
        if len(calls) == 1:  # the old folder is now away
            os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(files.os, "replace", replace)
    with pytest.raises(Interrupted):
        with interrupt_on_signals():
            with files.atomic_directory(out, owned={"result.json"}) as tmp:
                (tmp / "result.json").write_text("new\n")
    assert (out / "result.json").read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no .tmp, no .old


class Terminated(Exception):
    """What a test's SIGTERM handler raises."""


def _terminate(signum, frame):
    raise Terminated(signum)


def test_a_signal_between_the_restores_of_a_critical_section_reaches_the_restored_handlers(
        monkeypatch, restore_handlers):  # fmt: skip
    """A SIGINT sent right after the section has put SIGINT's handler back, while SIGTERM's is
    still the recording one: it must not raise in the middle of the restores (which left SIGTERM
    recorded and swallowed for good), but once both handlers are back."""
    from youbot_model.lifetime import deferred_signals

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _terminate)
    real = signal.signal
    calls = []

    def set_handler(signum, handler):
        calls.append(signum)
        out = real(signum, handler)
        if len(calls) == 3:  # the first restore (SIGINT) is done, SIGTERM's not yet
            # to the main thread itself: a process-directed signal may go to another thread of
            # the test process (then the Python handler runs here at once, mid-restore: the
            # section then puts the rest back before the exception goes on, checked below too)
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
            for _ in range(1000):  # bytecodes where a pending handler would run
                pass
        return out

    monkeypatch.setattr(signal, "signal", set_handler)
    with pytest.raises(KeyboardInterrupt):
        with deferred_signals():
            pass
    monkeypatch.undo()
    assert calls == [signal.SIGINT, signal.SIGTERM, signal.SIGINT, signal.SIGTERM]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert signal.getsignal(signal.SIGTERM) is _terminate  # not the section's recording handler
    with pytest.raises(Terminated):  # and a later SIGTERM reaches it
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(1000):
            pass


SPAWN_THEN_SIGTERM = """
import os, signal, sys
from multiprocessing import util
real = util.spawnv_passfds
def spawn(path, args, fds):
    pid = real(path, args, fds)
    if "--multiprocessing-fork" in args and not os.environ.get("SIGNALLED"):
        os.environ["SIGNALLED"] = "1"
        os.kill(os.getpid(), signal.SIGTERM)  # the worker exists, its preparation data not yet sent
    return pid
util.spawnv_passfds = spawn
from control.apps.__main__ import main
sys.exit(main(sys.argv[1:]))
"""


def test_a_sigterm_while_a_pool_worker_is_spawned_prints_no_worker_traceback(tmp_path):
    """The CI failure: the sweep's handler raised between the spawn of a worker and the write of
    its preparation data, and the worker printed ``EOFError: Ran out of input``.  The start-up is a
    critical section now: the SIGTERM is acted on once the workers are started."""
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    table = tmp_path / "runs.csv"
    proc = subprocess.run([sys.executable, "-c", SPAWN_THEN_SIGTERM, *SWEEP, "--workers", "2", "--out",
                           str(tmp_path), "--table", str(table)], env=env, capture_output=True, text=True,
                          timeout=120)  # fmt: skip
    assert proc.returncode == 143, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        f"youbot sweep: interrupted (SIGTERM); {table} holds 0 rows: run the same command again to resume"
    ]
    check_table(table)


def test_an_interrupted_command_in_process_gives_back_the_previous_handlers(capsys, monkeypatch):
    """``cli.main`` called from Python (a test, a notebook) and interrupted returns 130 and puts
    the caller's handlers back: they are not left ignored (children would inherit that)."""
    from control.apps import cli

    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def interrupted(args):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises here
        return 0

    monkeypatch.setattr(cli.command("info"), "run", interrupted)  # before the parser binds it
    assert cli.main(["info"]) == 143
    assert capsys.readouterr().err.splitlines() == ["youbot info: interrupted (SIGTERM)"]
    assert {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)} == before


SWALLOWED = """
import os, signal, sys, time, weakref
from control.apps.signals import Interrupted, install
install()
class Thing:
    pass
thing = Thing()
def callback(ref):  # the signal's handler runs in here, where Python cannot propagate its exception
    os.kill(os.getpid(), signal.SIGINT)
    for _ in range(10000):
        pass
ref = weakref.ref(thing, callback)
try:
    del thing
    time.sleep(2)
    print("lost")
except Interrupted as exc:
    print("interrupted", exc.signum)
"""


def test_an_interrupt_raised_inside_a_callback_is_delivered_again_not_lost():
    """A signal whose handler runs inside a weakref callback (importlib's module-lock callback,
    during an import) raises where Python cannot propagate it ("Exception ignored in ..."): the
    interrupt must come again, outside the callback, instead of being lost with a traceback."""
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    run = subprocess.run([sys.executable, "-c", SWALLOWED], env=env, capture_output=True, text=True,
                         timeout=60)  # fmt: skip
    assert run.stdout.split() == ["interrupted", str(int(signal.SIGINT))], (run.stdout, run.stderr)
    assert "Exception ignored" not in run.stderr and "Traceback" not in run.stderr, run.stderr
