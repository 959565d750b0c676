"""Goals that yield: the admittance, the movable directions, the scenario."""

from __future__ import annotations

import math
import re

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import null_space

import youbot_model as ym
from control.core.trajectories import Circle
from control.experiments import scenarios, setups
from control.experiments.yielding import (
    LAMBDA,
    YIELD_CIRCLE,
    YIELD_DIRECTION,
    YIELD_DISTANCE,
    YIELD_HAND_DAMPING,
    YIELD_RELEASE,
    YIELD_SPEED,
    YIELD_STIFFNESS,
    YIELD_T_OFF,
    YIELD_T_ON,
    Admittance,
    YieldingGoal,
    movable_directions,
    rotation_bound_deg,
)

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: The push direction, from the scenario's definition (sideways and up, normalised here).
PUSH = np.asarray(YIELD_DIRECTION) / np.linalg.norm(YIELD_DIRECTION)


def _angle(a, b):
    c = float(a @ b) / (np.linalg.norm(a) * np.linalg.norm(b))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _impulse(t, F):
    """∫ F dt [N·s] of samples F (n, 3) held from each t to the next (the last for one period)."""
    dt = np.diff(t, append=2 * t[-1] - t[-2])
    return (F * dt[:, None]).sum(axis=0)


def _projection_rotation_deg(model, Q):
    """max over the configurations Q of the Kantorovich angle of the damped projector on the
    tool's orientation-preserving directions, computed here from the SVD of J_v N (N an
    orthonormal basis of J_ω's null space, scipy): P = U diag(σ²/(σ² + λ²)) Uᵀ."""
    data, fid = model.createData(), model.getFrameId(ym.TOOL_FRAME)
    worst = 0.0
    for q in Q:
        J = pin.computeFrameJacobian(model, data, q, fid, _LWA)
        sig = np.linalg.svd(J[:3] @ null_space(J[3:]), compute_uv=False)
        w = sig**2 / (sig**2 + LAMBDA**2)
        lo, hi = float(w.min()), float(w.max())
        worst = max(worst, math.degrees(math.acos(min(1.0, 2 * math.sqrt(lo * hi) / (lo + hi)))))
    return worst


def _hand_forces(run):
    """The hand's force on the tool in both runs, recomputed here from the scenario's definition
    and the logged tool motion: the hand point h = c(t) + L (1 − (1 − τ/T)³) d (c the circle's
    goal, τ = t − t_on, T = 3 L / v), the grip F = w(t) (K (h − p) + D (ḣ − ṗ)) with w = 1 − s(x)
    over the release (s the quintic step), 0 outside [t_on, t_off).  ṗ: J_v(q) q̇ of the logged
    state in the yielding run; the central difference of the logged tool position in the stiff
    run (which logs no joint state)."""
    log = run.log
    robot = ym.load("yaw")
    model = robot.model
    goal = setups.circle_setup(robot, *YIELD_CIRCLE).reference
    t = log["hand_t"]
    assert np.array_equal(t, log["t"])  # one hand sample per control period, at the logged state
    G = [goal.sample(float(x)) for x in t]
    c, dc = np.array([g.p for g in G]), np.array([g.v for g in G])
    L, T = YIELD_DISTANCE, 3 * YIELD_DISTANCE / YIELD_SPEED
    tau = t - YIELD_T_ON
    x = np.clip(tau / T, 0.0, 1.0)
    h = c + (L * (1 - (1 - x) ** 3))[:, None] * PUSH
    dh = dc + np.where((tau >= 0) & (tau < T), 3 * L * (1 - x) ** 2 / T, 0.0)[:, None] * PUSH
    y = np.clip((t - YIELD_T_OFF + YIELD_RELEASE) / YIELD_RELEASE, 0.0, 1.0)
    w = np.where((t >= YIELD_T_ON) & (t < YIELD_T_OFF), 1 - y**3 * (10 - 15 * y + 6 * y * y), 0.0)[:, None]
    data, fid = model.createData(), model.getFrameId(ym.TOOL_FRAME)
    v = np.array([pin.computeFrameJacobian(model, data, q, fid, _LWA)[:3] @ dq
                  for q, dq in zip(log["q"], log["dq"], strict=True)])  # fmt: skip
    K, D = YIELD_STIFFNESS, YIELD_HAND_DAMPING
    soft = w * (K * (h - log["tool_pos"]) + D * (dh - v))
    ps = log["stiff_tool_pos"]
    stiff = w * (K * (h - ps) + D * (dh - np.gradient(ps, t, axis=0)))
    return h, soft, stiff


