"""Goals that yield: a push felt by the momentum observer moves the desired tool position.

The thesis closes (ch. 5, "Discussion") on a tracking arm that recognises "external disturbances
beyond an arbitrary threshold ... as physical human commands", whose "magnitude and direction
... could, through appropriate logic, guide revision of the desired trajectory".  Here that logic
is an *admittance*: a virtual mass–damper at the tool, driven by the force the observer feels,
whose displacement is added to the Cartesian goal::

    M_a u̇ + D_a u = F̂,    Δẋ = P(q) u,    x_d ← x_d + Δx,  ẋ_d ← ẋ_d + P u,  ẍ_d ← ẍ_d + P u̇

(``Ṗ u`` neglected in the last).

* ``F̂`` [N] (world): :func:`control.core.observer.tool_force` of the contact torque τ̂_c of the
  :class:`~control.core.observer.ContactDetector` while it declares a contact, zero otherwise (and
  zero below a deadband ``F_0``): the arm reacts only to what the detector calls a push, not to
  its own model error.
* ``M_a`` [kg], ``D_a`` [N·s/m]: the virtual mass and damper.  Steadily pushed at F the goal
  moves at F / D_a; without force the velocity decays with ``M_a / D_a`` and the offset stays
  (there is no spring: the goal "stays where it is left").  Integrated once per control period,
  damping implicit (``u⁺ = (u + T F̂ / M_a) / (1 + T D_a / M_a)``, stable for any T).
* ``P(q)`` (3×3): the directions in which the tool *can* move.  The task holds the orientation, so
  the tool can translate along ``J_v N_ω``, the linear Jacobian restricted to the joint motions
  that leave the orientation alone (``N_ω = I − J_ω⁺ J_ω``); ``P = J_c J_cᵀ (J_c J_cᵀ + λ² I)⁻¹``
  with ``J_c = J_v N_ω`` is the damped projector on its range (eigenvalues σ²/(σ² + λ²), λ
  [m]).  Where the arm is far from singular P ≈ I (the six-joint arm: every direction); a
  direction it cannot move in (the five-joint arm's sideways one, which needs joint 1 and so
  turns the tool) gets P ≈ 0 there, and near a singularity the direction fades smoothly instead
  of being cut: an undamped projector would switch it on and off with σ.  Projecting the
  velocity (not the total offset) accumulates the offset only along directions that were
  movable when it was made.

Direction of the displacement: the offset is ``Δx = Σ_k T P_k u_k`` and each ``u_k`` is a
positive combination of past forces (the impulse response of the mass–damper,
``e^{−(t−s) D_a/M_a} / M_a``, is positive), so ``u_k`` lies in the cone spanned by the F̂'s; a
symmetric P with eigenvalues in ``[p_min, p_max]`` turns a vector by at most
``acos(2 √(p_min p_max) / (p_min + p_max))`` (Kantorovich).  Hence the angle between Δx and a
direction d is at most ``max_t ∠(F̂(t), d) + max_k θ_P(q_k)`` (:meth:`YieldingGoal.angle_bound`).

:class:`YieldingGoal` wraps any Cartesian reference (``sample(t)`` returns the revised
:class:`~control.core.trajectories.CartesianSample`) and is the simulation's ``on_step`` hook (it runs
the :class:`~control.core.observer.ObserverRun` given to it, then the admittance).  :func:`run_yield`
is the ``yield`` scenario (:mod:`control.experiments.scenarios`): the same push by a
:class:`~control.sim.hand.VirtualHand`, once with the goal yielding and once without.  Units: SI;
every vector in the world frame.

Argument checks (every public constructor and function): a mass, damping, deadband, λ, time or
seed that is not a number or out of its range raises
:class:`~youbot_model.exceptions.OptionError` naming it, its unit and the value; a vector or
matrix of the wrong shape :class:`~youbot_model.exceptions.ShapeError`, a NaN or infinite one
:class:`~youbot_model.exceptions.NonFiniteError`; an unknown frame
:class:`~youbot_model.exceptions.UnknownNameError` (with the valid frames).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from control.core.observer import ObserverRun, tool_force
from control.core.trajectories import CartesianSample
from youbot_model.conventions import TOOL_FRAME
from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError, UnknownNameError
from youbot_model.validation import as_matrix, as_positive, as_seed, as_vector

__all__ = ["Admittance", "YieldingGoal", "movable_directions", "rotation_bound_deg", "run_yield"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: Default admittance: virtual mass [kg], damper [N·s/m], deadband [N]; projector damping [m].
MASS = 0.5
DAMPING = 10.0
DEADBAND = 0.0
LAMBDA = 0.01
#: The controller parameter error a run accepts (that of :func:`youbot_model.perturb.perturbed_model`).
PERTURB_RANGE = (0.0, 0.9)


def _frame_id(model: pin.Model, frame: object) -> int:
    if not isinstance(frame, str) or not model.existFrame(frame):
        raise UnknownNameError("frame", frame, [f.name for f in model.frames])
    return int(model.getFrameId(frame))


def _fraction(x: object, name: str, lo: float, hi: float) -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise OptionError(f"{name}: expected a number in [{lo:g}, {hi:g}], got {x!r}") from None
    if not (math.isfinite(v) and lo <= v <= hi):
        raise OptionError(f"{name}: expected a number in [{lo:g}, {hi:g}], got {x!r}")
    return v


def movable_directions(model: pin.Model, data: pin.Data, q: np.ndarray, frame_id: int,
                       hold_orientation: bool = True, damping: float = LAMBDA) -> np.ndarray:  # fmt: skip
    """The damped projector P (3, 3) [1] on the tool's movable directions at ``q`` [rad]
    (module docstring), world frame; ``damping`` λ [m] > 0 (λ = 0 would be the undamped
    projector, singular where a direction is not movable); without ``hold_orientation`` on the
    range of the whole linear Jacobian J_v.

    Raises:
        ShapeError / NonFiniteError: ``q`` not a finite (nq,) vector; OptionError: ``frame_id``
            not a frame index of ``model``, ``damping`` not a positive number."""
    q = as_vector(q, model.nq, "q", "rad")
    if isinstance(frame_id, bool) or not isinstance(frame_id, (int, np.integer)) \
            or not 0 <= int(frame_id) < len(model.frames):
        raise OptionError(f"frame_id: expected a frame index in [0, {len(model.frames) - 1}], "
                          f"got {frame_id!r}")  # fmt: skip
    damping = as_positive(damping, "damping", "m")
    J = pin.computeFrameJacobian(model, data, q, int(frame_id), _LWA)
    Jv, Jw = J[:3], J[3:]
    if hold_orientation:  # J_v N_ω, N_ω = I − J_ω⁺ J_ω (J_ω⁺ = J_ωᵀ (J_ω J_ωᵀ)⁻¹, regularised at 1e-12)
        Jc = Jv - (Jv @ Jw.T) @ np.linalg.solve(Jw @ Jw.T + 1e-12 * np.eye(3), Jw)
    else:
        Jc = Jv
    A = Jc @ Jc.T
    return np.linalg.solve(A + damping * damping * np.eye(3), A)  # = A (A + λ²I)⁻¹ (they commute)


def rotation_bound_deg(P: np.ndarray) -> float:
    """The largest angle [deg] by which the symmetric PSD ``P`` turns a vector it does not
    annihilate: ``acos(2√(p_min p_max)/(p_min + p_max))`` (Kantorovich) over its non-negligible
    eigenvalues (those > 1e-6 of the largest); 0 for P = 0 (it annihilates every vector).

    Raises:
        ShapeError / NonFiniteError: ``P`` not a finite square matrix; OptionError: ``P`` not
            symmetric positive semi-definite (to 1e-9 of its largest eigenvalue: the bound does
            not hold otherwise)."""
    try:
        P = np.asarray(P, dtype=np.float64)
    except (TypeError, ValueError):
        raise ShapeError(f"P: expected a square matrix, got {P!r}") from None
    if P.ndim != 2 or P.shape[0] != P.shape[1] or P.shape[0] == 0:
        raise ShapeError(f"P: expected a square matrix, got shape {P.shape}")
    if not np.isfinite(P).all():
        raise NonFiniteError(f"P: expected finite values, got {np.array2string(P)}")
    w = np.linalg.eigvalsh(0.5 * (P + P.T))
    scale = float(np.abs(w).max())
    if scale == 0.0:
        return 0.0
    asym = float(np.abs(P - P.T).max())
    if asym > 1e-9 * scale or float(w.min()) < -1e-9 * scale:
        raise OptionError(f"P: expected a symmetric positive semi-definite matrix, got eigenvalues "
                          f"{np.array2string(w)} and asymmetry {asym:.3g}")  # fmt: skip
    w = w[w > 1e-6 * float(w.max())]
    lo, hi = float(w.min()), float(w.max())
    return math.degrees(math.acos(min(1.0, 2.0 * math.sqrt(lo * hi) / (lo + hi))))


class Admittance:
    """The virtual mass–damper at the tool (module docstring).

    Args:
        mass: M_a [kg], > 0.
        damping: D_a [N·s/m], > 0.
        deadband: F_0 [N] ≥ 0: a force estimate smaller than this is taken as zero.

    Raises:
        OptionError: a mass or damping that is not a finite positive number, a deadband that is
            not a finite number ≥ 0.

    Attributes:
        offset: Δx (3,) [m], world; velocity: P u (3,) [m/s]; acceleration: P u̇ (3,) [m/s²].
    """

    def __init__(self, mass: float = MASS, damping: float = DAMPING, deadband: float = DEADBAND):
        self.mass = as_positive(mass, "mass", "kg")
        self.damping = as_positive(damping, "damping", "N·s/m")
        try:
            d = float(deadband)
        except (TypeError, ValueError):
            raise OptionError(f"deadband: expected a force >= 0 [N], got {deadband!r}") from None
        if not (math.isfinite(d) and d >= 0):
            raise OptionError(f"deadband: expected a force >= 0 [N], got {deadband!r}")
        self.deadband = d
        self.reset()

    def reset(self) -> None:
        """Offset, velocity, acceleration and the virtual mass's own velocity u to zero."""
        self.offset, self.velocity, self.acceleration = np.zeros(3), np.zeros(3), np.zeros(3)
        self.u = np.zeros(3)

    def step(self, force: object, projector: np.ndarray, dt: float) -> np.ndarray:
        """Advance by ``dt`` [s] under ``force`` [N] (world); the goal moves by ``projector``
        times the mass's velocity u [m/s] (u itself is not projected: a projected state would
        be projected again at every step, turning it further each time).  Returns the force
        used (zero below the deadband).

        Raises:
            ShapeError / NonFiniteError: ``force`` not a finite (3,) vector, ``projector`` not a
                finite (3, 3) matrix; OptionError: ``dt`` not in (0, 1] s."""
        F = as_vector(force, 3, "force", "N")
        projector = as_matrix(projector, (3, 3), "projector", "1")
        if float(np.linalg.norm(F)) < self.deadband:
            F = np.zeros(3)
        dt = as_positive(dt, "dt", "s", upper=1.0)
        m, d = self.mass, self.damping
        u = (self.u + dt * F / m) / (1.0 + dt * d / m)  # damping implicit
        self.acceleration = projector @ ((u - self.u) / dt)
        self.u = u
        self.velocity = projector @ u
        self.offset = self.offset + dt * self.velocity
        return F


