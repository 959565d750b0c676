"""Another arm in the tools: ``--robot NAME|URDF [--tool FRAME]`` on ``youbot play``, ``youbot plot``
and ``youbot identify``, the simple link geometry an arm other than the youBot is drawn with, and
``youbot bench --scaling`` (the control step across 5 to 10 joints against its floor).

The expected values are computed here from Pinocchio's own forward kinematics of the UR5's
model; speed is measured by the scaling study, never asserted.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.apps.cli import main
from control.experiments.bench.scaling import growth_fit
from control.experiments.scenarios import run_scenario
from control.experiments.setups import frantic_reference
from control.sim.logs import link_geometry, load_log
from youbot_model import identify as idf

UR5_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
              "wrist_3_joint"]  # fmt: skip


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    """URDFs expanded from written parameter files go to a temporary cache, not ~/.cache."""
    monkeypatch.setenv("YOUBOT_CACHE", str(tmp_path_factory.getbasetemp() / "urdf-cache"))


@pytest.fixture(scope="module")
def ur5_log(tmp_path_factory) -> Path:
    """A UR5 joint-space run (``frantic``, 0.2 s) written by ``run_scenario(..., out=DIR)``."""
    out = tmp_path_factory.mktemp("ur5_frantic")
    run_scenario("frantic", robot="ur5", duration=0.2, out=out)
    return out


@pytest.fixture(scope="module")
def ur5_recording(tmp_path_factory) -> Path:
    """A synthetic UR5 identification recording: 4 s at 500 Hz of the frantic excitation on a
    robot 30 % off nominal, noise 0.5 % of the effort limits, the true parameters stored."""
    model = ym.load_robot("ur5").model
    true = idf.perturbed_robot(model, 0.3, 1)
    log = idf.synthetic_log(true, frantic_reference(model), 4.0, rate=500.0, noise=0.005)
    path = tmp_path_factory.mktemp("ur5_rec") / "train.npz"
    np.savez(path, **log, **idf.truth_arrays(true))
    return path


def _cli(capsys, *argv: str) -> tuple[int, str, list[str]]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err.strip().splitlines()


def _fk(model: pin.Model, q: np.ndarray, frame: str) -> pin.SE3:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(frame)]


# ------------------------------------------------------------------------------ play, plot


def test_play_a_ur5_run_with_robot_ur5_writes_the_page(ur5_log, tmp_path, capsys):
    page = tmp_path / "out.html"
    code, out, err = _cli(capsys, "play", str(ur5_log), "--robot", "ur5", "--html", str(page))
    assert code == 0, err
    assert page.is_file() and page.stat().st_size > 100_000  # the viewer is inlined
    assert f"wrote {page}" in out
    code, _, err = _cli(capsys, "play", str(ur5_log), "--html", str(tmp_path / "recorded.html"))
    assert code == 0, err  # the log names its robot: drawn as the UR5 without --robot too


def test_the_ur5_is_drawn_as_cylinders_between_its_joints(ur5_log):
    log = load_log(ur5_log, robot="ur5")
    robot = log.robot()
    model = robot.model
    links = [g for g in robot.visual_model.geometryObjects if g.name.startswith("link_to_")]
    kinds = {type(g.geometry).__name__ for g in robot.visual_model.geometryObjects}
    assert kinds <= {"Box", "Cylinder", "Sphere"} and links  # no meshes: what the playback draws
    q = log.configurations(model)[len(log.t) // 2]
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    origins = [data.oMi[j].translation for j in range(model.njoints)]
    tool = _fk(model, q, robot.tool_frame).translation
    ends = []
    for g in links:  # each link cylinder runs from its joint's origin to a child joint or the tool
        T = data.oMi[g.parentJoint] * g.placement
        axis = T.rotation[:, 2] * g.geometry.halfLength
        a, b = T.translation - axis, T.translation + axis
        np.testing.assert_allclose(a, origins[g.parentJoint], atol=1e-12)
        ends.append(b)
    targets = [*origins[1:], tool]
    for b in ends:
        assert min(np.linalg.norm(b - t) for t in targets) < 1e-12
    offsets = [np.linalg.norm(model.jointPlacements[j].translation) for j in range(1, model.njoints)]
    moving = [d for d in offsets if d > 1e-6]
    assert len(links) == len(moving) + 1  # every non-zero offset, and the tool's


def test_link_geometry_of_a_mobile_arm_has_a_joint_marker_per_joint():
    mobile = ym.with_planar_base(ym.load_robot("xarm7"))
    geom = link_geometry(mobile)
    markers = {g.name for g in geom.geometryObjects if g.name.startswith("joint_")}
    assert markers == {f"joint_{n}" for n in list(mobile.model.names)[1:]}
    shapes = {g.name: type(g.geometry).__name__ for g in geom.geometryObjects}
    assert shapes["joint_base_x"] == "Box" and shapes["joint_base_yaw"] == "Cylinder"


def test_a_bare_ur5_recording_gets_its_tool_path_from_the_ur5(tmp_path, capsys):
    model = ym.load_robot("ur5").model
    ref = frantic_reference(model)
    t = np.arange(200) / 100.0
    q = ref.sample_many(t)[0]
    path = tmp_path / "bare.npz"
    np.savez(path, t=t, q=q)  # no joint names: the robot's joints, in order
    log = load_log(path, robot="ur5", check=True)
    assert list(log.joint_names) == UR5_JOINTS
    for k in (0, 77, 199):
        np.testing.assert_allclose(log["tool_pos"][k], _fk(model, q[k], "tool0").translation, atol=1e-12)
    wrist = load_log(path, robot=ym.load_robot("ur5", tool="wrist_2_link"))
    expected = _fk(model, q[77], "wrist_2_link").translation
    np.testing.assert_allclose(wrist["tool_pos"][77], expected, atol=1e-12)
    code, _, err = _cli(capsys, "play", str(path), "--robot", "ur5", "--tool", "wrist_2_link", "--html",
                        str(tmp_path / "bare.html"))  # fmt: skip
    assert code == 0, err


def test_plot_a_ur5_run_with_robot_ur5(ur5_log, tmp_path, capsys):
    out = tmp_path / "figs"
    code, stdout, err = _cli(capsys, "plot", str(ur5_log), "--robot", "ur5", "--out", str(out))
    assert code == 0, err
    files = [Path(line) for line in stdout.splitlines()]
    assert files and all(f.is_file() and f.parent == out for f in files)
    assert {"tool_path_3d.png", "weights.png", "torques.png"} <= {f.name for f in files}


def test_a_robot_whose_joints_the_log_lacks_is_one_line(ur5_log, tmp_path, capsys):
    code, _, err = _cli(capsys, "play", str(ur5_log), "--robot", "panda", "--html", str(tmp_path / "x.html"))
    assert code == 2 and len(err) == 1
    assert "shoulder_pan_joint" in err[0] and "'panda' robot" in err[0] and "'ur5'" in err[0]


@pytest.mark.parametrize("command", ["play", "plot", "identify"])
def test_an_unknown_robot_is_exit_2_with_the_known_names(command, ur5_log, tmp_path, capsys):
    extra = {"play": ["--html", str(tmp_path / "x.html")], "plot": ["--out", str(tmp_path / "f")],
             "identify": []}[command]  # fmt: skip
    code, _, err = _cli(capsys, command, str(ur5_log), "--robot", "no_such_arm", *extra)
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"youbot {command}: error: unknown robot 'no_such_arm'")
    for name in ("youbot", "ur5", "panda", "xarm7"):
        assert name in err[0]


def test_tool_without_another_robot_is_exit_2(ur5_log, tmp_path, capsys):
    code, _, err = _cli(capsys, "plot", str(ur5_log), "--tool", "tool0", "--out", str(tmp_path / "f"))
    assert code == 2 and len(err) == 1 and "--tool" in err[0]


# ---------------------------------------------------------------------------------- identify


def test_identify_a_ur5_recording_with_robot_ur5(ur5_recording, tmp_path, capsys):
    js = tmp_path / "id.json"
    code, out, err = _cli(capsys, "identify", str(ur5_recording), "--robot", "ur5", "--json", str(js),
                          "--states", "5")  # fmt: skip
    assert code in (0, 1), err
    assert "6 joints" in out and "every body whole" in out and "no parameter file" in out
    for name in UR5_JOINTS:
        assert name in out
    doc = json.loads(js.read_text())
    assert doc["robot"] == "ur5" and doc["params_file"] is None and doc["joint_names"] == UR5_JOINTS
    assert not (ur5_recording.parent / "identified.yaml").exists()
    # the identified model explains the torques down to the noise (0.5 % of the effort limits)
    std = np.load(ur5_recording)["tau_noise_std"]
    rms = np.asarray(doc["training_rms_Nm"])
    assert np.all(rms < 1.3 * std), (rms, std)
    # the UR5's bodies: 6 moving bodies, 10 parameters each
    assert len(doc["identification"]["physical"]["parameters"]) == 60


def test_identify_refuses_a_params_file_for_another_arm(ur5_recording, tmp_path, capsys):
    code, _, err = _cli(capsys, "identify", str(ur5_recording), "--robot", "ur5", "--out",
                        str(tmp_path / "p.yaml"))  # fmt: skip
    assert code == 2 and len(err) == 1 and "--out" in err[0] and "--json" in err[0]
    assert not (tmp_path / "p.yaml").exists()


def test_identify_a_ur5_csv_picks_the_joints_by_name(ur5_recording, tmp_path, capsys):
    z = np.load(ur5_recording)
    header = ["t", *[f"{n}_position" for n in UR5_JOINTS], *[f"{n}_effort" for n in UR5_JOINTS]]
    path = tmp_path / "ur5.csv"
    np.savetxt(path, np.column_stack([z["t"], z["q"], z["tau"]]), delimiter=",", header=",".join(header),
               comments="", fmt="%.17g")  # fmt: skip
    code, out, err = _cli(capsys, "identify", str(path), "--robot", "ur5", "--states", "5")
    assert code in (0, 1), err
    assert "6 joints" in out and "wrist_3_joint" in out


# ------------------------------------------------------------------------------------ scaling


def test_growth_fit_recovers_a_quadratic_and_its_slope():
    n = np.array([5, 6, 7, 8, 10])
    f = growth_fit(n, 3.0 + 0.5 * n + 0.25 * n**2)
    assert f["a_us"] == pytest.approx(3.0) and f["b_us_per_joint"] == pytest.approx(0.5)
    assert f["c_us_per_joint2"] == pytest.approx(0.25) and f["rms_residual_us"] < 1e-9
    assert growth_fit(n, 2.0 * n**2)["loglog_slope"] == pytest.approx(2.0)
    assert growth_fit(n, 7.0 * n)["loglog_slope"] == pytest.approx(1.0)
    with pytest.raises(ym.OptionError):
        growth_fit([5, 5, 6], [1.0, 2.0, 3.0])


def test_bench_scaling_quick_has_the_five_joint_counts_and_every_arm(tmp_path, capsys):
    js = tmp_path / "scaling.json"
    code, out, err = _cli(capsys, "bench", "--scaling", "--quick", "--json", str(js))
    assert code == 0, err
    rows = [line.split() for line in out.splitlines() if line[:6].strip().isdigit()]
    assert [int(r[0]) for r in rows] == [5, 6, 6, 7, 7, 8, 10]
    assert "NOT a measurement" in out and "log-log slope" in out
    doc = json.loads(js.read_text())
    assert [m["joints"] for m in doc["models"]] == [5, 6, 6, 7, 7, 8, 10]
    assert [m["robot"] for m in doc["models"]] == ["youbot", "ur5", "so100", "panda", "xarm7", "youbot",
                                                   "xarm7"]
    for m in doc["models"]:
        q = m["quantities"]
        assert set(q) == {"control_step", "control_step_composed", "floor", "kinematics", "regressor", "rnea"}
        assert m["ratio"] == pytest.approx(q["control_step"]["median_us"] / q["floor"]["median_us"])
    assert set(doc["fit"]) == {"control_step", "control_step_composed", "floor"}


def test_bench_scaling_refuses_the_single_arm_options(capsys):
    code, _, err = _cli(capsys, "bench", "--scaling", "--robot", "ur5", "--quick")
    assert code == 2 and len(err) == 1 and "--scaling" in err[0]
