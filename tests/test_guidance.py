"""Jacobian guidance (control.core.guidance) against independent references.

References: numpy's SVD and pseudo-inverse, finite differences of Pinocchio's kinematics, the
numpy-only screws module (exp/log on SO(3)), and the thesis' eq. (68) numbers.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import youbot_model as ym
from control.core.guidance import (
    Damping,
    GuidanceStatus,
    JacobianGuidance,
    TaskWeights,
    UnreachableError,
    UnreachableWarning,
    express_in_base,
    orientation_error,
    unrealisable_rotation_axis,
    zyz_angles,
)
from control.core.trajectories import CartesianSample, ObjectCapture
from youbot_model import screws as sc
from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError, UnknownNameError, YoubotError

SETTINGS = settings(max_examples=100, deadline=None, derandomize=True)
PI = math.pi
LWA = pin.LOCAL_WORLD_ALIGNED
TOOL = ym.TOOL_FRAME
Z3 = np.zeros(3)

# ---------------------------------------------------------------- helpers and strategies

coord = st.floats(-1.0, 1.0, allow_nan=False)
unit3 = st.tuples(coord, coord, coord).map(np.array).filter(lambda a: np.linalg.norm(a) > 0.1)
unit3 = unit3.map(lambda a: a / np.linalg.norm(a))
rotations = st.tuples(unit3, st.floats(0.0, PI)).map(lambda t: sc.exp_so3(t[0] * t[1]))


@pytest.fixture(scope="module")
def arm():
    return ym.load("fixed", "kuka")


@pytest.fixture(scope="module")
def planar():
    return ym.load("planar", "kuka")


def tool_pose(model, q):
    d = model.createData()
    pin.framesForwardKinematics(model, d, q)
    M = d.oMf[model.getFrameId(TOOL)]
    return M.translation.copy(), M.rotation.copy()


def static(p, R, v=Z3, w=Z3, a=Z3, dw=Z3) -> CartesianSample:
    return CartesianSample(np.asarray(p, float), np.asarray(R, float), np.asarray(v, float),
                           np.asarray(w, float), np.asarray(a, float), np.asarray(dw, float))  # fmt: skip


def jacobian(model, q):
    return pin.computeFrameJacobian(model, model.createData(), q, model.getFrameId(TOOL), LWA)


def dls_reference(J, lam):
    """Damped least-squares inverse from numpy's SVD: V diag(σ/(σ² + λ²)) Uᵀ."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    return Vt.T @ np.diag(s / (s**2 + lam**2)) @ U.T


def finite(res) -> bool:
    return all(np.isfinite(x).all() for x in (res.e_q, res.dq_d, res.ddq_d, res.task_error)) and all(
        math.isfinite(x) for x in (res.manipulability, res.sigma_min, res.damping, res.residual)
    )


# ---------------------------------------------------------------- orientation errors


@SETTINGS
@given(rotations, rotations)
def test_log_error_is_the_rotation_from_R_to_R_d(R, R_d):
    e, flags = orientation_error(R_d, R, "log")
    assert flags == GuidanceStatus.OK
    assert np.linalg.norm(e) <= PI + 1e-12
    assert np.abs(sc.exp_so3(e) @ R - R_d).max() < 1e-12
    # the same vector as the numpy reference log (antipodal at exactly π)
    ref = sc.log_so3(R_d @ R.T)
    if np.linalg.norm(ref) < PI - 1e-6:
        assert np.abs(e - ref).max() < 1e-12


@SETTINGS
@given(rotations, unit3, st.floats(1e-12, 1e-6))
def test_log_error_exact_near_zero(R, a, t):
    e, _ = orientation_error(sc.exp_so3(a * t) @ R, R, "log")
    assert np.abs(e - a * t).max() < 1e-15 + 1e-9 * t


@SETTINGS
@given(unit3, unit3, st.floats(-1e-3, 1e-3), st.floats(1e-9, 1e-4))
def test_log_error_continuous_across_absolute_half_turn(axis, R0_axis, s, h):
    """R(s) = exp((π + s) a) R0 crosses the half turn (the pointing-down tool); the error from
    R(s) to R(s + h) stays ≈ h a, while the thesis' differenced eq. (9) coordinates jump."""
    R0 = sc.exp_so3(0.3 * R0_axis)
    R = sc.exp_so3((PI + s) * axis) @ R0
    R_d = sc.exp_so3((PI + s + h) * axis) @ R0
    e, _ = orientation_error(R_d, R, "log")
    assert np.abs(e - h * axis).max() < 1e-12 + 1e-6 * h


def test_exp9_jumps_at_the_half_turn_log_does_not():
    a = np.array([0.6, 0.8, 0.0])
    R = sc.exp_so3((PI - 1e-4) * a)
    R_d = sc.exp_so3((PI + 1e-4) * a)  # 2e-4 rad further about the same axis
    e_log, _ = orientation_error(R_d, R, "log")
    e_9, _ = orientation_error(R_d, R, "exp9")
    assert np.abs(e_log - 2e-4 * a).max() < 1e-12
    assert np.linalg.norm(e_9) > 6.0  # the wrap: ≈ 2π − 2e-4 in the wrong direction


