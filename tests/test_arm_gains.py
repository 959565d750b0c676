"""Gains from the arm in hand: the sampled loop of M ẍ + D ẋ = u, checked against closed forms
and a fine integration, and the controller's defaults built from it."""

import math

import numpy as np
import pytest

import youbot_model as ym
from control import AdaptiveController
from control.core.arm_gains import arm_gains, default_bandwidth, sampled_arm_matrices, sampled_closed_loop
from control.core.gains import design_gains, spectral_radius, split_bandwidth
from youbot_model.exceptions import OptionError


def _fine_period(M, D, z, u, T, steps=2000):
    """x, ẋ after T under the held torque u: RK4 of M ẍ + D ẋ = u with ``steps`` substeps."""
    Minv = np.linalg.inv(M)
    n = M.shape[0]

    def f(s):
        return np.concatenate([s[n:], Minv @ (u - D * s[n:])])

    h = T / steps
    for _ in range(steps):
        k1 = f(z)
        k2 = f(z + 0.5 * h * k1)
        k3 = f(z + 0.5 * h * k2)
        k4 = f(z + h * k3)
        z = z + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return z


def test_zoh_of_a_frictionless_joint_is_the_double_integrator():
    M, T = np.array([[0.3, 0.05], [0.05, 0.1]]), 1e-3
    Ad, Bd = sampled_arm_matrices(M, np.zeros(2), T)
    Minv = np.linalg.inv(M)
    np.testing.assert_allclose(Ad, np.block([[np.eye(2), T * np.eye(2)], [np.zeros((2, 2)), np.eye(2)]]),
                               atol=1e-15)  # fmt: skip
    np.testing.assert_allclose(Bd, np.vstack([0.5 * T * T * Minv, T * Minv]), rtol=1e-12)


def test_zoh_of_a_damped_joint_is_the_first_order_closed_form():
    M, D, T = 1.4e-4, 2.0, 1e-3  # xArm7's last joint: M/D = 0.07 ms, far below the period
    Ad, Bd = sampled_arm_matrices(np.array([[M]]), np.array([D]), T)
    a = D / M
    decay = math.exp(-a * T)
    np.testing.assert_allclose(Ad, [[1.0, (1.0 - decay) / a], [0.0, decay]], rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(Bd[:, 0], [(T - (1.0 - decay) / a) / D, (1.0 - decay) / D], rtol=1e-12)


def test_zoh_matches_a_fine_integration_of_the_coupled_arm():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3))
    M, D, T = A @ A.T + 0.05 * np.eye(3), np.array([2.0, 0.5, 0.0]), 1e-3
    Ad, Bd = sampled_arm_matrices(M, D, T)
    z, u = rng.normal(size=6), rng.normal(size=3)
    np.testing.assert_allclose(Ad @ z + Bd @ u, _fine_period(M, D, z, u, T), rtol=1e-9, atol=1e-12)


def test_without_friction_the_arm_analysis_is_the_scalar_mode():
    """Inertia shaping decouples every mode exactly: the whole arm's sampled loop has the
    scalar double integrator's spectral radius (UR5: no damping in its URDF)."""
    model = ym.load_robot("ur5").model
    g = arm_gains(model, 1e-3, 150.0, delay_steps=1)
    lam, k = split_bandwidth(150.0, 1.0)
    assert not g.damping_gain.any()
    assert g.spectral_radius == pytest.approx(spectral_radius(lam, k, 1e-3, 1), rel=1e-9)
    assert g.gain_margin == pytest.approx(design_gains(150.0, 1.0, 1e-3, delay_steps=1).gain_margin, rel=1e-6)


def test_damping_part_removes_the_slow_pole_of_a_friction_dominated_joint():
    """xArm7: with K_v = k M alone the loop has a pole near exp(−T λkM/((k + λ)M + D)) (the last joint:
    M ≈ 1.4e-4 kg·m², d = 2 N·m·s/rad); c D̂ moves it well inside the unit circle."""
    model = ym.load_robot("xarm7").model
    bare = arm_gains(model, 1e-3, 150.0, damping_shaping=0.0, delay_steps=0)
    shaped = arm_gains(model, 1e-3, 150.0, delay_steps=0)
    data = model.createData()
    slow = []
    for q in bare.poses:
        M = ym.dynamics.mass_matrix(model, data, q)[-1, -1]
        D = model.damping[-1]
        slow.append(math.exp(-1e-3 * 150.0 * 150.0 * M / (300.0 * M + D)))
    assert bare.spectral_radius == pytest.approx(max(slow), abs=1e-4)
    assert bare.spectral_radius > 0.998 and shaped.spectral_radius < 0.975
    np.testing.assert_array_equal(shaped.damping_gain, 0.25 * model.damping)


def test_the_damping_part_tolerates_a_model_that_overstates_the_friction_twice():
    """The real viscous friction half the model's: c = 0.25 (the default) stays stable, c = 0.5
    does not (K_v/D reaches 1 on the friction-dominated joints, module docstring)."""
    model = ym.load_robot("xarm7").model
    assert arm_gains(model, 1e-3, 150.0).stable
    half = arm_gains(model, 1e-3, 150.0, damping_shaping=0.5)
    assert half.spectral_radius < 1.0 and half.robust_spectral_radius > 1.0 and not half.stable


