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


def test_one_registry_serves_the_tool_closed_loop_and_kinematic():
    """``youbot simulate`` offers exactly the registry's scenarios; each has its kind."""
    import pytest

    from control.apps.cli import build_parser
    from control.experiments import scenarios as sc
    from youbot_model.exceptions import UnknownNameError

    assert list(sc.REGISTRY) == [*sc.SCENARIOS, *sc.KINEMATIC_SCENARIOS]
    assert {sc.KINEMATIC_SCENARIOS[n].kind for n in sc.KINEMATIC_SCENARIOS} == {sc.KINEMATIC}
    assert {s.kind for s in sc.SCENARIOS.values()} == {sc.CLOSED_LOOP}
    assert set(sc.KINEMATIC_SCENARIOS) == {"kinematic-circle", "capture-line", "freedoms-pose"}
    parser = build_parser()
    for name in sc.REGISTRY:
        assert parser.parse_args(["simulate", name]).scenario == name
    assert sc.get("capture-line").base == "planar" and sc.get("frantic").build is not None
    with pytest.raises(UnknownNameError, match="kinematic-circle"):
        sc.get("nosuch")
    with pytest.raises(UnknownNameError, match="kinematic scenario"):
        sc.run_kinematic("frantic")


def test_an_interrupted_save_leaves_the_previous_run_whole(tmp_path, monkeypatch, capsys):
    import numpy as np

    out = tmp_path / "run"
    argv = ["simulate", "kinematic-circle", "--revolutions", "2", "--out", str(out)]
    assert main(argv) == 0
    (out / "notes.txt").write_text("mine")  # a user's file in the folder is kept
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real = np.savez_compressed

    def cut(file, *args, **kwargs):  # writes the log, cuts it in half, and is interrupted (Ctrl-C)
        real(file, *args, **kwargs)
        path = Path(file if str(file).endswith(".npz") else f"{file}.npz")
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", cut)
    capsys.readouterr()
    assert main([*argv[:3], "3", *argv[4:]]) == 130  # interrupted: 128 + SIGINT, one line on stderr
    assert capsys.readouterr().err.splitlines() == ["youbot simulate: interrupted (SIGINT)"]
    monkeypatch.undo()
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # log.npz and result.json: the old run's
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary left beside it
    np.load(out / "log.npz")["t"]  # readable
    # a finished run replaces the files as a whole; the user's file stays
    assert main([*argv[:3], "3", *argv[4:]]) == 0
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "log.npz").read_bytes() != before["log.npz"]  # three revolutions now