@SETTINGS
@given(unit3, st.floats(1e-9, 1e-4))
def test_log_error_antipodal_at_relative_half_turn(a, d):
    """The only discontinuity: relative angles π ∓ d give the two antipodal vectors ≈ ±πa."""
    R = sc.exp_so3(np.array([0.1, -0.2, 0.3]))
    e_minus, _ = orientation_error(sc.exp_so3((PI - d) * a) @ R, R, "log")
    e_plus, _ = orientation_error(sc.exp_so3((PI + d) * a) @ R, R, "log")
    assert np.abs(e_minus - (PI - d) * a).max() < 1e-8
    assert np.abs(e_plus + (PI - d) * a).max() < 1e-8


def test_exp9_at_zero_rotation_falls_back_without_nan():
    e, flags = orientation_error(np.eye(3), np.eye(3), "exp9")
    assert np.all(e == 0.0)
    assert GuidanceStatus.ORIENTATION_FALLBACK in flags and GuidanceStatus.ORIENTATION_SINGULAR in flags


@SETTINGS
@given(unit3, st.floats(1e-300, 1e-9))
def test_exp9_near_zero_reproduces_the_failure(a, t):
    """Eq. (9) near zero rotation: NaN (0/0) or a garbage value, always flagged, never NaN out."""
    e, flags = orientation_error(sc.exp_so3(a * t), np.eye(3), "exp9")
    assert np.isfinite(e).all()
    assert GuidanceStatus.ORIENTATION_SINGULAR in flags


def test_exp9_pointing_down_is_garbage_log_is_exact():
    R_down = np.array([[-1.0, 0, 0], [0, 1.0, 0], [0, 0, -1.0]])
    R = sc.exp_so3(np.array([1e-11, -2e-11, 0.0])) @ R_down  # 2e-11 rad off
    e_9, f_9 = orientation_error(R_down, R, "exp9")
    e_log, f_log = orientation_error(R_down, R, "log")
    assert GuidanceStatus.ORIENTATION_SINGULAR in f_9 and f_log == GuidanceStatus.OK
    assert np.abs(e_log - np.array([-1e-11, 2e-11, 0.0])).max() < 1e-17
    assert np.linalg.norm(e_9) > 1.0  # ~1e5 times too large: the thesis' "toggling" spikes


@SETTINGS
@given(st.floats(-3.0, 3.0), st.floats(0.1, 3.0), st.floats(-3.0, 3.0))
def test_zyz_angles_reconstruct(alpha, beta, gamma):
    tol = math.sqrt(PI**2 - beta**2)
    Rz = lambda x: sc.exp_so3([0.0, 0.0, x])  # noqa: E731
    R = Rz(alpha) @ sc.exp_so3([0.0, beta, 0.0]) @ Rz(gamma)
    a, b, g, singular = zyz_angles(R)
    assert b == pytest.approx(beta, abs=1e-12)
    if abs(alpha) < tol and abs(gamma) < tol:  # the thesis' saturation inactive
        assert not singular
        assert (a, g) == pytest.approx((alpha, gamma), abs=1e-12)
    else:
        assert singular


@SETTINGS
@given(rotations, unit3, st.floats(1e-7, 1e-4))
def test_zyz_error_agrees_with_log_to_first_order(R, a, t):
    _, beta, _, singular = zyz_angles(R)
    assume(not singular and math.sin(beta) > 0.2)  # away from gimbal lock: second order ~ t²/sin β
    R_d = sc.exp_so3(a * t) @ R
    e_zyz, _ = orientation_error(R_d, R, "zyz")
    assert np.abs(e_zyz - a * t).max() < 10 * t * t / math.sin(beta) + 1e-12


def test_zyz_gimbal_lock_pointing_down_is_flagged():
    R_down = np.array([[-1.0, 0, 0], [0, 1.0, 0], [0, 0, -1.0]])
    yawed = sc.exp_so3([0.0, 0.0, 0.2]) @ R_down
    e, flags = orientation_error(yawed, R_down, "zyz")
    assert GuidanceStatus.ORIENTATION_SINGULAR in flags
    assert np.isfinite(e).all()
    assert np.linalg.norm(e) < 0.01  # the saturation hides the 0.2 rad yaw error (documented)


# ---------------------------------------------------------------- eq. (68), J J⁺


def _pitch_axis(model, q):
    d = model.createData()
    pin.forwardKinematics(model, d, q)
    j2 = model.getJointId("arm_joint_2")
    return d.oMi[j2].rotation[:, 1]  # arm_joint_2 turns about its local y (JointModelRY)


