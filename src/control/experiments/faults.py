"""Fault injection (issue 9): named faults as data, run on both plants behind the
:class:`~control.core.safety.SafeController`, each checked against a bound derived before the run.

::

    python tools/faults.py --out out/faults                  # both matrices: every fault × plant
    python tools/faults.py --readme README.md --out docs     # ... and the README's table
    rows = run_matrix(["nan", "drop"], plants=["pinocchio"], duration=7.0, matrix="primary")

**Two matrices** (:data:`MATRICES`), the same faults, the adaptive controller with every body's
mass, lever and inertia off by up to ±50 % (friction unknown) at the thesis hardware's period
T = 2.5 ms, wrapped in a ``SafeController`` with ``policy="hold"`` (``on_missed="clamp"``), 10 s
per run (one period of the excitation):

* ``primary``: a tracking task with headroom, chosen by an a-priori criterion (:func:`a_priori`,
  computed before any run and printed in the tables): for every fault the predicted peak demand
  ≤ 80 % of every effort limit, the reference's peak |q̇| ≤ 50 % of every velocity limit, and a
  gain margin ≥ 2 of the one-period-delayed loop for every mode gain s (the eigenvalues of
  M⁻¹M̂, K_v = k M̂ scales the true loop's modes by them) — which sets ω
  (:func:`delay_bandwidth`), the same gains for every fault.  The reference is
  :func:`control.experiments.scenarios.moderate_reference`; the noise is one encoder tick of the youBot; the
  ``limit`` fault drives arm_joint_4 past its lower limit.  The linear bounds below hold for
  this loop: the tool's exit status is its verdict.
* ``stress``: ``frantic`` (the hardware demo's excitation) at ω = 150 rad/s, at the torque
  limits: the criterion is reported, not required; rows beyond it saturate and may fail their
  (linear) bounds — reported as failures, with the a-priori figure that predicted them.

The fault ``none`` is the fault-free run of the same plant and matrix: its maximum joint error
``e_ref`` is the base of the other bounds.

**How each fault is applied** (:data:`FAULTS`):

* ``noise``: encoder noise σ_q, the velocity noise of a two-sample difference σ_q̇ = √2 σ_q / T,
  quantisation Δ (:class:`~control.sim.simulation.SimConfig` fields): σ_q = Δ = 2.2e-5 rad (primary:
  one tick of the youBot's wrist encoder, 4000 ticks per motor turn through 1:71) or 1e-4 rad
  (stress: 4.5-10 ticks, pessimistic);
* ``drop``: every 10th sample lost (the ``sensor`` hook of :func:`~control.sim.simulation.simulate`
  returns None): the controller is not called, the plant keeps the previous torque for that
  period, the next call gets dt = 2T — a missed cycle for the watchdog (budget 1.5 T), which the
  ``SafeController`` passes on clamped to 1.5 T;
* ``delay``: every torque applied one period late (the ``actuator`` hook);
* ``jitter``: periods uniform in 2.5 ± 1 ms (the controller is told each true dt);
* ``payload``: 0.5 kg picked up at the tool at t = 5 s (:class:`~control.sim.simulation.PayloadEvent`);
* ``friction``: the plant's damping and Coulomb friction twice the model's (``friction_scale=2``);
* ``push``: 5 N at the tool (3 N sideways, 4 N down) for 0.3 s from t = 5 s;
* ``limit``: from t = 3 s the reference of one joint (primary: ``arm_joint_4``, lower limit, 4 s
  ramp; stress: ``arm_joint_2``, upper limit, 2 s) is shifted (quintic ramp) until all of it lies
  at least 0.1 rad beyond the limit: the ``SafeController`` keeps q_d 0.05 rad
  inside the limits, so the joint waits there; unguarded, MuJoCo would press the joint into its
  end stop, and the Pinocchio plant, which has none, would let it pass through its limit;
* ``nan``: a NaN in the measured ``arm_joint_2`` angle at t = 3 s and 6 s (the safe state);
* ``range``: ``arm_joint_3`` read 1 rad beyond its upper limit at t = 3 s, ``arm_joint_4``'s velocity
  read 50 rad/s at t = 6 s (the safe state);
* ``nan-raise``: the NaN of ``nan`` under ``policy="raise"``: the run stops at t = 3 s.

**The bounds** come from the sampled error dynamics of one joint-space mode with the designed
gains (:func:`control.core.gains.sampled_error_matrix`: ë + (λ+k) ė + λk e = d with the torque held over
a period), which the inertia-shaped feedback gives every joint with a correct model: ``g`` is the
error's response to a unit acceleration disturbance d held over one period, ``‖g‖₁`` its ℓ1 norm
(a bound on the error under any |d| ≤ 1 rad/s²) and ``‖g‖₂`` its ℓ2 norm (the error's standard
deviation under unit white d).  A fault's extra acceleration ``M⁻¹ Δτ`` (true M, the reference's
states) through ``‖g‖₁`` bounds its extra error; it is added to ``e_ref``.  The adaptation only
reduces such errors (it learns the load), saturation can increase them: a run whose demand
saturates may exceed its bound, and is then reported as failed.  Each bound's reason is in its
row (:func:`run_matrix`) and in the README's table.

Two bounds take the coupling of the ±50 % model into account (corrected after the first run, see
:func:`_derivation_notes`): ``noise`` runs the feedback noise through the coupled sampled loop with
P = M⁻¹M̂ frozen along the reference (:func:`noise_propagation`: σ_e per joint from its discrete
Lyapunov equation; the adaptation's integration of the noise is not bounded), and ``friction``
charges no extra Coulomb friction to a joint whose reference is at rest and whose fault-free
friction already holds it (:func:`_bound_friction`).
"""

from __future__ import annotations

import json
import logging
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.experiments import scenarios
from control.core.gains import _gain_margin, design_gains, sampled_error_matrix
from control.core.safety import KINDS, SafeController
from control.sim.simulation import Disturbance, PayloadEvent, SimConfig, SimResult, simulate
from control.core.trajectories import JointSample
from youbot_model.exceptions import LogError, OptionError, SafetyError, UnknownNameError
from youbot_model.perturb import perturbed_model
from control.apps.parser import USER_ERRORS, report_user_error
from youbot_model.validation import as_seed

__all__ = ["FAULTS", "MATRICES", "PLANTS", "Fault", "Matrix", "a_priori", "delay_bandwidth", "faults_of",
           "load_doc", "main", "noise_propagation", "render_markdown", "render_readme", "render_table",
           "run_fault", "run_matrix", "update_readme"]

#: The controller period [s] (the thesis hardware's) and the duration [s] of every run.
PERIOD, DURATION = 2.5e-3, 10.0
#: The parameter error of the controller's model (every body's mass, lever, inertia ±50 %).
PERTURB = 0.5
#: The a-priori criterion of the primary matrix: for every fault the predicted peak demand ≤
#: DEMAND_FRACTION of every effort limit, the reference's peak |q̇| ≤ VELOCITY_FRACTION of every
#: velocity limit, and the one-period-delayed loop's gain margin ≥ DELAY_MARGIN for every mode
#: gain the model error allows.
DEMAND_FRACTION, VELOCITY_FRACTION, DELAY_MARGIN = 0.8, 0.5, 2.0
PLANTS = scenarios.PLANTS
#: The README's markers around the generated table.
MARKERS = ("<!-- fault-matrix:start -->", "<!-- fault-matrix:end -->")
#: Gaussian peaks: 5σ (a 5σ excursion has probability 5.7e-7 per sample; ~2e4 joint samples per run).
SIGMAS = 5.0


# ------------------------------------------------------------------------- the linear loop


class Loop(NamedTuple):
    """The sampled error dynamics of one mode (see the module docstring).

    Attributes:
        lam, k: the gains Λ = λI [1/s], K_v = k M̂ [1/s]; a = λ + k, b = λk.
        period: T [s]; delay: torque applied this many periods late (0, 1).
        g: the error [rad] per unit acceleration [rad/s²] held over period 0, at periods 0, 1, ...
        l1, l2: ‖g‖₁, ‖g‖₂ [rad per rad/s²].
        peak_e: max over time of the free error from e(0) = 1 (ė(0) = 0) [rad per rad].
        peak_v: max of the free error from ė(0) = 1 rad/s (e(0) = 0) [rad per rad/s].
        spectral_radius: of the sampled loop (< 1: stable).
    """

    lam: float
    k: float
    period: float
    delay: int
    g: np.ndarray
    l1: float
    l2: float
    peak_e: float
    peak_v: float
    spectral_radius: float


