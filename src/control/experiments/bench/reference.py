"""The reference: the same quantities on the project's numpy implementation of the thesis' formulas.

* ``kinematics``: PoE FK, world Jacobian (thesis eqs. 7, 14-18) and ``J̇ q̇`` from one pass of the
  prefix products (:func:`youbot_model.poe.tool_kinematics`);
* ``regressor``: ``M q̈_r + C(q, q̇) q̇_r + g`` from the Lagrangian ``M``, Christoffel ``C`` and
  ``g`` (thesis eqs. 34-40), one pass over the chain (:func:`youbot_model.lagrange.dynamics_matrices`);
* ``control_step`` (:class:`ReferenceStep`): PoE kinematics, ``log3`` orientation error, damped
  least squares with ``numpy.linalg`` (``eigvalsh``, ``solve``),
  ``τ = M̂ q̈_r + Ĉ q̇_r + ĝ + Y_F θ̂_F + k M̂ r``, saturation and the friction-weight update.  The
  thesis' formulas give ``M, C, g`` but no regressor, so the inertial-weight update
  ``Ŵ += T Γ φ rᵀ`` has nothing to work on and is left out: the reference does *less* work than
  the fast step, the ratio is a lower bound.  Its torque is checked against the fast one (same
  weights, adaptation off, :func:`agreement`);
* ``plant_step`` (:func:`reference_plant_step`): one substep of the Pinocchio plant's integrator
  (position midpoint, linearly-implicit friction) with the Lagrangian ``M, C, g`` and
  ``numpy.linalg.solve`` (without the plant's Newton iterations at the kink of ``tanh``, which are
  rare).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from control.core.adaptive import AdaptiveController
from control.core.trajectories import CartesianSample
from control.experiments.bench.cases import PERIOD, Case, hold_torque
from control.experiments.bench.timing import time_calls
from youbot_model import lagrange, poe, screws
from youbot_model.perturb import perturbed_model
from youbot_model.validation import as_vector

__all__ = ["ReferenceStep", "agreement", "reference_plant_step", "time_reference"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_NAMES = ("q", "dq", "q_d", "dq_d", "ddq_d")


class ReferenceStep:
    """The adaptive control step on the numpy thesis formulas (module docstring), with the gains,
    damping, limits and friction weights of ``ctrl`` and ``case``'s guidance."""

    def __init__(self, case: Case, ctrl: AdaptiveController, pm: poe.PoEModel):
        self.pm, self.ctrl = pm, ctrl
        self.lam, self.kv = ctrl.gains.lam, ctrl.gains.kv
        self.kd = ctrl.damping_gain.copy()  # K_v = k M + diag(kd) (control.core.arm_gains)
        self.width = ctrl.options.coulomb_width
        self.limit = ctrl.effort_limit
        self.eps, self.lmax = case.guidance.damping
        self.n = case.nv
        self.theta_f = ctrl.weights_vector[-2 * case.nv:].copy()
        self.gamma_f = np.asarray(ctrl.adaptation.friction)  # Γ_F of the friction weights
        self.kappa = ctrl.options.kappa
        self.adapt = ctrl.options.adapt

    def guidance(self, q, dq, s: CartesianSample) -> tuple[np.ndarray, ...]:
        """``(e_q, q̇_d, q̈_d)`` [rad, rad/s, rad/s²] of the damped least squares at ``(q, q̇)``
        towards the sample ``s``."""
        g, J, Jdq = poe.tool_kinematics(self.pm, q, dq)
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
        """The saturated torque [N·m] (and, with adaptation on, the friction-weight update over
        ``dt`` [s])."""
        n = self.n
        q, dq, q_d, dq_d, ddq_d = (as_vector(x, n, name, "")
                                   for x, name in zip((q, dq, q_d, dq_d, ddq_d), _NAMES, strict=True))
        lam = self.lam
        e, de = q_d - q, dq_d - dq
        r = lam * e + de
        dq_r, ddq_r = dq_d + lam * e, ddq_d + lam * de
        M, C, g = lagrange.dynamics_matrices(self.pm, q, dq)
        th = np.tanh(dq_d / self.width)
        f = self.theta_f
        tau = M @ ddq_r + C @ dq_r + g + dq_d * f[:n] + th * f[n:] + self.kv * (M @ r) + self.kd * r
        sat = np.abs(tau) > self.limit
        tau = np.clip(tau, -self.limit, self.limit)
        if not self.adapt:
            return tau
        r = np.where(sat, 0.0, r)
        grad = np.concatenate([dq_d * r, th * r])
        f += dt * self.gamma_f * (grad - self.kappa * float(np.linalg.norm(r)) * f)
        return tau

    def step(self, q, dq, s: CartesianSample, dt: float) -> np.ndarray:
        """:meth:`guidance` then :meth:`torque`: one control step [N·m]."""
        e_q, dq_d, ddq_d = self.guidance(q, dq, s)
        return self.torque(q, dq, q + e_q, dq_d, ddq_d, dt)