def test_eq68_projection_at_capture_start(arm):
    """Thesis eq. (68): at the capture start with the pitch axis 30° from the platform's y axis,
    J J⁺ is the identity on position and on z rotation, and the x–y rotation block is
    (0.25, −0.433; −0.433, 0.75)."""
    m = arm.model
    q = ym.pose("capture_start", m)
    a0 = _pitch_axis(m, q)
    # joint 1 turns about −z (URDF): dq1 turns the pitch axis by −dq1 about z; aim at ψ = 120°
    # ((−sin 30°, cos 30°): 30° from y), the sign of the thesis' off-diagonal
    q[0] -= math.radians(120.0) - math.atan2(a0[1], a0[0])
    assert m.lowerPositionLimit[0] <= q[0] <= m.upperPositionLimit[0]
    a = _pitch_axis(m, q)
    assert math.degrees(math.acos(a[1])) == pytest.approx(30.0, abs=1e-9)
    J, J_pinv, _, lam = JacobianGuidance(arm).pseudo_inverse(q)
    assert lam == 0.0
    P = J @ J_pinv
    assert np.abs(P[:3, :3] - np.eye(3)).max() < 1e-9
    assert P[5, 5] == pytest.approx(1.0, abs=1e-9)
    assert np.abs(P[:3, 3:]).max() < 1e-9 and np.abs(P[3:, :3]).max() < 1e-9
    assert np.abs(P[3:5, 5]).max() < 1e-9
    np.testing.assert_allclose(P[3:5, 3:5], [[0.25, -0.433], [-0.433, 0.75]], atol=1e-3)
    # it is I − bbᵀ with b the unrealisable rotation axis (horizontal, ⊥ the pitch axis)
    b = unrealisable_rotation_axis(J)
    assert abs(b @ a) < 1e-9 and abs(b[2]) < 1e-9
    np.testing.assert_allclose(P[3:, 3:], np.eye(3) - np.outer(b, b), atol=1e-9)


# ---------------------------------------------------------------- the damped least squares


@pytest.mark.parametrize("base,model_base", [("arm", "fixed"), ("arm", "yaw"), ("freedoms", "planar")])
def test_dls_matches_svd_reference(base, model_base):
    robot = ym.load(model_base, "kuka")
    m = robot.model
    g = JacobianGuidance(robot, base=base)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.uniform(np.clip(m.lowerPositionLimit, -3, 3), np.clip(m.upperPositionLimit, -3, 3))
        J = jacobian(m, q)
        s = np.linalg.svd(J, compute_uv=False)
        _, X, sigma, lam = g.pseudo_inverse(q)
        eps, lmax = g.damping
        lam_ref = 0.0 if s[-1] >= eps else lmax * math.sqrt(1 - (s[-1] / eps) ** 2)
        # σ_min from the Gram matrix's eigenvalue: σ² to rounding of ‖J‖², so σ to ~1e-8 absolute
        assert abs(sigma**2 - s[-1] ** 2) < 1e-14
        assert lam == pytest.approx(lam_ref, rel=1e-6, abs=1e-9)
        np.testing.assert_allclose(X, dls_reference(J, lam), atol=1e-9 * max(1.0, np.abs(X).max()))
        res = g.update(q, np.zeros(m.nv), static(*tool_pose(m, q)))
        assert res.manipulability == pytest.approx(np.prod(s), rel=1e-6, abs=1e-9)


def test_candle_is_singular_damped_and_finite(arm):
    m = arm.model
    q = ym.pose("candle", m)
    p, R = tool_pose(m, q)
    g = JacobianGuidance(arm)
    target = static(p + np.array([0.01, 0.0, 0.0]), R, v=[0.05, 0.0, 0.0], w=[0, 0, 0.3])
    res = g.update(q, np.full(5, 0.1), target)
    assert GuidanceStatus.NEAR_SINGULAR in res.status
    assert res.sigma_min < 1e-7 and res.manipulability < 1e-9  # exactly 0 up to rounding (√ε‖J‖)
    assert res.damping == pytest.approx(g.damping.lambda_max, rel=1e-9)
    assert finite(res)
    # the damped step is bounded: |e_q| ≤ |e| / (2λ) along any direction
    assert np.linalg.norm(res.e_q) <= 0.01 / (2 * res.damping) + 1e-12


def test_stretched_arm_is_singular(arm):
    m = arm.model
    q = ym.pose("candle", m)
    q[1] += 1.0  # tilt the straight arm forward: still stretched (elbow singularity)
    res = JacobianGuidance(arm).update(q, np.zeros(5), static(*tool_pose(m, q)))
    assert GuidanceStatus.NEAR_SINGULAR in res.status and finite(res)


# ---------------------------------------------------------------- J̇q̇ and the rates


def test_joint_rates_solve_eq11_with_finite_difference_jdot():
    """Yaw model (6 joints, J invertible): J q̇_d = ẋ_d and J q̈_d + J̇q̇ = ẍ_d, with J̇q̇ from
    central differences of Pinocchio's Jacobian along q̇ (not from the guidance's path)."""
    robot = ym.load("yaw", "kuka")
    m = robot.model
    rng = np.random.default_rng(3)
    # the yaw and joint-1 axes are both vertical: σ_min ~ 0.01 here; no damping for this test
    g = JacobianGuidance(robot, damping=Damping(1e-4, 1e-3))
    q_tilted = ym.pose("capture_start", m)
    q_tilted[4] -= math.pi / 3  # tool 60° from vertical (pointing down, J would be rank 5)
    for _ in range(10):
        q = q_tilted + rng.uniform(-0.3, 0.3, m.nq)
        dq = rng.uniform(-1.0, 1.0, m.nv)
        xd, xdd = rng.uniform(-0.2, 0.2, 6), rng.uniform(-1.0, 1.0, 6)
        p, R = tool_pose(m, q)
        res = g.update(q, dq, static(p, R, xd[:3], xd[3:], xdd[:3], xdd[3:]))
        assert res.status == GuidanceStatus.OK
        J = jacobian(m, q)
        h = 1e-6
        Jdq = (jacobian(m, q + h * dq) - jacobian(m, q - h * dq)) @ dq / (2 * h)
        np.testing.assert_allclose(J @ res.dq_d, xd, atol=1e-12)
        np.testing.assert_allclose(J @ res.ddq_d + Jdq, xdd, atol=1e-7)
        np.testing.assert_allclose(res.e_q, 0.0, atol=1e-13)


