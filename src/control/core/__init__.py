"""control.core: what a user's own control loop imports (layer L1).

Controllers (:mod:`~control.core.adaptive`, :mod:`~control.core.baselines`, the base class
:mod:`~control.core.controller`), their gains and the sampled-loop analysis
(:mod:`~control.core.gains`), references (:mod:`~control.core.trajectories`), Jacobian guidance
(:mod:`~control.core.guidance`) and the loop that runs both (:mod:`~control.core.loop`), the
momentum observer (:mod:`~control.core.observer`), the fail-safe wrapper
(:mod:`~control.core.safety`), what a reference demands and persistent saturation
(:mod:`~control.core.feasibility`, :mod:`~control.core.saturation`), inverse kinematics
(:mod:`~control.core.ik`) and the compiled kernels with their contract
(:mod:`~control.core.fastpath`).  Imports only :mod:`youbot_model`.
"""

from control.core.adaptive import AdaptiveController
from control.core.baselines import ComputedTorque, GravityCompensation, PDGravity
from control.core.controller import StepInfo, TorqueController
from control.core.feasibility import ReferenceCheck, check_reference
from control.core.gains import GainDesign, design_gains
from control.core.guidance import (
    GuidanceResult,
    GuidanceStatus,
    JacobianGuidance,
    TaskWeights,
    UnreachableError,
    UnreachableWarning,
)
from control.core.loop import CartesianLoop
from control.core.observer import ContactDetector, MomentumObserver
from control.core.safety import SafeController
from control.core.saturation import SaturationWarning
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
    "ComputedTorque",
    "ContactDetector",
    "Excitation",
    "GainDesign",
    "GravityCompensation",
    "GuidanceResult",
    "GuidanceStatus",
    "JacobianGuidance",
    "JointSample",
    "Line",
    "MomentumObserver",
    "ObjectCapture",
    "OperatorFilter",
    "PDGravity",
    "ReferenceCheck",
    "SafeController",
    "SaturationWarning",
    "StepInfo",
    "TaskWeights",
    "TorqueController",
    "UnreachableError",
    "UnreachableWarning",
    "check_reference",
    "design_gains",
]
