"""Any arm, no hand tuning: the default AdaptiveController(model, period=1 ms) tracks a joint-space
excitation on every arm, with every body's inertial parameters and every joint's friction
coefficients believed off by up to ±50 %, on both plants.

The error and the torque ratio are recomputed here from the logged q, q_d and τ (configuration
difference, the URDF's effort limits), not read from the harness' metrics."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.experiments.arms import ARMS, TRACKING_BOUND, track_arm, tracking_row

CONTINUOUS_ARM = Path(__file__).parent / "data" / "continuous_arm.urdf"


def _recomputed(robot, log, window=10.0):
    model = robot.model
    last = log["t"] >= log["t"][-1] - window
    err = max(np.abs(pin.difference(model, q, q_d)).max()
              for q, q_d in zip(log["q"][last], log["q_d"][last], strict=True))  # fmt: skip
    ratio = np.abs(log["tau"]) / model.effortLimit
    return err, ratio


@pytest.mark.parametrize("plant", ["pinocchio", "mujoco"])
@pytest.mark.parametrize("arm", [*ARMS, "continuous"])
def test_default_controller_tracks_every_arm_for_a_minute(arm, plant):
    robot = ym.load_robot(CONTINUOUS_ARM if arm == "continuous" else arm)
    if arm == "continuous":
        assert robot.model.nq > robot.model.nv  # the arm has continuous joints
    m = track_arm(robot, plant, duration=60.0, keep_log=True)
    err, ratio = _recomputed(robot, m["log"])
    assert err < TRACKING_BOUND, tracking_row(m)
    assert err == pytest.approx(m["error_window_rad"], rel=1e-9, abs=1e-12)
    assert np.isfinite(m["log"]["tau"]).all()
    assert ratio.max() <= 1.0 + 1e-12, tracking_row(m)
    assert m["passed"] and m["controller_options"] == {}
    assert m["bandwidth_rad_s"] == 150.0 and m["sampled_spectral_radius"] < 1.0


def test_a_missed_bound_fails_the_verdict():
    """The verdict can fail: frozen weights on xArm7 with ±50 % inertia and no friction weights
    (its 10 N·m·s/rad shoulder damping then is a disturbance the feedback alone leaves)."""
    m = track_arm("xarm7", duration=4.0, window=2.0, adapt=False)
    assert not m["passed"] and m["error_window_rad"] > TRACKING_BOUND
    assert "FAIL" in tracking_row(m)


def test_acceptance_command_prints_one_row_per_arm_and_plant(capsys):
    from control.apps.cli import main

    code = main(["acceptance", "--robot", "ur5", str(CONTINUOUS_ARM), "--plant", "pinocchio",
                 "--duration", "3", "--window", "1"])  # fmt: skip
    out = capsys.readouterr().out.splitlines()
    rows = [line for line in out if line.startswith("| ") and "pinocchio" in line]
    assert code == 0 and len(rows) == 2 and all(r.endswith("pass |") for r in rows)


def test_acceptance_command_refuses_a_window_longer_than_the_run(capsys):
    from control.apps.cli import main

    code = main(["acceptance", "--robot", "ur5", "--duration", "2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--window" in err[0]
