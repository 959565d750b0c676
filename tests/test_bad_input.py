"""Every tool refuses a user's mistake with exit status 2 and one line on stderr (issue 9).

Each case runs the tool's script in this process (``runpy``, with ``sys.argv`` set), the way
``python tools/X.py ARGS`` runs it, so an uncaught exception — a traceback for the user — fails
the test as an error instead of passing as a non-zero exit.  The stderr line must name the
tool and say ``error:``; it must not be a Python traceback or a repr of an exception class.
"""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import pytest

TOOLS = Path(__file__).resolve().parents[1] / "tools"

# (tool, argv, a fragment the one line must contain: the offending value or option)
CASES = [
    ("simulate.py", ["nosuchscenario"], "nosuchscenario"),
    ("simulate.py", ["circle90", "--period", "1000"], "1000"),
    ("simulate.py", ["circle90", "--period", "-0.001"], "-0.001"),
    ("simulate.py", ["circle90", "--period", "abc"], "abc"),
    ("simulate.py", ["circle90", "--duration", "nan"], "nan"),
    ("simulate.py", ["circle90", "--duration", "-1"], "-1"),
    ("simulate.py", ["circle90", "--perturb", "7"], "7"),
    ("simulate.py", ["circle90", "--plant", "bullet"], "bullet"),
    ("simulate.py", ["circle90", "--controller", "magic"], "magic"),
    ("simulate.py", ["circle90", "--params", "/no/such/params.yaml"], "/no/such/params.yaml"),
    ("simulate.py", ["circle90", "--jitter", "0.5"], "0.5"),
    ("simulate.py", ["circle90", "--frobnicate"], "--frobnicate"),
    ("model_info.py", ["--base", "tank"], "tank"),
    ("model_info.py", ["--params", "/no/such.yaml"], "/no/such.yaml"),
    ("validate_model.py", ["--params", "/no/such.yaml"], "/no/such.yaml"),
    ("plots.py", ["/no/such/log.npz", "--out", "out/x"], "/no/such/log.npz"),
    ("plots.py", ["--out", "out/x"], "LOG"),
    ("playback.py", ["/no/such/log.npz", "--html", "out/x.html"], "/no/such/log.npz"),
    ("playback.py", ["/no/such/log.npz", "--speed", "-2"], "-2"),
    ("bench.py", ["--repeat", "0"], "0"),
    ("bench.py", ["--repeat", "many"], "many"),
    ("bench.py", ["--base", "tank"], "tank"),
    ("bench.py", ["--sim-duration", "-5"], "-5"),
    ("sweep.py", ["--bandwidth", "0:10:5"], "bandwidth"),
    ("sweep.py", ["--gains", "pid"], "pid"),
    ("sweep.py", ["--period", "5"], "5"),
    ("sweep.py", ["--workers", "0"], "0"),
    ("identify.py", ["/no/such/log.npz"], "/no/such/log.npz"),
    ("generate_urdf.py", ["--frobnicate"], "--frobnicate"),
    ("acceptance.py", ["--only", "nosuchlabel"], "nosuchlabel"),
    ("faults.py", ["--fault", "nosuch", "--out", "out/f"], "nosuch"),
    ("faults.py", ["--plant", "bullet", "--out", "out/f"], "bullet"),
    ("teach.py", ["replay", "/no/such/log.npz", "--out", "out/t"], "/no/such/log.npz"),
    ("teach.py", ["replay", "/no/such/log.npz", "--vmax", "-1", "--out", "out/t"], "-1"),
    ("nn_acceptance.py", ["--plants", "bullet"], "bullet"),
    ("nn_acceptance.py", ["--options", "{bad"], "{bad"),
    ("nn_acceptance.py", ["--duration", "-3"], "-3"),
    ("nn_acceptance.py", ["--duration", "0"], "0"),
    # seeds: an integer >= 0 (numpy's default_rng would end in a traceback)
    ("simulate.py", ["circle90", "--seed", "-1"], "-1"),
    ("simulate.py", ["circle90", "--seed", "1.5"], "1.5"),
    ("validate_model.py", ["--seed", "-1"], "-1"),
    ("nn_acceptance.py", ["--seed", "-1"], "-1"),
    ("nn_acceptance.py", ["--seed", "x"], "x"),
    ("identify.py", ["--synthesize", "out/i", "--seed", "-1"], "-1"),
    # nn_* options: refused before any run (one controller built with them first)
    ("nn_acceptance.py", ["--options", '{"nn_hidden": -1}'], "nn_hidden"),
    ("nn_acceptance.py", ["--options", '{"nn_seed": -1}'], "nn_seed"),
    ("nn_acceptance.py", ["--options", '{"nn_seed": 1.5}'], "1.5"),
    ("nn_acceptance.py", ["--options", '{"nn_squash": "no"}'], "'no'"),
    ("nn_acceptance.py", ["--options", '{"nn_bound": true}'], "nn_bound"),
    ("nn_acceptance.py", ["--options", '{"nn_frobnicate": 1}'], "nn_frobnicate"),
]


