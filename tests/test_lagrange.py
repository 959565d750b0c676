"""youbot_model.lagrange (thesis eqs. (24)-(42)) against Pinocchio and finite differences.

Pinocchio's recursive algorithms (CRBA, RNEA, ABA and their derivatives) are an independent
implementation of the same rigid-body dynamics; the twist formulas must agree with them to
rounding at every sampled state.  Tolerance ``TOL`` = 1e-10 on the *mixed* error
``max|a − b| / max(1, max|b|)``: absolute for quantities of magnitude below one (in SI units),
relative to the largest entry above.  Finite-difference checks use a fourth-order central stencil
whose truncation and rounding errors are bounded below ``TOL_FD`` (see :func:`_diff`).

States: ``N_STATES`` per robot, seeded by the robot's name; ``q`` uniform within the joint limits
(infinite limits clipped to ±π), ``q̇`` uniform in ±π rad/s, ``q̈`` uniform in ±10 rad/s².
"""

from __future__ import annotations

import functools
import zlib
from dataclasses import dataclass, fields

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from youbot_model import lagrange as lg
from youbot_model.exceptions import NonFiniteError, ShapeError
from youbot_model.poe import PoEModel, extract

TOL = 1e-10
TOL_FD = 1e-8
N_STATES = 200

YOUBOTS = [f"{b}-{p}" for b in ("fixed", "yaw", "planar") for p in ("kuka", "thesis")]
EXAMPLES = {"ur5": "tool0", "panda": "panda_hand"}
ROBOTS = [*YOUBOTS, *EXAMPLES]


@dataclass(frozen=True)
class Case:
    """A robot: Pinocchio model and data, its PoE model and seeded random states."""

    name: str
    model: pin.Model
    data: pin.Data
    pm: PoEModel
    q: np.ndarray  # (N_STATES, n) [rad; m]
    dq: np.ndarray  # (N_STATES, n) [rad/s; m/s]
    ddq: np.ndarray  # (N_STATES, n) [rad/s²; m/s²]
    tau: np.ndarray  # (N_STATES, n) Pinocchio's rnea(q, dq, ddq) [N·m; N]


@dataclass(frozen=True)
class Results:
    """youbot_model.lagrange's answers at every state of a :class:`Case` (computed once)."""

    M: np.ndarray  # mass_matrix(q)
    dM: np.ndarray  # mass_matrix_derivatives(q)
    C: np.ndarray  # coriolis_matrix(q, dq)
    C_ddq: np.ndarray  # coriolis_matrix(q, ddq): a second velocity argument
    G: np.ndarray  # gravity(q)
    P: np.ndarray  # potential_energy(q)
    tau: np.ndarray  # inverse_dynamics(q, dq, ddq)
    acc: np.ndarray  # forward_dynamics(q, dq, Case.tau)
    Mdot_fd: np.ndarray  # d/dt M(q + t dq) at t = 0, finite differences
    Pdot_fd: np.ndarray  # d/dt P(q + t dq) at t = 0, finite differences


def _load(name: str) -> tuple[pin.Model, str]:
    if name in EXAMPLES:
        return ym.load_example_robot(name).model, EXAMPLES[name]
    base, params = name.split("-")
    return ym.load(base, params).model, ym.TOOL_FRAME


@functools.cache
def case(name: str) -> Case:
    model, tool = _load(name)
    assert model.existFrame(tool), tool
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    shape = (N_STATES, model.nv)
    q = rng.uniform(lo, hi, shape)
    dq = rng.uniform(-np.pi, np.pi, shape)
    ddq = rng.uniform(-10.0, 10.0, shape)
    data = model.createData()
    tau = np.array([pin.rnea(model, data, *x) for x in zip(q, dq, ddq, strict=True)])
    return Case(name, model, data, extract(model, tool_frame=tool), q, dq, ddq, tau)


@functools.cache
def results(name: str) -> Results:
    c = case(name)
    pm = c.pm
    M = functools.partial(lg.mass_matrix, pm)
    P = functools.partial(lg.potential_energy, pm)
    out: dict[str, list] = {f.name: [] for f in fields(Results)}
    for q, dq, ddq, tau in zip(c.q, c.dq, c.ddq, c.tau, strict=True):
        out["M"].append(M(q))
        out["dM"].append(lg.mass_matrix_derivatives(pm, q))
        out["C"].append(lg.coriolis_matrix(pm, q, dq))
        out["C_ddq"].append(lg.coriolis_matrix(pm, q, ddq))
        out["G"].append(lg.gravity(pm, q))
        out["P"].append(P(q))
        out["tau"].append(lg.inverse_dynamics(pm, q, dq, ddq))
        out["acc"].append(lg.forward_dynamics(pm, q, dq, tau))
        out["Mdot_fd"].append(_diff(M, q, dq))
        out["Pdot_fd"].append(_diff(P, q, dq))
    return Results(**{k: np.array(v) for k, v in out.items()})


