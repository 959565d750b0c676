"""Continuous joints (URDF ``continuous``: Pinocchio ``JointModelRUB*``, nq = 2, nv = 1) in every
model-taking class, on the four-joint test arm ``tests/data/continuous_arm.urdf`` (continuous base
yaw, revolute shoulder and elbow, continuous wrist roll).

Checked against independent things: the closed forms atan2(sin, cos) and the wrapped angle
difference, Pinocchio's ``difference``/``integrate``, Pinocchio's forward kinematics, a second
engine (MuJoCo) and the convergence order of its integrator.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.core.baselines import ComputedTorque, GravityCompensation, PDGravity
from control.core.feasibility import check_reference
from control.core.guidance import JacobianGuidance, TaskWeights
from control.core.ik import solve_pose
from control.core.loop import CartesianLoop
from control.core.observer import MomentumObserver
from control.core.safety import SafeController
from control.core.trajectories import CartesianSample, Excitation
from control.experiments.setups import Hold, frantic_reference, range_center
from control.sim.plants import PinocchioPlant
from control.sim.simulation import SimConfig, simulate
from youbot_model.configuration import (
    angles,
    configuration,
    difference,
    integrate,
    is_euclidean,
    tangent_limits,
)
from youbot_model.exceptions import ShapeError

URDF = Path(__file__).parent / "data" / "continuous_arm.urdf"
CONTINUOUS = [0, 3]  # velocity indices of base_yaw and wrist_roll
COS = [0, 4]  # their cos θ coordinates in q (sin θ follows)
T = 1e-3


def wrap(x):
    """The angle in (−π, π] (closed form, for the checks)."""
    y = np.mod(np.asarray(x) + math.pi, 2 * math.pi) - math.pi
    return np.where(y == -math.pi, math.pi, y)


@pytest.fixture(scope="module")
def robot():
    return ym.load_robot(URDF)


@pytest.fixture(scope="module")
def model(robot):
    return robot.model


def _crossing_reference(model):
    """An excitation whose two continuous joints cross ±π (centred near π) within 4 s."""
    q0 = configuration(model, [2.9, 0.3, 0.6, -2.9])
    return Excitation.within(model, vmax=[1.5, 0.8, 0.8, 2.0], amax=[3.0, 3.0, 3.0, 6.0], period=8.0,
                             harmonics=3, q0=q0, seed=4, fade=0.5, fade_mode="warp")  # fmt: skip


def _run(robot, controller, reference, duration=4.0):
    return simulate(PinocchioPlant(robot), controller, reference,
                    SimConfig(duration=duration, period=T, progress=False))  # fmt: skip


# ---------------------------------------------------------------- the model and the maps
def test_the_test_arm_has_two_continuous_joints(robot, model):
    kinds = [j.shortname() for j in list(model.joints)[1:]]
    assert kinds == ["JointModelRUBZ", "JointModelRY", "JointModelRY", "JointModelRUBX"]
    assert (model.nq, model.nv) == (6, 4) and not is_euclidean(model)
    assert robot.tool_frame == "tool"
    assert model.effortLimit.tolist() == [40.0, 40.0, 20.0, 5.0]
    assert np.all(model.damping > 0) and np.all(model.friction > 0)
    lo, hi = tangent_limits(model)
    assert lo.tolist() == [-math.inf, -2.0, -2.5, -math.inf] and hi.tolist() == [math.inf, 2.0, 2.5, math.inf]


def test_angles_are_atan2_of_sin_and_cos_and_configuration_inverts_them(model):
    rng = np.random.default_rng(0)
    for _ in range(50):
        theta = rng.uniform(-9.0, 9.0, 4)  # beyond ±π on the continuous joints
        theta[1:3] = rng.uniform(-2.0, 2.0, 2)
        q = configuration(model, theta)
        assert q[COS].tolist() == np.cos(theta[CONTINUOUS]).tolist()
        assert q[[1, 5]].tolist() == np.sin(theta[CONTINUOUS]).tolist()
        assert q[2:4].tolist() == theta[1:3].tolist()  # revolute: exactly θ
        a = angles(model, q)
        np.testing.assert_allclose(a[CONTINUOUS], np.arctan2(q[[1, 5]], q[COS]), rtol=0, atol=0)
        np.testing.assert_allclose(a[CONTINUOUS], wrap(theta[CONTINUOUS]), atol=1e-12)
        assert a[1:3].tolist() == theta[1:3].tolist()
        np.testing.assert_allclose(configuration(model, a), q, atol=1e-15)
    # the range is (−π, π]: the angle π, whatever the sign of the zero sine
    q = configuration(model, [math.pi, 0.0, 0.0, 0.0])
    q[1] = -0.0
    q[0] = -1.0
    assert angles(model, q)[0] == math.pi


def test_difference_is_the_wrapped_angle_difference_and_integrate_inverts_it(model):
    rng = np.random.default_rng(1)
    for _ in range(50):
        t0, t1 = rng.uniform(-math.pi, math.pi, (2, 4))
        t0[1:3], t1[1:3] = rng.uniform(-2, 2, (2, 2))
        q0, q1 = configuration(model, t0), configuration(model, t1)
        d = difference(model, q0, q1)
        np.testing.assert_allclose(d[CONTINUOUS], wrap(t1[CONTINUOUS] - t0[CONTINUOUS]), atol=1e-12)
        assert d[1:3].tolist() == (t1[1:3] - t0[1:3]).tolist()
        np.testing.assert_allclose(d, pin.difference(model, q0, q1), atol=0)
        np.testing.assert_allclose(integrate(model, q0, d), q1, atol=1e-12)
    # across ±π the difference is the short way round
    a, b = configuration(model, [3.1, 0, 0, -3.1]), configuration(model, [-3.1, 0, 0, 3.1])
    short = [2 * math.pi - 6.2, 0, 0, 6.2 - 2 * math.pi]
    np.testing.assert_allclose(difference(model, a, b), short, atol=1e-12)


def test_on_an_euclidean_model_the_maps_are_the_identity_and_the_plain_difference():
    m = ym.load("fixed").model
    q0, q1 = 0.3 * np.arange(1.0, m.nq + 1), -0.2 * np.arange(1.0, m.nq + 1)
    assert is_euclidean(m)
    assert angles(m, q0).tolist() == q0.tolist() and configuration(m, q0).tolist() == q0.tolist()
    assert difference(m, q0, q1).tolist() == (q1 - q0).tolist()
    assert integrate(m, q0, q1).tolist() == (q0 + q1).tolist()
    lo, hi = tangent_limits(m)
    assert lo.tolist() == m.lowerPositionLimit.tolist() and hi.tolist() == m.upperPositionLimit.tolist()


def test_wrong_lengths_raise_shape_errors_naming_the_expected_shape(model):
    with pytest.raises(ShapeError, match=r"\(6,\)"):
        angles(model, np.zeros(4))
    with pytest.raises(ShapeError, match=r"\(4,\)"):
        configuration(model, np.zeros(6))
    with pytest.raises(ShapeError, match=r"\(6,\)"):
        difference(model, np.zeros(4), np.zeros(6))
    with pytest.raises(ShapeError, match=r"\(4,\)"):
        integrate(model, pin.neutral(model), np.zeros(6))
    ctrl = PDGravity(model)
    z = np.zeros(4)
    with pytest.raises(ShapeError, match=r"q: expected shape \(6,\)"):
        ctrl.torque(z, z, pin.neutral(model), z, z, T)
    with pytest.raises(ShapeError, match=r"q_d: expected shape \(6,\)"):
        ctrl.torque(pin.neutral(model), z, z, z, z, T)
    with pytest.raises(ShapeError, match=r"dq: expected shape \(4,\)"):
        ctrl.torque(pin.neutral(model), np.zeros(6), pin.neutral(model), z, z, T)
    with pytest.raises(ShapeError, match=r"q: expected shape \(6,\)"):
        MomentumObserver(model).update(z, z, z, T)


# ---------------------------------------------------------------- references
def test_the_excitation_within_the_model_gives_configurations_and_tangent_rates(model):
    ref = _crossing_reference(model)
    t = np.linspace(0.0, 4.0, 4001)
    S = ref.sample_many(t)
    assert S.q.shape == (t.size, 6) and S.dq.shape == S.ddq.shape == (t.size, 4)
    one = ref.sample(1.234)
    np.testing.assert_allclose(one.q, ref.sample_many([1.234]).q[0], atol=1e-15)
    np.testing.assert_allclose(np.hypot(S.q[:, COS], S.q[:, [1, 5]]), 1.0, atol=1e-15)
    th = np.unwrap(ym.JointCoordinates(model).angles(S.q), axis=0)
    np.testing.assert_allclose(np.gradient(th, t, axis=0)[1:-1], S.dq[1:-1], atol=2e-5)
    jumps = np.abs(np.diff(ym.JointCoordinates(model).angles(S.q), axis=0)) > math.pi
    assert jumps[:, 0].any() and jumps[:, 3].any()  # both continuous joints cross ±π
    assert np.all(np.abs(S.dq) <= np.array([1.5, 0.8, 0.8, 2.0]) + 1e-12)
    # the start: the configuration given, at rest
    start = configuration(model, [2.9, 0.3, 0.6, -2.9])
    np.testing.assert_allclose(ref.sample(0.0).q, start, atol=1e-15)
    # q0 as tangent coordinates is the same excitation; of neither length: ShapeError
    same = Excitation.within(model, vmax=[1.5, 0.8, 0.8, 2.0], amax=[3.0, 3.0, 3.0, 6.0], period=8.0,
                             harmonics=3, q0=[2.9, 0.3, 0.6, -2.9], seed=4, fade=0.5,
                             fade_mode="warp")  # fmt: skip
    np.testing.assert_allclose(same.sample(2.0).q, ref.sample(2.0).q, atol=1e-15)
    with pytest.raises(ShapeError, match=r"\(6,\)"):
        Excitation.within(model, 1.0, 3.0, q0=[0.0, 0.0, 0.0])


def test_the_default_excitation_swings_the_continuous_joints_by_at_most_pi_less_the_margin(model):
    ref = Excitation.within(model, vmax=1.0, amax=3.0, margin=0.1)
    assert ref.q0.tolist() == [0.0, 0.0, 0.0, 0.0]
    bound = ref.position_bound
    assert np.all(bound[CONTINUOUS] <= math.pi * (1 - 2 * 0.1) + 1e-12)
    assert np.all(bound[1:3] <= np.array([2.0, 2.5]) * (1 - 2 * 0.1) + 1e-12)


def test_check_reference_checks_the_range_of_bounded_joints_only(model):
    ref = _crossing_reference(model)
    check = check_reference(model, ref, 4.0)
    assert check.violations == ()
    assert np.isnan(check.position_ratio[CONTINUOUS]).all()  # a continuous joint has no range
    assert np.isfinite(check.position_ratio[1:3]).all() and np.all(check.position_ratio[1:3] < 1)

    class Beyond:  # the shoulder driven past its 2 rad limit, the base yaw across ±π
        def sample(self, t):
            th = np.array([3.0 + t, 2.0 * t, 0.0, 0.0])
            return type(ref.sample(0.0))(configuration(model, th), np.array([1.0, 2.0, 0, 0]), np.zeros(4))

    check = check_reference(model, Beyond(), 1.5)
    assert [(v.joint, v.what) for v in check.violations if v.what == "position"] == [("shoulder", "position")]


def test_range_center_and_hold_on_the_continuous_arm(model):
    q = range_center(model)
    assert q.tolist() == [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    s = Hold(q, model.nv).sample(3.0)
    assert s.q.tolist() == q.tolist() and s.dq.shape == s.ddq.shape == (4,)
    assert frantic_reference(model).sample(5.0).q.shape == (6,)


# ---------------------------------------------------------------- controllers
def test_adaptive_control_tracks_a_reference_across_pi_without_an_error_jump(robot, model):
    ref = _crossing_reference(model)
    res = _run(robot, AdaptiveController(model, period=T), ref)
    log = res.log
    assert res.metrics["stable"]
    # the error by pin.difference of the logged configurations (not by subtracting them)
    e = np.array([pin.difference(model, q, qd) for q, qd in zip(log["q"], log["q_d"], strict=True)])
    np.testing.assert_allclose(log["e"], e, atol=1e-15)
    assert np.abs(e).max() < 1e-3  # measured: 2.3e-4 rad
    assert res.metrics["max_joint_error_rad"] == pytest.approx(np.abs(e).max())
    th_d = ym.JointCoordinates(model).angles(log["q_d"])
    wraps = np.abs(np.diff(th_d, axis=0)) > math.pi
    assert wraps[:, 0].any() and wraps[:, 3].any()
    assert np.abs(np.diff(e, axis=0)).max() < 1e-4  # no jump when the angle wraps


def test_the_learned_subnet_sees_the_angles_of_continuous_joints(model):
    ctrl = AdaptiveController(model, period=T, nn_hidden=4)
    n = model.nv
    assert ctrl.nn_center[:n].tolist() == [0.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(ctrl.nn_scale[:n], [math.pi, 2.0, 2.5, math.pi])
    q, q_d = configuration(model, [3.0, 0.2, -0.4, -2.0]), configuration(model, [-3.0, 0.1, 0.4, 1.0])
    z = np.zeros(n)
    x = ctrl.nn_input(q, z, q_d, z, z)
    assert x.shape == (5 * n + 1,)
    np.testing.assert_allclose(x[1:1 + n], angles(model, q) / ctrl.nn_scale[:n], atol=1e-15)
    np.testing.assert_allclose(x[1 + 2 * n:1 + 3 * n], angles(model, q_d) / ctrl.nn_scale[:n], atol=1e-15)
    tau = ctrl.torque(q, z, q_d, z, z, T)
    assert np.isfinite(tau).all() and ctrl.info.e.shape == (n,)
    np.testing.assert_allclose(ctrl.info.e, pin.difference(model, q, q_d), atol=0)


@pytest.mark.parametrize("make", [lambda m: PDGravity(m), lambda m: ComputedTorque(m)], ids=["pd", "ct"])
def test_baselines_track_across_pi(robot, model, make):
    res = _run(robot, make(model), _crossing_reference(model))
    assert res.metrics["stable"] and res.metrics["max_joint_error_rad"] < 1e-2  # measured: 2.6e-3 rad


def test_gravity_compensation_reports_the_configuration_error(model):
    ctrl = GravityCompensation(model)
    q, q_d = configuration(model, [3.1, 0.5, 0.5, 0.0]), configuration(model, [-3.1, 0.5, 0.5, 0.0])
    z = np.zeros(4)
    tau = ctrl.torque(q, z, q_d, z, z, T)
    np.testing.assert_allclose(tau, pin.computeGeneralizedGravity(model, model.createData(), q), atol=1e-12)
    np.testing.assert_allclose(ctrl.info.e, [2 * math.pi - 6.2, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(ctrl.joint_error(q, q_d), pin.difference(model, q, q_d), atol=0)


# ---------------------------------------------------------------- guidance, observer, safety
def _fk(model, q, frame="tool"):
    d = model.createData()
    pin.framesForwardKinematics(model, d, q)
    return d.oMf[model.getFrameId(frame)]


def test_guidance_reaches_a_cartesian_goal_across_pi(model):
    g = JacobianGuidance(model, task_weights=TaskWeights.select(("x", "y", "z")))
    q = configuration(model, [2.9, 0.3, 0.6, 0.0])
    goal = _fk(model, configuration(model, [-2.8, 0.5, 0.9, 0.0]))  # base yaw across ±π
    z3 = np.zeros(3)
    sample = CartesianSample(goal.translation.copy(), goal.rotation.copy(), z3, z3, z3, z3)
    for _ in range(200):
        res = g.update(q, np.zeros(4), sample)
        q = g.target_configuration(q, res.e_q)
    assert np.linalg.norm(_fk(model, q).translation - goal.translation) < 1e-9
    assert angles(model, q)[0] == pytest.approx(-2.8, abs=0.05)  # across ±π (redundant: 3-D task, 4 joints)
    with pytest.raises(ShapeError, match=r"\(6,\)"):
        g.update(np.zeros(4), np.zeros(4), sample)


@pytest.mark.filterwarnings("ignore::control.core.saturation.SaturationWarning")  # a step saturates
def test_the_cartesian_loop_holds_a_goal_on_the_plant(robot, model):
    q0 = configuration(model, [3.1, 0.3, 0.6, 0.5])
    goal = _fk(model, configuration(model, [-3.1, 0.32, 0.62, 0.5]))  # base yaw across ±π
    z3 = np.zeros(3)
    sample = CartesianSample(goal.translation.copy(), goal.rotation.copy(), z3, z3, z3, z3)
    loop = CartesianLoop(JacobianGuidance(robot, task_weights=TaskWeights.select(("x", "y", "z"))),
                         AdaptiveController(model, period=T))  # fmt: skip
    plant = PinocchioPlant(robot)
    plant.reset(q0)
    for _ in range(2000):
        plant.step(loop.step(plant.q, plant.dq, sample, T), T)
    assert np.linalg.norm(_fk(model, plant.q).translation - goal.translation) < 1e-3


def test_the_observer_estimates_an_applied_joint_torque(robot, model):
    tau_ext = np.array([1.0, 2.0, -1.0, 0.3])
    q0 = configuration(model, [3.1, 0.4, 0.7, -3.1])
    obs = MomentumObserver(model, bandwidth=50.0)
    plant = PinocchioPlant(robot)
    plant.reset(q0)
    ctrl = PDGravity(model, bandwidth=30.0)
    z = np.zeros(4)
    for k in range(1500):
        if k == 500:
            plant.set_external_torque(tau_ext)
        q, dq = plant.q, plant.dq
        tau = ctrl.torque(q, dq, q0, z, z, T)
        r = obs.update(q, dq, tau, T)
        plant.step(tau, T)
    np.testing.assert_allclose(r, tau_ext, atol=0.05 * np.abs(tau_ext).max())


def test_safety_never_trips_a_position_limit_on_a_continuous_joint(model):
    safe = SafeController(PDGravity(model), model, period=T)
    z = np.zeros(4)
    for k in range(200):  # the base yaw and the wrist spin through ±π and beyond
        th = np.array([3.0 + 0.05 * k, 0.2, 0.3, -3.0 - 0.05 * k])
        q = configuration(model, th)
        tau = safe.torque(q, z, configuration(model, th + np.array([0.01, 0, 0, -0.01])), z, z, T)
        assert np.isfinite(tau).all()
    assert safe.counts["position_range"] == safe.counts["reference_clamp"] == 0 and not safe.holding
    # a bounded joint still trips: the shoulder 0.2 rad past its 2 rad limit (margin 0.1)
    bad = configuration(model, [3.1, 2.2, 0.3, 0.0])
    safe.torque(bad, z, bad, z, z, T)
    assert safe.counts["position_range"] == 1 and safe.events[-2].joint == 1 and safe.holding
    # a non-finite cos θ is a non-finite sample (atan2(s, inf) would look finite)
    nan = configuration(model, [1.0, 0.2, 0.3, 0.0])
    nan[0] = math.inf
    safe.torque(nan, z, configuration(model, [1.0, 0.2, 0.3, 0.0]), z, z, T)
    assert safe.counts["non_finite_sample"] == 1
    # a finite (cos, sin) off the unit circle is out of range, named as such
    off = configuration(model, [1.0, 0.2, 0.3, 0.0])
    off[0:2] = 5.0, 0.0
    before = safe.counts["position_range"]
    safe.torque(off, z, configuration(model, [1.0, 0.2, 0.3, 0.0]), z, z, T)
    ev = [e for e in safe.events if e.kind == "position_range"][-1]
    assert safe.counts["position_range"] == before + 1 and ev.joint == 0 and "unit circle" in ev.detail


def test_safety_governs_a_bounded_joint_and_leaves_continuous_ones_alone(model):
    safe = SafeController(PDGravity(model), model, period=T, reference_margin=0.05)
    q = configuration(model, [3.1, 1.0, 0.3, -3.1])
    q_d = configuration(model, [-3.1, 2.5, 0.3, 3.1])  # shoulder beyond 2 − 0.05 rad
    z = np.zeros(4)
    safe.torque(q, z, q_d, z, z, T)
    assert safe.counts["reference_clamp"] == 1 and safe.events[0].joint == 1
    q_r = safe.reference[0]
    assert q_r.shape == (6,) and q_r[2] == pytest.approx(1.95)
    assert q_r[[0, 1, 4, 5]].tolist() == q_d[[0, 1, 4, 5]].tolist()  # the continuous joints as given
    assert safe.info.e.shape == (4,)


def test_ik_places_the_tool_with_continuous_joints(model):
    target = _fk(model, configuration(model, [-3.0, 0.5, 0.9, 2.5]))
    guess = configuration(model, [2.9, 0.4, 0.8, -3.0])
    q, err = solve_pose(model, target.translation, target.rotation, guess, "tool")
    assert err < 1e-10 and q.shape == (6,)
    np.testing.assert_allclose(np.hypot(q[COS], q[[1, 5]]), 1.0, atol=1e-12)


# ---------------------------------------------------------------- the plants and the scenarios
def test_mujoco_and_pinocchio_plants_give_the_same_open_loop_trajectory(robot, model):
    """MuJoCo's implicitfast is first order in its step h, the Pinocchio plant second order: the
    gap between them halves with h (and extrapolates to zero), and the Pinocchio plant's own error
    (substeps 1 vs 4) is far below it."""
    pytest.importorskip("mujoco")
    from control.sim.plants import MuJoCoPlant

    q0, dq0 = configuration(model, [3.0, 0.4, 0.6, -3.0]), np.array([1.0, 0.5, -0.5, 2.0])
    tau = np.array([5.0, 10.0, 3.0, 0.5])

    def final(plant):
        plant.reset(q0, dq0)
        for _ in range(200):  # 0.2 s; both continuous joints cross ±π
            plant.step(tau, T)
        return plant.q

    ref = final(PinocchioPlant(robot, friction_scale=0.0, substeps=4))
    own = np.abs(difference(model, final(PinocchioPlant(robot, friction_scale=0.0, substeps=1)), ref)).max()
    gaps = [np.abs(difference(model, final(MuJoCoPlant(robot, timestep=h, friction_scale=0.0)), ref)).max()
            for h in (5e-4, 2.5e-4)]  # fmt: skip
    assert 0.4 < gaps[1] / gaps[0] < 0.6  # first order
    assert abs(2 * gaps[1] - gaps[0]) < 0.1 * gaps[0]  # Richardson: the same limit
    assert own < 0.05 * gaps[1]
    # the MuJoCo plant reads (cos, sin) and is reset from atan2
    pm = MuJoCoPlant(robot)
    pm.reset(q0, dq0)
    np.testing.assert_allclose(pm.q, q0, atol=1e-15)
    assert pm.mj_data.qpos[0] == pytest.approx(3.0) and pm.mj_data.qpos[3] == pytest.approx(-3.0)
    assert not pm.mj_model.jnt_limited[0] and not pm.mj_model.jnt_limited[3] and pm.mj_model.jnt_limited[1]


@pytest.mark.parametrize("plant", ["pinocchio", "mujoco"])
def test_frantic_and_hold_run_on_the_continuous_arm(plant):
    if plant == "mujoco":
        pytest.importorskip("mujoco")
    from control.experiments.scenarios import run_scenario

    res = run_scenario("frantic", robot=str(URDF), duration=2, plant=plant)
    assert res.metrics["stable"] and res.metrics["final_joint_error_rad"] < 5e-3
    assert res.log["q"].shape[1] == 6 and res.log["e"].shape[1] == 4
    held = run_scenario("hold", robot=str(URDF), duration=2, plant=plant)
    assert held.log["q"].shape[1] == 6 and np.isfinite(held.log["tau"]).all()
    assert held.metrics["torque_limit_violations"] == 0


def test_a_saved_log_of_the_continuous_arm_loads_back(tmp_path, robot, model):
    from control.experiments.results import save
    from control.sim.logs import load_log

    res = _run(robot, PDGravity(model), _crossing_reference(model), duration=0.2)
    save(res, tmp_path, robot)
    log = load_log(tmp_path, robot=robot)
    assert (log.nq, log.nv) == (6, 4)
    np.testing.assert_allclose(log.configurations(model), res.log["q"], atol=0)
