"""Any serial robot: ``load_robot`` by name or URDF, the default tool frames, ``with_planar_base``,
and the commands and scenarios that run on another arm than the youBot.

The references are independent of the code under test: Pinocchio's own ``buildModelFromUrdf`` of
the same file (and its ``buildReducedModel`` for locked joints), the file system's list of
example-robot-data URDFs, forward kinematics composed by hand.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.apps.cli import main
from control.core.adaptive import AdaptiveController
from control.core.guidance import JacobianGuidance
from control.core.observer import ObserverRun, tool_force
from control.core.trajectories import Excitation
from control.experiments.scenarios import ANY_ARM, run_scenario
from control.sim.hand import HandOnPlant, HandPath, VirtualHand
from control.sim.plants import KINDS, MuJoCoPlant, PinocchioPlant, make_plant
from control.sim.simulation import SimConfig, simulate
from youbot_model import OptionError, UnknownNameError

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ym.example_robots_dir()
#: name -> (URDF below the robots folder, joints locked by default), written out independently
FILES = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", ()),
    "panda": ("panda_description/urdf/panda.urdf", ("panda_finger_joint1", "panda_finger_joint2")),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", ()),
    "so100": ("so_arm_description/urdf/so100.urdf", ()),
    "double_pendulum_continuous": ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", ()),
}


def _reference(name: str) -> pin.Model:
    """Pinocchio's own model of the robot's URDF, its default joints locked at zero."""
    rel, lock = FILES[name]
    model = pin.buildModelFromUrdf(str(ROBOTS / rel))
    if lock:
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in lock], pin.neutral(model))
    return model


def _random_q(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    lo = np.maximum(model.lowerPositionLimit, -3.0)
    hi = np.minimum(model.upperPositionLimit, 3.0)
    if model.nq != model.nv:
        return pin.randomConfiguration(model)
    return rng.uniform(lo, hi)


def _fk(model: pin.Model, q: np.ndarray, frame: str) -> np.ndarray:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(frame)].homogeneous


# ------------------------------------------------------------------------------ load_robot


@pytest.mark.parametrize("name", sorted(FILES))
def test_load_robot_by_name_is_pinocchios_model_of_the_same_file(name):
    robot = ym.load_robot(name)
    ref = _reference(name)
    model = robot.model
    assert robot.urdf == ROBOTS / FILES[name][0] and robot.robot_name == name
    assert (model.nq, model.nv) == (ref.nq, ref.nv)
    assert list(model.names) == list(ref.names)
    assert [f.name for f in model.frames] == [f.name for f in ref.frames]
    rng = np.random.default_rng(1)
    d, dr = model.createData(), ref.createData()
    for _ in range(3):
        q, v = _random_q(ref, rng), rng.normal(size=ref.nv)
        np.testing.assert_allclose(pin.crba(model, d, q), pin.crba(ref, dr, q), atol=1e-12)
        np.testing.assert_allclose(pin.rnea(model, d, q, v, v), pin.rnea(ref, dr, q, v, v), atol=1e-10)
    # the default tool frame: the model's last frame (none of them has gripper_tip)
    assert robot.tool_frame == ref.frames[len(ref.frames) - 1].name == ym.tool_frame(model)


def test_the_name_table_is_every_urdf_of_the_robots_folder():
    names = set(ym.robot_names())
    stems = {p.stem for p in ROBOTS.glob("*_description/urdf/*.urdf")}
    assert stems and stems <= names and "youbot" in names and set(FILES) <= names
    assert ym.robot_names()[0] == "youbot"
    table = ym.example_robots()
    for name, (rel, lock) in FILES.items():
        assert table[name].urdf == ROBOTS / rel and table[name].lock == lock
    assert table["ur10"].urdf.name == "ur10_robot.urdf"  # a "_robot" stem is known without it too


def test_youbot_by_name_is_the_youbot():
    robot, ref = ym.load_robot("youbot"), ym.load()
    assert robot.variant == ref.variant and robot.tool_frame == ref.tool_frame == ym.TOOL_FRAME
    assert list(robot.model.names) == list(ref.model.names)
    q = ym.pose("candle", ref.model)
    np.testing.assert_array_equal(_fk(robot.model, q, ym.TOOL_FRAME), _fk(ref.model, q, ym.TOOL_FRAME))
    locked = ym.load_robot("youbot", lock=("arm_joint_5",))
    assert locked.model.nv == 4 and not locked.model.existJointName("arm_joint_5")


def test_lock_adds_to_the_default_locked_joints():
    robot = ym.load_robot("ur5", lock=("wrist_3_joint",))
    full = pin.buildModelFromUrdf(str(ROBOTS / FILES["ur5"][0]))
    ref = pin.buildReducedModel(full, [full.getJointId("wrist_3_joint")], pin.neutral(full))
    assert list(robot.model.names) == list(ref.names) and robot.model.nv == 5
    panda = ym.load_robot("panda", lock=("panda_joint7",))
    assert panda.model.nv == 6  # the fingers stay locked


def _stl(path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROBOTS / "ur_description" / "meshes" / "ur5" / "collision" / "base.stl", path)


URDF = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="link1">
    <inertial><mass value="1.0"/><origin xyz="0 0 0.1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial>
    <visual><geometry><mesh filename="package://mypkg/meshes/part.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://mypkg/meshes/part.stl"/></geometry></collision>
  </link>
  <link name="flange"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link1"/><child link="flange"/><origin xyz="0 0 0.2"/>
  </joint>
</robot>
"""


