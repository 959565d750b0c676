#!/usr/bin/env python3
"""Run a named scenario (= ``youbot simulate``).

Usage: ``python tools/simulate.py SCENARIO [--plant pinocchio|mujoco] [--controller C]
[--period S] [--jitter S] [--duration S] [--perturb P] [--seed N] [--out DIR]``;
``kinematic-circle --revolutions 25 --out DIR`` for the purely kinematic demo.  Exit status 0
when the run is stable, 1 when not, 2 for a user error.
"""

from control.apps.cli import run_tool

if __name__ == "__main__":
    run_tool("simulate")
