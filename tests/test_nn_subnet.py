"""The learned residual subnet of AdaptiveController and the Stribeck plant friction.

* one step of the Lewis–Yeşildirek–Liu tuning laws written here by hand from the paper
  (Lewis, Yeşildirek & Liu 1996, IEEE TNN 7(2), the weight tuning theorem without the robustifying term, with
  the constant output scaling S of control.core.adaptive) against the Python and the compiled code;
* the compiled kernel against the Python code over many steps, the NN on;
* boundedness of every weight over a long noise-free closed-loop run;
* option validation;
* the Stribeck friction of PinocchioPlant against its formula (and its compiled kernel against
  its Python code);
* ``tools/simulate.py frantic --controller adaptive-nn``.
"""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.core import fastpath
from control.core.adaptive import SUBNET_TORQUES_NN, AdaptiveController
from control.experiments.scenarios import frantic_reference, run_scenario
from control.sim.plants import STRIBECK_STATIC_RATIO, STRIBECK_VELOCITY, PinocchioPlant
from youbot_model.exceptions import OptionError, UnknownNameError
from youbot_model.perturb import perturbed_model

ROOT = Path(__file__).resolve().parents[1]
DT = 1e-3
needs_kernel = pytest.mark.skipif(not fastpath.available(), reason=fastpath.REASON or "no kernel")


@functools.cache
def _robot():
    return ym.load("fixed", "kuka")


def _controller(fast: bool, **kw) -> AdaptiveController:
    m = _robot().model
    return AdaptiveController(m, init=perturbed_model(m, 0.5, 0), fast=fast, **{"nn_hidden": 6, **kw})


def _state(seed: int = 3):
    """A sample of the frantic reference and a measured state near it (no torque saturates)."""
    m = _robot().model
    s = frantic_reference(m).sample(2.345)
    rng = np.random.default_rng(seed)
    return s.q + 1e-4 * rng.standard_normal(m.nv), s.dq + 2e-3 * rng.standard_normal(m.nv), s


#: the documented defaults (README "learned residual subnet", AdaptiveOptions): s_v [rad/s],
#: the q̈_d scale [rad/s²], T_d [s]
VELOCITY_SCALE, ACCEL_SCALE, DAMPING_TIME = 0.05, 3.0, 0.01


def _documented_normalisation(damping_time: float = DAMPING_TIME):
    """(c, s, S) built here from their definitions, not read from the controller: c, s the centre
    and half-width of the joint ranges for q and q_d (0 and s_v = 0.05 rad/s for the velocities,
    0 and 3 rad/s² for q̈_d); S = diag M̂(q_c) + T_d·diag(d), M̂ the controller's initial inertia
    model (the perturbed one of :func:`_controller`) at the centre, d the URDF's viscous
    coefficients."""
    m = _robot().model
    lo, hi = np.array(m.lowerPositionLimit), np.array(m.upperPositionLimit)
    assert np.isfinite(lo).all() and np.isfinite(hi).all() and (hi > lo).all()  # every joint limited
    q_c, q_s = (lo + hi) / 2, (hi - lo) / 2
    n, z = m.nv, np.zeros(m.nv)
    center = np.concatenate([q_c, z, q_c, z, z])
    scale = np.concatenate([q_s, np.full(n, VELOCITY_SCALE), q_s, np.full(n, VELOCITY_SCALE),
                            np.full(n, ACCEL_SCALE)])  # fmt: skip
    believed = perturbed_model(m, 0.5, 0)
    M_c = pin.crba(believed, believed.createData(), q_c)
    S = np.diag(M_c) + damping_time * np.array(m.damping)
    return center, scale, S