def test_a_urdf_with_package_meshes(tmp_path):
    path = tmp_path / "urdf" / "arm.urdf"
    path.parent.mkdir()
    path.write_text(URDF)
    # dynamics only: the mesh is never read, so its absence does not matter
    robot = ym.load_robot(path)
    ref = pin.buildModelFromUrdf(str(path))
    assert list(robot.model.names) == list(ref.names) and robot.tool_frame == "flange"
    assert robot.visual_model.ngeoms == 0 and robot.robot_name == "arm"
    with pytest.raises(ym.DescriptionError):  # with the geometry the mesh must be found
        ym.load_robot(path, geometry=True)
    _stl(tmp_path / "pkgs" / "mypkg" / "meshes" / "part.stl")
    robot = ym.load_robot(str(path), package_dirs=[tmp_path / "pkgs"], geometry=True)
    meshes = {Path(g.meshPath).resolve() for g in robot.visual_model.geometryObjects}
    assert meshes == {(tmp_path / "pkgs" / "mypkg" / "meshes" / "part.stl").resolve()}
    assert robot.collision_model.ngeoms == 1


def test_example_robot_data_meshes_are_found_for_a_copied_urdf(tmp_path):
    """``package://example-robot-data/...`` resolves against the installed share folder."""
    path = tmp_path / "ur5.urdf"
    shutil.copy(ROBOTS / FILES["ur5"][0], path)
    robot = ym.load_robot(path, geometry=True)
    assert robot.visual_model.ngeoms > 0
    for g in robot.visual_model.geometryObjects:
        assert Path(g.meshPath).is_file() and Path(g.meshPath).resolve().is_relative_to(ROBOTS.resolve())


def test_unknown_names_and_frames_list_the_valid_ones():
    with pytest.raises(UnknownNameError) as exc:
        ym.load_robot("no_such_robot")
    assert exc.value.valid == ym.robot_names() and "ur5" in str(exc.value) and "youbot" in exc.value.valid
    frames = [f.name for f in _reference("ur5").frames]
    with pytest.raises(UnknownNameError) as exc:
        ym.load_robot("ur5", tool="nose")
    assert list(exc.value.valid) == frames and exc.value.kind == "frame" and "tool0" in str(exc.value)
    model = ym.load_robot("ur5").model
    for make in (lambda: ym.tool_frame(model, "nose"), lambda: PinocchioPlant(model, tool_frame="nose"),
                 lambda: MuJoCoPlant(ym.load_robot("ur5"), tool_frame="nose"),
                 lambda: JacobianGuidance(model, "nose"),
                 lambda: tool_force(model, np.zeros(6), np.zeros(6), "nose")):  # fmt: skip
        with pytest.raises(UnknownNameError) as exc:
            make()
        assert list(exc.value.valid) == frames
    with pytest.raises(UnknownNameError):
        ym.load_robot("ur5", lock=("no_such_joint",))
    with pytest.raises(ym.DescriptionError):
        ym.load_robot(Path("/no/such/arm.urdf"))


# ------------------------------------------------------------------------------ tool frames


