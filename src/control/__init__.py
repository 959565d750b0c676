"""control: Jacobian guidance, adaptive and baseline torque control, simulation, playback.

The layers, each importing only those below it:

* :mod:`control.core` — what a user's own loop imports (re-exported here): controllers,
  gains, trajectories, guidance, the Cartesian loop, the observer, the fail-safe wrapper;
* :mod:`control.sim` — the Pinocchio and MuJoCo plants, :func:`~control.sim.simulate`, logs;
* :mod:`control.experiments` and :mod:`control.viz` — named runs; playback and plots;
* :mod:`control.apps` — the ``youbot`` command.

Public names (import from here)::

    from control import AdaptiveController, JacobianGuidance, CartesianLoop, SafeController

The names are loaded on first use (``import control`` alone imports nothing heavy), so that the
``youbot`` command installs its signal handlers before numpy and Pinocchio load.
"""

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from control.core import (
        AdaptiveController,
        CartesianLoop,
        CartesianSample,
        Circle,
        ComputedTorque,
        ContactDetector,
        Excitation,
        GainDesign,
        GravityCompensation,
        GuidanceResult,
        GuidanceStatus,
        JacobianGuidance,
        JointSample,
        Line,
        MomentumObserver,
        ObjectCapture,
        OperatorFilter,
        PDGravity,
        ReferenceCheck,
        SafeController,
        SaturationWarning,
        StepInfo,
        TaskWeights,
        TorqueController,
        UnreachableError,
        UnreachableWarning,
        check_reference,
        design_gains,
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


def __getattr__(name: str) -> Any:
    """The public names of :mod:`control.core`, imported on first use."""
    if name in __all__:
        import control.core

        return getattr(control.core, name)
    raise AttributeError(f"module 'control' has no attribute {name!r}")
