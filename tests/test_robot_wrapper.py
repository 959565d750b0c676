"""Every class that takes a model takes a ``pinocchio.RobotWrapper`` too, with the same result."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control import (
    AdaptiveController,
    ComputedTorque,
    GravityCompensation,
    JacobianGuidance,
    MomentumObserver,
    PDGravity,
    SafeController,
)
from control.core.gains import diagonal_mode_spread
from control.core.observer import tool_force
from youbot_model.exceptions import OptionError

ROBOT = ym.load()
BELIEF = pin.RobotWrapper(ym.perturbed_model(ROBOT.model, 0.3, 1))  # the same arm, other inertias
Q = ym.pose("candle", ROBOT.model) + np.radians([10.0, 20.0, -30.0, 15.0, 5.0])
DQ = np.array([0.1, -0.2, 0.3, -0.1, 0.2])
Q_D, DQ_D, DDQ_D = Q + 0.01, DQ * 0.5, np.full(5, 0.3)


def _torques(make, robot, belief=None):
    ctrl = make(robot) if belief is None else make(robot, belief)
    return np.array([ctrl.torque(Q, DQ, Q_D, DQ_D, DDQ_D, 1e-3) for _ in range(3)])


@pytest.mark.parametrize("make", [
    lambda r, b: AdaptiveController(r, init=b, period=1e-3),
    lambda r, b: SafeController(AdaptiveController(r, init=b, period=1e-3), r),
    lambda r, b: GravityCompensation(r),
    lambda r, b: PDGravity(r),
    lambda r, b: ComputedTorque(r),
], ids=["adaptive", "safe", "gravity", "pd-gravity", "computed-torque"])  # fmt: skip
def test_controllers_take_a_robot_wrapper(make):
    with_wrapper = _torques(make, ROBOT, BELIEF)
    with_model = _torques(make, ROBOT.model, BELIEF.model)
    assert np.all(np.isfinite(with_wrapper)) and np.abs(with_wrapper).max() > 0
    np.testing.assert_array_equal(with_wrapper, with_model)


def test_guidance_observer_and_gains_take_a_robot_wrapper():
    J_wrapper, J_model = JacobianGuidance(ROBOT).jacobian(Q), JacobianGuidance(ROBOT.model).jacobian(Q)
    np.testing.assert_array_equal(J_wrapper, J_model)
    assert JacobianGuidance(ROBOT).model is ROBOT.model
    assert MomentumObserver(ROBOT).model is ROBOT.model
    tau_ext = np.array([0.0, 1.0, -0.5, 0.2, 0.0])
    np.testing.assert_array_equal(tool_force(ROBOT, Q, tau_ext), tool_force(ROBOT.model, Q, tau_ext))
    assert diagonal_mode_spread(ROBOT, 8) == diagonal_mode_spread(ROBOT.model, 8)


@pytest.mark.parametrize("bad", [3, "youbot", None])
def test_anything_else_is_refused_with_the_type_named(bad):
    with pytest.raises(OptionError, match=type(bad).__name__):
        AdaptiveController(bad)
    with pytest.raises(OptionError, match="RobotWrapper"):
        ym.as_model(bad)
