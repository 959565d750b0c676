#!/usr/bin/env python3
"""Teach and repeat (= ``youbot teach``; see :mod:`control.experiments.teach`).

Usage::

    python tools/teach.py record --out DIR [--plant pinocchio|mujoco] [--duration S] [--period S]
    python tools/teach.py replay LOG --out DIR [--plant pinocchio|mujoco] [--perturb P]
                          [--cutoff HZ] [--knot-spacing S] [--margin RAD] [--amax RAD/S2] [--vmax RAD/S]

``record`` guides the gravity-compensated arm by a virtual hand (spring-damper at the tool) and
writes ``DIR/log.npz`` and ``DIR/result.json``; ``replay`` smooths the ``(t, q)`` of any log into
a trajectory inside the joint position, velocity and acceleration limits, replays it with the
adaptive controller and writes the replay's log and ``result.json`` (replay error, limit margins,
time scale).  ``--period`` is a control period in [1e-5, 0.1] s, ``--seed`` an integer >= 0.
A log with a sample more than 0.1 rad outside its joint's limits (``control.experiments.teach.RECORD_TOLERANCE``:
no pose of the arm) is refused; samples closer than that (end-stop noise) are clipped into the
limits.  Exit status 0 when the run is stable, 1 when not, 2 for a user error (one line on stderr
naming the option, or the log file and its field; no traceback).
"""

import sys

from control.experiments.teach import main

if __name__ == "__main__":
    sys.exit(main())
