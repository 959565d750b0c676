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


# ==================================================================================================
# Controllers and the shared vector checks: a string period, complex or string joint vectors
# (guidance / controller extreme inputs)
# ==================================================================================================


def _controllers():
    import youbot_model as ym
    from control.core.adaptive import AdaptiveController
    from control.core.baselines import ComputedTorque, PDGravity

    m = ym.load().model
    return [
        ("adaptive compiled", AdaptiveController(m)),
        ("adaptive python", AdaptiveController(m, fast=False)),
        ("computed torque", ComputedTorque(m)),
        ("pd gravity", PDGravity(m)),
    ]


@pytest.mark.parametrize("dt", ["0.001", b"0.001", True, 1e-3 + 0j, None, [1e-3]], ids=repr)
def test_a_period_that_is_not_a_real_number_is_an_option_error(dt):
    """dt='0.001' reached the compiled kernel as a string (its TypeError); now every controller
    refuses it as an OptionError naming dt, and nothing is updated."""
    import numpy as np

    from youbot_model.exceptions import OptionError

    z = np.zeros(5)
    for what, ctrl in _controllers():
        with pytest.raises(OptionError, match="dt") as info:
            ctrl.torque(z, z, z, z, z, dt)
        assert repr(dt) in str(info.value), (what, str(info.value))
        assert ctrl.info is None, what
    # numpy real scalars are real numbers: accepted
    for _, ctrl in _controllers()[:2]:
        assert np.isfinite(ctrl.torque(z, z, z, z, z, np.float64(1e-3))).all()
        assert np.isfinite(ctrl.torque(z, z, z, z, z, np.array(1e-3))).all()


@pytest.mark.parametrize("arg", ["q", "dq", "q_d", "dq_d", "ddq_d"])
@pytest.mark.parametrize("kind", ["complex", "string array", "string list"])
def test_complex_or_string_joint_vectors_are_refused_naming_argument_and_dtype(arg, kind):
    """A complex q lost its imaginary part and a string array was parsed as numbers; both are
    now a ShapeError naming the argument and the dtype, in every controller."""
    import numpy as np

    from youbot_model.exceptions import ShapeError

    z = np.zeros(5)
    bad = {"complex": np.array([0.1 + 0.5j, 0, 0, 0, 0]), "string array": np.array(["0.1"] * 5),
           "string list": ["0.1"] * 5}[kind]  # fmt: skip
    for what, ctrl in _controllers():
        args = {"q": z, "dq": z, "q_d": z, "dq_d": z, "ddq_d": z, arg: bad}
        with pytest.raises(ShapeError) as info:
            ctrl.torque(args["q"], args["dq"], args["q_d"], args["dq_d"], args["ddq_d"], 1e-3)
        msg = str(info.value)
        assert msg.startswith(f"{arg}:"), (what, msg)
        assert ("complex" in msg) if kind == "complex" else ("<U" in msg), (what, msg)


def test_the_shared_vector_checks_take_real_numbers_only():
    import numpy as np

    from youbot_model.exceptions import ShapeError
    from youbot_model.validation import as_float_vector, as_matrix, as_vector

    for bad, dtype in ((np.array([1j, 0, 0]), "complex"), (["1", "2", "3"], "<U1"), ([None, 1, 2], "object"),
                       (np.array(["2025-01-01"] * 3, dtype="datetime64[D]"), "datetime64")):  # fmt: skip
        for f in (as_float_vector, as_vector):
            with pytest.raises(ShapeError, match=rf"x: .*{dtype}"):
                f(bad, 3, "x", "rad")
    with pytest.raises(ShapeError, match=r"R: .*complex"):
        as_matrix(np.eye(3) * (1 + 1j), (3, 3), "R")
    with pytest.raises(ShapeError, match=r"R: .*<U"):
        as_matrix([["1", "0", "0"]] * 3, (3, 3), "R")
    # real numbers of any numeric type still are (an independent reference: the literal values)
    np.testing.assert_array_equal(as_vector([1, 2.5, np.float32(3.0)], 3, "x"), [1.0, 2.5, 3.0])
    np.testing.assert_array_equal(as_vector(np.array([1, 2, 3], dtype=np.int8), 3, "x"), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(as_vector(np.array([1, 2, 3], dtype=object), 3, "x"), [1.0, 2.0, 3.0])
    a = np.arange(3.0)
    assert as_vector(a, 3, "x") is a  # no copy of a float64 array


# ------------------------------------------------------------------ file arguments of the log readers
# play, plot, identify, validate, bench: a wrong file or value is exit status 2 and one stderr line
# (in this process, through ``youbot``'s main: an uncaught exception fails the test as an error).


def _youbot(capsys, *argv: str) -> tuple[int, str, list[str]]:
    """``youbot ARGV`` in this process: (exit status, stdout, stderr lines); asserts no traceback."""
    from control.apps.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's usage errors
        code = 0 if exc.code is None else int(exc.code)
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    return code, out.out, out.err.strip().splitlines()


def _refused(capsys, fragment: str, *argv: str) -> list[str]:
    code, _, err = _youbot(capsys, *argv)
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"youbot {argv[0]}: error: ") and fragment in err[0], err[0]
    return err


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory) -> dict:
    """The arrays of a short closed-loop log (5 joints, 0.5 s; no controller run)."""
    import numpy as np

    from viz_logs import synthetic_log

    path = synthetic_log(tmp_path_factory.mktemp("sim"), "fixed", duration=0.5, dt=0.01)
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def recording() -> dict:
    """A (t, q, tau) recording of the 5-joint arm inside its limits, 0.4 s at 500 Hz."""
    import numpy as np

    import youbot_model as ym

    m = ym.load("fixed").model
    t = np.arange(200) / 500.0
    mid = (m.lowerPositionLimit + m.upperPositionLimit) / 2
    q = mid + 0.2 * np.sin(2 * np.pi * t[:, None] + np.arange(5))
    return {"t": t, "q": q, "tau": np.cos(t[:, None] + np.arange(5))}


