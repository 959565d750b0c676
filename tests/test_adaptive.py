"""The adaptive controller, its gains and the baselines, on their own (no simulation)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from conftest import random_state
from control.core import fastpath
from control.core.adaptive import AdaptiveController
from control.core.baselines import ComputedTorque, GravityCompensation, PDGravity
from control.core.gains import (
    design_gains,
    diagonal_mode_spread,
    sampled_error_matrix,
    spectral_radius,
    split_bandwidth,
)
from youbot_model import dynamics as dy
from youbot_model.exceptions import UnknownNameError


@pytest.fixture(scope="module", params=["fixed", "yaw"])
def model(request):
    return ym.load(request.param).model


@pytest.fixture(params=["kernel", "python"])
def path(request, monkeypatch):
    """The controller's spec runs on the compiled kernel and on its Python code: ``"python"``
    switches the kernel off for the controllers built in the test (what ``YOUBOT_FASTPATH=0``
    does at import time: ``fastpath.ext`` None, so ``fastpath.available()`` is False)."""
    if request.param == "kernel" and not fastpath.available():
        pytest.skip(fastpath.REASON or "no compiled kernel")
    if request.param == "python":
        monkeypatch.setattr(fastpath, "ext", None)
        monkeypatch.setattr(fastpath, "REASON", "disabled by YOUBOT_FASTPATH=0")
    return request.param


def _on(path, ctrl):
    """``ctrl``, after checking it runs on ``path`` (the kernel or the Python code)."""
    assert ctrl.compiled == (path == "kernel"), (path, ctrl.compiled)
    return ctrl


def _state(model, seed):
    return random_state(model, seed, speed=0.3, error=1e-3)


@pytest.mark.parametrize("structure, record", [("shared", True), ("shared", False), ("subnets", True)])
def test_true_parameters_give_the_slotine_li_torque(model, structure, record, path):
    """τ = M q̈_r + C(q, q̇) q̇_r + g + K_v r (thesis eq. 45-49) with the true weights, no friction."""
    data = model.createData()
    ctrl = _on(path, AdaptiveController(model, structure=structure, adapt=False, record_subnets=record,
                                        effort_limit=np.full(model.nv, 1e6)))  # fmt: skip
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


def test_nominal_friction_is_the_thesis_friction_basis(path):
    model = ym.load().model
    ctrl = _on(path, AdaptiveController(model, adapt=False, friction_init="nominal",
                                        effort_limit=np.full(5, 1e6)))  # fmt: skip
    q, dq, q_d, dq_d, ddq_d = _state(model, 3)
    ctrl.torque(q, dq, q_d, dq_d, ddq_d, 1e-3)
    expected = model.damping * dq_d + model.friction * np.tanh(dq_d / ctrl.options.coulomb_width)
    assert np.allclose(ctrl.info.subnets["friction"], expected, atol=1e-14)


def test_update_is_gamma_phi_r_with_e_modification(path):
    """One step of thesis eq. 57 + App. B by hand: Ŵ⁺ = Ŵ + T Γ (Yᵀ r − κ‖r‖Ŵ)."""
    model = ym.load().model
    data = model.createData()
    ctrl = _on(path, AdaptiveController(model, kappa=0.3, projection=None, effort_limit=np.full(5, 1e6)))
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


def test_saturation_respected_and_no_windup(path):
    model = ym.load().model
    ctrl = _on(path, AdaptiveController(model))
    q, dq, _, dq_d, ddq_d = _state(model, 7)
    w0 = ctrl.weights_vector.copy()
    tau = ctrl.torque(q, dq, q + 0.5, dq_d, ddq_d, 1e-3)  # huge error: every joint saturates
    assert np.all(np.abs(tau) <= model.effortLimit)
    assert ctrl.info.saturated.all()
    assert np.array_equal(ctrl.weights_vector, w0)  # saturated joints do not adapt


def test_projection_keeps_weights_in_their_box(path):
    model = ym.load().model
    ctrl = _on(path, AdaptiveController(model, gamma=1e9, gamma_friction=1e9, effort_limit=np.full(5, 1e9)))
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
def test_bad_inputs_raise_and_never_return_a_torque(bad, path):
    model = ym.load().model
    ctrl = _on(path, AdaptiveController(model))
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
    """λ + k = 2ζω, λk = ω² (thesis eqs. 43, 49): λ and k are the two roots of
    s² + 2ζω s + ω², λ the slow one (the filter r = Λe + ė), k the fast one, each checked
    against the polynomial's own root (distinct for ζ > 1: a swap shows)."""
    w = 100.0
    for zeta in (1.0, 1.5, 3.0):
        lam, k = split_bandwidth(w, zeta)
        poles = np.roots([1.0, 2 * zeta * w, w * w])  # real and negative for ζ >= 1
        assert np.allclose(poles.imag, 0.0) and np.all(poles.real < 0)
        slow, fast = sorted(-poles.real)
        assert lam == pytest.approx(slow, rel=1e-6) and k == pytest.approx(fast, rel=1e-6)
        assert lam + k == pytest.approx(2 * zeta * w) and lam * k == pytest.approx(w * w)
    lam, k = split_bandwidth(w, 3.0)
    assert k > 30 * lam  # ζ = 3: the two are far apart (ω(3 ∓ √8) = 17.2 and 582.8 rad/s)


