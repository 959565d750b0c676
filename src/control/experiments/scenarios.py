"""The thesis' named cases as runnable scenarios (chapter 4): the one registry of what can be run.

Closed loop (a controller on a plant, :func:`control.sim.simulation.simulate`):

=============  =====  =================================================================
name           joints what
=============  =====  =================================================================
circle20       6      base yaw + arm, 20 mm (diameter) circle in 6-D (orientation held),
                      weights at their ideal (nominal) values — thesis Figs. 4-3, 4-4
circle90       6      90 mm circle, faster, weights perturbed — Figs. 4-5, 4-6
line300        5      the object-capture line: 300 mm along −x beside the base, tool down — Fig. 4-9
flatcircle     5      a flat circle beside the base, tool down — Fig. 4-10
frantic        5      joint-space excitation (finite Fourier series), the hardware demo — Fig. 4-16
hold           5      gravity compensation only while a 5 N push moves the arm (hand guiding)
push           6      circle90 with a 5 N push at the tool for 0.3 s (the observer's test)
teach          5      hand-guided gravity compensation recorded, smoothed within the joint
                      limits, replayed by the adaptive controller (:mod:`control.experiments.teach`)
yield          6      circle20 pushed 5 cm by a hand, with and without a yielding goal
                      (admittance on the observer's force, :mod:`control.experiments.yielding`)
=============  =====  =================================================================

Kinematic (joints as ideal double integrators driven by thesis eq. (23),
:mod:`control.experiments.kinematic`):

================  =====  ==============================================================
name              joints what
================  =====  ==============================================================
kinematic-circle  5      the thesis' kinematic demo: a 100 mm circle, tool down — Figs. 4-11..4-15
capture-line      8      the object capture: the base drives on, the tool holds still in the world
freedoms-pose     8      a 6-D pose trajectory, the base joints as extra freedoms
================  =====  ==============================================================

:data:`REGISTRY` holds every scenario, each with its ``kind`` (:data:`CLOSED_LOOP` or
:data:`KINEMATIC`); :data:`SCENARIOS` and :data:`KINEMATIC_SCENARIOS` are its two parts.
``run_scenario("frantic", plant="mujoco", controller="adaptive", perturb=0.5)`` builds the model,
the plant, the controller and the reference, runs the simulation and returns the
:class:`~control.sim.simulation.SimResult` with the scenario's metrics; with ``out=DIR`` it also
writes ``DIR/log.npz`` and ``DIR/result.json``.  A kinematic name runs :func:`run_kinematic`
(a :class:`~control.experiments.kinematic.KinematicResult`).

The joint-space scenarios (:data:`ANY_ARM`: ``frantic``, ``hold``) also run on another arm:
``run_scenario("frantic", robot="ur5")`` (a name or URDF of :func:`youbot_model.load_robot`, or a
RobotWrapper), around the middle of its joint ranges, with its tool frame (``tool=``, default
:func:`youbot_model.tool_frame`'s).  The Cartesian and kinematic ones are the youBot's.

The pieces of the scenarios live beside this module and are re-exported here: the references and
start poses in :mod:`control.experiments.setups`, the controllers by name in
:mod:`control.experiments.controllers`, the result files in :mod:`control.experiments.results`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.trajectories import Circle, Line
from control.experiments import kinematic
from control.experiments.belief import belief_controller, check_belief
from control.experiments.controllers import CONTROLLERS, NN_OPTIONS, NOMINAL_COULOMB_WIDTH, make_controller
from control.experiments.kinematic import KinematicResult
from control.experiments.results import save, write_run
from control.experiments.setups import (
    CIRCLE_START_DEG,
    FRANTIC_CENTER_DEG,
    FRANTIC_VMAX,
    MODERATE_CENTER_DEG,
    MODERATE_VMAX,
    HeldJoints,
    Hold,
    Setup,
    arm_pose,
    circle_setup,
    frantic_reference,
    joint_space_start,
    moderate_reference,
    start_on,
    tool_pose,
)
from control.sim.plants import KINDS
from control.sim.simulation import Disturbance, SimConfig, SimResult, simulate
from youbot_model.conventions import TOOL_FRAME
from youbot_model.exceptions import OptionError, UnknownNameError
from youbot_model.perturb import perturbed_model
from youbot_model.robots import YOUBOT

__all__ = [
    "ANY_ARM",
    "CIRCLE_PUSH",
    "CIRCLE_START_DEG",
    "CLOSED_LOOP",
    "CONTROLLERS",
    "FRANTIC_CENTER_DEG",
    "FRANTIC_VMAX",
    "HOLD_PUSH",
    "KINEMATIC",
    "KINEMATIC_SCENARIOS",
    "MODERATE_CENTER_DEG",
    "MODERATE_VMAX",
    "NN_OPTIONS",
    "NOMINAL_COULOMB_WIDTH",
    "REGISTRY",
    "SCENARIOS",
    "TOOL",
    "HeldJoints",
    "Hold",
    "KinematicScenario",
    "Scenario",
    "Setup",
    "arm_pose",
    "circle_setup",
    "frantic_reference",
    "get",
    "make_controller",
    "moderate_reference",
    "run_kinematic",
    "run_scenario",
    "save",
    "start_on",
    "tool_pose",
]

#: The tool frame of every scenario (:data:`youbot_model.conventions.TOOL_FRAME`).
TOOL = TOOL_FRAME
#: The two kinds of scenario: a controller on a plant, or the guidance on ideal double integrators.
CLOSED_LOOP, KINEMATIC = "closed-loop", "kinematic"


@dataclass(frozen=True)
class Scenario:
    """A named closed-loop case: model variant, defaults, and how to build its :class:`Setup`.

    Attributes:
        name, description: the scenario's name and one line on it.
        base: the youBot variant (``"fixed"``, ``"yaw"``, ``"planar"``).
        duration: simulated time [s]; perturb: the controller's parameter error fraction.
        controller: the default controller (:data:`CONTROLLERS`).
        build: the variant's robot → :class:`Setup`.
        bandwidth: ω [rad/s] of the gain design.
        runner: a compound scenario (several runs, one result) runs itself: ``runner(plant=,
            controller=, period=, jitter=, duration=, perturb=, seed=, params=, **sim_options)
            -> SimResult``.
        any_arm: a joint-space case that runs on any arm (``run_scenario(robot=...)``); its
            ``build`` then takes ``tool=`` (the run's tool frame) too.
    """

    name: str
    description: str
    base: str
    duration: float
    perturb: float
    controller: str
    build: Callable[..., Setup] = field(repr=False)
    bandwidth: float = 150.0
    runner: Callable[..., SimResult] | None = field(default=None, repr=False)
    any_arm: bool = False

    @property
    def kind(self) -> str:
        """:data:`CLOSED_LOOP`."""
        return CLOSED_LOOP


@dataclass(frozen=True)
class KinematicScenario:
    """A named kinematic case (:mod:`control.experiments.kinematic`).

    Attributes:
        name, description: the scenario's name and one line on it.
        base: the youBot variant the run loads.
        run: ``run(dt=, revolutions=) -> KinematicResult``; ``dt`` the RK4 step = control period
            [s], ``revolutions`` used by ``kinematic-circle`` only.
    """

    name: str
    description: str
    base: str
    run: Callable[..., KinematicResult] = field(repr=False)

    @property
    def kind(self) -> str:
        """:data:`KINEMATIC`."""
        return KINEMATIC


# ------------------------------------------------------------------------------ setups


def _circle(diameter: float, period: float) -> Callable[[pin.RobotWrapper], Setup]:
    return lambda robot: circle_setup(robot, diameter, period)


def _line300(robot: pin.RobotWrapper) -> Setup:
    model = robot.model
    q0 = ym.pose("capture_start", model)
    T0 = tool_pose(model, q0)
    ref = Line(T0.translation, T0.translation + np.array([-0.3, 0.0, 0.0]), 3.0, R=T0.rotation, t0=0.5)
    return Setup(ref, q0, np.zeros(model.nv), True)


def _flatcircle(robot: pin.RobotWrapper) -> Setup:
    model = robot.model
    q_seed = ym.pose("capture_start", model)
    down = tool_pose(model, q_seed).rotation
    ref = Circle([0.21, 0.25, 0.06], 0.05, 4.0, normal=(0, 0, 1), R=down, ramp=1.0,
                 start_direction=(1, 0, 0))  # fmt: skip
    return Setup(ref, start_on(model, ref, q_seed), np.zeros(model.nv), True)


def _frantic(robot: pin.RobotWrapper, tool: str | None = None) -> Setup:
    ref = frantic_reference(robot.model)
    return Setup(ref, ref.sample(0.0).q, np.zeros(robot.model.nv), False)  # q0: a configuration (nq,)


#: The push of the ``hold`` scenario: 5 N sideways at the tool from 1 s to 1.5 s (world axes).
HOLD_PUSH = Disturbance(1.0, 1.5, wrench=(0.0, 5.0, 0.0, 0.0, 0.0, 0.0), frame=TOOL)
#: the push of the ``push`` scenario: 5 N at the tool for 0.3 s, sideways and down (world axes)
CIRCLE_PUSH = Disturbance(5.0, 5.3, wrench=(0.0, 3.0, -4.0, 0.0, 0.0, 0.0), frame=TOOL)


def _push(robot: pin.RobotWrapper) -> Setup:
    return circle_setup(robot, 0.090, 2.5)._replace(disturbances=(CIRCLE_PUSH,))


def _hold(robot: pin.RobotWrapper, tool: str | None = None) -> Setup:
    model = robot.model
    q0 = joint_space_start(model)
    push = HOLD_PUSH if tool is None or tool == HOLD_PUSH.frame else replace(HOLD_PUSH, frame=tool)

    def drift(result: SimResult) -> dict[str, Any]:
        log = result.log
        t, p = log["t"], log["tool_pos"]
        after = t >= push.t_end + 1.0
        if after.sum() < 2:
            return {}
        speed = np.linalg.norm(np.diff(p[after], axis=0), axis=1) / np.diff(t[after])
        return {
            "push_displacement_m": float(np.linalg.norm(p[after][0] - p[0])),
            "drift_after_release_m_per_s": float(np.mean(speed)),
            "max_speed_after_release_m_per_s": float(np.max(speed)),
        }

    return Setup(Hold(q0, model.nv), q0, np.zeros(model.nv), False, (push,), drift)


def _teach_build(robot: pin.RobotWrapper) -> Setup:
    """``teach``'s start: the arm resting at the teaching pose (the runs: :func:`_teach_run`)."""
    from control.experiments.teach import TEACH_START_DEG

    q0 = arm_pose(robot.model, list(TEACH_START_DEG))
    return Setup(Hold(q0), q0, np.zeros(robot.model.nv), False)


def _teach_run(**options: Any) -> SimResult:
    from control.experiments.teach import run_teach

    return run_teach(**options)


def _yield_build(robot: pin.RobotWrapper) -> Setup:
    """``yield``'s goal without the push (the runs: :func:`_yield_run`)."""
    from control.experiments.yielding import YIELD_CIRCLE

    return circle_setup(robot, *YIELD_CIRCLE)


def _yield_run(**options: Any) -> SimResult:
    from control.experiments.yielding import run_yield

    return run_yield(**options)


def _kinematic_circle(dt: float, revolutions: int) -> KinematicResult:
    return kinematic.kinematic_circle(revolutions=revolutions, dt=dt)


def _capture_line(dt: float, revolutions: int) -> KinematicResult:
    return kinematic.object_capture_line(dt=dt)


def _freedoms_pose(dt: float, revolutions: int) -> KinematicResult:
    return kinematic.freedoms_pose_tracking(dt=dt)


# ------------------------------------------------------------------------------ the registry


_CLOSED_LOOP = (
    Scenario("circle20", "6-joint (yaw + arm) 20 mm circle, orientation held, nominal weights",
             "yaw", 15.0, 0.0, "adaptive", _circle(0.020, 4.0)),
    Scenario("circle90", "6-joint 90 mm circle, faster, perturbed weights",
             "yaw", 15.0, 0.5, "adaptive", _circle(0.090, 2.5)),
    Scenario("line300", "5-joint arm, object-capture line 300 mm along -x, tool down",
             "fixed", 5.0, 0.5, "adaptive", _line300),
    Scenario("flatcircle", "5-joint arm, flat circle beside the base, tool down",
             "fixed", 13.0, 0.5, "adaptive", _flatcircle),
    Scenario("frantic", "5-joint arm, joint-space excitation (the hardware demo)",
             "fixed", 60.0, 0.5, "adaptive", _frantic, any_arm=True),
    Scenario("hold", "gravity compensation only; a 5 N push at the tool for 0.5 s",
             "fixed", 5.0, 0.0, "gravity", _hold, any_arm=True),
    Scenario("push", "circle90 with a 5 N push at the tool for 0.3 s at t = 5 s (observer)",
             "yaw", 8.0, 0.5, "adaptive", _push),
    Scenario("teach", "5-joint arm guided by hand under gravity compensation, recorded, smoothed "
             "within the joint limits, replayed by the adaptive controller",
             "fixed", 10.0, 0.5, "adaptive", _teach_build, runner=_teach_run),
    Scenario("yield", "circle20 pushed 5 cm by a hand at t = 5 s, with and without a goal that yields",
             "yaw", 7.5, 0.0, "adaptive", _yield_build, runner=_yield_run),
)  # fmt: skip

_KINEMATIC = (
    KinematicScenario("kinematic-circle", "5-joint arm, 100 mm circle, tool down (the kinematic demo)",
                      "fixed", _kinematic_circle),
    KinematicScenario("capture-line", "8-joint mobile model, the base drives on while the tool holds still",
                      "planar", _capture_line),
    KinematicScenario("freedoms-pose", "8-joint mobile model, 6-D pose trajectory, base joints as freedoms",
                      "planar", _freedoms_pose),
)  # fmt: skip

#: Every scenario a user can run, by name: the closed-loop ones, then the kinematic ones.
REGISTRY: dict[str, Scenario | KinematicScenario] = {s.name: s for s in (*_CLOSED_LOOP, *_KINEMATIC)}
#: The closed-loop scenarios of :data:`REGISTRY` (kind :data:`CLOSED_LOOP`).
SCENARIOS: dict[str, Scenario] = {s.name: s for s in _CLOSED_LOOP}
#: The kinematic scenarios of :data:`REGISTRY` (kind :data:`KINEMATIC`).
KINEMATIC_SCENARIOS: dict[str, KinematicScenario] = {s.name: s for s in _KINEMATIC}
#: The scenarios that run on any arm (``run_scenario(name, robot=...)``): the joint-space ones.
ANY_ARM: tuple[str, ...] = tuple(s.name for s in _CLOSED_LOOP if s.any_arm)


def get(name: str) -> Any:  # a Scenario or a KinematicScenario (callers know which they asked for)
    """The scenario called ``name`` (any kind: a :class:`Scenario` or a :class:`KinematicScenario`).

    Raises:
        UnknownNameError: no such scenario (the message lists every name of :data:`REGISTRY`).
    """
    if name not in REGISTRY:
        raise UnknownNameError("scenario", name, sorted(REGISTRY))
    return REGISTRY[name]


# ------------------------------------------------------------------------------ running


def run_kinematic(name: str, period: float = 1e-3, revolutions: int = 25,
                  out: str | Path | None = None) -> KinematicResult:  # fmt: skip
    """Run a kinematic scenario (:data:`KINEMATIC_SCENARIOS`).

    Args:
        name: the scenario's name.
        period: the RK4 step = control period [s].
        revolutions: number of revolutions of ``kinematic-circle`` (not used by the others).
        out: directory for ``log.npz`` and ``result.json`` (:func:`write_run`).

    Returns:
        the run's :class:`KinematicResult`, its metric ``scenario`` the registry's name.

    Raises:
        UnknownNameError: not a kinematic scenario.
    """
    sc = KINEMATIC_SCENARIOS.get(name)
    if sc is None:
        raise UnknownNameError("kinematic scenario", name, sorted(KINEMATIC_SCENARIOS))
    res = sc.run(dt=period, revolutions=revolutions)
    result = KinematicResult(res.log, {**res.metrics, "scenario": name})
    if out is not None:
        write_run(out, result.log, result.metrics)
    return result


def run_scenario(
    name: str,
    plant: str = "pinocchio",
    controller: str | None = None,
    period: float = 1e-3,
    jitter: float = 0.0,
    duration: float | None = None,
    perturb: float | None = None,
    seed: int = 0,
    out: str | Path | None = None,
    params: str = "kuka",
    controller_options: dict[str, Any] | None = None,
    observer: bool | None = None,
    rich_friction: bool = False,
    revolutions: int = 25,
    robot: Any = None,  # a robot name, a URDF path, a pinocchio.RobotWrapper or None
    tool: str | None = None,
    belief: str | Path | pin.Model | None = None,
    reference: Any = None,  # a joint reference replacing frantic's (e.g. a TabulatedTrajectory)
    **sim_options: Any,
) -> Any:
    """Build and run a scenario of any kind; see the module docstring.

    A kinematic scenario (:data:`KINEMATIC_SCENARIOS`) is :func:`run_kinematic` with ``period``,
    ``revolutions`` and ``out``; the closed-loop arguments (plant, controller, jitter, duration,
    perturb, seed, params, controller and plant options, observer, sim_options) do not apply to
    it and are not used.

    Args:
        name: scenario name (:data:`REGISTRY`).
        plant: ``"pinocchio"`` or ``"mujoco"``.
        controller: one of :data:`CONTROLLERS` (default: the scenario's).
        period: control period [s]; jitter: its uniform jitter half-width [s].
        duration: simulated time [s] (default: the scenario's).
        perturb: every controller parameter scaled by a seeded factor in [1−p, 1+p]
            (default: the scenario's; 0 = the controller knows the model, friction included).
        seed: seed of the perturbation, jitter and noise.
        out: directory for ``log.npz`` and ``result.json``.
        params: the plant's parameter set (the truth).
        controller_options: extra options of the adaptive controller.
        observer: run the momentum observer and contact detector (:mod:`control.core.observer`) on
            the controller's model estimate and add ``detected``, ``detection_latency_s``,
            ``direction_error_deg``, ``false_alarms`` to the metrics (default: on for ``push``).
        rich_friction: plant friction richer than the controllers' viscous + Coulomb model: the
            Stribeck law on the Pinocchio plant (``PinocchioPlant(friction="stribeck")``, F_s =
            1.5 F_c, v_s = 0.05 rad/s); MuJoCo's friction loss is a true stiction in any case.
        revolutions: ``kinematic-circle``'s number of revolutions (kinematic runs only).
        robot: another arm than the youBot (None or ``"youbot"``: the scenario's youBot
            variant): a name or URDF of :func:`youbot_model.load_robot`, or a RobotWrapper.
            Only the joint-space scenarios (:data:`ANY_ARM`) run on it; ``params`` does not
            apply; the metrics add ``robot`` and ``tool_frame`` (instead of ``base`` and
            ``params``).
        tool: the run's tool frame (the plant's, the logged tool poses, ``hold``'s push);
            default :func:`youbot_model.tool_frame`'s (``gripper_tip`` on the youBot).
        belief: the controller's belief, unperturbed (:mod:`control.experiments.belief`): a
            parameter file (e.g. identified) or a ``pinocchio.Model``; ``params`` stays the
            plant's; the metrics add ``belief``.  Not with ``perturb`` > 0, another robot or
            tool, a kinematic scenario, ``teach`` or ``yield``.
        reference: a joint reference (``sample(t) -> JointSample``, e.g.
            :func:`control.core.trajectories.periodic.load_trajectory`'s table) instead of
            ``frantic``'s excitation; the run starts on it at t = 0.  ``frantic`` only.
        **sim_options: extra :class:`~control.sim.simulation.SimConfig` fields (noise_q, ...).

    Returns:
        a :class:`~control.sim.simulation.SimResult` (closed loop) or a
        :class:`~control.experiments.kinematic.KinematicResult` (kinematic).

    Raises:
        OptionError: ``robot`` with a scenario that is not in :data:`ANY_ARM`, or a ``tool``
            other than ``gripper_tip`` with a youBot scenario that is not.
        UnknownNameError: an unknown scenario, plant, controller, robot or tool frame.
    """
    from control.sim.plants import make_plant

    entry = get(name)
    if reference is not None and name != "frantic":
        raise OptionError(f"a reference (--trajectory) replaces the excitation of frantic; scenario {name!r} "
                          "has its own")  # fmt: skip
    if belief is not None:
        check_belief(name, closed_loop=entry.kind != KINEMATIC, runner=getattr(entry, "runner", None)
                     is not None, robot=robot, tool=tool, perturb=perturb, default_tool=TOOL)  # fmt: skip
    if robot is not None and not (isinstance(robot, str) and robot == YOUBOT):
        return _run_any_arm(entry, robot, tool, plant=plant, controller=controller, period=period,
                            jitter=jitter, duration=duration, perturb=perturb, seed=seed, out=out,
                            controller_options=controller_options, observer=observer,
                            rich_friction=rich_friction, reference=reference, **sim_options)  # fmt: skip
    if tool is not None and tool != TOOL:
        if not getattr(entry, "any_arm", False):
            raise OptionError(f"scenario {name!r} guides the youBot's tool frame {TOOL!r}; --tool applies to "
                              f"the joint-space scenarios ({', '.join(ANY_ARM)})")  # fmt: skip
        return _run_any_arm(entry, ym.load(entry.base, params), tool, plant=plant, controller=controller,
                            period=period, jitter=jitter, duration=duration, perturb=perturb, seed=seed,
                            out=out, controller_options=controller_options, observer=observer,
                            rich_friction=rich_friction, reference=reference, **sim_options)  # fmt: skip
    if entry.kind == KINEMATIC:
        return run_kinematic(name, period=period, revolutions=revolutions, out=out)
    sc: Scenario = entry
    kind = controller or sc.controller
    if plant not in KINDS:
        raise UnknownNameError("plant", plant, KINDS)
    if kind not in CONTROLLERS:
        raise UnknownNameError("controller", kind, CONTROLLERS)
    p = sc.perturb if perturb is None else float(perturb)
    if sc.runner is not None:  # teach, yield: several runs, one result
        result = sc.runner(plant=plant, controller=kind, period=period, jitter=jitter,
                           duration=duration or sc.duration, perturb=p, seed=seed, params=params,
                           **sim_options)  # fmt: skip
        result = SimResult(result.log, {"scenario": name, "plant": plant, "controller": kind, "perturb": p,
                                        "seed": seed, "base": sc.base, "params": params, **result.metrics})
        if out is not None:
            save(result, out, ym.load(sc.base, params))
        return result
    robot = ym.load(sc.base, params)
    setup = _with_reference(sc.build(robot), reference, robot.model)
    if belief is None:
        believed = perturbed_model(robot.model, p, seed) if p > 0 else robot.model
        ctrl = make_controller(kind, robot.model, believed, period, p == 0.0, sc.bandwidth, plant,
                               **(controller_options or {}))  # fmt: skip
    else:  # the belief as given (control.experiments.belief)
        (ctrl, label), p = belief_controller(kind, robot.model, belief, sc.base, period, sc.bandwidth, plant,
                                             controller_options), 0.0  # fmt: skip
    guidance = None
    if setup.cartesian:
        from control.core.guidance import JacobianGuidance

        guidance = JacobianGuidance(robot.model, TOOL)
    config = SimConfig(duration=duration or sc.duration, period=period, jitter=jitter, seed=seed,
                       disturbances=setup.disturbances, **sim_options)  # fmt: skip
    watch = None
    if observer or (observer is None and name == "push"):
        from control.core.observer import ObserverRun

        watch = ObserverRun(ctrl, robot.model, setup.disturbances, period)
    plant_options = {"friction": "stribeck"} if rich_friction and plant == "pinocchio" else {}
    result = simulate(make_plant(plant, robot, **plant_options), ctrl, setup.reference, config,
                      guidance=guidance, q0=setup.q0, dq0=setup.dq0, on_step=watch)  # fmt: skip
    metrics = {"scenario": name, "plant": plant, "controller": kind, "perturb": p, "seed": seed,
               "base": sc.base, "params": params, **result.metrics}  # fmt: skip
    if belief is not None:
        metrics["belief"] = label
    if rich_friction:
        metrics["rich_friction"] = True
    if watch is not None:
        metrics.update(watch.metrics())
        result.log.update(watch.log())
    if setup.extra_metrics is not None:
        metrics.update(setup.extra_metrics(result))
    result = SimResult(result.log, metrics)
    if out is not None:
        save(result, out, robot)
    return result


def _with_reference(setup: Setup, reference: Any, model: pin.Model) -> Setup:
    """``setup`` with its joint reference replaced by ``reference`` (if not None), the run starting on
    it at t = 0.

    Raises:
        OptionError: a reference of another number of joints than ``model``.
    """
    if reference is None:
        return setup
    s = reference.sample(0.0)
    if np.shape(s.q) != (model.nq,) or np.shape(s.dq) != (model.nv,):
        raise OptionError(f"the reference moves {np.size(s.q)} joints; the model {model.name!r} has "
                          f"{model.nq}")  # fmt: skip
    return setup._replace(reference=reference, q0=np.array(s.q, dtype=float), dq0=np.array(s.dq, dtype=float))


def _run_any_arm(entry: Any, robot: str | Path | pin.RobotWrapper, tool: str | None, *, plant: str,
                 controller: str | None, period: float, jitter: float, duration: float | None,
                 perturb: float | None, seed: int, out: str | Path | None,
                 controller_options: dict[str, Any] | None, observer: bool | None, rich_friction: bool,
                 reference: Any = None, **sim_options: Any) -> SimResult:  # fmt: skip
    """:func:`run_scenario` of a joint-space scenario on another arm (or with another tool)."""
    from control.sim.plants import make_plant

    if not getattr(entry, "any_arm", False):
        raise OptionError(f"scenario {entry.name!r} runs on the youBot only; on another robot run a "
                          f"joint-space scenario: {', '.join(ANY_ARM)}")  # fmt: skip
    sc: Scenario = entry
    kind = controller or sc.controller
    if plant not in KINDS:
        raise UnknownNameError("plant", plant, KINDS)
    if kind not in CONTROLLERS:
        raise UnknownNameError("controller", kind, CONTROLLERS)
    rob: Any = robot if not isinstance(robot, (str, Path)) else ym.load_robot(robot, tool=tool)
    tool = ym.tool_frame(rob, tool)
    label = str(getattr(rob, "robot_name", None) or rob.model.name)
    p = sc.perturb if perturb is None else float(perturb)
    setup = _with_reference(sc.build(rob, tool=tool), reference, rob.model)
    believed = perturbed_model(rob.model, p, seed) if p > 0 else rob.model
    ctrl = make_controller(kind, rob.model, believed, period, p == 0.0, sc.bandwidth, plant,
                           **(controller_options or {}))  # fmt: skip
    config = SimConfig(duration=duration or sc.duration, period=period, jitter=jitter, seed=seed,
                       disturbances=setup.disturbances, **sim_options)  # fmt: skip
    watch = None
    if observer:
        from control.core.observer import ObserverRun

        watch = ObserverRun(ctrl, rob.model, setup.disturbances, period, frame=tool)
    plant_options: dict[str, Any] = {"tool_frame": tool}
    if rich_friction and plant == "pinocchio":
        plant_options["friction"] = "stribeck"
    result = simulate(make_plant(plant, rob, **plant_options), ctrl, setup.reference, config,
                      q0=setup.q0, dq0=setup.dq0, on_step=watch)  # fmt: skip
    metrics = {"scenario": sc.name, "plant": plant, "controller": kind, "perturb": p, "seed": seed,
               "robot": label, "tool_frame": tool, **result.metrics}  # fmt: skip
    if rich_friction:
        metrics["rich_friction"] = True
    if watch is not None:
        metrics.update(watch.metrics())
        result.log.update(watch.log())
    if setup.extra_metrics is not None:
        metrics.update(setup.extra_metrics(result))
    result = SimResult(result.log, metrics)
    if out is not None:
        save(result, out, rob)
    return result
