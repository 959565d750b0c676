#!/usr/bin/env python3
"""Validate the model: the thesis' PoE / Lagrange formulas against Pinocchio (= ``youbot validate``).

Usage: ``python tools/validate_model.py [--base B] [--params P] [--urdf PATH [--tool F] [--lock J]]
[--states N] [--json FILE]``.  Exit status 0 when every check passes, 1 when one fails, 2 for a
user error.
"""

from control.apps.cli import run_tool

if __name__ == "__main__":
    run_tool("validate")
