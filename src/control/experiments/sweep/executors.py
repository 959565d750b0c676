"""Running a sweep (:func:`run_sweep`): the design's runs the table lacks, on local processes or
on an existing Dask cluster, each row appended to the table as it finishes.

Every run's options are checked before the first run starts (:func:`check_spec`): a mistake
is one :class:`~youbot_model.exceptions.OptionError`, not a table of failed runs.  The table is
locked for the sweep's whole life (:class:`~control.experiments.sweep.table.TableLock`): a second
sweep on it fails at once.

Local runs go to a pool of fresh ``spawn`` interpreters that ignore SIGINT and die with the sweep
(:func:`youbot_model.lifetime.die_with_parent`): Ctrl-C reaches the sweep only.  The pool's
start-up is a critical section (:func:`youbot_model.lifetime.deferred_signals`): a signal that
arrives while the workers are being started is acted on once they all are.  When the sweep
is interrupted (any ``BaseException`` while it waits: ``KeyboardInterrupt``, or the exception a
caller's SIGTERM handler raises), the runs in progress are dropped: the workers are killed at
once (none is waited for, so a worker stuck on its result pipe cannot hang the sweep), the
pending runs cancelled, the rows written kept (run the same sweep again to resume).  A worker
that dies loses its run (``lost``): it is not written, so a new sweep on the table runs it again.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from control.experiments.sweep.design import RunSpec, unique_specs
from control.experiments.sweep.run import check_spec, run_one
from control.experiments.sweep.table import TableLock, TableWriter, read_table
from youbot_model.exceptions import OptionError
from youbot_model.lifetime import deferred_signals

__all__ = ["SweepResult", "run_sweep"]


class SweepResult(NamedTuple):
    """What :func:`run_sweep` did.

    Attributes:
        rows: the design's rows found in the table (earlier and new), sorted by run id.
        ran: runs completed and written by this call.
        skipped: runs already in the table.
        pending: runs of the design not in the table (``limit`` reached, or lost).
        lost: runs whose execution failed outside the run (a worker died): not written, so
            a new sweep on the table runs them again.
    """

    rows: list[dict[str, Any]]
    ran: int
    skipped: int
    pending: int
    lost: int


def run_sweep(
    specs: Sequence[RunSpec],
    table: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    limit: int | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> SweepResult:
    """Run the design's runs that the table lacks, appending each row as it finishes.

    Args:
        specs: the design (:func:`grid`, :func:`random_design`).
        table: the CSV file (created with its header; an existing one is resumed).
        workers: local processes (default ``os.cpu_count()``; 1 runs in this process).
        scheduler: the address of a running Dask scheduler (``tcp://HOST:PORT``): the runs are
            submitted to its workers instead (they need this package installed).
        progress: show a tqdm progress bar (None: on a terminal).
        limit: run at most this many new runs (the rest stay pending).
        on_row: called with each new row after it is written.

    Raises:
        OptionError, UnknownNameError: a run's options are invalid (checked before any run).
        TableBusyError: another sweep is writing the table.
        TableError: the table is not a sweep table.  Exceptions of ``on_row`` and
        ``KeyboardInterrupt`` stop the sweep after the rows already written (the pending
        local runs are cancelled).
    """
    table = Path(table)
    specs = unique_specs(specs)
    for s in specs:
        check_spec(s)
    if not (workers is None or (isinstance(workers, int) and workers >= 1)):
        raise OptionError(f"workers: expected an integer >= 1, got {workers!r}")
    with TableLock(table):
        return _locked_sweep(specs, table, workers, scheduler, progress, limit, on_row)


def _locked_sweep(specs: list[RunSpec], table: Path, workers: int | None, scheduler: str | None,
                  progress: bool | None, limit: int | None,
                  on_row: Callable[[dict[str, Any]], None] | None) -> SweepResult:  # fmt: skip
    done = {r["run_id"] for r in read_table(table, repair=True)}
    todo = [s for s in specs if s.run_id not in done]
    skipped = len(specs) - len(todo)
    if limit is not None:
        todo = todo[:max(int(limit), 0)]
    if workers is None:
        workers = os.cpu_count() or 1
    from tqdm import tqdm

    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(total=len(specs), initial=skipped, unit="run", disable=not show, dynamic_ncols=True,
               desc=f"sweep -> {table.name}")  # fmt: skip
    writer = TableWriter(table)
    counts = {"ran": 0, "lost": 0}

    def accept(row: dict[str, Any]) -> None:
        writer.write(row)
        counts["ran"] += 1
        bar.update(1)
        if on_row is not None:
            on_row(row)

    try:
        if not todo:
            pass
        elif scheduler is not None:
            counts["lost"] = _run_dask(todo, scheduler, accept)
        elif workers == 1:
            for s in todo:
                accept(run_one(s))
        else:
            counts["lost"] = _run_processes(todo, workers, accept)
    finally:
        writer.close()
        bar.close()
    ids = {s.run_id for s in specs}
    rows = sorted((r for r in read_table(table) if r["run_id"] in ids), key=lambda r: r["run_id"])
    return SweepResult(rows, counts["ran"], skipped, len(specs) - len(rows), counts["lost"])


def _worker_init() -> None:
    """Worker processes leave Ctrl-C to the sweep, which cancels the pending runs and keeps
    the rows written (a worker hit by SIGINT would print a traceback and break the pool), take
    the default action of SIGTERM, and die with the sweep."""
    from youbot_model.lifetime import die_with_parent, watch_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # blocked by the sweep at the start
    die_with_parent(signal.SIGKILL)
    watch_parent(sig=signal.SIGKILL)


def _kill_workers(others: set[Any]) -> None:
    """Kill this process' multiprocessing children that are not in ``others`` (the pool's
    workers) and reap them.

    A worker is in ``multiprocessing.active_children()`` from the end of its ``Process.start``;
    a worker whose process exists but whose start has not returned is never seen here because
    the pool start-up is a critical section (:func:`_run_processes`): no signal's exception can
    arrive in between."""
    import multiprocessing

    children = [p for p in multiprocessing.active_children() if p not in others]
    for p in children:
        p.kill()
    for p in children:
        p.join(5.0)


def _run_processes(todo: Sequence[RunSpec], workers: int, accept: Callable[[dict], None]) -> int:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    lost = 0
    others = set(multiprocessing.active_children())  # the caller's own children are not killed
    # "spawn": fresh interpreters, safe whatever threads this process runs (a Dask client, tqdm)
    pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)), initializer=_worker_init,
                               mp_context=multiprocessing.get_context("spawn"))  # fmt: skip
    futures: list[Any] = []
    try:
        # The submits start the workers.  Starting one is several steps (spawn the interpreter,
        # write its preparation data down a pipe, register it as a child and in the pool): the
        # exception of a SIGINT/SIGTERM handler raised between them would leave a child that reads
        # a truncated pipe and prints "EOFError: Ran out of input" on the shared stderr, or one
        # that `_kill_workers` cannot see.  So the start-up is a critical section: a signal is
        # delivered once every worker is started and registered (a Python-level deferral, since
        # Python runs the handler in the main thread whichever thread the kernel picked).
        # The workers also start with SIGINT blocked (the mask is inherited), so the terminal's
        # Ctrl-C (sent to the whole process group) does not reach one before its initializer
        # ignores SIGINT; the sweep gets it once its own mask is restored.
        with deferred_signals():
            old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
            try:
                futures = [pool.submit(run_one, s) for s in todo]
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception:  # the worker died (BrokenProcessPool): the run stays pending
                lost += 1
                continue
            accept(row)
    except BaseException:  # interrupted: drop the runs in progress, wait for nobody
        _kill_workers(others)  # the pool sees its workers die and fails every pending run
        pool.shutdown(wait=True)
        raise
    pool.shutdown(wait=True, cancel_futures=True)
    return lost


def _run_dask(todo: Sequence[RunSpec], scheduler: str, accept: Callable[[dict], None]) -> int:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise OptionError("--scheduler needs Dask: pip install 'dask[distributed]'") from None
    try:
        client = Client(scheduler, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise OptionError(f"cannot connect to the Dask scheduler {scheduler}: {exc}") from None
    lost = 0
    futures = []
    try:
        futures = [client.submit(run_one, s, key=f"youbot-sweep-{s.run_id}", pure=False) for s in todo]
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception:  # a worker died or the task could not run: the run stays pending
                lost += 1
                continue
            finally:
                fut.release()
            accept(row)
    finally:
        client.cancel([f for f in futures if not f.done()])
        client.close()
    return lost
