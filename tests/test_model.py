"""The youBot description: variants, published numbers, conventions, two independent parsers.

References: the published KUKA numbers (the copies in tests/data), yourdfpy (an
independent URDF parser and forward kinematics) and MuJoCo (an independent dynamics engine).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import youbot_model as ym
from conftest import DATA, random_configurations
from youbot_model.description import generate_urdf, shipped_variants, urdf_filename
from youbot_model.params import inertia_matrix, urdf_dir

SHARED = Path(__file__).resolve().parents[2] / "shared" / "reference"
VARIANTS = shipped_variants()
NV = {"fixed": 5, "yaw": 6, "planar": 8}


def _arm_joint_index(model, name):
    return model.joints[model.getJointId(name)].idx_q


# ----------------------------------------------------------------------------------- variants


@pytest.mark.parametrize("base", ym.BASES)
@pytest.mark.parametrize("params", ym.PARAM_SETS)
def test_every_variant_loads_with_expected_dimensions(base, params):
    for gripper in (True, False):
        robot = ym.load(base, params, gripper=gripper)
        assert (robot.model.nq, robot.model.nv) == (NV[base], NV[base])
        names = list(robot.model.names)[1:]
        assert names == [*ym.BASE_JOINTS[base], *ym.ARM_JOINTS]
        assert robot.variant.base == base and robot.variant.params == params
        assert robot.model.existFrame(ym.TOOL_FRAME)
        assert len(robot.visual_model.geometryObjects) > 0
    kept = ym.load(base, params, fingers=True)
    assert kept.model.nq == NV[base] + 2
    assert list(kept.model.names)[-2:] == list(ym.FINGER_JOINTS)


def test_frames_named_in_the_design_exist():
    model = ym.load(fingers=True).model
    for name in ["base_link", *(f"arm_link_{i}" for i in range(6)), "gripper_palm_link",
                 "gripper_finger_link_l", "gripper_finger_link_r", "gripper_tip"]:
        assert model.existFrame(name), name


def test_shipped_reference_copies_match_shared():
    if not SHARED.is_dir():
        pytest.skip(f"no shared/ folder beside the repo ({SHARED}); the copies in {DATA} are used")
    for name in ("youbot_kuka_params.json", "thesis_tables.json"):
        assert json.loads((SHARED / name).read_text()) == json.loads((DATA / name).read_text())


# ----------------------------------------------------------------------- published numbers


def test_joint_limits_efforts_and_friction_equal_the_reference(kuka_ref):
    model = ym.load().model
    urdf = yourdfpy.URDF.load(str(ym.urdf_path()), load_meshes=False, build_scene_graph=False)
    for j in kuka_ref["arm_joints"]:
        jid = model.getJointId(j["name"])
        i = model.joints[jid].idx_q
        assert model.lowerPositionLimit[i] == j["lower"]
        assert model.upperPositionLimit[i] == j["upper"]
        assert model.effortLimit[i] == j["effort"]
        assert model.velocityLimit[i] == j["velocity"]
        assert model.damping[i] == j["damping"]
        assert model.friction[i] == j["friction"]
        expected = pin.SE3(pin.rpy.rpyToMatrix(*j["origin_rpy"]), np.array(j["origin_xyz"]))
        assert np.allclose(urdf.joint_map[j["name"]].origin, expected.homogeneous, atol=1e-15)
        assert np.array_equal(urdf.joint_map[j["name"]].axis, j["axis"])
        if j["parent"] != "arm_link_0":  # Pinocchio folds the fixed mount into joint 1
            placement = model.jointPlacements[jid]
            assert np.allclose(placement.homogeneous, expected.homogeneous, atol=1e-15)


def test_arm_mount_equals_the_reference(kuka_ref):
    urdf = yourdfpy.URDF.load(str(ym.urdf_path()), load_meshes=False, build_scene_graph=False)
    origin = urdf.joint_map["arm_joint_0"].origin
    assert np.allclose(origin[:3, 3], kuka_ref["arm_mount_on_base_link"]["xyz"], atol=0)


def test_link_masses_and_inertias_equal_the_reference(kuka_ref):
    """Read back by yourdfpy from the generated URDF and by Pinocchio's model."""
    urdf = yourdfpy.URDF.load(
        str(ym.urdf_path(gripper=False)), load_meshes=False, build_scene_graph=False
    )
    model = ym.load(gripper=False).model
    links = [{"name": "arm_link_0", **kuka_ref["arm_link_0"]}, *kuka_ref["arm_links"]]
    for ref in links:
        inertial = urdf.link_map[ref["name"]].inertial
        assert inertial.mass == ref["mass"]
        assert np.array_equal(inertial.origin[:3, 3], ref["com"])
        assert np.array_equal(inertial.inertia, np.diag(ref["inertia_diag"]))
        if ref["name"] != "arm_link_0":  # arm_link_0 is welded to the universe in this variant
            body = model.inertias[model.getJointId(ref["name"].replace("link", "joint"))]
            assert body.mass == pytest.approx(ref["mass"], rel=1e-15)
            assert np.allclose(body.lever, ref["com"], atol=1e-15)
            assert np.allclose(body.inertia, np.diag(ref["inertia_diag"]), atol=1e-15)