@pytest.fixture(scope="module")
def run():
    """The ``yield`` scenario on the Pinocchio plant: both runs (yielding, stiff), same push."""
    return scenarios.run_scenario("yield", progress=False)


# ------------------------------------------------------------------------------ the scenario


def test_goal_displacement_has_the_direction_of_the_push(run):
    """Δx (the logged offset at the end) is parallel to the push d of the scenario's definition.
    Every figure compared is computed here, from the definition and the logs:

    * the cone bound: each velocity of the virtual mass is a positive combination of past force
      estimates F̂ (logged ``yield_force``), so Δx lies within their largest angle to d plus the
      projection's largest rotation θ_P (Kantorovich), θ_P recomputed here from the SVD of the
      logged configurations' Jacobians (every sample from the push on: a superset of the moving
      ones, so the bound only loosens);
    * the impulse bound: after the mass has come to rest every force sample has moved it by the
      same T F̂ / D_a, so Δx ∥ ∫ F̂ dt (integrated here) up to θ_P (+ 0.1° for the samples of the
      last M_a/D_a, whose weight is not yet the static gain when the contact ends);
    * the true push: the impulse of the logged hand force, ∫ F dt, is within 2° of d (the hand
      pushes along d; the arm's motion along the circle adds its damper share) and the observer's
      estimate ∫ F̂ dt within 2° of it (its direction error on a push is ~1°).

    And absolutely: Δx within 5° of d and of ∫ F dt.  The run's own metrics agree with these.
    """
    m, log = run.metrics, run.log
    assert m["stable"] and m["detected"] and m["false_alarms"] == 0, m
    dx = log["yield_offset"][-1]
    np.testing.assert_allclose(m["goal_displacement_m"], dx, rtol=0, atol=0)
    np.testing.assert_allclose(m["push_direction"], PUSH, atol=1e-15)
    angle = _angle(dx, PUSH)
    F_hat, t = log["yield_force"], log["yield_t"]
    on = np.linalg.norm(F_hat, axis=1) > 0
    cone = max(_angle(f, PUSH) for f in F_hat[on])
    theta = _projection_rotation_deg(ym.load("yaw").model, log["q"][log["t"] >= YIELD_T_ON])
    assert theta >= m["projection_rotation_max_deg"] - 1e-9  # the run's θ_P: over fewer samples
    assert angle <= cone + theta
    assert m["goal_angle_bound_deg"] <= cone + theta + 1e-9
    I_hat = _impulse(t, F_hat)
    np.testing.assert_allclose(m["force_impulse_Ns"], I_hat, rtol=1e-12, atol=1e-15)
    assert _angle(dx, I_hat) <= theta + 0.1
    I_true = _impulse(log["hand_t"], log["hand_force"])
    assert _angle(I_true, PUSH) < 2.0 and _angle(I_hat, I_true) < 2.0
    assert angle < 5.0 and _angle(dx, I_true) < 5.0
    assert angle == pytest.approx(m["goal_angle_to_push_deg"], abs=1e-9)
    # the goal went most of the way the hand went (the contact ends at 10 % of the peak force)
    assert 0.8 * YIELD_DISTANCE < np.linalg.norm(dx) < 1.05 * YIELD_DISTANCE


def test_goal_stays_where_it_is_left(run):
    m, log = run.metrics, run.log
    after = log["yield_t"] >= YIELD_T_OFF
    off = log["yield_offset"][after]
    assert np.abs(off - off[-1]).max() < 1e-6  # the offset no longer moves once the hand let go
    assert m["goal_drift_after_release_m"] < 1e-6
    assert m["position_error_after_release_m"] < 1e-3  # and the tool tracks the moved goal