def test_default_tool_frames():
    youbot = ym.load()
    assert ym.tool_frame(youbot) == ym.tool_frame(youbot.model) == ym.TOOL_FRAME == youbot.tool_frame
    ur5 = ym.load_robot("ur5")
    last = _reference("ur5").frames[len(_reference("ur5").frames) - 1].name
    assert last == "tool0" and ym.tool_frame(ur5.model) == last
    assert ym.tool_frame(ur5, "wrist_3_link") == "wrist_3_link"
    for kind in KINDS:
        assert make_plant(kind, ur5).tool_frame == last
        assert make_plant(kind, youbot).tool_frame == ym.TOOL_FRAME
    assert JacobianGuidance(ur5).tool_frame == last and JacobianGuidance(youbot).tool_frame == ym.TOOL_FRAME
    ctrl = AdaptiveController(ur5.model)
    assert ObserverRun(ctrl, ur5.model, (), 1e-3).frame == last
    q, f = np.full(6, 0.3), np.array([1.0, -2.0, 3.0])
    data = ur5.model.createData()
    J = pin.computeFrameJacobian(ur5.model, data, q, ur5.model.getFrameId(last), pin.LOCAL_WORLD_ALIGNED)[:3]
    np.testing.assert_allclose(tool_force(ur5, q, J.T @ f), f, atol=1e-9)
    hand = VirtualHand(HandPath([0.0], [[0.5, 0.0, 0.5]]), stiffness=100.0, damping=10.0)
    assert HandOnPlant(PinocchioPlant(ur5), hand).frame == last
    with pytest.raises(OptionError):  # the hand must act at the plant's tool
        HandOnPlant(PinocchioPlant(ur5), hand, frame="wrist_3_link")
    # the wrapper's attribute is the default of everything built from the wrapper
    custom = ym.load_robot("ur5", tool="wrist_3_link")
    assert custom.tool_frame == ym.tool_frame(custom) == "wrist_3_link"
    assert PinocchioPlant(custom).tool_frame == "wrist_3_link" == JacobianGuidance(custom).tool_frame
    plant = PinocchioPlant(custom)
    plant.add_payload(0.5)
    assert plant.payload[0] == "wrist_3_link"
    np.testing.assert_allclose(plant.tool_pose(), _fk(custom.model, plant.q, "wrist_3_link"), atol=1e-12)


# ------------------------------------------------------------------------------ simulation


