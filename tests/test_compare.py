"""Whether two models describe the same robot (youbot_model.compare): each kind of kinematic
difference is found and named (joint, what, both values); inertial differences are not; the
tolerances are those stated."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from youbot_model.compare import ANGLE_TOLERANCE, PLACEMENT_TOLERANCE, check_same_robot, kinematic_difference


@pytest.fixture(scope="module")
def yaw():
    return ym.load("yaw").model


def _moved(model, name, translation=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0)):
    out = model.copy()
    j = out.getJointId(name)
    M = out.jointPlacements[j].copy()
    M.translation = M.translation + np.asarray(translation)
    M.rotation = M.rotation @ pin.exp3(np.asarray(rotation, dtype=float))
    out.jointPlacements[j] = M
    return out


def _tilted(model, name, axis):
    out = model.copy()
    j = out.getJointId(name)
    old = out.joints[j]
    new = pin.JointModelRevoluteUnaligned(np.asarray(axis, dtype=float) / np.linalg.norm(axis))
    new.setIndexes(old.id, old.idx_q, old.idx_v)
    out.joints[j] = pin.JointModel(new)
    return out


def test_the_same_robot_with_other_inertias_passes(yaw):
    arm = ym.load().model
    for other in (yaw, yaw.copy(), ym.perturbed_model(yaw, 0.9, 7), ym.load("yaw", gripper=False).model,
                  ym.load("yaw")):  # fmt: skip
        assert kinematic_difference(yaw, other) is None
        check_same_robot(yaw, other)
    planar = ym.with_planar_base(arm)
    assert kinematic_difference(planar, ym.with_planar_base(ym.perturbed_model(arm, 0.5, 1))) is None
    assert kinematic_difference(ym.load(), pin.RobotWrapper(ym.perturbed_model(arm, 0.5, 2))) is None


def test_another_robot_of_the_same_joint_count_is_named_at_its_first_joint(yaw):
    ur5 = ym.load_robot("ur5").model
    assert ur5.nv == yaw.nv
    assert kinematic_difference(yaw, ur5) == "joint 0: name 'base_yaw' vs 'shoulder_pan_joint'"
    with pytest.raises(ym.RobotMismatchError, match="believed: describes another robot than the truth: "
                                                    "joint 0: name 'base_yaw' vs 'shoulder_pan_joint'"):
        check_same_robot(yaw, ur5, "believed", "the truth")
    assert issubclass(ym.RobotMismatchError, ym.OptionError)
    assert kinematic_difference(yaw, ym.load().model) == "6 joints vs 5"


def test_each_kinematic_difference_is_found_with_both_values(yaw):
    d = kinematic_difference(yaw, _moved(yaw, "arm_joint_3", translation=(0.0, 0.0, 1e-3)))
    assert d == ("joint 3 ('arm_joint_3'): placement translation [0.    0.    0.155] m vs "
                 "[0.    0.    0.156] m (tolerance 1e-06 m)")  # fmt: skip
    d = kinematic_difference(yaw, _moved(yaw, "arm_joint_2", rotation=(0.0, 0.0, 1e-3)))
    assert d is not None and d.startswith("joint 2 ('arm_joint_2'): placement rotation [")
    d = kinematic_difference(yaw, _tilted(yaw, "arm_joint_1", (0.0, 1e-3, -1.0)))
    assert d == ("joint 1 ('arm_joint_1'): axis [ 0.  0. -1.] vs [ 0.         0.001     -0.9999995] "
                 "(tolerance 1e-06 rad)")
    flipped = _tilted(yaw, "arm_joint_5", (0.0, 0.0, 1.0))  # the same line, the other sense: another robot
    assert kinematic_difference(yaw, flipped).startswith("joint 5 ('arm_joint_5'): axis")
    reparented = yaw.copy()
    reparented.parents[3] = 1
    d = kinematic_difference(yaw, reparented)
    assert d == "joint 2 ('arm_joint_2'): parent 'arm_joint_1' vs 'base_yaw'"
    continuous = ym.load_robot("double_pendulum_continuous").model
    assert kinematic_difference(ym.load_robot("double_pendulum_simple").model, continuous).startswith(
        "joint 0 ('joint1'): type JointModelR")  # fmt: skip


def test_the_tolerances_are_the_stated_ones(yaw):
    assert PLACEMENT_TOLERANCE == 1e-6 and ANGLE_TOLERANCE == 1e-6
    assert kinematic_difference(yaw, _moved(yaw, "arm_joint_4", translation=(0.0, 0.9e-6, 0.0))) is None
    assert kinematic_difference(yaw, _moved(yaw, "arm_joint_4", translation=(0.0, 1.1e-6, 0.0))) is not None
    assert kinematic_difference(yaw, _moved(yaw, "arm_joint_4", rotation=(0.9e-6, 0.0, 0.0))) is None
    assert kinematic_difference(yaw, _moved(yaw, "arm_joint_4", rotation=(1.1e-6, 0.0, 0.0))) is not None
    assert kinematic_difference(yaw, _tilted(yaw, "arm_joint_1", (0.0, 0.9e-6, -1.0))) is None
    assert kinematic_difference(yaw, _tilted(yaw, "arm_joint_1", (0.0, 1.1e-6, -1.0))) is not None
    loose = _moved(yaw, "arm_joint_4", translation=(0.0, 1e-3, 0.0))
    assert kinematic_difference(yaw, loose, placement_tolerance=2e-3) is None


def test_anything_but_a_model_is_refused(yaw):
    with pytest.raises(ym.OptionError, match=r"other must be a pinocchio\.Model"):
        kinematic_difference(yaw, "ur5")