def test_five_joint_rates_are_least_squares(arm):
    m = arm.model
    rng = np.random.default_rng(5)
    g = JacobianGuidance(arm)
    q = ym.pose("capture_start", m)
    dq = rng.uniform(-1, 1, 5)
    p, R = tool_pose(m, q)
    e = np.array([1e-3, -2e-3, 1e-3, 2e-3, -1e-3, 3e-3])
    xd, xdd = rng.uniform(-0.2, 0.2, 6), rng.uniform(-1, 1, 6)
    res = g.update(q, dq, static(p + e[:3], sc.exp_so3(e[3:]) @ R, xd[:3], xd[3:], xdd[:3], xdd[3:]))
    J = jacobian(m, q)
    J_pinv = np.linalg.pinv(J)
    h = 1e-6
    Jdq = (jacobian(m, q + h * dq) - jacobian(m, q - h * dq)) @ dq / (2 * h)
    np.testing.assert_allclose(res.e_q, J_pinv @ res.task_error, atol=1e-12)
    np.testing.assert_allclose(res.task_error[:3], e[:3], atol=1e-15)
    np.testing.assert_allclose(res.dq_d, J_pinv @ xd, atol=1e-12)
    np.testing.assert_allclose(res.ddq_d, J_pinv @ (xdd - Jdq), atol=1e-7)


# ---------------------------------------------------------------- task weights (eq. 72)


def test_task_weights_forms(arm):
    m = arm.model
    q = ym.pose("capture_start", m)
    p, R = tool_pose(m, q)
    e = np.array([1e-3, -2e-3, 1e-3, 2e-3, -1e-3, 3e-3])
    s = static(p + e[:3], sc.exp_so3(e[3:]) @ R, [0.01, 0, 0], [0, 0, 0.1])
    J = jacobian(m, q)
    e_x = JacobianGuidance(arm).update(q, np.zeros(5), s).task_error
    # literal eq. (72): pinv of the unweighted J applied to K e
    K = np.diag([1, 1, 1, 1, 0.0, 1])
    lit = JacobianGuidance(arm, task_weights=TaskWeights.eq72(0.0)).update(q, np.zeros(5), s)
    np.testing.assert_allclose(lit.e_q, np.linalg.pinv(J) @ K @ e_x, atol=1e-12)
    np.testing.assert_allclose(lit.dq_d, np.linalg.pinv(J) @ [0.01, 0, 0, 0, 0, 0.1], atol=1e-12)
    # weighted least squares with a diagonal (6,)
    k = np.array([1.0, 1.0, 1.0, 0.5, 0.2, 1.0])
    wls = JacobianGuidance(arm, task_weights=k).update(q, np.zeros(5), s)
    np.testing.assert_allclose(wls.e_q, np.linalg.lstsq(np.diag(k) @ J, k * e_x, rcond=None)[0], atol=1e-12)
    # the realisable selection: S J invertible, e_q = (S J)⁻¹ S e
    S = TaskWeights.realisable(J)
    assert S.W.shape == (5, 6)
    sel = JacobianGuidance(arm, task_weights=S).update(q, np.zeros(5), s)
    np.testing.assert_allclose(sel.e_q, np.linalg.solve(S.W @ J, S.W @ e_x), atol=1e-12)
    # selection by names: position + z rotation (4 rows < 5 joints: minimum-norm solution)
    g4 = JacobianGuidance(arm, task_weights=TaskWeights.select(("x", "y", "z", "rz")))
    sel4 = g4.update(q, np.zeros(5), s)
    np.testing.assert_allclose(sel4.e_q, np.linalg.pinv(J[[0, 1, 2, 5]]) @ e_x[[0, 1, 2, 5]], atol=1e-12)


def test_task_weight_errors(arm):
    with pytest.raises(ShapeError):
        JacobianGuidance(arm, task_weights=np.ones((2, 5)))
    with pytest.raises(OptionError):
        JacobianGuidance(arm, task_weights=np.zeros(6))
    with pytest.raises(OptionError):
        TaskWeights(np.ones((2, 6)))  # rank 1
    with pytest.raises(UnknownNameError):
        TaskWeights.select(("x", "pitch"))
    with pytest.raises(NonFiniteError):
        TaskWeights(np.full((1, 6), np.nan))


# ---------------------------------------------------------------- reachability


