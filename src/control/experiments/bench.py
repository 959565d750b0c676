"""Benchmark of the control loop: is the controller ready for a hard real-time 1 ms loop? (issue 7)

``python tools/bench.py [--quick] [--json FILE] [--sim-duration S] [--profile N]`` prints, for the
5-joint arm (``base="fixed"``) and the 8-joint mobile model (``base="planar"``, the guidance in
``base="freedoms"`` mode: every joint solved), the median and the 99th percentile of the time
per call of

* ``control_step``: one full adaptive control step, :meth:`control.core.loop.CartesianLoop.step`
  from a Cartesian sample: the guidance update (FK, J, J̇q̇, damped least squares) then the
  adaptive torque (regressor, torque, saturation, weight update), with ``record_subnets=False``
  (the loop's fast path); ``control_step_composed`` the same as two calls
  (:meth:`JacobianGuidance.update`, then :meth:`AdaptiveController.torque`);
  ``control_step_subnets`` with the per-subnet torques recorded; ``control_step_nn`` the loop
  step of ``adaptive-nn`` (the learned residual subnet, :data:`control.experiments.scenarios.NN_OPTIONS`;
  headline ``nn_step_ratio`` = its median over ``control_step``'s, ``nn_torque_ratio`` the same
  for the torque alone); ``control_step_python``
  the composed step on the Python code (``fast=False``: no compiled kernel), the column
  "Python code" of the table, for the controller's, the guidance's and the plant's rows too;
* ``guidance`` and ``torque`` alone, the Slotine–Li ``regressor``
  (:func:`youbot_model.dynamics.slotine_li_regressor`, the public, checked call),
  ``kinematics`` (FK + world-aligned tool Jacobian + ``J̇q̇``), and one 1 ms ``plant_step`` of
  :class:`~control.sim.plants.PinocchioPlant` and of :class:`~control.sim.plants.MuJoCoPlant`;

and, side by side with the ratio, the same quantities computed with the project's numpy
implementation of the thesis' formulas (:mod:`youbot_model.poe`, :mod:`youbot_model.lagrange`):

* reference ``kinematics``: PoE FK, world Jacobian (thesis eqs. 7, 14-18) and ``J̇ q̇`` from one
  pass of the prefix products;
* reference ``regressor``: ``M q̈_r + C(q, q̇) q̇_r + g`` from the Lagrangian ``M``, Christoffel
  ``C`` and ``g`` (thesis eqs. 34-40), one pass over the chain;
* reference ``control_step``: the same step on those formulas: PoE kinematics, ``log3``
  orientation error, damped least squares with ``numpy.linalg`` (``eigvalsh``, ``solve``),
  ``τ = M̂ q̈_r + Ĉ q̇_r + ĝ + Y_F θ̂_F + k M̂ r``, saturation and the friction-weight update.
  The thesis' formulas give ``M, C, g`` but no regressor, so the inertial-weight update
  ``Ŵ += T Γ φ rᵀ`` has nothing to work on and is left out: the reference does *less* work
  than the fast step, the ratio is a lower bound.  Its torque is checked against the fast one
  (same weights, adaptation off) and the agreement printed;
* reference ``plant_step``: one substep of the Pinocchio plant's integrator (position
  midpoint, linearly-implicit friction) with the Lagrangian ``M, C, g`` and ``numpy.linalg.solve``
  (without the plant's Newton iterations at the kink of ``tanh``, which are rare).

Finally the closed loop: simulated seconds per wall-clock second of the ``frantic`` scenario at
1 ms on both plants (:func:`control.experiments.scenarios.run_scenario`, ``--sim-duration`` simulated
seconds, default 5 s instead of the scenario's 60 s; everything the loop does per period is
included: reference sampling, logging, metrics).

Timing: every quantity is called ``--repeat`` times (default 5000; 1000 for the slow
reference), each call timed alone with ``time.perf_counter``, after a warm-up, with the garbage
collector disabled; the states cycle through 1000 precomputed ones near the circles' start pose
(:data:`control.experiments.scenarios.CIRCLE_START_DEG`, away from singularities)
(consistent Cartesian samples: the tool's own pose moved by 20 µm, a tracking error of
~1e-4 rad, no torque saturates).  Medians and p99 are
printed per call in µs, with the spread; a timing is flagged *noisy* when ``p99 > 3 × median``
or the interquartile range exceeds half the median (a shared, loaded machine: see the load
average printed before and after).  ``--quick`` runs a few iterations and a 0.1 s simulation,
to prove that the benchmark works (the test suite), not to measure.

``--json FILE`` writes everything; the headline keys are ``control_step_us_median``,
``control_step_us_p99``, ``reference_step_us_median``, ``speedup_vs_reference``,
``regressor_us_median``, ``sim_realtime_factor`` (Pinocchio plant) and
``sim_realtime_factor_mujoco`` (5-joint arm), plus the ``mobile_*`` twins of the 8-joint model
and the per-model tables under ``models``.
"""

from __future__ import annotations