def err(a: np.ndarray, b: np.ndarray) -> float:
    """Mixed error: ``max|a − b| / max(1, max|b|)``."""
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def assert_all_close(errors: list[float], tol: float, what: str) -> None:
    worst = int(np.argmax(errors))
    assert errors[worst] <= tol, f"{what}: error {errors[worst]:.3g} > {tol:g} at state {worst}"


def _diff(f, x: np.ndarray, direction: np.ndarray, h: float = 1e-3) -> np.ndarray:
    """Directional derivative of ``f`` at ``x`` along ``direction`` (4th-order central stencil).

    The stencil steps ``h`` along the unit direction ``u``, then scales by ``|direction|``.
    Truncation ``h⁴/30 |∂⁵f/∂u⁵|`` ≈ 3e-14 |f| for trigonometric entries of moderate frequency,
    rounding ≈ 1.5 ε |f| / h ≈ 3e-13 |f|: both well below ``TOL_FD``.
    """
    size = float(np.linalg.norm(direction))
    if size == 0.0:
        return np.zeros_like(np.asarray(f(x)))
    u = direction / size
    fp1, fm1 = f(x + h * u), f(x - h * u)
    fp2, fm2 = f(x + 2 * h * u), f(x - 2 * h * u)
    return size * (8.0 * (fp1 - fm1) - (fp2 - fm2)) / (12.0 * h)


def pin_M(c: Case, q: np.ndarray) -> np.ndarray:
    """CRBA's inertia matrix, its upper triangle mirrored (all Pinocchio promises to fill)."""
    M = pin.crba(c.model, c.data, q)
    return np.triu(M) + np.triu(M, 1).T


def pin_g(c: Case, q: np.ndarray) -> np.ndarray:
    return pin.computeGeneralizedGravity(c.model, c.data, q).copy()


param_robots = pytest.mark.parametrize("name", ROBOTS)


# --------------------------------------------------------------------------- against Pinocchio


@param_robots
def test_mass_matrix_matches_crba(name):
    c, r = case(name), results(name)
    errors = [err(M, pin_M(c, q)) for q, M in zip(c.q, r.M, strict=True)]
    assert_all_close(errors, TOL, "M vs crba")


@param_robots
def test_mass_matrix_is_symmetric_positive_definite(name):
    for M in results(name).M:
        assert err(M, M.T) <= 1e-14
        assert np.all(np.linalg.eigvalsh(M) > 0.0)


def test_crba_upper_triangle_is_the_full_matrix():
    """Whatever Pinocchio leaves below the diagonal, its upper triangle is the whole M."""
    c = case("panda")
    for q, M in list(zip(c.q, results("panda").M, strict=True))[:10]:
        upper = np.triu(pin.crba(c.model, c.data, q))
        assert err(np.triu(M), upper) <= TOL
        assert err(M, upper + np.triu(upper, 1).T) <= TOL


@param_robots
def test_gravity_matches_pinocchio(name):
    c, r = case(name), results(name)
    errors = [err(G, pin_g(c, q)) for q, G in zip(c.q, r.G, strict=True)]
    assert_all_close(errors, TOL, "G vs computeGeneralizedGravity")


@param_robots
def test_potential_energy_matches_pinocchio(name):
    c, r = case(name), results(name)
    ref = np.array([pin.computePotentialEnergy(c.model, c.data, q) for q in c.q])
    errors = [err(np.array([a]), np.array([b])) for a, b in zip(r.P, ref, strict=True)]
    assert_all_close(errors, TOL, "P vs computePotentialEnergy")


@param_robots
def test_coriolis_torque_matches_nonlinear_effects(name):
    c, r = case(name), results(name)
    errors = []
    for q, dq, C in zip(c.q, c.dq, r.C, strict=True):
        h = pin.nonLinearEffects(c.model, c.data, q, dq) - pin_g(c, q)
        errors.append(err(C @ dq, h))
    assert_all_close(errors, TOL, "C q̇ vs nonLinearEffects − g")


@param_robots
def test_coriolis_matrix_matches_rnea_velocity_derivative(name):
    """For the Christoffel C, ``∂(C(q, q̇) q̇)/∂q̇ = 2 C(q, q̇)``: compare the whole matrix."""
    c, r = case(name), results(name)
    errors = []
    for q, dq, C in zip(c.q, c.dq, r.C, strict=True):
        _, dtau_dv, _ = pin.computeRNEADerivatives(c.model, c.data, q, dq, np.zeros_like(dq))
        errors.append(err(2.0 * C, dtau_dv))
    assert_all_close(errors, TOL, "2C vs ∂rnea/∂q̇")