def test_gripper_and_base_masses_equal_the_reference(kuka_ref):
    urdf = yourdfpy.URDF.load(str(ym.urdf_path("planar")), load_meshes=False,
                              build_scene_graph=False)
    g, b = kuka_ref["gripper"], kuka_ref["base"]
    assert urdf.link_map["gripper_palm_link"].inertial.mass == g["palm_mass"]
    assert urdf.link_map["gripper_finger_link_l"].inertial.mass == g["finger_mass"]
    assert urdf.link_map["base_link"].inertial.mass == b["base_link_mass"]
    assert urdf.link_map["plate_link"].inertial.mass == b["plate"]["mass"]
    assert urdf.link_map["wheel_fl_link"].inertial.mass == b["wheel_mass"]
    I_ref = b["base_link_inertia"]
    I = urdf.link_map["base_link"].inertial.inertia
    assert I[0, 0] == I_ref["ixx"] and I[0, 2] == I_ref["ixz"] and I[2, 2] == I_ref["izz"]
    for fj in g["finger_joints"]:
        j = urdf.joint_map[fj["name"]]
        assert j.type == fj["type"] and np.array_equal(j.axis, fj["axis"])
        assert (j.limit.lower, j.limit.upper) == (fj["lower"], fj["upper"])


def test_thesis_parameters_are_the_tables_converted_to_si(thesis_ref):
    p = ym.load_params("thesis")
    inertias = np.array(thesis_ref["table_3_3_inertia_kg_mm2"]["inertias"]) * 1e-6
    coms = np.array(thesis_ref["table_3_2_link_com_mm"]["coms"]) * 1e-3
    model = ym.load(params="thesis", gripper=False).model
    data = model.createData()
    pin.forwardKinematics(model, data, ym.pose("candle", model))
    platform = data.oMi[0].translation + np.array([0.0, 0.0, 0.0815])  # base_link: the platform frame
    for i in range(5):
        link = p["links"][f"arm_link_{i + 1}"]
        assert np.allclose(np.diag(inertia_matrix(link["inertia"])), inertias[i], atol=1e-18)
        # Table 3-2 gives the COM in the platform frame at the candle pose: compare it there
        jid = model.getJointId(f"arm_joint_{i + 1}")
        com = data.oMi[jid].act(model.inertias[jid].lever) - platform
        assert np.allclose(com, coms[i], atol=1e-12), i


# --------------------------------------------------------------------- the candle pose


