"""Bad descriptions and bad arguments raise the specific error, with an informative message."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import yaml

import youbot_model as ym
from youbot_model import description
from youbot_model import params as params_module
from youbot_model.params import MAX_EFFORT, MAX_MASS, MAX_POSITION, MAX_VELOCITY, urdf_dir, validate_params


def _params_with(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load((urdf_dir() / "params" / "kuka.yaml").read_text())
    edit(data)
    path = tmp_path / "edited.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("YOUBOT_CACHE", str(tmp_path / "cache"))


def test_unknown_base_lists_the_valid_ones():
    with pytest.raises(ym.UnknownNameError, match=r"unknown base 'floating'.*fixed, yaw, planar"):
        ym.load(base="floating")


def test_unknown_params_lists_the_valid_ones():
    with pytest.raises(ym.UnknownNameError, match=r"unknown params 'ethz'.*kuka, thesis"):
        ym.load(params="ethz")


def test_gripper_must_be_a_bool():
    with pytest.raises(ym.ParameterError, match="gripper must be True or False"):
        ym.load(gripper="yes")


def test_missing_urdf_names_the_file(tmp_path):
    missing = tmp_path / "none.urdf"
    with pytest.raises(ym.DescriptionError, match=r"none\.urdf: no such URDF file"):
        ym.load_urdf(missing)


def test_malformed_urdf_names_the_file(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ym.DescriptionError, match=r"bad\.urdf: malformed XML"):
        ym.load_urdf(bad)
    not_urdf = tmp_path / "notrobot.urdf"
    not_urdf.write_text("<robot name='x'><joint name='j' type='revolute'/></robot>")
    with pytest.raises(ym.DescriptionError, match=r"notrobot\.urdf"):
        ym.load_urdf(not_urdf)


def test_malformed_xacro_names_the_file(tmp_path, monkeypatch):
    (tmp_path / "params").mkdir()
    (tmp_path / "params" / "kuka.yaml").write_text((urdf_dir() / "params" / "kuka.yaml").read_text())
    (tmp_path / description.XACRO_FILE).write_text("<robot xmlns:xacro='x'><link name='a'>")
    monkeypatch.setattr(description, "urdf_dir", lambda: tmp_path)
    with pytest.raises(ym.DescriptionError, match=r"youbot\.urdf\.xacro: malformed XML"):
        description.generate_urdf()


def test_malformed_params_yaml_names_the_file(tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("joints: [unclosed\n")
    with pytest.raises(ym.DescriptionError, match=r"broken\.yaml: not valid YAML"):
        ym.load(params=bad)


def test_missing_section_names_it(tmp_path):
    path = _params_with(tmp_path, lambda d: d.pop("links"))
    with pytest.raises(ym.DescriptionError, match="missing or malformed section 'links'"):
        ym.load(params=path)


def test_negative_mass_names_file_and_link(tmp_path):
    path = _params_with(tmp_path, lambda d: d["links"]["arm_link_3"].update(mass=-0.8))
    expected = r"edited\.yaml: 'arm_link_3': mass \[kg\] must be positive"
    with pytest.raises(ym.ParameterError, match=expected):
        ym.load(params=path)


def test_non_positive_definite_inertia_names_file_and_link(tmp_path):
    path = _params_with(
        tmp_path, lambda d: d["links"]["arm_link_2"].update(inertia=[0.003, 0, 0, -0.001, 0, 0.003])
    )
    with pytest.raises(ym.ParameterError, match=r"'arm_link_2': inertia is not positive definite"):
        ym.load(params=path)


def test_triangle_inequality_violation_names_file_and_link(tmp_path):
    path = _params_with(
        tmp_path, lambda d: d["links"]["arm_link_4"].update(inertia=[0.001, 0, 0, 0.001, 0, 0.005])
    )
    with pytest.raises(ym.ParameterError, match=r"'arm_link_4': inertia violates the triangle"):
        ym.load(params=path)


def test_inverted_joint_limits_name_the_joint(tmp_path):
    path = _params_with(tmp_path, lambda d: d["joints"]["arm_joint_2"].update(lower=3.0))
    with pytest.raises(ym.ParameterError, match=r"'arm_joint_2': lower limit 3.0 must be below"):
        ym.load(params=path)


def test_invalid_inertia_in_a_given_urdf_names_the_link(tmp_path):
    text = ym.urdf_path().read_text().replace('ixx="0.0006764"', 'ixx="-0.0006764"')
    bad = tmp_path / "negative.urdf"
    bad.write_text(text)
    with pytest.raises(ym.ParameterError, match=r"negative.urdf: 'arm_joint_4': inertia"):
        ym.load_urdf(bad)


def test_a_valid_params_file_given_as_a_path_loads(tmp_path):
    path = _params_with(tmp_path, lambda d: d["links"]["arm_link_5"].update(mass=0.9))
    robot = ym.load(params=path)
    assert robot.model.inertias[5].mass == pytest.approx(0.9 + 0.1 + 0.02)  # link + palm + fingers
    assert ym.urdf_path(params=path).is_file()
    assert str(tmp_path / "cache") in str(ym.urdf_path(params=path))


def test_errors_share_one_base_class():
    for cls in (ym.UnknownNameError, ym.DescriptionError, ym.ParameterError, ym.ShapeError,
                ym.NonFiniteError, ym.OptionError):
        assert issubclass(cls, ym.YoubotError)


def _kuka() -> dict:
    return yaml.safe_load((urdf_dir() / "params" / "kuka.yaml").read_text())


@pytest.mark.parametrize("edit, says", [
    (lambda d: d["joints"]["arm_joint_1"].update(effort=1e300), "effort [N*m] must be at most 10000"),
    (lambda d: d["joints"]["arm_joint_2"].update(effort=1.5e4), "effort [N*m] must be at most 10000"),
    (lambda d: d["joints"]["arm_joint_3"].update(velocity=1e3), "velocity [rad/s] must be at most 100"),
    (lambda d: d["joints"]["arm_joint_4"].update(lower=-1e6), "lower limit -1e+06 rad is not plausible"),
    (lambda d: d["joints"]["arm_joint_5"].update(upper=101.0), "expected |upper| <= 100 rad"),
    (lambda d: d["links"]["arm_link_3"].update(mass=1e5), "mass [kg] must be at most 10000"),
    (lambda d: d["base"].update(mass=2e4), "'base_link': mass [kg] must be at most 10000"),
    (lambda d: d["base"].update(wheel_mass=1e300), "wheel_mass [kg] must be at most 10000"),
    (lambda d: d["base"]["plate"].update(mass=1e9), "'base plate': mass [kg] must be at most"),
    (lambda d: d["gripper"]["finger"].update(mass=1e9), "'gripper finger': mass [kg] must be at most"),
    (lambda d: d["gripper"]["finger_joints"]["gripper_finger_joint_l"].update(effort=1e5),
     "'gripper_finger_joint_l': effort [N] must be at most 10000"),
    (lambda d: d["gripper"]["finger_joints"]["gripper_finger_joint_r"].update(velocity=1e3),
     "velocity [m/s] must be at most 100"),
])  # fmt: skip
def test_implausible_limits_and_masses_are_refused_naming_the_bound(edit, says):
    """A finite but absurd limit (effort 1e300 N·m was accepted and became the SafeController's
    torque limit: no limit at all) or mass is refused, naming the item and the bound."""
    data = _kuka()
    edit(data)
    with pytest.raises(ym.ParameterError, match=re.escape(says)):
        validate_params(data, "edited.yaml")


def test_limits_at_the_plausible_bounds_are_accepted_and_the_bounds_are_documented():
    data = _kuka()
    data["joints"]["arm_joint_1"].update(effort=MAX_EFFORT, velocity=MAX_VELOCITY, lower=-MAX_POSITION,
                                         upper=MAX_POSITION)  # fmt: skip
    data["links"]["arm_link_1"].update(mass=MAX_MASS)
    validate_params(data, "edited.yaml")
    assert (MAX_EFFORT, MAX_VELOCITY, MAX_POSITION, MAX_MASS) == (1e4, 100.0, 100.0, 1e4)
    for text in ("1e4 N·m", "100 rad/s", "100 rad", "1e4 kg"):
        assert text in params_module.__doc__


def test_a_huge_effort_in_a_params_file_is_refused_by_load(tmp_path):
    path = _params_with(tmp_path, lambda d: d["joints"]["arm_joint_2"].update(effort=1e300))
    says = r"edited\.yaml: 'arm_joint_2': effort \[N\*m\] must be at most 10000"
    with pytest.raises(ym.ParameterError, match=says):
        ym.load(params=path)


def test_yaml_exponents_without_a_dot_are_numbers(tmp_path):
    """``1e-3`` is a string to YAML 1.1 (PyYAML's loaders), so a parameter file writing
    ``mass: 821e-3`` was refused with "must be a finite number".  Now it is the number, and the
    model built from it is the one of the same numbers written with a dot — also where xacro
    computes with the value (the wheel radius, the finger mass)."""
    text = (urdf_dir() / "params" / "kuka.yaml").read_text()
    edits = [("mass: 0.821,", "mass: 821e-3,"), ("effort: 6.0,", "effort: 6e0,"),
             ("wheel_radius: 0.0475", "wheel_radius: 475E-4"),
             ("finger: {mass: 0.01,", "finger: {mass: 1.0e-2,"),
             ("upper: 2.7052603,", "upper: 27052603e-7,")]  # fmt: skip
    for old, new in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    assert yaml.safe_load("x: 821e-3")["x"] == "821e-3"  # what PyYAML itself makes of it
    path = tmp_path / "exponents.yaml"
    path.write_text(text)
    data = ym.load_params(path)
    assert data["links"]["arm_link_3"]["mass"] == 0.821 and data["base"]["wheel_radius"] == 0.0475
    for base in ("fixed", "planar"):
        mine, kuka = ym.load(base, params=path).model, ym.load(base, "kuka").model
        np.testing.assert_array_equal(mine.effortLimit, kuka.effortLimit)
        np.testing.assert_array_equal(mine.upperPositionLimit, kuka.upperPositionLimit)
        for a, b in zip(mine.inertias, kuka.inertias, strict=True):
            np.testing.assert_allclose(a.toDynamicParameters(), b.toDynamicParameters(), rtol=0, atol=1e-15)
        mine_xyz, kuka_xyz = ([p.translation for p in m.jointPlacements] for m in (mine, kuka))
        np.testing.assert_allclose(mine_xyz, kuka_xyz, rtol=0, atol=1e-15)


def _ur5_with(tmp_path: Path, old: str, new: str) -> Path:
    """The UR5's URDF with the first ``old`` (in the elbow's <limit> or the upper arm's <mass>)
    replaced by ``new``; the meshes are not needed (dynamics only)."""
    text = (ym.example_robots_dir() / "ur_description" / "urdf" / "ur5_robot.urdf").read_text()
    assert text.count(old) == 1, old
    path = tmp_path / "ur5_edited.urdf"
    path.write_text(text.replace(old, new))
    return path


_ELBOW = '<limit effort="150.0" lower="-3.14159265359" upper="3.14159265359" velocity="3.15"/>'


@pytest.mark.parametrize("old, new, says", [
    (_ELBOW, _ELBOW.replace('effort="150.0"', 'effort="1e300"'),
     re.escape(f"'elbow_joint': effort limit 1e+300 [N·m or N] must be at most {MAX_EFFORT:g}")),
    (_ELBOW, _ELBOW.replace('effort="150.0"', 'effort="10000.5"'), "effort limit 10000.5"),
    (_ELBOW, _ELBOW.replace('velocity="3.15"', 'velocity="1e300"'),
     re.escape(f"'elbow_joint': velocity limit 1e+300 [rad/s or m/s] must be at most {MAX_VELOCITY:g}")),
    (_ELBOW, _ELBOW.replace('lower="-3.14159265359"', 'lower="-1e300"'),
     re.escape(f"'elbow_joint': lower position limit -1e+300 [rad or m] must be within ±{MAX_POSITION:g}")),
    (_ELBOW, _ELBOW.replace('upper="3.14159265359"', 'upper="100.5"'), "upper position limit 100.5"),
    ('<mass value="8.393"/>', '<mass value="1e300"/>',
     rf"'shoulder_lift_joint': mass 1e\+300 kg .* must be at most {MAX_MASS:g} kg"),
])  # fmt: skip
def test_a_urdf_with_implausible_limits_is_refused_with_the_params_bounds(tmp_path, old, new, says):
    # the URDF path used to take effort="1e300" as the SafeController's torque limit; it now gets
    # the parameter files' bounds (the same constants), naming the joint, the value and the bound
    path = _ur5_with(tmp_path, old, new)
    for load in (lambda: ym.load_urdf(path, geometry=False), lambda: ym.load_robot(path)):
        with pytest.raises(ym.ParameterError, match=says):
            load()
    assert ym.load_urdf(path, geometry=False, check_physical=False).model.nv == 6  # a report tool's view


def test_a_urdf_at_the_bounds_loads_and_the_tools_refuse_one_beyond(tmp_path, capsys):
    from control.apps.cli import main

    edge = _ELBOW.replace('effort="150.0"', f'effort="{MAX_EFFORT:g}"').replace('velocity="3.15"',
                                                                              f'velocity="{MAX_VELOCITY:g}"')
    edge = edge.replace('lower="-3.14159265359"', f'lower="{-MAX_POSITION:g}"')
    model = ym.load_robot(_ur5_with(tmp_path, _ELBOW, edge)).model
    assert model.effortLimit[2] == MAX_EFFORT and model.velocityLimit[2] == MAX_VELOCITY
    bad = _ur5_with(tmp_path, _ELBOW, _ELBOW.replace('effort="150.0"', 'effort="1e300"'))
    assert main(["simulate", "hold", "--robot", str(bad), "--duration", "0.01"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'elbow_joint': effort limit 1e+300" in err[0], err
