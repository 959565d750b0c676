#!/usr/bin/env python3
"""The main demo (= ``youbot demo``, ``make demo``).

Usage: ``python tools/demo.py [--out out/demo] [--plant pinocchio|mujoco] [--duration S]``: runs
the ``circle90`` scenario under adaptive control, prints a summary table and writes
``result.json``, ``log.npz``, ``plots/*.png`` and ``playback.html`` into the output folder.
Exit status 0 when the run is stable, 1 when not, 2 for a user error.
"""

from control.apps.cli import run_tool

if __name__ == "__main__":
    run_tool("demo")
