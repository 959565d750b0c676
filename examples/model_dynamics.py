#!/usr/bin/env python3
"""Use the youBot model's kinematics and dynamics in your own code.

Loads the 5-joint arm (KUKA's numbers), puts it at the thesis' "candle" pose with a little bend,
and prints the tool pose (forward kinematics, world frame), the tool Jacobian (world-aligned
axes at the tool), the joint-space inertia M(q), the gravity torque g(q), the Coriolis torque
C(q, q̇) q̇ and the Slotine–Li regressor Y with Y π = M q̈_r + C q̇_r + g.  Run:
``python examples/model_dynamics.py``.
"""

import numpy as np
import pinocchio as pin

import youbot_model as ym
from youbot_model import dynamics

np.set_printoptions(precision=4, suppress=True, linewidth=120)

robot = ym.load("fixed", "kuka")  # also "yaw" (6 joints) and "planar" (8 joints)
model, data = robot.model, robot.model.createData()
q = ym.pose("candle", model) + np.radians([0.0, 20.0, -30.0, 15.0, 0.0])  # [rad], URDF convention
dq = np.array([0.3, -0.2, 0.1, 0.4, -0.5])  # [rad/s]
print(f"joints: {', '.join(list(model.names)[1:])}")
print(f"q (thesis convention) = {np.degrees(ym.to_thesis(q))} deg")

# forward kinematics: the tool frame in the world
pin.framesForwardKinematics(model, data, q)
tool = model.getFrameId(ym.TOOL_FRAME)
T = data.oMf[tool]
print(f"tool position (world) = {T.translation * 1e3} mm")
print(f"tool z axis (world)   = {T.rotation[:, 2]}")

# the tool Jacobian: [linear (m/s per rad/s); angular (rad/s per rad/s)], world-aligned axes
pin.computeJointJacobians(model, data, q)
J = pin.getFrameJacobian(model, data, tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
print(f"tool Jacobian (6 x {model.nv}), rows vx vy vz [m/s], wx wy wz [rad/s] per rad/s:\n{J}")
print(f"tool velocity J q̇ = {J[:3] @ dq * 1e3} mm/s, {J[3:] @ dq} rad/s")

# dynamics (thesis eq. 24): M q̈ + C q̇ + g + F = τ
M = dynamics.mass_matrix(model, data, q)
g = dynamics.gravity(model, data, q)
C = dynamics.coriolis_matrix(model, data, q, dq)
print(f"M(q) [kg·m²]:\n{M}")
print(f"g(q) = {g} N·m")
print(f"C(q, q̇) q̇ = {C @ dq} N·m")
print(f"friction at q̇ = {dynamics.friction_torque(model, dq, smooth_width=1e-3)} N·m")

# the linear-in-parameters form the adaptive controller learns: Y(q, q̇, q̇_r, q̈_r) π
pi = dynamics.parameter_vector(model)  # 10 per body [kg, kg·m, kg·m²]
dq_r, ddq_r = dq + 0.1, np.full(model.nv, 0.5)
Y = dynamics.slotine_li_regressor(model, data, q, dq, dq_r, ddq_r)
tau = M @ ddq_r + C @ dq_r + g
print(f"regressor Y: {Y.shape[0]} x {Y.shape[1]} (10 parameters per body); masses π = {pi[::10]} kg")
print(f"Y π = {Y @ pi} N·m")
print(f"M q̈_r + C q̇_r + g = {tau} N·m (difference {np.abs(Y @ pi - tau).max():.1e} N·m)")