def test_normalisation_and_output_scaling_match_their_definitions():
    center, scale, S = _documented_normalisation()
    c = _controller(False)
    np.testing.assert_allclose(c.nn_center, center, rtol=0, atol=1e-15)
    np.testing.assert_allclose(c.nn_scale, scale, rtol=1e-15, atol=0)
    np.testing.assert_allclose(c.nn_output_scale, S, rtol=1e-12, atol=0)
    d_term = DAMPING_TIME * np.array(_robot().model.damping)
    assert d_term[-1] > 0.9 * S[-1]  # the wrist's S is its damping term (d/M₅₅ ≈ 2.6e3 s⁻¹)
    _, _, S0 = _documented_normalisation(0.0)  # nn_damping_time = 0: S = diag M̂(q_c)
    c0 = _controller(False, nn_damping_time=0.0)
    np.testing.assert_allclose(c0.nn_output_scale, S0, rtol=1e-12, atol=0)
    np.testing.assert_allclose(S - S0, d_term, rtol=1e-9, atol=0)


def _by_hand(c: AdaptiveController, W, V, q, dq, q_d, dq_d, ddq_d, r, dt):
    """f̂ and the Euler step of the two laws, from the paper's formulas (numpy, no code shared):
    x̄ = [1; (x − c)/s] (velocities through tanh), σ = [1; sigmoid(V̂ᵀx̄)], f̂ = Ŵᵀσ,
    Ŵ̇ = F [σ rᵀ − σ′V̂ᵀx̄ rᵀ − κ‖r‖Ŵ] S,  V̂̇ = G [x̄ (σ′ᵀŴ r)ᵀ − κ‖r‖V̂]; c, s and S from
    :func:`_documented_normalisation`, not from ``c``."""
    o = c.options
    n = c.nv
    center, scale, S_diag = _documented_normalisation()
    x = np.concatenate([q, dq, q_d, dq_d, ddq_d])
    xn = (x - center) / scale
    xn[n:2 * n] = np.tanh(xn[n:2 * n])
    xn[3 * n:4 * n] = np.tanh(xn[3 * n:4 * n])
    xbar = np.concatenate([[1.0], xn])
    z = V.T @ xbar
    sig = np.concatenate([[1.0], 1.0 / (1.0 + np.exp(-z))])
    f_hat = W.T @ sig
    L = V.shape[1]
    dsig = np.zeros((L + 1, L))  # ∂σ/∂z: the bias row zero
    dsig[1:, :] = np.diag(sig[1:] * (1.0 - sig[1:]))
    S = np.diag(S_diag)
    nr = np.linalg.norm(r)
    W_dot = o.nn_gain_w * (np.outer(sig, r) - dsig @ np.outer(V.T @ xbar, r) - o.nn_kappa * nr * W) @ S
    V_dot = o.nn_gain_v * (np.outer(xbar, dsig.T @ W @ r) - o.nn_kappa * nr * V)
    return f_hat, W + dt * W_dot, V + dt * V_dot


@pytest.mark.parametrize("fast", [False, pytest.param(True, marks=needs_kernel)])
def test_one_step_of_the_tuning_laws_by_hand(fast):
    c = _controller(fast, nn_bound=None, nn_v_bound=None, nn_kappa=0.3)
    assert c.compiled == fast
    rng = np.random.default_rng(7)
    c.nn_W[:] = 0.02 * rng.standard_normal(c.nn_W.shape)  # in place: the kernel holds the arrays
    c.nn_V[:] = rng.standard_normal(c.nn_V.shape)
    W0, V0 = c.nn_weights
    q, dq, s = _state()
    tau = c.torque(q, dq, s.q, s.dq, s.ddq, DT)
    info = c.info
    assert not info.saturated.any()
    r = (s.q - q) * c.gains.lam + (s.dq - dq)
    np.testing.assert_allclose(info.r, r, rtol=0, atol=1e-15)
    f_hat, W1, V1 = _by_hand(c, W0, V0, q, dq, s.q, s.dq, s.ddq, r, DT)
    assert np.abs(f_hat).max() > 1e-3  # a non-trivial output
    np.testing.assert_allclose(info.subnets["nn"], f_hat, rtol=0, atol=1e-13)
    np.testing.assert_allclose(c.last_subnet_torques()[-1], f_hat, rtol=0, atol=1e-13)
    np.testing.assert_allclose(sum(info.subnets.values()), tau, rtol=0, atol=1e-12)  # the NN is in τ
    W, V = c.nn_weights
    assert np.abs(W1 - W0).max() > 1e-9 and np.abs(V1 - V0).max() > 1e-9  # both layers moved
    np.testing.assert_allclose(W, W1, rtol=0, atol=1e-15)
    np.testing.assert_allclose(V, V1, rtol=0, atol=1e-14)
    assert tuple(c.info.subnets) == SUBNET_TORQUES_NN == c.subnet_names