@pytest.mark.parametrize("kind", KINDS)
def test_a_joint_space_run_on_the_ur5(kind):
    """The UR5 (no ``gripper_tip``) through ``simulate`` on both plants: it runs, the torques are
    finite, and the logged tool poses are the FK of ``tool0`` at the logged q and q_d."""
    robot = ym.load_robot("ur5")
    m = robot.model
    ref = Excitation(np.zeros(6), m.lowerPositionLimit, m.upperPositionLimit, vmax=0.5, amax=1.0, period=10.0,
                     harmonics=3, seed=0, margin=0.1, fade=0.5)  # fmt: skip
    res = simulate(make_plant(kind, robot), AdaptiveController(robot, period=1e-3), ref,
                   SimConfig(duration=0.3, progress=False))  # fmt: skip
    log = res.log
    assert np.isfinite(log["tau"]).all() and res.metrics["non_finite_torques"] == 0
    assert res.metrics["stable"] and res.metrics["final_joint_error_rad"] < 1e-2
    for i in (0, len(log["t"]) // 2, len(log["t"]) - 1):
        T = _fk(m, log["q"][i], "tool0")
        Td = _fk(m, log["q_d"][i], "tool0")
        np.testing.assert_allclose(log["tool_pos"][i], T[:3, 3], atol=1e-9)
        np.testing.assert_allclose(log["tool_rot"][i], T[:3, :3], atol=1e-9)
        np.testing.assert_allclose(log["tool_pos_d"][i], Td[:3, 3], atol=1e-12)


def test_mujoco_welds_the_locked_joints_of_another_robot():
    """The panda's fingers (one a mimic of the other) are locked in Pinocchio and welded in MuJoCo;
    the plant's own check compares MuJoCo's M and g with Pinocchio's at construction."""
    panda = ym.load_robot("panda")
    plant = MuJoCoPlant(panda)
    assert plant.nv == 7 and plant.joint_names == tuple(panda.model.names[1:])
    plant.step(np.zeros(7), 1e-3)
    np.testing.assert_allclose(plant.tool_pose()[:3, 3], _fk(panda.model, plant.q, "panda_hand_tcp")[:3, 3],
                               atol=1e-6)  # fmt: skip


def test_scenarios_on_another_arm():
    res = run_scenario("hold", robot="ur5", duration=0.3, progress=False)
    mt = res.metrics
    assert mt["robot"] == "ur5" and mt["tool_frame"] == "tool0" and "base" not in mt
    assert res.log["q"].shape[1] == 6 and np.isfinite(res.log["tau"]).all()
    assert set(ANY_ARM) == {"frantic", "hold"}
    with pytest.raises(OptionError, match="youBot only"):
        run_scenario("circle90", robot="ur5")
    with pytest.raises(OptionError, match="youBot only"):
        run_scenario("kinematic-circle", robot="panda")
    # continuous joints run (tests/test_continuous.py); this URDF has no effort limits: refused, named
    with pytest.raises(OptionError, match="effort_limit: expected positive limits"):
        run_scenario("frantic", robot="double_pendulum_continuous", duration=0.1, progress=False)
    # "youbot" is the youBot's own run, number for number
    a = run_scenario("frantic", duration=0.1, progress=False).metrics
    b = run_scenario("frantic", robot="youbot", duration=0.1, progress=False).metrics
    a.pop("wall_time_s"), b.pop("wall_time_s"), a.pop("realtime_factor"), b.pop("realtime_factor")
    assert a == b


# ------------------------------------------------------------------------------ commands


def test_simulate_frantic_on_the_ur5_command():
    run = subprocess.run([sys.executable, "-m", "control.apps", "simulate", "frantic", "--robot", "ur5",
                          "--duration", "1"], capture_output=True, text=True, cwd=ROOT)  # fmt: skip
    assert run.returncode in (0, 1), run.stderr
    assert "Traceback" not in run.stderr and "final_joint_error_rad" in run.stdout
    assert "tool0" in run.stdout


@pytest.mark.parametrize("argv, message", [
    (["simulate", "circle90", "--robot", "ur5"], "youBot only"),
    (["simulate", "frantic", "--robot", "nope"], "unknown robot 'nope'"),
    (["simulate", "frantic", "--robot", "ur5", "--tool", "nose"], "unknown frame 'nose'"),
    (["info", "--robot", "ur5", "--tool", "nose"], "unknown frame 'nose'"),
    (["validate", "--robot", "nope"], "unknown robot 'nope'"),
    (["bench", "--quick", "--robot", "ur5", "--base", "fixed"], "--base"),
])  # fmt: skip
def test_robot_options_refuse_with_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and err.startswith(f"youbot {argv[0]}: error:")


def test_simulate_writes_another_arms_log(tmp_path, capsys):
    status = main(["simulate", "frantic", "--robot", "xarm7", "--duration", "0.2", "--out", str(tmp_path)])
    assert status in (0, 1)
    with np.load(tmp_path / "log.npz") as log:
        assert list(log["joint_names"]) == list(_reference("xarm7").names)[1:]
        assert str(log["robot"]) == "xarm7"
    assert json.loads((tmp_path / "result.json").read_text())["tool_frame"] == "link_eef"


def test_validate_panda(capsys):
    assert main(["validate", "--robot", "panda", "--states", "5"]) == 0
    out = capsys.readouterr().out
    assert "panda: nq=7, tool frame panda_hand_tcp" in out and "all checks passed" in out
    assert "eq. 66" not in out  # the youBot's gravity fit is not printed for another arm


def test_info_and_bench_on_another_arm(capsys):
    assert main(["info", "--robot", "ur5"]) == 0
    out = capsys.readouterr().out
    ref = _reference("ur5")
    assert out.startswith("ur5: nq=6, nv=6") and "tool frame tool0" in out
    assert all(name in out for name in list(ref.names)[1:])
    from control.experiments import bench

    res = bench.run(quick=True, repeat=5, sim_duration=0.05, robot="ur5")
    assert list(res["models"]) == ["ur5"] and res["models"]["ur5"]["nv"] == 6 and res["tool_frame"] == "tool0"
    assert res["control_step_us_median"] > 0 and res["simulation"]["pinocchio"]["stable"]
    assert "ur5 (6 joints, tool tool0)" in bench.report(res)


# ------------------------------------------------------------------------------ planar base


def test_with_planar_base_on_the_ur5_has_the_youbots_base_structure():
    ur5 = ym.load_robot("ur5")
    mobile = ym.with_planar_base(ur5)
    planar = ym.load("planar").model
    m = mobile.model
    assert (ur5.model.nv, m.nv, m.nq) == (6, 9, 9) and mobile.tool_frame == "tool0"
    assert list(m.names)[1:4] == list(planar.names)[1:4] == ["base_x", "base_y", "base_yaw"]
    assert list(m.names)[4:] == list(ur5.model.names)[1:]
    for j in (1, 2, 3):
        assert m.joints[j].shortname() == planar.joints[j].shortname()
        assert m.parents[j] == planar.parents[j] == j - 1
        for field in ("lowerPositionLimit", "upperPositionLimit", "effortLimit", "velocityLimit"):
            assert getattr(m, field)[j - 1] == getattr(planar, field)[j - 1]
    for j in (1, 2):  # the intermediate bodies: the youBot URDF's tiny inertias
        assert m.inertias[j].mass == planar.inertias[j].mass == 0.001
        np.testing.assert_array_equal(m.inertias[j].inertia, planar.inertias[j].inertia)
    assert m.inertias[3].mass == pytest.approx(ur5.model.inertias[0].mass)  # the world-fixed base link
    assert m.parents[4] == 3 and all(m.existFrame(f) for f in ("base_x_link", "base_y_link", "base_yaw_link"))
    assert mobile.visual_model.ngeoms == ur5.visual_model.ngeoms
    # dynamics: the arm block at a base at rest is the UR5's; the tool pose is the base's motion
    # composed with the UR5's own forward kinematics
    rng = np.random.default_rng(3)
    for _ in range(3):
        qa = rng.uniform(-2, 2, 6)
        x, y, yaw = rng.uniform(-1, 1, 3)
        q = np.concatenate([[x, y, yaw], qa])
        M = pin.crba(m, m.createData(), q)
        M_arm = pin.crba(ur5.model, ur5.model.createData(), qa)
        np.testing.assert_allclose(M[3:, 3:], M_arm, atol=1e-10)
        g = pin.computeGeneralizedGravity(m, m.createData(), q)
        g_arm = pin.computeGeneralizedGravity(ur5.model, ur5.model.createData(), qa)
        np.testing.assert_allclose(g[3:], g_arm, atol=1e-10)
        assert abs(g[0]) < 1e-10 and abs(g[1]) < 1e-10 and abs(g[2]) < 1e-10
        base = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, yaw), np.array([x, y, 0.0]))
        np.testing.assert_allclose(_fk(m, q, "tool0"), (base.homogeneous @ _fk(ur5.model, qa, "tool0")),
                                   atol=1e-12)  # fmt: skip