@param_robots
def test_mass_matrix_derivatives_match_rnea_position_derivative(name):
    """``∂(M(q) q̈ + g(q))/∂q − ∂g/∂q`` at ``q̇ = 0`` is ``Σ_j ∂M_ij/∂q_k q̈_j``."""
    c, r = case(name), results(name)
    errors = []
    for q, ddq, dM in zip(c.q, c.ddq, r.dM, strict=True):
        dtau_dq, _, _ = pin.computeRNEADerivatives(c.model, c.data, q, np.zeros_like(q), ddq)
        dg_dq = pin.computeGeneralizedGravityDerivatives(c.model, c.data, q)
        errors.append(err(np.einsum("kij,j->ik", dM, ddq), dtau_dq - dg_dq))
    assert_all_close(errors, TOL, "∂M/∂θ q̈ vs ∂rnea/∂q")


@param_robots
def test_inverse_dynamics_matches_rnea(name):
    c, r = case(name), results(name)
    errors = [err(a, b) for a, b in zip(r.tau, c.tau, strict=True)]
    assert_all_close(errors, TOL, "τ vs rnea")


@param_robots
def test_forward_dynamics_matches_aba(name):
    c, r = case(name), results(name)
    errors = [
        err(acc, pin.aba(c.model, c.data, q, dq, tau))
        for q, dq, tau, acc in zip(c.q, c.dq, c.tau, r.acc, strict=True)
    ]
    assert_all_close(errors, TOL, "q̈ vs aba")


@pytest.mark.parametrize("name", ROBOTS)
def test_dynamics_matrices_are_the_three_terms_of_one_pass(name):
    """dynamics_matrices: M, C, G of mass_matrix, coriolis_matrix and gravity, in one pass."""
    c, r = case(name), results(name)
    for k in range(0, N_STATES, 20):
        M, C, G = lg.dynamics_matrices(c.pm, c.q[k], c.dq[k])
        assert err(M, r.M[k]) == 0.0 and err(C, r.C[k]) == 0.0 and err(G, r.G[k]) == 0.0


@pytest.mark.parametrize("name", ["fixed-kuka", "planar-thesis", "panda"])
def test_results_do_not_depend_on_the_reference_configuration(name):
    """θ = q − q_ref: a PoE model extracted at another q_ref gives the same dynamics."""
    c, r = case(name), results(name)
    pm = extract(c.model, tool_frame=EXAMPLES.get(name, ym.TOOL_FRAME), q_ref=c.q[-1])
    for i in range(10):
        assert err(lg.inverse_dynamics(pm, c.q[i], c.dq[i], c.ddq[i]), r.tau[i]) <= TOL
        assert err(lg.mass_matrix(pm, c.q[i]), r.M[i]) <= TOL


# --------------------------------------------------------------------------- finite differences


@param_robots
def test_mass_matrix_derivatives_match_finite_differences(name):
    """Along q̇ at every state (``Σ_k ∂M/∂θ_k q̇_k``), and coordinate by coordinate at a few."""
    c, r = case(name), results(name)
    errors = [
        err(np.einsum("kij,k->ij", dM, dq), fd) for dq, dM, fd in zip(c.dq, r.dM, r.Mdot_fd, strict=True)
    ]
    assert_all_close(errors, TOL_FD, "∂M/∂θ · q̇ vs finite differences")
    M = functools.partial(lg.mass_matrix, c.pm)
    for q, dM in list(zip(c.q, r.dM, strict=True))[:5]:
        fd = np.array([_diff(M, q, e) for e in np.eye(len(q))])
        assert err(dM, fd) <= TOL_FD


@param_robots
def test_gravity_is_the_gradient_of_the_potential(name):
    c, r = case(name), results(name)
    errors = [err(np.array([G @ dq]), np.array([fd])) for dq, G, fd in zip(c.dq, r.G, r.Pdot_fd, strict=True)]
    assert_all_close(errors, TOL_FD, "G · q̇ vs d/dt P by finite differences")


@param_robots
def test_mdot_minus_2c_is_skew_symmetric(name):
    r = results(name)
    errors = []
    for Mdot, C in zip(r.Mdot_fd, r.C, strict=True):
        N = Mdot - 2.0 * C
        errors.append(float(np.max(np.abs(N + N.T))) / max(1.0, float(np.max(np.abs(Mdot)))))
    assert_all_close(errors, TOL_FD, "Ṁ − 2C skew-symmetric")


# --------------------------------------------------------------------------- algebraic properties


@param_robots
def test_christoffel_coriolis_is_symmetric_in_its_velocity_arguments(name):
    c, r = case(name), results(name)
    errors = [err(C_a @ b, C_b @ a) for a, b, C_a, C_b in zip(c.dq, c.ddq, r.C, r.C_ddq, strict=True)]
    assert_all_close(errors, TOL, "C(q, a) b vs C(q, b) a")


