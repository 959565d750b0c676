"""youbot_model.dynamics against independent references, on every youBot variant and two arms.

References are other Pinocchio algorithms (RNEA, ABA, potential energy) or finite differences,
never the function under test.  Tolerances are relative to the size of the quantity compared
(stated per test); "exact" identities get 1e-12, i.e. a few thousand ulps of headroom over the
~1e-15..1e-14 errors seen, and finite differences get a bound derived from their step.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from youbot_model import dynamics as dyn
from youbot_model.exceptions import NonFiniteError, OptionError, ParameterError, ShapeError

YOUBOTS = [f"{base}/{params}" for base in ym.BASES for params in ("kuka", "thesis")]
ROBOTS = [*YOUBOTS, "ur5", "panda"]
EXACT = 1e-12  # relative tolerance of identities that hold up to rounding
N_STATES = 200

# Number of base inertial parameters, by the regrouping rules of Khalil & Bennis for serial
# chains: 7 per link in general (of its 10, the mass, the first moment along its revolute axis and
# one moment of inertia about an axis ⟂ to it regroup onto the previous link), fewer for the first
# links whose motion is restricted: a first revolute axis parallel to gravity leaves only the
# moment about it (1), a second axis parallel to the first leaves that moment and the two first
# moments ⟂ to it (3), and each of the planar base's x, y translations only a total mass (1 each).
#   fixed youBot  1 + 4·7             = 29
#   yaw youBot    1 + 3 + 4·7         = 32   (platform yaw ∥ arm joint 1, both vertical)
#   planar youBot 1 + 1 + 3 + 3 + 4·7 = 36   (x, y, yaw; yaw and joint 1 see the translations)
#   UR5           1 + 5·7             = 36
#   Panda         1 + 6·7             = 43
BASE_RANK = {"fixed": 29, "yaw": 32, "planar": 36, "ur5": 36, "panda": 43}


@functools.cache
def _model(name: str) -> pin.Model:
    if "/" in name:
        base, params = name.split("/")
        return ym.load(base=base, params=params).model
    return ym.load_example_robot(name).model


@pytest.fixture(params=ROBOTS)
def robot(request) -> tuple[pin.Model, pin.Data]:
    model = _model(request.param)
    return model, model.createData()


def _configuration(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    return pin.integrate(model, pin.neutral(model), rng.uniform(-np.pi, np.pi, model.nv))


def _states(model: pin.Model, seed: int, n: int = N_STATES, k: int = 2):
    """``n`` states ``(q, v_1, ..., v_k)``, velocities/accelerations standard normal."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (_configuration(model, rng), *rng.standard_normal((k, model.nv)))


def _rel(err: np.ndarray, scale: float) -> float:
    return float(np.abs(err).max() / scale)


# ------------------------------------------------------------------------------------------
# M, C, g
# ------------------------------------------------------------------------------------------


def _mass_matrix_by_columns(model, data, q):
    """``M e_j = rnea(q, 0, e_j) − rnea(q, 0, 0)``: independent of the CRBA."""
    zero = np.zeros(model.nv)
    g = pin.rnea(model, data, q, zero, zero)
    return np.column_stack([pin.rnea(model, data, q, zero, e) - g for e in np.eye(model.nv)])


def test_mass_matrix_symmetric_and_equals_rnea_columns(robot):
    model, data = robot
    for q, *_ in _states(model, seed=1, n=50, k=0):
        M = dyn.mass_matrix(model, data, q)
        assert M.shape == (model.nv, model.nv)
        np.testing.assert_array_equal(M, M.T)
        # the CRBA's upper triangle (left in data.M), mirrored
        np.testing.assert_array_equal(np.triu(M), np.triu(data.M))
        M_rnea = _mass_matrix_by_columns(model, data, q)
        scale = np.abs(M).max() + np.abs(pin.computeGeneralizedGravity(model, data, q)).max()
        assert _rel(M - M_rnea, scale) < EXACT
        assert np.linalg.eigvalsh(M)[0] > 0.0


