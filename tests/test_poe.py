"""The product of exponentials (youbot_model.poe) against Pinocchio and finite differences.

Every youBot variant (fixed / yaw / planar base, KUKA and thesis numbers, gripper on, fingers
locked) and two serial arms of example-robot-data (UR5, Panda with locked fingers), at 200
seeded random configurations within the joint limits (infinite limits clipped to ±π rad and
±1 m).
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from youbot_model import poe, screws
from youbot_model.exceptions import NonFiniteError, ShapeError, UnknownNameError, YoubotError

N_STATES = 200
TOL = 1e-10  # PoE vs Pinocchio: two exact computations, rounding only
RF = pin.ReferenceFrame

YOUBOTS = [(b, p) for b in ("fixed", "yaw", "planar") for p in ("kuka", "thesis")]
ROBOTS = [f"youbot-{b}-{p}" for b, p in YOUBOTS] + ["ur5", "panda"]
TOOLS = {"ur5": "tool0", "panda": "panda_hand_tcp"}


@functools.cache
def robot(name: str) -> pin.RobotWrapper:
    if name.startswith("youbot-"):
        _, base, params = name.split("-")
        return ym.load(base=base, params=params, gripper=True)
    return ym.load_example_robot(name)


@functools.cache
def setup(name: str):
    """(model, PoEModel, tool frame id, states q (N, n), velocities dq (N, n))."""
    model = robot(name).model
    tool = TOOLS.get(name, ym.TOOL_FRAME)
    pm = poe.extract(model, tool)
    rng = np.random.default_rng(ROBOTS.index(name))
    lo, hi = limits(model)
    Q = rng.uniform(lo, hi, size=(N_STATES, model.nq))
    dQ = rng.normal(size=(N_STATES, model.nv))
    return model, pm, model.getFrameId(tool), Q, dQ


def limits(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """Joint limits with infinite (or huge) ones clipped to ±π rad / ±1 m."""
    revolute = [model.joints[i].shortname() in poe.REVOLUTE_JOINTS for i in range(1, model.njoints)]
    clip = np.where(revolute, np.pi, 1.0)
    return np.maximum(model.lowerPositionLimit, -clip), np.minimum(model.upperPositionLimit, clip)


def pin_kinematics(model, data, q, dq=None):
    pin.computeJointJacobians(model, data, q)
    if dq is not None:
        pin.computeJointJacobiansTimeVariation(model, data, q, dq)
    pin.updateFramePlacements(model, data)


def derivative(f, q, dq, h=1e-4):
    """d/dt f(q + t dq) at t = 0, five-point central differences (error O(h⁴) + O(ε/h))."""
    return (8 * (f(q + h * dq) - f(q - h * dq)) - (f(q + 2 * h * dq) - f(q - 2 * h * dq))) / (12 * h)


def states(name):
    model, pm, fid, Q, dQ = setup(name)
    return model, model.createData(), pm, fid, zip(Q, dQ, strict=True)


# ---------------------------------------------------------------- against Pinocchio


@pytest.mark.parametrize("name", ROBOTS)
def test_fk_matches_pinocchio(name):
    model, data, pm, fid, qs = states(name)
    err = 0.0
    for q, _ in qs:
        pin_kinematics(model, data, q)
        err = max(err, np.abs(poe.fk(pm, q) - data.oMf[fid].homogeneous).max())
    assert err < TOL


@pytest.mark.parametrize("name", ROBOTS)
def test_link_poses_match_pinocchio(name):
    model, data, pm, _, qs = states(name)
    err = 0.0
    for q, _ in qs:
        pin_kinematics(model, data, q)
        oMi = np.array([data.oMi[i].homogeneous for i in range(1, model.njoints)])
        err = max(err, np.abs(poe.link_poses(pm, q) - oMi).max())
    assert err < TOL
    for i in range(pm.n):
        assert np.array_equal(pm.link_inertias[i], model.inertias[i + 1].matrix())


@pytest.mark.parametrize("name", ROBOTS)
def test_jacobians_match_pinocchio(name):
    """spatial = WORLD, body = LOCAL, world = LOCAL_WORLD_ALIGNED (thesis eqs. (14)-(18))."""
    model, data, pm, fid, qs = states(name)
    pairs = [
        (poe.spatial_jacobian, RF.WORLD),
        (poe.body_jacobian, RF.LOCAL),
        (poe.world_jacobian, RF.LOCAL_WORLD_ALIGNED),
    ]
    err = np.zeros(3)
    for q, _ in qs:
        pin_kinematics(model, data, q)
        for k, (f, frame) in enumerate(pairs):
            J_pin = pin.getFrameJacobian(model, data, fid, frame)
            err[k] = max(err[k], np.abs(f(pm, q) - J_pin).max())
    assert np.all(err < TOL), err


@pytest.mark.parametrize("name", ROBOTS)
def test_compute_frame_jacobian_agrees(name):
    """The one-call pinocchio.computeFrameJacobian on a subset (it redoes the kinematics)."""
    model, data, pm, fid, qs = states(name)
    for k, (q, _) in enumerate(qs):
        if k % 10:
            continue
        J = pin.computeFrameJacobian(model, data, q, fid, RF.LOCAL_WORLD_ALIGNED)
        assert np.abs(poe.world_jacobian(pm, q) - J).max() < TOL
        J = pin.computeFrameJacobian(model, data, q, fid, RF.WORLD)
        assert np.abs(poe.spatial_jacobian(pm, q) - J).max() < TOL


@pytest.mark.parametrize("name", ROBOTS)
def test_jacobian_dot_matches_pinocchio(name):
    model, data, pm, fid, qs = states(name)
    err = 0.0
    for q, dq in qs:
        pin_kinematics(model, data, q, dq)
        Jd = pin.getFrameJacobianTimeVariation(model, data, fid, RF.LOCAL_WORLD_ALIGNED)
        err = max(err, np.abs(poe.world_jacobian_dot(pm, q, dq) - Jd).max())
    assert err < TOL


@pytest.mark.parametrize("name", ROBOTS)
def test_tool_kinematics_is_fk_jacobian_and_jdot_dq_in_one_pass(name):
    _, _, pm, _, qs = states(name)
    err = 0.0
    for q, dq in qs:
        g, J, Jdq = poe.tool_kinematics(pm, q, dq)
        err = max(err, np.abs(g - poe.fk(pm, q)).max(), np.abs(J - poe.world_jacobian(pm, q)).max(),
                  np.abs(Jdq - poe.world_jacobian_dot(pm, q, dq) @ dq).max())  # fmt: skip
    assert err == 0.0  # the same operations
    q0 = setup(name)[3][0]
    with pytest.raises(ShapeError):
        poe.tool_kinematics(pm, q0, np.zeros(pm.n + 1))
    with pytest.raises(NonFiniteError):
        poe.tool_kinematics(pm, q0, np.full(pm.n, np.nan))


# ---------------------------------------------------------------- against finite differences


@pytest.mark.parametrize("name", ROBOTS)
def test_jacobian_dot_matches_finite_differences(name):
    _, _, pm, _, qs = states(name)
    err = 0.0
    for q, dq in qs:
        fd = derivative(functools.partial(poe.world_jacobian, pm), q, dq)
        err = max(err, np.abs(poe.world_jacobian_dot(pm, q, dq) - fd).max())
    assert err < 1e-9


@pytest.mark.parametrize("name", ROBOTS)
def test_world_jacobian_is_the_tool_velocity(name):
    """J q̇ = [ṗ; ω] (thesis eqs. (17)-(18)) by central differences of fk."""
    _, _, pm, _, qs = states(name)
    err = 0.0
    for q, dq in qs:
        dg = derivative(functools.partial(poe.fk, pm), q, dq)
        omega = screws.vex(dg[:3, :3] @ poe.fk(pm, q)[:3, :3].T)  # Ṙ Rᵀ = ω̂
        err = max(err, np.abs(poe.world_jacobian(pm, q) @ dq - np.r_[dg[:3, 3], omega]).max())
    assert err < 1e-9


@pytest.mark.parametrize("name", ROBOTS)
def test_analytic_jacobian_matches_finite_differences(name):
    """∂x/∂q of x = [p; ωθ] (thesis eqs. (10), (11)); x jumps at θ = π, so skip states near it."""
    _, _, pm, _, qs = states(name)
    x = functools.partial(poe.pose_vector, pm)
    err, used = 0.0, 0
    for q, _ in qs:
        if np.pi - np.linalg.norm(x(q)[3:]) < 1e-3:
            continue
        fd = np.array([derivative(x, q, e) for e in np.eye(pm.n)]).T
        err = max(err, np.abs(poe.analytic_jacobian(pm, q) - fd).max())
        used += 1
    assert used >= 0.95 * N_STATES
    assert err < 1e-9


def test_pose_vector_is_position_and_log():
    _, _, pm, _, qs = states("youbot-fixed-kuka")
    q = next(iter(qs))[0]
    g = poe.fk(pm, q)
    x = poe.pose_vector(pm, q)
    assert np.array_equal(x[:3], g[:3, 3])
    assert np.abs(screws.exp_so3(x[3:]) - g[:3, :3]).max() < 1e-14


# ---------------------------------------------------------------- the reference configuration and frame


@pytest.mark.parametrize("name", ["youbot-planar-thesis", "ur5"])
def test_fk_does_not_depend_on_q_ref(name):
    model, _, pm, _, qs = states(name)
    lo, hi = limits(model)
    q_ref = np.random.default_rng(7).uniform(lo, hi)
    pm2 = poe.extract(model, pm.tool_frame, q_ref=q_ref)
    assert np.array_equal(pm2.q_ref, q_ref)
    for k, (q, dq) in enumerate(qs):
        if k % 4:
            continue
        assert np.abs(poe.fk(pm2, q) - poe.fk(pm, q)).max() < TOL
        assert np.abs(poe.world_jacobian(pm2, q) - poe.world_jacobian(pm, q)).max() < TOL
        d = poe.world_jacobian_dot(pm2, q, dq) - poe.world_jacobian_dot(pm, q, dq)
        assert np.abs(d).max() < TOL


def _block(R: np.ndarray) -> np.ndarray:
    return np.kron(np.eye(2), R)


def test_base_frame_on_planar_youbot():
    """s = base_link at q_ref (base moved and turned): FK, Jacobians, gravity, links."""
    model = robot("youbot-planar-kuka").model
    data = model.createData()
    lo, hi = limits(model)
    rng = np.random.default_rng(11)
    q_ref = rng.uniform(lo, hi)
    pm = poe.extract(model, ym.TOOL_FRAME, q_ref=q_ref, base_frame="base_link")
    assert pm.base_frame == "base_link"
    pin_kinematics(model, data, q_ref)
    g_ws = data.oMf[model.getFrameId("base_link")].homogeneous
    g_sw = screws.inverse_se3(g_ws)
    assert np.abs(pm.gravity - g_sw[:3, :3] @ model.gravity.linear).max() < 1e-15
    assert np.abs(pm.gravity - [0.0, 0.0, -9.81]).max() < 1e-14  # the base only yaws
    fid = model.getFrameId(ym.TOOL_FRAME)
    for q in rng.uniform(lo, hi, size=(N_STATES, model.nq)):
        pin_kinematics(model, data, q)
        assert np.abs(poe.fk(pm, q) - g_sw @ data.oMf[fid].homogeneous).max() < TOL
        J = pin.getFrameJacobian(model, data, fid, RF.WORLD)
        assert np.abs(poe.spatial_jacobian(pm, q) - screws.adjoint(g_sw) @ J).max() < TOL
        J = pin.getFrameJacobian(model, data, fid, RF.LOCAL_WORLD_ALIGNED)
        assert np.abs(poe.world_jacobian(pm, q) - _block(g_sw[:3, :3]) @ J).max() < TOL
        J = pin.getFrameJacobian(model, data, fid, RF.LOCAL)
        assert np.abs(poe.body_jacobian(pm, q) - J).max() < TOL
        oMi = np.array([data.oMi[i].homogeneous for i in range(1, model.njoints)])
        assert np.abs(poe.link_poses(pm, q) - g_sw @ oMi).max() < TOL


def test_planar_seen_from_base_link_is_the_fixed_arm():
    """With the base joints at their reference values, the planar youBot's arm seen from
    base_link is the fixed youBot's arm seen from base_link."""
    planar, fixed = robot("youbot-planar-kuka").model, robot("youbot-fixed-kuka").model
    lo, hi = limits(planar)
    rng = np.random.default_rng(12)
    q_ref = rng.uniform(lo, hi)
    pm_p = poe.extract(planar, q_ref=q_ref, base_frame="base_link")
    pm_f = poe.extract(fixed, base_frame="base_link")
    for q in rng.uniform(lo, hi, size=(N_STATES, planar.nq)):
        q[:3] = q_ref[:3]
        assert np.abs(poe.fk(pm_p, q) - poe.fk(pm_f, q[3:])).max() < TOL
        d = poe.world_jacobian(pm_p, q)[:, 3:] - poe.world_jacobian(pm_f, q[3:])
        assert np.abs(d).max() < TOL


