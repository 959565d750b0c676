#!/usr/bin/env python3
"""Fault injection: every fault × plant under the SafeController (see :mod:`control.experiments.faults`),
on the primary task (headroom by an a-priori criterion, printed first) and the stress task
(frantic, at the torque limits).

Usage: ``python tools/faults.py [--out DIR] [--matrix primary|stress ...] [--fault NAME ...]
[--plant P ...] [--duration S] [--seed N] [--readme README.md] [--from-json FILE]``.  Writes
``OUT/faults.json``, ``OUT/faults.md`` (both matrices) and ``OUT/events.log`` (every safety event
with its time); ``--readme`` rewrites the section between the README's ``fault-matrix`` markers
(the primary table, the stress summary).  ``--seed`` is an integer >= 0.

Exit status: 0 when the primary matrix meets its criterion and every primary run passes (the
stress matrix is reported only); 1 otherwise — also when nothing was checked (no primary matrix
with runs: ``--matrix stress`` alone, or a ``--from-json`` file whose ``matrices`` is empty), which
one line on stderr says; 2 for a user error (one line on stderr, no traceback): a bad option, an
unreadable file, or a ``--from-json`` file that is not a faults.json (not JSON, not an object, a
missing or ill-typed field — the line names the file and the field).
"""

import sys

from control.experiments.faults import main

if __name__ == "__main__":
    sys.exit(main())