def test_symmetrised_mirrors_the_upper_triangle_whatever_the_lower_holds(robot):
    """What C++ algorithms leave in data.M (the upper triangle only) becomes the full M: the
    columns of RNEA with unit accelerations, an independent computation."""
    model, data = robot
    q = pin.neutral(model) + np.linspace(0.1, 0.5, model.nv)
    upper = np.triu(pin.crba(model, data, q)) + np.tril(np.full((model.nv, model.nv), 7.0), -1)
    M_rnea = _mass_matrix_by_columns(model, data, q)
    np.testing.assert_allclose(dyn.symmetrised(upper), M_rnea, rtol=0, atol=1e-12)
    small = np.array([[1.0, 2.0], [-5.0, 3.0]])
    np.testing.assert_array_equal(dyn.symmetrised(small), [[1.0, 2.0], [2.0, 3.0]])


def test_gravity_equals_rnea_at_rest_and_potential_energy_gradient(robot):
    model, data = robot
    assert model.nq == model.nv  # the finite difference below steps q directly
    zero = np.zeros(model.nv)
    h = 1e-5  # central FD: truncation h²|P'''|/6 ~ 2e-11|g|, rounding ε|P|/h ~ 2e-11|P|
    for q, *_ in _states(model, seed=2, n=50, k=0):
        g = dyn.gravity(model, data, q)
        assert _rel(g - pin.rnea(model, data, q, zero, zero), np.abs(g).max()) < EXACT
        P = pin.computePotentialEnergy(model, data, q)
        dP = [
            pin.computePotentialEnergy(model, data, q + h * e)
            - pin.computePotentialEnergy(model, data, q - h * e)
            for e in np.eye(model.nv)
        ]
        g_fd = np.array(dP) / (2 * h)
        assert _rel(g - g_fd, np.abs(g).max() + abs(P)) < 1e-9  # seen: ≤ 2e-11


def test_coriolis_times_velocity_plus_gravity_is_nonlinear_effects(robot):
    model, data = robot
    for q, dq in _states(model, seed=3, k=1):
        C = dyn.coriolis_matrix(model, data, q, dq)
        g = dyn.gravity(model, data, q)
        nle = pin.nonLinearEffects(model, data, q, dq)
        assert _rel(C @ dq + g - nle, np.abs(C @ dq).max() + np.abs(g).max()) < EXACT


def test_coriolis_is_christoffel_symmetric_bilinear(robot):
    """``C(q, a) b = C(q, b) a = ¼[c(a + b) − c(a − b)]`` with ``c`` from RNEA (eq. 37)."""
    model, data = robot
    for q, a, b in _states(model, seed=4, k=2):
        Ca_b = dyn.coriolis_matrix(model, data, q, a) @ b
        Cb_a = dyn.coriolis_matrix(model, data, q, b) @ a
        c_plus = pin.nonLinearEffects(model, data, q, a + b)  # the gravity cancels
        c_minus = pin.nonLinearEffects(model, data, q, a - b)
        scale = np.abs(c_plus).max() + np.abs(c_minus).max()
        assert _rel(Ca_b - Cb_a, scale) < EXACT
        assert _rel(Ca_b - 0.25 * (c_plus - c_minus), scale) < EXACT


def _mass_matrix_rate(model, data, q, dq, h):
    """``Ṁ = dM/dt`` along ``q̇`` by the 5-point central difference (error O(h⁴))."""

    def M_at(s):
        return dyn.mass_matrix(model, data, pin.integrate(model, q, s * dq))

    return (8 * (M_at(h) - M_at(-h)) - (M_at(2 * h) - M_at(-2 * h))) / (12 * h)


def test_mass_matrix_derivative_minus_twice_coriolis_is_skew(robot):
    """``Ṁ − 2C`` skew (and ``Ṁ = C + Cᵀ``), ``Ṁ`` by finite differences of M along q̇.

    5-point stencil, h = 1e-4 (|q̇| ~ 1): truncation h⁴|∂⁵M|/30 ≈ 1e-14 |M| |q̇| (measured
    1.6e-10 at h = 1e-3, scaled by 1e-4), rounding ≈ 1.5 ε |M| / h ≈ 3e-12 |M|; the errors seen
    are ≤ 1.3e-11 |M| |q̇|, so the tolerance 1e-9 |M| |q̇| has a margin of ~100.
    """
    model, data = robot
    for q, dq in _states(model, seed=5, n=50, k=1):
        dM = _mass_matrix_rate(model, data, q, dq, h=1e-4)
        C = dyn.coriolis_matrix(model, data, q, dq)
        N = dM - 2 * C
        scale = np.abs(dyn.mass_matrix(model, data, q)).max() * np.abs(dq).max()
        assert _rel(N + N.T, scale) < 1e-9
        assert _rel(dM - C - C.T, scale) < 1e-9


