"""Child processes that do not outlive their parent.

:func:`die_with_parent` asks the Linux kernel to send a signal to the calling process when its
parent dies (``prctl(PR_SET_PDEATHSIG)``), however the parent ends (SIGKILL included), and
:func:`watch_parent` is the portable fallback: a daemon thread that ends the process when its
parent process id changes (the parent died and the process was re-parented).  A helper process
(a worker of a sweep, the meshcat server of a playback) calls both first thing.

:func:`deferred_signals` is a critical section: a SIGINT or SIGTERM that arrives inside it is
recorded and delivered (to whatever handler was installed) only at its end, so that a few steps
that must happen together (start a child process and register it, swap a folder in) are never
cut in half by the exception a signal handler raises.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from types import FrameType

__all__ = ["DEFERRED_SIGNALS", "PR_SET_PDEATHSIG", "deferred_signals", "die_with_parent", "watch_parent"]

#: The signals :func:`deferred_signals` holds back.
DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)

#: The ``prctl`` option that sets the parent-death signal (linux/prctl.h).
PR_SET_PDEATHSIG = 1


def die_with_parent(sig: int = signal.SIGTERM) -> bool:
    """Have the kernel send ``sig`` to this process when its parent dies (Linux only).

    The signal is tied to the thread of the parent that started this process.  Returns True
    when set, False where ``prctl`` is not available (other systems: use :func:`watch_parent`).
    If the parent is already gone (the parent id is 1 or changed before the call), the caller
    should exit: :func:`watch_parent` does.
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return int(libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def watch_parent(parent: int | None = None, interval: float = 0.5,
                 sig: int = signal.SIGTERM) -> threading.Thread:  # fmt: skip
    """Start a daemon thread that sends ``sig`` to this process once its parent is gone.

    Args:
        parent: the parent's process id (default ``os.getppid()`` now).
        interval: how often the parent id is checked [s].
        sig: the signal sent to this process (its handler, or the default action, ends it).

    Returns:
        The started thread.
    """
    expected = os.getppid() if parent is None else int(parent)

    def watch() -> None:
        while True:
            if os.getppid() != expected:
                os.kill(os.getpid(), sig)
                time.sleep(interval)
                os._exit(128 + int(sig))
            time.sleep(interval)

    thread = threading.Thread(target=watch, name="watch-parent", daemon=True)
    thread.start()
    return thread


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """A critical section: SIGINT and SIGTERM arriving inside it are recorded, and the first one is
    raised again (``signal.raise_signal``) once the handlers in force before it are back.

    Python runs signal handlers in the main thread whichever thread the kernel delivered the
    signal to, so blocking the signals with ``pthread_sigmask`` in the main thread is not enough
    when other threads run; replacing the Python-level handler is.  Nested sections defer to the
    outermost.  Outside the main thread (where handlers cannot be changed) this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    came: list[int] = []

    def record(signum: int, frame: FrameType | None) -> None:
        came.append(signum)

    old = {s: signal.signal(s, record) for s in DEFERRED_SIGNALS}
    try:
        yield
    finally:
        # blocked while the handlers go back one by one: a signal in between would otherwise be
        # recorded after `came` is read, and lost; unblocked, it goes to the restored handler
        # (in this thread; one that another thread takes still runs its Python handler here, in
        # the middle of the restores: then the rest are put back before its exception goes on)
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, DEFERRED_SIGNALS)
        try:
            for s, h in old.items():
                if h is not None:  # None: a handler not set from Python, which cannot be put back
                    signal.signal(s, h)
            first = came[0] if came else None
        finally:
            for s, h in old.items():
                if h is not None and signal.getsignal(s) is record:
                    signal.signal(s, h)
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        if first is not None:
            signal.raise_signal(first)  # the restored handler runs now, in this thread
