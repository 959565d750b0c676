"""Text summary of a model variant: joints, limits, masses, and the tool at the named poses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import youbot_model as ym

__all__ = ["describe"]


def describe(base: str, params: str) -> str:
    """A short text block describing one variant."""
    robot = ym.load(base, params)
    model, data = robot.model, robot.data
    mass = sum(model.inertias[i].mass for i in range(1, model.njoints))
    lines = [
        f"youBot base={base} params={params}: nq={model.nq}, moving mass {mass:.3f} kg, "
        f"URDF {robot.variant.urdf.name}",
        f"  {'joint':<12} {'lower [deg]':>11} {'upper [deg]':>11} {'effort [Nm]':>11} "
        f"{'damping':>8} {'friction':>8}",
    ]
    for jid in range(1, model.njoints):
        i = model.joints[jid].idx_q
        lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
        scale = 1.0 if model.joints[jid].shortname().startswith("JointModelP") else 180 / np.pi
        lines.append(
            f"  {model.names[jid]:<12} {lo * scale:>11.2f} {hi * scale:>11.2f} "
            f"{model.effortLimit[i]:>11.2f} {model.damping[i]:>8.2f} {model.friction[i]:>8.2f}"
        )
    fid = model.getFrameId(ym.TOOL_FRAME)
    for name in ym.POSES:
        q = ym.pose(name, model)
        pin.framesForwardKinematics(model, data, q)
        tip = data.oMf[fid]
        g = pin.computeGeneralizedGravity(model, data, q)
        lines.append(
            f"  {name:<14} tool at {np.array2string(tip.translation, precision=4)} m (world), "
            f"tool z axis {np.array2string(tip.rotation[:, 2], precision=3)}, "
            f"|g(q)|max {np.abs(g).max():.3f} N*m"
        )
    return "\n".join(lines)
