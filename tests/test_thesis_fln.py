"""The thesis' functional-link network controller (control.core.thesis_fln).

Independent references: Pinocchio's CRBA, Coriolis matrix, generalized gravity (the expansion
is built from the PoE twists, not from Pinocchio's algorithms), sympy's lambdify of the rendered
basis, eq. (57) written out by hand, and the Pinocchio plant in closed loop.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import youbot_model
from control.core.thesis_fln import Bases, ThesisFLNController, cache, load_expansion, model_key, trig
from youbot_model import dynamics, poe
from youbot_model.exceptions import (
    NonFiniteError,
    OptionError,
    ShapeError,
    UnknownNameError,
    UnsupportedModelError,
)
from youbot_model.perturb import perturbed_model


def _small_arm(prismatic: bool = True) -> pin.Model:
    """A 3-joint arm off every axis: RZ, an unaligned revolute, then PY or RX; random inertias
    (products of inertia and centre-of-mass offsets all non-zero)."""
    pin.seed(3)
    m = pin.Model()
    j = m.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    m.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    R = pin.utils.rpyToMatrix(0.1, 0.2, 0.3)
    axis = np.array([0.0, 0.6, 0.8])
    j = m.addJoint(j, pin.JointModelRevoluteUnaligned(axis), pin.SE3(R, np.array([0.1, 0.0, 0.2])), "j2")
    m.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    third = pin.JointModelPY() if prismatic else pin.JointModelRX()
    j = m.addJoint(j, third, pin.SE3(np.eye(3), np.array([0.0, 0.1, 0.3])), "j3")
    m.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    m.damping[:] = [0.3, 0.2, 0.1]
    m.friction[:] = [0.2, 0.1, 0.05]
    m.effortLimit[:] = 50.0
    m.velocityLimit[:] = 2.0
    m.lowerPositionLimit[:] = -2.0
    m.upperPositionLimit[:] = 2.0
    return m


@pytest.fixture(scope="session")
def fln_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("fln_cache")


@pytest.fixture(scope="session")
def arms(fln_cache):
    """name -> (model, PoE model, Bases); each expansion generated once into the session cache."""
    out = {}
    for name, model in (("youbot", youbot_model.load().model), ("yaw", youbot_model.load(base="yaw").model),
                        ("small-prismatic", _small_arm(True))):  # fmt: skip
        pm = poe.extract(model, tool_frame=model.frames[model.nframes - 1].name)
        ex, _ = load_expansion(pm, fln_cache)
        out[name] = (model, pm, Bases(ex, pm.q_ref))
    return out


def _pinocchio_terms(model, q, dq, v, w):
    data = model.createData()
    M = dynamics.symmetrised(pin.crba(model, data, q))
    C = pin.computeCoriolisMatrix(model, data, q, dq)
    return M @ v, C @ w, pin.computeGeneralizedGravity(model, data, q)


@pytest.mark.parametrize("name", ["youbot", "yaw", "small-prismatic"])
@pytest.mark.parametrize("belief", ["nominal", "perturbed"])
def test_subnets_reproduce_pinocchio_at_the_believed_parameters(arms, name, belief):
    """ε_s = 0 (thesis ch. 2): each Ŵ_sᵀφ_s is M(q)v, C(q, q̇)w, g(q) and the friction torque of the
    belief — also a ±50 % one, through the linear map of its parameters (no re-expansion)."""
    model, _, bases = arms[name]
    believed = model if belief == "nominal" else perturbed_model(model, 0.5, 4)
    W = bases.weights(dynamics.parameter_vector(believed), believed.damping, believed.friction)
    rng = np.random.default_rng(7)
    for _ in range(4):
        q = rng.uniform(-2.0, 2.0, model.nq)
        dq, v, w, u = rng.normal(size=(4, model.nv))
        phi_m, phi_c, phi_g, phi_f = bases.phi(q, dq, v, w, u, 1e-3)
        Mv, Cw, g = _pinocchio_terms(believed, q, dq, v, w)
        scale = 1.0 + np.abs(g).max()
        assert np.abs(phi_m @ W["inertia"] - Mv).max() <= 1e-9 * scale
        assert np.abs(phi_c @ W["coriolis"] - Cw).max() <= 1e-9 * scale
        assert np.abs(phi_g @ W["gravity"] - g).max() <= 1e-9 * scale
        fric = believed.damping * u + believed.friction * np.tanh(u / 1e-3)
        assert np.abs(phi_f @ W["friction"] - fric).max() <= 1e-12


def test_lambdified_sympy_basis_equals_the_numpy_evaluation(arms):
    """The rendered sympy expressions, compiled by lambdify(cse=True), give the same φ."""
    _, _, bases = arms["small-prismatic"]
    f = bases.lambdified(width=0.01)
    rng = np.random.default_rng(2)
    q = rng.uniform(-2, 2, 3)
    dq, v, w, u = rng.normal(size=(4, 3))
    for a, b in zip(f(q, dq, v, w, u), bases.phi(q, dq, v, w, u, 0.01), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)


def test_product_to_sum_algebra_by_hand():
    """cos θ₁ · sin θ₂ = ½ [sin(θ₁ + θ₂) − sin(θ₁ − θ₂)], and a derivative, at a point."""
    p = trig.mul(trig.cos_var(0), trig.sin_var(1))
    assert len(p) == 2
    th = [0.7, -1.3]
    assert math.isclose(trig.evaluate(p, th, [False, False]), math.cos(0.7) * math.sin(-1.3), abs_tol=1e-15)
    d = trig.derivative(p, 0, prismatic=False)
    assert math.isclose(trig.evaluate(d, th, [False, False]), -math.sin(0.7) * math.sin(-1.3), abs_tol=1e-15)


def test_gravity_basis_of_the_planar_pitch_joints_is_sums_of_angles(arms):
    """Thesis eq. (65): the pitch joints 2-4 of the youBot (parallel axes) enter the gravity
    basis only through sin/cos of the partial sums θ₂, θ₂ + θ₃, θ₂ + θ₃ + θ₄ (the wrist roll θ₅ adds
    ±θ₅ through the off-axis centres of mass), never through a difference of two of them, and
    the base joint θ₁ (vertical axis) not at all."""
    _, _, bases = arms["youbot"]
    ex = bases.expansion
    pitch = {(1, 0, 0), (1, 1, 0), (1, 1, 1)}
    sums = set()
    for r in ex.gravity_index:
        f = ex.mode_freqs[r]
        assert f[0] == 0
        p = tuple(int(x) for x in f[1:4] * (1 if f[1:4].sum() >= 0 else -1))
        assert p in pitch
        sums.add(p)
    assert sums == pitch


def test_one_update_step_by_hand(arms, fln_cache):
    """τ = Σ Ŵ_sᵀφ_s + K_v r and Ŵ_s ← Ŵ_s + T F_s ⊙ (φ_s rᵀ − κ‖r‖Ŵ_s), thesis eqs. (49), (57)."""
    model, _, bases = arms["youbot"]
    kappa, T = 1e-2, 1e-3
    believed = perturbed_model(model, 0.3, 1)
    ctrl = ThesisFLNController(model, init=believed, kappa=kappa, projection=None, cache_dir=fln_cache)
    assert ctrl.from_cache
    q = np.array([2.9, 1.2, -2.0, 1.5, 2.8])
    dq = np.array([0.1, -0.2, 0.3, -0.1, 0.2])
    q_d, dq_d, ddq_d = q + 2e-5, dq + 1e-4, np.array([0.5, -0.3, 0.2, 0.1, -0.4])
    W0 = {k: v.copy() for k, v in ctrl.W.items()}
    tau = ctrl.torque(q, dq, q_d, dq_d, ddq_d, T)
    M_hat = dynamics.symmetrised(pin.crba(believed, believed.createData(), q))
    lam, Kv = ctrl.gains.lam, ctrl.gains.kv * M_hat + np.diag(0.25 * believed.damping)  # K_v = k M̂ + c D̂
    e, de = q_d - q, dq_d - dq
    r = lam * e + de
    phis = dict(zip(("inertia", "coriolis", "gravity", "friction"),
                    bases.phi(q, dq, ddq_d + lam * de, dq_d + lam * e, dq_d, ctrl.options.coulomb_width),
                    strict=True))  # fmt: skip
    expected_tau = sum(phis[k] @ W0[k] for k in phis) + Kv @ r
    assert not ctrl.info.saturated.any()
    np.testing.assert_allclose(tau, expected_tau, rtol=1e-12, atol=1e-12)
    F = dict(zip(ctrl.W, np.split(ctrl.gamma_vector, np.cumsum([W0[k].size for k in W0])[:-1]), strict=True))
    for k in W0:
        grad = np.outer(phis[k], r) - kappa * np.linalg.norm(r) * W0[k]
        expected = W0[k] + T * F[k].reshape(W0[k].shape) * grad
        np.testing.assert_allclose(ctrl.W[k], expected, rtol=1e-12, atol=1e-15)
    assert any(not np.array_equal(ctrl.W[k], W0[k]) for k in W0)
    parts = ctrl.info.subnets
    assert set(parts) == {"inertia", "coriolis", "gravity", "friction", "feedback"}
    np.testing.assert_allclose(sum(parts.values()), ctrl.info.tau_demand, rtol=1e-12, atol=1e-12)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.weights_vector, ctrl.initial_weights)


def test_one_step_moves_the_believed_torque_towards_the_true_one(arms, fln_cache):
    """The sign of eq. (57), independent of the code's φ and F: with a believed model off the true
    one (a weight error W̃ in every inertial subnet) and r along the torque error d = (Mv + Cw + G)
    of the true arm (Pinocchio) − Σ Ŵ_sᵀφ_s of the belief (its quasi-static direction, K_v r ≈ W̃ᵀφ),
    one step with T = 1 ms brings Ŵᵀφ closer to the true torque on every joint; with the update's
    sign flipped it moves away."""
    model = arms["youbot"][0]
    believed = perturbed_model(model, 0.4, 2)
    ctrl = ThesisFLNController(model, init=believed, kappa=0.0, projection=None, cache_dir=fln_cache)
    inertial = ("inertia", "coriolis", "gravity")
    q = np.array([2.9, 1.2, -2.0, 1.5, 2.8])
    dq = np.array([0.1, -0.2, 0.3, -0.1, 0.2])
    ddq_d = np.array([0.5, -0.3, 0.2, 0.1, -0.4])
    lam = ctrl.gains.lam

    def error(dq_d):  # d at the controller's v, w (e = 0: v = ddq_d + λ(dq_d − dq), w = dq_d)
        tau = ctrl.torque(q, dq, q, dq_d, ddq_d, 1e-3)
        true = sum(_pinocchio_terms(model, q, dq, ddq_d + lam * (dq_d - dq), dq_d))
        return true - sum(ctrl.info.subnets[k] for k in inertial), tau

    dq_d = dq.copy()
    for _ in range(4):  # r = dq_d − dq along d (e = 0); d itself moves with dq_d: a fixed point
        d, _ = error(dq_d)
        ctrl.reset()
        dq_d = dq + 1e-3 * d / np.abs(d).max()
    d_before, _ = error(dq_d)  # the first step: its torque uses the initial weights, then updates them
    r = ctrl.info.r
    assert not ctrl.info.saturated.any()
    assert np.all(np.sign(r) == np.sign(d_before)) and np.abs(d_before).max() > 0.1
    d_after, _ = error(dq_d)  # the same x: the belief's torque after one update
    assert np.linalg.norm(d_after) < np.linalg.norm(d_before)
    assert np.all(np.abs(d_after) < np.abs(d_before))
    # the same step with the sign flipped: away from the true torque
    ctrl.reset()
    moved = ctrl.weights_vector.copy()
    error(dq_d)
    step = ctrl.weights_vector - moved
    ctrl.weights_vector[:] = moved - step
    d_flipped, _ = error(dq_d)
    assert np.linalg.norm(d_flipped) > np.linalg.norm(d_before)


def test_the_cache_is_reused_and_keyed_by_the_kinematics(tmp_path, monkeypatch):
    """A second build reads the file (the generator is not called); another arm gets another key;
    a belief with other parameters the same key; a corrupt file is regenerated."""
    model = _small_arm(False)
    pm = poe.extract(model, tool_frame="universe")
    ex1, hit1 = load_expansion(pm, tmp_path)
    assert not hit1 and cache.cache_path(pm, tmp_path).is_file()

    def refuse(_pm):
        raise AssertionError("the expansion was generated again")

    monkeypatch.setattr(cache, "expand", refuse)
    ex2, hit2 = load_expansion(pm, tmp_path)
    assert hit2
    np.testing.assert_array_equal(ex1.coriolis, ex2.coriolis)
    ctrl = ThesisFLNController(model, init=perturbed_model(model, 0.5, 0), cache_dir=tmp_path)
    assert ctrl.from_cache  # other parameters, same kinematics: the same file
    other = _small_arm(True)
    assert model_key(poe.extract(other, tool_frame="universe")) != model_key(pm)
    moved = model.copy()
    X = moved.jointPlacements[2]
    moved.jointPlacements[2] = pin.SE3(X.rotation, X.translation + 0.01)
    assert model_key(poe.extract(moved, tool_frame="universe")) != model_key(pm)
    monkeypatch.undo()
    cache.cache_path(pm, tmp_path).write_bytes(b"not a zip file")
    ex3, hit3 = load_expansion(pm, tmp_path)
    assert not hit3
    np.testing.assert_array_equal(ex3.inertia, ex1.inertia)
    assert load_expansion(pm, tmp_path)[1]


def test_the_cache_key_rounds_to_12_decimal_places():
    """The key resolves 1e-12 in absolute terms (decimal places, not significant digits): gravity
    9.81 m/s² moved by 3e-12 is another key (12 significant digits would not see it), by 3e-14 the
    same."""
    import dataclasses

    pm = poe.extract(_small_arm(False), tool_frame="universe")
    g = np.asarray(pm.gravity, dtype=np.float64)
    key = lambda dg: model_key(dataclasses.replace(pm, gravity=g + dg))  # noqa: E731
    assert abs(g).max() > 9.0 and key(0.0) == model_key(pm)
    assert key(3e-14) == model_key(pm)
    assert key(3e-12) != model_key(pm)


def test_the_cache_folder_follows_the_argument_then_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "env"))
    assert cache.cache_directory() == tmp_path / "env"
    assert cache.cache_directory(tmp_path / "arg") == tmp_path / "arg"
    monkeypatch.delenv(cache.CACHE_ENV)
    monkeypatch.setenv("YOUBOT_CACHE", str(tmp_path / "yc"))
    assert cache.cache_directory() == tmp_path / "yc" / "thesis_fln"


def test_bad_inputs_raise_the_toolkits_errors_never_a_nan_torque(arms, fln_cache):
    model = arms["youbot"][0]
    ctrl = ThesisFLNController(model, cache_dir=fln_cache)
    q, z = pin.neutral(model) + 0.3, np.zeros(5)
    bad = q.copy()
    bad[2] = np.nan
    with pytest.raises(NonFiniteError):
        ctrl.torque(bad, z, q, z, z, 1e-3)
    with pytest.raises(NonFiniteError):
        ctrl.torque(q, z, q, z, np.full(5, np.inf), 1e-3)
    with pytest.raises(ShapeError):
        ctrl.torque(q[:4], z, q, z, z, 1e-3)
    with pytest.raises(OptionError):
        ctrl.torque(q, z, q, z, z, float("nan"))
    ctrl.weights_vector[7] = np.nan  # corrupt weights: refused, not passed on
    with pytest.raises(NonFiniteError):
        ctrl.torque(q, z + 0.1, q, z + 0.2, z + 0.3, 1e-3)
    with pytest.raises(UnknownNameError):
        ThesisFLNController(model, cache_dir=fln_cache, structure="shared")
    with pytest.raises(OptionError):
        ThesisFLNController(model, cache_dir=fln_cache, kappa=-1.0)
    with pytest.raises(ShapeError):
        ThesisFLNController(model, init=np.zeros(7), cache_dir=fln_cache)
    continuous = pin.Model()
    j = continuous.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "c")
    continuous.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    continuous.effortLimit[:] = 1.0
    with pytest.raises(UnsupportedModelError):
        ThesisFLNController(continuous, cache_dir=fln_cache)


def test_closed_loop_with_50_percent_parameter_error_converges(fln_cache):
    """frantic on the Pinocchio plant, ±50 % parameters, 3 s: stable, the joint error of the last
    half second far below its peak, and far below that of the same network frozen at the wrong
    belief (which keeps an error of about 0.02 rad)."""
    from control.experiments.scenarios import run_scenario

    late = {}
    for adapt in (True, False):
        options = {"cache_dir": fln_cache, "adapt": adapt}
        r = run_scenario("frantic", plant="pinocchio", controller="thesis-fln", perturb=0.5, duration=3.0,
                         controller_options=options, progress=False)  # fmt: skip
        e, t = np.abs(r.log["e"]).max(axis=1), r.log["t"]
        late[adapt] = float(e[t >= t[-1] - 0.5].max())
        if adapt:
            m = r.metrics
            assert m["stable"] and m["non_finite_torques"] == 0 and m["torque_limit_violations"] == 0
            assert late[adapt] < 0.2 * m["max_joint_error_rad"]
    assert late[True] < 0.1 * late[False]


def test_make_controller_builds_it_from_the_believed_model(arms, fln_cache):
    """``--controller thesis-fln``: the believed model's coefficients are the initial weights."""
    from control.experiments.controllers import CONTROLLERS, make_controller

    assert "thesis-fln" in CONTROLLERS
    model, _, bases = arms["youbot"]
    believed = perturbed_model(model, 0.5, 2)
    ctrl = make_controller("thesis-fln", model, believed, 1e-3, False, cache_dir=fln_cache)
    assert isinstance(ctrl, ThesisFLNController)
    W = bases.weights(dynamics.parameter_vector(believed), np.zeros(5), np.zeros(5))  # friction unknown
    for k, v in W.items():
        np.testing.assert_array_equal(ctrl.W[k], v)