def _save(path, arrays, **change):
    import numpy as np

    np.savez(path, **{**arrays, **change})
    return str(path)


READERS = (("play", "--html", "page.html"), ("plot", "--out", "figures"), ("identify", "--out", "p.yaml"))


@pytest.mark.parametrize("tool", READERS, ids=[r[0] for r in READERS])
def test_a_npy_renamed_npz_exits_2(tool, recording, tmp_path, capsys):
    import numpy as np

    np.save(tmp_path / "x.npy", recording["q"])
    (tmp_path / "x.npy").rename(tmp_path / "x.npz")
    _refused(capsys, "a single .npy array, not a .npz archive", tool[0], str(tmp_path / "x.npz"), tool[1],
             str(tmp_path / tool[2]))  # fmt: skip
    assert not (tmp_path / tool[2]).exists()


@pytest.mark.parametrize("tool", READERS, ids=[r[0] for r in READERS])
@pytest.mark.parametrize("kind", ["text", "complex"])
@pytest.mark.parametrize("layout", ["recording", "closed-loop"])
def test_text_or_complex_positions_are_refused(tool, kind, layout, recording, sim_log, tmp_path, capsys):
    """``q`` as strings ("1.5") or complex numbers was converted (the imaginary part dropped)."""
    arrays = recording if layout == "recording" else sim_log
    q = arrays["q"].astype(str) if kind == "text" else arrays["q"] + 1e-3j
    log = _save(tmp_path / "log.npz", arrays, q=q)
    _refused(capsys, "field 'q': expected real numbers", tool[0], log, tool[1], str(tmp_path / tool[2]))


def test_zero_effort_limits_are_refused_by_plot(sim_log, tmp_path, capsys):
    log = _save(tmp_path / "log.npz", sim_log, effort_limit=0 * sim_log["effort_limit"])
    _refused(capsys, "field 'effort_limit': expected torque limits > 0", "plot", log, "--out",
             str(tmp_path / "f"))
    assert not list((tmp_path).glob("f/*"))


def test_playback_refuses_a_non_finite_sample_naming_its_index_and_time(sim_log, tmp_path, capsys):
    q = sim_log["q"].copy()
    q[30, 2] = float("nan")
    log = _save(tmp_path / "log.npz", sim_log, q=q)
    _refused(capsys, "field 'q': non-finite value at sample 30 of 51 (t = 0.3 s)", "play", log, "--html",
             str(tmp_path / "p.html"))  # fmt: skip
    assert not (tmp_path / "p.html").exists()


@pytest.mark.parametrize("target", ["/proc/x.json", "/no/such/folder/x.json", "."])
def test_bench_refuses_an_unwritable_json_before_any_work(target, capsys):
    code, out, err = _youbot(capsys, "bench", "--quick", "--json", target)
    assert code == 2 and out == "" and len(err) == 1, err  # no progress line: nothing was run
    assert err[0].startswith(f"youbot bench: error: --json {target}: "), err


@pytest.mark.parametrize(("argv", "fragment"), [
    (["--repeat", "1000000000000"], "more than the 3600 s one run may take"),
    (["--repeat", "2000000", "--base", "fixed"], "an estimated 5e+03 s"),
    (["--sim-duration", "1e9"], "in (0, 600]"),
    (["--sim-duration", "601"], "'601'"),
    (["--profile", "-1"], "'-1'"),
    (["--scaling", "--repeat", "400000"], "more than the 3600 s"),
])  # fmt: skip
def test_bench_options_are_checked_against_the_time_budget_first(argv, fragment, capsys):
    code, out, err = _youbot(capsys, "bench", *argv)
    assert code == 2 and out == "" and len(err) == 1 and fragment in err[0], err


def test_bench_budget_estimate_is_linear_in_its_options():
    from control.apps.bench import REPEAT_COST_S, SIM_COST, estimated_seconds

    assert estimated_seconds(1000, 10.0, 2) == pytest.approx(2000 * REPEAT_COST_S + 10.0 * SIM_COST)
    assert estimated_seconds(1000, 10.0, 2, rounds=6) == pytest.approx(6 * estimated_seconds(1000, 10.0, 2))


@pytest.mark.parametrize("states", ["1000000000", "100001", "0"])
def test_validate_states_is_bounded(states, capsys):
    _refused(capsys, f"expected an integer in 1..100000, got '{states}'", "validate", "--states", states)
