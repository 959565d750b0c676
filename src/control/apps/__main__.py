"""``python -m control.apps ARGS`` = ``youbot ARGS``."""

import sys

from control.apps.cli import main

__all__: list[str] = []

if __name__ == "__main__":
    sys.exit(main())
