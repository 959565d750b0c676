"""The README's own-loop example runs unchanged on every arm: only its first line, the robot,
is replaced; the error it prints is checked, and recomputed from its variables."""

import contextlib
import io
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

ROOT = Path(__file__).resolve().parents[1]
CONTINUOUS_ARM = ROOT / "tests" / "data" / "continuous_arm.urdf"
ROBOT_LINE = re.compile(r"^robot = youbot_model\.load\(\) ", re.M)


def _readme_loop() -> str:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    loops = [b for b in blocks if "ctrl.torque(plant.q" in b]
    assert len(loops) == 1, "the README has one own-loop example"
    assert len(ROBOT_LINE.findall(loops[0])) == 1
    return loops[0]


@pytest.mark.parametrize("robot", ["youbot", "ur5", "panda", "xarm7", "so100", "continuous"])
def test_readme_loop_runs_unchanged_on_each_arm(robot):
    code = _readme_loop()
    if robot != "youbot":
        name = str(CONTINUOUS_ARM) if robot == "continuous" else robot
        code = ROBOT_LINE.sub(f"robot = youbot_model.load_robot({name!r}) ", code)
    env: dict = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, f"README loop on {robot}", "exec"), env)
    printed = float(re.search(r"final joint error (\S+) rad", out.getvalue()).group(1))
    model, plant, ref = env["model"], env["plant"], env["ref"]
    if robot == "continuous":
        assert model.nq > model.nv
    err = np.abs(pin.difference(model, plant.q, ref.sample(env["steps"] * env["T"]).q)).max()
    assert printed == pytest.approx(err, rel=0.01)  # printed with 3 digits
    assert err < 1e-3  # what the README promises
    assert (np.abs(env["tau"]) <= model.effortLimit).all()
