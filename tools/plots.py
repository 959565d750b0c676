#!/usr/bin/env python3
"""Thesis-style figures of a simulation log (= ``youbot plot``).

Usage: ``python tools/plots.py LOG --out DIR [--format png|svg|pdf ...]``: the tool path against
the desired one (3-D and per axis), the joint error on a log scale, the adaptive weights per
subnet, the torques against their limits and a summary sheet, one file each.  Exit status 0,
2 for a user error (e.g. a malformed log).
"""

from control.apps.cli import run_tool

if __name__ == "__main__":
    run_tool("plot")
