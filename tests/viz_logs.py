"""Cheap, realistic logs for the playback and plot tests (helpers, not tests).

:func:`synthetic_log` writes a closed-loop log in exactly :func:`control.experiments.scenarios.save`'s layout
for any variant (5, 6 or 8 joints) without running a controller: every joint swings by
``amplitude`` [rad] about the circle's start pose, the desired motion leads by a small decaying
error, the tool poses are the model's forward kinematics, the torques are the model's inverse
dynamics, and the adaptive weights drift from 1.5× the true parameters towards them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.experiments.scenarios import CIRCLE_START_DEG, save
from control.sim.simulation import SimResult
from youbot_model import dynamics


def synthetic_log(out: Path, base: str = "planar", duration: float = 4.0, dt: float = 0.01,
                  amplitude: float = 0.6, period: float = 4.0) -> Path:  # fmt: skip
    """Write ``out/log.npz`` and ``out/result.json``; returns ``out/log.npz``."""
    robot = ym.load(base, "kuka")
    model, data = robot.model, robot.model.createData()
    nv = model.nv
    t = np.arange(0.0, duration + 1e-9, dt)
    q0 = pin.neutral(model)
    idx = [model.joints[model.getJointId(n)].idx_q for n in ym.ARM_JOINTS]
    q0[idx] = ym.from_thesis(np.radians(CIRCLE_START_DEG))
    w = 2 * np.pi / period
    phase = np.linspace(0.0, 1.5, nv)
    q = q0 + amplitude * np.sin(w * t[:, None] + phase) * np.where(np.arange(nv) < nv - 5, 0.5, 1.0)
    dq = amplitude * w * np.cos(w * t[:, None] + phase)
    err = 1e-3 * np.exp(-t)[:, None] * np.cos(3 * t[:, None] + phase) + 1e-7
    q_d, dq_d = q + err, dq
    ddq_d = -amplitude * w**2 * np.sin(w * t[:, None] + phase)
    fid = model.getFrameId(ym.TOOL_FRAME)
    log = {k: np.zeros((t.size, nv)) for k in ("tau", "tau_inertia", "tau_coriolis", "tau_gravity",
                                                "tau_friction", "tau_feedback")}  # fmt: skip
    tool = {k: np.zeros((t.size, 3)) for k in ("tool_pos", "tool_pos_d")}
    rot = {k: np.zeros((t.size, 3, 3)) for k in ("tool_rot", "tool_rot_d")}
    for i in range(t.size):
        log["tau_gravity"][i] = pin.computeGeneralizedGravity(model, data, q[i])
        log["tau_inertia"][i] = pin.crba(model, data, q[i]) @ ddq_d[i]
        log["tau_coriolis"][i] = pin.rnea(model, data, q[i], dq[i], np.zeros(nv)) - log["tau_gravity"][i]
        log["tau_friction"][i] = model.damping * dq_d[i] + model.friction * np.tanh(dq_d[i] / 5e-3)
        log["tau_feedback"][i] = 50.0 * err[i]
        for name, qq in (("", q[i]), ("_d", q_d[i])):
            pin.framesForwardKinematics(model, data, qq)
            tool["tool_pos" + name][i] = data.oMf[fid].translation
            rot["tool_rot" + name][i] = data.oMf[fid].rotation
    limit = model.effortLimit.copy()
    log["tau"] = np.clip(sum(log[k] for k in list(log) if k != "tau"), -limit, limit)
    pi = dynamics.parameter_vector(model)
    true = np.concatenate([pi, model.damping, model.friction])
    t_w = t[::5]
    drift = np.exp(-t_w / (duration / 3))[:, None]
    weights = true + 0.5 * drift * np.where(true != 0, true, 0.01)
    log.update(t=t, q=q, dq=dq, q_d=q_d, dq_d=dq_d, ddq_d=ddq_d, e=q_d - q, **tool, **rot,
               status=np.zeros(t.size, dtype=np.int64), t_w=t_w, weights=weights,
               effort_limit=limit)  # fmt: skip
    metrics = {"scenario": f"synthetic-{base}", "controller": "none", "plant": "forward kinematics",
               "base": base, "params": "kuka", "stable": True}  # fmt: skip
    save(SimResult(log, metrics), out, robot)
    return Path(out) / "log.npz"
