"""Real signals on real ``youbot sweep`` processes: at seeded random moments after the sweep has
begun (its pid is in the table's lock file), SIGINT to the process group (Ctrl-C, sometimes twice)
or SIGTERM to the sweep alone (``kill PID``).

Every interrupt must end the sweep within seconds with exit status 130 (SIGINT) or 143 (SIGTERM)
and one line on stderr, leave no process behind (every descendant seen while it ran is gone
afterwards: read from /proc, no psutil), and leave the table with no duplicate and no truncated
row.  The same table is used by every interrupt, so the later sweeps resume the earlier ones.
"""

from __future__ import annotations

import csv
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from control.experiments.sweep import COLUMNS, read_table
from procs import alive

pytestmark = pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")

SRC = str(Path(__file__).resolve().parents[1] / "src")

SWEEP = ["sweep", "--bandwidth", "5:2000:200", "--gains", "inertia,diagonal", "--period", "0.001",
         "--perturb", "0", "--duration", "0.05", "--no-progress", "--no-maps"]  # fmt: skip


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
              "children_left": 0, "finished_first": 0}  # fmt: skip
    t_start = time.monotonic()
    for i in range(20):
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
        deadline = time.monotonic() + delay
        while time.monotonic() < deadline and proc.poll() is None:
            seen |= descendants(proc.pid)
            time.sleep(0.02)
        seen |= descendants(proc.pid)
        finished = proc.poll() is not None
        if not finished:
            if sig == signal.SIGINT:
                os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole foreground group
                if double:
                    time.sleep(rng.uniform(0.0, 0.3))
                    os.killpg(proc.pid, signal.SIGINT)
            else:
                os.kill(proc.pid, signal.SIGTERM)  # `kill PID`: the sweep alone
        try:
            _, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            pytest.fail(f"interrupt {i}: the sweep hung after {sig.name}")
        gone_by = time.monotonic() + 5.0
        while time.monotonic() < gone_by and any(alive(p) for p in seen):
            time.sleep(0.05)
        left = [p for p in seen if alive(p)]
        for p in left:
            os.kill(p, signal.SIGKILL)
        counts["children_seen"] += len(seen)
        counts["children_left"] += len(left)
        assert not left, f"interrupt {i} ({sig.name}): processes left behind: {left}"
        text = err.decode()
        if finished or proc.returncode == 0:
            counts["finished_first"] += 1
            assert proc.returncode in (0, 1), text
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
    assert counts["interrupts"] >= 15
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