def _run(tool: str, argv: list[str], monkeypatch) -> int:
    monkeypatch.setattr(sys, "argv", [str(TOOLS / tool), *argv])
    with pytest.raises(SystemExit) as exit_info:
        runpy.run_path(str(TOOLS / tool), run_name="__main__")
    code = exit_info.value.code
    return 0 if code is None else code


@pytest.mark.parametrize(("tool", "argv", "fragment"), CASES, ids=[f"{c[0]}:{' '.join(c[1])}" for c in CASES])
def test_a_user_error_exits_2_with_one_line(tool, argv, fragment, monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)  # nothing a refused call might write lands in the repository
    assert _run(tool, argv, monkeypatch) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got:\n{err}"
    assert "error" in lines[0] and fragment in lines[0], lines[0]
    assert "Traceback" not in err and "<class" not in err


def test_nn_acceptance_refuses_bad_options_before_any_run(monkeypatch, capsys, tmp_path):
    """A bad ``--options`` is reported before the first (long) run: nothing on stdout."""
    monkeypatch.chdir(tmp_path)
    assert _run("nn_acceptance.py", ["--options", '{"nn_hidden": -1}'], monkeypatch) == 2
    out, err = capsys.readouterr()
    assert out == "" and "got -1" in err


def test_nn_acceptance_fails_a_ratio_below_2_and_a_zero_error(monkeypatch, capsys, tmp_path):
    """The acceptance can fail: one control period leaves both final errors exactly 0 (the ratio
    undefined: exit 1, no ZeroDivisionError); the ratio's verdict is computed, not assumed."""
    monkeypatch.chdir(tmp_path)
    assert _run("nn_acceptance.py", ["--duration", "0.001", "--plants", "pinocchio", "--json", "r.json"],
                monkeypatch) == 1  # fmt: skip
    out = capsys.readouterr().out
    assert "undefined" in out and "FAIL" in out
    import json

    ratio_row = json.loads((tmp_path / "r.json").read_text())[-1]
    assert ratio_row["ratio"] is None and ratio_row["passed"] is False
    from control.experiments.nn_acceptance import error_ratio

    assert error_ratio(1.95, 1.0)[:2] == (1.95, False)
    assert error_ratio(2.5, 1.0)[:2] == (2.5, True)
    assert error_ratio(1e-3, 0.0)[:2] == (float("inf"), True)


# ------------------------------------------------------------------ the Python API


