"""control: Jacobian guidance, trajectories, adaptive and baseline torque controllers, simulation.

Public names (import from here)::

    from control import JacobianGuidance, AdaptiveController, CartesianLoop
"""

from control.core.adaptive import AdaptiveController
from control.core.guidance import (
    GuidanceResult,
    GuidanceStatus,
    JacobianGuidance,
    TaskWeights,
    UnreachableError,
    UnreachableWarning,
)
from control.core.loop import CartesianLoop
from control.core.trajectories import (
    CartesianSample,
    Circle,
    Excitation,
    JointSample,
    Line,
    ObjectCapture,
    OperatorFilter,
)

__all__ = [
    "AdaptiveController",
    "CartesianLoop",
    "CartesianSample",
    "Circle",
    "Excitation",
    "GuidanceResult",
    "GuidanceStatus",
    "JacobianGuidance",
    "JointSample",
    "Line",
    "ObjectCapture",
    "OperatorFilter",
    "TaskWeights",
    "UnreachableError",
    "UnreachableWarning",
]
