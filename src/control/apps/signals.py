"""SIGINT and SIGTERM, handled alike by every ``youbot`` tool.

:func:`interrupt_on_signals` makes the first SIGINT (Ctrl-C) or SIGTERM (``kill PID``) raise
:class:`Interrupted` where the tool is; every later one is ignored while the tool stops (its
``finally`` blocks stop children and delete temporaries undisturbed).  :func:`critical_section`
holds a signal back until a few steps that must happen together are done (starting a pool's
worker processes, swapping an output folder in).  :func:`report_interrupt` is the one line a tool
prints, ``youbot NAME: interrupted (SIGINT)``, and the exit status ``128 + signal number``
(130 for SIGINT, 143 for SIGTERM).

This module imports only the standard library at its top, so that the ``youbot`` entry
(:mod:`control.apps.__main__`) installs the handlers before the heavy imports: a Ctrl-C while
``youbot`` is still importing ends it like any other.
"""

from __future__ import annotations

import contextlib
import signal
import sys
from collections.abc import Iterator
from types import FrameType
from typing import Any

__all__ = ["SIGNALS", "Interrupted", "critical_section", "ignore_signals", "install",
           "interrupt_on_signals", "interrupted_by", "report_interrupt", "signal_number"]  # fmt: skip

#: The signals that stop a tool.
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """A tool got SIGINT or SIGTERM (``signum``); raised where the tool was."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)


def signal_number(exc: BaseException) -> int:
    """The signal behind an interrupt: ``exc.signum`` of an :class:`Interrupted`, SIGINT for a
    plain ``KeyboardInterrupt``."""
    return int(exc.signum) if isinstance(exc, Interrupted) else int(signal.SIGINT)


def ignore_signals() -> None:
    """Ignore SIGINT and SIGTERM from now on (the tool is stopping; main thread only)."""
    with contextlib.suppress(ValueError):  # not the main thread: nothing to change
        for s in SIGNALS:
            signal.signal(s, signal.SIG_IGN)


#: The first signal this process' handlers raised an :class:`Interrupted` for (None: none yet).
_received: list[int] = []


def _raise(signum: int, frame: FrameType | None) -> None:
    ignore_signals()  # the first signal stops the tool; the later ones are ignored
    if not _received:
        _received.append(int(signum))
    raise Interrupted(signum)


def interrupted_by(exc: BaseException) -> int | None:
    """The signal that ``exc`` ended a tool for, or None when ``exc`` is not an interrupt.

    An :class:`Interrupted` or ``KeyboardInterrupt`` names its own.  Any other exception
    (``SystemExit`` aside) after the handlers raised an :class:`Interrupted` is the interrupt as
    well: C code that imports or calls back into Python can turn the :class:`Interrupted` into an
    error of its own (an interrupted import of numpy's C extensions ends in ``ImportError:
    PyCapsule_Import could not import module "datetime"``), and that error must not replace the
    one line of an interrupted tool with a traceback.
    """
    if isinstance(exc, KeyboardInterrupt):
        return signal_number(exc)
    if isinstance(exc, Exception) and _received:
        return _received[0]
    return None


def _redeliver(signum: int) -> None:
    """Deliver ``signum`` to the main thread again in a moment (from a helper thread), with
    :func:`_raise` as its handler once more."""
    import threading
    import time

    main = threading.main_thread().ident
    with contextlib.suppress(ValueError):
        signal.signal(signum, _raise)

    def again() -> None:
        time.sleep(0.01)
        with contextlib.suppress(OSError, ValueError, TypeError):
            signal.pthread_kill(main, signum)  # type: ignore[arg-type]

    threading.Thread(target=again, name="youbot-redeliver-signal", daemon=True).start()


def _unraisable(unraisable: Any) -> None:
    """``sys.unraisablehook``: an :class:`Interrupted` raised where Python cannot propagate it
    (the handler ran inside a weakref or garbage-collector callback, e.g. importlib's module-lock
    callback: "Exception ignored in ...") is delivered again instead of being lost; anything else
    goes to the previous hook."""
    exc = getattr(unraisable, "exc_value", None)
    if isinstance(exc, Interrupted):
        _redeliver(exc.signum)
        return
    _previous_hook(unraisable)


_previous_hook = sys.unraisablehook


def install() -> None:
    """Make SIGINT and SIGTERM raise :class:`Interrupted` for the rest of the process (the
    ``youbot`` entry, first thing; main thread only), and an interrupt raised where Python
    cannot propagate it be delivered again (:func:`_unraisable`)."""
    sys.unraisablehook = _unraisable
    with contextlib.suppress(ValueError):
        for s in SIGNALS:
            signal.signal(s, _raise)


@contextlib.contextmanager
def interrupt_on_signals() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Interrupted` (the first one; the later ones are ignored
    while the block stops); on leaving, the previous handlers come back — except inside the
    ``youbot`` entry's (:func:`install`), where the signals stay ignored once one came: the process
    is ending, and a second interrupt line must not follow the first.

    SIGINT is installed explicitly even when it was ignored: a process started in the
    background by a non-interactive shell inherits SIGINT ignored.  Outside the main thread
    (where handlers cannot be set) this does nothing.
    """
    _received.clear()  # a new command: an earlier interrupt of this process is not its own
    if sys.unraisablehook is not _unraisable:  # an interrupt swallowed by a callback comes again
        global _previous_hook
        _previous_hook, sys.unraisablehook = sys.unraisablehook, _unraisable
    try:
        old = {s: signal.signal(s, _raise) for s in SIGNALS}
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        came = not all(signal.getsignal(s) is _raise for s in SIGNALS)
        for s, h in old.items():
            if h is not None and not (came and h is _raise):
                signal.signal(s, h)


def critical_section() -> contextlib.AbstractContextManager[None]:
    """A block no signal cuts in half: a SIGINT or SIGTERM arriving inside it is recorded and
    delivered at its end (:func:`youbot_model.lifetime.deferred_signals`), so the
    :class:`Interrupted` of :func:`interrupt_on_signals` is raised after the block."""
    from youbot_model.lifetime import deferred_signals

    return deferred_signals()


def report_interrupt(prog: str, exc: BaseException, kept: str = "", ignore: bool = True) -> int:
    """Ignore further signals (unless ``ignore`` is False), print
    ``PROG: interrupted (SIGINT|SIGTERM)[; KEPT]`` as one line on stderr, and return the exit
    status ``128 + signal number``.

    Args:
        prog: the program, e.g. ``"youbot sweep"``.
        exc: the :class:`Interrupted` (or ``KeyboardInterrupt``) caught, or the error it turned
            into (:func:`interrupted_by`).
        kept: what the tool kept, e.g. ``"out/runs.csv holds 12 rows"`` (optional).
        ignore: ignore SIGINT and SIGTERM from now on; False where the handlers are already what
            they must be (:func:`interrupt_on_signals` has left: the caller's, or ignored inside
            the ``youbot`` entry).
    """
    if ignore:
        ignore_signals()
    signum = interrupted_by(exc) or int(signal.SIGINT)
    line = f"{prog}: interrupted ({signal.Signals(signum).name})" + (f"; {kept}" if kept else "")
    with contextlib.suppress(OSError, ValueError):  # a closed stderr: the status still says it
        print(" ".join(line.split()), file=sys.stderr, flush=True)
    return 128 + signum
