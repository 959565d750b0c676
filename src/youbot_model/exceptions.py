"""The error hierarchy of the toolkit.

Every error raised for a user's mistake is a :class:`YoubotError`; each subclass carries the
context a user needs to fix the call (what was given, what was expected, the valid names).
Most also derive from the built-in exception of the same meaning (``ValueError``,
``FileNotFoundError``), so ``except ValueError`` in user code keeps working.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Protocol

__all__ = [
    "DescriptionError",
    "LogError",
    "NonFiniteError",
    "OptionError",
    "ParameterError",
    "PortInUseError",
    "RobotMismatchError",
    "SafetyError",
    "SafetyEventLike",
    "ShapeError",
    "UnknownNameError",
    "UnsupportedModelError",
    "YoubotError",
]


class YoubotError(Exception):
    """Base class of every error this toolkit raises on purpose."""


class UnknownNameError(YoubotError, KeyError, ValueError):
    """A name (variant, parameter set, frame, joint, scenario, ...) that is not known.

    Attributes:
        kind: what was being named, e.g. ``"base"`` or ``"frame"``.
        name: the name that was given.
        valid: the names that would have been accepted.
    """

    def __init__(self, kind: str, name: object, valid: Iterable[str]):
        self.kind = kind
        self.name = name
        self.valid = tuple(valid)
        super().__init__(f"unknown {kind} {name!r}; expected one of: {', '.join(self.valid)}")

    def __str__(self) -> str:  # KeyError would otherwise print the repr of the message
        return str(self.args[0])


class DescriptionError(YoubotError):
    """A robot description (URDF or xacro file) that is missing, unreadable or malformed.

    Attributes:
        path: the file concerned.
    """

    def __init__(self, path: object, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class ParameterError(YoubotError, ValueError):
    """A physically invalid or malformed parameter (negative mass, bad inertia, bad limits ...).

    Attributes:
        path: the parameter or description file, if any.
        item: the link or joint concerned, if any.
        problem: what is wrong.
    """

    def __init__(self, problem: str, path: object = None, item: str | None = None):
        self.path = None if path is None else str(path)
        self.item = item
        self.problem = problem
        where = ": ".join(p for p in (self.path, f"'{item}'" if item else None) if p)
        super().__init__(f"{where}: {problem}" if where else problem)


class ShapeError(YoubotError, ValueError):
    """An array argument of the wrong shape."""


class NonFiniteError(YoubotError, ValueError):
    """An array argument holding NaN or infinity."""


class OptionError(YoubotError, ValueError):
    """An option value outside its valid range (a negative period, a zero bandwidth, ...)."""


class RobotMismatchError(OptionError):
    """A model that should describe the same robot as another (a controller's *believed* model)
    but has other joints or kinematics (:mod:`youbot_model.compare`); the message names the first
    difference: which joint, what differs, both values."""


class UnsupportedModelError(YoubotError, ValueError):
    """A Pinocchio model that a product of exponentials of 1-dof joints cannot represent.

    Attributes:
        problem: what is wrong (e.g. a free-flyer, a continuous joint, a branching tree).
        joint: the joint concerned, if any.
    """

    def __init__(self, problem: str, joint: str | None = None):
        self.problem = problem
        self.joint = joint
        super().__init__(f"joint '{joint}': {problem}" if joint else problem)


class LogError(YoubotError, ValueError):
    """A simulation log (``log.npz`` or an in-memory log) that is missing a field, truncated or
    inconsistent.

    Attributes:
        path: the log file, if any.
        field: the field concerned (e.g. ``"q"``), if any.
        problem: what is wrong.
    """

    def __init__(self, problem: str, path: object = None, field: str | None = None):
        self.path = None if path is None else str(path)
        self.field = field
        self.problem = problem
        where = ": ".join(p for p in (self.path, f"field '{field}'" if field else None) if p)
        super().__init__(f"{where}: {problem}" if where else problem)


class PortInUseError(YoubotError, OSError):
    """A TCP port that a server was asked to listen on is already taken.

    Attributes:
        host: the address, e.g. ``"127.0.0.1"``.
        port: the port number.
    """

    def __init__(self, host: str, port: int, hint: str = ""):
        self.host = host
        self.port = port
        super().__init__(f"port {port} on {host} is already in use{'; ' + hint if hint else ''}")

    def __str__(self) -> str:  # OSError would otherwise format (errno, strerror)
        return str(self.args[0])


class SafetyEventLike(Protocol):
    """What :class:`SafetyError` needs of its event: the fields of
    :class:`control.core.safety.SafetyEvent` (a ``NamedTuple``, defined in a higher layer), by name
    and in this order.

    Attributes:
        t: time of the call [s].
        kind: what went wrong (one of ``control.core.safety.KINDS``).
        joint: index of the (first) joint concerned, or None.
        value: the offending number (a joint value [rad, rad/s, N·m], dt [s], a demand ratio).
        detail: what was expected.
    """

    @property
    def t(self) -> float: ...
    @property
    def kind(self) -> str: ...
    @property
    def joint(self) -> int | None: ...
    @property
    def value(self) -> float: ...
    @property
    def detail(self) -> str: ...
    def __iter__(self) -> Iterator[object]: ...


class SafetyError(YoubotError, RuntimeError):
    """A :class:`control.core.safety.SafeController` cannot return a safe torque, so the loop must stop
    (no torque is returned): a bad sample, reference or demand with ``policy="raise"``, a missed
    cycle with ``on_missed="raise"``, or a bad *first* sample under any policy (there is no good
    configuration to hold yet).

    Attributes:
        event: the :class:`control.core.safety.SafetyEvent` (time [s], kind, joint, value, detail).
    """

    def __init__(self, event: SafetyEventLike):
        self.event = event
        t, kind, joint, value, detail = event
        where = "" if joint is None else f", joint {joint}"
        super().__init__(f"safety: {kind} at t = {t:.6g} s{where} (value {value!r}): {detail}")
