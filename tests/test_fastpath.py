"""The compiled kernels (control.core.fastpath._ext) compute what the Python code computes.

Each kernel is compared with the Python implementation it replaces (``fast=False``), step by
step on seeded random states, in every configuration it implements: the controller's
structures, saturation and frozen weights; the guidance's task weightings, damping near a
singularity and joint-limit clamping; the plant's friction with the Newton iterations at the
kink of tanh and substeps.  Bitwise equality is not expected (Eigen and LAPACK order their
sums differently), agreement to rounding is.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.core import fastpath
from control.core.adaptive import AdaptiveController
from control.core.guidance import JacobianGuidance, TaskWeights
from control.core.loop import CartesianLoop
from control.core.trajectories import CartesianSample
from control.experiments.scenarios import CIRCLE_START_DEG
from control.sim.plants import PinocchioPlant
from youbot_model.exceptions import NonFiniteError, OptionError
from youbot_model.perturb import perturbed_model

pytestmark = pytest.mark.skipif(not fastpath.available(), reason=fastpath.REASON or "no kernels")


def test_the_kernels_are_built_for_this_pinocchio():
    assert fastpath.available(), fastpath.REASON
    assert fastpath.ext.PINOCCHIO_VERSION == pin.__version__


def test_disabling_by_environment_is_reported():
    code = "from control.core import fastpath; print(fastpath.available()); print(fastpath.REASON)"
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, "YOUBOT_FASTPATH": "0"},
                         check=True, capture_output=True, text=True).stdout.splitlines()  # fmt: skip
    assert out == ["False", "disabled by YOUBOT_FASTPATH=0"]


# ------------------------------------------------------------------------- controller


def _states(rng, n, k, scale=1.0):
    for _ in range(k):
        q = rng.uniform(-1.0, 1.0, n)
        dq = rng.uniform(-1.0, 1.0, n)
        yield (q, dq, q + scale * rng.normal(0, 1e-2, n), dq + scale * rng.normal(0, 0.1, n),
               rng.normal(0, 1.0, n))  # fmt: skip


@pytest.mark.parametrize("base", ["fixed", "yaw"])
@pytest.mark.parametrize("structure", ["shared", "subnets"])
@pytest.mark.parametrize("record", [False, True])
def test_adaptive_kernel_matches_python(base, structure, record):
    m = ym.load(base=base).model
    init = perturbed_model(m, 0.3, seed=2)
    kw = dict(init=init, structure=structure, record_subnets=record, friction_init="nominal")
    fast, slow = AdaptiveController(m, **kw), AdaptiveController(m, fast=False, **kw)
    assert fast.compiled and not slow.compiled
    rng = np.random.default_rng(7)
    saturated = []
    states = [*_states(rng, m.nv, 30, scale=30.0), *_states(rng, m.nv, 30, scale=0.3)]
    for q, dq, q_d, dq_d, ddq_d in states:  # the large errors saturate, the small ones do not
        dt = float(rng.uniform(5e-4, 2.5e-3))
        t1, t2 = fast.torque(q, dq, q_d, dq_d, ddq_d, dt), slow.torque(q, dq, q_d, dq_d, ddq_d, dt)
        np.testing.assert_allclose(t1, t2, rtol=1e-11, atol=1e-11)
        a, b = fast.info, slow.info
        saturated.append(bool(b.saturated.any()))
        for x, y in zip(a[:5], b[:5], strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-11, atol=1e-11)
        np.testing.assert_array_equal(a.saturated, b.saturated)
        if record:
            for key in b.subnets:
                np.testing.assert_allclose(a.subnets[key], b.subnets[key], rtol=1e-10, atol=1e-11)
        else:
            assert a.subnets is None
        np.testing.assert_allclose(fast.weights_vector, slow.weights_vector, rtol=1e-11, atol=1e-13)
    assert np.abs(fast.weights_vector - fast.initial_weights).max() > 1e-6  # the weights did move
    # the comparison covered saturated steps (the saturation branch) and unsaturated ones: every
    # large error (the first 30 states) saturates, not every small one does
    large, small = sum(saturated[:30]), sum(saturated[30:])
    assert large == 30 and small < 30, (large, small)


def test_adaptive_kernel_saturates_and_freezes_like_python():
    m = ym.load().model
    fast = AdaptiveController(m, adapt=False)
    slow = AdaptiveController(m, adapt=False, fast=False)
    q = np.zeros(5)
    big = np.full(5, 2.0)  # 2 rad error: every joint saturates
    t1 = fast.torque(q, q, big, q, q, 1e-3)
    t2 = slow.torque(q, q, big, q, q, 1e-3)
    np.testing.assert_allclose(t1, t2, rtol=1e-12)
    assert fast.info.saturated.all() and np.allclose(np.abs(t1), m.effortLimit)
    np.testing.assert_array_equal(fast.weights_vector, fast.initial_weights)


def test_adaptive_kernel_refuses_non_finite_state_with_the_culprit():
    ctrl = AdaptiveController(ym.load().model)
    w0 = ctrl.weights_vector.copy()
    z = np.zeros(5)
    with pytest.raises(NonFiniteError, match="q_d"):
        ctrl.torque(z, z, np.array([0, 0, np.nan, 0, 0.0]), z, z, 1e-3)
    np.testing.assert_array_equal(ctrl.weights_vector, w0)


# ------------------------------------------------------------------------- guidance


def _sample(model, q, rng, offset=1e-3):
    d = model.createData()
    fid = model.getFrameId("gripper_tip")
    pin.forwardKinematics(model, d, q)
    M = pin.updateFramePlacement(model, d, fid)
    R = M.rotation @ pin.exp3(rng.normal(0, offset, 3))
    return CartesianSample(M.translation + rng.normal(0, offset, 3), R, rng.normal(0, 0.05, 3),
                           rng.normal(0, 0.05, 3), rng.normal(0, 0.5, 3), rng.normal(0, 0.5, 3))  # fmt: skip


def _same_result(a, b):
    for x, y in zip(a[:4], b[:4], strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-11)
    # σ_min and √det G come from the eigenvalues of G = JJᵀ, resolved to ~1e-8 (module
    # docstring of control.core.guidance): at a singularity they are rounding noise in both codes
    assert a.manipulability == pytest.approx(b.manipulability, rel=1e-9, abs=1e-8)
    assert a.sigma_min == pytest.approx(b.sigma_min, rel=1e-9, abs=1e-8)
    assert a.damping == pytest.approx(b.damping, rel=1e-9, abs=1e-12)
    assert a.status == b.status and a.limited == b.limited
    assert a.residual == pytest.approx(b.residual, rel=1e-7, abs=1e-12)


WEIGHTS = {
    "full": None,
    "diagonal": TaskWeights.diagonal([1, 1, 1, 0.5, 0.5, 0.1]),
    "position": TaskWeights.select(("x", "y", "z")),
    "eq72": TaskWeights.eq72(0.5),
}


@pytest.mark.parametrize("weights", list(WEIGHTS))
@pytest.mark.parametrize("base", ["fixed", "planar"])
def test_guidance_kernel_matches_python(weights, base):
    robot = ym.load(base=base)
    mode = "freedoms" if base == "planar" else "arm"
    kw = dict(task_weights=WEIGHTS[weights], base=mode)
    fast, slow = JacobianGuidance(robot, **kw), JacobianGuidance(robot, fast=False, **kw)
    assert fast.compiled and not slow.compiled
    rng = np.random.default_rng(11)
    m = robot.model
    q0 = pin.neutral(m)
    q0[-5:] = np.radians(CIRCLE_START_DEG)
    for _ in range(40):
        q = q0 + rng.normal(0, 0.2, m.nq)
        dq = rng.normal(0, 0.3, m.nv)
        s = _sample(m, q, rng, offset=float(rng.choice([1e-4, 1e-2, 0.2])))
        _same_result(fast.update(q, dq, s), slow.update(q, dq, s))
        # what the loggers read after an update: the tool pose and the Jacobian
        np.testing.assert_allclose(fast.last_tool_pose().homogeneous, slow.last_tool_pose().homogeneous,
                                   atol=1e-14)  # fmt: skip
        np.testing.assert_allclose(fast.last_jacobian(), slow.last_jacobian(), atol=1e-14)


def test_guidance_kernel_damping_at_the_singular_candle():
    robot = ym.load()
    fast, slow = JacobianGuidance(robot, limits="off"), JacobianGuidance(robot, limits="off", fast=False)
    q = ym.POSES["candle"].copy()  # arm straight up: a singular configuration
    rng = np.random.default_rng(3)
    s = _sample(robot.model, q, rng, offset=1e-2)
    a, b = fast.update(q, np.zeros(5), s), slow.update(q, np.zeros(5), s)
    assert a.damping > 0 and a.status & 1
    _same_result(a, b)


@pytest.mark.parametrize("limits", ["clamp", "redirect"])
def test_guidance_kernel_limits_match_python(limits):
    robot = ym.load()
    m = robot.model
    fast, slow = JacobianGuidance(robot, limits=limits), JacobianGuidance(robot, limits=limits, fast=False)
    rng = np.random.default_rng(5)
    hits = 0
    for _ in range(30):
        q = m.upperPositionLimit - rng.uniform(0.0, 0.05, 5)  # at the upper limits
        q = np.clip(q, m.lowerPositionLimit, m.upperPositionLimit)
        s = _sample(m, q + rng.normal(0, 0.05, 5), rng, offset=1e-3)
        a, b = fast.update(q, np.zeros(5), s), slow.update(q, np.zeros(5), s)
        _same_result(a, b)
        hits += bool(a.limited)
    assert hits > 10  # the limit logic was exercised


def test_guidance_kernel_names_the_bad_sample_field():
    robot = ym.load()
    g = JacobianGuidance(robot)
    rng = np.random.default_rng(0)
    s = _sample(robot.model, ym.POSES["capture_start"], rng)
    bad = s._replace(a=np.array([0.0, np.inf, 0.0]))
    with pytest.raises(NonFiniteError, match=r"sample\.a"):
        g.update(ym.POSES["capture_start"], np.zeros(5), bad)


@pytest.mark.parametrize("a", [1e307, 1e308, 1.7976931348623157e308])
def test_guidance_kernel_itself_never_returns_a_non_finite_target(a):
    """Called directly (past the Python checks, which refuse such a sample), the kernel and the
    compiled loop either return finite targets or the G_NONFINITE flag with X untouched."""
    robot = ym.load()
    g, c = JacobianGuidance(robot, limits="off"), AdaptiveController(robot.model)
    q = ym.POSES["capture_start"]
    s = _sample(robot.model, q, np.random.default_rng(0))
    acc = np.full(3, a)
    X, e_x, info = np.full(g.kernel_output_shape, 7.0), np.empty(6), np.empty(fastpath.INFO_SIZE)
    fl = g.kernel.update(q, np.zeros(5), s.p, s.R, s.v, s.w, acc, s.dw, X, e_x, info)
    assert (fl & fastpath.G_NONFINITE) or np.isfinite(X).all(), (fl, X)
    if fl & fastpath.G_NONFINITE:
        assert (X == 7.0).all()
    X, out = np.full(g.kernel_output_shape, 7.0), np.empty(c.kernel_output_shape)
    fl = fastpath.ext.cartesian_step(g.kernel, c.kernel, q, np.zeros(5), s.p, s.R, s.v, s.w, acc, s.dw,
                                     1e-3, c.weights_vector, X, e_x, info, out)  # fmt: skip
    gfl = fl & fastpath.STEP_GUIDANCE_MASK
    assert (gfl & fastpath.G_NONFINITE) or np.isfinite(X).all(), (fl, X)
    if a >= 1e308:  # 3e308 in J⁺ a: the solve overflows
        assert gfl & fastpath.G_NONFINITE
    with pytest.raises(OptionError, match=r"sample\.a"):  # what the Python side says first
        g.update(q, np.zeros(5), s._replace(a=acc))


# ------------------------------------------------------------------------- plant


@pytest.mark.parametrize("dt", [1e-3, 2.5e-3])
@pytest.mark.parametrize("base", ["fixed", "planar"])
def test_plant_kernel_matches_python(dt, base):
    robot = ym.load(base=base)
    fast, slow = PinocchioPlant(robot), PinocchioPlant(robot, fast=False)
    assert fast.compiled and not slow.compiled
    rng = np.random.default_rng(13)
    q0 = pin.neutral(robot.model) + rng.normal(0, 0.3, robot.model.nq)
    for p in (fast, slow):
        p.reset(q0)
    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q0)
    for k in range(300):
        # gravity compensation plus small torques: velocities cross zero often (Newton path)
        tau = g + rng.normal(0, 0.3, robot.model.nv) * (k % 50 < 25)
        fast.step(tau, dt)
        slow.step(tau, dt)
    np.testing.assert_allclose(fast.q, slow.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.dq, slow.dq, rtol=0, atol=1e-7)


def test_plant_kernel_follows_payload_and_friction_changes():
    robot = ym.load()
    fast, slow = PinocchioPlant(robot), PinocchioPlant(robot, fast=False)
    q0 = ym.POSES["capture_start"]
    tau = np.array([0.5, 1.0, 0.5, 0.2, 0.05])
    for p in (fast, slow):
        p.reset(q0)
        p.add_payload(0.4)
        p.friction_scale = 2.0
        for _ in range(200):
            p.step(tau, 1e-3)
    np.testing.assert_allclose(fast.q, slow.q, atol=1e-9)
    # a wrench is applied by the Python code, then the kernel takes over again
    for p in (fast, slow):
        p.set_external_wrench("gripper_tip", [0, 0, -5.0, 0, 0, 0])
        for _ in range(50):
            p.step(tau, 1e-3)
        p.clear_external()
        for _ in range(50):
            p.step(tau, 1e-3)
    np.testing.assert_allclose(fast.q, slow.q, atol=1e-9)
    np.testing.assert_allclose(fast.dq, slow.dq, atol=1e-7)


@pytest.mark.parametrize("fast", [True, False])
def test_plant_kernel_keeps_the_state_on_a_non_finite_step(fast):
    p = PinocchioPlant(ym.load(), fast=fast)
    assert p.compiled == fast
    q = p.q
    with pytest.raises(NonFiniteError, match="non-finite"):
        p.step(np.full(5, 1e308), 1e-3)  # finite torques whose acceleration overflows
    np.testing.assert_array_equal(p.q, q)


# ------------------------------------------------------------------------- the Cartesian loop


@pytest.mark.parametrize("base", ["fixed", "planar"])
def test_cartesian_loop_matches_the_python_composition(base):
    robot = ym.load(base=base)
    m = robot.model
    mode = "freedoms" if base == "planar" else "arm"
    init = perturbed_model(m, 0.4, seed=1)
    loop = CartesianLoop(JacobianGuidance(robot, base=mode), AdaptiveController(m, init=init))
    g_py = JacobianGuidance(robot, base=mode, fast=False)
    c_py = AdaptiveController(m, init=init, fast=False)
    assert loop.compiled
    rng = np.random.default_rng(17)
    q0 = pin.neutral(m)
    q0[-5:] = np.radians(CIRCLE_START_DEG)
    for _ in range(50):
        q = q0 + rng.normal(0, 0.1, m.nq)
        dq = rng.normal(0, 0.3, m.nv)
        s = _sample(m, q, rng, offset=1e-3)
        tau = loop.step(q, dq, s, 1e-3)
        res = g_py.update(q, dq, s)
        tau_py = c_py.torque(q, dq, q + res.e_q, res.dq_d, res.ddq_d, 1e-3)
        np.testing.assert_allclose(tau, tau_py, rtol=1e-9, atol=1e-10)
        _same_result(loop.guidance_result, res)
        for x, y in zip(loop.controller.info[:5], c_py.info[:5], strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-10)
        for key in c_py.info.subnets:
            np.testing.assert_allclose(loop.controller.info.subnets[key], c_py.info.subnets[key],
                                       rtol=1e-9, atol=1e-10)  # fmt: skip
    np.testing.assert_allclose(loop.controller.weights_vector, c_py.weights_vector, rtol=1e-9, atol=1e-12)


def test_cartesian_loop_refuses_bad_input_like_its_parts():
    robot = ym.load()
    loop = CartesianLoop(JacobianGuidance(robot), AdaptiveController(robot.model))
    q = ym.POSES["capture_start"]
    s = _sample(robot.model, q, np.random.default_rng(0))
    w0 = loop.controller.weights_vector.copy()
    with pytest.raises(NonFiniteError, match=r"sample\.v"):
        loop.step(q, np.zeros(5), s._replace(v=np.array([np.nan, 0.0, 0.0])), 1e-3)
    with pytest.raises(NonFiniteError, match="dq"):
        loop.step(q, np.array([0, np.inf, 0, 0, 0.0]), s, 1e-3)
    np.testing.assert_array_equal(loop.controller.weights_vector, w0)  # nothing was updated
    with pytest.raises(OptionError, match="same"):
        CartesianLoop(JacobianGuidance(ym.load(base="planar"), base="freedoms"), loop.controller)


def _chain_model(n: int) -> pin.Model:
    """A serial arm of ``n`` one-degree-of-freedom joints built with Pinocchio's API: revolute
    about z, y, x in turn, a prismatic joint (4th) and an unaligned revolute one (6th) among
    them, light links, the frame ``"tool"`` at the end, limits ±2.5 [rad, m]."""
    rng = np.random.default_rng(n)
    m = pin.Model()
    parent = 0
    for i in range(n):
        if i == 3:
            jm = pin.JointModelPX()
        elif i == 5:
            jm = pin.JointModelRevoluteUnaligned(np.array([0.6, 0.0, 0.8]))
        else:
            jm = (pin.JointModelRZ(), pin.JointModelRY(), pin.JointModelRX())[i % 3]
        parent = m.addJoint(parent, jm, pin.SE3(np.eye(3), np.array([0.0, 0.02, 0.1])), f"joint_{i + 1}")
        mass = 1.0 / (1 + i)
        inertia = np.diag(rng.uniform(1.0, 2.0, 3)) * mass * 1e-3
        body = pin.Inertia(mass, np.array([0.0, 0.0, 0.05]), inertia)
        m.appendBodyToJoint(parent, body, pin.SE3.Identity())
    tool = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.08]))
    m.addFrame(pin.Frame("tool", parent, tool, pin.FrameType.OP_FRAME))
    m.lowerPositionLimit, m.upperPositionLimit = np.full(n, -2.5), np.full(n, 2.5)
    m.effortLimit, m.velocityLimit = np.full(n, 200.0), np.full(n, 3.0)
    m.damping, m.friction = np.full(n, 0.02), np.full(n, 0.05)
    return m


def test_no_joint_count_limit_in_the_kernel_contract():
    """Which joints the guidance limited is a column of its output, not a bit of the flags: the
    kernels (and the Cartesian loop below) have no cap on the number of joints."""
    assert fastpath.X_LIMITED < fastpath.X_COLS and fastpath.INFO_RESIDUAL < fastpath.INFO_SIZE
    assert fastpath.G_REDIRECT < 1 << fastpath.STEP_CONTROLLER_SHIFT  # the flags do not overlap
    assert fastpath.STEP_GUIDANCE_MASK == (1 << fastpath.STEP_CONTROLLER_SHIFT) - 1


@pytest.mark.parametrize("n", [9, 17])
def test_cartesian_loop_on_more_than_eight_joints_matches_python(n):
    """A synthetic chain of 9 and 17 joints (beyond the 8 and 15 joints that bit-packed masks
    would allow): the compiled loop, the compiled guidance alone and the Python composition agree,
    also when joints past the eighth are clamped at their limits."""
    m = _chain_model(n)
    m.upperPositionLimit[-3:] = 0.3  # the last joints start near their upper limits
    init = perturbed_model(m, 0.3, seed=4)
    loop = CartesianLoop(JacobianGuidance(m, "tool"), AdaptiveController(m, init=init))
    g_fast = JacobianGuidance(m, "tool")
    g_py = JacobianGuidance(m, "tool", fast=False)
    c_py = AdaptiveController(m, init=init, fast=False)
    assert loop.compiled and g_fast.compiled and not g_py.compiled
    rng = np.random.default_rng(23)
    q0 = np.where(np.arange(n) >= n - 3, 0.28, rng.uniform(-0.5, 0.5, n))
    beyond_eight = 0
    for _ in range(40):
        q = q0 + rng.normal(0, 0.02, n)
        dq = rng.normal(0, 0.3, n)
        d = m.createData()
        pin.framesForwardKinematics(m, d, q)
        T = d.oMf[m.getFrameId("tool")]
        R = T.rotation @ pin.exp3(rng.normal(0, 0.05, 3))
        s = CartesianSample(T.translation + rng.normal(0, 0.02, 3), R, rng.normal(0, 0.3, 3),
                            rng.normal(0, 0.3, 3), rng.normal(0, 1.0, 3), rng.normal(0, 1.0, 3))  # fmt: skip
        tau = loop.step(q, dq, s, 1e-3)
        res = g_py.update(q, dq, s)
        _same_result(g_fast.update(q, dq, s), res)
        tau_py = c_py.torque(q, dq, q + res.e_q, res.dq_d, res.ddq_d, 1e-3)
        np.testing.assert_allclose(tau, tau_py, rtol=1e-9, atol=1e-10)
        _same_result(loop.guidance_result, res)
        for x, y in zip(loop.controller.info[:5], c_py.info[:5], strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-10)
        beyond_eight += any(int(name.split("_")[1]) > 8 for name in res.limited)
    np.testing.assert_allclose(loop.controller.weights_vector, c_py.weights_vector, rtol=1e-9, atol=1e-12)
    assert beyond_eight > 10  # joints past the eighth were limited (the X_LIMITED column)