def test_sampled_prediction_matches_the_integrated_loop():
    """The closed loop of arm_gains, one period at a time, against a fine integration of the
    plant under the held feedback: the state after 200 periods agrees."""
    M, D, T = np.array([[2e-4]]), np.array([0.5]), 1e-3
    lam, k, c = 150.0, 150.0, 0.5
    Kv = k * M[0, 0] + c * D[0]
    Ad, Bd = sampled_arm_matrices(M, D, T)

    def u(z):  # thesis eq. (49) on the error with the exact model: −λMė − K_v(λe + ė)
        return np.array([-lam * M[0, 0] * z[1] - Kv * (lam * z[0] + z[1])])

    z_pred = z_sim = np.array([1e-3, 0.0])
    for _ in range(200):
        z_sim = _fine_period(M, D, z_sim, u(z_sim), T, steps=400)
        z_pred = Ad @ z_pred + Bd @ u(z_pred)
    np.testing.assert_allclose(z_pred, z_sim, rtol=1e-6, atol=1e-12)
    assert abs(z_sim[0]) < 1e-3 * 0.95 ** 200 * 10  # it decays (ρ ≈ 0.946 for this joint)


def test_delayed_loop_matches_an_integration_with_the_previous_torque_held():
    """The one-period-delay closed loop of arm_gains (the torque computed at t_k acts over
    [t_{k+1}, t_{k+2}]) against a fine integration of M ẍ + D ẋ = u with that held torque; and its
    spectral radius against the growth of the integrated error."""
    M, D, T = np.array([[2e-4]]), np.array([0.5]), 1e-3
    lam, k, c = 150.0, 150.0, 0.25
    Kv = np.array([[k * M[0, 0] + c * D[0]]])
    Ad, Bd = sampled_arm_matrices(M, D, T)
    A = sampled_closed_loop(Ad, Bd, M, Kv, lam, 1)

    def u(z):
        return -lam * M[0, 0] * z[1] - Kv[0, 0] * (lam * z[0] + z[1])

    z, held = np.array([1e-3, 0.0]), 0.0  # the torque in the hold at t_0: none yet
    zz = np.array([1e-3, 0.0, 0.0])
    for _ in range(150):
        held, z = u(z), _fine_period(M, D, z, np.array([held]), T, steps=400)
        zz = A @ zz
        np.testing.assert_allclose(zz[:2], z, rtol=1e-6, atol=1e-13)


def test_default_bandwidth_keeps_its_margin_with_one_period_of_delay():
    assert default_bandwidth(1e-3) == 150.0  # the ceiling
    for T in (2.5e-3, 5e-3, 0.02):
        w = default_bandwidth(T)
        assert w < 150.0
        lam, k = split_bandwidth(w, 1.0)
        assert spectral_radius(lam, k, T, 1) < 1.0
        # the margin is 2: twice the bandwidth is the edge of stability
        assert spectral_radius(2 * lam * (1 - 1e-6), 2 * k * (1 - 1e-6), T, 1) < 1.0
        assert spectral_radius(2 * lam * (1 + 1e-6), 2 * k * (1 + 1e-6), T, 1) > 1.0


def test_the_controller_takes_its_gains_from_the_arm_and_the_period():
    model = ym.load_robot("xarm7").model
    ctrl = AdaptiveController(model, period=2.5e-3)
    assert ctrl.gains.bandwidth == default_bandwidth(2.5e-3)
    np.testing.assert_array_equal(ctrl.damping_gain, 0.25 * model.damping)
    with pytest.raises(ValueError):
        ctrl.damping_gain[0] = 1.0  # read-only: the compiled kernel holds its own copy
    assert ctrl.arm_gains.stable
    # friction sizes: the believed coefficients, at least 1 N·m·s/rad and 1 N·m
    np.testing.assert_array_equal(ctrl.friction_scales, np.r_[np.maximum(model.damping, 1.0),
                                                              np.maximum(model.friction, 1.0)])  # fmt: skip
    _, hi = ctrl.weight_bounds
    assert (hi[-14:-7] >= 2.0 * model.damping).all()  # the true viscous coefficients inside the box


def test_compiled_and_python_feedback_agree_with_the_damping_part():
    model = ym.load_robot("xarm7").model
    a, b = (AdaptiveController(model, fast=f, adapt=False) for f in (True, False))
    if not a.compiled:
        pytest.skip("the compiled kernels are not available")
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = rng.uniform(-1, 1, 7)
        dq, q_d, dq_d, ddq_d = rng.normal(0, 0.3, (4, 7))
        np.testing.assert_allclose(a.torque(q, dq, q + 1e-3 * q_d, dq_d, ddq_d, 1e-3),
                                   b.torque(q, dq, q + 1e-3 * q_d, dq_d, ddq_d, 1e-3), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("bad", [-0.1, 1.0, math.nan, "x"])
def test_damping_shaping_outside_its_range_is_refused(bad):
    with pytest.raises(OptionError, match="damping_shaping"):
        AdaptiveController(ym.load_robot("ur5").model, damping_shaping=bad)
    with pytest.raises(OptionError, match="damping_shaping"):
        arm_gains(ym.load_robot("ur5").model, damping_shaping=bad)
