"""The command-line parser every tool shares: a usage error is one line and exit status 2.

argparse's default prints the whole usage block before the error; a user who mistyped one value
should see one line naming it ("exit status 2 and one clear line on stderr")::

    p = ToolParser(prog="youbot bench", description="...")
    p.add_argument("--repeat", type=positive_int)
    p.add_argument("--seed", type=non_negative_int, default=0)   # "-1", "1.5": one line, exit 2
    try:
        ...
    except USER_ERRORS as exc:          # a bad file, a bad value found later: one line, exit 2
        return report_user_error(p.prog, exc)

The argparse ``type=`` converters of every tool live here, once: :func:`arg_type` builds one
from a conversion and a predicate, and the common ones are named (:data:`positive_int`,
:data:`positive_float`, :data:`non_negative_float`, :data:`port`, :func:`non_negative_int`,
:data:`state_count`).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from typing import Any, TypeVar

from youbot_model.exceptions import YoubotError

__all__ = [
    "MAX_STATES",
    "USER_ERRORS",
    "ToolParser",
    "arg_type",
    "fraction",
    "non_negative_float",
    "non_negative_int",
    "port",
    "positive_float",
    "positive_int",
    "report_user_error",
    "state_count",
]

T = TypeVar("T")

#: What a tool reports as the user's mistake (exit status 2, one line): the toolkit's own errors
#: and the operating system's (a missing file, an output directory that does not exist).
USER_ERRORS = (YoubotError, OSError)


class ToolParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose usage errors print ``PROG: error: MESSAGE`` (one line)
    on stderr and exit with status 2; ``--help`` is unchanged."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def arg_type(convert: Callable[[str], T], ok: Callable[[T], bool], expected: str) -> Callable[[str], T]:
    """An argparse ``type=``: ``convert(text)`` that must satisfy ``ok``, else one clear error.

    Args:
        convert: text → value (``int``, ``float``, ...); a ``ValueError`` or ``TypeError`` is a
            usage error.
        ok: the predicate the converted value must satisfy.
        expected: what a valid value is, for the message (``"a positive number"``).
    """

    def parse(text: str) -> T:
        try:
            v = convert(text)
        except (TypeError, ValueError, OverflowError):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not ok(v):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return v

    parse.__name__ = expected.replace(" ", "_")  # argparse names the type in some messages
    return parse


def _finite(v: Any) -> bool:
    return isinstance(v, float) and math.isfinite(v)


#: A decimal integer > 0 (a count, a number of states).
positive_int = arg_type(int, lambda v: v > 0, "a positive integer")
#: A seed or a count that may be 0: a decimal integer >= 0.  ``"-1"``, ``"1.5"`` or ``"abc"``
#: are usage errors instead of reaching numpy, whose ``default_rng(-1)`` ends in a traceback.
non_negative_int = arg_type(int, lambda v: v >= 0, "an integer >= 0")
#: A TCP port 1..65535.
port = arg_type(int, lambda v: 0 < v < 65536, "a port number 1..65535")
#: A finite number > 0 (a duration [s], a period [s], a speed factor).
positive_float = arg_type(float, lambda v: _finite(v) and v > 0, "a positive number")
#: A finite number >= 0 (a jitter [s], a perturbation fraction).
non_negative_float = arg_type(float, lambda v: _finite(v) and v >= 0, "a number >= 0")
#: A number in [0, 1].
fraction = arg_type(float, lambda v: _finite(v) and 0 <= v <= 1, "a number in [0, 1]")

#: The most random states of a ``--states`` (``youbot validate``, ``youbot identify``'s model
#: checks): the comparison's cost grows linearly with them, and a hundred thousand states already
#: bound every error as tightly as more would (a larger number is a typo that would keep the tool
#: busy for hours).
MAX_STATES = 100_000
#: A number of random states of the model checks: a decimal integer in 1..:data:`MAX_STATES`.
state_count = arg_type(int, lambda v: 0 < v <= MAX_STATES, f"an integer in 1..{MAX_STATES}")


def report_user_error(prog: str, exc: BaseException) -> int:
    """Print ``PROG: error: MESSAGE`` (one line) on stderr for a user's mistake; return 2, the
    exit status of a usage error."""
    print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
    return 2
