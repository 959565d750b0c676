"""The momentum observer, the contact detector and the push scenario (control.core.observer)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.core.baselines import PDGravity
from control.core.observer import ContactDetector, MomentumObserver, tool_force
from control.experiments.scenarios import CIRCLE_PUSH, run_scenario
from control.sim.plants import PinocchioPlant
from youbot_model.exceptions import OptionError, ShapeError

ROOT = Path(__file__).resolve().parents[1]


def _hold(model, plant, observer, q0, seconds, dt=1e-3):
    """PD + gravity holds q0 on the plant; the observer runs on (q, q̇, τ); returns the last r."""
    ctrl = PDGravity(model, bandwidth=30.0)
    plant.reset(q0)
    r = np.zeros(model.nv)
    z = np.zeros(model.nv)
    for _ in range(round(seconds / dt)):
        q, dq = plant.q, plant.dq
        tau = ctrl.torque(q, dq, q0, z, z, dt)
        r = observer.update(q, dq, tau, dt)
        plant.step(tau, dt)
    return r


def test_the_estimate_is_the_external_torque_in_steady_state():
    robot = ym.load()
    m = robot.model
    plant = PinocchioPlant(robot, friction_scale=0.0)  # the observer's model is the plant's
    tau_ext = np.array([0.4, -0.8, 0.5, -0.2, 0.05])
    plant.set_external_torque(tau_ext)
    obs = MomentumObserver(m, bandwidth=100.0)
    r = _hold(m, plant, obs, ym.POSES["capture_start"], 1.5)
    np.testing.assert_allclose(r, tau_ext, atol=1e-6)


def test_a_tool_wrench_is_recovered_as_a_force():
    robot = ym.load("yaw")
    m = robot.model
    plant = PinocchioPlant(robot, friction_scale=0.0)
    f = np.array([1.0, 3.0, -4.0])
    plant.set_external_wrench("gripper_tip", np.concatenate([f, np.zeros(3)]))
    obs = MomentumObserver(m)
    q0 = pin.neutral(m)
    q0[1:] = ym.POSES["capture_start"]
    r = _hold(m, plant, obs, q0, 1.5)
    np.testing.assert_allclose(tool_force(m, plant.q, r), f, atol=1e-5)


def _free_motion_residual(max_substep: float) -> float:
    """max |r| [N·m] over a 2 s sinusoidal motion of every joint, no contact, friction-free
    plant and observer on the true model."""
    robot = ym.load()
    m = robot.model.copy()
    m.damping = np.zeros(5)
    m.friction = np.zeros(5)
    plant = PinocchioPlant(robot, friction_scale=0.0, max_substep=max_substep)
    obs = MomentumObserver(m)
    q0 = ym.POSES["capture_start"]
    plant.reset(q0)
    ctrl = PDGravity(m, bandwidth=30.0)
    z, phase, w = np.zeros(5), np.arange(5.0), 2 * np.pi * 0.7
    worst = 0.0
    for k in range(2000):
        t = k * 1e-3
        q, dq = plant.q, plant.dq
        tau = ctrl.torque(q, dq, q0 + 0.3 * np.sin(w * t + phase), 0.3 * w * np.cos(w * t + phase), z, 1e-3)
        r = obs.update(q, dq, tau, 1e-3)
        plant.step(tau, 1e-3)
        if t > 0.1:
            worst = max(worst, float(np.abs(r).max()))
    return worst


def test_the_estimate_is_zero_without_contact_up_to_the_plants_own_error():
    # the observer is exact for the continuous dynamics; what it shows without contact is the
    # plant integrator's error, which falls (about quadratically) with the plant's substep
    coarse, fine, finer = (_free_motion_residual(h) for h in (1e-3, 2.5e-4, 1e-4))
    assert fine < coarse / 8 and finer < fine
    assert finer < 2e-3  # measured 9.5e-4 N·m; a 5 N push at the tool gives 0.5–2 N·m
    assert coarse < 0.1  # measured 0.042 N·m at the 1 ms the scenarios use


def test_the_detector_fires_on_a_step_and_not_on_slow_growth():
    det = ContactDetector(3, warmup=0.1)
    dt = 1e-3
    t = np.arange(0.0, 3.0, dt)
    slow = 0.5 * np.sin(2 * np.pi * 0.5 * t) * (1 + t)  # model error: smooth, growing
    for x in [*slow, *[slow[-1]] * 50]:  # then held for 50 ms: the baseline before the step
        assert not det.update(np.array([x, -x, 0.5 * x]), dt)
    fired = []
    for _ in range(50):
        fired.append(det.update(np.array([slow[-1] + 1.0, -slow[-1], 0.5 * slow[-1]]), dt))
    assert fired.index(True) <= det.hold + 1
    np.testing.assert_allclose(det.contact_torque, [1.0, 0.0, 0.0], atol=1e-12)
    assert len(det.events) == 1


def test_bad_options_and_inputs_are_refused():
    with pytest.raises(OptionError, match="bandwidth"):
        MomentumObserver(ym.load().model, bandwidth=-1.0)
    with pytest.raises(OptionError, match="structure"):
        MomentumObserver(AdaptiveController(ym.load().model, structure="subnets"))
    with pytest.raises(OptionError, match="floor"):
        ContactDetector(5, floor=-0.1)
    with pytest.raises(OptionError, match="hold"):
        ContactDetector(5, hold=0)
    with pytest.raises(ShapeError):
        ContactDetector(5).update(np.zeros(4), 1e-3)
    with pytest.raises(ShapeError):
        MomentumObserver(ym.load().model).update(np.zeros(4), np.zeros(5), np.zeros(5), 1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("plant", ["pinocchio", "mujoco"])
def test_push_is_detected_fast_and_in_the_right_direction(plant):
    m = run_scenario("push", plant=plant, progress=False).metrics
    assert m["stable"]
    assert m["detected"]
    assert 0.0 <= m["detection_latency_s"] <= 0.020
    assert m["direction_error_deg"] <= 20.0
    assert m["false_alarms"] == 0
    f = np.asarray(m["force_estimate_N"])
    assert np.linalg.norm(f) == pytest.approx(np.linalg.norm(CIRCLE_PUSH.wrench[:3]), rel=0.3)


@pytest.mark.slow
@pytest.mark.parametrize(("plant", "duration"), [("pinocchio", 30.0), ("mujoco", 15.0)])
def test_frantic_motion_alone_raises_no_alarm(plant, duration):
    m = run_scenario("frantic", plant=plant, duration=duration, observer=True, progress=False).metrics
    assert m["stable"]
    assert m["false_alarms"] == 0 and not m["detected"]


def test_simulate_tool_writes_the_observer_metrics(tmp_path):
    out = tmp_path / "push"
    subprocess.run([sys.executable, str(ROOT / "tools" / "simulate.py"), "push", "--duration", "5.6",
                    "--out", str(out)], check=True, capture_output=True, text=True)  # fmt: skip
    res = json.loads((out / "result.json").read_text())
    for key in ("detected", "detection_latency_s", "direction_error_deg", "false_alarms"):
        assert key in res
    assert res["detected"] is True
    log = np.load(out / "log.npz")
    assert log["observer_residual"].shape == (len(log["observer_t"]), 6)
