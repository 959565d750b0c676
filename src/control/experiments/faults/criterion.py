"""The a-priori criterion of a matrix, computed before any run (:func:`a_priori`).

For the ``primary`` matrix it is required: for every fault the predicted peak demand ≤ 80 % of
every effort limit (:data:`DEMAND_FRACTION`), the reference's peak |q̇| ≤ 50 % of every velocity
limit (:data:`VELOCITY_FRACTION`), and a gain margin ≥ 2 (:data:`DELAY_MARGIN`) of the
one-period-delayed loop for every mode gain s (the eigenvalues of M⁻¹M̂: K_v = k M̂ scales the
true loop's modes by them, :func:`mode_gain_range`) — which sets ω (:func:`delay_bandwidth`), the
same gains for every fault.  The linear bounds hold for that loop.  For ``stress`` it is
reported, not required: rows beyond it saturate and may fail their (linear) bounds, reported as
failures with the a-priori figure that predicted them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.gains import design_gains, gain_margin
from control.core.safety import SafeController
from control.experiments.faults.bounds import SIGMAS
from control.experiments.faults.catalogue import DURATION, FAULTS, PERIOD, PERTURB, Matrix, faults_of
from youbot_model.dynamics import symmetrised
from youbot_model.perturb import perturbed_model
from youbot_model.validation import as_seed

__all__ = ["DELAY_MARGIN", "DEMAND_FRACTION", "VELOCITY_FRACTION", "a_priori", "delay_bandwidth",
           "delayed_margin", "mode_gain_range"]

#: The a-priori criterion of the primary matrix: for every fault the predicted peak demand ≤
#: DEMAND_FRACTION of every effort limit, the reference's peak |q̇| ≤ VELOCITY_FRACTION of every
#: velocity limit, and the one-period-delayed loop's gain margin ≥ DELAY_MARGIN for every mode
#: gain the model error allows.
DEMAND_FRACTION, VELOCITY_FRACTION, DELAY_MARGIN = 0.8, 0.5, 2.0


def mode_gain_range(truth: pin.Model, believed: pin.Model, Q: np.ndarray) -> tuple[float, float]:
    """min and max eigenvalue of M(q)⁻¹ M̂(q) over the configurations ``Q``: the factors by which
    K_v = k M̂ scales the true loop's modes (1 with a correct model)."""
    d0, d1 = truth.createData(), believed.createData()
    lo, hi = math.inf, 0.0
    for q in Q:
        M, Mh = symmetrised(pin.crba(truth, d0, q)), symmetrised(pin.crba(believed, d1, q))
        ev = np.linalg.eigvals(np.linalg.solve(M, Mh)).real
        lo, hi = min(lo, float(ev.min())), max(hi, float(ev.max()))
    return lo, hi


def delayed_margin(omega: float, period: float, s_range: tuple[float, float], n: int = 21) -> float:
    """The smallest gain margin of the one-period-delayed sampled loop with λ = ω, k = s ω over
    mode gains s in ``s_range`` (:func:`control.core.gains.design_gains` with ``delay_steps=1`` at s = 1)."""
    return min(gain_margin(omega, s * omega, period, 1) for s in np.linspace(*s_range, n))


def delay_bandwidth(period: float, s_range: tuple[float, float], margin: float = DELAY_MARGIN,
                    step: float = 5.0) -> float:  # fmt: skip
    """The largest ω on a grid of ``step`` rad/s whose delayed loop keeps a gain margin ≥ ``margin``
    for every mode gain in ``s_range``."""
    w = step
    while delayed_margin(w + step, period, s_range) >= margin:
        w += step
    return w


def _governed(reference: Any, believed: pin.Model, times: np.ndarray) -> np.ndarray:
    """(N, 3, nv) q_d, q̇_d, q̈_d of ``reference`` after the SafeController's governor (it depends on
    the reference and the time only, so it is known before the run)."""

    class _Null:
        nv = believed.nv

        def torque(self, *a):  # pragma: no cover - never called
            raise AssertionError

    safe = SafeController(_Null(), believed, period=PERIOD)
    s = reference.sample_many(times) if hasattr(reference, "sample_many") else None
    out = np.empty((len(times), 3, believed.nv))
    for i, t in enumerate(times):
        x: tuple[np.ndarray, np.ndarray, np.ndarray]  # q_d, dq_d, ddq_d
        x = (s.q[i], s.dq[i], s.ddq[i]) if s is not None else tuple(reference.sample(float(t)))
        out[i] = safe.govern_reference(float(t), *x, PERIOD)
    return out


