#!/usr/bin/env python3
"""Joints, limits, masses and the tool pose at the named poses (= ``youbot info``).

Usage: ``python tools/model_info.py [--base fixed|yaw|planar] [--params kuka|thesis|PATH]``.
"""

from control.apps.cli import run_tool

if __name__ == "__main__":
    run_tool("info")