# ------------------------------------------------------------------------------------------
# regressors
# ------------------------------------------------------------------------------------------


def test_joint_torque_regressor_times_parameters_is_rnea(robot):
    """Relative to max |τ| of each state."""
    model, data = robot
    pi = dyn.parameter_vector(model)
    assert pi.shape == (dyn.n_parameters(model),) == (10 * (model.njoints - 1),)
    for q, dq, ddq in _states(model, seed=6):
        Y = dyn.joint_torque_regressor(model, data, q, dq, ddq)
        tau = pin.rnea(model, data, q, dq, ddq)
        assert Y.shape == (model.nv, pi.size)
        assert _rel(Y @ pi - tau, np.abs(tau).max()) < EXACT


def _slotine_li_reference(model, data, q, dq, dq_r, ddq_r):
    """``(M q̈_r, C q̇_r, g)`` from CRBA, Pinocchio's C (Christoffel: tested above), gravity."""
    M = pin.crba(model, data, q)
    C = pin.computeCoriolisMatrix(model, data, q, dq)
    return M @ ddq_r, C @ dq_r, pin.computeGeneralizedGravity(model, data, q)


def test_slotine_li_regressor_identity(robot):
    """``Y π = M q̈_r + C(q, q̇) q̇_r + g`` relative to max |τ_ref|, q̇ and q̇_r independent."""
    model, data = robot
    pi = dyn.parameter_vector(model)
    for q, dq, dq_r, ddq_r in _states(model, seed=7, k=3):
        Y = dyn.slotine_li_regressor(model, data, q, dq, dq_r, ddq_r)
        tau_ref = sum(_slotine_li_reference(model, data, q, dq, dq_r, ddq_r))
        assert _rel(Y @ pi - tau_ref, np.abs(tau_ref).max()) < EXACT


def test_slotine_li_regressor_reduces_to_rnea_when_reference_is_actual(robot):
    model, data = robot
    pi = dyn.parameter_vector(model)
    for q, dq, ddq in _states(model, seed=8, n=20):
        Y = dyn.slotine_li_regressor(model, data, q, dq, dq, ddq)
        tau = pin.rnea(model, data, q, dq, ddq)
        assert _rel(Y @ pi - tau, np.abs(tau).max()) < EXACT


def test_slotine_li_parts_are_inertia_coriolis_gravity_and_sum_to_whole(robot):
    model, data = robot
    pi = dyn.parameter_vector(model)
    for q, dq, dq_r, ddq_r in _states(model, seed=9, k=3):
        parts = dyn.slotine_li_regressor_parts(model, data, q, dq, dq_r, ddq_r)
        Y = dyn.slotine_li_regressor(model, data, q, dq, dq_r, ddq_r)
        assert _rel(parts.Y_M + parts.Y_C + parts.Y_G - Y, np.abs(Y).max()) < EXACT
        refs = _slotine_li_reference(model, data, q, dq, dq_r, ddq_r)
        scale = np.abs(sum(refs)).max()
        for Y_part, ref in zip(parts, refs, strict=True):
            assert _rel(Y_part @ pi - ref, scale) < EXACT


@pytest.mark.parametrize("width", [0.0, 0.05])
def test_friction_regressor_times_coefficients_is_friction_torque(robot, width):
    model, _ = robot
    rng = np.random.default_rng(10)
    d, f = rng.uniform(0.0, 2.0, (2, model.nv))
    for _ in range(50):
        dq = rng.standard_normal(model.nv) * rng.choice([1e-3, 1.0])
        dq[rng.integers(model.nv)] = 0.0  # sgn(0) = 0 in both
        Y_f = dyn.friction_regressor(dq, smooth_width=width)
        assert Y_f.shape == (model.nv, 2 * model.nv)
        tau_f = dyn.friction_torque(model, dq, damping=d, coulomb=f, smooth_width=width)
        assert _rel(Y_f @ np.concatenate([d, f]) - tau_f, np.abs(tau_f).max()) < EXACT
        tau_model = dyn.friction_torque(model, dq, smooth_width=width)  # model.damping, .friction
        err = Y_f @ dyn.friction_parameters(model) - tau_model
        assert _rel(err, max(1.0, np.abs(tau_model).max())) < EXACT