import gc
import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.core.guidance import JacobianGuidance
from control.core.loop import CartesianLoop
from control.experiments.scenarios import CIRCLE_START_DEG, NN_OPTIONS
from control.core.trajectories import CartesianSample
from youbot_model import dynamics, lagrange, poe, screws
from youbot_model.perturb import perturbed_model
from control.apps.parser import ToolParser
from youbot_model.validation import as_vector

__all__ = ["NOISY_IQR", "NOISY_P99", "main", "run", "time_calls"]

#: A timing is flagged noisy when p99 / median exceeds this ...
NOISY_P99 = 3.0
#: ... or the interquartile range / median does.
NOISY_IQR = 0.5

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_TOOL = "gripper_tip"
_PERIOD = 1e-3
_NAMES = ("q", "dq", "q_d", "dq_d", "ddq_d")
#: Distance [m] of the sample from the tool: a tracking error of ~1e-4 rad, which the
#: 150 rad/s loop turns into torques inside the limits (as in a converged run).
_OFFSET = 2e-5


# ------------------------------------------------------------------------------ timing


def time_calls(fn: Callable[[int], object], n: int, warmup: int,
               setup: Callable[[int], object] | None = None,
               clock: Callable[[], float] = time.perf_counter) -> dict[str, float]:  # fmt: skip
    """Time ``fn(i)`` for ``i = 0 .. n-1`` one call at a time (``setup(i)`` untimed, before).

    ``clock``: ``time.perf_counter`` (wall time: what a control loop sees, preemption by other
    processes included) or ``time.thread_time`` (this thread's CPU time: the code's own cost).

    Returns:
        ``{"median_us", "p99_us", "p25_us", "p75_us", "min_us", "max_us", "n"}`` [µs].
    """
    pc = clock
    for i in range(warmup):
        if setup is not None:
            setup(i)
        fn(i)
    out = np.empty(n)
    enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        if setup is None:
            for i in range(n):
                t0 = pc()
                fn(i)
                out[i] = pc() - t0
        else:
            for i in range(n):
                setup(i)
                t0 = pc()
                fn(i)
                out[i] = pc() - t0
    finally:
        if enabled:
            gc.enable()
    us = out * 1e6
    p25, med, p75, p99 = np.percentile(us, [25, 50, 75, 99])
    return {"median_us": float(med), "p99_us": float(p99), "p25_us": float(p25), "p75_us": float(p75),
            "min_us": float(us.min()), "max_us": float(us.max()), "n": int(n)}  # fmt: skip


def _time_both(fn: Callable[[int], object], n: int, warmup: int,
               setup: Callable[[int], object] | None = None) -> dict[str, float]:  # fmt: skip
    """:func:`time_calls` in wall time, then again in thread CPU time (``cpu_median_us``,
    ``cpu_p99_us``: the spread of the code itself, without the preemption by other jobs)."""
    out = time_calls(fn, n, warmup, setup)
    cpu = time_calls(fn, n, warmup, setup, clock=time.thread_time)
    out["cpu_median_us"], out["cpu_p99_us"] = cpu["median_us"], cpu["p99_us"]
    return out


def _noisy(s: dict[str, float]) -> bool:
    med = s["median_us"]
    return s["p99_us"] > NOISY_P99 * med or (s["p75_us"] - s["p25_us"]) > NOISY_IQR * med


# ------------------------------------------------------------------------------ states


class _Case:
    """Model, controllers, guidance, plants and a cycle of states for one model variant."""

    def __init__(self, base: str, with_mujoco: bool, n_states: int = 1000):
        self.base = base
        self.N = N = n_states
        self.robot = robot = ym.load(base)
        self.model = m = robot.model
        self.data = m.createData()
        self.nv = m.nv
        self.fid = m.getFrameId(_TOOL)
        believed = perturbed_model(m, 0.5, 0)
        self.ctrl = AdaptiveController(m, init=believed, record_subnets=False)
        self.ctrl_sub = AdaptiveController(m, init=believed, record_subnets=True)
        mode = "arm" if base != "planar" else "freedoms"
        self.guidance = JacobianGuidance(m, _TOOL, base=mode)
        # the same objects on the Python code (fast=False), timed side by side
        self.ctrl_py = AdaptiveController(m, init=believed, record_subnets=False, fast=False)
        # with the learned residual subnet (issue 10: "adaptive-nn", NN_OPTIONS)
        self.ctrl_nn = AdaptiveController(m, init=believed, record_subnets=False, **NN_OPTIONS)
        self.ctrl_nn_py = AdaptiveController(m, init=believed, record_subnets=False, fast=False, **NN_OPTIONS)
        self.guidance_py = JacobianGuidance(m, _TOOL, base=mode, fast=False)
        self.loop = CartesianLoop(self.guidance, self.ctrl)
        self.loop_nn = CartesianLoop(self.guidance, self.ctrl_nn)
        q_c = pin.neutral(m)  # the circles' start: tool forward and down, away from singularities
        q_c[[m.joints[m.getJointId(name)].idx_q for name in ym.ARM_JOINTS]] = ym.from_thesis(
            np.radians(CIRCLE_START_DEG))
        k = np.arange(N)[:, None]
        j = np.arange(m.nv)[None, :]
        self.q = q_c + 0.05 * np.sin(2 * np.pi * k / N * (1 + j))
        self.dq = 0.2 * np.cos(2 * np.pi * k / N * (1 + j) + j)
        self.samples = []
        d = self.data
        for i in range(N):
            q = self.q[i]
            pin.computeJointJacobians(m, d, q)
            J = pin.getFrameJacobian(m, d, self.fid, _LWA)
            # the velocity the least squares reproduce (redundant models: no null-space motion)
            self.dq[i] = dq = np.linalg.pinv(J) @ (J @ self.dq[i])
            pin.forwardKinematics(m, d, q, dq, np.zeros(m.nv))
            T = pin.updateFramePlacement(m, d, self.fid)
            tw = J @ dq
            ph = 2 * np.pi * i / N
            p = T.translation + _OFFSET * np.array([math.cos(ph), math.sin(ph), 0.0])
            self.samples.append(CartesianSample(p, T.rotation.copy(), tw[:3].copy(), tw[3:].copy(),
                                                np.zeros(3), np.zeros(3)))  # fmt: skip
        self.q_list = list(self.q)
        self.dq_list = list(self.dq)
        self.targets = []  # (q_d, dq_d, ddq_d) of the guidance at each state
        for q, dq, s in zip(self.q_list, self.dq_list, self.samples, strict=True):
            res = self.guidance.update(q, dq, s)
            self.targets.append((q + res.e_q, res.dq_d, res.ddq_d))
        self.pm = poe.extract(m, _TOOL)
        self.plants: dict[str, Any] = {}
        from control.sim.plants import MuJoCoPlant, PinocchioPlant

        self.plants["pinocchio"] = PinocchioPlant(robot)
        self.plant_py = PinocchioPlant(robot, fast=False)
        if with_mujoco:
            self.plants["mujoco"] = MuJoCoPlant(robot)