class YieldingGoal:
    """A Cartesian reference whose position yields to pushes (module docstring).

    Args:
        reference: the Cartesian trajectory (``sample(t) -> CartesianSample``, world frame).
        model: the robot model (the tool Jacobian of P and of the force estimate).
        watch: the :class:`~control.core.observer.ObserverRun` that feels the push (called first at
            every step).
        admittance: the :class:`Admittance` (default ``Admittance()``).
        frame: the tool frame.
        enabled: False: run the observer but never move the goal (the stiff comparison run).
        hold_orientation, damping: of :func:`movable_directions` (λ [m]).

    Use it as both the reference and the ``on_step`` hook of :func:`control.sim.simulation.simulate`.

    Raises:
        UnknownNameError: ``frame`` is not a frame of ``model`` (the message lists the valid ones);
        OptionError: a reference without ``sample``, a ``watch`` without a positive ``period``
            [s], an ``admittance`` that is not an :class:`Admittance`, a non-positive ``damping``.
    """

    def __init__(self, reference: Any, model: pin.Model, watch: ObserverRun,
                 admittance: Admittance | None = None, frame: str = TOOL_FRAME, enabled: bool = True,
                 hold_orientation: bool = True, damping: float = LAMBDA):  # fmt: skip
        _frame_id(model, frame)
        if not callable(getattr(reference, "sample", None)):
            raise OptionError(f"reference: expected a Cartesian reference with sample(t), got "
                              f"{type(reference).__name__}")  # fmt: skip
        as_positive(getattr(watch, "period", None), "watch.period", "s")
        if admittance is not None and not isinstance(admittance, Admittance):
            raise OptionError(f"admittance: expected an Admittance, got {type(admittance).__name__}")
        self.reference, self.model, self.watch = reference, model, watch
        self.admittance = admittance if admittance is not None else Admittance()
        self.frame, self.enabled = frame, bool(enabled)
        self.hold_orientation, self.damping = bool(hold_orientation), as_positive(damping, "damping", "m")
        self._data, self._fid = model.createData(), model.getFrameId(frame)
        self._t_prev: float | None = None
        self._rows: list[tuple[float, np.ndarray, np.ndarray, float]] = []

    def sample(self, t: float) -> CartesianSample:
        """The reference's sample at ``t`` [s] with the offset added (position [m], velocity
        [m/s], acceleration [m/s²]; orientation unchanged)."""
        s = self.reference.sample(t)
        a = self.admittance
        return s._replace(p=s.p + a.offset, v=s.v + a.velocity, a=s.a + a.acceleration)

    def __call__(self, t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> None:
        """The ``on_step`` hook: observer and detector, then one admittance step."""
        self.watch(t, q, dq, tau)
        dt = self.watch.period if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        det = self.watch.detector
        F = tool_force(self.model, q, det.contact_torque, self.frame) if det.in_contact else np.zeros(3)
        adm, theta = self.admittance, 0.0
        if self.enabled and (det.in_contact or np.any(adm.u != 0.0)):  # (P only while it matters)
            P = movable_directions(self.model, self._data, q, self._fid, self.hold_orientation, self.damping)
            F = adm.step(F, P, dt)
            theta = rotation_bound_deg(P)
            if float(adm.u @ adm.u) < 1e-24:  # at rest again (|u| < 1e-12 m/s): stop stepping
                adm.u[:] = 0.0
                adm.velocity[:] = 0.0
                adm.acceleration[:] = 0.0
        self._rows.append((t, F, adm.offset.copy(), theta))

    def log(self) -> dict[str, np.ndarray]:
        """``yield_t`` [s], ``yield_force`` (F̂ [N], after the deadband when enabled),
        ``yield_offset`` (Δx [m]) and ``yield_projection_deg`` (θ_P while the virtual mass moves,
        else 0), world frame, one row per period."""
        r = self._rows
        return {"yield_t": np.array([x[0] for x in r]),
                "yield_force": np.array([x[1] for x in r]).reshape(-1, 3),
                "yield_offset": np.array([x[2] for x in r]).reshape(-1, 3),
                "yield_projection_deg": np.array([x[3] for x in r])}  # fmt: skip

    def angle_bound(self, direction: object) -> float:
        """The bound [deg] on the angle between the offset and ``direction`` (module docstring):
        the largest angle of a non-zero F̂ to it plus the largest θ_P while the virtual mass
        moves; NaN without any force.

        Raises:
            ShapeError / NonFiniteError: not a finite (3,) vector; OptionError: a zero vector."""
        d = as_vector(direction, 3, "direction", "1")
        n = float(np.linalg.norm(d))
        if n < 1e-12:
            raise OptionError(f"direction: expected a non-zero vector, got {np.array2string(d)}")
        d = d / n
        worst, theta = -1.0, 0.0
        for _, F, _, th in self._rows:
            n = float(np.linalg.norm(F))
            if n > 0:
                worst = max(worst, math.degrees(math.acos(max(-1.0, min(1.0, float(F @ d) / n)))))
                theta = max(theta, th)
        return worst + theta if worst >= 0 else math.nan

    def force_impulse(self) -> np.ndarray:
        """``Σ F̂_k T_k`` (3,) [N·s], world: the estimated impulse that drove the admittance.

        Once the virtual mass is at rest again (the run outlasts the contact by many
        ``M_a / D_a``), each force sample has moved the mass by the same ``T F̂_k / D_a`` (the
        mass–damper's static gain), so without the projection ``Δx = (Σ F̂_k T) / D_a``
        exactly; with P ≈ I the displacement is parallel to this impulse within θ_P."""
        r = self._rows
        if len(r) < 2:
            return np.zeros(3)
        t = np.array([x[0] for x in r])
        F = np.array([x[1] for x in r])
        return (F[:-1] * np.diff(t)[:, None]).sum(axis=0) + F[-1] * (t[-1] - t[-2])

    def max_projection_rotation_deg(self) -> float:
        """The largest θ_P [deg] while the virtual mass moved (0 if it never did)."""
        return max((x[3] for x in self._rows), default=0.0)


# ------------------------------------------------------------------------ the yield scenario

#: The push of the ``yield`` scenario: from ``YIELD_T_ON`` [s] the hand goes along with the
#: circle's goal and pushes the tool aside from it: it meets the tool moving at ``YIELD_SPEED``
#: [m/s] along ``YIELD_DIRECTION`` (world: sideways and down, the ``push`` scenario's direction)
#: relative to the goal, comes to rest ``YIELD_DISTANCE`` [m] off it (after 3 L / v = 1 s),
#: stays, and lets go at ``YIELD_T_OFF`` [s], relaxing its grip over ``YIELD_RELEASE`` [s];
#: the grip ``YIELD_STIFFNESS`` [N/m], ``YIELD_HAND_DAMPING`` [N·s/m].  Against a goal that does
#: not give way this is a push of about K L = 5 N (the ``push`` scenario's 5 N, at its time).
YIELD_DIRECTION = (0.0, 0.6, 0.8)
#: The tracked circle: diameter [m], period [s] (``circle20``).
YIELD_CIRCLE = (0.020, 4.0)
YIELD_DISTANCE = 0.05
YIELD_SPEED = 0.15
YIELD_STIFFNESS = 100.0
YIELD_HAND_DAMPING = 10.0
YIELD_T_ON = 5.0
YIELD_T_OFF = 6.5
YIELD_RELEASE = 0.3
#: The contact ends when |τ̂_c| falls below this fraction of its peak (the detector's default is
#: 0.3): the goal keeps yielding until the hand's force is nearly gone, so that little is left
#: when the hand lets go (a sudden release of a held force is a change like a push, the other way).
YIELD_CONTACT_RELEASE = 0.1
YIELD_DURATION = 7.5


def _run_one(robot: pin.RobotWrapper, plant: str, enabled: bool, period: float, perturb: float, seed: int,
             duration: float, admittance: Admittance, progress: bool | None, **sim_options: Any
             ) -> tuple[Any, ...]:  # fmt: skip
    """One run of the ``yield`` scenario (goal yielding or not): (result, goal, hand plant, observer
    run, push direction)."""
    from control.core.guidance import JacobianGuidance
    from control.experiments.controllers import make_controller
    from control.experiments.setups import circle_setup
    from control.sim.hand import HandOnPlant, VirtualHand, push_path
    from control.sim.plants import make_plant
    from control.sim.simulation import Disturbance, SimConfig, simulate
    from youbot_model.perturb import perturbed_model

    model = robot.model
    setup = circle_setup(robot, *YIELD_CIRCLE)
    goal, q0 = setup.reference, setup.q0
    d = np.asarray(YIELD_DIRECTION) / np.linalg.norm(YIELD_DIRECTION)
    hand = VirtualHand(push_path(goal, d, YIELD_DISTANCE, YIELD_SPEED, YIELD_T_ON), YIELD_STIFFNESS,
                       YIELD_HAND_DAMPING, YIELD_T_ON, YIELD_T_OFF, YIELD_RELEASE)  # fmt: skip
    believed = perturbed_model(model, perturb, seed) if perturb > 0 else model
    ctrl = make_controller("adaptive", model, believed, period, perturb == 0.0, 150.0, plant)
    # the push window and direction, for the observer's counting rules only (not applied)
    window = Disturbance(YIELD_T_ON, YIELD_T_OFF, wrench=(*d, 0.0, 0.0, 0.0), frame=TOOL_FRAME)
    watch = ObserverRun(ctrl, model, (window,), period, release=YIELD_CONTACT_RELEASE)
    adm = Admittance(admittance.mass, admittance.damping, admittance.deadband)
    yg = YieldingGoal(goal, model, watch, adm, TOOL_FRAME, enabled)
    guided = HandOnPlant(make_plant(plant, robot), hand, TOOL_FRAME)
    config = SimConfig(duration=duration, period=period, seed=seed, progress=progress, **sim_options)
    res = simulate(guided, ctrl, yg, config, guidance=JacobianGuidance(model, TOOL_FRAME), q0=q0, on_step=yg)
    return res, yg, guided, watch, d


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na == 0 or nb == 0:
        return math.nan
    return math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b) / (na * nb)))))