def _api_cases():
    import numpy as np

    import youbot_model as ym
    from control.core.adaptive import AdaptiveController
    from control.sim.plants import make_plant
    from control.sim.simulation import Disturbance, PayloadEvent, SimConfig
    from youbot_model import dynamics as dy
    from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError, UnknownNameError
    from youbot_model.perturb import perturbed_model

    robot = ym.load()
    m, n = robot.model, robot.model.nv
    z = np.zeros(n)

    def plant(kind="pinocchio"):
        return make_plant(kind, robot)

    return [
        ("plant first step with dt < 0", lambda: plant().step(z, -1), OptionError, "-1"),
        ("mujoco first step with dt < 0", lambda: plant("mujoco").step(z, -1), OptionError, "-1"),
        ("plant step of 1000 s", lambda: plant().step(z, 1000.0), OptionError, "1000"),
        ("torque of a string", lambda: AdaptiveController(m).torque("q", z, z, z, z, 0.001), ShapeError,
         "'q'"),
        ("torque dt of 1000 s", lambda: AdaptiveController(m).torque(z, z, z, z, z, 1000.0), OptionError,
         "1000"),
        ("controller period of 1000 s", lambda: AdaptiveController(m, period=1000.0), OptionError, "1000"),
        ("mass matrix of NaN", lambda: dy.mass_matrix(m, m.createData(), np.full(n, np.nan)), NonFiniteError,
         "nan"),
        ("unknown base", lambda: ym.load(base="tank"), UnknownNameError, "tank"),
        ("a simulated year", lambda: SimConfig(duration=3.2e7), OptionError, "32000000.0"),
        ("negative divergence", lambda: SimConfig(duration=1.0, divergence=-1.0), OptionError, "-1"),
        ("disturbance ending before it starts", lambda: Disturbance(2.0, 1.0, wrench=[0] * 6), OptionError,
         "1.0"),
        ("disturbance with no load", lambda: Disturbance(0.0, 1.0), OptionError, "wrench=None"),
        ("disturbance with a NaN force", lambda: Disturbance(0.0, 1.0, wrench=[np.nan] * 6), NonFiniteError,
         "nan"),
        ("disturbance wrench of 3", lambda: Disturbance(0.0, 1.0, wrench=[1, 2, 3]), ShapeError, "(3,)"),
        ("negative payload", lambda: PayloadEvent(1.0, -2.0), OptionError, "-2.0"),
        ("payload at t = NaN", lambda: PayloadEvent(float("nan"), 0.5), OptionError, "nan"),
        # seeds: an integer >= 0
        ("perturbed_model seed -1", lambda: perturbed_model(m, 0.5, seed=-1), OptionError, "got -1"),
        ("perturbed_model seed 1.5", lambda: perturbed_model(m, 0.5, seed=1.5), OptionError, "got 1.5"),
        ("perturbed_model seed True", lambda: perturbed_model(m, 0.5, seed=True), OptionError, "got True"),
        ("perturbed_model fraction 'half'", lambda: perturbed_model(m, "half"), OptionError, "'half'"),
        ("SimConfig seed -1", lambda: SimConfig(duration=1.0, seed=-1), OptionError, "seed"),
        ("nn_seed -1", lambda: AdaptiveController(m, nn_hidden=2, nn_seed=-1), OptionError, "nn_seed"),
        ("nn_seed 1.5", lambda: AdaptiveController(m, nn_hidden=2, nn_seed=1.5), OptionError, "got 1.5"),
        # nn_* options: exact types (no bool() of a string, no True as 1)
        ("nn_squash 'no'", lambda: AdaptiveController(m, nn_hidden=2, nn_squash="no"), OptionError, "'no'"),
        ("nn_bound True", lambda: AdaptiveController(m, nn_hidden=2, nn_bound=True), OptionError,
         "nn_bound"),
        ("nn_hidden -1", lambda: AdaptiveController(m, nn_hidden=-1), OptionError, "got -1"),
        ("nn_hidden 2.0", lambda: AdaptiveController(m, nn_hidden=2.0), OptionError, "got 2.0"),
        ("nn_hidden True", lambda: AdaptiveController(m, nn_hidden=True), OptionError, "got True"),
        ("nn_gain_w '5'", lambda: AdaptiveController(m, nn_hidden=2, nn_gain_w="5"), OptionError, "'5'"),
    ]


_API = _api_cases()


@pytest.mark.parametrize(("what", "call", "exc", "fragment"), _API, ids=[c[0] for c in _API])
def test_a_bad_argument_raises_the_documented_error_naming_the_value(what, call, exc, fragment):
    from youbot_model.exceptions import YoubotError

    with pytest.raises(exc) as info:
        call()
    assert isinstance(info.value, YoubotError)
    assert fragment in str(info.value), str(info.value)


def test_numpy_scalars_are_accepted_as_nn_options():
    """numpy scalars are real numbers / integers / bools: accepted (np.float32 gains too)."""
    import numpy as np

    import youbot_model as ym
    from control.core.adaptive import AdaptiveController

    m = ym.load().model
    c = AdaptiveController(m, nn_hidden=np.int64(3), nn_seed=np.uint8(4), nn_gain_w=np.float32(10.0),
                           nn_bound=np.float32(0.5), nn_squash=np.bool_(False),
                           gamma=np.float32(1.0))  # fmt: skip
    assert c.nn_weights[1].shape == (26, 3)
    z = np.zeros(m.nv)
    assert np.isfinite(c.torque(z, z, z, z, z, 1e-3)).all()


def test_non_negative_int_is_the_tools_seed_type():
    import argparse

    from control.apps.parser import non_negative_int

    assert non_negative_int("0") == 0 and non_negative_int("17") == 17
    for bad in ("-1", "1.5", "x", ""):
        with pytest.raises(argparse.ArgumentTypeError, match="expected an integer >= 0"):
            non_negative_int(bad)
