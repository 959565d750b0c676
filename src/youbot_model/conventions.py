"""Joint names, angle conventions and named poses.

Two conventions for the five arm angles:

* **driver / URDF** (youbot_description, the youBot driver, and every model this package loads):
  zero at the folded end stops, all angles inside the ranges of the URDF limits
  (e.g. 0 … 338° for joint 1).
* **thesis** (the thesis' Table 3-1 and its C++ listings): zero is the *candle* pose (arm straight
  up); joint axes are those of Table 3-1 (joints 1 and 5 about +z, joints 2-4 about +y of the
  platform frame at the candle pose).

``θ = s ⊙ (q − q_candle)`` with offsets ``q_candle`` = (169°, 65°, −146°, 102.5°, 167.5°) and axis
signs ``s`` = (−1, +1, +1, +1, −1): the URDF axes of joints 1 and 5 are −z.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from youbot_model.exceptions import ShapeError, UnknownNameError
from youbot_model.params import ARM_JOINT_NAMES, FINGER_JOINT_NAMES

__all__ = [
    "ARM_JOINTS",
    "BASE_JOINTS",
    "FINGER_JOINTS",
    "POSES",
    "THESIS_OFFSETS",
    "THESIS_SIGNS",
    "TOOL_FRAME",
    "degrees_table",
    "from_thesis",
    "pose",
    "to_thesis",
]

#: Joints of each base variant (``fixed``, ``yaw``, ``planar``), before the arm's.
BASE_JOINTS: dict[str, tuple[str, ...]] = {
    "fixed": (),
    "yaw": ("base_yaw",),
    "planar": ("base_x", "base_y", "base_yaw"),
}
#: The five arm joints, base to wrist.
ARM_JOINTS: tuple[str, ...] = ARM_JOINT_NAMES
#: The two prismatic finger joints [m].
FINGER_JOINTS: tuple[str, ...] = FINGER_JOINT_NAMES
#: The tool frame: the grasp centre on the wrist-roll axis (the same point without the gripper).
TOOL_FRAME = "gripper_tip"

#: Driver angles [rad] of the candle pose = the thesis' zero (thesis ch. 4 C++ listing).
THESIS_OFFSETS = np.radians([169.0, 65.0, -146.0, 102.5, 167.5])
#: Sign of each thesis axis relative to the URDF axis (URDF joints 1 and 5 turn about -z).
THESIS_SIGNS = np.array([-1.0, 1.0, 1.0, 1.0, -1.0])


def to_thesis(q: object) -> np.ndarray:
    """Arm angles, driver/URDF convention [rad] -> thesis convention [rad].

    Args:
        q: five arm angles (or an array whose last axis has length 5), zero at the folded stops.

    Returns:
        θ, zero at the candle pose, with the axis directions of thesis Table 3-1.
    """
    a = _arm(q, "q")
    return THESIS_SIGNS * (a - THESIS_OFFSETS)


def from_thesis(theta: object) -> np.ndarray:
    """Arm angles, thesis convention [rad] -> driver/URDF convention [rad] (inverse of
    :func:`to_thesis`)."""
    a = _arm(theta, "theta")
    return THESIS_OFFSETS + THESIS_SIGNS * a


def _arm(x: object, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != 5:
        raise ShapeError(f"{name}: expected 5 arm angles [rad] on the last axis, got {a.shape}")
    return a


#: Named arm configurations, driver/URDF convention [rad] (five arm angles).
#:
#: * ``folded``: the transport pose just off the end stops (the driver's rest position).
#: * ``candle``: arm straight up, the thesis' kinematic zero.
#: * ``capture_start``: the object-capture start (thesis ch. 4): effector pointing straight
#:   down, 4 cm above the ground level of base_link's frame (z = −0.04 m), beside the platform
#:   (y = 0.25 m) near the arm's foremost reach (x = 0.317 m), all in base_link's frame, with the
#:   kuka parameters; the thesis' 300 mm object-capture line runs from here towards −x.  Found by
#:   least squares on the forward kinematics with θ5 = 0 (tests check the pose it describes).
POSES: dict[str, np.ndarray] = {
    "folded": np.array([0.011, 0.011, -0.016, 0.023, 0.12]),
    "candle": THESIS_OFFSETS.copy(),
    "capture_start": np.array([1.9366829019, 2.2998336257, -1.5790465999, 2.7960514170, 2.9234264971]),
}


def pose(name: str, model: pin.Model | None = None) -> np.ndarray:
    """A named pose as a full configuration vector of ``model``.

    Base joints are zero and kept finger joints closed.  Without a model, the five arm angles.

    Raises:
        UnknownNameError: ``name`` is not in :data:`POSES`.
    """
    if name not in POSES:
        raise UnknownNameError("pose", name, sorted(POSES))
    arm = POSES[name]
    if model is None:
        return arm.copy()
    q = pin.neutral(model)
    for name_j, value in zip(ARM_JOINTS, arm, strict=True):
        if not model.existJointName(name_j):
            raise UnknownNameError("joint", name_j, list(model.names)[1:])
        q[model.joints[model.getJointId(name_j)].idx_q] = value
    return q


def degrees_table() -> str:
    """The two conventions side by side, for documentation (degrees)."""
    rows = ["joint | driver zero | candle (driver) | thesis sign"]
    for i, name in enumerate(ARM_JOINTS):
        rows.append(
            f"{name} | folded stop | {math.degrees(THESIS_OFFSETS[i]):g} | {THESIS_SIGNS[i]:+g}"
        )
    return "\n".join(rows)