def run_yield(plant: str = "pinocchio", controller: str = "adaptive", period: float = 1e-3,
              jitter: float = 0.0, duration: float | None = None, perturb: float = 0.0, seed: int = 0,
              params: str = "kuka", admittance: Admittance | None = None, progress: bool | None = False,
              **sim_options: Any) -> Any:  # fmt: skip
    """The ``yield`` scenario: the six-joint arm (base yaw + arm) tracks ``circle20`` under the
    adaptive controller (weights off by ``perturb``, default 0 as in ``circle20``); the same push
    (:data:`YIELD_DIRECTION` …) comes once with the goal yielding and once without.

    Why a circle, and why this one (measured while choosing):

    * not a held pose: at rest the joints stick (Coulomb friction), and a stuck joint takes part
      of a push on its friction without moving, which no proprioceptive observer can see (on a
      held pose the force estimate was 35° off and the yielding goal went astray).  On a circle
      the joints slide, and their friction is the modelled kinetic one;
    * not ``circle90`` with its perturbed weights: it already needs 95 % of joint 4's 2 N·m, so the
      stiff run saturates under the push, and the adaptation transient widens the detector's band
      until the push's onset goes unseen (detected only 1.2 s after it began);
    * the comparison stays clean: the hand goes along with the goal and pushes the tool aside from
      it, so the two runs differ only by the yielding, and the goal displacement is the
      admittance's own offset Δx.  The push is sideways and up, lifting against gravity: down
      it would add to the wrist's gravity load (86 % of joint 4's effort on this circle).

    Returns:
        a :class:`~control.sim.simulation.SimResult`: the yielding run's log (+ ``hand_*``,
        ``yield_*``, ``observer_*``, and the stiff run's ``stiff_hand_force``, ``stiff_tool_pos``)
        and metrics: the yielding run's (stable, errors, torque ratio ...);

        * ``peak_force_N`` ({"yielding", "stiff"}, of the true hand force [N]), also as
          ``peak_force_yielding_N``, ``peak_force_stiff_N``;
        * ``goal_displacement_m`` (Δx at the end, world [m]), its norm, and its angle [deg] to the
          push direction (``goal_angle_to_push_deg``), to the true hand force's impulse
          (``goal_angle_to_force_deg``) and to the estimated one (``goal_angle_to_force_impulse_deg``;
          ``force_impulse_Ns``, ``force_impulse_angle_to_push_deg``); ``goal_angle_bound_deg``
          (:meth:`YieldingGoal.angle_bound`), ``projection_rotation_max_deg`` (θ_P);
        * ``goal_drift_after_release_m`` (|Δx(end) − Δx(t_off)|), ``position_error_after_release_m``
          (max |p_d − p| after the hand let go, p_d the revised goal), ``hand_force_before_release_N``;
        * the observer's ``detected``, ``detection_latency_s``, ``direction_error_deg``,
          ``false_alarms``, ``contacts`` (yielding run) and ``stiff_*`` of the other run.
    """
    import youbot_model as ym
    from control.sim.simulation import SimResult

    if controller != "adaptive":
        raise OptionError(f"controller: the yield scenario needs 'adaptive' (the observer reads its model "
                          f"estimate), got {controller!r}")  # fmt: skip
    perturb = _fraction(perturb, "perturb", *PERTURB_RANGE)
    seed = as_seed(seed)
    duration = YIELD_DURATION if duration is None else as_positive(duration, "duration", "s")
    if admittance is not None and not isinstance(admittance, Admittance):
        raise OptionError(f"admittance: expected an Admittance, got {type(admittance).__name__}")
    robot = ym.load("yaw", params)
    adm = admittance if admittance is not None else Admittance()
    runs = {}
    for name, enabled in (("yielding", True), ("stiff", False)):
        runs[name] = _run_one(robot, plant, enabled, period, perturb, seed, duration, adm, progress,
                              jitter=jitter, **sim_options)  # fmt: skip
    res, yg, guided, watch, d = runs["yielding"]
    sres, _, sguided, swatch, _ = runs["stiff"]
    hl, shl = guided.log(), sguided.log()
    peak = {k: float(np.linalg.norm(g.log()["hand_force"], axis=1).max())
            for k, g in (("yielding", guided), ("stiff", sguided))}  # fmt: skip
    ylog = yg.log()
    dx = ylog["yield_offset"][-1]
    F_true = hl["hand_force"].sum(axis=0)  # ∝ the mean true force (impulse)
    t = ylog["yield_t"]
    at_off = int(np.searchsorted(t, YIELD_T_OFF))
    log = res.log
    after = log["t"] >= YIELD_T_OFF
    follow = np.linalg.norm(log["tool_pos_d"][after] - log["tool_pos"][after], axis=1)
    wm, sm = watch.metrics(), swatch.metrics()
    drift = float(np.linalg.norm(dx - ylog["yield_offset"][min(at_off, len(t) - 1)]))
    metrics = {**res.metrics, **wm, "peak_force_N": peak, "peak_force_yielding_N": peak["yielding"],
               "peak_force_stiff_N": peak["stiff"], "goal_displacement_m": dx.tolist(),
               "goal_displacement_norm_m": float(np.linalg.norm(dx)), "push_direction": d.tolist(),
               "goal_angle_to_push_deg": _angle_deg(dx, d), "goal_angle_to_force_deg": _angle_deg(dx, F_true),
               "goal_angle_bound_deg": yg.angle_bound(d),
               "force_impulse_Ns": yg.force_impulse().tolist(),
               "force_impulse_angle_to_push_deg": _angle_deg(yg.force_impulse(), d),
               "goal_angle_to_force_impulse_deg": _angle_deg(dx, yg.force_impulse()),
               "projection_rotation_max_deg": yg.max_projection_rotation_deg(),
               "hand_force_before_release_N": float(np.linalg.norm(hl["hand_force"][max(0, at_off - 1 - int(
                   YIELD_RELEASE / period))])),
               "goal_drift_after_release_m": drift,
               "position_error_after_release_m": float(follow.max()) if follow.size else math.nan,
               "admittance_mass_kg": adm.mass, "admittance_damping_Ns_per_m": adm.damping,
               "admittance_deadband_N": adm.deadband, "hand_stiffness_N_per_m": YIELD_STIFFNESS,
               "hand_damping_Ns_per_m": YIELD_HAND_DAMPING, "push_distance_m": YIELD_DISTANCE,
               "stiff_stable": sres.metrics["stable"],
               "stiff_max_torque_ratio": sres.metrics["max_torque_ratio"],
               "stiff_max_position_error_m": sres.metrics["max_position_error_m"],
               "stiff_detected": sm["detected"],
               "stiff_detection_latency_s": sm["detection_latency_s"]}  # fmt: skip
    log = {**log, **hl, **ylog, **watch.log(), "stiff_hand_force": shl["hand_force"],
           "stiff_tool_pos": sres.log["tool_pos"]}  # fmt: skip
    return SimResult(log, metrics)
