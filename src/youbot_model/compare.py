"""Whether two models describe the same robot: the check a *believed* model must pass.

A controller's believed model (its estimate of the robot: ``AdaptiveController(model,
init=believed)``, ``SafeController(controller, believed)``) may differ from the true one in its
inertial parameters, friction and limits, never in its kinematics: the regressor, the hold
torque and the checks are computed on its joints.  Two models are the same robot when they have

- the same joints, in the same order: names, types (Pinocchio's ``shortname()``, e.g.
  ``JointModelRY``), parents;
- the same joint placements ``model.jointPlacements`` (the joint frame in its parent's, at
  q = 0): translations within :data:`PLACEMENT_TOLERANCE` [m], rotations within
  :data:`ANGLE_TOLERANCE` [rad] (the angle of ``R_aᵀ R_b``);
- the same joint axes for the joint types that carry one (``...Unaligned``: the unit axis in the
  joint frame), within :data:`ANGLE_TOLERANCE` [rad] (the angle between the axes).

::

    problem = kinematic_difference(truth, believed)      # None, or the first difference in words
    check_same_robot(truth, believed, "init")            # RobotMismatchError naming it

``youbot_model.perturbed_model(model, ...)`` and ``youbot_model.with_planar_base`` of two models
of the same robot pass; another robot with the same joint count does not.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from youbot_model.exceptions import RobotMismatchError
from youbot_model.models import as_model

__all__ = ["ANGLE_TOLERANCE", "PLACEMENT_TOLERANCE", "believed_parameters", "check_same_robot",
           "kinematic_difference"]  # fmt: skip

#: Largest difference [m] of two joint placements' translations on the same robot.
PLACEMENT_TOLERANCE = 1e-6
#: Largest angle [rad] between two joint placements' rotations, or two joint axes, on the same robot.
ANGLE_TOLERANCE = 1e-6


def _vec(x: np.ndarray) -> str:
    return np.array2string(np.asarray(x, dtype=np.float64), precision=9)


def _axis(model: pin.Model, j: int) -> np.ndarray | None:
    """The unit axis (joint frame) of joint ``j`` when its type carries one, else None."""
    joint = model.joints[j]
    extract = getattr(joint, "extract", None)
    concrete = extract() if callable(extract) else joint
    axis = getattr(concrete, "axis", None)
    return None if axis is None else np.asarray(axis, dtype=np.float64).reshape(-1)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    """The angle [rad] between two rotation matrices (a, b (3, 3)), or two vectors (a, b (3,))."""
    if a.ndim == 2:
        return float(np.linalg.norm(pin.log3(a.T @ b)))
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if not (na > 0 and nb > 0):
        return 0.0 if na == nb else np.pi
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), float(a @ b)))


def kinematic_difference(model: object, other: object, placement_tolerance: float = PLACEMENT_TOLERANCE,
                         angle_tolerance: float = ANGLE_TOLERANCE) -> str | None:  # fmt: skip
    """The first kinematic difference between two models, in words, or None when they describe
    the same robot (module docstring; inertias, friction and limits are not compared).

    Args:
        model, other: ``pinocchio.Model`` or ``pinocchio.RobotWrapper`` (``model``'s values are
            quoted first).
        placement_tolerance: largest translation difference [m] of a joint placement.
        angle_tolerance: largest rotation angle [rad] of a joint placement or of a joint axis.

    Returns:
        E.g. ``"joint 1: name 'arm_joint_1' vs 'shoulder_pan_joint'"``, or None.
    """
    a, b = as_model(model), as_model(other, "other")
    if a.njoints != b.njoints:
        return f"{a.njoints - 1} joints vs {b.njoints - 1}"
    for j in range(1, a.njoints):
        name = a.names[j]
        where = f"joint {j - 1} ({name!r})"
        if b.names[j] != name:
            return f"joint {j - 1}: name {name!r} vs {b.names[j]!r}"
        ta, tb = a.joints[j].shortname(), b.joints[j].shortname()
        if ta != tb:
            return f"{where}: type {ta} vs {tb}"
        if a.parents[j] != b.parents[j]:
            pa, pb = a.names[a.parents[j]], b.names[b.parents[j]]
            return f"{where}: parent {pa!r} vs {pb!r}"
        Ma, Mb = a.jointPlacements[j], b.jointPlacements[j]
        pa, pb = np.asarray(Ma.translation), np.asarray(Mb.translation)
        if not float(np.linalg.norm(pa - pb)) <= placement_tolerance:
            return (f"{where}: placement translation {_vec(pa)} m vs {_vec(pb)} m "
                    f"(tolerance {placement_tolerance:g} m)")  # fmt: skip
        Ra, Rb = np.asarray(Ma.rotation), np.asarray(Mb.rotation)
        if not _angle(Ra, Rb) <= angle_tolerance:
            return (f"{where}: placement rotation {_vec(pin.rpy.matrixToRpy(Ra))} vs "
                    f"{_vec(pin.rpy.matrixToRpy(Rb))} (roll, pitch, yaw [rad]; tolerance "
                    f"{angle_tolerance:g} rad)")  # fmt: skip
        xa, xb = _axis(a, j), _axis(b, j)
        if xa is not None and xb is not None and not _angle(xa, xb) <= angle_tolerance:
            return f"{where}: axis {_vec(xa)} vs {_vec(xb)} (tolerance {angle_tolerance:g} rad)"
    return None


def check_same_robot(model: object, other: object, name: str = "model",
                     reference: str = "the controller's model") -> None:  # fmt: skip
    """Raise when ``other`` (the argument ``name``) describes another robot than ``model``.

    Args:
        model: the reference ``pinocchio.Model`` or ``RobotWrapper`` (e.g. the controller's).
        other: the model to check (e.g. the believed model).
        name: the argument being checked, for the message.
        reference: what ``model`` is, for the message.

    Raises:
        RobotMismatchError: the first difference of :func:`kinematic_difference` (which joint,
            what differs, ``model``'s value then ``other``'s).
        OptionError: either is not a Model or a RobotWrapper.
    """
    problem = kinematic_difference(model, other)
    if problem is not None:
        raise RobotMismatchError(f"{name}: describes another robot than {reference}: {problem} "
                                 "(a believed model may differ in its inertial parameters, not in "
                                 "its joints or kinematics)")  # fmt: skip


def believed_parameters(model: pin.Model, init: object,
                        names: tuple[str, ...] = ("nominal", "zero")
                        ) -> tuple[pin.Model, np.ndarray]:  # fmt: skip
    """A controller's belief from its ``init`` argument: (the model its gains are designed on,
    the inertial parameters π it starts from: 10 per body, kg, kg·m, kg·m², Pinocchio's order).

    Args:
        model: the controller's model (kinematics, limits).
        init: ``"nominal"`` (``model``'s own parameters), ``"zero"`` (π = 0, gains on ``model``),
            a model (or an object with a ``.model``) of the same robot (:func:`check_same_robot`:
            its inertias may differ), or a vector of ``10 × nbodies`` finite parameters.
        names: the names ``init`` may take (a controller without ``"zero"`` leaves it out).

    Raises:
        UnknownNameError: ``init`` is a name not in ``names``.
        RobotMismatchError: ``init`` is another robot's model.
        ShapeError: another joint count, or a parameter vector of the wrong size or not finite.
    """
    from youbot_model import dynamics
    from youbot_model.exceptions import ShapeError, UnknownNameError

    if isinstance(init, str):
        if init in names and init == "nominal":
            return model, dynamics.parameter_vector(model)
        if init in names and init == "zero":
            return model, np.zeros(dynamics.n_parameters(model))
        raise UnknownNameError("init", init, (*names, "<pinocchio.Model>", "<vector>"))
    if not isinstance(init, pin.Model) and isinstance(getattr(init, "model", None), pin.Model):
        init = as_model(init, "init")  # a RobotWrapper of the believed robot
    if isinstance(init, pin.Model):
        if init.nv != model.nv or init.njoints != model.njoints:
            raise ShapeError(f"init model: expected {model.nv} joints, got {init.nv}")
        check_same_robot(model, init, "init", "the controller's model")  # inertias may differ
        return init, dynamics.parameter_vector(init)
    pi = np.asarray(init, dtype=np.float64)
    n = dynamics.n_parameters(model)
    if pi.shape != (n,) or not np.isfinite(pi).all():
        raise ShapeError(f"init: expected {n} finite parameters (10 per body), got shape {pi.shape}")
    return model, pi.copy()
