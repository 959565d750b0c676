"""The thesis' Table 3-1 and its gravity basis (eqs. 65-67), reproduced from our model."""

from __future__ import annotations

import numpy as np
import pytest

import youbot_model as ym
from youbot_model import poe
from youbot_model import validate as val


def _thesis_twists(robot) -> tuple[np.ndarray, np.ndarray]:
    """Twists at the candle pose in the platform frame (base_link), thesis signs, millimetres."""
    model = robot.model
    pm = poe.extract(model, "gripper_tip", q_ref=ym.pose("candle", model), base_frame="base_link")
    signs = np.ones(model.nv)
    for i, name in enumerate(ym.ARM_JOINTS):
        signs[model.joints[model.getJointId(name)].idx_v] = ym.THESIS_SIGNS[i]
    xi = pm.twists * signs  # θ = s (q − q_candle)  =>  thesis twist = s ξ
    revolute = np.linalg.norm(xi[3:], axis=0) > 0.5  # v = −ω × q is a length only for these
    xi_mm = xi.copy()
    xi_mm[:3, revolute] *= 1e3
    return xi_mm, pm.g_st0


def test_table_3_1_is_reproduced_column_by_column(thesis_ref):
    xi_mm, g_st0 = _thesis_twists(ym.load("planar", "thesis"))
    table = np.array(thesis_ref["table_3_1_twists_mm"]["xi"]).T  # rows of the JSON are columns
    assert table.shape == xi_mm.shape == (6, 8)
    for j in range(8):
        assert np.allclose(xi_mm[:, j], table[:, j], atol=1e-9), (j, xi_mm[:, j], table[:, j])
    tool = np.array(thesis_ref["table_3_1_twists_mm"]["tool_at_zero_mm"])
    assert np.allclose(g_st0[:3, 3] * 1e3, tool, atol=1e-9)
    assert np.allclose(g_st0[:3, :3], np.eye(3), atol=1e-15)


def test_kuka_numbers_are_close_to_table_3_1_but_not_equal(thesis_ref):
    """Same axis directions to within the KUKA mount's 1° turn; the axis points differ: joint 1 at
    167 mm fore (the thesis: 160 mm) and the pitch axes 106 mm lower above base_link than above
    the thesis' platform origin."""
    xi_mm, _ = _thesis_twists(ym.load("planar", "kuka"))
    table = np.array(thesis_ref["table_3_1_twists_mm"]["xi"]).T
    assert np.allclose(xi_mm[3:], table[3:], atol=np.radians(1.0) + 1e-9)
    assert 1.0 < np.abs(xi_mm[:3] - table[:3]).max() < 120.0


@pytest.mark.parametrize("base", ["fixed", "yaw", "planar"])
def test_pitch_gravity_lies_exactly_in_the_span_of_eq_65(base):
    fit = val.gravity_coefficients(ym.load(base, "thesis").model, n_samples=80, seed=3)
    assert fit.residual < 1e-12
    assert fit.other_joints < 1e-12  # no gravity on the vertical axes (eq. 66's zero rows)
    # the structure of eq. 66: joint 4 sees only the first term, joint 3 the first two
    assert abs(fit.W[2, 1]) < 1e-12 and abs(fit.W[2, 2]) < 1e-12 and abs(fit.W[1, 2]) < 1e-12
    # downstream terms are shared: eq. 66 repeats the same coefficient down the column
    assert fit.W[0, 0] == pytest.approx(fit.W[2, 0], abs=1e-12)
    assert fit.W[0, 1] == pytest.approx(fit.W[1, 1], abs=1e-12)
    assert np.all(fit.W[0] < 0)  # holding the arm against gravity: same signs as eq. 66


def test_gravity_coefficients_equal_mass_times_lever():
    """Independent check of the fitted coefficient of sin(θ2+θ3+θ4): g·Σ m·(COM height above
    joint 4's axis at the candle pose), summed over the bodies beyond joint 4."""
    robot = ym.load("fixed", "thesis")
    model = robot.model
    fit = val.gravity_coefficients(model, seed=1)
    data = model.createData()
    import pinocchio as pin

    pin.forwardKinematics(model, data, ym.pose("candle", model))
    j4 = model.getJointId("arm_joint_4")
    axis_z = data.oMi[j4].translation[2]
    moment = 0.0
    for jid in (j4, model.getJointId("arm_joint_5")):
        com = data.oMi[jid].act(model.inertias[jid].lever)
        moment += model.inertias[jid].mass * (com[2] - axis_z)
    assert fit.W[2, 0] == pytest.approx(-9.81 * moment, rel=1e-12)


def test_kuka_gravity_is_not_exactly_in_the_span_of_eq_65():
    """KUKA's centres of mass are off the arm plane's axis line, so cosine terms appear."""
    fit = val.gravity_coefficients(ym.load("fixed", "kuka").model, seed=2)
    assert fit.residual > 1e-3