# ------------------------------------------------------------------------------ the fast quantities


def _fast(case: _Case, n: int, warmup: int) -> dict[str, dict[str, float]]:
    m, d, fid = case.model, case.data, case.fid
    qs, dqs, ss = case.q_list, case.dq_list, case.samples
    g, ctrl, ctrl_sub = case.guidance, case.ctrl, case.ctrl_sub
    N = case.N
    zero = np.zeros(m.nv)
    out: dict[str, dict[str, float]] = {}

    def step(i: int, c: AdaptiveController = ctrl, g: JacobianGuidance = g) -> None:
        q, dq = qs[i % N], dqs[i % N]
        res = g.update(q, dq, ss[i % N])
        c.torque(q, dq, q + res.e_q, res.dq_d, res.ddq_d, _PERIOD)

    loop = case.loop
    out["control_step"] = _time_both(lambda i: loop.step(qs[i % N], dqs[i % N], ss[i % N], _PERIOD), n,
                                     warmup)  # fmt: skip
    out["control_step_composed"] = _time_both(step, n, warmup)
    out["control_step_python"] = _time_both(lambda i: step(i, case.ctrl_py, case.guidance_py), n, warmup)
    out["control_step_subnets"] = _time_both(lambda i: step(i, ctrl_sub), n, warmup)
    loop_nn = case.loop_nn
    out["control_step_nn"] = _time_both(lambda i: loop_nn.step(qs[i % N], dqs[i % N], ss[i % N], _PERIOD), n,
                                        warmup)  # fmt: skip
    out["control_step_nn_python"] = _time_both(lambda i: step(i, case.ctrl_nn_py, case.guidance_py), n,
                                               warmup)  # fmt: skip
    out["guidance"] = _time_both(lambda i: g.update(qs[i % N], dqs[i % N], ss[i % N]), n, warmup)
    gp = case.guidance_py
    out["guidance_python"] = _time_both(lambda i: gp.update(qs[i % N], dqs[i % N], ss[i % N]), n, warmup)
    targets = case.targets

    def torque(i: int, c: AdaptiveController = ctrl) -> None:
        k = i % N
        qd, dqd, ddqd = targets[k]
        c.torque(qs[k], dqs[k], qd, dqd, ddqd, _PERIOD)

    out["torque"] = _time_both(torque, n, warmup)
    out["torque_python"] = _time_both(lambda i: torque(i, case.ctrl_py), n, warmup)
    out["torque_nn"] = _time_both(lambda i: torque(i, case.ctrl_nn), n, warmup)
    out["torque_nn_python"] = _time_both(lambda i: torque(i, case.ctrl_nn_py), n, warmup)

    def regressor(i: int) -> None:
        k = i % N
        _, dqd, ddqd = targets[k]
        dynamics.slotine_li_regressor(m, d, qs[k], dqs[k], dqd, ddqd)

    out["regressor"] = _time_both(regressor, n, warmup)

    def kinematics(i: int) -> None:
        k = i % N
        pin.forwardKinematics(m, d, qs[k], dqs[k], zero)
        pin.computeJointJacobians(m, d)
        pin.updateFramePlacement(m, d, fid)
        pin.getFrameJacobian(m, d, fid, _LWA)
        pin.getFrameClassicalAcceleration(m, d, fid, _LWA)

    out["kinematics"] = _time_both(kinematics, n, warmup)
    for kind, plant in case.plants.items():
        out[f"plant_step_{kind}"] = _time_plant(case, plant, n, warmup)
    out["plant_step_pinocchio_python"] = _time_plant(case, case.plant_py, n, warmup)
    return out


