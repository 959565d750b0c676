"""Text summary of a model: joints, limits, masses, and the tool at named poses.

:func:`describe` summarises a youBot variant (its named poses, :data:`youbot_model.POSES`);
:func:`describe_robot` any robot (:func:`youbot_model.load_robot`), at its neutral configuration
and at the middle of its joint ranges.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import youbot_model as ym

__all__ = ["describe", "describe_robot"]


def describe(base: str, params: str) -> str:
    """A short text block describing one youBot variant."""
    robot = ym.load(base, params)
    model = robot.model
    lines = [
        f"youBot base={base} params={params}: nq={model.nq}, moving mass {_mass(model):.3f} kg, "
        f"URDF {robot.variant.urdf.name}",
        *_joint_rows(model),
    ]
    poses = [(name, ym.pose(name, model)) for name in ym.POSES]
    lines += _pose_rows(model, robot.data, ym.TOOL_FRAME, poses)
    return "\n".join(lines)


def describe_robot(robot: pin.RobotWrapper, tool: str | None = None) -> str:
    """A short text block describing any robot: its joints (limits [deg for revolute, m for
    prismatic], effort [N·m or N], damping, friction), the moving mass [kg], and the tool frame
    (``tool``, default :func:`youbot_model.tool_frame`'s) at the neutral configuration and at the
    middle of the finite joint ranges (world frame, [m]).

    Raises:
        UnknownNameError: ``tool`` is not a frame of the model.
    """
    model = robot.model
    tool = ym.tool_frame(robot, tool)
    name = getattr(robot, "robot_name", None) or model.name
    urdf = getattr(robot, "urdf", None)
    lines = [
        f"{name}: nq={model.nq}, nv={model.nv}, moving mass {_mass(model):.3f} kg, tool frame {tool}"
        + (f", URDF {urdf}" if urdf is not None else ""),
        *_joint_rows(model, max(12, *(len(n) for n in model.names))),
    ]
    poses = [("neutral", pin.neutral(model))]
    if model.nq == model.nv:
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        finite = np.isfinite(lo) & np.isfinite(hi)
        poses.append(("mid-range", np.where(finite, 0.5 * (np.where(finite, lo, 0) + np.where(finite, hi, 0)),
                                            pin.neutral(model))))  # fmt: skip
    lines += _pose_rows(model, model.createData(), tool, poses)
    return "\n".join(lines)


def _mass(model: pin.Model) -> float:
    return float(sum(model.inertias[i].mass for i in range(1, model.njoints)))


def _joint_rows(model: pin.Model, width: int = 12) -> list[str]:
    """The joint table; a joint without a position range (continuous: nq = 2) shows ``-``."""
    lines = [f"  {'joint':<{width}} {'lower [deg]':>11} {'upper [deg]':>11} {'effort [Nm]':>11} "
             f"{'damping':>8} {'friction':>8}"]  # fmt: skip
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        i, iv = joint.idx_q, joint.idx_v
        lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
        scale = 1.0 if joint.shortname().startswith("JointModelP") else 180 / np.pi
        ranged = joint.nq == joint.nv
        limits = f"{lo * scale:>11.2f} {hi * scale:>11.2f}" if ranged else f"{'-':>11} {'-':>11}"
        lines.append(
            f"  {model.names[jid]:<{width}} {limits} "
            f"{model.effortLimit[iv]:>11.2f} {model.damping[iv]:>8.2f} {model.friction[iv]:>8.2f}"
        )
    return lines


def _pose_rows(model: pin.Model, data: pin.Data, tool: str, poses: list[tuple[str, np.ndarray]]) -> list[str]:
    fid = model.getFrameId(tool)
    lines = []
    for name, q in poses:
        pin.framesForwardKinematics(model, data, q)
        tip = data.oMf[fid]
        g = pin.computeGeneralizedGravity(model, data, q)
        lines.append(
            f"  {name:<14} tool at {np.array2string(tip.translation, precision=4)} m (world), "
            f"tool z axis {np.array2string(tip.rotation[:, 2], precision=3)}, "
            f"|g(q)|max {np.abs(g).max():.3f} N*m"
        )
    return lines
