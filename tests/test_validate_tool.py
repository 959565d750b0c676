"""tools/validate_model.py: the table, its JSON, and its exit status."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import youbot_model as ym
from control.apps.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_all_youbot_checks_pass_and_json_is_written(tmp_path, capsys):
    out = tmp_path / "v.json"
    assert main(["validate", "--base", "fixed", "--params", "kuka", "--states", "8",
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "all checks passed" in text and "eq. 66" in text and "hardware" in text
    report = json.loads(out.read_text())
    assert report["passed"] is True
    checks = report["models"][0]["checks"]
    assert {c["quantity"].split(" (")[0] for c in checks} >= {"forward kinematics g_st",
                                                           "mass matrix M", "gravity G"}
    assert all(c["max_error"] <= c["tolerance"] for c in checks)


def test_any_serial_urdf_validates(capsys):
    urdf = ym.example_robots_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"
    assert main(["validate", "--urdf", str(urdf), "--tool", "tool0", "--states", "5"]) == 0
    assert "tool frame tool0" in capsys.readouterr().out


def test_a_broken_model_fails_with_exit_status_1(tmp_path, capsys):
    """A body whose principal moments violate the triangle inequality (but are positive, so
    Pinocchio loads it): the physical-consistency check must fail."""
    text = ym.urdf_path(gripper=False).read_text()
    broken = text.replace('ixx="0.0006764"', 'ixx="0.0030000"')  # arm_link_4: 3e-3 > 1.06e-3 + 6.6e-4
    assert broken != text
    path = tmp_path / "broken.urdf"
    path.write_text(broken)
    assert main(["validate", "--urdf", str(path), "--tool", "gripper_tip", "--states", "5"]) == 1
    out = capsys.readouterr().out
    assert "SOME CHECKS FAILED" in out
    failed = [ln for ln in out.splitlines() if ln.endswith("FAIL")]
    assert len(failed) == 1 and "physically consistent" in failed[0]


def test_user_errors_exit_2_with_one_line():
    run = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "validate_model.py"), "--urdf", "/no/such.urdf"],
        capture_output=True, text=True,
    )
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "no such URDF file" in run.stderr
    assert "Traceback" not in run.stderr


@pytest.mark.parametrize("argv", [["validate", "--base", "floating"], ["validate", "--states", "0"],
                                  ["validate", "--params", "nope"]])
def test_bad_options_exit_2(argv, capsys):
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse usage errors
        status = exc.code
    assert status == 2
    assert "error" in capsys.readouterr().err


UR5 = ym.example_robots_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"


def _ur5_variant(tmp_path: Path, old: str, new: str) -> Path:
    text = UR5.read_text()
    assert text.count(old) >= 1
    path = tmp_path / "arm.urdf"
    path.write_text(text.replace(old, new, 1))
    return path


def _refused(capsys, argv: list[str]) -> str:
    status = main(argv)
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("option", ["--urdf", "--robot"])
def test_a_continuous_joint_is_refused_saying_what_is_supported(option, tmp_path, capsys):
    path = _ur5_variant(tmp_path, '<joint name="wrist_3_joint" type="revolute">',
                        '<joint name="wrist_3_joint" type="continuous">')  # fmt: skip
    err = _refused(capsys, ["validate", option, str(path), "--states", "3"])
    assert "joint 'wrist_3_joint': a continuous joint" in err
    assert "supports revolute and prismatic joints only" in err and "--lock wrist_3_joint" in err
    # the hint works: locked, the rest of the arm validates
    assert main(["validate", option, str(path), "--lock", "wrist_3_joint", "--states", "3"]) == 0
    assert "all checks passed" in capsys.readouterr().out


def test_inverted_limits_are_refused_naming_the_joint(tmp_path, capsys):
    path = _ur5_variant(tmp_path, 'lower="-3.14159265359" upper="3.14159265359"', 'lower="1.0" upper="-1.0"')
    err = _refused(capsys, ["validate", "--urdf", str(path), "--states", "3"])
    assert "'elbow_joint': lower position limit 1.0 exceeds the upper one -1.0" in err
