#!/usr/bin/env python3
"""Run the adaptive controller in your own control loop, against a plant of your own.

No simulator class: a 1 ms loop calls ``AdaptiveController.torque(...)`` and integrates the arm
itself — Pinocchio's forward dynamics ``aba`` plus the joints' viscous and (smoothed) Coulomb
friction, semi-implicit Euler in 10 sub-steps of 0.1 ms.  The controller starts from a model
whose masses, levers and inertias are off by up to ±50 % and knows no friction; it tracks a
joint-space sinusoid and learns on the way.  Run: ``python examples/own_control_loop.py [T]``
(T simulated seconds, default 4).
"""

import sys
import time

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control import AdaptiveController

duration = float(sys.argv[1]) if len(sys.argv) > 1 else 4.0
period, substeps = 1e-3, 10  # control period [s], plant steps per period

robot = ym.load("fixed", "kuka")
truth = robot.model  # the plant: true parameters, friction from the URDF
data = truth.createData()
believed = ym.perturbed_model(truth, 0.5, seed=1)  # what the controller starts from
ctrl = AdaptiveController(truth, init=believed, period=period, bandwidth=150.0)

q_center = ym.pose("candle", truth) + np.radians([0.0, 25.0, -40.0, 20.0, 0.0])
#: amplitudes [rad] and frequency [rad/s]: the wrist stays within its 2 N·m and 1 N·m limits
amp, w = np.radians([30.0, 15.0, 20.0, 15.0, 20.0]), 2 * np.pi / 5.0


def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Desired q [rad], q̇ [rad/s], q̈ [rad/s²] at time t [s] (faded in over the first second)."""
    s, ds, dds = (min(t, 1.0) ** 2 * (3 - 2 * min(t, 1.0)), 6 * min(t, 1.0) * (1 - min(t, 1.0)),
                  6 - 12 * min(t, 1.0) if t < 1.0 else 0.0)  # fmt: skip
    sin, cos = np.sin(w * t), np.cos(w * t)
    q = q_center + amp * s * sin
    dq = amp * (ds * sin + s * w * cos)
    ddq = amp * (dds * sin + 2 * ds * w * cos - s * w**2 * sin)
    return q, dq, ddq


def plant_step(q: np.ndarray, dq: np.ndarray, tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The arm over dt [s] with the torque held: aba + viscous d q̇ + Coulomb f tanh(q̇ / 1 mm/s)."""
    h = dt / substeps
    for _ in range(substeps):
        friction = truth.damping * dq + truth.friction * np.tanh(dq / 1e-3)
        ddq = pin.aba(truth, data, q, dq, tau - friction)
        dq = dq + h * ddq
        q = pin.integrate(truth, q, h * dq)
    return q, dq


q, dq = reference(0.0)[0], np.zeros(truth.nv)
errors, peak_ratio = [], 0.0
wall = time.perf_counter()
for k in range(round(duration / period)):
    t = k * period
    q_d, dq_d, ddq_d = reference(t)
    tau = ctrl.torque(q, dq, q_d, dq_d, ddq_d, period)  # [N·m], within the effort limits
    peak_ratio = max(peak_ratio, float(np.max(np.abs(tau) / ctrl.effort_limit)))
    q, dq = plant_step(q, dq, tau, period)
    errors.append(np.abs(q_d - q).max())
wall = time.perf_counter() - wall

errors = np.array(errors)
last = errors[-round(1.0 / period):]
d_hat, f_hat = ctrl.friction_weights
print(f"{duration:g} s simulated in {wall:.2f} s wall ({duration / wall:.2f}x real time)")
print(f"max joint error {errors.max():.2e} rad; over the last second {last.max():.2e} rad")
print(f"peak |torque| / effort limit {peak_ratio:.0%}")
print(f"learned viscous friction  {np.round(d_hat, 3)} N·m·s/rad (plant {truth.damping})")
print(f"learned Coulomb friction  {np.round(f_hat, 3)} N·m (plant {truth.friction})")
