"""tools/simulate.py: scenarios run from the command line and write their artefacts."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from control.apps.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_kinematic_circle_writes_the_result_keys(tmp_path):
    assert main(["simulate", "kinematic-circle", "--revolutions", "2", "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "result.json").read_text())
    for key in ("scenario", "stable", "max_position_error_m", "final_position_error_m",
                "max_orientation_error_rad", "spike_ratio", "wall_time_s"):
        assert key in result, key
    assert result["scenario"] == "kinematic-circle" and result["stable"] is True
    assert result["max_position_error_m"] < 1e-8
    assert (tmp_path / "log.npz").is_file()


def test_user_errors_exit_2_without_traceback():
    for argv in (["frantic", "--period", "-1"], ["frantic", "--plant", "gazebo"], ["nosuch"]):
        run = subprocess.run([sys.executable, str(ROOT / "tools" / "simulate.py"), *argv],
                             capture_output=True, text=True)  # fmt: skip
        assert run.returncode == 2, argv
        assert "Traceback" not in run.stderr and run.stderr.strip().count("\n") == 0, run.stderr
