"""What every model-taking class accepts: a ``pinocchio.Model`` or a ``pinocchio.RobotWrapper``.

``youbot_model.load()`` returns a ``RobotWrapper`` (model, data, geometry); controllers, plants,
the guidance and the observer work on the kinematic/dynamic ``Model``.  :func:`as_model` is the
one conversion they all call at their boundary, so that ``AdaptiveController(youbot_model.load())``
and ``AdaptiveController(youbot_model.load().model)`` are the same controller.
"""

from __future__ import annotations

import pinocchio as pin

from youbot_model.exceptions import OptionError

__all__ = ["as_model"]


def as_model(robot: object, name: str = "model") -> pin.Model:
    """The ``pinocchio.Model`` of ``robot``.

    Args:
        robot: a ``pinocchio.Model``, or a ``pinocchio.RobotWrapper`` (or any object whose
            ``model`` attribute is a ``pinocchio.Model``, as ``youbot_model.load()`` returns).
        name: the argument's name, for the error message.

    Returns:
        The model itself (not a copy).

    Raises:
        OptionError: ``robot`` is neither.
    """
    if isinstance(robot, pin.Model):
        return robot
    model = getattr(robot, "model", None)
    if isinstance(model, pin.Model):
        return model
    raise OptionError(f"{name} must be a pinocchio.Model or a pinocchio.RobotWrapper "
                      f"(e.g. youbot_model.load()), got {type(robot).__name__}")  # fmt: skip
