"""Kinematic simulation (control.experiments.kinematic): the kinematic demo, object capture, 6-D tracking.

Shorter runs than the acceptance numbers in the docs (3 revolutions instead of 25); the logged
poses are checked against Pinocchio's forward kinematics of the logged joint positions, so the
errors are not just what the guidance believes.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.core.guidance import JacobianGuidance
from control.core.trajectories import Circle, ObjectCapture
from control.experiments.kinematic import (
    SwayingPose,
    freedoms_pose_tracking,
    kinematic_circle,
    object_capture_line,
    simulate_kinematic,
    solve_pose,
)
from youbot_model import screws as sc
from youbot_model.exceptions import OptionError

TOOL = ym.TOOL_FRAME


def fk(model, q):
    d = model.createData()
    pin.framesForwardKinematics(model, d, q)
    M = d.oMf[model.getFrameId(TOOL)]
    return M.translation.copy(), M.rotation.copy()


@pytest.fixture(scope="module")
def circle3():
    return kinematic_circle(revolutions=3)


def test_circle_meets_the_acceptance_bounds(circle3):
    m = circle3.metrics
    assert m["completed"] and m["stable"] and m["finite"]
    assert m["max_position_error_m"] < 1e-9  # measured ≈ 2e-11 m
    assert m["max_orientation_error_rad"] < 1e-9  # realisable directions; measured ≈ 2e-15 rad
    assert m["max_full_orientation_error_rad"] < 1e-9
    assert m["spike_ratio"] <= 10.0
    assert len(m["per_revolution_max_position_error_m"]) == 3
    assert all(s == 0 for s in circle3.log["status"])  # no flag at all on the circle


def test_circle_log_is_the_forward_kinematics(circle3):
    """Independent check: Pinocchio FK of the logged q against the circle itself."""
    log = circle3.log
    model = ym.load("fixed", "kuka").model
    c = Circle((0.167, 0.22, 0.10), 0.05, 4.0, R=log["R_d"][0])
    for k in range(0, len(log["t"]), 997):
        p, R = fk(model, log["q"][k])
        s = c.sample(log["t"][k])
        assert np.linalg.norm(s.p - p) < 1e-9
        assert np.linalg.norm(sc.log_so3(s.R @ R.T)) < 1e-9
        np.testing.assert_allclose(log["p"][k], p, atol=1e-15)
    # the circle: 100 mm diameter, horizontal, the tool pointing down
    assert np.ptp(log["p_d"][:, 0]) == pytest.approx(0.1, abs=1e-6)
    assert np.ptp(log["p_d"][:, 2]) == 0.0
    np.testing.assert_allclose(log["R_d"][0][:, 2], [0.0, 0.0, -1.0], atol=1e-15)


def test_errors_from_a_perturbed_start_decay(circle3):
    """Eq. (23) feedback: from 1 mrad off on every joint and at rest, the pose error (full 6-D)
    decays like the critically damped (1 + ωt) e^{−ωt}, ω = 100 rad/s, to the RK4 floor."""
    robot = ym.load("fixed", "kuka")
    circle = Circle((0.167, 0.22, 0.10), 0.05, 4.0, R=circle3.log["R_d"][0])
    q0 = circle3.log["q"][0] + 1e-3 * np.array([1.0, -1.0, 1.0, -1.0, 1.0])
    res = simulate_kinematic(robot, circle, 0.4, q0=q0, dq0=np.zeros(5))
    log = res.log
    e = np.linalg.norm(log["position_error"], axis=1) + np.linalg.norm(log["orientation_error"], axis=1)
    t = log["t"]
    assert e[0] > 1e-4
    envelope = (1 + 100 * t) * np.exp(-100 * t)
    assert np.all(e[t >= 0.05] < 2 * e[0] * envelope[t >= 0.05] + 1e-10)
    assert e[t >= 0.3].max() < 1e-9


def test_rk4_global_error_is_fourth_order():
    """The residual tracking error is RK4's: halving dt divides it by ≈ 2⁴."""
    e1 = kinematic_circle(revolutions=2, period=2.0, dt=2e-3).metrics["max_position_error_m"]
    e2 = kinematic_circle(revolutions=2, period=2.0, dt=1e-3).metrics["max_position_error_m"]
    assert 10.0 < e1 / e2 < 24.0


def test_exp9_reproduces_the_thesis_failure_without_nan():
    """Eq. (9) on the pointing-down effector (a half turn): the orientation error is rounding
    noise amplified ~1e5 times; the run stops as diverged, flagged, with finite numbers."""
    res = kinematic_circle(revolutions=2, orientation="exp9")
    m = res.metrics
    assert m["stop_reason"] == "diverged" and not m["stable"]
    assert m["first_ORIENTATION_SINGULAR_s"] == 0.0
    assert np.isfinite(res.log["q"]).all() and np.isfinite(res.log["task_error"]).all()