def test_controller_uses_lambda_in_r_and_k_in_the_feedback(path):
    """With ζ = 3 (λ ≠ k) the controller's r is λ_slow e + ė and its feedback k_fast M r, λ and k
    taken from the roots of s² + 2ζω s + ω² (not from the controller): τ of thesis eq. (49)."""
    model = ym.load().model
    data = model.createData()
    w, zeta = 40.0, 3.0
    slow, fast = sorted(-np.roots([1.0, 2 * zeta * w, w * w]).real)
    ctrl = _on(path, AdaptiveController(model, bandwidth=w, zeta=zeta, adapt=False, damping_shaping=0.0,
                                        effort_limit=np.full(5, 1e6)))  # fmt: skip
    q, dq, q_d, dq_d, ddq_d = _state(model, 2)
    tau = ctrl.torque(q, dq, q_d, dq_d, ddq_d, 1e-3)
    e, de = q_d - q, dq_d - dq
    r = slow * e + de
    np.testing.assert_allclose(ctrl.info.r, r, rtol=1e-12, atol=1e-14)
    M = dy.mass_matrix(model, data, q)
    C = dy.coriolis_matrix(model, data, q, dq)
    expected = M @ (ddq_d + slow * de) + C @ (dq_d + slow * e) + dy.gravity(model, data, q) + fast * M @ r
    np.testing.assert_allclose(tau, expected, rtol=1e-10, atol=1e-10)


def _zoh_closed_loop(lam, k, T, delay):
    """The sampled error dynamics of ë = u, u = −λk e − (λ + k) ė held over T (applied at once,
    or one period late), built from the matrix exponential of the continuous system with the
    held input as a state (scipy.linalg.expm), not from the closed-form ZOH formulas."""
    import scipy.linalg

    A = np.zeros((3, 3))
    A[0, 1] = 1.0  # ė
    A[1, 2] = 1.0  # ë = u (held: u̇ = 0)
    E = scipy.linalg.expm(A * T)
    Phi, Gam = E[:2, :2], E[:2, 2:]
    F = np.array([[lam * k, lam + k]])
    if delay == 0:
        return Phi - Gam @ F
    return np.block([[Phi, Gam], [-F, np.zeros((1, 1))]])