def test_forward_dynamics_inverts_inverse_dynamics_with_friction():
    c = case("yaw-kuka")
    for q, dq, ddq in list(zip(c.q, c.dq, c.ddq, strict=True))[:20]:
        tau = lg.inverse_dynamics(c.pm, q, dq, ddq, with_friction=True)
        F = lg.friction(c.pm, dq)
        assert err(tau, lg.inverse_dynamics(c.pm, q, dq, ddq) + F) <= TOL
        assert err(lg.forward_dynamics(c.pm, q, dq, tau, with_friction=True), ddq) <= TOL
        assert err(lg.forward_dynamics(c.pm, q, dq, tau - F), ddq) <= TOL


# --------------------------------------------------------------------------- friction


def test_friction_formula():
    c = case("fixed-kuka")
    d = np.array([1.0, 2.0, 0.5, 0.0, 3.0])
    f = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    dq = np.array([2.0, -1.0, 0.0, -3.0, 1e-300])
    expected = np.array([2.0 + 0.1, -2.0 - 0.2, 0.0, -0.4, 3e-300 + 0.5])
    assert np.array_equal(lg.friction(c.pm, dq, d, f), expected)


def test_friction_defaults_to_the_model():
    c = case("yaw-thesis")
    dq = c.dq[0]
    expected = c.model.damping * dq + c.model.friction * np.sign(dq)
    assert err(lg.friction(c.pm, dq), expected) <= 1e-15
    assert np.array_equal(lg.friction(c.pm, np.zeros(6)), np.zeros(6))


# --------------------------------------------------------------------------- bad inputs


def _calls(pm: PoEModel, n: int):
    z = np.zeros(n)
    return {
        "mass_matrix": lambda x: lg.mass_matrix(pm, x),
        "mass_matrix_derivatives": lambda x: lg.mass_matrix_derivatives(pm, x),
        "gravity": lambda x: lg.gravity(pm, x),
        "potential_energy": lambda x: lg.potential_energy(pm, x),
        "coriolis_matrix q": lambda x: lg.coriolis_matrix(pm, x, z),
        "coriolis_matrix dq": lambda x: lg.coriolis_matrix(pm, z, x),
        "friction dq": lambda x: lg.friction(pm, x),
        "friction d": lambda x: lg.friction(pm, z, d=x),
        "friction f": lambda x: lg.friction(pm, z, f=x),
        "inverse_dynamics q": lambda x: lg.inverse_dynamics(pm, x, z, z),
        "inverse_dynamics dq": lambda x: lg.inverse_dynamics(pm, z, x, z),
        "inverse_dynamics ddq": lambda x: lg.inverse_dynamics(pm, z, z, x),
        "forward_dynamics q": lambda x: lg.forward_dynamics(pm, x, z, z),
        "forward_dynamics dq": lambda x: lg.forward_dynamics(pm, z, x, z),
        "forward_dynamics tau": lambda x: lg.forward_dynamics(pm, z, z, x),
        "dynamics_matrices q": lambda x: lg.dynamics_matrices(pm, x, z),
        "dynamics_matrices dq": lambda x: lg.dynamics_matrices(pm, z, x),
    }


BAD = {
    "short": (np.zeros(4), ShapeError),
    "long": (np.zeros(6), ShapeError),
    "matrix": (np.zeros((5, 1)), ShapeError),
    "scalar": (0.0, ShapeError),
    "text": ("abc", ShapeError),
    "nan": (np.array([0.0, np.nan, 0.0, 0.0, 0.0]), NonFiniteError),
    "inf": (np.array([0.0, 0.0, 0.0, np.inf, 0.0]), NonFiniteError),
}


@pytest.mark.parametrize("bad", BAD, ids=str)
def test_bad_inputs_raise(bad):
    c = case("fixed-kuka")
    value, error = BAD[bad]
    for what, call in _calls(c.pm, 5).items():
        with pytest.raises(error):
            call(value)
            pytest.fail(f"{what} accepted {bad} input")


def test_array_likes_are_accepted():
    c = case("fixed-kuka")
    q = c.q[0]
    assert err(lg.mass_matrix(c.pm, list(q)), lg.mass_matrix(c.pm, q)) == 0.0
    assert lg.gravity(c.pm, tuple(q)).dtype == np.float64


def test_a_model_without_bodies_has_no_dynamics():
    pm = case("fixed-kuka").pm
    bare = PoEModel(twists=pm.twists, g_st0=pm.g_st0, q_ref=pm.q_ref)
    with pytest.raises(ShapeError, match="link_inertias"):
        lg.mass_matrix(bare, pm.q_ref)
    with pytest.raises(ShapeError, match="link_inertias"):
        lg.gravity(bare, pm.q_ref)
