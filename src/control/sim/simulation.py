"""The closed loop: a controller driving a plant at a (jittered) control period, with logs.

::

    result = simulate(plant, controller, reference, duration=10.0, period=1e-3)
    result.metrics["final_joint_error_rad"], result.log["q"]

The reference is either a joint-space trajectory (``.sample(t) -> JointSample``) or a Cartesian
one (``.sample(t) -> CartesianSample``) steered through a :class:`control.core.guidance.JacobianGuidance`
(thesis eqs. 13, 21, 22: the joint error e_θ ≈ J⁺(x_d − x) from the *measured* state, so
``q_d = q + e_θ``).  Each period: measure (noise, quantisation), sample the reference, call
``controller.torque``, apply disturbances and payload events, let the plant integrate over the
period with the torque held, log.  Jitter draws each period uniformly from ``period ± jitter``
(seeded); the controller is told the true elapsed time.

On a model with continuous joints (``nq != nv``) the configurations ``q``, ``q_d`` (the log's
and the controller's) have ``nq`` entries and the errors ``e = q_d ⊖ q`` [rad]
(``pinocchio.difference``: the log's ``e`` and the joint-error metrics) ``nv``; a Cartesian
reference gives ``q_d = q ⊕ e_θ``, and the measurement noise and quantisation act on the joint
angles.

What keeps the loop cheap (the benchmark, ``youbot bench``, measures it): a joint reference
with ``sample_many`` (:class:`~control.core.trajectories.Excitation`) is sampled in blocks of
periods at once when the period has no jitter (the times are then known in advance; the
vectorised and the scalar sampling agree to rounding, ~1e-16); the tool poses of the log
(desired ones by forward kinematics of ``q_d``, and the plant's where it offers
``tool_poses``, as :class:`~control.sim.plants.PinocchioPlant` does) are computed after the run from
the logged configurations, not in the loop; ``wall_time_s`` includes that pass.
"""

from __future__ import annotations

import math
import operator
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from control.core.adaptive import SUBNET_TORQUES
from control.core.controller import check_period
from control.core.saturation import begin_run, end_run
from control.sim.budget import check_log_memory
from youbot_model.budget import MEMORY_BUDGET
from youbot_model.configuration import JointCoordinates
from youbot_model.conventions import TOOL_FRAME
from youbot_model.exceptions import OptionError
from youbot_model.robots import tool_frame as resolve_tool_frame
from youbot_model.validation import as_seed, as_vector

__all__ = ["BLOCK", "MAX_DURATION", "Disturbance", "PayloadEvent", "SimConfig", "SimResult", "simulate"]


@dataclass(frozen=True)
class Disturbance:
    """An external load over a time window [t_start, t_end) [s].

    Exactly one of ``wrench`` ([f; τ] in N, N·m, world-aligned, at ``frame``'s origin) or
    ``torque`` (joint space [N·m]).
    """

    t_start: float
    t_end: float
    wrench: Sequence[float] | None = None
    torque: Sequence[float] | None = None
    frame: str = TOOL_FRAME

    def __post_init__(self) -> None:
        t0, t1 = _time(self.t_start, "t_start"), _time(self.t_end, "t_end")
        if not t1 > t0:
            raise OptionError(f"t_end: expected a time after t_start = {t0!r} s, got {self.t_end!r}")
        if (self.wrench is None) == (self.torque is None):
            raise OptionError("Disturbance: expected exactly one of wrench [N, N·m] or torque [N·m], got "
                              f"wrench={self.wrench!r}, torque={self.torque!r}")  # fmt: skip
        if self.wrench is not None:
            as_vector(self.wrench, 6, "wrench", "N, N·m")
        elif self.torque is not None:  # (exactly one of them: checked above)
            as_vector(self.torque, np.size(self.torque), "torque", "N·m")  # its length: checked by the plant
        if not isinstance(self.frame, str):
            raise OptionError(f"frame: expected a frame name, got {self.frame!r}")

    def active(self, t: float) -> bool:
        return self.t_start <= t < self.t_end


