"""Every tool refuses a user's mistake with exit status 2 and one line on stderr.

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
    return 0 if code is None else int(code)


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


# ------------------------------------------------------------------ up-front budgets (simulate, sweep)


def test_simulate_refuses_a_log_over_the_memory_budget_before_the_run(capsys):
    # 86400 s at 1 kHz used to allocate ~60 GB of log; now one line with the estimate and the budget
    err = _refused(capsys, "about 60.3 GB of memory, more than the 2 GB memory budget", "simulate", "frantic",
                   "--duration", "86400")  # fmt: skip
    assert "--force" in err[0] and "86400 s at period 0.001 s" in err[0]


def test_the_log_size_estimate_matches_a_real_log_and_force_passes_the_budget(monkeypatch, capsys):
    import math

    import numpy as np

    import youbot_model as ym
    from control.experiments import scenarios
    from control.sim.budget import log_bytes

    for name, robot, nv, controller in (("frantic", None, 5, None), ("frantic", "panda", 7, None),
                                        ("hold", None, 5, "thesis-fln")):  # fmt: skip
        kw = {"robot": robot} if robot else {}
        res = scenarios.run_scenario(name, duration=0.5 if controller else 0.2, controller=controller, **kw)
        n, (m, p) = len(res.log["t"]), res.log["weights"].shape
        held = sum(v.nbytes for v in res.log.values() if isinstance(v, np.ndarray))
        assert p > 0 and m == math.ceil(n / 50)  # the weights are logged every 50 periods
        # the measured constants, the logged weights and their times included
        assert log_bytes(n, nv, p, m) == pytest.approx(held, rel=0.05), (name, robot, controller)
    assert p == 5275  # the thesis' FLN controller's weights: 766 kB held, 349 kB without them
    with pytest.raises(ym.OptionError, match=r"about 1\.38 MB of memory, more than the 1 MB memory budget"):
        scenarios.run_scenario("hold", duration=2.0, memory_budget=1e6)  # 2002 x 688 B (no weights)
    # 502 rows x 688 B + 11 weight vectors x 5276 x 8 B = 809,664 B (it was 349 kB, admitted)
    with pytest.raises(ym.OptionError, match=r"5 joints and 5275 weights .* about 810 kB of memory, more"):
        scenarios.run_scenario("hold", duration=0.5, controller="thesis-fln", memory_budget=5e5)
    assert scenarios.run_scenario("hold", duration=0.01, memory_budget=math.inf).metrics["stable"]
    seen = {}
    monkeypatch.setattr(scenarios, "run_scenario", lambda *a, **kw: seen.update(kw) or (_ for _ in ()).throw(
        ym.OptionError("stop here")))  # fmt: skip
    _refused(capsys, "stop here", "simulate", "frantic", "--duration", "86400", "--force")
    assert seen["memory_budget"] == math.inf and seen["duration"] == 86400.0


def test_sweep_refuses_a_huge_design_before_building_it(monkeypatch, capsys):
    from control.experiments.sweep import design

    class NotBuilt:
        def __init__(self, *a, **kw):
            raise AssertionError("a run of the design was built")

    monkeypatch.setattr(design, "RunSpec", NotBuilt)  # `--sample 1e9 --dry-run` used to hang building
    _refused(capsys, "--sample 1000000000: 1e+09 runs, more than the budget of 100000 runs (--force goes "
             "past it)", "sweep", "--sample", "1000000000", "--dry-run")  # fmt: skip
    _refused(capsys, "the grid: 4e+09 runs, more than the budget of 100000 runs", "sweep", "--bandwidth",
             "5:2000:1000000000", "--dry-run")  # fmt: skip
    # the time: 2 gains x 100 bandwidths x 2 periods, 1e4 s each at 1 and 2.5 ms
    err = _refused(capsys, "the grid: 400 runs of duration 10000 s are estimated at", "sweep", "--bandwidth",
                   "5:2000:100", "--duration", "10000", "--dry-run")  # fmt: skip
    assert "of run time (one CPU), more than the 24 h budget (--force goes past it)" in err[0]


def test_a_grid_count_of_hundreds_of_digits_is_one_line_not_an_overflow(capsys):
    from control.experiments.sweep import design as d
    from youbot_model.budget import check_memory, format_count
    from youbot_model.exceptions import OptionError

    huge = "9" * 400  # `--bandwidth 5:2000:<400 digits>` used to end in "OverflowError: int too large"
    err = _refused(capsys, "bandwidth_rad_s: expected a count N of at most 1000000000 in LO:HI:N, got N = "
                   "1e+400", "sweep", "--bandwidth", f"5:2000:{huge}", "--dry-run")  # fmt: skip
    assert huge not in err[0]
    _refused(capsys, "got N = 1000000001", "sweep", "--bandwidth", "5:2000:1000000001", "--dry-run")
    # the budget's message of a design built in code, not parsed (2 gains x 10**400 x 2 periods)
    with pytest.raises(OptionError, match=r"the grid: 4e\+400 runs, more than the budget of 100000 runs"):
        d.check_design({"bandwidth_rad_s": d.Span(5.0, 2000.0, 10**400)})
    # the shared count format, by hand: exact below the bound, else 3 significant digits
    assert [format_count(n) for n in (0, 12, 10**15 - 1, 10**15, 4 * 10**9 + 1, 10**400)] == [
        "0", "12", "999999999999999", "1e+15", "4000000001", "1e+400"]  # fmt: skip
    assert format_count(-25 * 10**4999) == "-2.5e+5000"  # past str()'s 4300 digits too
    assert format_count(4 * 10**9, exact_below=1e6) == "4e+09" and format_count(float("inf")) == "inf"
    with pytest.raises(OptionError, match=r"1e\+400 × 1 kB is about inf B of memory"):  # not an OverflowError
        check_memory(10**400, 1000.0, "a count of 400 digits")


def test_sweep_design_size_and_time_by_hand_and_force_goes_past(capsys):
    import numpy as np

    from control.experiments.sweep import design as d

    axes = {"gains": ("inertia", "diagonal"), "bandwidth_rad_s": d.Span(10.0, 100.0, 3),
            "period_s": (1e-3, 2e-3)}
    assert d.design_size(axes) == 2 * 3 * 2 == len(d.grid(axes))
    assert d.design_size(axes, sample=7) == 7
    by_hand = 12 * (d.RUN_COST_S + 2.0 * (1000 + 500) / 2 * d.STEP_COST_S)
    assert d.estimated_seconds(axes, duration_s=2.0) == pytest.approx(by_hand)
    log_uniform = {"period_s": d.Span(1e-3, 1e-2, 0, log=True)}  # E[1/T] = (1/lo - 1/hi) / ln(hi/lo)
    assert d.estimated_seconds(log_uniform, sample=1, duration_s=1.0) == pytest.approx(
        d.RUN_COST_S + 900 / np.log(10) * d.STEP_COST_S)
    d.check_design({"bandwidth_rad_s": d.Span(5.0, 2000.0, 10**9)}, force=True)  # no error: forced
    code, out, err = _youbot(capsys, "sweep", "--bandwidth", "5:2000:100", "--duration", "10000", "--dry-run",
                             "--force")  # fmt: skip
    assert code == 0 and out.startswith("400 runs") and not err


@pytest.mark.parametrize("states", ["1000000000", "100001", "0"])
def test_identify_states_is_bounded_as_validate_states(states, capsys, tmp_path):
    # --states used to take any positive integer (1e9 random states: hours of model checks)
    _refused(capsys, f"argument --states: expected an integer in 1..100000, got '{states}'", "identify",
             str(tmp_path / "log.npz"), "--states", states)  # fmt: skip


def test_identify_and_validate_share_one_states_converter():
    import argparse

    import control.apps.identify as identify
    import control.apps.validate as validate
    from control.apps import parser

    # one public converter (identify used to define its own copy of validate's private one)
    assert identify.state_count is validate.state_count is parser.state_count
    assert not hasattr(identify, "_STATES") and not hasattr(validate, "_STATES")
    assert validate.MAX_STATES == parser.MAX_STATES == 100_000
    assert parser.state_count("100000") == 100_000 and parser.state_count("1") == 1
    for bad in ("0", "100001", "1.5", "x"):
        message = f"expected an integer in 1..100000, got '{bad}'$"
        with pytest.raises(argparse.ArgumentTypeError, match=message):
            parser.state_count(bad)


def test_identify_help_and_docs_say_both_things_force_does(capsys):
    from pathlib import Path

    code, out, _ = _youbot(capsys, "identify", "--help")
    text = " ".join(out.split())
    assert code == 0
    assert "--force does two things here: a failed check of the recording" in text
    assert "becomes a warning" in text and "goes past the 2 GB memory budget" in text
    assert "memory budget (about 430 s; --force goes past it)" in text  # on --duration itself
    docs = (Path(__file__).resolve().parents[1] / "docs" / "commands.md").read_text(encoding="utf-8")
    section = " ".join(docs.split("\n## identify\n", 1)[1].split("\n## ", 1)[0].split())
    assert "`--force` does two things here" in section and "goes past the 2 GB memory budget" in section


def test_identify_synthesize_duration_is_held_to_the_memory_budget(tmp_path, capsys, monkeypatch):
    import control.apps.identify as app
    from youbot_model.exceptions import OptionError

    out = tmp_path / "syn"
    _refused(capsys, "--duration 1e+09 s of synthetic data at 1 kHz (samples): 1000000000000 × 4.6 kB is "
             "about", "identify", "--synthesize", str(out), "--duration", "1e9")  # fmt: skip
    syn = ("identify", "--synthesize", str(out), "--duration")
    _refused(capsys, "more than the 2 GB memory budget", *syn, "500")
    assert not out.exists()  # refused before anything was written

    def reached(*args, **kwargs):
        raise OptionError("synthesize reached")

    monkeypatch.setattr(app, "synthesize", reached)
    _refused(capsys, "synthesize reached", *syn, "500", "--force")
    _refused(capsys, "synthesize reached", *syn, "400")