def _hold_torque(m: pin.Model, d: pin.Data, q: np.ndarray, dq: np.ndarray, q_t: np.ndarray) -> np.ndarray:
    """g + M (ω² (q_t − q) − 2ω q̇), ω = 20 rad/s: keeps the plants near the cycle of states."""
    return pin.computeGeneralizedGravity(m, d, q) + pin.crba(m, d, q) @ (400.0 * (q_t - q) - 40.0 * dq)


def _time_plant(case: _Case, plant: Any, n: int, warmup: int) -> dict[str, float]:
    """One 1 ms step under an inertia-shaped PD + gravity torque towards the cycle of states
    (the torque is computed untimed, before each step)."""
    m, d = case.model, case.model.createData()
    qs, N = case.q, case.N
    plant.reset(qs[0])
    tau = [np.zeros(m.nv)]

    def setup(i: int) -> None:
        tau[0] = _hold_torque(m, d, plant.q, plant.dq, qs[i % N])

    return _time_both(lambda i: plant.step(tau[0], _PERIOD), n, warmup, setup)


# ------------------------------------------------------------------------------ the reference


def _poe_kinematics(pm: poe.PoEModel, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, ...]:
    """(g_st, J, J̇q̇) from one pass of the PoE prefix products (poe.fk, world_jacobian,
    world_jacobian_dot @ q̇ without recomputing the exponentials)."""
    q = poe._q(pm, q)
    dq = np.asarray(dq, dtype=np.float64)
    G = poe._prefix_products(pm, q)
    g = poe._fk(pm, G)
    p = g[:3, 3]
    Js = poe._spatial(pm, G)
    J = poe._world(Js, p)
    V = np.cumsum(Js * dq, axis=1) - Js * dq
    dJs = poe._brackets(V, Js)
    dp = J[:3] @ dq
    dv = dJs[:3] - poe._cross(dp[:, None], Js[3:]) - poe._cross(p[:, None], dJs[3:])
    Jdot = np.concatenate((dv, dJs[3:]))
    return g, J, Jdot @ dq


def _lagrange_terms(pm: poe.PoEModel, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, ...]:
    """(M, C, g) of thesis eqs. (34)-(40) from one pass over the chain."""
    b, E, A, AXi = lagrange._chain(pm, q)
    M = lagrange._mass_matrix(AXi, b.Mp)
    C = lagrange._christoffel(lagrange._mass_matrix_derivatives(b, A, AXi), dq)
    g = lagrange._gravity(pm, b, lagrange._prefix(E))
    return M, C, g


class _ReferenceStep:
    """The adaptive control step on the numpy thesis formulas (see the module docstring)."""

    def __init__(self, case: _Case, ctrl: AdaptiveController, pm: poe.PoEModel):
        self.pm, self.ctrl = pm, ctrl
        self.lam, self.kv = ctrl.gains.lam, ctrl.gains.kv
        self.width = ctrl.options.coulomb_width
        self.limit = ctrl.effort_limit
        self.eps, self.lmax = case.guidance.damping
        self.n = case.nv
        self.theta_f = ctrl.weights_vector[-2 * case.nv:].copy()
        self.gamma_f = ctrl._gamma[-2 * case.nv:]
        self.kappa = ctrl.options.kappa
        self.adapt = ctrl.options.adapt

    def guidance(self, q, dq, s: CartesianSample) -> tuple[np.ndarray, ...]:
        g, J, Jdq = _poe_kinematics(self.pm, q, dq)
        e = np.concatenate([s.p - g[:3, 3], screws.log_so3(s.R @ g[:3, :3].T)])
        B = np.column_stack([e, np.concatenate([s.v, s.w]), np.concatenate([s.a, s.dw]) - Jdq])
        k, n = J.shape
        tall = k > n
        G = J.T @ J if tall else J @ J.T
        ev = np.linalg.eigvalsh(G)
        sigma = math.sqrt(max(ev[0], 0.0))
        lam2 = 0.0 if sigma >= self.eps else self.lmax**2 * (1.0 - (sigma / self.eps) ** 2)
        Gd = G + lam2 * np.eye(G.shape[0])
        X = np.linalg.solve(Gd, J.T @ B) if tall else J.T @ np.linalg.solve(Gd, B)
        return X[:, 0], X[:, 1], X[:, 2]

    def torque(self, q, dq, q_d, dq_d, ddq_d, dt) -> np.ndarray:
        n = self.n
        q, dq, q_d, dq_d, ddq_d = (as_vector(x, n, name, "")
                                   for x, name in zip((q, dq, q_d, dq_d, ddq_d), _NAMES, strict=True))
        lam = self.lam
        e, de = q_d - q, dq_d - dq
        r = lam * e + de
        dq_r, ddq_r = dq_d + lam * e, ddq_d + lam * de
        M, C, g = _lagrange_terms(self.pm, q, dq)
        th = np.tanh(dq_d / self.width)
        f = self.theta_f
        tau = M @ ddq_r + C @ dq_r + g + dq_d * f[:n] + th * f[n:] + self.kv * (M @ r)
        sat = np.abs(tau) > self.limit
        tau = np.clip(tau, -self.limit, self.limit)
        if not self.adapt:
            return tau
        r = np.where(sat, 0.0, r)
        grad = np.concatenate([dq_d * r, th * r])
        f += dt * self.gamma_f * (grad - self.kappa * float(np.linalg.norm(r)) * f)
        return tau

    def step(self, q, dq, s: CartesianSample, dt: float) -> np.ndarray:
        e_q, dq_d, ddq_d = self.guidance(q, dq, s)
        return self.torque(q, dq, q + e_q, dq_d, ddq_d, dt)