# ---------------------------------------------------------------- the model's contents


def test_extracted_contents_youbot():
    model = robot("youbot-planar-kuka").model
    pm = poe.extract(robot("youbot-planar-kuka"))  # a RobotWrapper is accepted too
    assert pm.n == 8 and pm.n_tool == 8
    assert pm.joint_types == ("prismatic",) * 2 + ("revolute",) * 6
    assert pm.joint_names == tuple(model.names[1:])
    assert pm.base_frame == "universe" and pm.tool_frame == ym.TOOL_FRAME
    assert np.array_equal(pm.q_ref, pin.neutral(model))
    assert np.array_equal(pm.damping, model.damping)
    assert np.array_equal(pm.friction, model.friction)
    assert np.array_equal(pm.gravity, model.gravity.linear)
    assert pm.twists.shape == (6, 8) and pm.link_frames0.shape == (8, 4, 4)
    assert pm.link_inertias.shape == (8, 6, 6)
    assert np.array_equal(pm.twists[:, 0], [1, 0, 0, 0, 0, 0])  # base_x along x
    assert not pm.twists.flags.writeable


def test_tool_on_an_inner_body():
    """A tool carried by an inner body: the joints after it get zero Jacobian columns."""
    model = robot("youbot-fixed-kuka").model
    data = model.createData()
    pm = poe.extract(model, "arm_link_3")
    assert pm.n_tool == 3
    fid = model.getFrameId("arm_link_3")
    for q in np.random.default_rng(3).uniform(*limits(model), size=(20, model.nq)):
        pin_kinematics(model, data, q)
        assert np.abs(poe.fk(pm, q) - data.oMf[fid].homogeneous).max() < TOL
        J = pin.getFrameJacobian(model, data, fid, RF.LOCAL_WORLD_ALIGNED)
        assert np.abs(poe.world_jacobian(pm, q) - J).max() < TOL


