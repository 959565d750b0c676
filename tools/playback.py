#!/usr/bin/env python3
"""Replay a simulation log in meshcat (= ``youbot play``).

Usage: ``python tools/playback.py LOG [--html FILE] [--speed X] [--start S] [--stop S]
[--fps F] [--repeat N] [--port P] [--zmq-url URL]``.  ``LOG`` is a ``log.npz`` (or its folder)
written by ``tools/simulate.py --out DIR`` or ``make demo``.  Without ``--html``: starts a meshcat
server on 127.0.0.1 (``--port``, default the first free from 7000), prints its URL and serves
until Ctrl-C; with ``--zmq-url`` it draws into a running server instead.  With ``--html FILE``:
writes one self-contained page that opens from disk.  Exit status 0, 2 for a user error
(malformed log, port taken, bad option).
"""

from control.apps.cli import run_tool

if __name__ == "__main__":
    run_tool("play")