def _time(x: object, name: str) -> float:
    """``x`` as a finite time >= 0 [s], or :class:`OptionError`."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise OptionError(f"{name}: expected a time [s], got {x!r}") from None
    if not (math.isfinite(v) and v >= 0.0):
        raise OptionError(f"{name}: expected a finite time >= 0 [s], got {x!r}")
    return v


@dataclass(frozen=True)
class PayloadEvent:
    """A point mass [kg] attached rigidly at ``frame`` from time ``t`` [s] on (0 removes)."""

    t: float
    mass: float
    frame: str = TOOL_FRAME

    def __post_init__(self) -> None:
        _time(self.t, "t")
        try:
            m = float(self.mass)
        except (TypeError, ValueError):
            raise OptionError(f"mass: expected a mass [kg], got {self.mass!r}") from None
        if not (math.isfinite(m) and m >= 0.0):
            raise OptionError(f"mass: expected a finite mass >= 0 [kg] (0 removes), got {self.mass!r}")
        if not isinstance(self.frame, str):
            raise OptionError(f"frame: expected a frame name, got {self.frame!r}")


#: Longest simulated time [s] a :class:`SimConfig` accepts (one day: more is a units mistake).
MAX_DURATION = 86400.0


@dataclass
class SimConfig:
    """Settings of :func:`simulate` (SI units).

    Attributes:
        duration: simulated time [s].
        period: nominal control period [s].
        jitter: half-width of the uniform period jitter [s] (the thesis' hardware: 2.5 ± 0.5 ms).
        seed: seed of the jitter and noise generator (an integer >= 0).
        noise_q: standard deviation of the position measurement noise [rad].
        noise_dq: standard deviation of the velocity measurement noise [rad/s].
        quantization: encoder resolution [rad] (0: none); positions are rounded to it.
        log_every: keep every n-th period in the log.
        weight_log_every: keep the weights every n-th period (they are large).
        divergence: joint error [rad] beyond which the run is declared unstable and stopped.
        progress: show a progress bar (None: only on a terminal).
        memory_budget: the bound [bytes] on the log's estimated memory, the controller's logged
            weights included (:func:`control.sim.budget.log_bytes`),
            checked by :func:`simulate` before the run (``math.inf``, a tool's ``--force``:
            none; default :data:`youbot_model.budget.MEMORY_BUDGET`, 2 GB: about 48 minutes at
            1 kHz on the youBot).
    """

    duration: float
    period: float = 1e-3
    jitter: float = 0.0
    seed: int = 0
    noise_q: float = 0.0
    noise_dq: float = 0.0
    quantization: float = 0.0
    log_every: int = 1
    weight_log_every: int = 50
    divergence: float = 1.0
    progress: bool | None = None
    disturbances: Sequence[Disturbance] = field(default_factory=tuple)
    payloads: Sequence[PayloadEvent] = field(default_factory=tuple)
    memory_budget: float = MEMORY_BUDGET

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration) and 0 < self.duration <= MAX_DURATION):
            raise OptionError(f"duration: expected a simulated time in (0, {MAX_DURATION:g}] s, "
                              f"got {self.duration!r}")  # fmt: skip
        if not (math.isfinite(self.divergence) and self.divergence > 0):
            raise OptionError(f"divergence: expected a positive joint error [rad], got {self.divergence!r}")
        check_period(self.period)
        if not (0.0 <= self.jitter < self.period):
            raise OptionError(f"jitter: expected 0 <= jitter < period [s], got {self.jitter!r}")
        for name in ("noise_q", "noise_dq", "quantization"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise OptionError(f"{name}: expected a finite value >= 0, got {v!r}")
        as_seed(self.seed)
        for name in ("log_every", "weight_log_every"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 1):
                raise OptionError(f"{name}: expected an integer >= 1, got {getattr(self, name)!r}")


class SimResult(NamedTuple):
    """Log arrays (``.log``, keys below) and metrics (``.metrics``, JSON-ready).

    Log keys: ``t`` [s]; ``q``, ``dq`` (true plant state) [rad, rad/s]; ``q_d``, ``dq_d``,
    ``ddq_d``; ``e`` (q_d − q) [rad]; ``tau`` [N·m]; ``tau_<subnet>`` per subnet [N·m];
    ``tool_pos`` (n, 3) and ``tool_rot`` (n, 3, 3) in the world; ``tool_pos_d``, ``tool_rot_d``
    (desired, Cartesian tasks, else the FK of q_d); ``status`` (guidance flags); ``t_w`` and
    ``weights`` (subsampled); ``effort_limit``; ``joint_names``.
    """

    log: dict[str, Any]
    metrics: dict[str, Any]


def _desired(reference, guidance, t, q, dq, screen=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, int,
                                                                 Any]:
    """(q_d, q̇_d, q̈_d, status, Cartesian sample or None) at time t; ``screen``: a
    :meth:`control.core.safety.SafeController.guided_targets`, which screens the sample first."""
    s = reference.sample(t)
    if guidance is None:
        return s.q, s.dq, s.ddq, 0, None
    if screen is not None:
        return (*screen(guidance, q, dq, s), s)
    g = guidance.update(q, dq, s)
    return guidance.target_configuration(q, g.e_q), g.dq_d, g.ddq_d, int(g.status), s


#: Periods sampled at once by :class:`_Blocks`.
BLOCK = 1024


class _Blocks:
    """A joint reference sampled ``BLOCK`` periods at a time with its ``sample_many``.

    Only for a constant period (no jitter): the loop's times ``t_{k+1} = t_k + period`` are then
    known in advance, and are reproduced here by the same floating-point additions; a time that
    does not match (never expected) is sampled alone.
    """

    def __init__(self, reference: Any, period: float, duration: float):
        self.ref, self.period, self.duration = reference, period, duration
        self.k0 = 0  # the loop index of the block's first period
        self.times: list[float] = []  # the block's times [s] (none yet: the first at() fills it)
        self.Q = self.DQ = self.DDQ = np.empty((0, 0))  # q_d, q̇_d, q̈_d at those times (rows)

    def at(self, k: int, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i = k - self.k0
        if not 0 <= i < len(self.times):
            self._fill(k, t)
            i = 0
        if self.times[i] != t:  # pragma: no cover - the loop's clock is the one reproduced
            s = self.ref.sample(t)
            return s.q, s.dq, s.ddq
        return self.Q[i], self.DQ[i], self.DDQ[i]

    def _fill(self, k: int, t: float) -> None:
        n = max(1, min(BLOCK, math.ceil((self.duration - t) / self.period) + 1))
        times, h = [t], self.period
        for _ in range(n - 1):
            t = t + h
            times.append(t)
        s = self.ref.sample_many(np.array(times))
        self.k0, self.times, self.Q, self.DQ, self.DDQ = k, times, s.q, s.dq, s.ddq


def simulate(
    plant: Any,
    controller: Any,
    reference: Any,
    config: SimConfig,
    guidance: Any = None,
    q0: object = None,
    dq0: object = None,
    on_step: Callable[[float, np.ndarray, np.ndarray, np.ndarray], None] | None = None,
    sensor: Callable[[int, float, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray] | None]
    | None = None,
    actuator: Callable[[int, float, np.ndarray], np.ndarray] | None = None,
) -> SimResult:
    """Run the closed loop.

    Args:
        plant: a :class:`control.sim.plants.Plant`.
        controller: anything with ``torque(q, dq, q_d, dq_d, ddq_d, dt)``.
        reference: joint trajectory, or Cartesian trajectory with ``guidance``.
        config: :class:`SimConfig`.
        guidance: a ``JacobianGuidance`` for Cartesian references (with a
            :class:`~control.core.safety.SafeController`, the sample goes through its
            ``guided_targets``: a bad sample is screened before the guidance sees it).
        q0, dq0: initial plant state [rad, rad/s] ((nq,), (nv,)); default: on the reference at t = 0
            (joint references only; Cartesian ones need q0).
        on_step: called as ``on_step(t, q, dq, tau)`` after every period with the *measured*
            state the controller saw at ``t`` and the torque it commanded (e.g. an observer).
        sensor: fault injection on the measurement (:mod:`control.experiments.faults`): called every period
            as ``sensor(k, t, q_m, dq_m)`` with the period index, its time [s] and the measured
            state [rad, rad/s] (after noise and quantisation); returns the sample the guidance and
            the controller get, ``(q_m, dq_m)`` (possibly corrupted: NaN, out of range), or None:
            the sample is lost — the controller is not called that period, the plant keeps the
            previous command (a driver's hold) and the next call's ``dt`` spans the periods since
            the last call (the first sample cannot be lost: there is no command to hold).
        actuator: fault injection on the command: called every period as ``actuator(k, t, tau)``
            with the commanded torque [N·m]; returns the torque applied to the plant over the
            period (e.g. the previous command: a one-period delay).  The log's ``tau`` is the
            applied torque; ``on_step`` gets the commanded one.

        Without ``sensor`` and ``actuator`` the loop is the plain one (one flag test per period);
        with either, the metrics add ``dropped_samples``.  Persistent saturation: the controller's
        monitor restarts at t = 0 with the run; the metrics add ``saturation_episodes``,
        ``longest_saturation_s`` [s] and ``saturation`` (the episodes; :mod:`control.core.saturation`).

    Returns:
        :class:`SimResult`.

    Raises:
        OptionError: the log's estimated memory (:func:`control.sim.budget.log_bytes`) exceeds
            ``config.memory_budget`` (checked before anything is run or allocated; the message
            gives the estimate and the budget).
    """
    nv, nq = plant.nv, getattr(plant, "nq", plant.nv)
    cfg = config
    n_steps = math.ceil(cfg.duration / (cfg.period - cfg.jitter))
    weights = getattr(controller, "weights_vector", None)  # logged every weight_log_every periods
    check_log_memory(n_steps // cfg.log_every + 2, nv, cfg.duration, cfg.period, cfg.memory_budget,
                     0 if weights is None else int(np.size(weights)), n_steps // cfg.weight_log_every + 1)
    coords = None if nq == nv else JointCoordinates(plant.true_model)  # continuous joints
    diff = None if coords is None else coords.difference
    if q0 is None:
        if guidance is not None:
            raise OptionError("q0: a Cartesian reference needs the initial joint configuration")
        s0 = reference.sample(0.0)
        q0, dq0 = s0.q, s0.dq if dq0 is None else dq0
    q0 = as_vector(q0, nq, "q0", "rad")
    dq0 = np.zeros(nv) if dq0 is None else as_vector(dq0, nv, "dq0", "rad/s")
    plant.reset(q0, dq0)
    rng = np.random.default_rng(config.seed)
    logger = _Logger(n_steps, nv, cfg, controller, plant, coords)
    show = sys.stderr.isatty() if cfg.progress is None else cfg.progress
    bar = _progress(cfg.duration, show)
    vectorised = guidance is None and not cfg.jitter and hasattr(reference, "sample_many")
    blocks = _Blocks(reference, cfg.period, cfg.duration) if vectorised else None
    noisy = bool(cfg.noise_q or cfg.quantization or cfg.noise_dq)
    disturbances, divergence, torque = cfg.disturbances, cfg.divergence, controller.torque
    wall0, t, dt_prev, stable, k = time.perf_counter(), 0.0, cfg.period, True, 0
    events = sorted(cfg.payloads, key=lambda ev: ev.t)
    q, dq = plant.q, plant.dq
    bar_dt = 0.0
    hooked = sensor is not None or actuator is not None
    screen = getattr(controller, "guided_targets", None) if guidance is not None else None
    carry, dropped, tau_held = 0.0, 0, None  # (hooked loop) time since the last call not yet passed on [s]
    saturation = begin_run(controller)  # its episodes' times are the run's
    while t < cfg.duration - 1e-12:
        if events and events[0].t <= t:
            while events and events[0].t <= t:
                ev = events.pop(0)
                plant.remove_payload() if ev.mass == 0 else plant.add_payload(ev.mass, ev.frame)
            q, dq = plant.q, plant.dq
        q_m, dq_m = _measure(q, dq, cfg, rng, coords) if noisy else (q, dq)
        if hooked:
            sample = (q_m, dq_m) if sensor is None else sensor(k, t, q_m, dq_m)
            if sample is not None:
                q_m, dq_m = sample
            elif tau_held is None:
                raise OptionError(f"sensor: the first sample (t = {t:g} s) cannot be lost: there is no "
                                  "command to hold")  # fmt: skip
        if blocks is not None:
            q_d, dq_d, ddq_d = blocks.at(k, t)
            status, cart = 0, None
        else:
            q_d, dq_d, ddq_d, status, cart = _desired(reference, guidance, t, q_m, dq_m, screen)
        if not hooked:
            tau = tau_cmd = torque(q_m, dq_m, q_d, dq_d, ddq_d, dt_prev)
        else:
            if sample is None:  # lost: the previous command is held, its time carried to the next call
                tau_cmd, carry, dropped = tau_held, carry + dt_prev, dropped + 1
            else:
                tau_cmd, carry = torque(q_m, dq_m, q_d, dq_d, ddq_d, dt_prev + carry), 0.0
            tau_held = tau_cmd
            tau = tau_cmd if actuator is None else actuator(k, t, tau_cmd)
        _apply_disturbances(plant, disturbances, t)
        dt = cfg.period + (rng.uniform(-cfg.jitter, cfg.jitter) if cfg.jitter else 0.0)
        logger.record(k, t, plant, q, dq, q_d, dq_d, ddq_d, tau, status, cart, controller)
        plant.step(tau, dt)
        if on_step is not None:
            on_step(t, q_m, dq_m, tau_cmd)
        # max |q_d − q| on Python floats (as np.abs(q_d − q).max(), without three numpy calls)
        err = (list(map(abs, map(_sub, q_d.tolist(), q.tolist()))) if diff is None
               else list(map(abs, diff(q, q_d).tolist())))  # the true error (q_m may be a bad sample)
        q_next = plant.q
        if not (_isfinite(sum(q_next.tolist()) + sum(err)) and max(err) < divergence):
            stable = False
            k += 1
            t += dt
            break
        dt_prev, t, k = dt, t + dt, k + 1
        q, dq = q_next, plant.dq
        bar_dt += dt
        if not k % 100:  # the progress bar: every 100 periods
            bar.update(bar_dt)
            bar_dt = 0.0
    if bar_dt:
        bar.update(bar_dt)
    bar.close()
    log = logger.finish(k)
    wall = time.perf_counter() - wall0
    metrics = _metrics(log, cfg, stable, wall, t)
    metrics.update(end_run(saturation, controller, log))
    if hooked:
        metrics["dropped_samples"] = dropped
    return SimResult(log, metrics)


_sub = operator.sub
_isfinite = math.isfinite


def _measure(q, dq, cfg: SimConfig, rng, coords: JointCoordinates | None = None
             ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The measured state: noise and quantisation on the joint angles [rad] (``coords``: the
    tangent coordinates of a model with continuous joints), noise on the velocities [rad/s]."""
    if coords is not None and (cfg.noise_q or cfg.quantization):
        th = coords.angles(q)
        if cfg.noise_q:
            th += rng.normal(0.0, cfg.noise_q, th.shape)
        if cfg.quantization:
            th = np.round(th / cfg.quantization) * cfg.quantization
        q = coords.configuration(th)
    if coords is None and cfg.noise_q:
        q = q + rng.normal(0.0, cfg.noise_q, q.shape)
    if coords is None and cfg.quantization:
        q = np.round(q / cfg.quantization) * cfg.quantization
    if cfg.noise_dq:
        dq = dq + rng.normal(0.0, cfg.noise_dq, dq.shape)
    return q, dq


def _apply_disturbances(plant, disturbances, t: float) -> None:
    plant.clear_external()
    for d in disturbances:
        if d.active(t):
            if d.wrench is not None:
                plant.set_external_wrench(d.frame, np.asarray(d.wrench, dtype=np.float64))
            else:
                plant.set_external_torque(np.asarray(d.torque, dtype=np.float64))


class _Logger:
    """Preallocated log arrays.

    Tool poses are filled after the run from the logged configurations where possible (see the
    module docstring): the desired ones of joint references (``fk_d``, per row whose Cartesian
    sample was not given) always, the plant's when it has ``tool_poses``.
    """

    def __init__(self, n_steps: int, nv: int, cfg: SimConfig, controller: Any, plant: Any = None,
                 coords: JointCoordinates | None = None):  # fmt: skip
        n = n_steps // cfg.log_every + 2
        self.every, self.w_every = cfg.log_every, cfg.weight_log_every
        z = lambda *s: np.full((n, *s), np.nan)  # noqa: E731
        nq = nv if coords is None else coords.model.nq
        self.a = {k: z(nq if k in ("q", "q_d") else nv) for k in ("q", "dq", "q_d", "dq_d", "ddq_d", "tau")}
        self._coords = coords
        self.a.update(t=z(), tool_pos=z(3), tool_rot=z(3, 3), tool_pos_d=z(3), tool_rot_d=z(3, 3),
                      status=np.zeros(n, dtype=np.int64))  # fmt: skip
        a = self.a
        self._rows = (a["q"], a["dq"], a["q_d"], a["dq_d"], a["ddq_d"], a["tau"])
        self._t, self._status = a["t"], a["status"]
        self.sub: dict[str, np.ndarray] = {}
        self.n, self.i = n, 0
        self.t_w: list[float] = []
        self.w: list[np.ndarray] = []
        self.effort = getattr(controller, "effort_limit", None)
        self._weights = hasattr(controller, "weights_vector")
        self._fk = None
        self._fk_d = np.zeros(n, dtype=bool)  # rows whose desired pose is the FK of q_d
        self._plant_poses = callable(getattr(plant, "tool_poses", None))
        self._plant = plant
        self._subnet_rows = getattr(controller, "last_subnet_torques", None)
        self._sub_all: np.ndarray | None = None

    def record(self, k, t, plant, q, dq, q_d, dq_d, ddq_d, tau, status, cart, controller) -> None:
        if self._weights and k % self.w_every == 0:
            self.t_w.append(t)
            self.w.append(controller.weights_vector.copy())
        if k % self.every or self.i >= self.n:
            return
        i, a = self.i, self.a
        self._t[i] = t
        rq, rdq, rqd, rdqd, rddqd, rtau = self._rows
        rq[i], rdq[i], rqd[i], rdqd[i], rddqd[i], rtau[i] = q, dq, q_d, dq_d, ddq_d, tau
        if not self._plant_poses:
            T = plant.tool_pose()
            a["tool_pos"][i], a["tool_rot"][i] = T[:3, 3], T[:3, :3]
        if cart is not None:
            a["tool_pos_d"][i], a["tool_rot_d"][i] = cart.p, cart.R
        else:
            self._fk_d[i] = True
        self._status[i] = status
        rows = self._subnet_rows() if self._subnet_rows is not None else None
        if rows is not None:  # AdaptiveController: the (5, nv) rows in one assignment
            if self._sub_all is None:
                self._sub_all = np.full((self.n, *rows.shape), np.nan)
                names = getattr(controller, "subnet_names", SUBNET_TORQUES)  # + "nn" (learned subnet)
                self.sub.update({name: self._sub_all[:, j] for j, name in enumerate(names)})
            self._sub_all[i] = rows
        elif self._subnet_rows is None:
            info = getattr(controller, "info", None)
            if info is not None and info.subnets:
                sub = self.sub
                for name, v in info.subnets.items():
                    arr = sub.get(name)
                    if arr is None:
                        arr = sub[name] = np.full((self.n, len(v)), np.nan)
                    arr[i] = v
        self.i += 1

    def _tool_model(self, plant):
        """(model, data, frame id) of the run's tool frame (the plant's ``tool_frame``, else
        :func:`youbot_model.tool_frame`'s default) on the plant's (kinematically exact) model."""
        if self._fk is None:
            model = plant.true_model
            tool = getattr(plant, "tool_frame", None)
            tool = resolve_tool_frame(model, tool if isinstance(tool, str) else None)  # checked: it exists
            self._fk = (model, model.createData(), model.getFrameId(tool))
        return self._fk

    def _fill_poses(self, m: int) -> None:
        """The tool poses not logged in the loop: FK of ``q_d`` (joint references; as
        ``framesForwardKinematics`` would give, one frame only) and the plant's own."""
        a = self.a
        rows = np.flatnonzero(self._fk_d[:m])
        if rows.size:
            model, data, fid = self._tool_model(self._plant)
            fk, place = pin.forwardKinematics, pin.updateFramePlacement
            pos, rot, Qd = a["tool_pos_d"], a["tool_rot_d"], a["q_d"]
            for i in rows.tolist():
                fk(model, data, Qd[i])
                T = place(model, data, fid)
                pos[i], rot[i] = T.translation, T.rotation
        if self._plant_poses and m:
            self._plant.tool_poses(a["q"][:m], out=(a["tool_pos"][:m], a["tool_rot"][:m]))

    def finish(self, k: int) -> dict[str, Any]:
        m = self.i
        self._fill_poses(m)
        log = {key: v[:m] for key, v in self.a.items()}
        log.update({f"tau_{name}": v[:m] for name, v in self.sub.items()})
        c = self._coords
        log["e"] = (log["q_d"] - log["q"] if c is None else  # q_d ⊖ q (NaN rows: not logged)
                    np.array([c.difference(q, qd) for q, qd in zip(log["q"], log["q_d"], strict=True)])
                    .reshape(m, self.a["dq"].shape[1]))  # fmt: skip
        log["t_w"] = np.array(self.t_w)
        log["weights"] = np.array(self.w) if self.w else np.zeros((0, 0))
        if self.effort is not None:
            log["effort_limit"] = np.asarray(self.effort)
        return log


def _metrics(log: dict[str, Any], cfg: SimConfig, stable: bool, wall: float, t_end: float) -> dict[str, Any]:
    t = log["t"]
    last = t >= t[-1] - 5.0 if t.size else np.zeros(0, dtype=bool)
    e = np.abs(log["e"])
    pos_err = np.linalg.norm(log["tool_pos_d"] - log["tool_pos"], axis=1)
    tau_ratio = np.abs(log["tau"]) / log["effort_limit"] if "effort_limit" in log else np.abs(log["tau"])
    finite = bool(np.isfinite(log["tau"]).all() and np.isfinite(log["q"]).all())
    out = {
        "period_s": cfg.period,
        "jitter_s": cfg.jitter,
        "duration_s": float(t_end),
        "stable": bool(stable and finite and t_end >= cfg.duration - 1e-9),
        "final_joint_error_rad": float(e[last].max()) if last.any() else math.nan,
        "max_joint_error_rad": float(e.max()) if e.size else math.nan,
        "final_position_error_m": float(pos_err[last].max()) if last.any() else math.nan,
        "max_position_error_m": float(pos_err.max()) if pos_err.size else math.nan,
        "max_torque_ratio": float(tau_ratio.max()) if tau_ratio.size else math.nan,
        "torque_limit_violations": int(np.count_nonzero(tau_ratio > 1.0 + 1e-12)),
        "non_finite_torques": int(np.count_nonzero(~np.isfinite(log["tau"]))),
        "wall_time_s": wall,
        "realtime_factor": float(t_end / wall) if wall > 0 else math.inf,
    }
    if log["weights"].size:
        w = log["weights"]
        out["weight_norm_final"] = float(np.linalg.norm(w[-1]))
        tw = log["t_w"]
        half = tw >= tw[-1] / 2
        norms = np.linalg.norm(w[half], axis=1)
        out["weight_norm_change_last_half"] = float((norms.max() - norms.min()) / max(norms.max(), 1e-300))
        out["weight_norm_drift_last_half"] = _norm_drift(tw[half], norms)
    return out


def _norm_drift(t: np.ndarray, norms: np.ndarray, window: float = 10.0) -> float:
    """|mean norm over the last ``window`` s − mean over the first ``window`` s| / mean, over the
    samples given: the drift of the weights, with their oscillation over a trajectory period
    (10 s for the excitation) averaged out."""
    if t.size < 2 or t[-1] - t[0] < 2 * window:
        return math.nan
    first, last = norms[t <= t[0] + window].mean(), norms[t >= t[-1] - window].mean()
    return float(abs(last - first) / max(first, 1e-300))


class _NoBar:
    def update(self, _: float) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(total: float, show: bool):
    if not show:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit="s", unit_scale=False, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s "
                "[{elapsed}<{remaining}]")  # fmt: skip