def a_priori(matrix: Matrix, seed: int = 0, faults: Sequence[str] | None = None) -> dict[str, Any]:
    """The criterion of the matrix, computed before any run (the reference, the true and the
    believed model, the faults' definitions).

    The predicted demand of a fault, per joint, is the peak over the reference of
    |RNEA(q_d, q̇_d, q̈_d)| of the true robot with the fault's payload (from its time), plus its
    friction ``friction_scale·(d |q̇_d| + c [q̇_d ≠ 0])``, plus |Jᵀ F| of its push, plus the
    feedback's part the fault drives: the noise's 5σ, k·‖M̂ᵢ‖₂·√((λσ_q)² + σ_q̇²), and its
    quantisation k λ ‖M̂ᵢ‖₁ Δ/2 (M̂ the believed inertia); the hold faults add the hold torque
    |ĝ(q_d)| of the believed model; the limit fault uses the governed reference.  What it leaves out
    (the transient while the adaptation learns the ±50 % model, and the recovery after a hold) is
    what the remaining 1 − DEMAND_FRACTION of the limits is for.

    Returns:
        ``bandwidth`` [rad/s] (chosen by :func:`delay_bandwidth` when the matrix has none),
        ``mode_gain_range`` (of M⁻¹M̂ along the reference and at 200 random configurations, widened
        to [1 − p, 1 + p]), ``delay_margin`` (worst over that range) and ``delay_margin_nominal``
        (s = 1), ``velocity_ratio`` (peak |q̇_d| / velocity limit, the worst joint and fault),
        ``faults``: per fault ``demand_ratio``, ``joint`` (the worst), ``ratios`` (every joint);
        ``passed`` (every figure within the criterion).
    """
    seed = as_seed(seed)
    robot = ym.load("fixed", "kuka")
    truth = robot.model
    believed = perturbed_model(truth, PERTURB, seed)
    base = matrix.reference(truth)
    times = np.arange(0.0, DURATION, PERIOD)
    s = base.sample_many(times)
    rng = np.random.default_rng(seed)
    lo_q, hi_q = truth.lowerPositionLimit, truth.upperPositionLimit
    Q = np.concatenate([s.q[::40], rng.uniform(lo_q, hi_q, (200, truth.nv))])
    g_lo, g_hi = mode_gain_range(truth, believed, Q)
    s_range = (min(1.0 - PERTURB, g_lo), max(1.0 + PERTURB, g_hi))
    w = matrix.bandwidth if matrix.bandwidth is not None else delay_bandwidth(PERIOD, s_range)
    nominal = design_gains(w, 1.0, PERIOD, delay_steps=1)
    lam = k = w
    names = list(faults) if faults else list(FAULTS)
    table = faults_of(matrix)
    out: dict[str, Any] = {"bandwidth": w, "period_s": PERIOD, "perturb": PERTURB,
                           "mode_gain_range": [g_lo, g_hi], "mode_gain_design_range": list(s_range),
                           "delay_margin": delayed_margin(w, PERIOD, s_range),
                           "delay_margin_nominal": nominal.gain_margin,
                           "demand_fraction": DEMAND_FRACTION, "velocity_fraction": VELOCITY_FRACTION,
                           "delay_margin_required": DELAY_MARGIN, "faults": {}}  # fmt: skip
    d0, d1 = truth.createData(), believed.createData()
    every = 2
    vel_worst, vel_joint = 0.0, 0
    for name in names:
        f = table[name]
        ref = f.reference(base, truth, matrix) if f.reference else base
        if name == "limit":
            G = _governed(ref, believed, times)
            Qd, DQd, DDQd = G[:, 0], G[:, 1], G[:, 2]
        elif ref is base:
            Qd, DQd, DDQd = s.q, s.dq, s.ddq
        else:
            r = ref.sample_many(times)
            Qd, DQd, DDQd = r.q, r.dq, r.ddq
        vr = np.abs(DQd).max(axis=0) / truth.velocityLimit
        if vr.max() > vel_worst:
            vel_worst, vel_joint = float(vr.max()), int(np.argmax(vr))
        heavy, t_pay = None, math.inf
        for ev in f.sim.get("payloads", ()):
            heavy, t_pay = truth.copy(), ev.t
            fr = heavy.frames[heavy.getFrameId(ev.frame)]
            heavy.inertias[fr.parentJoint] = heavy.inertias[fr.parentJoint] + pin.Inertia(
                ev.mass, fr.placement.translation, np.zeros((3, 3)))
        dh = heavy.createData() if heavy is not None else None
        pushes = f.sim.get("disturbances", ())
        sq, sdq, dqz = f.sim.get("noise_q", 0.0), f.sim.get("noise_dq", 0.0), f.sim.get("quantization", 0.0)
        hold = f.expect == "safe-hold"
        worst = np.zeros(truth.nv)
        for i in range(0, len(times), every):
            q, dq, ddq, t = Qd[i], DQd[i], DDQd[i], times[i]
            tau = (pin.rnea(heavy, dh, q, dq, ddq) if t >= t_pay else pin.rnea(truth, d0, q, dq, ddq)).copy()
            tau += f.friction_scale * (truth.damping * dq + truth.friction * np.sign(dq))
            for p in pushes:
                if p.active(float(t)):
                    J = pin.computeFrameJacobian(truth, d0, q, truth.getFrameId(p.frame),
                                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)  # fmt: skip
                    tau -= J.T @ np.asarray(p.wrench, dtype=np.float64)
            dem = np.abs(tau)
            if sq or sdq or dqz:
                Mh = symmetrised(pin.crba(believed, d1, q))
                dem += k * (SIGMAS * np.linalg.norm(Mh, axis=1) * math.hypot(lam * sq, sdq)
                            + lam * np.abs(Mh).sum(axis=1) * dqz / 2)  # fmt: skip
            if hold:
                dem = np.maximum(dem, np.abs(pin.computeGeneralizedGravity(believed, d1, q)))
            worst = np.maximum(worst, dem)
        ratios = worst / truth.effortLimit
        j = int(np.argmax(ratios))
        out["faults"][name] = {"demand_ratio": float(ratios[j]), "joint": truth.names[j + 1],
                               "ratios": ratios.tolist(), "velocity_ratio": float(vr.max())}  # fmt: skip
    out["velocity_ratio"], out["velocity_joint"] = vel_worst, truth.names[vel_joint + 1]
    out["passed"] = bool(all(v["demand_ratio"] <= DEMAND_FRACTION for v in out["faults"].values())
                         and vel_worst <= VELOCITY_FRACTION and out["delay_margin"] >= DELAY_MARGIN)
    return out
