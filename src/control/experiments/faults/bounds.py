"""Each fault's bound on the joint error, derived before (or independently of) the faulty run.

The bounds come from the sampled error dynamics of one joint-space mode with the designed gains
(:mod:`~control.experiments.faults.loop`).  A fault's extra acceleration ``M⁻¹ Δτ`` (true M, the
reference's states) through ``‖g‖₁`` bounds its extra error; it is added to ``e_ref``, the
fault-free run's maximum joint error on the same plant and matrix.  The adaptation only reduces
such errors (it learns the load), saturation can increase them: a run whose demand saturates may
exceed its bound, and is then reported as failed.  Each bound returns its reason with its value.

Two bounds take the coupling of the ±50 % model into account (corrected after the first run,
see the notes of :func:`~control.experiments.faults.report.render_markdown`): :func:`bound_noise`
runs the feedback noise through the coupled sampled loop with P = M⁻¹M̂ frozen along the
reference (:func:`~control.experiments.faults.loop.noise_propagation`: σ_e per joint from its
discrete Lyapunov equation; the adaptation's integration of the noise is not bounded), and
:func:`bound_friction` charges no extra Coulomb friction to a joint whose reference is at rest
and whose fault-free friction already holds it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from control.core.safety import SafeController
from control.experiments.faults.loop import Loop, noise_propagation, sampled_loop
from youbot_model.dynamics import symmetrised

if TYPE_CHECKING:
    from control.experiments.faults.catalogue import Fault

__all__ = ["SIGMAS", "Bound", "Context", "bound_delay", "bound_drop", "bound_friction", "bound_hold",
           "bound_jitter", "bound_limit", "bound_noise", "bound_payload", "bound_push"]

#: Gaussian peaks: 5σ (a 5σ excursion has probability 5.7e-7 per sample; ~2e4 joint samples per run).
SIGMAS = 5.0


class Context(NamedTuple):
    """What a bound is derived from (all before or independent of the faulty run).

    Attributes:
        truth: the plant's model [SI]; believed: the controller's (the hold's gravity).
        loop: the sampled loop at the nominal period; gains: (λ, k) [1/s].
        period: T [s]; duration [s].
        times, Q, DQ, DDQ: the (fault's) reference at the control times [s, rad, rad/s, rad/s²].
        e_ref: max joint error of the fault-free run on the same plant [rad].
        du_ref: max over the fault-free run of ‖M⁻¹(τ_k − τ_{k−1})‖∞: the per-period change of
            the commanded acceleration [rad/s²].
        safety: the SafeController of the run (its margins and recovery).
        ref_log: the fault-free run's log (its reference rows and torques).
    """

    truth: pin.Model
    believed: pin.Model
    loop: Loop
    period: float
    duration: float
    times: np.ndarray
    Q: np.ndarray
    DQ: np.ndarray
    DDQ: np.ndarray
    e_ref: float
    du_ref: float
    safety: SafeController
    ref_log: dict[str, Any]


#: ``f(context, fault) -> (bound [rad], reason)``.
Bound = Callable[[Context, "Fault"], tuple[float, str]]


def _load(ctx: Context, rows: np.ndarray, dtau: Callable[[int], np.ndarray], what: str,
          absolute: bool = False) -> tuple[float, str]:  # fmt: skip
    """e_ref + ‖g‖₁·max‖M⁻¹Δτ‖∞ over the fault-free run's log ``rows`` (true M at q_d), and the
    demand that predicts: the fault-free torque plus Δτ against the effort limits.

    ``dtau(i)``: the fault's extra joint torque [N·m] at row i; ``absolute``: a bound for every
    sign, |M⁻¹| |Δτ| and |τ| + |Δτ|."""
    model, data, log = ctx.truth, ctx.truth.createData(), ctx.ref_log
    Q, tau, lim = log["q_d"], log["tau"], model.effortLimit
    acc, demand = 0.0, np.zeros(model.nv)
    for i in rows.tolist():
        Minv = np.linalg.inv(symmetrised(pin.crba(model, data, Q[i])))
        d = dtau(i)
        a = np.abs(Minv) @ np.abs(d) if absolute else np.abs(Minv @ d)
        acc = max(acc, float(a.max()))
        demand = np.maximum(demand, np.abs(tau[i]) + np.abs(d) if absolute else np.abs(tau[i] + d))
    ratio = demand / lim
    j = int(np.argmax(ratio))
    extra = ctx.loop.l1 * acc
    note = (f"; predicted peak demand {ratio[j]:.2f}× the effort limit of {model.names[j + 1]}"
            + (" — beyond it, and the bound holds for the unsaturated loop only" if ratio[j] > 1 else ""))
    return ctx.e_ref + extra, (f"e_ref + ‖g‖₁·max‖M⁻¹Δτ‖∞ = {ctx.e_ref:.3g} + {ctx.loop.l1:.3g} s²·"
                               f"{acc:.3g} rad/s² ({what}, adaptation off){note}")  # fmt: skip


def bound_noise(ctx: Context, f: Fault) -> tuple[float, str]:
    """Encoder noise σ_q [rad], velocity noise σ_q̇ [rad/s] and quantisation Δ [rad] (``f.sim``):
    e_ref + max_j(5σ_e,j + ℓ1_j·Δ/2) [rad] through the coupled sampled loop."""
    sq, sdq, dq = f.sim["noise_q"], f.sim["noise_dq"], f.sim["quantization"]
    L = ctx.loop
    a, b = L.lam + L.k, L.lam * L.k
    sigma1 = L.l2 * math.hypot(b * sq, a * sdq)  # the first derivation's: one mode, P = I
    sig, l1, rho = noise_propagation(ctx.truth, ctx.believed, ctx.Q, L.lam, L.k, ctx.period, sq, sdq,
                                     damping_gain=getattr(ctx.safety.controller, "damping_gain", None))
    if rho >= 1.0:
        return 0.0, f"the coupled sampled loop is unstable somewhere on the reference (ρ = {rho:.3f})"
    per = SIGMAS * sig + l1 * dq / 2
    j = int(np.argmax(per))
    return ctx.e_ref + float(per[j]), (
        f"e_ref + max_j(5σ_e,j + ℓ1_j·Δ/2) = {ctx.e_ref:.3g} + 5·{sig[j]:.3g} + {l1[j] * dq / 2:.3g} "
        f"({ctx.truth.names[j + 1]}): the measurement noise through the coupled sampled loop, "
        f"x⁺ = (Φ − ΓP[bI, aI]) x + ΓP[bI, aI](n_q, n_q̇) with P = M⁻¹M̂ (true and believed inertia, "
        f"K_v = k M̂) frozen at every 20th reference sample: σ_e,j from its discrete Lyapunov equation, "
        f"ℓ1_j of its impulse response from n_q (max over the reference; the first derivation, one "
        f"decoupled mode with P = I, gave σ_e = {sigma1:.3g}); weights frozen, the adaptation's "
        "integration of the noise and the plant's stick-slip at velocity reversals are not bounded")


def bound_drop(ctx: Context, f: Fault) -> tuple[float, str]:
    """Lost samples: e_ref + ‖g‖₁·Δu [rad], the held torque an input error ≤ the fault-free run's
    largest per-period change Δu [rad/s²] of M⁻¹τ."""
    extra = ctx.loop.l1 * ctx.du_ref
    return ctx.e_ref + extra, (f"e_ref + ‖g‖₁·Δu = {ctx.e_ref:.3g} + {ctx.loop.l1:.3g}·{ctx.du_ref:.3g}: "
                               "each lost sample holds the previous torque one period, an input error ≤ the "
                               "largest per-period change Δu of M⁻¹τ of the fault-free run")  # fmt: skip


def bound_delay(ctx: Context, f: Fault) -> tuple[float, str]:
    """A one-period actuator delay: e_ref amplified by the delayed loop's ℓ1 norm, plus the late
    feed-forward as an input error ≤ Δu [rad]; 0 with its reason when the delayed loop is unstable."""
    L1 = sampled_loop(ctx.loop.lam, ctx.loop.k, ctx.period, delay=1)
    if not math.isfinite(L1.l1):
        return 0.0, f"the delayed sampled loop is unstable (ρ = {L1.spectral_radius:.3f})"
    amp = L1.l1 / ctx.loop.l1
    extra = L1.l1 * ctx.du_ref
    return ctx.e_ref * amp + extra, (
        f"e_ref·‖g₁‖₁/‖g‖₁ + ‖g₁‖₁·Δu = {ctx.e_ref:.3g}·{amp:.3g} + {L1.l1:.3g}·{ctx.du_ref:.3g}: the "
        f"delayed loop (ρ = {L1.spectral_radius:.3f}) amplifies the model-error disturbance by its ℓ1 norm "
        "and the late feed-forward is an input error ≤ Δu")


def bound_jitter(ctx: Context, f: Fault) -> tuple[float, str]:
    """Period jitter ±J [s] (``f.sim["jitter"]``): the worst sampled loop of T ± J and the torque
    held up to J longer [rad]."""
    J = f.sim["jitter"]
    worst = max((sampled_loop(ctx.loop.lam, ctx.loop.k, T) for T in (ctx.period - J, ctx.period + J)),
                key=lambda L: L.l1)  # fmt: skip
    amp = worst.l1 / ctx.loop.l1
    extra = worst.l1 * ctx.du_ref * J / ctx.period
    return ctx.e_ref * amp + extra, (
        f"e_ref·‖g(T±J)‖₁/‖g(T)‖₁ + ‖g(T±J)‖₁·Δu·J/T = {ctx.e_ref:.3g}·{amp:.3g} + {extra:.3g}: the worst "
        f"sampled loop (T = {worst.period * 1e3:g} ms, ρ = {worst.spectral_radius:.3f}), and the torque held "
        "up to J longer")


def bound_payload(ctx: Context, f: Fault) -> tuple[float, str]:
    """A payload picked up (``f.sim["payloads"][0]``): its gravity and inertia along the reference
    as an extra torque through ‖g‖₁ [rad]."""
    ev = f.sim["payloads"][0]
    heavy = ctx.truth.copy()
    fr = heavy.frames[heavy.getFrameId(ev.frame)]
    heavy.inertias[fr.parentJoint] = heavy.inertias[fr.parentJoint] + pin.Inertia(
        ev.mass, fr.placement.translation, np.zeros((3, 3)))
    d0, d1 = ctx.truth.createData(), heavy.createData()
    log = ctx.ref_log
    Q, DQ, DDQ = log["q_d"], log["dq_d"], log["ddq_d"]
    rows = np.flatnonzero(log["t"] >= ev.t)[::2]
    return _load(ctx, rows, lambda i: pin.rnea(heavy, d1, Q[i], DQ[i], DDQ[i])
                 - pin.rnea(ctx.truth, d0, Q[i], DQ[i], DDQ[i]),
                 f"the {ev.mass:g} kg payload's gravity and inertia along the reference")  # fmt: skip


def bound_friction(ctx: Context, f: Fault) -> tuple[float, str]:
    """The extra friction (s − 1)·(d q̇ + c σ(q̇)) of a ``friction_scale`` s: on a moving joint an
    input ≤ (s − 1)(d |q̇_d| + c); a joint whose reference is at rest (q̇_d ≡ 0) gets none of it
    when the fault-free plant's Coulomb friction already holds it — the torque that holds it,
    |RNEA_j(q_d, q̇_d, q̈_d) − τ_j| of the fault-free run, below c_j: a Coulomb friction opposes
    motion and supplies only that torque, so a larger c changes nothing while the joint is held."""
    s = f.friction_scale - 1.0
    model, log = ctx.truth, ctx.ref_log
    d, c = model.damping * s, model.friction * s
    Qd, DQ, DDQ, tau = log["q_d"], log["dq_d"], log["ddq_d"], log["tau"]
    rows = np.arange(0, len(DQ), 2)
    data = model.createData()
    need = np.zeros(model.nv)
    for i in rows.tolist():
        need = np.maximum(need, np.abs(pin.rnea(model, data, Qd[i], DQ[i], DDQ[i]) - tau[i]))
    held = (np.abs(DQ).max(axis=0) == 0.0) & (need < model.friction)
    what = f"the extra viscous + Coulomb friction, {s:g}× the model's, along the reference"
    if held.any():
        names = ", ".join(model.names[int(j) + 1] for j in np.flatnonzero(held))
        what += (f"; none on {names} (q̇_d ≡ 0, held by its Coulomb friction: the holding torque "
                 f"{need[held].max():.2g} N·m < c = {model.friction[held].min():g} N·m), only the "
                 "coupling of the others reaches it")
    return _load(ctx, rows, lambda i: np.where(held, 0.0, d * np.abs(DQ[i]) + c), what, absolute=True)


def bound_push(ctx: Context, f: Fault) -> tuple[float, str]:
    """A push (``f.sim["disturbances"][0]``): its joint torque Jᵀ F over the push window through
    ‖g‖₁ [rad]."""
    dist = f.sim["disturbances"][0]
    model, data = ctx.truth, ctx.truth.createData()
    fid = model.getFrameId(dist.frame)
    w = np.asarray(dist.wrench, dtype=np.float64)
    log = ctx.ref_log
    rows = np.flatnonzero((log["t"] >= dist.t_start) & (log["t"] < dist.t_end))
    Q = log["q_d"]

    def tau(i: int) -> np.ndarray:
        J = pin.computeFrameJacobian(model, data, Q[i], fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J.T @ w

    return _load(ctx, rows, tau, f"the {np.linalg.norm(w[:3]):g} N push, Jᵀ F")


def bound_limit(ctx: Context, f: Fault) -> tuple[float, str]:
    """A reference into a joint limit: the governed reference brakes at the SafeController's
    deceleration a [rad/s²], an acceleration step the believed inertia gets wrong by at most half
    [rad]."""
    safety, L = ctx.safety, ctx.loop
    a = safety.reference_deceleration
    ad = float(np.abs(ctx.DDQ).max())
    extra = 0.5 * L.l1 * (a + ad)
    return ctx.e_ref + extra, (
        f"e_ref + ½‖g‖₁·(a + max|q̈_d|) = {ctx.e_ref:.3g} + ½·{L.l1:.3g}·({a:g} + {ad:.3g}): the governed "
        "reference brakes at a (fed forward), an acceleration step the believed inertia (±50 %) "
        "gets wrong by at most half; q stays inside its limits while this is below the reference "
        f"margin {safety.reference_margin:g} rad")


def bound_hold(ctx: Context, f: Fault) -> tuple[float, str]:
    """A hold of M periods (one bad sample, then M − 1 good ones): the arm under ĝ drifts from the
    reference, then the loop resumes from that deviation [rad]."""
    safety = ctx.safety
    th = safety.recovery_samples * ctx.period
    v = float(np.abs(ctx.DQ).max())
    ad = float(np.abs(ctx.DDQ).max())
    model, believed = ctx.truth, ctx.believed
    d0, d1 = model.createData(), believed.createData()
    Q, DQ = ctx.Q[::4], ctx.DQ[::4]
    zero = np.zeros(model.nv)
    ah = 0.0  # the arm's acceleration under the hold torque: M⁻¹(ĝ − g − c), friction only brakes
    for i in range(len(Q)):
        free = pin.rnea(model, d0, Q[i], DQ[i], zero) - pin.computeGeneralizedGravity(believed, d1, Q[i])
        ah = max(ah, float(np.abs(np.linalg.solve(symmetrised(pin.crba(model, d0, Q[i])), free)).max()))
    dv = 2 * v + (ad + ah) * th
    de = (2 * v + (ad + ah) * th / 2) * th
    L = ctx.loop
    extra = L.peak_e * de + L.peak_v * dv
    return ctx.e_ref + extra, (
        f"e_ref + peak_e·δe + peak_v·δė = {ctx.e_ref:.3g} + {L.peak_e:.3g}·{de:.3g} + "
        f"{L.peak_v:.3g}·{dv:.3g}: "
        f"a hold of {safety.recovery_samples} periods ({th * 1e3:g} ms) under ĝ: |ė| ≤ 2 max|q̇_d| + "
        f"(max|q̈_d| + max|M⁻¹(g + c − ĝ)|)·t_h = 2·{v:.3g} + ({ad:.3g} + {ah:.3g})·t_h, then the loop "
        "resumes from (δe, δė)")