@pytest.mark.parametrize("params", ym.PARAM_SETS)
def test_candle_pose_is_straight_up(params, kuka_ref):
    model = ym.load(params=params).model
    data = model.createData()
    pin.framesForwardKinematics(model, data, ym.pose("candle", model))
    frame = {n: data.oMf[model.getFrameId(n)] for n in
             [*(f"arm_link_{i}" for i in range(6)), "gripper_tip"]}
    for name, M in frame.items():
        assert np.allclose(M.rotation[:, 2], [0, 0, 1], atol=1e-12), name
    # horizontal distance of arm_link_5 and the tool from joint 2's axis (a line along y)
    j2 = data.oMi[model.getJointId("arm_joint_2")]
    axis = j2.rotation[:, 1]
    for name in ("arm_link_5", "gripper_tip"):
        d = frame[name].translation - j2.translation
        d_perp = d - axis * (axis @ d)
        horizontal = math.hypot(d_perp[0], d_perp[1])
        assert horizontal <= 0.002 + 1e-12, (name, horizontal)
    # heights: sum of the link offsets along z
    joints = kuka_ref["arm_joints"]
    p = ym.load_params(params)
    z2 = 0.0815 + p["arm_mount"]["xyz"][2] + joints[0]["origin_xyz"][2] + joints[1]["origin_xyz"][2]
    z5 = z2 + sum(j["origin_xyz"][2] for j in joints[2:])
    assert frame["arm_link_5"].translation[2] == pytest.approx(z5, abs=1e-12)
    assert frame["gripper_tip"].translation[2] == pytest.approx(
        z5 + p["gripper"]["tip_xyz"][2], abs=1e-12
    )


def test_thesis_candle_faces_the_platform_x_axis_and_kuka_one_degree_off():
    for params, yaw_deg in (("thesis", 0.0), ("kuka", 1.0)):
        model = ym.load(params=params).model
        data = model.createData()
        pin.forwardKinematics(model, data, ym.pose("candle", model))
        R = data.oMi[model.getJointId("arm_joint_5")].rotation
        assert math.degrees(math.atan2(R[1, 0], R[0, 0])) == pytest.approx(yaw_deg, abs=1e-9)


# ------------------------------------------------------------------------- conventions


def test_thesis_convention_round_trip_and_zero_at_candle():
    rng = np.random.default_rng(1)
    q = rng.uniform(-3, 3, size=(50, 5))
    assert np.allclose(ym.to_thesis(ym.from_thesis(q)), q, atol=1e-15)
    assert np.allclose(ym.from_thesis(ym.to_thesis(q)), q, atol=1e-15)
    assert np.array_equal(ym.to_thesis(ym.POSES["candle"]), np.zeros(5))


def test_thesis_convention_matches_the_hardware_listing():
    """The C++ listing shifts q2 - 65°, q3 + 146°, q4 - 102.5° (same sign on joints 2-4)."""
    q = np.radians([100.0, 80.0, -100.0, 120.0, 90.0])
    theta = ym.to_thesis(q)
    assert np.allclose(theta[1:4], q[1:4] + np.radians([-65.0, 146.0, -102.5]), atol=1e-15)


def test_thesis_axes_are_those_of_table_3_1():
    """Positive θ1 turns the arm about +z, positive θ2 tips it towards +x (rotation about +y)."""
    model = ym.load(params="thesis").model
    data = model.createData()
    fid = model.getFrameId("gripper_tip")

    def tip(theta):
        q = ym.from_thesis(theta)
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[fid].translation.copy()

    theta = np.array([0.0, 0.3, 0.0, 0.0, 0.0])
    assert tip(theta)[0] > tip(np.zeros(5))[0] + 0.1   # leaning forward along +x
    theta = np.array([0.2, 0.3, 0.0, 0.0, 0.0])
    assert tip(theta)[1] > 0.03                          # turned towards +y


def test_poses_are_inside_the_joint_limits_and_capture_start_points_down():
    model = ym.load().model
    data = model.createData()
    for name in ym.POSES:
        q = ym.pose(name, model)
        assert np.all(q >= model.lowerPositionLimit) and np.all(q <= model.upperPositionLimit), name
    pin.framesForwardKinematics(model, data, ym.pose("capture_start", model))
    tip = data.oMf[model.getFrameId("gripper_tip")]
    assert np.allclose(tip.rotation[:, 2], [0, 0, -1], atol=1e-9)
    assert np.allclose(tip.translation, [0.317, 0.25, 0.0815 - 0.04], atol=1e-9)
    assert tip.translation[1] > 0.36 / 2  # beside the platform, outside its 0.36 m width


