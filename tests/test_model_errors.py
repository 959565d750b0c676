"""Bad descriptions and bad arguments raise the specific error, with an informative message."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

import youbot_model as ym
from youbot_model import description
from youbot_model.params import urdf_dir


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
