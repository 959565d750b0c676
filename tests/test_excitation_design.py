"""``youbot identify design``: the optimal excitation, its limits, its file and its playback.

Independent checks: the series' derivatives against finite differences, the limits from the URDF
and the effort by ``pinocchio.rnea`` here in the test, the condition number recomputed here from
the written file, the table's interpolation against the series.  The design runs at a small
budget (8 SLSQP iterations, one start, 200 Hz): the figures of the full default budget are in
docs/identification.md ("Designing an excitation").
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.apps.cli import main
from control.core.trajectories.design import COULOMB_WIDTH, design_excitation, design_limits, write_design
from control.core.trajectories.periodic import FourierExcitation, load_trajectory, write_trajectory
from youbot_model import dynamics
from youbot_model.exceptions import LogError, OptionError, ShapeError

MARGIN, AMAX, EFFORT = 0.1, 3.0, 0.9  # the design's defaults, restated: the limits below are the URDF's


@pytest.fixture(scope="module")
def youbot():
    return ym.load_robot("youbot").model


@pytest.fixture(scope="module")
def design(youbot):
    # measured at this budget: designed 7.84, random median 62.6 (seeds 0..2): 8.0x lower
    return design_excitation(youbot, 10.0, 5, iterations=8, starts=1, randoms=3, rate=200.0)


@pytest.fixture(scope="module")
def written(design, tmp_path_factory):
    path = tmp_path_factory.mktemp("design") / "design.csv"
    return write_design(design, path, {"condition": {"frantic": 1.0}, "robot": "youbot"})


def _table(path):
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    n = (data.shape[1] - 1) // 3
    return data[:, 0], data[:, 1 : 1 + n], data[:, 1 + n : 1 + 2 * n], data[:, 1 + 2 * n :]


def test_series_derivatives_are_those_of_its_position():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(2, 3, 4))
    ex = FourierExcitation.rest_to_rest(rng.normal(size=3), a, b, 7.0)
    t, h = rng.uniform(0.0, 20.0, 40), 1e-5
    s, up, down = ex.sample_many(t), ex.sample_many(t + h), ex.sample_many(t - h)
    np.testing.assert_allclose((up.q - down.q) / (2 * h), s.dq, atol=1e-8)
    np.testing.assert_allclose((up.dq - down.dq) / (2 * h), s.ddq, atol=1e-7)
    one = ex.sample(float(t[5]))
    np.testing.assert_allclose(one.q, s.q[5], rtol=0, atol=1e-14)
    rest = ex.sample(0.0)  # at rest at t = 0 and every period, by the two eliminated coefficients
    assert np.abs(rest.dq).max() < 1e-13 and np.abs(rest.ddq).max() < 1e-13 and ex.rest_error < 1e-13
    np.testing.assert_allclose(ex.sample(3 * 7.0).q, rest.q, atol=1e-12)


def test_the_design_starts_at_rest_and_is_one_period(design):
    s0, sT = design.sample(0.0), design.sample(design.period)
    assert np.abs(s0.dq).max() < 1e-12 and np.abs(s0.ddq).max() < 1e-12
    np.testing.assert_allclose(sT.q, s0.q, atol=1e-12)
    assert design.times[0] == 0.0 and design.times[-1] == design.period and design.times.size == 2001


def test_every_written_sample_is_inside_every_limit(youbot, written):
    _, q, dq, ddq = _table(written[0])
    m = youbot
    span = m.upperPositionLimit - m.lowerPositionLimit
    lo, hi = m.lowerPositionLimit + MARGIN * span, m.upperPositionLimit - MARGIN * span
    assert np.all(q >= lo) and np.all(q <= hi)
    assert np.all(np.abs(dq) <= m.velocityLimit)
    assert np.all(np.abs(ddq) <= AMAX)
    data = m.createData()
    tau = np.array([pin.rnea(m, data, *x) for x in zip(q, dq, ddq, strict=True)])
    tau += m.damping * dq + m.friction * np.sign(dq)
    assert np.all(np.abs(tau) <= EFFORT * m.effortLimit)
    # the limits bind: the design is not inside because it barely moves
    assert np.max(np.abs(tau) / (EFFORT * m.effortLimit)) > 0.8
    assert np.max(np.abs(dq) / m.velocityLimit) > 0.8


def test_the_result_checks_its_own_residuals(design):
    again = design.check()
    assert again.inside()
    for kind in ("position", "velocity", "acceleration", "effort"):
        np.testing.assert_allclose(getattr(again, kind), getattr(design.margins, kind), rtol=1e-12)
        assert np.all(getattr(again, kind) >= 0.0)


def _condition(model, q, dq, ddq):
    """[Y_b, Y_F] stacked, columns at unit norm, the condition number by numpy (independent of the module)."""
    bp = dynamics.base_parameters(model)
    data = model.createData()
    rows = []
    for x in zip(q, dq, ddq, strict=True):
        Y = pin.computeJointTorqueRegressor(model, data, *x)[:, bp.independent]
        rows.append(np.hstack([Y, np.diag(x[1]), np.diag(np.tanh(x[1] / 1e-3))]))
    A = np.vstack(rows)
    return np.linalg.cond(A / np.linalg.norm(A, axis=0))


def test_designed_condition_is_3x_lower_than_random(youbot, design, written):
    _, q, dq, ddq = _table(written[0])
    kappa = _condition(youbot, q, dq, ddq)
    assert kappa == pytest.approx(design.condition, rel=1e-6)
    assert design.random_condition >= 3.0 * design.condition, (design.condition, design.random_conditions)
    assert COULOMB_WIDTH == 1e-3  # youbot identify's default width (youbot_model.identify.COULOMB_WIDTH)
    side = json.loads(written[1].read_text())
    assert side["condition"]["designed"] == design.condition and side["condition"]["frantic"] == 1.0
    assert side["period_s"] == 10.0 and side["harmonics"] == 5 and side["robot"] == "youbot"
    np.testing.assert_allclose(side["a"], design.excitation.a, rtol=0, atol=0)


def test_random_excitations_are_scaled_into_the_same_limits(youbot):
    from control.core.trajectories.design import fit_into_limits, limit_margins, random_excitation

    lim = design_limits(youbot)
    times = np.linspace(0.0, 10.0, 1001)
    start = random_excitation(5, 10.0, 5, 1, 0.5 * (lim.lower + lim.upper))
    ex, k = fit_into_limits(youbot, start, times, lim, largest=math.inf)
    m = limit_margins(youbot, ex.sample_many(times), lim)
    assert m.inside() and k > 0.0
    assert max(f for f, _ in m.usage.values()) > 0.999  # as large as the limits allow
    bigger = ex.scaled(1.01)
    assert not limit_margins(youbot, bigger.sample_many(times), lim).inside()


def test_the_table_round_trips_and_interpolates_the_series(design, written):
    ref = load_trajectory(written[0])
    assert ref.period == pytest.approx(design.period, abs=1e-12) and ref.n == 5
    nodes = design.times[::37]
    for a, b in zip(ref.sample_many(nodes), design.sample_many(nodes), strict=True):
        np.testing.assert_array_equal(a, b)  # 17 digits: the same doubles
    h = design.times[1] - design.times[0]
    mids = design.times[:-1] + 0.37 * h
    got, true = ref.sample_many(mids), design.sample_many(mids)
    # Hermite error h^4/384 max|q''''| with |q''''| <= sum_l a_l w_l^3 (and one more w for dq)
    w = design.excitation.omega_f * np.arange(1, 6)
    amp = np.hypot(design.excitation.a, design.excitation.b)
    d4, d5 = (amp * w**3).sum(axis=1), (amp * w**4).sum(axis=1)
    assert np.all(np.abs(got.q - true.q) <= h**4 / 384 * d4 + 1e-13)
    assert np.all(np.abs(got.dq - true.dq) <= h**4 / 384 * d5 + 1e-12)
    assert np.all(np.abs(got.ddq - true.ddq) <= h**2 / 8 * d4 + 1e-12)
    later = ref.sample_many(mids + 3 * design.period)  # repeated periodically
    np.testing.assert_allclose(later.q, got.q, atol=1e-9)
    np.testing.assert_array_equal(ref.sample(0.3).q, ref.sample_many([0.3]).q[0])


@pytest.mark.parametrize(("text", "fragment"), [
    (None, "cannot read"),
    ("", "empty file"),
    ("t,q1,dq1\n0,0,0\n", "expected the header"),
    ("t,q1,dq1,ddq1\n0,0,0,0\n", "at least 2 data rows"),
    ("t,q1,dq1,ddq1\n0,0,0,0\n1,0,0\n", "data row 2 has 3 values"),
    ("t,q1,dq1,ddq1\n0,0,0,0\n1,x,0,0\n", "data row 2"),
    ("t,q1,dq1,ddq1\n0,0,0,0\n1,nan,0,0\n", "non-finite"),
    ("t,q1,dq1,ddq1\n0,0,0,0\n0,0,0,0\n", "increase strictly"),
    ("t,q1,dq1,ddq1\n0,0,0,0\n1,0.5,0,0\n", "not one period"),
])  # fmt: skip
def test_bad_tables_raise_log_errors_naming_the_file(tmp_path, text, fragment):
    path = tmp_path / "bad.csv"
    if text is not None:
        path.write_text(text)
    with pytest.raises(LogError, match=fragment) as exc:
        load_trajectory(path)
    assert str(path) in str(exc.value)


def test_write_trajectory_refuses_a_json_name_and_writes_atomically(design, tmp_path):
    with pytest.raises(OptionError, match="CSV"):
        write_design(design, tmp_path / "x.json")
    path = tmp_path / "t.csv"
    path.write_text("previous")
    with pytest.raises(ShapeError):
        write_trajectory(path, [0.0, 1.0], design.sample_many([0.0]))  # wrong shapes: nothing written
    assert path.read_text() == "previous"


def test_simulate_plays_the_table(written, tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["simulate", "frantic", "--trajectory", str(written[0]), "--duration", "0.5", "--perturb", "0"]
    assert main([*argv, "--out", str(out)]) == 0
    log = np.load(out / "log.npz")
    ref = load_trajectory(written[0]).sample_many(log["t"])
    np.testing.assert_allclose(log["q_d"], ref.q, atol=1e-12)  # the run followed the table, not frantic
    np.testing.assert_allclose(log["q"][0], ref.q[0], atol=1e-12)  # and started on it
    assert main(["simulate", "hold", "--trajectory", str(written[0])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("youbot simulate: error: --trajectory"), err


def test_the_command_designs_for_another_arm(tmp_path, capsys):
    out = tmp_path / "ur5.csv"
    argv = ["identify", "design", "--robot", "ur5", "--iterations", "3", "--starts", "1", "--randoms", "2",
            "--rate", "100", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    for key in ("condition designed", "condition random median", "condition frantic", "limits used"):
        assert key in text, text
    t, q, dq, ddq = _table(out)
    model = ym.load_robot("ur5").model
    assert q.shape == (1001, 6) and t[-1] == 10.0
    assert np.all(np.abs(dq) <= model.velocityLimit) and np.all(np.abs(ddq) <= 3.0)
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["robot"] == "ur5" and math.isfinite(side["condition"]["frantic"])


@pytest.mark.parametrize("argv", [
    ["--period", "0"], ["--robot", "no/such/arm.urdf"], ["--robot", "nosuch"], ["--harmonics", "1"],
    ["--out", "x.json"], ["--margin", "0.5"], ["--rate", "1e9"], ["--effort-scale", "0"],
    ["--period", "1e308", "--rate", "10"], ["--out", "."], ["--out", "missing/x.csv"],
    ["--amax", "1e-300", "--iterations", "1", "--starts", "1", "--randoms", "1", "--rate", "100"],
])  # fmt: skip
def test_the_command_refuses_bad_options_in_one_line(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        status = main(["identify", "design", *argv])
    except SystemExit as exc:  # argparse's own errors
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("youbot identify design: error: "), err
    assert not list(tmp_path.iterdir())  # nothing written


def test_the_two_words_name_the_program(capsys):
    from control.apps import cli

    assert cli.program(["identify", "design", "--seed", "1"]) == "youbot identify design"
    assert cli.program(["identify", "log.npz"]) == "youbot identify"  # the lead's command is untouched
    assert cli.routed(["identify", "design", "--seed", "1"]) == ["identify-design", "--seed", "1"]
    with pytest.raises(SystemExit) as exc:
        main(["identify", "design", "--help"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith("usage: youbot identify design ")


def test_run_scenario_takes_a_reference_for_frantic_only(written):
    from control.experiments.scenarios import run_scenario

    ref = load_trajectory(written[0])
    with pytest.raises(OptionError, match="frantic"):
        run_scenario("hold", reference=ref)
    with pytest.raises(OptionError, match="moves 5 joints"):
        run_scenario("frantic", robot="ur5", reference=ref, duration=0.01)
