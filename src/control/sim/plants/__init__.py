"""Plants: the simulated robot a controller drives, Pinocchio or MuJoCo behind one interface.

A plant holds the true state ``(q, q̇)`` and integrates the true dynamics, thesis eq. (24) with
the disturbance as an external torque (thesis eq. 42 solved for ``q̈``)::

    M(q) q̈ = τ + τ_ext − C(q, q̇) q̇ − g(q) − F(q̇)

over one control period with the torque held constant (zero-order hold, as a motor driver does),
in internal substeps.  Two engines:

* :class:`PinocchioPlant` — Pinocchio's ABA with the thesis' friction ``F = d q̇ + f sgn(q̇)``
  (thesis eq. 41), the Coulomb sign smoothed as ``tanh(q̇ / w)``, integrated stably (see the
  class docstring: a second-order step for the rigid body, friction linearly-implicit); or, with
  ``friction="stribeck"``, ``F = d q̇ + (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇ / w)``
  (static peak and Stribeck dip, richer than the controllers' viscous + Coulomb model); or, for
  a robot whose parameter file has the optional friction keys (:mod:`youbot_model.params`), that
  file's law per joint (``friction="params"``, the default then: per-joint F_s, v_s and an
  asymmetry ``δ |tanh(q̇ / w)|``).
* :class:`MuJoCoPlant` — MuJoCo on the *same* URDF: joint damping, constraint-based friction
  loss (stiction), active joint limits (the real end stops), contacts disabled.

Common interface (:class:`Plant`): ``reset(q, dq)``, ``step(tau, dt)``, ``q``, ``dq``, ``t``,
``nv``, ``joint_names``, ``tool_frame``, ``tool_pose()``, ``tool_velocity()``,
``set_external_torque``, ``set_external_wrench``, ``clear_external``, ``add_payload``,
``remove_payload``, ``friction_scale``, ``energy()``, ``true_model``.  Make one with
:func:`make_plant`; any Pinocchio model works (``youbot_model.load_robot("ur5")``), its tool frame
by default :func:`youbot_model.tool_frame`'s (``gripper_tip`` on the youBot, else the model's
last frame).
:class:`PinocchioPlant` also has ``tool_poses(q)``: the tool pose at many configurations at once
(the simulation fills its logs with it after a run instead of querying every period).

Units: SI; ``q`` [rad or m], ``q̇`` [rad/s or m/s], torques [N·m or N]; wrenches ``[f; τ]``
[N, N·m] and tool velocities ``[v; ω]`` [m/s, rad/s] are world-aligned (axes of the world frame,
``base_footprint`` for the youBot), taken at the origin of the named frame.

Friction-free runs: pass ``friction_scale=0.0`` (or set the property).

Modules: :mod:`.base` (:class:`Plant`, the argument checks), :mod:`.friction` (the friction law
of the Pinocchio plant), :mod:`.pinocchio` (:class:`PinocchioPlant`), :mod:`.mujoco`
(:class:`MuJoCoPlant`); every public name is re-exported here.
"""


from __future__ import annotations

from typing import Any

from control.sim.plants.base import MAX_DT, Plant
from control.sim.plants.friction import (
    FRICTION_LAWS,
    STRIBECK_STATIC_RATIO,
    STRIBECK_VELOCITY,
    FrictionLaw,
    joint_law,
)
from control.sim.plants.mujoco import INTEGRATORS, MuJoCoPlant
from control.sim.plants.pinocchio import PinocchioPlant
from youbot_model.exceptions import OptionError, UnknownNameError

__all__ = [
    "FRICTION_LAWS",
    "INTEGRATORS",
    "KINDS",
    "MAX_DT",
    "STRIBECK_STATIC_RATIO",
    "STRIBECK_VELOCITY",
    "FrictionLaw",
    "MuJoCoPlant",
    "PinocchioPlant",
    "Plant",
    "joint_law",
    "make_plant",
]

#: Plant kinds of :func:`make_plant`.
KINDS: tuple[str, ...] = ("pinocchio", "mujoco")


def make_plant(kind: str, robot: object, **options: Any) -> Plant:
    """A plant of ``kind`` (``"pinocchio"`` or ``"mujoco"``) for ``robot``.

    Args:
        kind: see :data:`KINDS`.
        robot: ``youbot_model.load(...)`` (or what the plant's constructor accepts).
        options: passed to :class:`PinocchioPlant` or :class:`MuJoCoPlant`.

    Raises:
        UnknownNameError: unknown kind.
        OptionError: an option the plant does not take.
    """
    classes = {"pinocchio": PinocchioPlant, "mujoco": MuJoCoPlant}
    if kind not in classes:
        raise UnknownNameError("plant", kind, KINDS)
    try:
        return classes[kind](robot, **options)
    except TypeError as exc:
        if "argument" in str(exc):
            raise OptionError(f"{kind} plant: {exc}") from exc
        raise