def test_far_target_is_unreachable_finite_warn_raise(arm):
    m = arm.model
    q = ym.pose("capture_start", m)
    p, R = tool_pose(m, q)
    far = static(p + np.array([1.0, 0.0, 0.0]), R)
    res = JacobianGuidance(arm).update(q, np.zeros(5), far)
    assert GuidanceStatus.UNREACHABLE in res.status and finite(res)
    with pytest.warns(UnreachableWarning, match="out of reach"):
        JacobianGuidance(arm, on_unreachable="warn").update(q, np.zeros(5), far)
    g = JacobianGuidance(arm, on_unreachable="raise")
    with pytest.raises(UnreachableError) as info:
        g.update(q, np.zeros(5), far)
    err = info.value
    assert isinstance(err, YoubotError)
    assert err.distance > err.reach > 0.4
    assert f"{err.distance:.4f} m" in str(err) and f"reach {err.reach:.4f} m" in str(err)
    # the geometric test is a true bound: the reach is the chain length from joint 1's origin
    assert g.reach == pytest.approx(0.038 + 0.155 + 0.135 + 0.13 + 0.06, abs=2e-3)


def test_persistent_irreducible_error_is_unreachable(arm):
    """A rotation about the axis the 5-joint arm cannot make: within the reach sphere, but the
    step cannot remove the error; flagged only after reach_persist updates."""
    m = arm.model
    q = ym.pose("capture_start", m)
    p, R = tool_pose(m, q)
    b = unrealisable_rotation_axis(jacobian(m, q))
    s = static(p, sc.exp_so3(0.1 * b) @ R)
    g = JacobianGuidance(arm, reach_persist=5)
    flags = [g.update(q, np.zeros(5), s).status for _ in range(6)]
    assert [GuidanceStatus.UNREACHABLE in f for f in flags] == [False] * 4 + [True] * 2
    res = g.update(q, np.zeros(5), s)
    assert res.residual == pytest.approx(0.1, rel=1e-6) and finite(res)
    g.reset()
    assert GuidanceStatus.UNREACHABLE not in g.update(q, np.zeros(5), s).status


# ---------------------------------------------------------------- joint limits


def _near_upper_limit(arm, joint=2, gap=0.01):
    m = arm.model
    q = ym.pose("capture_start", m)
    q[joint] = m.upperPositionLimit[joint] - gap
    return m, q


def test_joint_limit_clamp(arm):
    m, q = _near_upper_limit(arm)
    J = jacobian(m, q)
    p, R = tool_pose(m, q)
    xd = J @ np.array([0.0, 0.0, 1.0, 0.0, 0.0])  # a task velocity driving joint 3 upwards
    g = JacobianGuidance(arm, limit_margin=0.02)
    res = g.update(q, np.zeros(5), static(p + 1e-3 * xd[:3], R, xd[:3], xd[3:], xd[:3], xd[3:]))
    assert GuidanceStatus.JOINT_LIMIT in res.status and res.limited == ("arm_joint_3",)
    assert res.dq_d[2] == 0.0 and res.ddq_d[2] <= 0.0
    assert q[2] + res.e_q[2] <= m.upperPositionLimit[2] - 0.02 + 1e-15
    assert finite(res)
    off = JacobianGuidance(arm, limits="off").update(q, np.zeros(5), static(p, R, xd[:3], xd[3:]))
    assert off.limited == () and GuidanceStatus.JOINT_LIMIT not in off.status
    assert off.dq_d[2] == pytest.approx(1.0, abs=1e-9)


def test_joint_limit_redirect_keeps_the_task_with_spare_freedoms(planar):
    """Planar base as freedoms (8 columns): without the limited joint 7 remain, the task
    velocity is still met exactly."""
    m = planar.model
    q = ym.pose("capture_start", m)
    j3 = m.joints[m.getJointId("arm_joint_3")].idx_q
    q[j3] = m.upperPositionLimit[j3] - 0.01
    J = jacobian(m, q)
    xd = J @ np.eye(m.nv)[j3]
    p, R = tool_pose(m, q)
    g = JacobianGuidance(planar, base="freedoms", limits="redirect")
    res = g.update(q, np.zeros(m.nv), static(p, R, xd[:3], xd[3:]))
    assert res.limited == ("arm_joint_3",) and GuidanceStatus.JOINT_LIMIT in res.status
    assert res.dq_d[j3] == 0.0 and res.ddq_d[j3] == 0.0
    np.testing.assert_allclose(J @ res.dq_d, xd, atol=1e-10)


# ---------------------------------------------------------------- mobile base


def test_moving_base_cancels_a_known_base_velocity(planar):
    """base="moving": the world tool velocity J_b v_b + J_a q̇_d equals the desired one (zero:
    held still in the world), checked on the world FK by central differences."""
    m = planar.model
    q_full = ym.pose("capture_start", m)
    q = q_full[3:]
    p, R = tool_pose(m, q_full)
    g = JacobianGuidance(planar, base="moving")
    for vb in ([0.1, 0.0, 0.0], [0.05, -0.08, 0.3]):
        vb = np.array(vb)
        res = g.update(q, np.zeros(5), static(p, R), base_velocity=vb)
        assert res.status == GuidanceStatus.OK
        h = 1e-6
        # base pose after ±h: (x, y, yaw) = ±h vb for a small step (the twist's first order)
        qp, qm = q_full.copy(), q_full.copy()
        qp[:3], qm[:3] = h * vb, -h * vb
        qp[3:], qm[3:] = q + h * res.dq_d, q - h * res.dq_d
        (pp, Rp), (pm, Rm) = tool_pose(m, qp), tool_pose(m, qm)
        assert np.abs((pp - pm) / (2 * h)).max() < 1e-8
        assert np.abs(sc.log_so3(Rp @ Rm.T) / (2 * h)).max() < 1e-8
        J = jacobian(m, q_full)
        # to 1e-12 in position; the tool is 3e-11 rad off vertical, so the base yaw rate has a
        # ~1e-11 component along the rotation the arm cannot make
        np.testing.assert_allclose(J[:3, :3] @ vb + J[:3, 3:] @ res.dq_d, 0.0, atol=1e-12)
        np.testing.assert_allclose(J[3:, :3] @ vb + J[3:, 3:] @ res.dq_d, 0.0, atol=1e-10)