def test_sampled_loop_matches_a_simulated_double_integrator():
    """The sampled error matrix is the exact zero-order hold of the double integrator (its matrix
    exponential), with and without one period of delay; the spectral radius is the decay of that
    mode step by step; and the design's margin is where stability ends."""
    for lam, k, T in ((150.0, 150.0, 1e-3), (60.0, 400.0, 2.5e-3), (20.0, 30.0, 0.01)):
        for delay in (0, 1):
            A = sampled_error_matrix(lam, k, T, delay)
            np.testing.assert_allclose(A, _zoh_closed_loop(lam, k, T, delay), rtol=1e-12, atol=1e-12)
            rho = np.abs(np.linalg.eigvals(_zoh_closed_loop(lam, k, T, delay))).max()
            assert spectral_radius(lam, k, T, delay) == pytest.approx(rho, rel=1e-12)
    lam, k, T = 150.0, 150.0, 1e-3
    x = np.array([1e-3, 0.0])
    for _ in range(400):  # the mode simulated step by step: u at t_k, held over the period
        u = -(lam + k) * x[1] - lam * k * x[0]
        x = np.array([x[0] + T * x[1] + T * T / 2 * u, x[1] + T * u])
    np.testing.assert_allclose(x, np.linalg.matrix_power(_zoh_closed_loop(lam, k, T, 0), 400) @ [1e-3, 0.0],
                               rtol=1e-9, atol=1e-18)  # fmt: skip
    rho = spectral_radius(lam, k, T)
    assert np.linalg.norm(x) <= 400 * rho**400 * 1e-3 * 10  # bounded by the predicted decay
    assert design_gains(150.0, 1.0, 1e-3).stable
    g = design_gains(150.0, 1.0, 1e-3)
    assert not design_gains(150.0 * g.gain_margin * 1.01, 1.0, 1e-3).stable
    # the margin: the exponential's loop is stable just below it and unstable just above it
    lam, k = split_bandwidth(150.0, 1.0)
    for s, stable in ((0.99, True), (1.01, False)):
        f = s * g.gain_margin
        rho = np.abs(np.linalg.eigvals(_zoh_closed_loop(f * lam, f * k, 1e-3, 0))).max()
        assert (rho < 1.0) == stable, (s, rho)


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


def test_inertial_adaptation_speed_cap_by_hand():
    """The cap of the inertial gains, computed here on fresh states: weight j's adaptation rate
    is Γ_j c_j(x), c_j = Σ_i Y_ij² / K_ii (Slotine–Li regressor Y, K_ii = k M_ii + g_i the
    diagonal of K_v; control.core.gains.adaptation_gains).  Over 64 states of the documented
    domain (q inside the limits, |q̇|, |q̇_r| ≤ min(v_max, 2), |q̈_r| ≤ 10) drawn with another
    seed than the function's 32: a capped gain's fastest rate is τ_a⁻¹ within the sampling
    spread (a factor 3 either way), an uncapped one's at most 3 τ_a⁻¹, and the uncapped gains
    are exactly γ s²."""
    from control.core.gains import adaptation_gains, parameter_scales

    model = ym.load().model
    data = model.createData()
    pi = dy.parameter_vector(model)
    gamma, k, tau_a = 2e4, 150.0, 0.01  # γ large enough that several inertial gains are capped
    damping = 0.25 * model.damping
    g = adaptation_gains(model, pi, gamma, 200.0, (1.0, 1.0), kv=k, adaptation_time=tau_a,
                         damping_gain=damping)  # fmt: skip
    s = parameter_scales(pi)
    full = gamma * s * s
    capped = g.inertial < full
    assert 3 <= capped.sum() < capped.size
    np.testing.assert_array_equal(g.inertial[~capped], full[~capped])
    rng = np.random.default_rng(12345)
    lo = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    vmax = np.minimum(model.velocityLimit, 2.0)
    c = np.zeros(pi.size)
    for _ in range(64):
        q = rng.uniform(lo, hi)
        dq, dq_r = rng.uniform(-vmax, vmax, (2, model.nv))
        ddq_r = rng.uniform(-10.0, 10.0, model.nv)
        K = k * np.diag(dy.mass_matrix(model, data, q)) + damping  # M with the armature, as K_v has it
        Y = dy.slotine_li_regressor(model, data, q, dq, dq_r, ddq_r)
        c = np.maximum(c, (Y * Y / K[:, None]).sum(axis=0))
    rate = g.inertial * c * tau_a  # the fastest rate found, in units of 1/τ_a
    assert np.all(rate[capped] > 1 / 3) and np.all(rate[capped] < 3.0), rate[capped]
    assert np.all(rate[~capped] < 3.0), rate[~capped].max()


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
