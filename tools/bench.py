#!/usr/bin/env python3
"""Benchmark of the control loop (= ``youbot bench``): median and p99 per call of the adaptive
control step, regressor, kinematics and plant steps next to the numpy thesis formulas, and the
closed-loop real-time factor of ``frantic``.

Usage: ``python tools/bench.py [--quick] [--json FILE] [--repeat N] [--sim-duration S]
[--base fixed|planar] [--profile N]``.  See :mod:`control.experiments.bench`.
"""

import sys

from control.experiments.bench import main

if __name__ == "__main__":
    sys.exit(main())
