#!/usr/bin/env python3
"""Regenerate (``--write-all``) or verify (``--check``) the shipped URDFs from the xacro source."""

import sys

from youbot_model.description import main

if __name__ == "__main__":
    sys.exit(main())