@pytest.mark.parametrize("velocity_frame", ["world", "base"])
def test_moving_base_world_and_relative_rates_agree(planar, velocity_frame):
    """World rates + base velocity (this module) vs ObjectCapture.sample_in_base's relative rates
    (another derivation, in trajectories.py): the same q̇_d and q̈_d on the trajectory."""
    m = planar.model
    q_full = ym.pose("capture_start", m)
    q = q_full[3:]
    p_B, R_B = tool_pose(m, q_full)
    t, base0, vb_cmd = 0.7, np.array([0.2, -0.1, 0.4]), np.array([0.1, 0.05, 0.3])
    ov = np.array([0.02, -0.01, 0.01])  # the object's world velocity
    probe = ObjectCapture(Z3, base_velocity=vb_cmd, base_start=base0, velocity_frame=velocity_frame)
    x, y, yaw = probe.base_pose(t)
    c, s = math.cos(yaw), math.sin(yaw)
    Rb = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    cap = ObjectCapture(Rb @ p_B + [x, y, 0] - ov * t, base_velocity=vb_cmd, object_velocity=ov,
                        R=Rb @ R_B, base_start=base0, velocity_frame=velocity_frame)  # fmt: skip
    vw = cap.base_velocity(t)
    h = 1e-5
    aw = (cap.base_velocity(t + h) - cap.base_velocity(t - h)) / (2 * h)
    vb = np.array([c * vw[0] + s * vw[1], -s * vw[0] + c * vw[1], vw[2]])
    ab = np.array([c * aw[0] + s * aw[1], -s * aw[0] + c * aw[1], aw[2]])
    g_w = JacobianGuidance(planar, base="moving")
    g_r = JacobianGuidance(planar, base="moving", sample_rates="relative")
    s_r = cap.sample_in_base(t)
    assert np.abs(s_r.p - p_B).max() < 1e-12
    dq = g_r.update(q, np.zeros(5), s_r).dq_d  # on the trajectory: the desired relative motion
    a = g_w.update(q, dq, express_in_base(cap.sample(t), cap.base_pose(t)), vb, ab)
    b = g_r.update(q, dq, s_r)
    np.testing.assert_allclose(a.dq_d, b.dq_d, atol=1e-12)
    np.testing.assert_allclose(a.ddq_d, b.ddq_d, atol=1e-8)


def _tilted(planar):
    m = planar.model
    q = ym.pose("capture_start", m)
    q[m.joints[m.getJointId("arm_joint_4")].idx_q] -= math.pi / 3  # tool 60° from vertical
    return m, q


def test_freedoms_reach_a_6d_target_the_arm_cannot(planar):
    """Gauss–Newton on the guidance's e_θ (q ← q + e_θ) towards a pose rotated about the arm's
    unrealisable axis: the 5-joint arm stalls at the rotation it cannot make, the 8 freedoms
    reach it (checked on Pinocchio's FK)."""
    m, q = _tilted(planar)
    p, R = tool_pose(m, q)
    arm_idx = np.arange(3, 8)
    b = unrealisable_rotation_axis(jacobian(m, q)[:, arm_idx])
    target = static(p + np.array([0.01, -0.01, 0.0]), sc.exp_so3(0.1 * b) @ R)
    fixed = ym.load("fixed", "kuka")
    cases = ((planar, "freedoms", q.copy(), None), (fixed, "arm", q[arm_idx].copy(), 0.02))
    for robot, base, q_i, tol in cases:
        g = JacobianGuidance(robot, base=base, limits="off")
        for _ in range(30):
            q_i = q_i + g.update(q_i, np.zeros(q_i.size), target).e_q
        p_i, R_i = tool_pose(robot.model, q_i)
        err = np.linalg.norm(sc.log_so3(target.R @ R_i.T))
        if tol is None:
            assert err < 1e-12 and np.linalg.norm(target.p - p_i) < 1e-12
        else:
            assert err > tol


def test_base_modes_and_shapes(planar, arm):
    g = JacobianGuidance(planar, base="moving")
    assert g.n == 5 and g.joint_names == ym.ARM_JOINTS
    q = ym.pose("capture_start", planar.model)
    s = static(*tool_pose(planar.model, q))
    res = g.update(q[3:], np.zeros(5), s, base_velocity=np.zeros(3))
    assert res.e_q.shape == res.dq_d.shape == res.ddq_d.shape == (5,) and res.task_error.shape == (6,)
    with pytest.raises(OptionError, match="base_velocity"):
        g.update(q[3:], np.zeros(5), s)
    with pytest.raises(OptionError, match="base_velocity"):
        JacobianGuidance(arm).update(q[3:], np.zeros(5), s, base_velocity=np.zeros(3))
    with pytest.raises(OptionError, match="planar"):
        JacobianGuidance(arm, base="moving")
    with pytest.raises(OptionError):
        JacobianGuidance(arm, base="freedoms")
    with pytest.raises(OptionError):
        JacobianGuidance(planar, base="arm")
    assert JacobianGuidance(planar, base="freedoms").n == 8


