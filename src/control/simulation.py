"""The closed loop: a controller driving a plant at a (jittered) control period, with logs.

::

    result = simulate(plant, controller, reference, duration=10.0, period=1e-3)
    result.metrics["final_joint_error_rad"], result.log["q"]

The reference is either a joint-space trajectory (``.sample(t) -> JointSample``) or a Cartesian
one (``.sample(t) -> CartesianSample``) steered through a :class:`control.guidance.JacobianGuidance`
(thesis eqs. 13, 21, 22: the joint error e_θ ≈ J⁺(x_d − x) from the *measured* state, so
``q_d = q + e_θ``).  Each period: measure (noise, quantisation), sample the reference, call
``controller.torque``, apply disturbances and payload events, let the plant integrate over the
period with the torque held, log.  Jitter draws each period uniformly from ``period ± jitter``
(seeded); the controller is told the true elapsed time.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from control.controller import check_period
from youbot_model.exceptions import OptionError
from youbot_model.validation import as_vector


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
    frame: str = "gripper_tip"

    def active(self, t: float) -> bool:
        return self.t_start <= t < self.t_end


@dataclass(frozen=True)
class PayloadEvent:
    """A point mass [kg] attached rigidly at ``frame`` from time ``t`` [s] on (0 removes)."""

    t: float
    mass: float
    frame: str = "gripper_tip"


@dataclass
class SimConfig:
    """Settings of :func:`simulate` (SI units).

    Attributes:
        duration: simulated time [s].
        period: nominal control period [s].
        jitter: half-width of the uniform period jitter [s] (the thesis' hardware: 2.5 ± 0.5 ms).
        seed: seed of the jitter and noise generator.
        noise_q: standard deviation of the position measurement noise [rad].
        noise_dq: standard deviation of the velocity measurement noise [rad/s].
        quantization: encoder resolution [rad] (0: none); positions are rounded to it.
        log_every: keep every n-th period in the log.
        weight_log_every: keep the weights every n-th period (they are large).
        divergence: joint error [rad] beyond which the run is declared unstable and stopped.
        progress: show a progress bar (None: only on a terminal).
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

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise OptionError(f"duration: expected a positive time [s], got {self.duration!r}")
        check_period(self.period)
        if not (0.0 <= self.jitter < self.period):
            raise OptionError(f"jitter: expected 0 <= jitter < period [s], got {self.jitter!r}")
        for name in ("noise_q", "noise_dq", "quantization"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise OptionError(f"{name}: expected a finite value >= 0, got {v!r}")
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


def _desired(reference, guidance, t, q, dq) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, Any]:
    """(q_d, q̇_d, q̈_d, status, Cartesian sample or None) at time t."""
    s = reference.sample(t)
    if guidance is None:
        return s.q, s.dq, s.ddq, 0, None
    g = guidance.update(q, dq, s)
    return q + g.e_q, g.dq_d, g.ddq_d, int(g.status), s


def simulate(
    plant: Any,
    controller: Any,
    reference: Any,
    config: SimConfig,
    guidance: Any = None,
    q0: object = None,
    dq0: object = None,
    on_step: Callable[[float, np.ndarray, np.ndarray, np.ndarray], None] | None = None,
) -> SimResult:
    """Run the closed loop.

    Args:
        plant: a :class:`control.plants.Plant`.
        controller: anything with ``torque(q, dq, q_d, dq_d, ddq_d, dt)``.
        reference: joint trajectory, or Cartesian trajectory with ``guidance``.
        config: :class:`SimConfig`.
        guidance: a ``JacobianGuidance`` for Cartesian references.
        q0, dq0: initial plant state [rad, rad/s]; default: on the reference at t = 0
            (joint references only; Cartesian ones need q0).
        on_step: called as ``on_step(t, q, dq, tau)`` after every period (e.g. an observer).

    Returns:
        :class:`SimResult`.
    """
    nv = plant.nv
    if q0 is None:
        if guidance is not None:
            raise OptionError("q0: a Cartesian reference needs the initial joint configuration")
        s0 = reference.sample(0.0)
        q0, dq0 = s0.q, s0.dq if dq0 is None else dq0
    q0 = as_vector(q0, nv, "q0", "rad")
    dq0 = np.zeros(nv) if dq0 is None else as_vector(dq0, nv, "dq0", "rad/s")
    plant.reset(q0, dq0)
    cfg, rng = config, np.random.default_rng(config.seed)
    n_steps = math.ceil(cfg.duration / (cfg.period - cfg.jitter))
    logger = _Logger(n_steps, nv, cfg, controller)
    show = sys.stderr.isatty() if cfg.progress is None else cfg.progress
    bar = _progress(cfg.duration, show)
    wall0, t, dt_prev, stable, k = time.perf_counter(), 0.0, cfg.period, True, 0
    events = sorted(cfg.payloads, key=lambda ev: ev.t)
    while t < cfg.duration - 1e-12:
        while events and events[0].t <= t:
            ev = events.pop(0)
            plant.remove_payload() if ev.mass == 0 else plant.add_payload(ev.mass, ev.frame)
        q, dq = plant.q, plant.dq
        q_m, dq_m = _measure(q, dq, cfg, rng)
        q_d, dq_d, ddq_d, status, cart = _desired(reference, guidance, t, q_m, dq_m)
        tau = controller.torque(q_m, dq_m, q_d, dq_d, ddq_d, dt_prev)
        _apply_disturbances(plant, cfg.disturbances, t)
        dt = cfg.period + (rng.uniform(-cfg.jitter, cfg.jitter) if cfg.jitter else 0.0)
        logger.record(k, t, plant, q, dq, q_d, dq_d, ddq_d, tau, status, cart, controller)
        plant.step(tau, dt)
        if on_step is not None:
            on_step(t, q, dq, tau)
        e_true = np.abs(q_d - q).max() if guidance is None else np.abs(q_d - q_m).max()
        if not (np.isfinite(plant.q).all() and e_true < cfg.divergence):
            stable = False
            k += 1
            t += dt
            break
        dt_prev, t, k = dt, t + dt, k + 1
        bar.update(dt)
    bar.close()
    wall = time.perf_counter() - wall0
    log = logger.finish(k)
    return SimResult(log, _metrics(log, cfg, stable, wall, t))


def _measure(q, dq, cfg: SimConfig, rng) -> tuple[np.ndarray, np.ndarray]:
    if cfg.noise_q:
        q = q + rng.normal(0.0, cfg.noise_q, q.shape)
    if cfg.quantization:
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
    """Preallocated log arrays."""

    def __init__(self, n_steps: int, nv: int, cfg: SimConfig, controller: Any):
        n = n_steps // cfg.log_every + 2
        self.every, self.w_every = cfg.log_every, cfg.weight_log_every
        z = lambda *s: np.full((n, *s), np.nan)  # noqa: E731
        self.a = {k: z(nv) for k in ("q", "dq", "q_d", "dq_d", "ddq_d", "tau")}
        self.a.update(t=z(), tool_pos=z(3), tool_rot=z(3, 3), tool_pos_d=z(3), tool_rot_d=z(3, 3),
                      status=np.zeros(n, dtype=np.int64))  # fmt: skip
        self.sub: dict[str, np.ndarray] = {}
        self.n, self.i = n, 0
        self.t_w: list[float] = []
        self.w: list[np.ndarray] = []
        self.effort = getattr(controller, "effort_limit", None)
        self._fk = None

    def record(self, k, t, plant, q, dq, q_d, dq_d, ddq_d, tau, status, cart, controller) -> None:
        if k % self.w_every == 0 and hasattr(controller, "weights_vector"):
            self.t_w.append(t)
            self.w.append(controller.weights_vector.copy())
        if k % self.every or self.i >= self.n:
            return
        i, a = self.i, self.a
        a["t"][i] = t
        for name, v in (("q", q), ("dq", dq), ("q_d", q_d), ("dq_d", dq_d), ("ddq_d", ddq_d), ("tau", tau)):
            a[name][i] = v
        T = plant.tool_pose()
        a["tool_pos"][i], a["tool_rot"][i] = T[:3, 3], T[:3, :3]
        if cart is not None:
            a["tool_pos_d"][i], a["tool_rot_d"][i] = cart.p, cart.R
        else:
            Td = self._tool_pose(plant, q_d)
            a["tool_pos_d"][i], a["tool_rot_d"][i] = Td.translation, Td.rotation
        a["status"][i] = status
        info = getattr(controller, "info", None)
        if info is not None and info.subnets:
            for name, v in info.subnets.items():
                if name not in self.sub:
                    self.sub[name] = np.full((self.n, len(v)), np.nan)
                self.sub[name][i] = v
        self.i += 1

    def _tool_pose(self, plant, q):
        """Forward kinematics of the tool at q on the plant's (kinematically exact) model."""
        if self._fk is None:
            model = plant.true_model
            self._fk = (model, model.createData(), model.getFrameId("gripper_tip"))
        model, data, fid = self._fk
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[fid]

    def finish(self, k: int) -> dict[str, Any]:
        m = self.i
        log = {key: v[:m] for key, v in self.a.items()}
        log.update({f"tau_{name}": v[:m] for name, v in self.sub.items()})
        log["e"] = log["q_d"] - log["q"]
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
    return out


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