def sampled_loop(lam: float, k: float, period: float, delay: int = 0) -> Loop:
    """:class:`Loop` of gains ``lam``, ``k`` [1/s] at ``period`` [s] (``delay`` 0 or 1 periods)."""
    A = sampled_error_matrix(lam, k, period, delay)
    rho = float(np.abs(np.linalg.eigvals(A)).max())
    if rho >= 1.0:
        return Loop(lam, k, period, delay, np.full(1, np.inf), math.inf, math.inf, math.inf, math.inf, rho)
    T = period
    n = A.shape[0]
    steps = int(min(2e6, math.ceil(math.log(1e-12) / math.log(rho)) + 10))
    B = np.zeros(n)
    B[:2] = T * T / 2, T

    def run(x: np.ndarray) -> np.ndarray:
        out = np.empty(steps)
        for j in range(steps):
            out[j] = x[0]
            x = A @ x
        return out

    g = np.concatenate([[0.0], run(B)])
    x_e, x_v = np.zeros(n), np.zeros(n)
    x_e[0], x_v[1] = 1.0, 1.0
    if delay:  # the held input of the delayed loop starts as the feedback of the initial state
        x_e[2], x_v[2] = -lam * k, -(lam + k)
    return Loop(lam, k, period, delay, g, float(np.abs(g).sum()), float(np.sqrt(g @ g)),
                float(np.abs(run(x_e)).max()), float(np.abs(run(x_v)).max()), rho)  # fmt: skip


# ------------------------------------------------------------------------- the injections


class DropEvery:
    """``sensor`` hook: the sample of every period k with k % n == n − 1 is lost (None)."""

    def __init__(self, n: int):
        self.n = int(n)

    def __call__(self, k: int, t: float, q: np.ndarray, dq: np.ndarray):
        return None if k % self.n == self.n - 1 else (q, dq)

    def expected_drops(self, K: int) -> int:
        """Samples lost among K periods, and (equal when the last is not lost) missed cycles."""
        return K // self.n


class Corrupt:
    """``sensor`` hook: at the given periods, set a joint's measured q [rad] or q̇ [rad/s].

    Args:
        at: ``{k: (field, joint, value)}`` with field ``"q"`` or ``"dq"``; ``value`` a number, or
            ``("beyond_upper", x)``: x [rad] beyond the joint's upper limit.
        upper: the joint limits [rad] for "beyond_upper".
    """

    def __init__(self, at: dict[int, tuple[str, int, object]], upper: np.ndarray):
        self.at, self.upper = dict(at), np.asarray(upper)

    def __call__(self, k: int, t: float, q: np.ndarray, dq: np.ndarray):
        hit = self.at.get(k)
        if hit is None:
            return q, dq
        name, j, value = hit
        if isinstance(value, tuple):
            value = float(self.upper[j] + value[1])
        q, dq = q.copy(), dq.copy()
        (q if name == "q" else dq)[j] = value
        return q, dq


class DelayOne:
    """``actuator`` hook: the torque applied in period k is the command of period k − 1 (the first
    command is applied at once: the driver starts from it)."""

    def __init__(self):
        self.prev: np.ndarray | None = None

    def __call__(self, k: int, t: float, tau: np.ndarray) -> np.ndarray:
        out = tau if self.prev is None else self.prev
        self.prev = tau.copy()
        return out


class IntoLimit:
    """A joint reference with one joint shifted, from ``t0`` [s] over ``ramp`` [s] (quintic
    smoothstep, zero velocity and acceleration at both ends), by ``shift`` [rad]."""

    def __init__(self, reference: Any, joint: int, shift: float, t0: float, ramp: float):
        self.ref, self.joint, self.shift, self.t0, self.ramp = reference, joint, shift, t0, ramp

    def sample(self, t: float) -> JointSample:
        s = self.ref.sample(t)
        x = min(max((t - self.t0) / self.ramp, 0.0), 1.0)
        A, R = self.shift, self.ramp
        q, dq, ddq = s.q.copy(), s.dq.copy(), s.ddq.copy()
        q[self.joint] += A * x**3 * (10 - 15 * x + 6 * x * x)
        dq[self.joint] += A / R * 30 * x * x * (1 - x) ** 2
        ddq[self.joint] += A / R**2 * 60 * x * (1 - x) * (1 - 2 * x)
        return JointSample(q, dq, ddq)


# ------------------------------------------------------------------------- the two matrices


class Matrix(NamedTuple):
    """A fault matrix: the task every fault is run on.

    Attributes:
        name, title: ``"primary"`` / ``"stress"`` and the table's heading.
        reference: ``f(model) -> joint reference`` (``sample``, ``sample_many``, ``period``, ``q0``).
        reference_name: what the reference is, for the tables.
        bandwidth: ω [rad/s] of the controller, or None: chosen a priori by :func:`delay_bandwidth`.
        limit: (joint index, side ±1, ramp [s]) of the ``limit`` fault.
        checked: whether the a-priori criterion is required (primary) or only reported (stress).
    """

    name: str
    title: str
    reference: Callable[[pin.Model], Any]
    reference_name: str
    bandwidth: float | None
    limit: tuple[int, int, float]
    checked: bool
    noise: tuple[float, float]
    noise_source: str


#: One encoder tick of the youBot's wrist joints [rad]: 4000 ticks per motor turn, gear 1:71.
ENCODER_TICK = 2 * math.pi / (4000 * 71)

MATRICES: dict[str, Matrix] = {m.name: m for m in (
    Matrix("primary", "Primary matrix: a tracking task with headroom", scenarios.moderate_reference,
           "moderate (5-harmonic 10 s excitation, |q̇| ≤ 0.5/0.3/0.3/0.15 rad/s, |q̈| ≤ 1 rad/s², "
           "arm_joint_5 held)", None, (3, -1, 4.0), True, (ENCODER_TICK, ENCODER_TICK),
           "one encoder tick of the youBot's wrist: 2π/(4000 ticks × 71) = 2.2e-5 rad (youbot_driver's "
           "youbot-manipulator.cfg: EncoderTicksPerRound 4000, gear 1:156, 1:156, 1:100, 1:71, 1:71; the "
           "coarsest joint for all), the velocity a two-sample difference of it — pessimistic: the driver "
           "reports an integer motor rpm, 1.5e-3 rad/s at the wrist"),
    Matrix("stress", "Stress matrix: frantic, at the torque limits", scenarios.frantic_reference,
           "frantic (the hardware demo's excitation, |q̇| ≤ 1/0.8/0.8/0.45/0.4 rad/s, |q̈| ≤ 3 rad/s²)",
           150.0, (1, 1, 2.0), False, (1e-4, 1e-4),
           "1e-4 rad, 4.5-10 encoder ticks of the youBot (2.2e-5 rad at the wrist, 1e-5 rad at the "
           "shoulder): "
           "a deliberately pessimistic level"),
)}  # fmt: skip


