"""The controllers a run can use, by name (:data:`CONTROLLERS`, :func:`make_controller`).

=================  ==================================================================
name               controller
=================  ==================================================================
adaptive           :class:`~control.core.adaptive.AdaptiveController` (the thesis' law)
adaptive-frozen    the same with its weights frozen (no adaptation)
adaptive-nn        the adaptive controller plus the learned residual subnet (:data:`NN_OPTIONS`)
pd-gravity         :class:`~control.core.baselines.PDGravity`
computed-torque    :class:`~control.core.baselines.ComputedTorque`
gravity            :class:`~control.core.baselines.GravityCompensation` (no goal)
thesis-fln         :class:`~control.core.thesis_fln.ThesisFLNController` (the thesis' own
                   functional-link network: four subnets on the arm's basis sets)
=================  ==================================================================
"""

from __future__ import annotations

from typing import Any

import pinocchio as pin

from control.core.adaptive import AdaptiveController
from control.core.baselines import ComputedTorque, GravityCompensation, PDGravity
from control.core.thesis_fln import ThesisFLNController
from youbot_model.exceptions import UnknownNameError

__all__ = ["CONTROLLERS", "NN_OPTIONS", "NOMINAL_COULOMB_WIDTH", "make_controller"]

#: The plants' Coulomb laws as a controller "with nominal weights" knows them: the Pinocchio
#: plant smooths the sign as tanh(q̇ / 1e-3 rad/s) (control.sim.plants default); MuJoCo's friction
#: loss is a constraint (true stiction), a sign that a width of 1e-4 rad/s approximates.
NOMINAL_COULOMB_WIDTH = {"pinocchio": 1e-3, "mujoco": 1e-4}

#: The controller names :func:`make_controller` knows (module docstring).
CONTROLLERS = ("adaptive", "adaptive-frozen", "adaptive-nn", "pd-gravity", "computed-torque", "gravity",
               "thesis-fln")
#: Options of the learned residual subnet for ``"adaptive-nn"`` (:class:`AdaptiveController`'s
#: ``nn_*`` options; see the README, "Learned residual subnet").
NN_OPTIONS: dict[str, Any] = {"nn_hidden": 20}  # the other nn_* options: AdaptiveOptions' defaults


def make_controller(kind: str, model: pin.Model, believed: pin.Model, period: float,
                    nominal: bool, bandwidth: float = 150.0, plant: str = "pinocchio",
                    identified: bool = False, **options: Any):  # fmt: skip
    """A controller by name (see :data:`CONTROLLERS`).

    Args:
        kind: controller name.
        model: the robot's model (kinematics, nominal parameters).
        believed: the model whose parameters the controller starts from / uses.
        period: control period [s] for the gain design.
        nominal: the controller knows the model exactly (also its friction, with the Coulomb
            law of ``plant``: :data:`NOMINAL_COULOMB_WIDTH`).
        bandwidth: ω [rad/s].
        plant: the plant kind the nominal controller knows.
        identified: ``believed`` is an identified model (``youbot simulate --params
            identified.yaml``): the adaptive and FLN controllers start their friction weights
            from its damping and Coulomb coefficients (``friction_init="identified"``; the
            Coulomb width is the caller's, an option), the computed torque uses its friction.
        **options: passed to :class:`AdaptiveController` (``"thesis-fln"``:
            :class:`~control.core.thesis_fln.ThesisFLNController`, whose initial weights are the
            believed model's coefficients).

    Raises:
        UnknownNameError: ``kind`` is not one of :data:`CONTROLLERS`.
    """
    if kind in ("adaptive", "adaptive-frozen", "adaptive-nn"):
        opts = dict(period=period, bandwidth=bandwidth, adapt=kind != "adaptive-frozen",
                    friction_init=_friction_init(nominal, identified))  # fmt: skip
        if nominal:  # the ideal model includes the plant's friction law
            opts["coulomb_width"] = NOMINAL_COULOMB_WIDTH[plant]
        if kind == "adaptive-nn":  # the regressor subnets plus the learned residual subnet
            opts.update(NN_OPTIONS)
        opts.update(options)
        return AdaptiveController(model, init=believed, **opts)
    if kind == "thesis-fln":
        opts = dict(period=period, bandwidth=bandwidth, friction_init=_friction_init(nominal, identified))
        if nominal:
            opts["coulomb_width"] = NOMINAL_COULOMB_WIDTH[plant]
        opts.update(options)
        return ThesisFLNController(model, init=believed, **opts)
    if kind == "pd-gravity":
        return PDGravity(believed, bandwidth)
    if kind == "computed-torque":
        return ComputedTorque(believed, bandwidth, friction=nominal or identified)
    if kind == "gravity":
        return GravityCompensation(believed)
    raise UnknownNameError("controller", kind, CONTROLLERS)


def _friction_init(nominal: bool, identified: bool) -> str:
    return "identified" if identified else "nominal" if nominal else "zero"