def test_hand_built_poe_model_thesis_appendix_a():
    """The thesis' Appendix A twists (mm there, m here) build a PoEModel directly."""
    _, y, z = np.eye(3)
    pts = np.array([[0, 0, 0], [33, 0, 267], [33, 0, 422], [33, 0, 557], [33, 0, 724]]) / 1000
    axes = [z, y, y, y, z]
    Xi = np.array([screws.twist_revolute(w, p) for w, p in zip(axes, pts, strict=True)]).T
    g0 = np.eye(4)
    g0[:3, 3] = [0.033, 0.0, 0.724]
    pm = poe.PoEModel(twists=Xi, g_st0=g0)
    assert pm.joint_types == ("revolute",) * 5 and np.array_equal(pm.q_ref, np.zeros(5))
    q = np.array([0.3, 0.2, -0.4, 0.5, 0.1])
    g = g0
    for i in reversed(range(5)):
        g = screws.exp_twist(Xi[:, i], q[i]) @ g
    assert np.abs(poe.fk(pm, q) - g).max() < 1e-15 * 10
    assert np.abs(poe.spatial_jacobian(pm, np.zeros(5)) - Xi).max() == 0.0


# ---------------------------------------------------------------- errors


def test_unknown_frames():
    model = robot("youbot-fixed-kuka").model
    with pytest.raises(UnknownNameError) as exc:
        poe.extract(model, "no_such_frame")
    assert ym.TOOL_FRAME in exc.value.valid and exc.value.kind == "frame"
    with pytest.raises(UnknownNameError):
        poe.extract(model, base_frame="nowhere")