# ---------------------------------------------------------------- input validation


def test_update_rejects_bad_shapes_and_values(arm):
    m = arm.model
    q = ym.pose("capture_start", m)
    s = static(*tool_pose(m, q))
    g = JacobianGuidance(arm)
    with pytest.raises(ShapeError, match="q"):
        g.update(q[:4], np.zeros(5), s)
    with pytest.raises(NonFiniteError, match="dq"):
        g.update(q, np.array([0, 0, np.nan, 0, 0]), s)
    with pytest.raises(ShapeError, match="sample"):
        g.update(q, np.zeros(5), (s.p, s.R))
    with pytest.raises(ShapeError, match=r"sample\.R"):
        g.update(q, np.zeros(5), s._replace(R=np.eye(2)))
    for field in ("p", "v", "w", "a", "dw"):
        bad = s._replace(**{field: np.array([0.0, np.inf, 0.0])})
        with pytest.raises(NonFiniteError, match=rf"sample\.{field}"):
            g.update(q, np.zeros(5), bad)
    R = s.R.copy()
    R[2, 2] = np.nan  # Pinocchio's log3 would silently return 0 for this one
    with pytest.raises(NonFiniteError, match=r"sample\.R"):
        g.update(q, np.zeros(5), s._replace(R=R))
    # lists are accepted
    res = g.update(q.tolist(), [0.0] * 5, CartesianSample(*(np.asarray(f).tolist() for f in s)))
    assert res.status == GuidanceStatus.OK


def test_constructor_rejects_bad_options(arm):
    for kw, err in (
        ({"orientation": "euler"}, UnknownNameError),
        ({"limits": "soft"}, UnknownNameError),
        ({"on_unreachable": "ignore"}, UnknownNameError),
        ({"base": "mobile"}, UnknownNameError),
        ({"sample_rates": "body"}, UnknownNameError),
        ({"tool_frame": "nose"}, UnknownNameError),
        ({"damping": (-1.0, 0.1)}, OptionError),
        ({"damping": 0.5}, OptionError),
        ({"limit_margin": -0.1}, OptionError),
        ({"reach_persist": 0}, OptionError),
    ):
        with pytest.raises(err) as info:
            JacobianGuidance(arm, **kw)
        if err is UnknownNameError:
            assert info.value.valid  # lists the valid choices
    with pytest.raises(UnknownNameError, match="log, exp9, zyz"):
        JacobianGuidance(arm, orientation="euler")
    assert JacobianGuidance(arm, damping=Damping(0.01, 0.02)).damping == (0.01, 0.02)


def test_exp9_guidance_at_zero_rotation_no_nan(arm):
    """At a pose whose tool rotation is the identity, eq. (9) is 0/0: the guidance falls back to
    zero orientation error, flags it, and its outputs stay finite."""
    m = arm.model
    q = ym.pose("candle", m)
    q[4] -= 0.0  # the candle's tool is turned ~1° about z; find the joint-5 angle giving R = I
    _, R = tool_pose(m, q)
    q[4] += math.atan2(R[1, 0], R[0, 0])  # joint 5 turns about −z
    p, R = tool_pose(m, q)
    assert np.abs(R - np.eye(3)).max() < 1e-15
    g = JacobianGuidance(arm, orientation="exp9")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = g.update(q, np.zeros(5), static(p + np.array([0.0, 0.0, -1e-3]), np.eye(3)))
    assert GuidanceStatus.ORIENTATION_SINGULAR in res.status and finite(res)
    assert np.all(res.task_error[3:] == 0.0) or GuidanceStatus.ORIENTATION_FALLBACK not in res.status


# ---------------------------------------------------------------- extreme inputs: both paths agree

