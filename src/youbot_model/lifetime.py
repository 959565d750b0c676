"""Child processes that do not outlive their parent.

:func:`die_with_parent` asks the Linux kernel to send a signal to the calling process when its
parent dies (``prctl(PR_SET_PDEATHSIG)``), however the parent ends (SIGKILL included), and
:func:`watch_parent` is the portable fallback: a daemon thread that ends the process when its
parent process id changes (the parent died and the process was re-parented).  A helper process
(a worker of a sweep, the meshcat server of a playback) calls both first thing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

__all__ = ["PR_SET_PDEATHSIG", "die_with_parent", "watch_parent"]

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