def test_initial_weights_output_zero_and_reset_restores_them():
    c = _controller(False)
    W, V = c.nn_weights
    assert not W.any() and W.shape == (7, 5) and V.shape == (26, 6)
    assert np.isclose(V.std(), c.options.nn_init_std, rtol=0.3)  # seeded N(0, std²)
    np.testing.assert_array_equal(V, _controller(False).nn_weights[1])
    q, dq, s = _state()
    c.torque(q, dq, s.q, s.dq, s.ddq, DT)
    np.testing.assert_array_equal(c.info.subnets["nn"], np.zeros(5))
    for _ in range(3):
        c.torque(q, dq, s.q, s.dq, s.ddq, DT)
    assert c.nn_W.any()
    c.reset()
    np.testing.assert_array_equal(c.nn_W, W)
    np.testing.assert_array_equal(c.nn_V, V)


@needs_kernel
@pytest.mark.parametrize("record", [True, False])
def test_compiled_equals_python_over_many_steps(record):
    fast, slow = _controller(True, record_subnets=record), _controller(False, record_subnets=record)
    assert fast.compiled and not slow.compiled
    ref = frantic_reference(_robot().model)
    rng = np.random.default_rng(11)
    worst = 0.0
    for k in range(3000):
        s = ref.sample(k * DT)
        q, dq = s.q + 1e-3 * rng.standard_normal(5), s.dq + 2e-2 * rng.standard_normal(5)
        a = fast.torque(q, dq, s.q, s.dq, s.ddq, DT)
        b = slow.torque(q, dq, s.q, s.dq, s.ddq, DT)
        worst = max(worst, float(np.abs(a - b).max()))
    assert worst < 1e-12
    for x, y in zip(fast.nn_weights, slow.nn_weights, strict=True):
        assert np.abs(y).max() > 1e-3
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.weights_vector, slow.weights_vector, rtol=0, atol=1e-12)
    if record:
        np.testing.assert_allclose(fast.last_subnet_torques(), slow.last_subnet_torques(), rtol=0, atol=1e-12)


@needs_kernel
def test_weights_stay_bounded_over_a_long_noise_free_run():
    """60 s of frantic with ±50 % parameter error and Stribeck friction: every weight bounded,
    the NN weights settled (their norms move < 5 % over the last 20 s), the error small."""
    from control.experiments.scenarios import NN_OPTIONS, get, make_controller
    from control.sim.plants import make_plant
    from control.sim.simulation import SimConfig, simulate

    robot = _robot()
    setup = get("frantic").build(robot)
    ctrl = make_controller("adaptive-nn", robot.model, perturbed_model(robot.model, 0.5, 0), DT, False)
    assert ctrl.compiled and ctrl.options.nn_hidden == NN_OPTIONS["nn_hidden"]
    norms = []

    def watch(t, q, dq, tau):
        norms.append((t, np.linalg.norm(ctrl.nn_W), np.linalg.norm(ctrl.nn_V)))

    plant = make_plant("pinocchio", robot, friction="stribeck")
    res = simulate(plant, ctrl, setup.reference, SimConfig(duration=60.0, log_every=10, progress=False),
                   q0=setup.q0, dq0=setup.dq0, on_step=watch)  # fmt: skip
    assert res.metrics["stable"]
    t, nw, nv = np.array(norms).T
    W = ctrl.nn_weights[0]
    bound = ctrl.options.nn_bound * ctrl.effort_limit / np.sqrt(W.shape[0])
    assert np.all(np.linalg.norm(W, axis=0) <= bound * (1 + 1e-12))
    assert nv.max() <= ctrl.options.nn_v_bound * (1 + 1e-12)
    late, later = (t >= 40) & (t < 50), t >= 50
    assert abs(nw[later].mean() / nw[late].mean() - 1) < 0.05
    assert abs(nv[later].mean() / nv[late].mean() - 1) < 0.05
    lo, hi = ctrl.weight_bounds
    assert np.isfinite(ctrl.weights_vector).all() and np.all(ctrl.weights_vector <= hi)
    assert np.all(ctrl.weights_vector >= lo)
    e = np.abs(res.log["e"][res.log["t"] >= 50.0]).max()
    assert e < 3e-3