def test_yielding_lowers_the_peak_interaction_force(run):
    """The peak hand forces, recomputed here from the hand's definition and the logged tool motion
    (:func:`_hand_forces`), are the run's: the yielding run's to rounding (ṗ = J_v q̇ exactly), the
    stiff run's within 0.02 N per sample (ṗ by central differences of the 1 ms tool positions:
    D·|δṗ| with |δṗ| ≲ h·Δp̈/2 ~ 1e-3 m/s where the push starts and ends; measured 6e-3 N) and to
    1e-3 at the peak, where the tool moves smoothly."""
    m, log = run.metrics, run.log
    h, soft_F, stiff_F = _hand_forces(run)
    np.testing.assert_allclose(log["hand_point"], h, atol=1e-12)
    np.testing.assert_allclose(log["hand_force"], soft_F, atol=1e-9)
    np.testing.assert_allclose(log["stiff_hand_force"], stiff_F, atol=0.02)
    soft, stiff = (float(np.linalg.norm(F, axis=1).max()) for F in (soft_F, stiff_F))
    assert m["peak_force_yielding_N"] == pytest.approx(soft, rel=1e-9)
    assert m["peak_force_stiff_N"] == pytest.approx(stiff, rel=1e-3)
    assert m["peak_force_N"] == pytest.approx({"yielding": soft, "stiff": stiff}, rel=1e-3)
    # the stiff goal holds the tool: the hand's spring takes the whole 5 cm, K L = 5 N (+ damper)
    assert stiff == pytest.approx(YIELD_STIFFNESS * YIELD_DISTANCE, rel=0.1)
    assert soft < 0.5 * stiff
    assert m["detection_latency_s"] < 0.02 and m["stiff_stable"]


# ------------------------------------------------------------------------------- the pieces


def test_admittance_moves_by_the_static_gain_and_stops_without_force():
    """M_a u̇ + D_a u = F: under a constant F the velocity tends to F / D_a; after a force F
    for τ seconds the mass comes to rest F τ / D_a further (the implicit step keeps both exact
    in the limit: u⁺ = (u + T F/M)/(1 + T D/M) has the fixed point F/D and the static gain T/D)."""
    adm, T = Admittance(mass=0.5, damping=10.0), 1e-3
    F = np.array([1.0, -2.0, 0.5])
    for _ in range(1000):  # 1 s = 20 M/D
        adm.step(F, np.eye(3), T)
    np.testing.assert_allclose(adm.velocity, F / 10.0, rtol=1e-8)
    for _ in range(3000):
        adm.step(np.zeros(3), np.eye(3), T)
    np.testing.assert_allclose(adm.offset, F * 1.0 / 10.0, rtol=1e-9)
    before = adm.offset.copy()
    adm.step(np.zeros(3), np.eye(3), T)
    np.testing.assert_allclose(adm.offset, before, atol=1e-20)  # no spring: it stays
    # a deadband ignores small forces
    small = Admittance(deadband=0.5)
    small.step([0.3, 0.0, 0.0], np.eye(3), T)
    assert not small.offset.any()
    with pytest.raises(ym.OptionError):
        Admittance(mass=0.0)