def test_friction_torque_is_thesis_eq_41():
    model = _model("fixed/kuka")
    dq = np.array([0.5, -0.2, 0.0, 1e-4, -3.0])
    expected = model.damping * dq + model.friction * np.array([1, -1, 0, 1, -1])
    np.testing.assert_array_equal(dyn.friction_torque(model, dq), expected)
    w = 0.01
    smooth = model.damping * dq + model.friction * np.tanh(dq / w)
    np.testing.assert_allclose(dyn.friction_torque(model, dq, smooth_width=w), smooth, rtol=1e-15)
    np.testing.assert_array_equal(dyn.friction_regressor(dq)[:, :5], np.diag(dq))
    np.testing.assert_array_equal(dyn.friction_regressor(dq)[:, 5:], np.diag(np.sign(dq)))
    np.testing.assert_array_equal(
        dyn.friction_parameters(model), np.concatenate([model.damping, model.friction])
    )


# ------------------------------------------------------------------------------------------
# parameters
# ------------------------------------------------------------------------------------------


def test_parameter_vector_matches_pinocchio_dynamic_parameters(robot):
    model, _ = robot
    pi = dyn.parameter_vector(model)
    for j in range(1, model.njoints):
        np.testing.assert_array_equal(pi[10 * (j - 1) : 10 * j], model.inertias[j].toDynamicParameters())


def test_set_parameter_vector_round_trip_and_dynamics(robot):
    model, data = robot
    pi = dyn.parameter_vector(model)
    same = dyn.set_parameter_vector(model, pi)
    np.testing.assert_allclose(dyn.parameter_vector(same), pi, rtol=1e-13, atol=1e-16)
    rng = np.random.default_rng(11)
    scale = np.repeat(rng.uniform(0.5, 1.5, model.njoints - 1), 10)  # a body scaled stays valid
    new = dyn.set_parameter_vector(model, scale * pi)
    np.testing.assert_array_equal(dyn.parameter_vector(model), pi)  # the original is untouched
    new_data = new.createData()
    for q, dq, ddq in _states(model, seed=12, n=20):
        Y = dyn.joint_torque_regressor(model, data, q, dq, ddq)
        tau = pin.rnea(new, new_data, q, dq, ddq)
        assert _rel(Y @ (scale * pi) - tau, np.abs(tau).max()) < EXACT


def test_set_parameter_vector_refuses_unphysical_bodies():
    model = _model("fixed/kuka")
    pi = dyn.parameter_vector(model)
    negative_mass = pi.copy()
    negative_mass[10:20] *= -1.0
    with pytest.raises(ParameterError, match="mass"):
        dyn.set_parameter_vector(model, negative_mass)
    flat = pi.copy()
    flat[20 + 4] += 10.0  # I_xx of body 3 far above I_yy + I_zz: triangle inequality
    with pytest.raises(ParameterError, match=r"triangle|positive definite"):
        dyn.set_parameter_vector(model, flat)
    estimate = dyn.set_parameter_vector(model, negative_mass, physical=False)
    np.testing.assert_allclose(dyn.parameter_vector(estimate), negative_mass, rtol=1e-13)
    no_mass = pi.copy()
    no_mass[0] = 0.0
    with pytest.raises(ParameterError, match="zero mass"):
        dyn.set_parameter_vector(model, no_mass, physical=False)
    with pytest.raises(ShapeError):
        dyn.set_parameter_vector(model, pi[:-1])
    with pytest.raises(NonFiniteError):
        dyn.set_parameter_vector(model, np.where(np.arange(pi.size) == 3, np.nan, pi))


# ------------------------------------------------------------------------------------------
# base parameters
# ------------------------------------------------------------------------------------------


def _base_rank(name: str) -> int:
    return BASE_RANK[name.split("/")[0]]