def test_with_planar_base_reproduces_the_youbots_own_variants():
    """On the fixed youBot the augmentation is the youBot's planar (and yaw) variant: same M, g
    and tool pose (the platform, fixed to the world in the fixed variant, rides on base_yaw)."""
    rng = np.random.default_rng(4)
    for keys, base in ((("x", "y", "yaw"), "planar"), (("yaw",), "yaw")):
        made = ym.with_planar_base(ym.load().model, keys)
        ref = ym.load(base).model
        assert isinstance(made, pin.Model) and list(made.names) == list(ref.names)
        for _ in range(3):
            q = rng.uniform(np.maximum(ref.lowerPositionLimit, -3), np.minimum(ref.upperPositionLimit, 3))
            M_made, M_ref = pin.crba(made, made.createData(), q), pin.crba(ref, ref.createData(), q)
            np.testing.assert_allclose(M_made, M_ref, atol=1e-12)
            np.testing.assert_allclose(pin.computeGeneralizedGravity(made, made.createData(), q),
                                       pin.computeGeneralizedGravity(ref, ref.createData(), q), atol=1e-12)
            np.testing.assert_allclose(_fk(made, q, ym.TOOL_FRAME), _fk(ref, q, ym.TOOL_FRAME), atol=1e-12)


def test_with_planar_base_refuses_bad_joints():
    model = ym.load_robot("ur5").model
    with pytest.raises(UnknownNameError) as exc:
        ym.with_planar_base(model, ("x", "z"))
    assert exc.value.valid == ("x", "y", "yaw")
    for bad in ((), ("x", "x")):
        with pytest.raises(OptionError):
            ym.with_planar_base(model, bad)
    with pytest.raises(OptionError, match="base_x"):
        ym.with_planar_base(ym.load("planar"))  # already has a planar base
    assert model.nv == 6  # the input is not modified