def test_movable_directions_of_the_six_and_five_joint_arm():
    """Six joints (yaw + arm) away from singularities: every direction (P ≈ I).  Five joints
    (fixed base), orientation held: the tool translates only in the arm's vertical plane (joints
    2–4 with θ2 + θ3 + θ4 fixed); sideways, along joint 2's axis, it would need joint 1, which
    turns the tool: P annihilates that axis."""
    six = ym.load("yaw").model
    q6 = setups.arm_pose(six, setups.CIRCLE_START_DEG)
    fid = six.getFrameId(ym.TOOL_FRAME)
    P6 = movable_directions(six, six.createData(), q6, fid, damping=0.01)
    # independently: an orthonormal basis N of J_ω's null space (scipy), σ of J_v N, and
    # P = U diag(σ²/(σ² + λ²)) Uᵀ
    J = pin.computeFrameJacobian(six, six.createData(), q6, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    U, sig, _ = np.linalg.svd(J[:3] @ null_space(J[3:]))
    np.testing.assert_allclose(P6, U @ np.diag(sig**2 / (sig**2 + 1e-4)) @ U.T, atol=1e-9)
    assert np.linalg.eigvalsh(P6).min() > 0.95  # σ_min = 0.049 m ≫ λ = 0.01 m: every direction
    five = ym.load("fixed").model
    q5 = setups.arm_pose(five, setups.CIRCLE_START_DEG)
    data = five.createData()
    P5 = movable_directions(five, data, q5, five.getFrameId(ym.TOOL_FRAME))
    J = pin.computeJointJacobians(five, five.createData(), q5)  # world frame: columns [v; ω]
    axis = J[3:, five.joints[five.getJointId("arm_joint_2")].idx_v]  # joint 2's axis, world
    assert np.linalg.norm(P5 @ axis) < 1e-6
    w = np.sort(np.linalg.eigvalsh(P5))
    assert w[0] < 1e-6 and w[1] > 0.95  # rank 2: the plane
    # without holding the orientation the five-joint arm moves its tool every way
    P5free = movable_directions(five, data, q5, five.getFrameId(ym.TOOL_FRAME), hold_orientation=False)
    assert np.linalg.eigvalsh(P5free).min() > 0.9


def test_rotation_bound_holds_for_random_projectors():
    rng = np.random.default_rng(4)
    for _ in range(200):
        A = rng.normal(size=(3, 3))
        A = A @ A.T
        P = A @ np.linalg.inv(A + rng.uniform(1e-3, 1.0) * np.eye(3))
        P = 0.5 * (P + P.T)
        bound = rotation_bound_deg(P)
        for v in rng.normal(size=(20, 3)):
            w = P @ v
            ang = math.degrees(math.acos(min(1.0, w @ v / (np.linalg.norm(w) * np.linalg.norm(v)))))
            assert ang <= bound + 1e-9


def test_yielding_goal_adds_its_offset_to_any_cartesian_reference():
    model = ym.load("yaw").model
    circle = Circle([0.3, 0.0, 0.3], 0.05, 2.0)

    class _Still:  # no observer needed to sample
        period = 1e-3

    goal = YieldingGoal(circle, model, _Still())  # type: ignore[arg-type]
    goal.admittance.offset = np.array([0.01, -0.02, 0.03])
    goal.admittance.velocity = np.array([0.1, 0.0, 0.0])
    s, r = goal.sample(0.7), circle.sample(0.7)
    np.testing.assert_allclose(s.p, r.p + np.array([0.01, -0.02, 0.03]))
    np.testing.assert_allclose(s.v, r.v + np.array([0.1, 0.0, 0.0]))
    np.testing.assert_allclose(s.R, r.R)


def test_bad_arguments_raise_errors_that_name_them():
    """Every public constructor and function of control.experiments.yielding refuses what is not a number, out
    of range, of the wrong shape or an unknown frame, naming the argument and the value."""
    model = ym.load("yaw").model
    circle = Circle([0.3, 0.0, 0.3], 0.05, 2.0)

    class _Still:
        period = 1e-3

    data, goal = model.createData(), YieldingGoal(circle, model, _Still())
    cases = [
        (lambda: Admittance(deadband="x"), ym.OptionError, "deadband: expected a force >= 0 [N], got 'x'"),
        (lambda: Admittance(deadband=math.nan), ym.OptionError, "deadband"),
        (lambda: Admittance(mass="heavy"), ym.OptionError, "mass"),
        (lambda: Admittance(mass=math.inf), ym.OptionError, "mass"),
        (lambda: Admittance(damping=-1.0), ym.OptionError, "damping"),
        (lambda: Admittance().step([1.0, 0.0], np.eye(3), 1e-3), ym.ShapeError, "force"),
        (lambda: Admittance().step([1.0, 0.0, 0.0], np.eye(2), 1e-3), ym.ShapeError, "projector"),
        (lambda: Admittance().step([1.0, 0.0, 0.0], np.eye(3), math.nan), ym.OptionError, "dt"),
        (lambda: YieldingGoal(circle, model, _Still(), frame="nope"), ym.UnknownNameError, ym.TOOL_FRAME),
        (lambda: YieldingGoal(object(), model, _Still()), ym.OptionError, "reference"),
        (lambda: YieldingGoal(circle, model, object()), ym.OptionError, "watch.period"),
        (lambda: YieldingGoal(circle, model, _Still(), admittance=1.0), ym.OptionError, "admittance"),
        (lambda: goal.angle_bound([0.0, 0.0, 0.0]), ym.OptionError, "direction"),
        (lambda: movable_directions(model, data, np.zeros(6), 10_000), ym.OptionError, "frame_id"),
        (lambda: movable_directions(model, data, np.zeros(6), 3, damping=0.0), ym.OptionError, "damping"),
        (lambda: movable_directions(model, data, np.full(6, math.nan), 3), ym.NonFiniteError, "q"),
        (lambda: rotation_bound_deg(-np.eye(3)), ym.OptionError, "positive semi-definite"),
        (lambda: rotation_bound_deg(np.ones((2, 3))), ym.ShapeError, "square"),
        (lambda: scenarios.run_scenario("yield", seed=-1, progress=False), ym.OptionError, "seed"),
    ]  # fmt: skip
    for call, error, says in cases:
        with pytest.raises(error, match=re.escape(says)):
            call()
    assert rotation_bound_deg(np.zeros((3, 3))) == 0.0  # annihilates every vector: turns none