def test_bad_arguments():
    model = robot("youbot-fixed-kuka").model
    pm = poe.extract(model)
    with pytest.raises(ShapeError):
        poe.extract(model, q_ref=np.zeros(4))
    with pytest.raises(NonFiniteError):
        poe.fk(pm, [0.0, 0.0, np.nan, 0.0, 0.0])
    with pytest.raises(ShapeError):
        poe.world_jacobian(pm, np.zeros(6))
    with pytest.raises(ShapeError):
        poe.world_jacobian_dot(pm, np.zeros(5), np.zeros(4))
    with pytest.raises(ShapeError):
        poe.PoEModel(twists=np.zeros((5, 3)), g_st0=np.eye(4))
    with pytest.raises(poe.UnsupportedModelError):  # not a unit axis
        poe.PoEModel(twists=np.array([[0, 0, 0, 0, 0, 2.0]]).T, g_st0=np.eye(4))


def _chain(*joints: pin.JointModel, parents: tuple[int, ...] | None = None) -> pin.Model:
    model = pin.Model()
    for i, jm in enumerate(joints):
        parent = i if parents is None else parents[i]
        jid = model.addJoint(parent, jm, pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.1])), f"j{i}")
        inertia = pin.Inertia(1.0 + i, np.array([0.01, 0.02, 0.05]), np.diag([0.01, 0.02, 0.03]))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        fid = model.addJointFrame(jid, -1)
        model.addBodyFrame(f"body{i}", jid, pin.SE3.Identity(), fid)
    return model


