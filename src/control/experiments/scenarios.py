"""The thesis' named cases as runnable scenarios (chapter 4), and the controllers they use.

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

``run_scenario("frantic", plant="mujoco", controller="adaptive", perturb=0.5)`` builds the model,
the plant, the controller and the reference, runs :func:`control.sim.simulation.simulate` and returns
the :class:`~control.sim.simulation.SimResult` with the scenario's metrics; with ``out=DIR`` it also
writes ``DIR/log.npz`` and ``DIR/result.json``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.core.baselines import ComputedTorque, GravityCompensation, PDGravity
from control.core.ik import solve_pose
from control.sim.simulation import Disturbance, SimConfig, SimResult, simulate
from control.core.trajectories import Circle, Excitation, JointSample, Line
from youbot_model.exceptions import OptionError, UnknownNameError
from youbot_model.perturb import perturbed_model

#: The plants' Coulomb laws as a controller "with nominal weights" knows them: the Pinocchio
#: plant smooths the sign as tanh(q̇ / 1e-3 rad/s) (control.sim.plants default); MuJoCo's friction
#: loss is a constraint (true stiction), a sign that a width of 1e-4 rad/s approximates.
NOMINAL_COULOMB_WIDTH = {"pinocchio": 1e-3, "mujoco": 1e-4}

CONTROLLERS = ("adaptive", "adaptive-frozen", "adaptive-nn", "pd-gravity", "computed-torque", "gravity")
#: Options of the learned residual subnet for ``"adaptive-nn"`` (:class:`AdaptiveController`'s
#: ``nn_*`` options; see the README, "Learned residual subnet").
NN_OPTIONS: dict[str, Any] = {"nn_hidden": 20}  # the other nn_* options: AdaptiveOptions' defaults
PLANTS = ("pinocchio", "mujoco")
TOOL = "gripper_tip"


class Setup(NamedTuple):
    """What a scenario needs besides the controller: reference, start state, loads."""

    reference: Any
    q0: np.ndarray
    dq0: np.ndarray
    cartesian: bool
    disturbances: tuple[Disturbance, ...] = ()
    extra_metrics: Callable[[SimResult], dict[str, Any]] | None = None


@dataclass(frozen=True)
class Scenario:
    """A named case: model variant, defaults, and how to build its :class:`Setup`."""

    name: str
    description: str
    base: str
    duration: float
    perturb: float
    controller: str
    build: Callable[[pin.RobotWrapper], Setup] = field(repr=False)
    bandwidth: float = 150.0
    #: a compound scenario (several runs, one result) runs itself: ``runner(plant=, controller=,
    #: period=, duration=, perturb=, seed=, params=, **sim_options) -> SimResult``
    runner: Callable[..., SimResult] | None = field(default=None, repr=False)


# ------------------------------------------------------------------------------ helpers


def _tool(model: pin.Model, q: np.ndarray) -> pin.SE3:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(TOOL)].copy()


def _arm_pose(model: pin.Model, theta_deg: list[float]) -> np.ndarray:
    """Full q with the arm at thesis angles [deg] (base joints zero)."""
    q = pin.neutral(model)
    idx = [model.joints[model.getJointId(n)].idx_q for n in ym.ARM_JOINTS]
    q[idx] = ym.from_thesis(np.radians(theta_deg))
    return q


def _start_on(model: pin.Model, reference: Any, q_seed: np.ndarray) -> np.ndarray:
    s = reference.sample(0.0)
    q, err = solve_pose(model, s.p, s.R, q_seed, TOOL)
    if err > 1e-10:
        raise OptionError(f"the scenario's start pose is not reachable (IK error {err:.2e})")
    return q


#: Thesis-convention arm angles [deg] of the six-joint circles' start: tool pointing forward and
#: down, away from any singularity ("the end-effector points arbitrarily away from any axis").
CIRCLE_START_DEG = [10.0, 30.0, 50.0, 40.0, 20.0]


def _circle(diameter: float, period: float) -> Callable[[pin.RobotWrapper], Setup]:
    def build(robot: pin.RobotWrapper) -> Setup:
        model = robot.model
        q0 = _arm_pose(model, CIRCLE_START_DEG)
        T0 = _tool(model, q0)
        r = diameter / 2
        ref = Circle(T0.translation - np.array([r, 0.0, 0.0]), r, period, normal=(0, 0, 1), R=T0.rotation,
                     ramp=1.0, start_direction=(1, 0, 0))  # fmt: skip
        return Setup(ref, q0, np.zeros(model.nv), True)

    return build


def _line300(robot: pin.RobotWrapper) -> Setup:
    model = robot.model
    q0 = ym.pose("capture_start", model)
    T0 = _tool(model, q0)
    ref = Line(T0.translation, T0.translation + np.array([-0.3, 0.0, 0.0]), 3.0, R=T0.rotation, t0=0.5)
    return Setup(ref, q0, np.zeros(model.nv), True)


def _flatcircle(robot: pin.RobotWrapper) -> Setup:
    model = robot.model
    q_seed = ym.pose("capture_start", model)
    down = _tool(model, q_seed).rotation
    ref = Circle([0.21, 0.25, 0.06], 0.05, 4.0, normal=(0, 0, 1), R=down, ramp=1.0,
                 start_direction=(1, 0, 0))  # fmt: skip
    return Setup(ref, _start_on(model, ref, q_seed), np.zeros(model.nv), True)


#: Thesis-convention arm angles [deg] around which the frantic excitation swings: the wrist
#: near vertical (θ2 + θ3 + θ4 = 20°), so that joint 4's gravity leaves room in its 2 N·m.
FRANTIC_CENTER_DEG = [0.0, 30.0, 50.0, -60.0, 0.0]
#: Velocity bounds [rad/s] of the excitation per arm joint: the URDF's viscous friction
#: (1 N·m·s/rad on joint 4, 0.5 on joint 5) plus 0.5 N·m Coulomb would otherwise exceed the
#: wrist's 2 N·m and 1 N·m effort limits.  With them the true model needs at most ~91 % of
#: joint 4's limit and ≤ 83 % elsewhere.
FRANTIC_VMAX = (1.0, 0.8, 0.8, 0.45, 0.4)


def frantic_reference(model: pin.Model, seed: int = 0) -> Excitation:
    """The excitation of ``frantic``: 5 harmonics of a 10 s period, |q̇| ≤ FRANTIC_VMAX,
    |q̈| ≤ 3 rad/s², 10 % of each range kept free at both ends (bounds analytic), faded in
    from rest over 1 s."""
    q0 = _arm_pose(model, FRANTIC_CENTER_DEG)
    vmax = np.ones(model.nv)
    idx = [model.joints[model.getJointId(n)].idx_v for n in ym.ARM_JOINTS]
    vmax[idx] = FRANTIC_VMAX
    return Excitation(q0, model.lowerPositionLimit, model.upperPositionLimit, vmax=vmax, amax=3.0,
                      period=10.0, harmonics=5, seed=seed, margin=0.1, fade=1.0,
                      fade_mode="warp")  # fmt: skip


#: Thesis-convention arm angles [deg] of the ``moderate`` excitation's centre (the fault matrix's
#: primary task, :mod:`control.experiments.faults`): closer to upright than ``frantic``'s, so that the
#: shoulder's and elbow's gravity leave room for a 0.5 kg payload.
MODERATE_CENTER_DEG = [0.0, 10.0, 50.0, -55.0, 0.0]
#: Velocity bounds [rad/s] of the moderate excitation per arm joint (0: the joint is held at the
#: centre; arm_joint_5's doubled Coulomb friction alone would equal its 1 N·m limit).
MODERATE_VMAX = (0.5, 0.3, 0.3, 0.15, 0.0)


class HeldJoints:
    """A joint reference with some joints held at ``q0`` (zero velocity and acceleration)."""

    def __init__(self, reference: Any, joints: list[int]):
        self.reference, self.joints = reference, list(joints)
        self.q0 = reference.q0.copy()
        self.period = reference.period

    def _hold(self, s: JointSample) -> JointSample:
        q, dq, ddq = s.q.copy(), s.dq.copy(), s.ddq.copy()
        j = self.joints
        q[..., j], dq[..., j], ddq[..., j] = self.q0[j], 0.0, 0.0
        return JointSample(q, dq, ddq)

    def sample(self, t: float) -> JointSample:
        return self._hold(self.reference.sample(t))

    def sample_many(self, times: object) -> JointSample:
        return self._hold(self.reference.sample_many(times))


def moderate_reference(model: pin.Model, seed: int = 0) -> HeldJoints:
    """A slower, smaller ``frantic``: the same 5-harmonic, 10 s excitation around
    :data:`MODERATE_CENTER_DEG` with |q̇| ≤ :data:`MODERATE_VMAX` (≤ 32 % of the URDF's 1.57 rad/s),
    |q̈| ≤ 1 rad/s², arm_joint_5 held (the primary task of :mod:`control.experiments.faults`)."""
    q0 = _arm_pose(model, MODERATE_CENTER_DEG)
    vmax = np.ones(model.nv)
    idx = [model.joints[model.getJointId(n)].idx_v for n in ym.ARM_JOINTS]
    held = [i for i, v in zip(idx, MODERATE_VMAX, strict=True) if v == 0.0]
    vmax[idx] = [v if v > 0 else 1.0 for v in MODERATE_VMAX]
    ref = Excitation(q0, model.lowerPositionLimit, model.upperPositionLimit, vmax=vmax, amax=1.0,
                     period=10.0, harmonics=5, seed=seed, margin=0.1, fade=1.0,
                     fade_mode="warp")  # fmt: skip
    return HeldJoints(ref, held)


def _frantic(robot: pin.RobotWrapper) -> Setup:
    ref = frantic_reference(robot.model)
    return Setup(ref, ref.q0.copy(), np.zeros(robot.model.nv), False)


class _Hold:
    """A constant joint reference (the gravity-compensated arm has no goal)."""

    def __init__(self, q: np.ndarray):
        self.q = q.copy()

    def sample(self, t: float) -> JointSample:
        z = np.zeros_like(self.q)
        return JointSample(self.q.copy(), z, z.copy())


HOLD_PUSH = Disturbance(1.0, 1.5, wrench=(0.0, 5.0, 0.0, 0.0, 0.0, 0.0), frame=TOOL)
#: the push of the ``push`` scenario: 5 N at the tool for 0.3 s, sideways and down (world axes)
CIRCLE_PUSH = Disturbance(5.0, 5.3, wrench=(0.0, 3.0, -4.0, 0.0, 0.0, 0.0), frame=TOOL)


def _push(robot: pin.RobotWrapper) -> Setup:
    return _circle(0.090, 2.5)(robot)._replace(disturbances=(CIRCLE_PUSH,))


def _hold(robot: pin.RobotWrapper) -> Setup:
    model = robot.model
    q0 = _arm_pose(model, FRANTIC_CENTER_DEG)

    def drift(result: SimResult) -> dict[str, Any]:
        log = result.log
        t, p = log["t"], log["tool_pos"]
        after = t >= HOLD_PUSH.t_end + 1.0
        if after.sum() < 2:
            return {}
        speed = np.linalg.norm(np.diff(p[after], axis=0), axis=1) / np.diff(t[after])
        return {
            "push_displacement_m": float(np.linalg.norm(p[after][0] - p[0])),
            "drift_after_release_m_per_s": float(np.mean(speed)),
            "max_speed_after_release_m_per_s": float(np.max(speed)),
        }

    return Setup(_Hold(q0), q0, np.zeros(model.nv), False, (HOLD_PUSH,), drift)


def _teach_build(robot: pin.RobotWrapper) -> Setup:
    """``teach``'s start: the arm resting at the teaching pose (the runs: :func:`_teach_run`)."""
    from control.experiments.teach import TEACH_START_DEG

    q0 = _arm_pose(robot.model, list(TEACH_START_DEG))
    return Setup(_Hold(q0), q0, np.zeros(robot.model.nv), False)


def _teach_run(**options: Any) -> SimResult:
    from control.experiments.teach import run_teach

    return run_teach(**options)


def _yield_build(robot: pin.RobotWrapper) -> Setup:
    """``yield``'s goal without the push (the runs: :func:`_yield_run`)."""
    from control.experiments.yielding import YIELD_CIRCLE

    return _circle(*YIELD_CIRCLE)(robot)


def _yield_run(**options: Any) -> SimResult:
    from control.experiments.yielding import run_yield

    return run_yield(**options)


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("circle20", "6-joint (yaw + arm) 20 mm circle, orientation held, nominal weights",
                 "yaw", 15.0, 0.0, "adaptive", _circle(0.020, 4.0)),
        Scenario("circle90", "6-joint 90 mm circle, faster, perturbed weights",
                 "yaw", 15.0, 0.5, "adaptive", _circle(0.090, 2.5)),
        Scenario("line300", "5-joint arm, object-capture line 300 mm along -x, tool down",
                 "fixed", 5.0, 0.5, "adaptive", _line300),
        Scenario("flatcircle", "5-joint arm, flat circle beside the base, tool down",
                 "fixed", 13.0, 0.5, "adaptive", _flatcircle),
        Scenario("frantic", "5-joint arm, joint-space excitation (the hardware demo)",
                 "fixed", 60.0, 0.5, "adaptive", _frantic),
        Scenario("hold", "gravity compensation only; a 5 N push at the tool for 0.5 s",
                 "fixed", 5.0, 0.0, "gravity", _hold),
        Scenario("push", "circle90 with a 5 N push at the tool for 0.3 s at t = 5 s (observer)",
                 "yaw", 8.0, 0.5, "adaptive", _push),
        Scenario("teach", "5-joint arm guided by hand under gravity compensation, recorded, smoothed "
                 "within the joint limits, replayed by the adaptive controller",
                 "fixed", 10.0, 0.5, "adaptive", _teach_build, runner=_teach_run),
        Scenario("yield", "circle20 pushed 5 cm by a hand at t = 5 s, with and without a goal that yields",
                 "yaw", 7.5, 0.0, "adaptive", _yield_build, runner=_yield_run),
    )
}  # fmt: skip


