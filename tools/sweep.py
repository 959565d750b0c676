#!/usr/bin/env python3
"""Gain maps: sweep the adaptive controller's gains over a scenario and draw the stability and
final-error maps (see :mod:`control.experiments.sweep`).

Usage: ``python tools/sweep.py [--bandwidth 5:2000:25] [--gains inertia,diagonal]
[--period 0.001,0.0025] [--perturb 0,0.5] [--zeta 1] [--gamma 200] [--kappa 1e-8]
[--scenario frantic] [--plant pinocchio] [--seed 0] [--duration S] [--sample N]
[--workers N | --scheduler tcp://HOST:PORT] [--limit N] [--out DIR] [--table FILE]``.
Rows stream into ``OUT/runs.csv``; the same command again resumes an interrupted sweep.  Exit
status 0 when every run is in the table, 1 when some are pending, 2 for a user error.
"""

import sys

from control.experiments.sweep import main

if __name__ == "__main__":
    sys.exit(main())
