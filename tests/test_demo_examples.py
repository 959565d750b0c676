"""The demo (``make demo``) and the three examples run as a user runs them."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from control.apps.demo import run_demo

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _example(name: str, *args: str) -> str:
    run = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True,
                         timeout=300, cwd=ROOT)  # fmt: skip
    assert run.returncode == 0, run.stderr
    return run.stdout


def test_demo_writes_its_artefacts_and_the_summary_table(tmp_path, capsys):
    out = tmp_path / "demo"
    assert run_demo(out, duration=1.5, progress=False) == 0
    text = capsys.readouterr().out
    for row in ("final joint error", "final tool position error", "max |torque| / effort limit",
                "real-time factor", "simulation wall time", "total wall time"):  # fmt: skip
        assert row in text, row
    result = json.loads((out / "result.json").read_text())
    assert result["scenario"] == "circle90" and result["controller"] == "adaptive" and result["stable"]
    final = float(re.search(r"final joint error \(max over the last 5 s\)\s+(\S+) rad", text).group(1))
    assert final == float(f"{result['final_joint_error_rad']:.3g}")
    assert (out / "log.npz").stat().st_size > 10_000
    assert (out / "playback.html").stat().st_size > 500_000
    assert (out / "plots" / "summary.png").stat().st_size > 50_000
    assert "file://" in text and "playback.html" in text


def test_example_model_dynamics():
    out = _example("model_dynamics.py")
    for unit in ("mm", "kg·m²", "N·m", "rad/s"):
        assert unit in out
    diff = float(re.search(r"difference ([0-9.e+-]+) N·m", out).group(1))
    assert diff < 1e-10  # the regressor reproduces M q̈_r + C q̇_r + g


def test_example_own_control_loop():
    out = _example("own_control_loop.py", "2")
    peak = float(re.search(r"max joint error ([0-9.e+-]+) rad", out).group(1))
    last = float(re.search(r"over the last second ([0-9.e+-]+) rad", out).group(1))
    assert np.isfinite(peak) and last < 0.02 and last < peak  # it tracks, and better with time
    assert re.search(r"peak \|torque\| / effort limit (\d+)%", out)


def test_example_replay_and_plot(tmp_path):
    out = _example("replay_and_plot.py", str(tmp_path))
    assert "circle20 / adaptive / pinocchio" in out and "6 joints" in out
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == ["joint_error.png", "summary.png"]
    assert (tmp_path / "playback.html").stat().st_size > 500_000
    assert "t = 1 … 2.98 s at speed 0.5" in out  # frames every 1/60 s of simulated time