def _reference_plant_step(pm: poe.PoEModel, state: list[np.ndarray], tau: np.ndarray, h: float,
                          width: float) -> None:  # fmt: skip
    """One substep of PinocchioPlant's scheme on the Lagrangian formulas (state updated in place)."""
    q, v, a = state
    qm = q + 0.5 * h * v
    vm = v + 0.5 * h * a
    M, C, g = _lagrange_terms(pm, qm, vm)
    t = np.tanh(v / width)
    D = pm.damping + pm.friction / width * (1.0 - t * t)
    rhs = h * (tau - C @ vm - g - pm.damping * v - pm.friction * t)
    dv = np.linalg.solve(M + h * np.diag(D), rhs)
    vn = v + dv
    state[0], state[1], state[2] = qm + 0.5 * h * vn, vn, dv / h


def _reference(case: _Case, n: int, warmup: int) -> tuple[dict[str, dict[str, float]], dict[str, float]]:
    pm, m, d = case.pm, case.model, case.data
    qs, dqs, ss, N = case.q_list, case.dq_list, case.samples, case.N
    ctrl = AdaptiveController(m, init=perturbed_model(m, 0.5, 0), record_subnets=False)
    ref = _ReferenceStep(case, ctrl, pm)
    out: dict[str, dict[str, float]] = {}
    out["control_step"] = time_calls(lambda i: ref.step(qs[i % N], dqs[i % N], ss[i % N], _PERIOD), n, warmup)

    def regressor(i: int) -> None:
        k = i % N
        _, dq_r, ddq_r = case.targets[k]
        M, C, g = _lagrange_terms(pm, qs[k], dqs[k])
        return M @ ddq_r + C @ dq_r + g

    out["regressor"] = time_calls(regressor, n, warmup)
    out["kinematics"] = time_calls(lambda i: _poe_kinematics(pm, qs[i % N], dqs[i % N]), n, warmup)
    state = [qs[0].copy(), np.zeros(m.nv), np.zeros(m.nv)]
    tau = [np.zeros(m.nv)]
    width = case.plants["pinocchio"].coulomb_width

    def setup(i: int) -> None:
        tau[0] = _hold_torque(m, d, state[0], state[1], qs[i % N])

    out["plant_step"] = time_calls(lambda i: _reference_plant_step(pm, state, tau[0], _PERIOD, width), n,
                                   warmup, setup)  # fmt: skip
    return out, _agreement(case, ref)