@pytest.mark.parametrize("name", ROBOTS)
def test_base_parameters_regroup_exactly_at_fresh_states(name):
    model = _model(name)
    data = model.createData()
    bp = dyn.base_parameters(model, seed=0)
    p = dyn.n_parameters(model)
    assert bp.rank == len(bp.independent) == bp.regroup.shape[0] == _base_rank(name)
    assert bp.regroup.shape == (bp.rank, p)
    assert np.all(np.diff(bp.independent) > 0)
    np.testing.assert_array_equal(bp.regroup[:, bp.independent], np.eye(bp.rank))
    pi = dyn.parameter_vector(model)
    pi_random = np.random.default_rng(13).standard_normal(p)  # K must hold for every π
    for q, dq, ddq in _states(model, seed=14):  # not the seed the base was found with
        Y = dyn.joint_torque_regressor(model, data, q, dq, ddq)
        Y_b = dyn.base_regressor(Y, bp)
        tau = Y @ pi
        assert _rel(Y_b @ (bp.regroup @ pi) - tau, np.abs(tau).max()) < EXACT
        tau_random = Y @ pi_random
        assert _rel(Y_b @ (bp.regroup @ pi_random) - tau_random, np.abs(tau_random).max()) < EXACT


def test_base_parameters_do_not_depend_on_the_seed():
    model = _model("fixed/kuka")
    a, b = dyn.base_parameters(model, seed=0), dyn.base_parameters(model, seed=99)
    assert a.rank == b.rank == 29


def test_base_parameters_bad_options():
    model = _model("fixed/kuka")
    with pytest.raises(OptionError):
        dyn.base_parameters(model, n_samples=2)  # 10 rows < 50 parameters
    with pytest.raises(OptionError):
        dyn.base_parameters(model, tol=-1.0)
    bp = dyn.base_parameters(model)
    with pytest.raises(ShapeError):
        dyn.base_regressor(np.zeros((5, 49)), bp)
    with pytest.raises(ShapeError):
        dyn.base_regressor(np.zeros(50), bp)


# ------------------------------------------------------------------------------------------
# forward / inverse dynamics
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("friction", "width"), [(False, 0.0), (True, 0.0), (True, 0.05)])
def test_forward_inverse_round_trip(robot, friction, width):
    """τ → q̈ → τ to 1e-12 max|τ|, and q̈ → τ → q̈ to 1e-12 max|q̈| cond(M)."""
    model, data = robot
    friction_kw = {"friction": friction, "smooth_width": width}
    for q, dq, ddq in _states(model, seed=15, n=50):
        tau = dyn.inverse_dynamics(model, data, q, dq, ddq, **friction_kw)
        rnea = pin.rnea(model, data, q, dq, ddq)
        F = dyn.friction_torque(model, dq, smooth_width=width) if friction else 0.0
        assert _rel(tau - rnea - F, np.abs(tau).max()) < EXACT
        ddq_back = dyn.forward_dynamics(model, data, q, dq, tau, **friction_kw)
        cond = np.linalg.cond(pin.crba(model, data, q))
        assert _rel(ddq_back - ddq, np.abs(ddq).max() * cond) < EXACT
        tau_back = dyn.inverse_dynamics(model, data, q, dq, ddq_back, **friction_kw)
        assert _rel(tau_back - tau, np.abs(tau).max()) < EXACT


def test_friction_slows_the_robot_down():
    model = _model("fixed/kuka")
    data = model.createData()
    q, dq, tau = np.full(5, 1.0), np.full(5, 0.3), np.zeros(5)
    M = dyn.mass_matrix(model, data, q)
    delta = dyn.forward_dynamics(model, data, q, dq, tau, friction=True)
    delta -= dyn.forward_dynamics(model, data, q, dq, tau)
    assert dq @ M @ delta < 0.0  # the friction power −q̇ᵀF is negative


# ------------------------------------------------------------------------------------------
# bad inputs
# ------------------------------------------------------------------------------------------

