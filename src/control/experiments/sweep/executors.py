"""Running a sweep (:func:`run_sweep`): the design's runs the table lacks, on local processes or
on an existing Dask cluster, each row appended to the table as it finishes.

Local runs go to a pool of fresh ``spawn`` interpreters that ignore SIGINT: Ctrl-C reaches the
sweep only, which cancels the pending runs and keeps the rows written (run the same sweep again
to resume).  A worker that dies loses its run (``lost``): it is not written, so a new sweep on
the table runs it again.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from control.experiments.sweep.design import RunSpec, unique_specs
from control.experiments.sweep.run import run_one
from control.experiments.sweep.table import TableWriter, read_table
from youbot_model.exceptions import OptionError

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
        TableError: the table is not a sweep table.  Exceptions of ``on_row`` and
        ``KeyboardInterrupt`` stop the sweep after the rows already written (the pending
        local runs are cancelled).
    """
    table = Path(table)
    specs = unique_specs(specs)
    done = {r["run_id"] for r in read_table(table, repair=True)}
    todo = [s for s in specs if s.run_id not in done]
    skipped = len(specs) - len(todo)
    if limit is not None:
        todo = todo[:max(int(limit), 0)]
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, int) and workers >= 1):
        raise OptionError(f"workers: expected an integer >= 1, got {workers!r}")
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


def _ignore_sigint() -> None:
    """Worker processes leave Ctrl-C to the sweep, which cancels the pending runs and keeps
    the rows written (a worker hit by SIGINT would print a traceback and break the pool)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_processes(todo: Sequence[RunSpec], workers: int, accept: Callable[[dict], None]) -> int:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    lost = 0
    # "spawn": fresh interpreters, safe whatever threads this process runs (a Dask client, tqdm)
    pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)), initializer=_ignore_sigint,
                               mp_context=multiprocessing.get_context("spawn"))  # fmt: skip
    try:
        futures = [pool.submit(run_one, s) for s in todo]
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception:  # the worker died (BrokenProcessPool): the run stays pending
                lost += 1
                continue
            accept(row)
    finally:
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