def _agreement(case: _Case, ref: _ReferenceStep) -> dict[str, float]:
    """Max relative differences fast vs reference (torque with adaptation off, J̇q̇, regressor)."""
    m, d, fid, pm = case.model, case.data, case.fid, case.pm
    ctrl = AdaptiveController(m, adapt=False, record_subnets=False, effort_limit=np.full(m.nv, 1e9))
    ref = _ReferenceStep(case, ctrl, pm)
    ref.limit = ctrl.effort_limit
    worst = {"torque": 0.0, "guidance": 0.0, "kinematics": 0.0}
    for k in range(0, case.N, max(1, case.N // 10)):
        q, dq, s = case.q[k], case.dq[k], case.samples[k]
        gr = case.guidance.update(q, dq, s)
        e_q, dq_d, ddq_d = ref.guidance(q, dq, s)
        x = np.concatenate([gr.e_q, gr.dq_d, gr.ddq_d])
        y = np.concatenate([e_q, dq_d, ddq_d])
        worst["guidance"] = max(worst["guidance"], float(np.abs(x - y).max() / max(1.0, np.abs(x).max())))
        tau = ctrl.torque(q, dq, q + gr.e_q, gr.dq_d, gr.ddq_d, _PERIOD)
        tau_ref = ref.torque(q, dq, q + gr.e_q, gr.dq_d, gr.ddq_d, _PERIOD)
        scale = max(1.0, np.abs(tau).max())
        worst["torque"] = max(worst["torque"], float(np.abs(tau - tau_ref).max() / scale))
        pin.forwardKinematics(m, d, q, dq, np.zeros(m.nv))
        a = pin.getFrameClassicalAcceleration(m, d, fid, _LWA).vector
        worst["kinematics"] = max(worst["kinematics"], float(np.abs(a - _poe_kinematics(pm, q, dq)[2]).max()))
    return worst


# ------------------------------------------------------------------------------ closed loop


def _sim(plant: str, duration: float, **controller_options: Any) -> dict[str, float]:
    from control.experiments.scenarios import run_scenario

    res = run_scenario("frantic", plant=plant, duration=duration, progress=False,
                       controller_options=controller_options or None)  # fmt: skip
    mt = res.metrics
    steps = round(mt["duration_s"] / _PERIOD)
    return {"realtime_factor": float(mt["realtime_factor"]), "wall_time_s": float(mt["wall_time_s"]),
            "simulated_s": float(mt["duration_s"]),
            "us_per_period": float(mt["wall_time_s"] / steps * 1e6), "stable": bool(mt["stable"]),
            "final_joint_error_rad": float(mt["final_joint_error_rad"])}  # fmt: skip


# ------------------------------------------------------------------------------ profile


def _profile(case: _Case, top: int, sim_duration: float) -> str:
    import cProfile
    import io
    import pstats

    qs, dqs, ss, N = case.q_list, case.dq_list, case.samples, case.N
    g, ctrl = case.guidance, case.ctrl
    text = io.StringIO()
    pr = cProfile.Profile()
    pr.enable()
    for i in range(3000):
        q, dq = qs[i % N], dqs[i % N]
        res = g.update(q, dq, ss[i % N])
        ctrl.torque(q, dq, q + res.e_q, res.dq_d, res.ddq_d, _PERIOD)
    pr.disable()
    text.write(f"--- cProfile: 3000 control steps, {case.base} (top {top} by own time)\n")
    pstats.Stats(pr, stream=text).sort_stats("tottime").print_stats(top)
    from control.experiments.scenarios import run_scenario

    pr = cProfile.Profile()
    pr.enable()
    run_scenario("frantic", plant="pinocchio", duration=sim_duration, progress=False)
    pr.disable()
    text.write(f"--- cProfile: frantic, Pinocchio plant, {sim_duration:g} s (top {top} by own time)\n")
    pstats.Stats(pr, stream=text).sort_stats("tottime").print_stats(top)
    return text.getvalue()


# ------------------------------------------------------------------------------ machine


def machine() -> dict[str, Any]:
    """CPU model, core counts, load average, library versions."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count() or 0
    versions = {"python": platform.python_version(), "numpy": np.__version__, "pinocchio": pin.__version__}
    try:
        import mujoco

        versions["mujoco"] = mujoco.__version__
    except ImportError:
        versions["mujoco"] = None
    try:
        import scipy

        versions["scipy"] = scipy.__version__
    except ImportError:  # pragma: no cover - a dependency
        versions["scipy"] = None
    from control.core import fastpath

    return {"cpu": cpu, "cores": os.cpu_count(), "usable_cores": usable, "platform": platform.platform(),
            "load_average": _load(), "versions": versions,
            "compiled_kernels": fastpath.available(), "compiled_kernels_reason": fastpath.REASON}  # fmt: skip


def _load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        return None


def _cpu_times() -> list[int] | None:
    """The aggregate ``cpu`` line of /proc/stat (user nice system idle iowait irq softirq steal)."""
    try:
        with open("/proc/stat") as f:
            return [int(x) for x in f.readline().split()[1:9]]
    except (OSError, ValueError):  # pragma: no cover - not Linux
        return None


def _busy_and_steal(t0: list[int] | None, t1: list[int] | None) -> dict[str, float] | None:
    """Share of the machine's CPU time that was busy (any process) and stolen by the hypervisor
    between two :func:`_cpu_times` readings (a loaded or oversubscribed machine times slowly)."""
    if not t0 or not t1:
        return None
    d = [b - a for a, b in zip(t0, t1, strict=True)]
    total = sum(d)
    if total <= 0:
        return None
    idle = d[3] + d[4]
    return {"busy": round((total - idle) / total, 3), "steal": round(d[7] / total, 3)}


# ------------------------------------------------------------------------------ run + report


QUANTITIES = (
    # (key, label, reference key or None); "<key>_python": the same on the Python code (fast=False)
    ("control_step", "full control step: CartesianLoop.step", "control_step"),
    ("control_step_composed", "  same, JacobianGuidance.update + .torque", None),
    ("control_step_subnets", "  same, subnet torques recorded (4 regressor calls)", None),
    ("control_step_nn", "  same, adaptive-nn (learned residual subnet)", None),
    ("guidance", "JacobianGuidance.update", None),
    ("torque", "AdaptiveController.torque", None),
    ("torque_nn", "  same, adaptive-nn (learned residual subnet)", None),
    ("regressor", "Slotine-Li regressor", "regressor"),
    ("kinematics", "FK + Jacobian + dJ/dt*dq", "kinematics"),
    ("plant_step_pinocchio", "plant step 1 ms, Pinocchio", "plant_step"),
    ("plant_step_mujoco", "plant step 1 ms, MuJoCo", None),
)


def run(quick: bool = False, repeat: int | None = None, sim_duration: float | None = None,
        bases: tuple[str, ...] = ("fixed", "planar"), log: Callable[[str], None] | None = None,
        profile: int = 0) -> dict[str, Any]:  # fmt: skip
    """Run the benchmark and return the results (see the module docstring for the keys)."""
    say = log or (lambda s: None)
    n = repeat or (30 if quick else 5000)
    n_ref = max(5, n // 5) if repeat is None and not quick else n
    warmup = 5 if quick else 200
    dur = sim_duration if sim_duration is not None else (0.1 if quick else 5.0)
    try:
        import mujoco  # noqa: F401

        with_mj = True
    except ImportError:
        with_mj = False
    info = machine()
    cpu0 = _cpu_times()
    results: dict[str, Any] = {"machine": info, "quick": bool(quick), "repeat": n, "repeat_reference": n_ref,
                               "warmup": warmup, "models": {}}  # fmt: skip
    results["timer_overhead_us"] = time_calls(lambda i: None, 2000 if not quick else 50, 10)["median_us"]
    for base in bases:
        say(f"timing base={base} ...")
        case = _Case(base, with_mj, 64 if quick else 1000)
        fast = _fast(case, n, warmup)
        ref, agree = _reference(case, n_ref, max(2, warmup // 10))
        results["models"][base] = {"nv": case.nv, "fast": fast, "reference": ref, "agreement": agree}
        if profile and base == bases[0]:
            results["profile"] = _profile(case, profile, min(dur, 2.0))
    sims = {}
    for plant in ("pinocchio", "mujoco") if with_mj else ("pinocchio",):
        say(f"closed loop frantic, {plant} plant, {dur:g} s ...")
        sims[plant] = _sim(plant, dur)
    say(f"closed loop frantic, pinocchio plant, subnet torques not recorded, {dur:g} s ...")
    sims["pinocchio_no_subnets"] = _sim("pinocchio", dur, record_subnets=False)
    results["simulation"] = {"scenario": "frantic", "period_s": _PERIOD, "duration_s": dur, **sims}
    results["machine"]["load_average_after"] = _load()
    results["machine"]["cpu_share_during_run"] = _busy_and_steal(cpu0, _cpu_times())
    results.update(_headline(results))
    return results


def _headline(res: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for base, prefix in (("fixed", ""), ("planar", "mobile_")):
        r = res["models"].get(base)
        if r is None:
            continue
        f, ref = r["fast"], r["reference"]
        out[f"{prefix}control_step_us_median"] = f["control_step"]["median_us"]
        out[f"{prefix}control_step_us_p99"] = f["control_step"]["p99_us"]
        out[f"{prefix}control_step_subnets_us_median"] = f["control_step_subnets"]["median_us"]
        out[f"{prefix}control_step_nn_us_median"] = f["control_step_nn"]["median_us"]
        out[f"{prefix}nn_step_ratio"] = f["control_step_nn"]["median_us"] / f["control_step"]["median_us"]
        out[f"{prefix}nn_torque_ratio"] = f["torque_nn"]["median_us"] / f["torque"]["median_us"]
        out[f"{prefix}reference_step_us_median"] = ref["control_step"]["median_us"]
        out[f"{prefix}speedup_vs_reference"] = (ref["control_step"]["median_us"]
                                                / f["control_step"]["median_us"])  # fmt: skip
        out[f"{prefix}control_step_python_us_median"] = f["control_step_python"]["median_us"]
        for key in ("guidance", "torque", "regressor", "kinematics", "plant_step_pinocchio",
                    "plant_step_mujoco", "guidance_python", "torque_python",
                    "plant_step_pinocchio_python"):  # fmt: skip
            if key in f:
                out[f"{prefix}{key}_us_median"] = f[key]["median_us"]
                out[f"{prefix}{key}_us_p99"] = f[key]["p99_us"]
        for key in ("regressor", "kinematics", "plant_step"):
            out[f"{prefix}reference_{key}_us_median"] = ref[key]["median_us"]
    sim = res["simulation"]
    out["sim_realtime_factor"] = sim["pinocchio"]["realtime_factor"]
    out["sim_realtime_factor_mujoco"] = sim["mujoco"]["realtime_factor"] if "mujoco" in sim else None
    out["sim_realtime_factor_no_subnets"] = sim["pinocchio_no_subnets"]["realtime_factor"]
    f = res["models"].get("fixed", {}).get("fast", {})
    if "control_step" in f:
        out["control_step_cpu_us_median"] = f["control_step"]["cpu_median_us"]
        out["control_step_cpu_us_p99"] = f["control_step"]["cpu_p99_us"]
    return out


def report(res: dict[str, Any]) -> str:
    """The results as a text table."""
    mi = res["machine"]
    v = mi["versions"]
    lines = [
        f"machine: {mi['cpu']}, {mi['cores']} cores ({mi['usable_cores']} usable), {mi['platform']}",
        f"load average (1, 5, 15 min): before {mi['load_average']}, after {mi.get('load_average_after')}; "
        f"CPU time of the machine during the run: {_share(mi.get('cpu_share_during_run'))}",
        "versions: " + ", ".join(f"{k} {val}" for k, val in v.items()),
        "compiled kernels (control.core.fastpath._ext): " + ("yes" if mi.get("compiled_kernels") else
                                                     f"NO ({mi.get('compiled_kernels_reason')})"),
        f"per call: {res['repeat']} calls (reference {res['repeat_reference']}), warm-up {res['warmup']}, "
        f"gc off; timer overhead {res['timer_overhead_us']:.2f} us (not subtracted); CPU = this thread's "
        "CPU time per call (time.thread_time, ~0.5 us overhead): the cost without preemption"
        + ("   [--quick: NOT a measurement]" if res["quick"] else ""),
    ]
    noisy = []
    for base, r in res["models"].items():
        f, ref = r["fast"], r["reference"]
        lines.append("")
        head = f"base={base} ({r['nv']} joints)"
        lines.append(f"{head:<54}    wall time [us]      CPU [us]  Python code     numpy thesis formulas")
        lines.append(f"{'':<54} median      p99  median   p99  median  ratio  median [us]   ratio")
        for key, label, rkey in QUANTITIES:
            if key not in f:
                continue
            s = f[key]
            flag = "  (noisy)" if _noisy(s) else ""
            if flag:
                noisy.append(f"{base}/{key}")
            row = (f"  {label:<52} {s['median_us']:8.1f} {s['p99_us']:8.1f} {s['cpu_median_us']:7.1f} "
                   f"{s['cpu_p99_us']:5.0f}")  # fmt: skip
            py = f.get(f"{key}_python")
            row += (f"  {py['median_us']:6.1f} {py['median_us'] / s['median_us']:5.1f}x" if py
                    else " " * 15)  # fmt: skip
            if rkey is not None:
                rs = ref[rkey]
                if _noisy(rs):
                    noisy.append(f"{base}/reference {rkey}")
                row += f"   {rs['median_us']:10.1f} {rs['median_us'] / s['median_us']:7.1f}x"
            lines.append(row + flag)
        a = r["agreement"]
        lines.append(f"  fast vs reference (max relative difference): guidance {a['guidance']:.1e}, "
                     f"torque {a['torque']:.1e}, J̇q̇ {a['kinematics']:.1e} (absolute)")  # fmt: skip
    sim = res["simulation"]
    lines.append("")
    lines.append(f"closed loop: frantic at {sim['period_s'] * 1e3:g} ms, {sim['duration_s']:g} s simulated")
    labels = {"pinocchio": "Pinocchio plant", "mujoco": "MuJoCo plant",
              "pinocchio_no_subnets": "Pinocchio plant, record_subnets=False"}  # fmt: skip
    for plant, label in labels.items():
        if plant in sim:
            s = sim[plant]
            lines.append(f"  {label:<38} {s['realtime_factor']:6.1f}x real time  ({s['us_per_period']:.1f} "
                         f"us per period, stable={s['stable']}, final error "
                         f"{s['final_joint_error_rad']:.1e} rad)")  # fmt: skip
    if noisy:
        lines.append("")
        lines.append(f"WARNING: noisy timings (p99 > {NOISY_P99:g} x median or IQR > {NOISY_IQR:g} x "
                     "median): " + ", ".join(noisy) + "; the machine is shared (see the load average): "
                     "compare the medians of repeated runs")  # fmt: skip
    if "profile" in res:
        lines.append("")
        lines.append(res["profile"])
    return "\n".join(lines)


def _share(x: dict[str, float] | None) -> str:
    if not x:
        return "unknown"
    return f"{100 * x['busy']:.0f} % busy, {100 * x['steal']:.0f} % stolen by the hypervisor"


def main(argv: list[str] | None = None) -> int:
    """``tools/bench.py`` / ``youbot bench``: exit status 0, 2 for a usage error."""
    p = ToolParser(prog="bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true",
                   help="a few iterations (proves it runs; not a measurement)")  # fmt: skip
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.add_argument("--repeat", type=int, default=None,
                   help="calls per quantity (default 5000, reference 1000; quick 30)")  # fmt: skip
    p.add_argument("--sim-duration", type=float, default=None,
                   help="simulated seconds of frantic (default 5; quick 0.1)")  # fmt: skip
    p.add_argument("--base", action="append", choices=("fixed", "yaw", "planar"),
                   help="model variant(s) (default fixed and planar)")  # fmt: skip
    p.add_argument("--profile", type=int, default=0, metavar="N",
                   help="also print the top N cProfile entries (control step, frantic loop)")  # fmt: skip
    try:
        args = p.parse_args(argv)
        if args.repeat is not None and args.repeat < 5:
            p.error(f"--repeat: expected at least 5 calls, got {args.repeat}")
        if args.sim_duration is not None and not (math.isfinite(args.sim_duration) and args.sim_duration > 0):
            p.error(f"--sim-duration: expected a positive number of seconds, got {args.sim_duration!r}")
    except SystemExit as exc:  # usage errors: argparse printed one line; exit status 2
        return int(exc.code or 0)
    res = run(quick=args.quick, repeat=args.repeat, sim_duration=args.sim_duration,
              bases=tuple(args.base or ("fixed", "planar")), profile=args.profile,
              log=lambda s: print(s, file=sys.stderr, flush=True))  # fmt: skip
    print(report(res))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1, default=float) + "\n")
    return 0