def _sym_mass(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def mode_gain_range(truth: pin.Model, believed: pin.Model, Q: np.ndarray) -> tuple[float, float]:
    """min and max eigenvalue of M(q)⁻¹ M̂(q) over the configurations ``Q``: the factors by which
    K_v = k M̂ scales the true loop's modes (1 with a correct model)."""
    d0, d1 = truth.createData(), believed.createData()
    lo, hi = math.inf, 0.0
    for q in Q:
        ev = np.linalg.eigvals(np.linalg.solve(_sym_mass(truth, d0, q), _sym_mass(believed, d1, q))).real
        lo, hi = min(lo, float(ev.min())), max(hi, float(ev.max()))
    return lo, hi


def delayed_margin(omega: float, period: float, s_range: tuple[float, float], n: int = 21) -> float:
    """The smallest gain margin of the one-period-delayed sampled loop with λ = ω, k = s ω over
    mode gains s in ``s_range`` (:func:`control.core.gains.design_gains` with ``delay_steps=1`` at s = 1)."""
    return min(_gain_margin(omega, s * omega, period, 1) for s in np.linspace(*s_range, n))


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
        x = (s.q[i], s.dq[i], s.ddq[i]) if s is not None else tuple(reference.sample(float(t)))
        out[i] = safe._reference(float(t), *x, PERIOD)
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
                Mh = _sym_mass(believed, d1, q)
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


# ------------------------------------------------------------------------- the faults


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


Bound = Callable[[Context, "Fault"], tuple[float, str]]


@dataclass(frozen=True)
class Fault:
    """A named fault: how it is applied, what is expected, its bound.

    Attributes:
        name, description: the fault.
        sim: extra :class:`~control.sim.simulation.SimConfig` fields (noise, jitter, payloads, ...).
        friction_scale: the plant's friction factor.
        sensor, actuator: factories ``f(model) -> hook`` of :func:`simulate`'s hooks (or None).
        reference: ``f(reference, model, matrix) -> reference`` (or None).
        safety: options of the :class:`SafeController` (policy, ...).
        expect: ``"stable"``, ``"safe-hold"`` or ``"raised"``.
        bound: ``f(context, fault) -> (bound [rad], reason)`` or None (``none``: the reference).
        measure: ``"max_joint_error_rad"`` or ``"max_governed_error_rad"`` (error to the reference
            the SafeController kept inside the limits, :attr:`SafeController.reference`).
        events: ``f(K) -> {counter: count}`` expected over K periods (exact), or None.
    """

    name: str
    description: str
    sim: dict[str, Any] = field(default_factory=dict)
    friction_scale: float = 1.0
    sensor: Callable[[pin.Model], Any] | None = None
    actuator: Callable[[pin.Model], Any] | None = None
    reference: Callable[[Any, pin.Model], Any] | None = None
    safety: dict[str, Any] = field(default_factory=dict)
    expect: str = "stable"
    bound: Bound | None = None
    measure: str = "max_joint_error_rad"
    events: Callable[[int], dict[str, int]] | None = None


def _mass(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def _load(ctx: Context, rows: np.ndarray, dtau: Callable[[int], np.ndarray], what: str,
          absolute: bool = False) -> tuple[float, str]:
    """e_ref + ‖g‖₁·max‖M⁻¹Δτ‖∞ over the fault-free run's log ``rows`` (true M at q_d), and the
    demand that predicts: the fault-free torque plus Δτ against the effort limits.

    ``dtau(i)``: the fault's extra joint torque [N·m] at row i; ``absolute``: a bound for every
    sign, |M⁻¹| |Δτ| and |τ| + |Δτ|."""
    model, data, log = ctx.truth, ctx.truth.createData(), ctx.ref_log
    Q, tau, lim = log["q_d"], log["tau"], model.effortLimit
    acc, demand = 0.0, np.zeros(model.nv)
    for i in rows.tolist():
        Minv = np.linalg.inv(_mass(model, data, Q[i]))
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


def noise_propagation(truth: pin.Model, believed: pin.Model, Q: np.ndarray, lam: float, k: float,
                      period: float, sigma_q: float, sigma_dq: float, every: int = 20
                      ) -> tuple[np.ndarray, np.ndarray, float]:  # fmt: skip
    """The feedback noise through the *coupled* sampled loop, frozen at each configuration of ``Q``.

    With K_v = k M̂ the feedback is M̂ (b e_m + a ė_m) (a = λ + k, b = λk; the λė of q̈_r goes through
    the same M̂), e_m = e − n_q, ė_m = ė − n_q̇; the true arm accelerates by M⁻¹ of it, so with
    P = M⁻¹M̂ the sampled error x = (e, ė) ∈ R²ⁿ follows (torque held over T)

        x⁺ = A x + B n,   A = Φ − Γ P [b I, a I],   B = Γ P [b I, a I],   n = (n_q, n_q̇),

    Φ = [[I, T I], [0, I]], Γ = [T²/2 I; T I].  Independent white noise on every joint, σ_q and σ_q̇,
    gives the stationary covariance X = A X Aᵀ + B W Bᵀ (W = diag(σ_q² I, σ_q̇² I)); a bounded
    |n_q| ≤ 1 the ℓ1 norm of the impulse response from n_q to e.  With P = I both reduce to the one
    decoupled mode of :func:`sampled_loop` (σ_e = ‖g‖₂·√((b σ_q)² + (a σ_q̇)²), λk‖g‖₁).

    Returns:
        (nv,) σ_e per joint [rad] (max over ``Q[::every]``), (nv,) ℓ1 gain per joint from a bounded
        position error on every joint [rad per rad], and the largest spectral radius of A (≥ 1:
        the coupled loop is unstable somewhere, no bound).
    """
    from scipy.linalg import solve_discrete_lyapunov

    n, T = truth.nv, period
    a, b = lam + k, lam * k
    eye, zero = np.eye(n), np.zeros((n, n))
    Phi = np.block([[eye, T * eye], [zero, eye]])
    G = np.vstack([T * T / 2 * eye, T * eye])
    W = np.diag(np.r_[np.full(n, sigma_q**2), np.full(n, sigma_dq**2)])
    d0, d1 = truth.createData(), believed.createData()
    sigma, l1, rho = np.zeros(n), np.zeros(n), 0.0
    for q in Q[::every]:
        P = np.linalg.solve(_sym_mass(truth, d0, q), _sym_mass(believed, d1, q))
        K = np.hstack([b * P, a * P])
        A = Phi - G @ K
        r = float(np.abs(np.linalg.eigvals(A)).max())
        rho = max(rho, r)
        if r >= 1.0:
            continue
        B = G @ K
        X = solve_discrete_lyapunov(A, B @ W @ B.T)
        sigma = np.maximum(sigma, np.sqrt(np.diag(X)[:n]))
        x, acc = G @ (b * P), np.zeros((n, n))  # the response to a unit n_q on each joint
        for _ in range(math.ceil(math.log(1e-12) / math.log(r)) + 10):
            acc += np.abs(x[:n])
            x = A @ x
        l1 = np.maximum(l1, acc.sum(axis=1))
    return sigma, l1, rho


def _bound_noise(ctx: Context, f: Fault) -> tuple[float, str]:
    sq, sdq, dq = f.sim["noise_q"], f.sim["noise_dq"], f.sim["quantization"]
    L = ctx.loop
    a, b = L.lam + L.k, L.lam * L.k
    sigma1 = L.l2 * math.hypot(b * sq, a * sdq)  # the first derivation's: one mode, P = I
    sig, l1, rho = noise_propagation(ctx.truth, ctx.believed, ctx.Q, L.lam, L.k, ctx.period, sq, sdq)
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


def _bound_drop(ctx: Context, f: Fault) -> tuple[float, str]:
    extra = ctx.loop.l1 * ctx.du_ref
    return ctx.e_ref + extra, (f"e_ref + ‖g‖₁·Δu = {ctx.e_ref:.3g} + {ctx.loop.l1:.3g}·{ctx.du_ref:.3g}: "
                               "each lost sample holds the previous torque one period, an input error ≤ the "
                               "largest per-period change Δu of M⁻¹τ of the fault-free run")  # fmt: skip


def _bound_delay(ctx: Context, f: Fault) -> tuple[float, str]:
    L1 = sampled_loop(ctx.loop.lam, ctx.loop.k, ctx.period, delay=1)
    if not math.isfinite(L1.l1):
        return 0.0, f"the delayed sampled loop is unstable (ρ = {L1.spectral_radius:.3f})"
    amp = L1.l1 / ctx.loop.l1
    extra = L1.l1 * ctx.du_ref
    return ctx.e_ref * amp + extra, (
        f"e_ref·‖g₁‖₁/‖g‖₁ + ‖g₁‖₁·Δu = {ctx.e_ref:.3g}·{amp:.3g} + {L1.l1:.3g}·{ctx.du_ref:.3g}: the "
        f"delayed loop (ρ = {L1.spectral_radius:.3f}) amplifies the model-error disturbance by its ℓ1 norm "
        "and the late feed-forward is an input error ≤ Δu")


def _bound_jitter(ctx: Context, f: Fault) -> tuple[float, str]:
    J = f.sim["jitter"]
    worst = max((sampled_loop(ctx.loop.lam, ctx.loop.k, T) for T in (ctx.period - J, ctx.period + J)),
                key=lambda L: L.l1)  # fmt: skip
    amp = worst.l1 / ctx.loop.l1
    extra = worst.l1 * ctx.du_ref * J / ctx.period
    return ctx.e_ref * amp + extra, (
        f"e_ref·‖g(T±J)‖₁/‖g(T)‖₁ + ‖g(T±J)‖₁·Δu·J/T = {ctx.e_ref:.3g}·{amp:.3g} + {extra:.3g}: the worst "
        f"sampled loop (T = {worst.period * 1e3:g} ms, ρ = {worst.spectral_radius:.3f}), and the torque held "
        "up to J longer")


def _bound_payload(ctx: Context, f: Fault) -> tuple[float, str]:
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


def _bound_friction(ctx: Context, f: Fault) -> tuple[float, str]:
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


def _bound_push(ctx: Context, f: Fault) -> tuple[float, str]:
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


def _bound_limit(ctx: Context, f: Fault) -> tuple[float, str]:
    safety, L = ctx.safety, ctx.loop
    a = safety.reference_deceleration
    ad = float(np.abs(ctx.DDQ).max())
    extra = 0.5 * L.l1 * (a + ad)
    return ctx.e_ref + extra, (
        f"e_ref + ½‖g‖₁·(a + max|q̈_d|) = {ctx.e_ref:.3g} + ½·{L.l1:.3g}·({a:g} + {ad:.3g}): the governed "
        "reference brakes at a (fed forward), an acceleration step the believed inertia (±50 %) "
        "gets wrong by at most half; q stays inside its limits while this is below the reference "
        f"margin {safety.reference_margin:g} rad")


def _bound_hold(ctx: Context, f: Fault) -> tuple[float, str]:
    """A hold of M periods (one bad sample, then M − 1 good ones): the arm under ĝ drifts from the
    reference, then the loop resumes from that deviation."""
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
        ah = max(ah, float(np.abs(np.linalg.solve(_mass(model, d0, Q[i]), free)).max()))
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


def _at(t: float) -> int:
    return round(t / PERIOD)


def _nan_hook(model: pin.Model) -> Corrupt:
    return Corrupt({_at(3.0): ("q", 1, math.nan), _at(6.0): ("q", 1, math.nan)}, model.upperPositionLimit)


def _range_hook(model: pin.Model) -> Corrupt:
    return Corrupt({_at(3.0): ("q", 2, ("beyond_upper", 1.0)), _at(6.0): ("dq", 3, 50.0)},
                   model.upperPositionLimit)  # fmt: skip


def _into_limit(reference: Any, model: pin.Model, matrix: Matrix) -> IntoLimit:
    """The matrix's limit joint shifted so that its whole reference (the extreme over one
    excitation period) lies 0.1 rad beyond the limit of its side once the ramp is done."""
    j, side, ramp = matrix.limit
    q = reference.sample_many(np.arange(0.0, reference.period, PERIOD)).q[:, j]
    if side > 0:
        shift = model.upperPositionLimit[j] + 0.1 - q.min()
    else:
        shift = model.lowerPositionLimit[j] - 0.1 - q.max()
    return IntoLimit(reference, j, float(shift), 3.0, ramp)


_HOLD_EVENTS = {"hold": 2, "resume": 2, "missed_cycle": 0}
_CLEAN = {"missed_cycle": 0, "hold": 0, "non_finite_sample": 0, "position_range": 0, "velocity_range": 0}

FAULTS: dict[str, Fault] = {f.name: f for f in (
    Fault("none", "no fault: the reference run (e_ref)", events=lambda K: dict(_CLEAN)),
    Fault("noise", "encoder noise σ 1e-4 rad, velocity noise √2σ/T, quantisation 1e-4 rad",
          sim={"noise_q": 1e-4, "noise_dq": math.sqrt(2) * 1e-4 / PERIOD, "quantization": 1e-4},
          bound=_bound_noise, events=lambda K: dict(_CLEAN)),
    Fault("drop", "every 10th sample lost: torque held, next dt = 2T", sensor=lambda m: DropEvery(10),
          bound=_bound_drop,
          events=lambda K: {"dropped_samples": K // 10, "missed_cycle": K // 10 - (K % 10 == 0), "hold": 0}),
    Fault("delay", "every torque applied one period late", actuator=lambda m: DelayOne(),
          bound=_bound_delay, events=lambda K: dict(_CLEAN)),
    Fault("jitter", "period 2.5 ± 1 ms (uniform)", sim={"jitter": 1e-3}, bound=_bound_jitter,
          events=lambda K: dict(_CLEAN)),
    Fault("payload", "0.5 kg picked up at the tool at t = 5 s", sim={"payloads": (PayloadEvent(5.0, 0.5),)},
          bound=_bound_payload, events=lambda K: dict(_CLEAN)),
    Fault("friction", "plant friction (viscous and Coulomb) twice the model's", friction_scale=2.0,
          bound=_bound_friction, events=lambda K: dict(_CLEAN)),
    Fault("push", "5 N at the tool (0, 3, -4) N for 0.3 s at t = 5 s",
          sim={"disturbances": (Disturbance(5.0, 5.3, wrench=(0.0, 3.0, -4.0, 0.0, 0.0, 0.0)),)},
          bound=_bound_push, events=lambda K: dict(_CLEAN)),
    Fault("limit", "from t = 3 s {joint}'s reference ramps (quintic, {ramp:g} s) to ≥ 0.1 rad beyond "
          "its {side} limit",
          reference=_into_limit, sim={"divergence": 2 * math.pi}, bound=_bound_limit,
          measure="max_governed_error_rad", events=lambda K: dict(_CLEAN)),
    Fault("nan", "NaN in the measured arm_joint_2 angle at t = 3 s and 6 s", sensor=_nan_hook,
          expect="safe-hold", bound=_bound_hold, events=lambda K: {**_HOLD_EVENTS, "non_finite_sample": 2}),
    Fault("range", "arm_joint_3 read 1 rad beyond its limit (3 s), arm_joint_4 at 50 rad/s (6 s)",
          sensor=_range_hook, expect="safe-hold", bound=_bound_hold,
          events=lambda K: {**_HOLD_EVENTS, "position_range": 1, "velocity_range": 1}),
    Fault("nan-raise", "the NaN of 'nan' under policy='raise'", sensor=_nan_hook, safety={"policy": "raise"},
          expect="raised"),
)}  # fmt: skip


def faults_of(matrix: Matrix) -> dict[str, Fault]:
    """:data:`FAULTS` as the matrix runs them: the noise at the matrix's level, the limit fault on
    the matrix's joint and side."""
    out = dict(FAULTS)
    sq, dz = matrix.noise
    f = FAULTS["noise"]
    out["noise"] = replace(f, description=f"encoder noise σ {sq:.2g} rad, velocity noise √2σ/T, quantisation "
                           f"{dz:.2g} rad ({matrix.noise_source})",
                           sim={"noise_q": sq, "noise_dq": math.sqrt(2) * sq / PERIOD, "quantization": dz})
    j, side, ramp = matrix.limit
    f = FAULTS["limit"]
    out["limit"] = replace(f, description=f.description.format(joint=f"arm_joint_{j + 1}", ramp=ramp,
                                                               side="upper" if side > 0 else "lower"))
    return out


# ------------------------------------------------------------------------- one run


class _Run(NamedTuple):
    result: SimResult | None
    safety: SafeController
    error: SafetyError | None
    robot: pin.RobotWrapper
    believed: pin.Model
    reference: Any
    wall: float


def _simulate(fault: Fault, plant: str, duration: float, seed: int, matrix: Matrix, bandwidth: float) -> _Run:
    from control.sim.plants import make_plant

    robot = ym.load("fixed", "kuka")
    base = matrix.reference(robot.model)
    q0 = base.q0.copy()
    believed = perturbed_model(robot.model, PERTURB, seed)
    inner = scenarios.make_controller("adaptive", robot.model, believed, PERIOD, False, bandwidth, plant)
    safe = SafeController(inner, believed, **fault.safety)
    p = make_plant(plant, robot)
    p.friction_scale = fault.friction_scale
    ref = fault.reference(base, robot.model, matrix) if fault.reference else base
    cfg = SimConfig(duration=duration, period=PERIOD, seed=seed, progress=False, **fault.sim)
    hooks = {"sensor": fault.sensor(robot.model) if fault.sensor else None,
             "actuator": fault.actuator(robot.model) if fault.actuator else None}  # fmt: skip
    governed: list[np.ndarray] = []
    nan = np.full((3, robot.model.nv), np.nan)

    def record(t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> None:
        governed.append(nan if safe.reference is None else np.array(safe.reference))

    t0 = time.perf_counter()
    try:
        res, err = simulate(p, safe, ref, cfg, q0=q0, dq0=np.zeros(robot.model.nv), on_step=record,
                            **hooks), None  # fmt: skip
    except SafetyError as exc:
        res, err = None, exc
    if res is not None:
        res.log["q_d_governed"] = np.array(governed)
    return _Run(res, safe, err, robot, believed, ref, time.perf_counter() - t0)


def _log_metrics(run: _Run) -> dict[str, Any]:
    """Figures measured from the log (independent of the SafeController's own counters)."""
    log, m = run.result.log, run.result.metrics
    model = run.robot.model
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    q, q_d = log["q"], log["q_d"]
    gov = log["q_d_governed"][: len(q)]  # (n, 3, nv): q_d, dq_d, ddq_d after the governor
    q_g = gov[:, 0]
    keys = ("stable", "duration_s", "max_joint_error_rad", "final_joint_error_rad", "max_torque_ratio",
            "non_finite_torques", "torque_limit_violations")
    out = {k: m[k] for k in keys}
    out["torque_limit_violations"] = int(np.count_nonzero(np.abs(log["tau"]) > log["effort_limit"]))
    out["max_governed_error_rad"] = float(np.nanmax(np.abs(q_g - q)))
    raw = np.stack([q_d, log["dq_d"], log["ddq_d"]], axis=1)
    out["governed_reference_samples"] = int(np.count_nonzero(np.any(gov != raw, axis=(1, 2))
                                                             & np.isfinite(q_g).all(axis=1)))
    out["position_limit_violations"] = int(np.count_nonzero((q < lo) | (q > hi)))
    out["max_limit_excursion_rad"] = float(max(0.0, (lo - q).max(), (q - hi).max()))
    out["periods"] = len(log["t"])
    if "dropped_samples" in m:
        out["dropped_samples"] = m["dropped_samples"]
    return out


def _context(run: _Run, ref_run: _Run, duration: float) -> Context:
    model = run.robot.model
    times = np.arange(0.0, duration, PERIOD)
    ref = run.reference
    if hasattr(ref, "sample_many"):
        s = ref.sample_many(times)
        Q, DQ, DDQ = s.q, s.dq, s.ddq
    else:
        samples = [ref.sample(float(t)) for t in times]
        Q, DQ, DDQ = (np.array([getattr(x, f) for x in samples]) for f in ("q", "dq", "ddq"))
    log = ref_run.result.log
    tau, qs = log["tau"], log["q"]
    data = model.createData()
    du = 0.0
    for i in range(1, len(tau)):
        du = max(du, float(np.abs(np.linalg.solve(_mass(model, data, qs[i]), tau[i] - tau[i - 1])).max()))
    lam, k = float(run.safety.controller.gains.lam), float(run.safety.controller.gains.kv)
    e_ref = ref_run.result.metrics["max_joint_error_rad"]
    return Context(model, run.believed, sampled_loop(lam, k, PERIOD), PERIOD, duration, times, Q, DQ, DDQ,
                   e_ref, du, run.safety, log)  # fmt: skip


def _matrix(matrix: Matrix | str) -> Matrix:
    if isinstance(matrix, Matrix):
        return matrix
    if matrix not in MATRICES:
        raise UnknownNameError("matrix", matrix, MATRICES)
    return MATRICES[matrix]


def run_fault(fault: Fault | str, plant: str, duration: float = DURATION, seed: int = 0,
              reference_run: _Run | None = None, matrix: Matrix | str = "primary",
              bandwidth: float | None = None) -> dict[str, Any]:  # fmt: skip
    """One row of the matrix: the fault on the plant, its metrics, bound, outcome and verdict.

    Args:
        fault: a :class:`Fault` or its name in :data:`FAULTS` (as :func:`faults_of` the matrix).
        plant: ``"pinocchio"`` or ``"mujoco"``.
        duration: simulated time [s] (the fault times of :data:`FAULTS` assume ≥ 7 s).
        seed: seed of the perturbed model, noise and jitter.
        reference_run: the fault-free run on this plant (computed when not given).
        matrix: ``"primary"`` or ``"stress"`` (:data:`MATRICES`), or a :class:`Matrix`.
        bandwidth: ω [rad/s] (default: the matrix's, or its a-priori choice, :func:`a_priori`).

    Returns:
        a JSON-ready dict: ``fault``, ``plant``, ``outcome`` (stable / safe-hold / raised /
        unstable), ``expected``, ``measure``, ``measured`` [rad], ``bound`` [rad], ``reason``,
        the log's figures (non-finite torques, torque- and position-limit violations, ...), the
        SafeController's counters, ``expected_events`` and ``passed``.
    """
    matrix = _matrix(matrix)
    seed = as_seed(seed)
    if isinstance(fault, str):
        if fault not in FAULTS:
            raise UnknownNameError("fault", fault, FAULTS)
        fault = faults_of(matrix)[fault]
    if bandwidth is None:
        bandwidth = matrix.bandwidth or a_priori(matrix, seed, [fault.name])["bandwidth"]
    if plant not in PLANTS:
        raise UnknownNameError("plant", plant, PLANTS)
    if not (math.isfinite(duration) and duration > 0):
        raise OptionError(f"duration: expected a positive time [s], got {duration!r}")
    run = _simulate(fault, plant, duration, seed, matrix, bandwidth)
    row: dict[str, Any] = {"fault": fault.name, "plant": plant, "description": fault.description,
                           "expected": fault.expect, "duration_s": duration, "period_s": PERIOD,
                           "bandwidth": bandwidth, "wall_time_s": run.wall}  # fmt: skip
    row.update(run.safety.metrics())
    checks: list[str] = []
    if run.error is not None:
        ev = run.error.event
        row.update(outcome="raised", raised_t_s=ev.t, raised_kind=ev.kind, raised_joint=ev.joint,
                   non_finite_torques=0, torque_limit_violations=0, position_limit_violations=0,
                   measure=None, measured=None, bound=None,
                   reason=f"none: the run stops with SafetyError ({ev.kind} at t = {ev.t:.4g} s)")
    else:
        row.update(_log_metrics(run))
        holds = run.safety.counts["hold"]
        row["outcome"] = ("unstable" if not row["stable"] else "safe-hold" if holds else "stable")
        row["measure"], row["measured"] = fault.measure, row[fault.measure]
        if fault.bound is not None:
            if reference_run is None:
                reference_run = _simulate(FAULTS["none"], plant, duration, seed, matrix, bandwidth)
            ctx = _context(run, reference_run, duration)
            b, reason = fault.bound(ctx, fault)
            row["bound"], row["reason"], row["e_ref"] = b, reason, ctx.e_ref
            if not row["measured"] <= b:
                sat = row["safety_torque_clamp"]
                checks.append(f"{fault.measure} {row['measured']:.3g} > bound {b:.3g}"
                              + (f" (the demand saturated in {sat} periods)" if sat else ""))
        else:
            row["bound"], row["reason"] = None, "the reference run: e_ref, no bound"
        for key in ("non_finite_torques", "torque_limit_violations", "position_limit_violations"):
            if row[key]:
                checks.append(f"{key} = {row[key]}")
    if row["outcome"] != fault.expect:
        checks.append(f"outcome {row['outcome']} (expected {fault.expect})")
    if fault.events is not None and run.result is not None:
        exp = fault.events(row["periods"])
        row["expected_events"] = exp
        for key, n in exp.items():
            got = row.get(key, row.get(f"safety_{key}"))
            if got != n:
                checks.append(f"{key} = {got} (expected {n})")
    row["failures"] = checks
    row["passed"] = not checks
    return row


def run_matrix(faults: Sequence[str] | None = None, plants: Sequence[str] | None = None,
               duration: float = DURATION, seed: int = 0, progress: Callable[[dict], None] | None = None,
               matrix: Matrix | str = "primary", criterion: dict[str, Any] | None = None
               ) -> list[dict[str, Any]]:  # fmt: skip
    """Every fault × plant (default all of :data:`FAULTS` × :data:`PLANTS`) of ``matrix``: the rows
    of :func:`run_fault`, the fault-free run of each plant computed once; each row carries the
    fault's a-priori figures (``apriori_demand_ratio``, ``apriori_joint``, ``apriori_velocity_ratio``;
    ``criterion``: :func:`a_priori`, computed when not given)."""
    matrix = _matrix(matrix)
    seed = as_seed(seed)
    names = list(FAULTS) if not faults else list(faults)
    for n in names:
        if n not in FAULTS:
            raise UnknownNameError("fault", n, FAULTS)
    if criterion is None:
        criterion = a_priori(matrix, seed, names)
    w = criterion["bandwidth"]
    table = faults_of(matrix)
    rows = []
    for plant in plants or PLANTS:
        if plant not in PLANTS:
            raise UnknownNameError("plant", plant, PLANTS)
        ref = _simulate(table["none"], plant, duration, seed, matrix, w)
        for n in names:
            row = run_fault(table[n], plant, duration, seed, reference_run=ref, matrix=matrix, bandwidth=w)
            c = criterion["faults"].get(n)
            if c is not None:
                row.update(apriori_demand_ratio=c["demand_ratio"], apriori_joint=c["joint"],
                           apriori_velocity_ratio=c["velocity_ratio"])  # fmt: skip
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


# ------------------------------------------------------------------------- the table


def _g(x: object) -> str:
    return "—" if x is None else f"{x:.2e}" if isinstance(x, float) else str(x)


def _events(row: dict[str, Any]) -> str:
    parts = [f"{k} {row[f'safety_{k}']}" for k in KINDS if row.get(f"safety_{k}")]
    if row.get("dropped_samples"):
        parts.insert(0, f"dropped {row['dropped_samples']}")
    return ", ".join(parts) or "none"


def _criterion_text(m: dict[str, Any]) -> str:
    """The a-priori paragraph of one matrix (what was fixed before its runs)."""
    c = m["criterion"]
    lo, hi = c["mode_gain_range"]
    dlo, dhi = c["mode_gain_design_range"]
    worst = max(c["faults"].items(), key=lambda kv: kv[1]["demand_ratio"])
    gm_ok = c["delay_margin"] >= c["delay_margin_required"]
    how = ("chosen a priori: the largest multiple of 5 rad/s whose one-period-delayed loop keeps a gain "
           f"margin ≥ {c['delay_margin_required']:g} for every mode gain s in [{dlo:.2f}, {dhi:.2f}]"
           if m["bandwidth_chosen"] else "fixed (the hardware demo's)")  # fmt: skip
    return (
        f"Task: {m['reference']}; the adaptive controller, every body's mass, lever and inertia off by up to "
        f"±{c['perturb'] * 100:g} %, friction unknown, T = {c['period_s'] * 1e3:g} ms, {m['duration_s']:g} s "
        f"per run. ω = {c['bandwidth']:g} rad/s, {how}. The mode gains are the eigenvalues of M⁻¹M̂ "
        f"(K_v = k M̂ with the believed M̂): [{lo:.2f}, {hi:.2f}] for this seed along the reference and at "
        f"200 random configurations, widened to at least [1 − p, 1 + p]. The delayed loop's gain margin: "
        f"{c['delay_margin_nominal']:.2f} at s = 1 (`design_gains(..., delay_steps=1)`), "
        f"{c['delay_margin']:.2f} at the worst s ({'≥' if gm_ok else '<'} "
        f"{c['delay_margin_required']:g}).\n\n"
        f"A-priori criterion (computed before any run; `a priori` column): the predicted peak demand "
        f"(inverse "
        f"dynamics of the fault's reference with its payload, friction and push, plus the feedback's noise "
        f"part, 5σ, and the hold torque ĝ for the hold faults) ≤ {c['demand_fraction'] * 100:g} % of every "
        f"effort limit, the reference's peak |q̇| ≤ {c['velocity_fraction'] * 100:g} % of every velocity "
        f"limit "
        f"and that gain margin ≥ {c['delay_margin_required']:g}. Here: worst demand "
        f"{worst[1]['demand_ratio']:.2f} ({worst[0]}, {worst[1]['joint']}), worst velocity "
        f"{c['velocity_ratio']:.2f} ({c['velocity_joint']}), gain margin {c['delay_margin']:.2f}: "
        + ("**met**." if c["passed"] else "**not met** — the linear bounds below assume an unsaturated "
           "loop, so rows beyond the criterion are expected to fail them.") + "\n")


def _row(m: dict[str, Any], fault: str, plant: str) -> dict[str, Any] | None:
    return next((r for r in m["runs"] if r["fault"] == fault and r["plant"] == plant), None)


def _derivation_notes(m: dict[str, Any]) -> str:
    """What changed in the noise and friction derivations, and why (the primary matrix)."""
    def fig(fault: str, plant: str) -> str:
        r = _row(m, fault, plant)
        if r is None or r.get("bound") is None:
            return "not run"
        return (f"{r['measured']:.3e} rad against {r['bound']:.3e} (the bound "
                f"{r['bound'] / r['measured']:.4g}× the measurement), {'pass' if r['passed'] else 'FAIL'}")

    return (
        "Two bound derivations were corrected after the first run of this matrix; both corrections are "
        "a priori (from the models and the fault-free run, not from the faulty run) and neither has a "
        "fitted factor:\n\n"
        "- `noise`: the first derivation took the feedback noise through one decoupled mode with a "
        "correct model (P = M⁻¹M̂ = I): σ_e = 7.9e-5 rad, a bound of 1.30e-3 rad on the Pinocchio plant, "
        "which that run exceeded by 1.5 % (1.32e-3 rad). It omitted the coupling: with the ±50 % model "
        "the feedback M̂ (b e_m + a ė_m) reaches every joint's acceleration through P, whose rows have "
        "ℓ2 norms of 1.7-1.9 at arm_joint_3-5 (against 1). The corrected derivation "
        "(`noise_propagation`) runs the noise through the coupled sampled loop frozen at every 20th "
        "reference configuration — P scales the noise input and the loop's own feedback alike — and "
        "takes each joint's σ_e from its discrete Lyapunov equation and the quantisation's ℓ1 gain from "
        "its impulse response, the maximum over the reference. σ_e rises only to 8.5e-5 rad (a loop "
        "with more gain also tracks more of what it measures, the complementary sensitivity barely "
        "changes); scaling the input by P's row norm with the loop left at P = I would give 1.5e-4 rad, "
        "which is not how the loop propagates it. A check, not an input of the bound: with the weights "
        "frozen and the plant's friction off, the noise-induced error (noise run minus fault-free run) "
        "has standard deviations of 7.6-8.8e-5 rad per joint, 7.9-8.5e-5 predicted. Not bounded: the "
        "adaptation integrates the noise (weights adapting, the noise-induced error peaks at 1.08e-3 rad "
        "on arm_joint_3; frozen, at 6.3e-4 rad), and with the plant's unmodelled Coulomb friction the "
        "noise moves the stick-slip at the velocity reversals (weights frozen, friction on: standard "
        "deviations of 1.1-1.2e-4 rad at arm_joint_3 and 4). No honest a-priori bound of either is "
        f"derived here. Now: Pinocchio {fig('noise', 'pinocchio')}; MuJoCo {fig('noise', 'mujoco')} — "
        "the Pinocchio margin is too thin to show that those effects are bounded.\n"
        "- `friction`: the first derivation charged every joint the extra Coulomb friction through "
        "|M⁻¹|, the held arm_joint_5 (q̇_d ≡ 0) too: 0.5 N·m through its 2e-4 kg·m², 2.7e3 rad/s², a "
        "bound of 0.64 rad that could not fail (measured 1.3e-3 rad). A Coulomb friction opposes motion "
        "and supplies only the torque that holds a joint at rest: when that torque, |RNEA_j(q_d, q̇_d, "
        "q̈_d) − τ_j| along the fault-free run, is below the fault-free c_j, the joint is held already "
        "and a larger c changes nothing. The corrected bound charges the moving joints (s − 1)(d |q̇_d| "
        "+ c), the held joint nothing; the moving joints' friction still reaches it through |M⁻¹|. Now: "
        f"Pinocchio {fig('friction', 'pinocchio')}; MuJoCo {fig('friction', 'mujoco')} — still "
        "conservative (every sign aligned, adaptation off), but no longer a bound that cannot fail.\n\n"
        "The stress matrix (frantic, at the torque limits) is reported, not required: its a-priori "
        "criterion is not met, and each of its failures was predicted before the run by the demand "
        "check (predicted peak demand beyond an effort limit) or, for `delay`, by the delayed loop's "
        "gain margin.\n")


def render_table(rows: Sequence[dict[str, Any]], reasons: bool = True) -> str:
    """One matrix as markdown: a row per fault × plant (with the fault's a-priori demand ratio and
    worst joint), then each fault's bound reason (from the first plant's row) and the totals."""
    head = ("| fault | plant | a priori | outcome (expected) | measured [rad] | bound [rad] | events "
            "| non-finite τ | τ over limit | q over limit | result |")
    lines = [head, "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r.get("measure") is None:
            what = f"raised at t = {r['raised_t_s']:.4g} s ({r['raised_kind']}, joint {r['raised_joint']})"
        else:
            what = ("max error " if r["measure"] == "max_joint_error_rad" else "max error to governed q_d ") \
                + _g(r["measured"])
        pri = f"{r['apriori_demand_ratio']:.2f} {r['apriori_joint']}" if "apriori_demand_ratio" in r else "—"
        result = "pass" if r["passed"] else "**FAIL**: " + "; ".join(r["failures"])
        lines.append(f"| {r['fault']} | {r['plant']} | {pri} | {r['outcome']} ({r['expected']}) | {what} "
                     f"| {_g(r.get('bound'))} | {_events(r)} | "
                     f"{r['non_finite_torques']} | {r['torque_limit_violations']} | "
                     f"{r['position_limit_violations']} | {result} |")  # fmt: skip
    lines.append("")
    if reasons:
        seen: dict[str, dict] = {}
        for r in rows:
            seen.setdefault(r["fault"], r)
        lines.append("Faults and bounds (the numbers of the first plant's row):")
        lines.append("")
        for name, r in seen.items():
            lines.append(f"- `{name}`: {r['description']}. Bound: {r['reason']}.")
        lines.append("")
    lines.append(_totals(rows))
    return "\n".join(lines) + "\n"


def _totals(rows: Sequence[dict[str, Any]]) -> str:
    n_fail = sum(not r["passed"] for r in rows)
    return (f"{len(rows)} runs, {n_fail} failed; non-finite torques "
            f"{sum(r['non_finite_torques'] for r in rows)}, torque-limit violations "
            f"{sum(r['torque_limit_violations'] for r in rows)}, position-limit violations "
            f"{sum(r['position_limit_violations'] for r in rows)} across all runs.")  # fmt: skip


def render_markdown(doc: dict[str, Any]) -> str:
    """docs/faults.md: every matrix of ``doc`` (a faults.json) with its a-priori paragraph."""
    parts = []
    for m in doc["matrices"]:
        notes = f"\n{_derivation_notes(m)}" if m["name"] == "primary" else ""
        parts.append(f"## {m['title']}\n\n{_criterion_text(m)}\n{render_table(m['runs'])}{notes}")
    return "\n".join(parts)


def _why(c: dict[str, Any], f: str) -> str:
    """A failed stress fault with the a-priori figure that predicted it."""
    if f == "delay":
        return f"`delay` (delayed-loop gain margin {c['delay_margin_nominal']:.2f} at s = 1)"
    x = c["faults"][f]
    return f"`{f}` (a priori {x['demand_ratio']:.2f}× the limit of {x['joint']})"


def render_readme(doc: dict[str, Any], link: str = "docs/faults.md") -> str:
    """The README's section: the primary matrix's table and a summary of the others (linked)."""
    out = []
    for m in doc["matrices"]:
        if m["name"] == "primary":
            out.append(f"**{m['title']}**\n\n{_criterion_text(m)}\n{render_table(m['runs'], reasons=False)}"
                       f"\n{_derivation_notes(m)}")
        else:
            rows, c = m["runs"], m["criterion"]
            fails = sorted({r["fault"] for r in rows if not r["passed"]}, key=list(FAULTS).index)

            out.append(f"**{m['title']}** ([{link}]({link}), with every bound's derivation): "
                       f"ω = {c['bandwidth']:g} rad/s, the a-priori criterion "
                       f"{'met' if c['passed'] else 'not met'}. " + _totals(rows)
                       + (f" Failed: {', '.join(_why(c, f) for f in fails)}." if fails else "") + "\n")
    return "\n".join(out)


def update_readme(path: str | Path, markdown: str) -> None:
    """Replace the text between :data:`MARKERS` in ``path`` by ``markdown``.

    Raises:
        OptionError: the file lacks the markers (in that order).
    """
    path = Path(path)
    text = path.read_text()
    a, b = text.find(MARKERS[0]), text.find(MARKERS[1])
    if a < 0 or b < a:
        raise OptionError(f"{path}: expected the markers {MARKERS[0]} ... {MARKERS[1]}")
    path.write_text(text[: a + len(MARKERS[0])] + "\n" + markdown + text[b:])


def readme_section(path: str | Path) -> str:
    """The text between the markers of ``path`` (what :func:`update_readme` wrote)."""
    text = Path(path).read_text()
    a, b = text.find(MARKERS[0]), text.find(MARKERS[1])
    if a < 0 or b < a:
        raise OptionError(f"{path}: expected the markers {MARKERS[0]} ... {MARKERS[1]}")
    return text[a + len(MARKERS[0]) + 1: b]


# ------------------------------------------------------------------------- the tool


def _field(obj: Any, key: str, kind: type | tuple[type, ...], path: Path, where: str, what: str) -> Any:
    """``obj[key]`` of type ``kind``, or :class:`LogError` naming the file and ``where.key``."""
    name = f"{where}.{key}" if where else key
    if key not in obj:
        raise LogError(f"missing; expected {what}", path, name)
    v = obj[key]
    ok = isinstance(v, bool) if kind is bool else isinstance(v, kind) and not isinstance(v, bool)
    if not ok:  # (a JSON true is not a number here)
        raise LogError(f"expected {what}, got {json.dumps(v)[:60]}", path, name)
    return v


def load_doc(path: str | Path) -> dict[str, Any]:
    """A ``faults.json`` (as :func:`main` writes it), checked before it is rendered or judged.

    Checked: a JSON object whose ``matrices`` is a list; each matrix an object with ``name``,
    ``title``, ``reference`` (strings), ``checked``, ``bandwidth_chosen`` (booleans),
    ``duration_s`` (a number), ``criterion`` (an object with a boolean ``passed``) and ``runs``
    (a list of objects with ``fault``, ``plant`` (strings), ``passed`` (a boolean) and
    ``failures`` (a list)); and that every matrix renders (:func:`render_markdown`,
    :func:`render_readme`: every field they read is there).  An empty ``matrices`` list is
    well-formed (it is judged by :func:`main`: nothing checked, exit status 1).

    Raises:
        LogError: the file is not JSON, or a field is missing or of the wrong kind (the message
            names the file and the field, e.g. ``matrices[0].runs[3].passed``).
        OSError: the file cannot be read.
    """
    path = Path(path)
    text = path.read_text()
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise LogError(f"not JSON ({exc}); expected a faults.json written by tools/faults.py", path) from None
    if not isinstance(doc, dict):
        kinds = {list: "array", str: "string", int: "number", float: "number", bool: "boolean"}
        kind = kinds.get(type(doc), "null")
        raise LogError(f"expected a JSON object (a faults.json), got a JSON {kind}: "
                       f"{json.dumps(doc)[:60]}", path)  # fmt: skip
    mats = _field(doc, "matrices", list, path, "", "the list of fault matrices")
    for i, m in enumerate(mats):
        where = f"matrices[{i}]"
        if not isinstance(m, dict):
            raise LogError(f"expected a matrix (an object), got {json.dumps(m)[:60]}", path, where)
        for key, kind, what in (("name", str, "a matrix name"), ("title", str, "a title"),
                                ("reference", str, "the task's description"),
                                ("checked", bool, "true or false (whether the matrix decides the verdict)"),
                                ("bandwidth_chosen", bool, "true or false"),
                                ("duration_s", (int, float), "a duration [s]"),
                                ("criterion", dict, "the a-priori criterion (an object)"),
                                ("runs", list, "the list of runs")):  # fmt: skip
            _field(m, key, kind, path, where, what)
        _field(m["criterion"], "passed", bool, path, f"{where}.criterion", "true or false")
        for k, r in enumerate(m["runs"]):
            at = f"{where}.runs[{k}]"
            if not isinstance(r, dict):
                raise LogError(f"expected a run (an object), got {json.dumps(r)[:60]}", path, at)
            for key, kind, what in (("fault", str, "a fault name"), ("plant", str, "a plant name"),
                                    ("passed", bool, "true or false"), ("failures", list, "a list")):
                _field(r, key, kind, path, at, what)
        try:
            one = {**doc, "matrices": [m]}
            render_markdown(one)
            render_readme(one)
        except KeyError as exc:
            raise LogError(f"missing field {exc.args[0]!r} (read when rendering the table); expected a "
                           "faults.json written by tools/faults.py", path, where) from None
        except (TypeError, ValueError, IndexError, AttributeError, ZeroDivisionError) as exc:
            raise LogError(f"a field of the wrong kind ({exc}); expected a faults.json written by "
                           "tools/faults.py", path, where) from None
    return doc


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return x


def build_parser():
    from control.apps.parser import positive_float as _positive_float
    from control.apps.parser import ToolParser, non_negative_int

    p = ToolParser(prog="faults", description="Fault injection: every fault x plant under the "
                   "SafeController, on the primary task (with headroom) and the stress task (frantic), "
                   "checked against its bound; writes OUT/faults.json and OUT/faults.md.")
    p.add_argument("--out", default="out/faults", help="output directory (default out/faults)")
    p.add_argument("--matrix", action="append", choices=list(MATRICES),
                   help="only this matrix (repeatable; default: primary and stress)")
    p.add_argument("--fault", action="append", choices=list(FAULTS), metavar="NAME",
                   help=f"only this fault (repeatable): {', '.join(FAULTS)}")  # fmt: skip
    p.add_argument("--plant", action="append", choices=PLANTS, help="only this plant (repeatable)")
    p.add_argument("--duration", type=_positive_float, default=DURATION,
                   help=f"simulated time per run [s] (default {DURATION:g}; the faults start at 3-6 s)")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the perturbed model, noise and jitter, an integer >= 0 (default 0)")
    p.add_argument("--readme", metavar="FILE", help="also rewrite the fault matrix section of FILE")
    p.add_argument("--no-events-log", action="store_true",
                   help="do not write OUT/events.log (every safety event with its time)")
    p.add_argument("--from-json", metavar="FILE", help="render FILE (a faults.json) instead of running")
    return p


def _print_criterion(m: Matrix, c: dict[str, Any]) -> None:
    print(f"{m.name}: a priori ({'required' if m.checked else 'reported'}): ω = {c['bandwidth']:g} rad/s, "
          f"delayed-loop gain margin {c['delay_margin']:.2f} (s in [{c['mode_gain_design_range'][0]:.2f}, "
          f"{c['mode_gain_design_range'][1]:.2f}]; {c['delay_margin_nominal']:.2f} at s = 1), peak |q̇_d| "
          f"{c['velocity_ratio']:.2f} of the limit ({c['velocity_joint']}); "
          + ("criterion met" if c["passed"] else "criterion NOT met"), flush=True)  # fmt: skip
    for name, f in c["faults"].items():
        print(f"    {name:<10} predicted peak demand {f['demand_ratio']:.2f} × the limit of {f['joint']}",
              flush=True)


def main(argv: list[str] | None = None) -> int:
    """``tools/faults.py``: 0 when every run passes, 1 when one fails, 2 for a user error.

    The stress matrix's failures are expected (it runs at the torque limits) and reported, but only
    the checked (primary) matrix's decide the exit status (and its a-priori criterion must hold).

    Exit status 1 also when nothing was checked: no checked matrix, or one without runs (a run of
    ``--matrix stress`` only, or a ``--from-json`` file whose ``matrices`` is empty) — one line on
    stderr says so; a pass needs at least one checked run.  Exit status 2 for a user error: a bad
    option, an unreadable file, or a ``--from-json`` file that is not a faults.json (not JSON, not an
    object, a missing or ill-typed field: :func:`load_doc`'s :class:`LogError`, naming the file and
    the field)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        out = Path(args.out)
        if args.from_json:
            doc = load_doc(args.from_json)
        else:
            if args.duration < 7.0:
                raise OptionError(f"--duration: the faults happen up to t = 6.3 s; expected >= 7 s, got "
                                  f"{args.duration:g}")  # fmt: skip
            out.mkdir(parents=True, exist_ok=True)
            handler: logging.Handler = logging.NullHandler()
            if not args.no_events_log:
                handler = logging.FileHandler(out / "events.log", mode="w")
                handler.setFormatter(logging.Formatter("%(message)s"))
            log = logging.getLogger("youbot.safety")
            log.addHandler(handler)
            level, propagate = log.level, log.propagate
            log.setLevel(logging.INFO)
            log.propagate = False
            t0 = time.perf_counter()

            def show(r: dict) -> None:
                verdict = "pass" if r["passed"] else "FAIL " + "; ".join(r["failures"])
                print(f"  {r['fault']:<10} {r['plant']:<9} {r['outcome']:<9} measured "
                      f"{_g(r.get('measured')):>8}  bound {_g(r.get('bound')):>8}  {verdict}  "
                      f"({r['wall_time_s']:.1f} s)", flush=True)  # fmt: skip

            mats = []
            try:
                for name in args.matrix or list(MATRICES):
                    m = MATRICES[name]
                    t1 = time.perf_counter()
                    c = a_priori(m, args.seed, args.fault)
                    _print_criterion(m, c)
                    if not args.no_events_log:
                        handler.handle(logging.makeLogRecord({"msg": f"--- matrix {name}"}))
                    rows = run_matrix(args.fault, args.plant, args.duration, args.seed, progress=show,
                                      matrix=m, criterion=c)  # fmt: skip
                    mats.append({"name": name, "title": m.title, "reference": m.reference_name,
                                 "bandwidth_chosen": m.bandwidth is None, "checked": m.checked,
                                 "duration_s": args.duration, "criterion": c,
                                 "wall_time_s": time.perf_counter() - t1, "runs": rows})  # fmt: skip
            finally:
                log.removeHandler(handler)
                log.setLevel(level)
                log.propagate = propagate
                handler.close()
            wall = time.perf_counter() - t0
            doc = {"controller": "adaptive", "period_s": PERIOD, "perturb": PERTURB, "seed": args.seed,
                   "wall_time_s": wall, "matrices": mats}  # fmt: skip
            (out / "faults.json").write_text(json.dumps(_jsonable(doc), indent=1, allow_nan=False) + "\n")
            n_runs = sum(len(m["runs"]) for m in mats)
            summary = ", ".join(f"{m['name']} {sum(not r['passed'] for r in m['runs'])}/{len(m['runs'])} "
                                "failed" for m in mats)  # fmt: skip
            print(f"faults: {n_runs} runs in {wall:.1f} s ({summary}); {out / 'faults.json'}, "
                  f"{out / 'faults.md'}"
                  + ("" if args.no_events_log else f", {out / 'events.log'}"))  # fmt: skip
        md = render_markdown(doc)
        if not args.from_json:
            (out / "faults.md").write_text(md)
        else:
            print(md, end="")
        if args.readme:
            update_readme(args.readme, render_readme(doc))
        checked = [m for m in doc["matrices"] if m["checked"]]
        if not checked or not all(m["runs"] for m in checked):
            src = args.from_json or "this run"
            names = ", ".join(m["name"] for m in doc["matrices"]) or "none"
            print(f"faults: nothing checked: {src} has no checked (primary) matrix with runs (matrices: "
                  f"{names}); exit status 1", file=sys.stderr)  # fmt: skip
            return 1
        ok = (all(r["passed"] for m in checked for r in m["runs"])
              and all(m["criterion"]["passed"] for m in checked))
        return 0 if ok else 1
    except USER_ERRORS as exc:
        return report_user_error("faults", exc)