def test_object_capture_holds_the_effector_until_out_of_reach():
    res = object_capture_line()
    m = res.metrics
    assert m["max_drift_m"] <= 1e-6
    assert m["distance_covered_m"] >= 0.30  # the thesis: "almost 300 millimeters"
    assert m["stop_reason"] == "unreachable" and "UNREACHABLE" in m["stop_status"]
    assert m["finite"] and np.isfinite(res.log["task_error"]).all()
    # the drift before the reach limit is far below the tolerance
    covered = res.log["base_pose"][:, 0] <= 0.30
    drift = np.linalg.norm(res.log["p"][covered] - res.log["p"][0], axis=1)
    assert drift.max() < 1e-9
    # joint limits respected throughout
    model = ym.load("planar", "kuka").model
    lo, hi = model.lowerPositionLimit[3:], model.upperPositionLimit[3:]
    assert np.all(res.log["q"] >= lo) and np.all(res.log["q"] <= hi)
    # the world pose from the base pose and Pinocchio FK of the arm
    k = len(res.log["t"]) // 2
    q_full = np.concatenate((res.log["base_pose"][k], res.log["q"][k]))
    p, _ = fk(model, q_full)
    np.testing.assert_allclose(res.log["p"][k], p, atol=1e-12)


def test_freedoms_track_a_full_6d_pose_trajectory():
    res = freedoms_pose_tracking(duration=4.0)
    m = res.metrics
    assert m["completed"]
    assert m["max_position_error_m"] < 1e-8 and m["max_orientation_error_rad"] < 1e-8
    assert m["arm_only_max_orientation_error_rad"] > 1e-2  # the 5-joint arm alone cannot


def test_joint_limit_is_never_crossed():
    """The tool turns on about its own (vertical) axis: joint 5 runs into its limit.  With
    limits="clamp" the joint stops inside its limits; the error then grows and the run ends
    cleanly as unreachable."""
    robot = ym.load("fixed", "kuka")
    m = robot.model
    q0 = ym.pose("capture_start", m)
    p, R = fk(m, q0)
    spin = SwayingPose(p, R, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 4.0, 8.0)  # ±4 rad about z
    res = simulate_kinematic(robot, spin, 3.0, q0=q0)
    q = res.log["q"]
    assert np.all(q >= m.lowerPositionLimit) and np.all(q <= m.upperPositionLimit)
    assert res.metrics["first_JOINT_LIMIT_s"] is not None
    assert res.metrics["stop_reason"] == "unreachable" and res.metrics["finite"]
    hit = res.metrics["first_JOINT_LIMIT_s"]
    assert hit < res.metrics["first_UNREACHABLE_s"]


def test_moving_base_relative_rates_give_the_same_run():
    """sample_rates="relative" (ObjectCapture.sample_in_base) vs the world rates: same motion."""
    robot = ym.load("planar", "kuka")
    m = robot.model
    q_full = ym.pose("capture_start", m)
    p, R = fk(m, q_full)
    cap = ObjectCapture(p, (0.1, 0.0, 0.2), R=R, velocity_frame="base")
    guidances = [JacobianGuidance(robot, base="moving", sample_rates=r) for r in ("world", "relative")]
    runs = [simulate_kinematic(robot, cap, 0.5, guidance=g, q0=q_full[3:], base_trajectory=cap)
            for g in guidances]  # fmt: skip
    np.testing.assert_allclose(runs[0].log["q"], runs[1].log["q"], atol=1e-9)
    for r in runs:
        assert r.metrics["max_position_error_m"] < 1e-9


def test_start_pose_is_solved_on_the_trajectory():
    model = ym.load("fixed", "kuka").model
    q_guess = ym.pose("capture_start", model)
    target_p, R = fk(model, q_guess + np.array([0.1, -0.1, 0.1, 0.05, -0.2]))  # reachable
    q, err = solve_pose(model, target_p, R, q_guess)
    assert err < 1e-14
    p2, R2 = fk(model, q)
    assert np.linalg.norm(p2 - target_p) < 1e-14 and np.abs(R2 - R).max() < 1e-14


def test_simulation_option_errors():
    robot = ym.load("fixed", "kuka")
    c = Circle((0.167, 0.22, 0.10), 0.05, 4.0)
    for kw in ({"duration": -1.0}, {"duration": 1.0, "dt": 0.0}, {"duration": 1.0, "log_every": 0},
               {"duration": 1.0, "omega": -1.0}):  # fmt: skip
        with pytest.raises(OptionError):
            simulate_kinematic(robot, c, **kw)
    with pytest.raises(OptionError, match="base_trajectory"):
        capture = ObjectCapture((0.3, 0.2, 0.05))
        simulate_kinematic(robot, c, 1.0, guidance=JacobianGuidance(robot), base_trajectory=capture)
    with pytest.raises(OptionError, match="revolutions"):
        kinematic_circle(revolutions=1)