def reference_plant_step(pm: poe.PoEModel, state: list[np.ndarray], tau: np.ndarray, h: float,
                         width: float) -> None:  # fmt: skip
    """One substep of PinocchioPlant's scheme on the Lagrangian formulas (state updated in place)."""
    damping, friction = pm.damping, pm.friction
    if damping is None or friction is None:  # PoEModel.__post_init__ fills both in
        raise ValueError("pm: a PoEModel without damping or friction coefficients")
    q, v, a = state
    qm = q + 0.5 * h * v
    vm = v + 0.5 * h * a
    M, C, g = lagrange.dynamics_matrices(pm, qm, vm)
    t = np.tanh(v / width)
    D = damping + friction / width * (1.0 - t * t)
    rhs = h * (tau - C @ vm - g - damping * v - friction * t)
    dv = np.linalg.solve(M + h * np.diag(D), rhs)
    vn = v + dv
    state[0], state[1], state[2] = qm + 0.5 * h * vn, vn, dv / h


def time_reference(case: Case, n: int, warmup: int) -> tuple[dict[str, dict[str, float]], dict[str, float]]:
    """The reference quantities of ``case`` (``control_step``, ``regressor``, ``kinematics``,
    ``plant_step``), ``n`` calls each after ``warmup`` (wall time), and their :func:`agreement`
    with the fast ones."""
    pm, m, d = case.pm, case.model, case.data
    if pm is None:
        raise ValueError("the numpy formulas need a model of revolute and prismatic joints (case.pm is None)")
    qs, dqs, ss, N = case.q_list, case.dq_list, case.samples, case.N
    ctrl = AdaptiveController(m, init=perturbed_model(m, 0.5, 0), record_subnets=False)
    ref = ReferenceStep(case, ctrl, pm)
    out: dict[str, dict[str, float]] = {}
    out["control_step"] = time_calls(lambda i: ref.step(qs[i % N], dqs[i % N], ss[i % N], PERIOD), n, warmup)

    def regressor(i: int) -> None:
        k = i % N
        _, dq_r, ddq_r = case.targets[k]
        M, C, g = lagrange.dynamics_matrices(pm, qs[k], dqs[k])
        return M @ ddq_r + C @ dq_r + g

    out["regressor"] = time_calls(regressor, n, warmup)
    out["kinematics"] = time_calls(lambda i: poe.tool_kinematics(pm, qs[i % N], dqs[i % N]), n, warmup)
    state = [qs[0].copy(), np.zeros(m.nv), np.zeros(m.nv)]
    tau = [np.zeros(m.nv)]
    width = case.plants["pinocchio"].coulomb_width

    def setup(i: int) -> None:
        tau[0] = hold_torque(m, d, state[0], state[1], qs[i % N])

    out["plant_step"] = time_calls(lambda i: reference_plant_step(pm, state, tau[0], PERIOD, width), n,
                                   warmup, setup)  # fmt: skip
    return out, agreement(case, ref)


def agreement(case: Case, ref: ReferenceStep) -> dict[str, float]:
    """Max relative differences fast vs reference (torque with adaptation off, J̇q̇, regressor)."""
    m, d, fid, pm = case.model, case.data, case.fid, case.pm
    assert pm is not None  # time_reference checked it
    ctrl = AdaptiveController(m, adapt=False, record_subnets=False, effort_limit=np.full(m.nv, 1e9))
    ref = ReferenceStep(case, ctrl, pm)
    ref.limit = ctrl.effort_limit
    worst = {"torque": 0.0, "guidance": 0.0, "kinematics": 0.0}
    for k in range(0, case.N, max(1, case.N // 10)):
        q, dq, s = case.q[k], case.dq[k], case.samples[k]
        gr = case.guidance.update(q, dq, s)
        e_q, dq_d, ddq_d = ref.guidance(q, dq, s)
        x = np.concatenate([gr.e_q, gr.dq_d, gr.ddq_d])
        y = np.concatenate([e_q, dq_d, ddq_d])
        worst["guidance"] = max(worst["guidance"], float(np.abs(x - y).max() / max(1.0, np.abs(x).max())))
        tau = ctrl.torque(q, dq, q + gr.e_q, gr.dq_d, gr.ddq_d, PERIOD)
        tau_ref = ref.torque(q, dq, q + gr.e_q, gr.dq_d, gr.ddq_d, PERIOD)
        scale = max(1.0, np.abs(tau).max())
        worst["torque"] = max(worst["torque"], float(np.abs(tau - tau_ref).max() / scale))
        pin.forwardKinematics(m, d, q, dq, np.zeros(m.nv))
        a = pin.getFrameClassicalAcceleration(m, d, fid, _LWA).vector
        jdq = poe.tool_kinematics(pm, q, dq)[2]
        worst["kinematics"] = max(worst["kinematics"], float(np.abs(a - jdq).max()))
    return worst