@pytest.mark.parametrize("value", [-1, 2.5, "10", True, None])
def test_hidden_size_must_be_a_non_negative_integer(value):
    with pytest.raises(OptionError, match=repr(value).replace("(", r"\(").replace(".", r"\.")):
        _controller(False, nn_hidden=value)


def test_nn_off_and_other_options_are_validated():
    c = _controller(False, nn_hidden=0)
    assert c.nn_weights is None and c.subnet_names == SUBNET_TORQUES_NN[:-1]
    q, dq, s = _state()
    c.torque(q, dq, s.q, s.dq, s.ddq, DT)
    assert "nn" not in c.info.subnets
    for name, bad in (("nn_gain_w", -1.0), ("nn_gain_v", float("nan")), ("nn_kappa", -0.1),
                      ("nn_accel_scale", 0.0), ("nn_velocity_scale", -0.05), ("nn_bound", 0.0),
                      ("nn_v_bound", float("inf")), ("nn_damping_time", -1e-3)):  # fmt: skip
        with pytest.raises(OptionError, match=name):
            _controller(False, **{name: bad})


# ------------------------------------------------------------------------------ Stribeck plant


def _stribeck_formula(plant: PinocchioPlant, v: np.ndarray) -> np.ndarray:
    m = _robot().model
    F_c, d, w = m.friction, m.damping, plant.coulomb_width
    F_s, v_s = STRIBECK_STATIC_RATIO * F_c, STRIBECK_VELOCITY
    return (F_c + (F_s - F_c) * np.exp(-((v / v_s) ** 2))) * np.tanh(v / w) + d * v


def test_stribeck_friction_torque_is_the_formula():
    p = PinocchioPlant(_robot(), friction="stribeck")
    assert p.friction_law == "stribeck"
    assert STRIBECK_STATIC_RATIO == 1.5 and STRIBECK_VELOCITY == 0.05
    for v in (np.zeros(5), np.full(5, 0.05), np.array([-0.2, -0.03, 0.0007, 0.01, 1.0])):
        np.testing.assert_allclose(p.friction_torque(v), _stribeck_formula(p, v), rtol=1e-14, atol=1e-15)
    at_vs = p.friction_torque(np.full(5, STRIBECK_VELOCITY))
    coulomb = PinocchioPlant(_robot()).friction_torque(np.full(5, STRIBECK_VELOCITY))
    np.testing.assert_allclose(at_vs - coulomb, 0.5 * 0.5 * np.exp(-1.0) * np.tanh(50.0), rtol=1e-12)
    with pytest.raises(UnknownNameError):
        PinocchioPlant(_robot(), friction="lugre")
    with pytest.raises(OptionError, match=r"0\.5"):
        PinocchioPlant(_robot(), friction="stribeck", static_ratio=0.5)


