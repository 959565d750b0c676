"""What a reference demands before a run (control.core.feasibility) and persistent saturation
during one (control.core.saturation: the controllers' bookkeeping, simulate's metrics)."""

from __future__ import annotations

import logging
import math
import warnings

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control import (
    CartesianLoop,
    CartesianSample,
    JacobianGuidance,
    SafeController,
    SaturationWarning,
    check_reference,
)
from control.core.adaptive import AdaptiveController
from control.core.baselines import ComputedTorque
from control.core.feasibility import MAX_SAMPLES
from control.core.saturation import SATURATION_THRESHOLD, SaturationMonitor, episodes_from_log
from control.core.trajectories import Circle, Excitation, JointSample
from control.sim import SimConfig, simulate
from control.sim.plants import PinocchioPlant
from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError

WRIST = 4  # arm_joint_5, the wrist roll: d = 0.5 N·m·s/rad, f = 0.5 N·m, τ_max = 1 N·m


@pytest.fixture(scope="module")
def robot():
    return ym.load()


class Ramp:
    """Joint ``j`` at constant velocity ``v`` [rad/s] from ``q0``, the others still."""

    def __init__(self, q0, j: int, v: float):
        self.q0, self.j, self.v = np.asarray(q0, dtype=float), j, float(v)

    def sample(self, t: float) -> JointSample:
        q, dq = self.q0.copy(), np.zeros(self.q0.size)
        q[self.j] += self.v * t
        dq[self.j] = self.v
        return JointSample(q, dq, np.zeros(self.q0.size))


def _wrist_ramp(model, v: float | None = None) -> Ramp:
    q0 = ym.pose("capture_start", model)
    return Ramp(q0, WRIST, float(model.velocityLimit[WRIST]) if v is None else v)


# ------------------------------------------------------------------ the pendulum, by hand

M, L, I_YY, D, F, G = 2.0, 0.3, 0.02, 0.1, 0.2, 9.81  # kg, m, kg·m² (about the CoM), N·m·s/rad, N·m


def _pendulum(effort: float = 10.0, velocity: float = 3.0, bound: float = 2.0) -> pin.Model:
    """One revolute joint about y, a point-like body of mass M with its CoM L below the axis."""
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "pivot")
    model.appendBodyToJoint(jid, pin.Inertia(M, np.array([0.0, 0.0, -L]), np.diag([0.01, I_YY, 0.03])),
                            pin.SE3.Identity())  # fmt: skip
    model.effortLimit[:] = effort
    model.velocityLimit[:] = velocity
    model.lowerPositionLimit[:] = -bound
    model.upperPositionLimit[:] = bound
    model.damping[:] = D
    model.friction[:] = F
    return model


class Swing:
    """q = A sin(ω t) [rad]."""

    def __init__(self, amplitude: float, omega: float):
        self.A, self.w = amplitude, omega

    def sample(self, t: float) -> JointSample:
        A, w = self.A, self.w
        return JointSample(np.array([A * math.sin(w * t)]), np.array([A * w * math.cos(w * t)]),
                           np.array([-A * w * w * math.sin(w * t)]))  # fmt: skip


def _hand_torque(t: np.ndarray, A: float, w: float, friction: bool = True) -> np.ndarray:
    """τ = I q̈ + m g l sin q (+ d q̇ + f sgn q̇), I = I_yy + m l² about the axis."""
    q, dq, ddq = A * np.sin(w * t), A * w * np.cos(w * t), -A * w * w * np.sin(w * t)
    tau = (I_YY + M * L * L) * ddq + M * G * L * np.sin(q)
    return tau + (D * dq + F * np.sign(dq) if friction else 0.0)