def test_pose_rejects_unknown_names():
    with pytest.raises(ym.UnknownNameError, match="candle"):
        ym.pose("kandle")


def test_convention_rejects_wrong_shapes():
    with pytest.raises(ym.ShapeError, match="5 arm angles"):
        ym.to_thesis(np.zeros(4))


# ------------------------------------------------------ two independent parsers / engines


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: urdf_filename(*v))
def test_yourdfpy_forward_kinematics_agrees_with_pinocchio(variant):
    base, params, gripper = variant
    path = ym.urdf_path(base, params, gripper)
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    robot = ym.load(base, params, gripper, fingers=gripper)
    model, data = robot.model, robot.data
    assert urdf.actuated_joint_names == list(model.names)[1:]
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    worst = 0.0
    for q in random_configurations(model, 100, seed=2):
        urdf.update_cfg(q)
        pin.framesForwardKinematics(model, data, q)
        for name in links:
            T = urdf.get_transform(name, "base_footprint")
            worst = max(worst, np.abs(T - data.oMf[model.getFrameId(name)].homogeneous).max())
    assert worst <= 1e-12


def _mujoco_model(path):
    mujoco = pytest.importorskip("mujoco")
    mj = mujoco.MjModel.from_xml_path(str(path))
    mj.dof_damping[:] = 0.0        # no friction: compare the rigid-body dynamics
    mj.dof_frictionloss[:] = 0.0
    mj.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT  # no limits, no contacts
    return mujoco, mj


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: urdf_filename(*v))
def test_mujoco_inverse_dynamics_and_mass_matrix_agree_with_pinocchio(variant):
    base, params, gripper = variant
    mujoco, mj = _mujoco_model(ym.urdf_path(base, params, gripper))
    md = mujoco.MjData(mj)
    robot = ym.load(base, params, gripper, fingers=gripper)
    model, data = robot.model, robot.data
    assert [mj.joint(i).name for i in range(mj.njnt)] == list(model.names)[1:]
    assert np.allclose(mj.opt.gravity, model.gravity.linear, atol=0)
    rng = np.random.default_rng(3)
    worst_tau = worst_M = 0.0
    M_mj = np.zeros((mj.nv, mj.nv))
    for q in random_configurations(model, 50, seed=4):
        v, a = rng.uniform(-2, 2, (2, model.nv))
        md.qpos[:], md.qvel[:], md.qacc[:] = q, v, a
        mujoco.mj_inverse(mj, md)
        worst_tau = max(worst_tau, np.abs(md.qfrc_inverse - pin.rnea(model, data, q, v, a)).max())
        mujoco.mj_fullM(mj, M_mj, md.qM) if hasattr(md, "qM") else mujoco.mj_fullM(mj, md, M_mj)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        worst_M = max(worst_M, np.abs(M_mj - M).max())
    assert worst_tau <= 1e-9 and worst_M <= 1e-9, (worst_tau, worst_M)


# --------------------------------------------------------------------- generated files


def test_generated_urdfs_are_up_to_date():
    stale = [
        urdf_filename(*v) for v in VARIANTS
        if (urdf_dir() / "generated" / urdf_filename(*v)).read_text() != generate_urdf(*v)
    ]
    assert not stale, f"run `make urdf`: stale {stale}"


def test_every_file_the_package_references_exists():
    root = urdf_dir()
    assert (root / "youbot.urdf.xacro").is_file()
    for name in ym.PARAM_SETS:
        assert (root / "params" / f"{name}.yaml").is_file()
    for v in VARIANTS:
        assert ym.urdf_path(*v).is_file()


def test_example_robot_data_folder_is_found_offline():
    robots = ym.example_robots_dir()
    assert (robots / "ur_description" / "urdf" / "ur5_robot.urdf").is_file()
    assert ym.load_example_robot("ur5").model.nq == 6
    assert ym.load_example_robot("panda").model.nq == 7