Q_EDGE = np.array([0.1, 0.5, -1.0, 0.4, 0.2])
REFLECTION = np.diag([1.0, 1.0, -1.0])
SHEAR = np.eye(3) + np.array([[0.0, 1e-3, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
NAN_R = np.diag([1.0, np.nan, 1.0])
NEAR_R = sc.exp_so3(np.array([0.1, -0.2, 0.3])) + 1e-9  # 1e-9 off: accepted (re-orthonormalised)
FULL = np.full(3, 1.0)

#: (id, sample field overrides, dq scale [rad/s], expected error or None for a finite result)
EDGES = [
    ("a=1e307", {"a": 1e307 * FULL}, 0.0, OptionError),
    ("a=1e308", {"a": 1e308 * FULL}, 0.0, OptionError),
    ("dw=max", {"dw": 1.7976931348623157e308 * FULL}, 0.0, OptionError),
    ("p=1e300", {"p": np.array([1e300, 0.0, 0.3])}, 0.0, OptionError),
    ("v=2e5", {"v": np.array([2e5, 0.0, 0.0])}, 0.0, OptionError),
    ("dw=1.1e7", {"dw": np.array([0.0, 0.0, -1.1e7])}, 0.0, OptionError),
    ("w=1e200", {"w": 1e200 * FULL}, 0.0, OptionError),
    ("a=-inf", {"a": np.array([0.0, -np.inf, 0.0])}, 0.0, NonFiniteError),
    ("R=2I", {"R": 2.0 * np.eye(3)}, 0.0, OptionError),
    ("R=-I", {"R": -np.eye(3)}, 0.0, OptionError),
    ("R=reflection", {"R": REFLECTION}, 0.0, OptionError),
    ("R=sheared", {"R": SHEAR}, 0.0, OptionError),
    ("R=NaN inside", {"R": NAN_R}, 0.0, NonFiniteError),
    ("R=1e-9 off", {"R": NEAR_R}, 0.0, None),
    ("in range", {"v": 5e4 * FULL, "w": -5e4 * FULL, "a": 5e6 * FULL, "dw": -5e6 * FULL}, 0.0, None),
    ("subnormal", {"a": np.full(3, 5e-324), "v": np.full(3, -5e-324)}, 5e-324, None),
    ("dq=1e100", {}, 1e100, None),  # huge but finite targets (no range on dq, and no overflow)
    ("dq=1e155", {}, 1e155, NonFiniteError),  # J̇q̇ overflows: refused, never returned
]


def _edge_sample(overrides):
    f = {"p": np.array([0.3, 0.0, 0.3]), "R": np.eye(3), "v": Z3, "w": Z3, "a": Z3, "dw": Z3}
    f.update(overrides)
    return CartesianSample(*(np.asarray(f[k], dtype=float) for k in ("p", "R", "v", "w", "a", "dw")))


def _outcome(call):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            res = call()
        except YoubotError as exc:
            return type(exc)
    return res


@pytest.mark.parametrize("limits", ["clamp", "off"])
@pytest.mark.parametrize(("what", "fields", "dq_scale", "expected"), EDGES, ids=[e[0] for e in EDGES])
def test_extreme_inputs_raise_or_give_finite_targets_on_both_paths(arm, limits, what, fields, dq_scale,
                                                                   expected):  # fmt: skip
    """Every edge case: the compiled kernel, the Python code and the compiled loop (guidance and
    controller in one call) raise the same error, or both guidance paths return the same finite
    targets (status and all); never a NaN or an infinity with a status."""
    from control.core.adaptive import AdaptiveController
    from control.core.loop import CartesianLoop

    s, dq = _edge_sample(fields), np.full(5, dq_scale)
    fast, slow = JacobianGuidance(arm, limits=limits), JacobianGuidance(arm, limits=limits, fast=False)
    assert fast.compiled and not slow.compiled
    a, b = _outcome(lambda: fast.update(Q_EDGE, dq, s)), _outcome(lambda: slow.update(Q_EDGE, dq, s))
    loop = CartesianLoop(JacobianGuidance(arm, limits=limits), AdaptiveController(arm.model))
    c = _outcome(lambda: loop.step(Q_EDGE, dq, s, 1e-3))
    if expected is not None:
        assert a is b is c is expected, (a, b, c)
        return
    assert finite(a) and finite(b), (a, b)
    assert a.status == b.status
    for x, y in zip(a[:4], b[:4], strict=True):  # e_q, dq_d, ddq_d, task_error
        np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-12)
    assert not isinstance(c, type) and np.isfinite(c).all()


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.sampled_from(["v", "w", "a", "dw", "p"]), st.floats(allow_nan=False, allow_infinity=False),
       st.integers(0, 2))  # fmt: skip
def test_any_finite_sample_value_raises_or_gives_finite_targets_on_both_paths(field, x, i):
    """A hypothesis sweep over the whole float range of one sample component: both paths raise
    the same error (OptionError beyond SAMPLE_BOUNDS) or return the same finite targets."""
    from control.core.guidance import SAMPLE_BOUNDS

    arm = ym.load("fixed", "kuka")
    v = np.array([0.3, 0.0, 0.3]) if field == "p" else np.zeros(3)
    v[i] = x
    s = _edge_sample({field: v})
    a = _outcome(lambda: JacobianGuidance(arm).update(Q_EDGE, np.zeros(5), s))
    b = _outcome(lambda: JacobianGuidance(arm, fast=False).update(Q_EDGE, np.zeros(5), s))
    if np.linalg.norm(v) > SAMPLE_BOUNDS[field]:
        assert a is b is OptionError
    else:
        assert finite(a) and finite(b) and a.status == b.status
        np.testing.assert_allclose(a.ddq_d, b.ddq_d, rtol=1e-9, atol=1e-9 * (1.0 + abs(x)))


def test_orientation_functions_refuse_a_matrix_that_is_not_a_rotation():
    R = sc.exp_so3(np.array([0.2, 0.1, -0.3]))
    for bad in (2.0 * R, -R, REFLECTION @ R, SHEAR @ R):
        for method in ("log", "exp9", "zyz"):
            with pytest.raises(OptionError, match="rotation"):
                orientation_error(bad, R, method)
            with pytest.raises(OptionError, match="rotation"):
                orientation_error(R, bad, method)
        with pytest.raises(OptionError, match="rotation"):
            zyz_angles(bad)
    with pytest.raises(NonFiniteError):
        orientation_error(NAN_R, R)