@pytest.mark.parametrize(
    "joint",
    [
        pin.JointModelFreeFlyer(),
        pin.JointModelRUBZ(),
        pin.JointModelSpherical(),
        pin.JointModelPlanar(),
        pin.JointModelHX(0.1),
    ],
    ids=lambda j: j.shortname(),
)
def test_unsupported_joints(joint):
    model = _chain(pin.JointModelRZ(), joint)
    with pytest.raises(poe.UnsupportedModelError) as exc:
        poe.extract(model, "body0")
    assert exc.value.joint == "j1"
    assert isinstance(exc.value, YoubotError)


def test_non_serial_chain():
    model = _chain(pin.JointModelRZ(), pin.JointModelRY(), pin.JointModelRX(), parents=(0, 1, 1))
    with pytest.raises(poe.UnsupportedModelError, match="serial"):
        poe.extract(model, "body2")


def test_all_supported_joint_types():
    """RX/RY/RZ, RevoluteUnaligned, PX/PY/PZ, PrismaticUnaligned on one chain vs Pinocchio."""
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    joints = [
        pin.JointModelRX(),
        pin.JointModelPY(),
        pin.JointModelRY(),
        pin.JointModelPZ(),
        pin.JointModelRZ(),
        pin.JointModelPX(),
        pin.JointModelRevoluteUnaligned(axis),
        pin.JointModelPrismaticUnaligned(axis),
    ]
    model = _chain(*joints)
    data = model.createData()
    pm = poe.extract(model, "body7")
    fid = model.getFrameId("body7")
    assert pm.joint_types == ("revolute", "prismatic") * 3 + ("revolute", "prismatic")
    for q in np.random.default_rng(5).uniform(-np.pi, np.pi, size=(50, 8)):
        dq = np.cos(q)
        pin_kinematics(model, data, q, dq)
        assert np.abs(poe.fk(pm, q) - data.oMf[fid].homogeneous).max() < TOL
        J = pin.getFrameJacobian(model, data, fid, RF.LOCAL_WORLD_ALIGNED)
        assert np.abs(poe.world_jacobian(pm, q) - J).max() < TOL
        Jd = pin.getFrameJacobianTimeVariation(model, data, fid, RF.LOCAL_WORLD_ALIGNED)
        assert np.abs(poe.world_jacobian_dot(pm, q, dq) - Jd).max() < TOL