# --------------------------------------------------------------------------- controllers


def make_controller(kind: str, model: pin.Model, believed: pin.Model, period: float,
                    nominal: bool, bandwidth: float = 150.0, plant: str = "pinocchio",
                    **options: Any):  # fmt: skip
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
        **options: passed to :class:`AdaptiveController`.
    """
    if kind in ("adaptive", "adaptive-frozen", "adaptive-nn"):
        opts = dict(period=period, bandwidth=bandwidth, adapt=kind != "adaptive-frozen",
                    friction_init="nominal" if nominal else "zero")  # fmt: skip
        if nominal:  # the ideal model includes the plant's friction law
            opts["coulomb_width"] = NOMINAL_COULOMB_WIDTH[plant]
        if kind == "adaptive-nn":  # the regressor subnets plus the learned residual subnet
            opts.update(NN_OPTIONS)
        opts.update(options)
        return AdaptiveController(model, init=believed, **opts)
    if kind == "pd-gravity":
        return PDGravity(believed, bandwidth)
    if kind == "computed-torque":
        return ComputedTorque(believed, bandwidth, friction=nominal)
    if kind == "gravity":
        return GravityCompensation(believed)
    raise UnknownNameError("controller", kind, CONTROLLERS)


def get(name: str) -> Scenario:
    """The scenario called ``name``."""
    if name not in SCENARIOS:
        raise UnknownNameError("scenario", name, sorted(SCENARIOS))
    return SCENARIOS[name]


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
    **sim_options: Any,
) -> SimResult:
    """Build and run a scenario; see the module docstring.

    Args:
        name: scenario name.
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
        **sim_options: extra :class:`~control.sim.simulation.SimConfig` fields (noise_q, ...).
    """
    from control.sim.plants import make_plant

    sc = get(name)
    kind = controller or sc.controller
    if plant not in PLANTS:
        raise UnknownNameError("plant", plant, PLANTS)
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
    setup = sc.build(robot)
    believed = perturbed_model(robot.model, p, seed) if p > 0 else robot.model
    ctrl = make_controller(kind, robot.model, believed, period, p == 0.0, sc.bandwidth, plant,
                           **(controller_options or {}))  # fmt: skip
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


def save(result: SimResult, out: str | Path, robot: pin.RobotWrapper) -> None:
    """Write ``out/log.npz`` (arrays + variant metadata) and ``out/result.json`` (metrics)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"joint_names": np.array(list(robot.model.names)[1:]), "base": robot.variant.base,
            "params": robot.variant.params, "gripper": robot.variant.gripper}  # fmt: skip
    np.savez_compressed(out / "log.npz", **result.log, **meta)
    (out / "result.json").write_text(json.dumps(_jsonable(result.metrics), indent=1) + "\n")


def _jsonable(d: dict[str, Any]) -> dict[str, Any]:
    def conv(v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            return str(v)
        if isinstance(v, np.generic):
            return conv(v.item())
        return v

    return {k: conv(v) for k, v in d.items()}