# function -> names of its vector arguments after (model, data)
_WITH_DATA = {
    dyn.mass_matrix: ("q",),
    dyn.coriolis_matrix: ("q", "dq"),
    dyn.gravity: ("q",),
    dyn.inverse_dynamics: ("q", "dq", "ddq"),
    dyn.forward_dynamics: ("q", "dq", "tau"),
    dyn.joint_torque_regressor: ("q", "dq", "ddq"),
    dyn.slotine_li_regressor: ("q", "dq", "dq_r", "ddq_r"),
    dyn.slotine_li_regressor_parts: ("q", "dq", "dq_r", "ddq_r"),
}


def _good_args(model, names):
    rng = np.random.default_rng(16)
    return [_configuration(model, rng) if n == "q" else rng.standard_normal(model.nv) for n in names]


@pytest.mark.parametrize("func", list(_WITH_DATA), ids=lambda f: f.__name__)
def test_wrong_shapes_raise_shape_error(robot, func):
    model, data = robot
    names = _WITH_DATA[func]
    for i, name in enumerate(names):
        for bad in (np.zeros(len(_good_args(model, names)[i]) + 1), np.zeros((model.nv, 1)), 1.0):
            args = _good_args(model, names)
            args[i] = bad
            with pytest.raises(ShapeError, match=rf"^{name}:"):
                func(model, data, *args)


@pytest.mark.parametrize("func", list(_WITH_DATA), ids=lambda f: f.__name__)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_any_non_finite_entry_raises_non_finite_error(robot, func, bad):
    """Every entry of every argument, even where a NaN would not reach the result (Pinocchio's
    CRBA never applies the first joint's placement, so M does not see a NaN first angle)."""
    model, data = robot
    names = _WITH_DATA[func]
    for i, name in enumerate(names):
        for k in range(len(_good_args(model, names)[i])):
            args = _good_args(model, names)
            args[i][k] = bad
            with pytest.raises(NonFiniteError, match=rf"^{name}:"):
                func(model, data, *args)
            if func in (dyn.inverse_dynamics, dyn.forward_dynamics):
                with pytest.raises(NonFiniteError, match=rf"^{name}:"):
                    func(model, data, *args, friction=True)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_friction_functions_refuse_non_finite_velocity(robot, bad):
    model, _ = robot
    for k in range(model.nv):
        dq = np.ones(model.nv)
        dq[k] = bad
        for width in (0.0, 0.1):
            with pytest.raises(NonFiniteError, match=r"^dq:"):
                dyn.friction_torque(model, dq, smooth_width=width)
            with pytest.raises(NonFiniteError, match=r"^dq:"):
                dyn.friction_regressor(dq, smooth_width=width)


def test_friction_bad_options():
    model = _model("fixed/kuka")
    dq = np.ones(5)
    for width in (-0.1, np.nan, "wide"):
        with pytest.raises(OptionError):
            dyn.friction_torque(model, dq, smooth_width=width)
        with pytest.raises(OptionError):
            dyn.friction_regressor(dq, smooth_width=width)
    with pytest.raises(ParameterError):
        dyn.friction_torque(model, dq, damping=-np.ones(5))
    with pytest.raises(ShapeError):
        dyn.friction_torque(model, dq, coulomb=np.ones(4))
    with pytest.raises(ShapeError):
        dyn.friction_torque(model, np.ones(4))
    with pytest.raises(ShapeError):
        dyn.friction_regressor(np.ones((5, 1)))


def test_overflow_raises_instead_of_returning_inf():
    model = _model("fixed/kuka")
    data = model.createData()
    with pytest.raises(NonFiniteError, match="overflow"):
        dyn.inverse_dynamics(model, data, np.zeros(5), np.full(5, 1e200), np.zeros(5))


def test_array_likes_are_accepted_and_give_the_same_numbers():
    model = _model("fixed/kuka")
    data = model.createData()
    q, dq, dq_r, ddq_r = [0.1, 0.2, -0.3, 0.4, 0.5], [1, 0, 0, 0, 2], [0.0] * 5, (1, 2, 3, 4, 5)
    as_arrays = [np.asarray(x, dtype=float) for x in (q, dq, dq_r, ddq_r)]
    np.testing.assert_array_equal(
        dyn.slotine_li_regressor(model, data, q, dq, dq_r, ddq_r),
        dyn.slotine_li_regressor(model, data, *as_arrays),
    )
    np.testing.assert_array_equal(dyn.friction_regressor(dq), dyn.friction_regressor(as_arrays[1]))
