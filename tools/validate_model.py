#!/usr/bin/env python3
"""``python tools/<file>.py ARGS`` runs ``youbot <command> ARGS`` in a checkout (``youbot --help``)."""

from control.apps.__main__ import run_tool

if __name__ == "__main__":
    run_tool(__file__)
