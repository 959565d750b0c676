"""The controller's belief of a run: an identified parameter file, a model, or the plant's own numbers.

A parameter file written by ``youbot identify`` (:func:`youbot_model.identify.write_params`) has
an ``identification:`` section: its ``base_params`` (default ``kuka``) is the parameter set the
identified numbers were fitted against (the arm that was recorded: in simulation the plant's
truth), its ``settings.coulomb_width`` w [rad/s] the width of the smoothed Coulomb sign
tanh(q̇ / w) the friction was fitted with.  Given to ``youbot simulate --params``, such a file is
the controller's *belief*: the plant stays the base parameter set, the controller is built on the
identified model (``init``), with no perturbation, its friction weights starting from the
identified damping and Coulomb coefficients (``friction_init="identified"``) and the file's
Coulomb width.  A plain parameter set (``kuka``, ``thesis``, a file without an
``identification:`` section) keeps its meaning: the plant's parameters.

:func:`split_params` tells the two apart; :func:`resolve_belief` turns a ``belief=`` argument of
:func:`control.experiments.scenarios.run_scenario` (a file or a ``pinocchio.Model``) into the
believed model and the controller options it implies.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import pinocchio as pin

import youbot_model as ym
from youbot_model.exceptions import DescriptionError, OptionError
from youbot_model.params import PARAM_SETS, load_params
from youbot_model.robots import YOUBOT

__all__ = ["Belief", "belief_controller", "check_belief", "identification_section", "resolve_belief",
           "split_params"]


class Belief(NamedTuple):
    """A resolved belief (:func:`resolve_belief`).

    Attributes:
        model: the believed ``pinocchio.Model`` (the controller's ``init``).
        label: what the metrics record as ``belief``: the file's path, or ``"<pinocchio.Model>"``.
        coulomb_width: w [rad/s] of the file's identification (None: the controller's default).
    """

    model: pin.Model
    label: str
    coulomb_width: float | None


def identification_section(params: str | Path) -> dict[str, Any] | None:
    """The ``identification:`` mapping of a parameter file (None for a shipped set or a file
    without one).

    Raises:
        as :func:`youbot_model.params.load_params`; DescriptionError: a section that is not a
        mapping.
    """
    if isinstance(params, str) and params in PARAM_SETS:
        return None
    data = load_params(params)
    section = data.get("identification")
    if section is None:
        return None
    if not isinstance(section, dict):
        raise DescriptionError(params, "identification: expected a mapping")
    return section


def split_params(params: str | Path) -> tuple[str, str | None]:
    """``(the plant's parameter set, the belief's file or None)`` of a ``--params`` value: an
    identified file gives ``(its identification.base_params, the file)``, anything else
    ``(params, None)`` (module docstring).

    Raises:
        as :func:`identification_section`.
    """
    section = identification_section(params)
    if section is None:
        return str(params), None
    base = section.get("base_params", "kuka")
    if not isinstance(base, str) or not base:
        raise DescriptionError(params, f"identification: base_params: expected a parameter set, got {base!r}")
    return base, str(params)


def resolve_belief(belief: str | Path | pin.Model, base: str = "fixed") -> Belief:
    """The believed model of a ``belief=`` argument on the scenario's ``base`` variant.

    Args:
        belief: a parameter file (identified or not; loaded as ``youbot_model.load(base,
            params=belief)``) or a ``pinocchio.Model`` (or an object with one, e.g. a
            RobotWrapper) of the scenario's robot.
        base: the scenario's base variant (``"fixed"``, ``"yaw"``, ``"planar"``).

    Raises:
        OptionError: ``belief`` is neither a file nor a model; as :func:`youbot_model.load`.
    """
    if isinstance(belief, (str, Path)):
        section = identification_section(belief)
        width = None
        if section is not None and isinstance(section.get("settings"), dict):
            w = section["settings"].get("coulomb_width")
            if isinstance(w, (int, float)) and not isinstance(w, bool) and 0.0 < w < float("inf"):
                width = float(w)
        return Belief(ym.load(base, params=belief).model, str(belief), width)
    model = belief if isinstance(belief, pin.Model) else getattr(belief, "model", None)
    if not isinstance(model, pin.Model):
        raise OptionError(f"belief: expected a parameter file or a pinocchio.Model, got "
                          f"{type(belief).__name__}")  # fmt: skip
    return Belief(model, "<pinocchio.Model>", None)


def check_belief(name: str, *, closed_loop: bool, runner: bool, robot: object, tool: str | None,
                 perturb: float | None, default_tool: str) -> None:  # fmt: skip
    """Refuse a belief where it contradicts the run: a kinematic scenario, one of several runs
    (``teach``, ``yield``), another arm or tool, a perturbation (the belief is what it is).

    Raises:
        OptionError: naming the contradiction.
    """
    if perturb is not None and perturb != 0:
        raise OptionError(f"perturb = {perturb:g}: an identified belief is the controller's model as "
                          "identified; it is not perturbed (leave --perturb out)")  # fmt: skip
    if robot is not None and not (isinstance(robot, str) and robot == YOUBOT):
        raise OptionError("a belief of the youBot's parameters does not apply to another robot")
    if tool is not None and tool != default_tool:
        raise OptionError(f"a belief runs the youBot's scenario with its tool {default_tool!r}; "
                          f"--tool {tool} does not apply")  # fmt: skip
    if not closed_loop:
        raise OptionError(f"scenario {name!r} is kinematic: it has no controller to hold a belief")
    if runner:
        raise OptionError(f"scenario {name!r} runs several controllers of its own; a belief applies to "
                          "the single-run closed-loop scenarios")  # fmt: skip


def belief_controller(kind: str, model: pin.Model, belief: str | Path | pin.Model, base: str, period: float,
                      bandwidth: float, plant: str, options: dict[str, Any] | None
                      ) -> tuple[Any, str]:  # fmt: skip
    """The controller ``kind`` (:func:`~control.experiments.controllers.make_controller`) of a run
    whose belief is ``belief`` (:func:`resolve_belief`): unperturbed, its friction
    (``friction_init="identified"``), an identified file's Coulomb width unless ``options`` set
    one; and the belief's label for the metrics."""
    from control.experiments.controllers import make_controller

    b = resolve_belief(belief, base)
    width = {} if b.coulomb_width is None else {"coulomb_width": b.coulomb_width}
    ctrl = make_controller(kind, model, b.model, period, False, bandwidth, plant, identified=True,
                           **{**width, **(options or {})})  # fmt: skip
    return ctrl, b.label
