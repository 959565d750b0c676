"""The adaptive controller, its gains and the baselines, on their own (no simulation)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.core.baselines import ComputedTorque, GravityCompensation, PDGravity
from control.core.gains import design_gains, diagonal_mode_spread, spectral_radius, split_bandwidth
from youbot_model import dynamics as dy
from youbot_model.exceptions import UnknownNameError


@pytest.fixture(scope="module", params=["fixed", "yaw"])
def model(request):
    return ym.load(request.param).model


def _state(model, seed):
    rng = np.random.default_rng(seed)
    lo = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    q = rng.uniform(lo, hi)
    dq, dq_d, ddq_d = rng.normal(0, 0.3, (3, model.nv))
    q_d = q + rng.normal(0, 1e-3, model.nv)
    return q, dq, q_d, dq_d, ddq_d


@pytest.mark.parametrize("structure, record", [("shared", True), ("shared", False), ("subnets", True)])
def test_true_parameters_give_the_slotine_li_torque(model, structure, record):
    """τ = M q̈_r + C(q, q̇) q̇_r + g + K_v r (thesis eq. 45-49) with the true weights, no friction."""
    data = model.createData()
    ctrl = AdaptiveController(model, structure=structure, adapt=False, record_subnets=record,
                              effort_limit=np.full(model.nv, 1e6))
    for seed in range(20):
        q, dq, q_d, dq_d, ddq_d = _state(model, seed)
        tau = ctrl.torque(q, dq, q_d, dq_d, ddq_d, 1e-3)
        lam = ctrl.gains.lam
        e, de = q_d - q, dq_d - dq
        r = lam * e + de
        M = dy.mass_matrix(model, data, q)
        C = dy.coriolis_matrix(model, data, q, dq)
        g = dy.gravity(model, data, q)
        # K_v = k M + c·diag(d), c = 0.25 on the model's viscous coefficients d (control.core.arm_gains)
        expected = (M @ (ddq_d + lam * de) + C @ (dq_d + lam * e) + g + ctrl.gains.kv * M @ r
                    + 0.25 * model.damping * r)
        assert np.allclose(tau, expected, rtol=0, atol=1e-11 * max(1.0, np.abs(expected).max()))
        sub = ctrl.info.subnets
        if not record:
            assert sub is None
            continue
        assert np.allclose(sub["inertia"], M @ (ddq_d + lam * de), atol=1e-11)
        assert np.allclose(sub["coriolis"], C @ (dq_d + lam * e), atol=1e-11)
        assert np.allclose(sub["gravity"], g, atol=1e-11)


def test_nominal_friction_is_the_thesis_friction_basis():
    model = ym.load().model
    ctrl = AdaptiveController(model, adapt=False, friction_init="nominal", effort_limit=np.full(5, 1e6))
    q, dq, q_d, dq_d, ddq_d = _state(model, 3)
    ctrl.torque(q, dq, q_d, dq_d, ddq_d, 1e-3)
    expected = model.damping * dq_d + model.friction * np.tanh(dq_d / ctrl.options.coulomb_width)
    assert np.allclose(ctrl.info.subnets["friction"], expected, atol=1e-14)


def test_update_is_gamma_phi_r_with_e_modification():
    """One step of thesis eq. 57 + App. B by hand: Ŵ⁺ = Ŵ + T Γ (Yᵀ r − κ‖r‖Ŵ)."""
    model = ym.load().model
    data = model.createData()
    ctrl = AdaptiveController(model, kappa=0.3, projection=None, effort_limit=np.full(5, 1e6))
    w0 = ctrl.weights_vector.copy()
    q, dq, q_d, dq_d, ddq_d = _state(model, 5)
    ctrl.torque(q, dq, q_d, dq_d, ddq_d, 2e-3)
    lam = ctrl.gains.lam
    e, de = q_d - q, dq_d - dq
    r = lam * e + de
    Y = dy.slotine_li_regressor(model, data, q, dq, dq_d + lam * e, ddq_d + lam * de)
    Y_F = np.hstack([np.diag(dq_d), np.diag(np.tanh(dq_d / ctrl.options.coulomb_width))])
    phi_r = np.concatenate([Y.T @ r, Y_F.T @ r])
    expected = w0 + 2e-3 * ctrl.gamma_vector * (phi_r - 0.3 * np.linalg.norm(r) * w0)
    assert np.allclose(ctrl.weights_vector, expected, rtol=1e-12, atol=1e-15)


def test_saturation_respected_and_no_windup():
    model = ym.load().model
    ctrl = AdaptiveController(model)
    q, dq, _, dq_d, ddq_d = _state(model, 7)
    w0 = ctrl.weights_vector.copy()
    tau = ctrl.torque(q, dq, q + 0.5, dq_d, ddq_d, 1e-3)  # huge error: every joint saturates
    assert np.all(np.abs(tau) <= model.effortLimit)
    assert ctrl.info.saturated.all()
    assert np.array_equal(ctrl.weights_vector, w0)  # saturated joints do not adapt


def test_projection_keeps_weights_in_their_box():
    model = ym.load().model
    ctrl = AdaptiveController(model, gamma=1e9, gamma_friction=1e9, effort_limit=np.full(5, 1e9))
    q, dq, q_d, dq_d, ddq_d = _state(model, 8)
    for _ in range(5):
        ctrl.torque(q, dq, q_d, dq_d, ddq_d, 1e-3)
    w = ctrl.weights_vector
    lo, hi = ctrl.weight_bounds
    assert np.all(w >= lo - 1e-15) and np.all(w <= hi + 1e-15)
    assert np.any(np.isclose(w, lo) | np.isclose(w, hi))


def test_perturbed_and_zero_initial_weights():
    model = ym.load().model
    other = dy.set_parameter_vector(model, 1.3 * dy.parameter_vector(model))
    assert np.allclose(AdaptiveController(model, init=other).weights["gravity"],
                       1.3 * dy.parameter_vector(model))
    assert not AdaptiveController(model, init="zero").weights["inertia"].any()
    with pytest.raises(ym.UnknownNameError, match="nominal, zero"):
        AdaptiveController(model, init="ideal")


@pytest.mark.parametrize("bad", [
    dict(q=np.zeros(4)), dict(dq=np.full(5, np.nan)), dict(q_d=np.array([0, 0, np.inf, 0, 0])),
    dict(dt=-1e-3), dict(dt=1000.0), dict(dt=float("nan")),
])
def test_bad_inputs_raise_and_never_return_a_torque(bad):
    model = ym.load().model
    ctrl = AdaptiveController(model)
    args = dict(q=ym.pose("capture_start", model), dq=np.zeros(5), q_d=ym.pose("capture_start", model),
                dq_d=np.zeros(5), ddq_d=np.zeros(5), dt=1e-3)
    args.update(bad)
    w0 = ctrl.weights_vector.copy()
    with pytest.raises(ym.YoubotError):
        ctrl.torque(**args)
    assert np.array_equal(ctrl.weights_vector, w0) and ctrl.info is None


def test_unknown_options_are_refused():
    model = ym.load().model
    with pytest.raises(ym.UnknownNameError, match="bandwith"):
        AdaptiveController(model, bandwith=10.0)
    with pytest.raises(ym.UnknownNameError, match="shared, subnets"):
        AdaptiveController(model, structure="neural")
    with pytest.raises(ym.OptionError, match="zeta"):
        AdaptiveController(model, zeta=0.5)


# ----------------------------------------------------------------------------- gain design


def test_gain_split_gives_the_requested_poles():
    for zeta in (1.0, 1.5, 3.0):
        lam, k = split_bandwidth(100.0, zeta)
        poles = np.roots([1.0, lam + k, lam * k])
        assert np.allclose(sorted(poles.real), sorted(np.roots([1, 2 * zeta * 100, 100**2]).real))


def test_sampled_loop_matches_a_simulated_double_integrator():
    """The spectral radius predicts the decay of a ZOH-sampled mode simulated step by step."""
    lam, k, T = 150.0, 150.0, 1e-3
    x = np.array([1e-3, 0.0])
    for _ in range(400):
        u = -(lam + k) * x[1] - lam * k * x[0]
        x = np.array([x[0] + T * x[1] + T * T / 2 * u, x[1] + T * u])
    rho = spectral_radius(lam, k, T)
    assert np.linalg.norm(x) <= 400 * rho**400 * 1e-3 * 10  # bounded by the predicted decay
    assert design_gains(150.0, 1.0, 1e-3).stable
    g = design_gains(150.0, 1.0, 1e-3)
    assert not design_gains(150.0 * g.gain_margin * 1.01, 1.0, 1e-3).stable


def test_inertia_shaping_is_stable_where_joint_by_joint_gains_are_not():
    model = ym.load().model
    spread = diagonal_mode_spread(model)
    assert spread > 10.0  # the coupled wrist makes M⁻¹ diag(M) reach far beyond 1
    for T in (1e-3, 2.5e-3):
        assert design_gains(150.0, 1.0, T).stable
        assert not design_gains(150.0, 1.0, T, shaping="diagonal", model=model).stable


def test_gain_design_rejects_implausible_values():
    for kwargs in (dict(bandwidth=-1), dict(period=0.0), dict(period=1000.0), dict(zeta=0.3),
                   dict(shaping="diag")):
        with pytest.raises(ym.OptionError):
            design_gains(**kwargs)


# ------------------------------------------------------------------------------- baselines


def test_gravity_compensation_is_g_and_holds_static_equilibrium():
    model = ym.load().model
    data = model.createData()
    ctrl = GravityCompensation(model)
    q = ym.pose("capture_start", model)
    tau = ctrl.torque(q, np.zeros(5), q, np.zeros(5), np.zeros(5), 1e-3)
    assert np.allclose(pin.aba(model, data, q, np.zeros(5), tau), 0.0, atol=1e-10)


def test_pd_gravity_and_computed_torque_formulas():
    model = ym.load().model
    data = model.createData()
    q, dq, q_d, dq_d, ddq_d = _state(model, 11)
    big = np.full(5, 1e6)
    M = dy.mass_matrix(model, data, q)
    g = dy.gravity(model, data, q)
    w = 50.0
    tau = PDGravity(model, w, effort_limit=big).torque(q, dq, q_d, dq_d, ddq_d, 1e-3)
    assert np.allclose(tau, M @ (w * w * (q_d - q) + 2 * w * (dq_d - dq)) + g, atol=1e-10)
    tau = ComputedTorque(model, w, effort_limit=big).torque(q, dq, q_d, dq_d, ddq_d, 1e-3)
    a = ddq_d + 2 * w * (dq_d - dq) + w * w * (q_d - q)
    C = dy.coriolis_matrix(model, data, q, dq)
    assert np.allclose(tau, M @ a + C @ dq + g, atol=1e-10)


def test_adaptation_gains_are_capped_by_the_inertia_they_act_on():
    """No weight may adapt faster than τ_a: Γ_F,i ≤ k M_ii,min / (τ_a φ_max²) (the wrist's is tiny)."""
    from control.core.gains import adaptation_gains, parameter_scales

    model = ym.load().model
    pi = dy.parameter_vector(model)
    g = adaptation_gains(model, pi, 200.0, 200.0, (1.0, 1.0), kv=150.0, adaptation_time=0.01)
    s = parameter_scales(pi)
    assert np.all(g.inertial <= 200.0 * s * s + 1e-15)
    coulomb = g.friction[model.nv:]
    assert coulomb[1] == 200.0 and coulomb[4] < 0.1 * coulomb[1]  # shoulder uncapped, wrist capped
    data = model.createData()
    M55 = min(pin.crba(model, data, q)[4, 4] for q in [ym.pose(n, model) for n in ym.POSES])
    assert coulomb[4] <= 150.0 * M55 / 0.01 + 1e-12
    assert 0.0 < g.capped < 1.0


def test_joint_by_joint_shaping_is_selectable_and_checked():
    model = ym.load().model
    diag = AdaptiveController(model, shaping="diagonal", adapt=False)
    full = AdaptiveController(model, adapt=False)
    assert not diag.compiled  # the diagonal law runs on the Python code
    q = ym.POSES["capture_start"]
    _, K = diag.feedback_matrices(q)
    _, K_full = full.feedback_matrices(q)
    np.testing.assert_allclose(K, np.diag(np.diag(K_full)))
    assert diag.gains.mode_spread > 10 and full.gains.mode_spread == 1.0
    with pytest.raises(UnknownNameError, match="shaping"):
        AdaptiveController(model, shaping="joint")


def test_constant_joint_gains_are_tuned_once_at_the_first_step():
    model = ym.load().model
    ctrl = AdaptiveController(model, shaping="constant", adapt=False)
    assert not ctrl.compiled and ctrl.gains.mode_spread > 1.0
    q0, q1 = ym.POSES["capture_start"], ym.POSES["candle"]
    M0 = dy.mass_matrix(model, model.createData(), q0)
    M1 = dy.mass_matrix(model, model.createData(), q1)
    Kd = np.diag(0.25 * model.damping)  # the damping part of K_v: c = 0.25 on the viscous coefficients
    _, K = ctrl.feedback_matrices(q1)  # a query does not tune
    np.testing.assert_allclose(K, ctrl.gains.kv * np.diag(np.diag(M1)) + Kd)
    z = np.zeros(model.nv)
    ctrl.torque(q0, z, q0, z, z, 1e-3)  # the first step tunes at q0 ...
    _, K = ctrl.feedback_matrices(q1)  # ... and the gains stay there
    np.testing.assert_allclose(K, ctrl.gains.kv * np.diag(np.diag(M0)) + Kd)
    ctrl.reset()
    _, K = ctrl.feedback_matrices(q1)
    np.testing.assert_allclose(K, ctrl.gains.kv * np.diag(np.diag(M1)) + Kd)


def test_an_initial_model_of_another_robot_is_refused():
    """``init`` must be a model of the same robot (other inertias are its point): a UR5 for the
    youBot with its base yaw (both 6 joints) is refused, naming the first difference; a model of
    other joint placements too; the perturbed arm, a RobotWrapper, is accepted."""
    robot = ym.load("yaw")
    model, ur5 = robot.model, ym.load_robot("ur5")
    for other in (ur5, ur5.model):
        with pytest.raises(ym.RobotMismatchError, match=r"init: .*joint 0: name 'base_yaw' vs "
                                                        r"'shoulder_pan_joint'"):
            AdaptiveController(model, init=other)
    thesis = ym.load("yaw", params="thesis")  # the thesis' numbers: other joint placements
    with pytest.raises(ym.RobotMismatchError, match=r"joint 1 \('arm_joint_1'\): placement translation"):
        AdaptiveController(model, init=thesis)
    believed = pin.RobotWrapper(ym.perturbed_model(model, 0.5, 0))
    np.testing.assert_array_equal(AdaptiveController(model, init=believed).weights["gravity"],
                                  dy.parameter_vector(believed.model))  # fmt: skip
