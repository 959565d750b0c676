"""control: Jacobian guidance, trajectories, adaptive and baseline torque controllers, simulation.

Public names (import from here)::

    from control import JacobianGuidance, AdaptiveController, simulate, scenarios
"""

from control.guidance import (
    GuidanceResult,
    GuidanceStatus,
    JacobianGuidance,
    TaskWeights,
    UnreachableError,
    UnreachableWarning,
)
from control.trajectories import (
    CartesianSample,
    Circle,
    Excitation,
    JointSample,
    Line,
    ObjectCapture,
    OperatorFilter,
)

__all__ = [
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