def test_pendulum_demand_is_the_hand_computed_torque():
    model, A, w = _pendulum(), 1.2, 2.0
    check = check_reference(model, Swing(A, w), duration=3.0, period=1e-2)
    t = np.arange(301) * 1e-2
    np.testing.assert_allclose(check.t, t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(check.torque[:, 0], _hand_torque(t, A, w), rtol=0, atol=1e-12)
    assert check.feasible and check.violations == () and check.joint_names == ("pivot",)
    assert check.effort_ratio[0] == pytest.approx(np.abs(_hand_torque(t, A, w)).max() / 10.0, abs=1e-13)
    assert check.velocity_ratio[0] == pytest.approx(np.abs(A * w * np.cos(w * t)).max() / 3.0, abs=1e-13)
    assert check.position_ratio[0] == pytest.approx(np.abs(A * np.sin(w * t)).max() / 2.0, abs=1e-13)
    assert check.peak_ratio == max(check.effort_ratio[0], check.velocity_ratio[0], check.position_ratio[0])
    no_friction = check_reference(model, Swing(A, w), duration=3.0, period=1e-2, friction=False)
    np.testing.assert_allclose(no_friction.torque[:, 0], _hand_torque(t, A, w, friction=False), atol=1e-12)
    assert "feasible" in check.report() and "pivot" in check.report()


def test_pendulum_violations_name_the_worst_sample_and_the_first():
    model, A, w = _pendulum(effort=2.0, velocity=2.0, bound=1.0), 1.2, 2.0
    check = check_reference(model, Swing(A, w), duration=3.0, period=1e-2)
    t = np.arange(301) * 1e-2
    tau, dq, q = _hand_torque(t, A, w), A * w * np.cos(w * t), A * np.sin(w * t)
    assert not check.feasible
    by = {v.what: v for v in check.violations}
    assert set(by) == {"effort", "velocity", "position"}
    for what, demand, limit, ratio in (("effort", tau, 2.0, np.abs(tau) / 2.0),
                                       ("velocity", dq, 2.0, np.abs(dq) / 2.0),
                                       ("position", q, None, np.abs(q) / 1.0)):  # fmt: skip
        v, k = by[what], int(np.argmax(ratio))
        assert (v.joint, v.dof) == ("pivot", 0)
        assert v.t == pytest.approx(t[k], abs=1e-12) and v.demand == pytest.approx(demand[k], abs=1e-12)
        assert v.ratio == pytest.approx(ratio[k], abs=1e-12) and v.ratio > 1.0
        assert v.samples == int(np.count_nonzero(ratio > 1.0))
        assert v.t_first == pytest.approx(t[np.argmax(ratio > 1.0)], abs=1e-12)
        assert v.limit == (limit if limit is not None else math.copysign(1.0, demand[k]))
    assert [v.ratio for v in check.violations] == sorted((v.ratio for v in check.violations), reverse=True)
    assert check.worst == check.violations[0] and check.message.startswith("infeasible")
    # a margin makes a feasible reference infeasible where its ratio exceeds 1 − margin
    ok = check_reference(_pendulum(), Swing(A, w), duration=3.0, period=1e-2)
    tight = check_reference(_pendulum(), Swing(A, w), duration=3.0, period=1e-2, margin=0.5)
    assert ok.feasible and not tight.feasible
    assert {v.what for v in tight.violations} == {"position", "velocity"}  # 60 %, 80 % > 50 %


# ------------------------------------------------------------------ the youBot


def test_wrist_at_its_velocity_limit_is_infeasible_by_friction_alone(robot):
    """The wrist roll at q̇_max = 1.571 rad/s needs d q̇ + f = 0.5·1.571 + 0.5 = 1.285 N·m of
    friction torque alone; its limit is 1 N·m."""
    m = robot.model
    check = check_reference(robot, _wrist_ramp(m), duration=1.5)
    assert not check.feasible and len(check.violations) == 1
    v = check.violations[0]
    need = m.damping[WRIST] * m.velocityLimit[WRIST] + m.friction[WRIST]
    assert (v.joint, v.what, v.dof) == ("arm_joint_5", "effort", WRIST)
    assert (v.t, v.t_first, v.samples) == (0.0, 0.0, 1501)  # every sample, the worst the first
    assert v.limit == m.effortLimit[WRIST] == 1.0
    assert v.ratio == pytest.approx(need / 1.0, abs=1e-6) and v.ratio > 1.28
    assert check.velocity_ratio[WRIST] == 1.0  # at the limit: not beyond it
    report = check.report()
    assert "infeasible" in report and "arm_joint_5 effort" in report and "t = 0 s" in report
    assert check_reference(robot.model, _wrist_ramp(m), duration=1.5, friction=False).feasible


def test_slow_reference_is_feasible_and_sample_many_gives_the_same(robot):
    m = robot.model
    slow = check_reference(robot, _wrist_ramp(m, 0.3), duration=2.0)
    assert slow.feasible and slow.peak_ratio < 1.0
    assert slow.effort_ratio[WRIST] == pytest.approx(0.5 * 0.3 + 0.5, abs=1e-6)
    q0 = ym.pose("capture_start", m)
    ex = Excitation(q0, m.lowerPositionLimit, m.upperPositionLimit, vmax=0.5, amax=1.0, period=4.0,
                    harmonics=3, seed=2, margin=0.1, fade=0.5)  # fmt: skip

    class OneByOne:  # the same reference without sample_many
        sample = ex.sample

    a = check_reference(robot, ex, duration=2.0, period=2e-3)
    b = check_reference(robot, OneByOne(), duration=2.0, period=2e-3)
    np.testing.assert_allclose(a.torque, b.torque, rtol=0, atol=1e-10)
    assert a.feasible and b.feasible and a.t[-1] == 2.0


def test_bad_inputs_name_the_value_and_what_was_expected(robot):
    ref = _wrist_ramp(robot.model)
    for bad in (0, -1.0, math.nan, math.inf, "1", True, None):
        with pytest.raises(OptionError, match="duration: expected a duration > 0"):
            check_reference(robot, ref, bad)
    for bad in (0.0, -1e-3, math.nan):
        with pytest.raises(OptionError, match="period: expected a sampling period > 0"):
            check_reference(robot, ref, 1.0, period=bad)
    with pytest.raises(OptionError, match=f"more than {MAX_SAMPLES}"):
        check_reference(robot, ref, 1e4, period=1e-5)
    for bad in (1.0, -0.1, math.nan, "0.1"):
        with pytest.raises(OptionError, match="margin: expected a fraction"):
            check_reference(robot, ref, 1.0, margin=bad)
    with pytest.raises(OptionError, match="friction: expected True or False"):
        check_reference(robot, ref, 1.0, friction="yes")
    with pytest.raises(OptionError, match=r"pinocchio\.Model or a pinocchio\.RobotWrapper"):
        check_reference("youbot", ref, 1.0)
    with pytest.raises(OptionError, match="sample"):
        check_reference(robot, object(), 1.0)

    class Short:
        def sample(self, t):
            return JointSample(np.zeros(4), np.zeros(5), np.zeros(5))

    short = r"reference\.sample\(0\)\.q: expected shape \(5,\) \[rad\], got \(4,\)"
    with pytest.raises(ShapeError, match=short):
        check_reference(robot, Short(), 1.0)

    class Breaks:
        def sample(self, t):
            s = ref.sample(t)
            return s._replace(dq=s.dq * (math.nan if t > 0.25 else 1.0))

    with pytest.raises(NonFiniteError, match=r"dq at t = 0.251 s: expected finite values \[rad/s\]"):
        check_reference(robot, Breaks(), 1.0)
    circle = Circle([0.2, 0.0, 0.2], 0.05, 4.0)
    with pytest.raises(OptionError, match=r"JointSample.*CartesianSample"):
        check_reference(robot, circle, 1.0)


# ------------------------------------------------------------------ saturation episodes


def test_monitor_counts_consecutive_periods_and_reports_once():
    mon = SaturationMonitor(["a", "b"], [1.0, 2.0])
    assert mon.threshold == SATURATION_THRESHOLD == 0.05
    on, off = [True, False], None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(10):
            mon.update(1e-3, off)  # t = 0 ... 9 ms
        for _ in range(49):
            mon.update(1e-3, on)  # from t = 10 ms: 49 periods, not yet
        assert caught == [] and mon.episodes == () and mon.running == 1
        mon.update(1e-3, on)  # the 50th period: reported
        for _ in range(30):
            mon.update(1e-3, on)
        assert len(caught) == 1 and issubclass(caught[0].category, SaturationWarning)
        ep = mon.episodes[0]
        assert (ep.joint, ep.dof, ep.limit, ep.ongoing) == ("a", 0, 1.0, True)
        assert ep.t_start == pytest.approx(0.010, abs=1e-12)
        assert ep.duration == pytest.approx(0.080, abs=1e-12)
        mon.update(1e-3, [False, True])  # a ends at t = 90 ms; b starts
        for _ in range(20):
            mon.update(1e-3, [False, True])
        mon.update(1e-3, off)
        assert len(caught) == 1 and mon.running == 0
    ep = mon.episodes[0]
    assert not ep.ongoing and ep.duration == pytest.approx(0.080, abs=1e-12)
    assert len(mon.episodes) == 1 and mon.longest == pytest.approx(0.080, abs=1e-12)
    m = mon.metrics()
    assert m["saturation_episodes"] == 1 and m["longest_saturation_s"] == pytest.approx(0.08, abs=1e-12)
    assert m["saturation"][0]["joint"] == "a" and m["saturation"][0]["duration_s"] == pytest.approx(0.08)
    # jittered periods: the duration is the time between the calls; finish() ends a running one
    mon.restart(5.0)
    mon.threshold = 0.02
    dts = [1e-3, 2e-3, 0.5e-3] * 10
    with pytest.warns(SaturationWarning, match="'b' at its effort limit 2 N·m from t = 5 s"):
        for dt in dts:
            mon.update(dt, [False, 1.0])
    (ep,) = mon.finish()
    assert ep.t_start == 5.0 and ep.duration == pytest.approx(sum(dts[1:]) + dts[-1], abs=1e-12)
    for bad in (0, -1.0, math.nan, "x"):
        with pytest.raises(OptionError, match="threshold: expected a duration > 0"):
            mon.threshold = bad
    mon.threshold = math.inf  # counts nothing, reports nothing
    mon.restart()
    for _ in range(200):
        mon.update(1e-3, [True, True])
    assert mon.finish() == () and mon.longest == pytest.approx(0.2)


def test_a_users_own_loop_sees_the_warning(robot):
    ctrl = ComputedTorque(robot.model)
    q = ym.pose("capture_start", robot.model)
    z = np.zeros(5)
    far = q + np.array([0.0, 0.0, 0.0, 0.0, 0.5])  # the wrist 0.5 rad off: its feedback saturates
    with pytest.warns(SaturationWarning, match="arm_joint_5") as caught:
        for _ in range(60):
            ctrl.torque(q, z, far, z, z, 1e-3)
    assert len(caught) == 1 and caught[0].filename == __file__  # attributed to the loop, not the library
    (ep,) = ctrl.saturation.episodes
    assert ep.ongoing and ep.t_start == 0.0 and ep.duration == pytest.approx(0.060, abs=1e-12)
    ctrl.reset()
    assert ctrl.saturation.episodes == ()


def test_the_cartesian_loop_books_its_compiled_steps(robot):
    model = robot.model
    loop = CartesianLoop(JacobianGuidance(model), AdaptiveController(model))
    q, dq = ym.pose("capture_start", model), np.zeros(5)
    tool = robot.framePlacement(q, model.getFrameId("gripper_tip"))
    up = tool.translation + np.array([0.0, 0.0, 0.1])
    far = CartesianSample(up, tool.rotation.copy(), *np.zeros((4, 3)))
    with pytest.warns(SaturationWarning) as caught:
        for _ in range(60):
            loop.step(q, dq, far, 1e-3)  # held still 10 cm below its target: joints 2-4 saturate
    names = {ep.joint for ep in loop.controller.saturation.episodes}
    assert names == {"arm_joint_2", "arm_joint_3", "arm_joint_4"} and len(caught) == 3
    assert all(w.filename == __file__ for w in caught)


def _wrist_run(robot, ctrl, v=None, duration=0.4):
    return simulate(PinocchioPlant(robot), ctrl, _wrist_ramp(robot.model, v), SimConfig(duration=duration,
                    progress=False))  # fmt: skip


@pytest.mark.parametrize("kind", ["compiled", "python", "computed-torque"])
def test_infeasible_wrist_run_reports_an_episode_and_warns(robot, kind, caplog):
    m = robot.model
    ctrl = {"compiled": lambda: AdaptiveController(m), "python": lambda: AdaptiveController(m, fast=False),
            "computed-torque": lambda: ComputedTorque(m)}[kind]()  # fmt: skip
    if kind == "compiled" and not ctrl.compiled:
        pytest.skip("the compiled kernels are not available")
    with caplog.at_level(logging.WARNING, logger="youbot.saturation"):
        with pytest.warns(SaturationWarning, match="arm_joint_5") as caught:
            res = _wrist_run(robot, ctrl)
    (warned,) = [w for w in caught if issubclass(w.category, SaturationWarning)]
    assert warned.filename.endswith("simulation.py")  # the caller of the controller's torque()
    assert any(r.name == "youbot.saturation" and "arm_joint_5" in r.getMessage() for r in caplog.records)
    mt = res.metrics
    assert mt["saturation_episodes"] == 1
    (ep,) = mt["saturation"]
    assert ep["joint"] == "arm_joint_5" and ep["dof"] == WRIST and ep["limit"] == 1.0
    assert ep["duration_s"] >= SATURATION_THRESHOLD and mt["longest_saturation_s"] >= ep["duration_s"]
    assert not ep["ongoing"] and ep["t_start_s"] + ep["duration_s"] == pytest.approx(0.4, abs=1e-9)
    # the run's log tells the same (the fallback for a controller without a monitor)
    (from_log,), _ = episodes_from_log(res.log["t"], res.log["tau"], res.log["effort_limit"])
    assert from_log.dof == WRIST and from_log.t_start == pytest.approx(ep["t_start_s"], abs=1e-9)
    assert from_log.duration == pytest.approx(ep["duration_s"], abs=1e-9)


def test_feasible_run_reports_none(robot):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = _wrist_run(robot, AdaptiveController(robot.model, friction_init="nominal"), v=0.3)
    assert not [w for w in caught if issubclass(w.category, SaturationWarning)]
    assert res.metrics["saturation_episodes"] == 0 and res.metrics["saturation"] == []
    assert res.metrics["longest_saturation_s"] < SATURATION_THRESHOLD


def test_a_wrapped_controller_is_judged_from_the_log_and_warns_once(robot):
    m = robot.model
    safe = SafeController(AdaptiveController(m), m)
    with pytest.warns(SaturationWarning) as caught:
        res = _wrist_run(robot, safe)
    assert len([w for w in caught if issubclass(w.category, SaturationWarning)]) == 1  # the inner one's
    assert res.metrics["saturation_episodes"] == 1 and res.metrics["saturation"][0]["joint"] == "arm_joint_5"