@pytest.mark.parametrize("fast", [False, pytest.param(True, marks=needs_kernel)])
def test_stribeck_plant_accelerates_with_the_formula(fast):
    """A 0.2 µs step in 1 ns substeps from q̇ = ±v_s (the Stribeck term at e⁻¹ of its peak, far
    from the kink of tanh; the wrist decelerates at ~3e3 rad/s², so the step is short):
    q̈ = M⁻¹(τ − nle − F(q̇)) with F the formula."""
    m = _robot().model
    data = m.createData()
    q0 = ym.pose("candle", m) + np.array([0.3, 0.4, -0.3, 0.2, 0.1])
    v0 = np.array([0.05, -0.05, 0.05, -0.05, 0.05])
    p = PinocchioPlant(_robot(), friction="stribeck", max_substep=1e-9, fast=fast)
    assert p.compiled == fast
    p.reset(q0, v0)
    tau = pin.computeGeneralizedGravity(m, data, q0)
    p.step(tau, 2e-7)
    a_plant = (p.dq - v0) / 2e-7
    a_formula = pin.aba(m, data, q0, v0, tau - _stribeck_formula(p, v0))
    a_coulomb = pin.aba(m, data, q0, v0, tau - PinocchioPlant(_robot()).friction_torque(v0))
    err = np.abs(a_plant - a_formula).max()
    assert err < 0.01 * np.abs(a_formula).max()
    assert err < 0.05 * np.abs(a_coulomb - a_formula).max()  # the Stribeck term is resolved


@needs_kernel
def test_stribeck_compiled_plant_equals_python():
    q0 = ym.pose("candle", _robot().model) + np.array([0.3, 0.4, -0.3, 0.2, 0.1])
    runs = []
    for fast in (True, False):
        p = PinocchioPlant(_robot(), friction="stribeck", fast=fast)
        p.reset(q0, np.array([0.3, -0.3, 0.02, -0.5, 0.01]))
        g = _robot().model.createData()
        for k in range(500):  # reversals, sticking, the Newton re-solves at the kink
            tau = pin.computeGeneralizedGravity(_robot().model, g, p.q)
            tau += 0.8 * np.sin(20 * k * DT + np.arange(5))
            p.step(tau, DT)
        runs.append(np.concatenate([p.q, p.dq]))
    np.testing.assert_allclose(runs[0], runs[1], rtol=0, atol=1e-10)


def test_stribeck_sticks_longer_than_coulomb():
    """At rest under a load between F_c and F_s, the Stribeck joint holds (creeps < 2w), the
    Coulomb one slides."""
    m = _robot().model
    speeds = {}
    for law in ("coulomb", "stribeck"):
        p = PinocchioPlant(_robot(), friction=law)
        q0 = ym.pose("candle", m) + np.array([0.3, 0.4, -0.3, 0.2, 0.1])
        p.reset(q0, np.zeros(5))
        data = m.createData()
        for _ in range(200):
            load = np.zeros(5)
            load[0] = 0.65  # joint 1 (vertical axis): F_c = 0.5 < 0.65 < F_s = 0.75 N·m
            p.step(pin.computeGeneralizedGravity(m, data, p.q) + load, DT)
        speeds[law] = abs(p.dq[0])
    # smoothed stiction: creeps at w·atanh(0.65 / 0.75) = 1.3 w
    assert speeds["coulomb"] > 0.05 and speeds["stribeck"] < 2 * p.coulomb_width


# ------------------------------------------------------------------------------ tools


def test_simulate_tool_runs_adaptive_nn(tmp_path):
    run = subprocess.run([sys.executable, str(ROOT / "tools" / "simulate.py"), "frantic", "--controller",
                          "adaptive-nn", "--rich-friction", "--duration", "0.5", "--out", str(tmp_path)],
                         capture_output=True, text=True)  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "adaptive-nn" in run.stdout and "rich_friction" in run.stdout
    log = np.load(tmp_path / "log.npz")
    assert "tau_nn" in log.files and np.abs(log["tau_nn"]).max() > 0


def test_run_scenario_adaptive_nn_records_the_nn_torque():
    res = run_scenario("frantic", controller="adaptive-nn", duration=0.3, rich_friction=True, progress=False)
    assert res.metrics["stable"] and res.metrics["controller"] == "adaptive-nn"
    assert res.log["tau_nn"].shape == res.log["tau"].shape
