"""``youbot generate-urdf``: regenerate (``--write-all``) or verify (``--check``) the shipped URDFs
from the xacro sources (:func:`youbot_model.description.generate_urdf`).

Exit status 0 when every shipped URDF was written or is current, 1 when ``--check`` finds a stale
one (its names on stderr), 2 for a user error.
"""

from __future__ import annotations

import argparse
import sys

from youbot_model.description import generate_urdf, shipped_variants, urdf_filename
from youbot_model.params import urdf_dir

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "generate-urdf"
HELP = "regenerate (--write-all) or verify (--check) the shipped URDFs from the xacro sources"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot generate-urdf``."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--write-all", action="store_true", help="regenerate urdf/generated/*.urdf")
    g.add_argument("--check", action="store_true", help="exit 1 if a shipped URDF is stale (the default)")


def run(args: argparse.Namespace) -> int:
    """Write or compare every shipped variant; returns the exit status."""
    stale = []
    for base, params, gripper in shipped_variants():
        text = generate_urdf(base, params, gripper)
        path = urdf_dir() / "generated" / urdf_filename(base, params, gripper)
        if args.write_all:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(f"wrote {path}")
        elif not path.is_file() or path.read_text() != text:
            stale.append(path.name)
    if stale:
        print("stale: " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0
