"""Property tests of youbot_model.screws against scipy's matrix exponential and the group laws."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from youbot_model import screws as sc
from youbot_model.exceptions import NonFiniteError, ShapeError

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True)
#: for the tests that call scipy's expm / logm (a few ms each)
SCIPY_SETTINGS = settings(max_examples=50, deadline=None, derandomize=True)
PI = math.pi

# ---------------------------------------------------------------- strategies

coord = st.floats(-1.0, 1.0, allow_nan=False)
vec3 = st.tuples(coord, coord, coord).map(np.array)
unit3 = vec3.filter(lambda a: np.linalg.norm(a) > 0.1).map(lambda a: a / np.linalg.norm(a))
lengths = st.floats(-2.0, 2.0, allow_nan=False)
vec6 = st.tuples(*(st.floats(-2.0, 2.0, allow_nan=False),) * 6).map(np.array)

tiny_angle = st.floats(1e-12, 1e-6)
near_pi = st.floats(PI - 1e-9, PI)
any_angle = st.floats(0.0, PI)
moderate_angle = st.floats(1e-3, 3.0)


def rotvec(angle):
    return st.tuples(unit3, angle).map(lambda t: t[0] * t[1])


def twist(angle):
    return st.tuples(vec3, unit3, angle).map(lambda t: np.concatenate((t[0], t[1] * t[2])))


angles = st.one_of(tiny_angle, near_pi, any_angle, st.just(0.0))
rotvecs = rotvec(angles)


def transform(xi: np.ndarray) -> np.ndarray:
    return scipy.linalg.expm(sc.wedge(xi))


#: rigid transforms, built with exp_se3 (itself checked against scipy's expm below)
transforms = st.tuples(vec3, rotvec(any_angle)).map(lambda t: sc.exp_se3(np.concatenate((t[0], t[1]))))


def rot_error(R1: np.ndarray, R2: np.ndarray) -> float:
    return float(np.abs(R1 - R2).max())


# ---------------------------------------------------------------- hat / vex, wedge / vee (eqs. 4, 5, 8)


@SETTINGS
@given(vec3, vec3)
def test_hat_is_the_cross_product(a, b):
    assert np.allclose(sc.hat(a) @ b, np.cross(a, b), rtol=0, atol=1e-15)
    assert np.array_equal(sc.hat(a), -sc.hat(a).T)


@SETTINGS
@given(vec3, st.lists(coord, min_size=9, max_size=9).map(lambda x: np.reshape(x, (3, 3))))
def test_vex_inverts_hat_and_takes_the_antisymmetric_part(a, M):
    assert np.array_equal(sc.vex(sc.hat(a)), a)
    K = 0.5 * (M - M.T)
    assert np.allclose(sc.hat(sc.vex(M)), K, rtol=0, atol=1e-16)
    r = M  # thesis eq. (8), written out
    expected = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2
    assert np.array_equal(sc.vex(M), expected)


@SETTINGS
@given(vec6)
def test_wedge_vee_are_inverse(xi):
    X = sc.wedge(xi)
    assert np.array_equal(sc.vee(X), xi)
    assert np.array_equal(X[3], np.zeros(4))
    assert np.array_equal(X[:3, :3], sc.hat(xi[3:]))
    assert np.array_equal(X[:3, 3], xi[:3])


# ---------------------------------------------------------------- SO(3) exponential / logarithm


@SCIPY_SETTINGS
@given(rotvecs)
def test_exp_so3_matches_expm(w):
    R = sc.exp_so3(w)
    assert rot_error(R, scipy.linalg.expm(sc.hat(w))) < 1e-14
    assert np.abs(R.T @ R - np.eye(3)).max() < 1e-15 * 4
    assert abs(np.linalg.det(R) - 1.0) < 1e-15 * 4


@SETTINGS
@given(rotvec(st.one_of(tiny_angle, any_angle, st.just(0.0))))
def test_log_so3_inverts_exp(w):
    assert np.abs(sc.log_so3(sc.exp_so3(w)) - w).max() < 2e-15


@SETTINGS
@given(unit3, tiny_angle)
def test_log_so3_relative_accuracy_near_zero(u, t):
    w = u * t
    w2 = sc.log_so3(sc.exp_so3(w))
    assert np.linalg.norm(w2 - w) <= 1e-15 * t


@SETTINGS
@given(unit3, near_pi)
def test_log_so3_near_pi(u, t):
    w = u * t
    R = sc.exp_so3(w)
    w2 = sc.log_so3(R)
    assert np.linalg.norm(w2) <= PI
    assert rot_error(sc.exp_so3(w2), R) < 2e-15
    if PI - t > 1e-13:  # the sign of ω is decided by sin θ > rounding noise
        assert np.abs(w2 - w).max() < 4e-15
    else:  # a half turn: ω and −ω are the same rotation
        assert min(np.abs(w2 - w).max(), np.abs(w2 + w).max()) < 4e-15


def test_log_so3_exactly_pi_and_identity():
    for axis in np.eye(3):
        R = sc.exp_so3(PI * axis)
        w = sc.log_so3(R)
        assert np.isclose(np.linalg.norm(w), PI, rtol=0, atol=1e-15)
        assert rot_error(sc.exp_so3(w), R) < 1e-15
    assert np.array_equal(sc.log_so3(np.eye(3)), np.zeros(3))


@SCIPY_SETTINGS
@given(transforms)
def test_log_so3_matches_scipy_logm(g):
    R = g[:3, :3]
    w = sc.log_so3(R)
    if np.linalg.norm(w) < PI - 1e-6:  # logm's principal branch is ambiguous at π
        assert np.abs(sc.hat(w) - np.real(scipy.linalg.logm(R))).max() < 1e-12


# ---------------------------------------------------------------- the thesis' eq. (9)


def test_eq9_is_nan_at_identity():
    assert np.all(np.isnan(sc.exp_coords_eq9(np.eye(3))))


@SETTINGS
@given(unit3, st.floats(1e-12, 1e-8))
def test_eq9_fails_at_tiny_angles(u, t):
    w = u * t
    R = sc.exp_so3(w)
    assert np.linalg.norm(sc.log_so3(R) - w) <= 1e-15 * t  # the robust logarithm is fine
    eq9 = sc.exp_coords_eq9(R)
    assert not np.all(np.isfinite(eq9))  # trace rounds to 3: θ = 0, 0/0


@SETTINGS
@given(unit3, near_pi)
def test_eq9_loses_accuracy_near_pi(u, t):
    w = u * t
    R = sc.exp_so3(w)
    eq9 = sc.exp_coords_eq9(R)
    robust = sc.log_so3(R)
    err_eq9 = np.abs(eq9 - w).max() if np.all(np.isfinite(eq9)) else np.inf
    assert err_eq9 > 1e-3  # arccos near −1 and Ř / sin θ with sin θ → 0
    if PI - t > 1e-13:
        assert np.abs(robust - w).max() < 4e-15


def test_eq9_angle_loses_digits_at_small_angles():
    """arccos near 1: the angle itself is poor at 1e-7 rad; ωθ survives (θ/sin θ ≈ 1)."""
    t = 1e-7
    R = sc.exp_so3([t, 0.0, 0.0])
    theta = np.arccos((np.trace(R) - 1) / 2)
    assert abs(theta - t) / t > 1e-3
    assert abs(np.linalg.norm(sc.log_so3(R)) - t) / t < 1e-15
    assert np.abs(sc.exp_coords_eq9(R) - [t, 0.0, 0.0]).max() / t < 1e-14


def test_eq9_error_grows_towards_pi():
    u = np.array([1.0, 2.0, 2.0]) / 3.0
    errs = []
    for d in (1e-2, 1e-4, 1e-6):
        w = u * (PI - d)
        errs.append(np.abs(sc.exp_coords_eq9(sc.exp_so3(w)) - w).max())
    assert errs[0] < 1e-11 and errs[2] > 1e-6
    assert errs[0] < errs[1] < errs[2]


@SETTINGS
@given(rotvec(moderate_angle))
def test_eq9_agrees_with_log_so3_at_moderate_angles(w):
    R = sc.exp_so3(w)
    assert np.abs(sc.exp_coords_eq9(R) - sc.log_so3(R)).max() < 1e-12


def test_eq9_emits_no_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for R in (np.eye(3), sc.exp_so3([1e-9, 0.0, 0.0]), sc.exp_so3([0.0, 0.0, PI])):
            sc.exp_coords_eq9(R)
    assert caught == []


# ---------------------------------------------------------------- SE(3)


@SCIPY_SETTINGS
@given(st.one_of(twist(angles), vec6))
def test_exp_se3_matches_expm(xi):
    assert np.abs(sc.exp_se3(xi) - transform(xi)).max() < 1e-14


@SETTINGS
@given(st.one_of(twist(st.one_of(tiny_angle, any_angle, st.just(0.0)))))
def test_log_se3_inverts_exp(xi):
    assert np.abs(sc.log_se3(sc.exp_se3(xi)) - xi).max() < 1e-14


@SETTINGS
@given(vec3, unit3, near_pi)
def test_log_se3_near_pi(v, u, t):
    xi = np.concatenate((v, u * t))
    g = sc.exp_se3(xi)
    xi2 = sc.log_se3(g)
    assert np.abs(sc.exp_se3(xi2) - g).max() < 1e-14
    if PI - t > 1e-13:
        assert np.abs(xi2 - xi).max() < 1e-14


@SCIPY_SETTINGS
@given(vec3, unit3, st.floats(-2 * PI, 2 * PI))
def test_exp_twist_matches_expm(v, w, theta):
    for xi in (np.concatenate((v, w)), sc.twist_prismatic(w)):
        expected = scipy.linalg.expm(sc.wedge(xi) * theta)
        assert np.abs(sc.exp_twist(xi, theta) - expected).max() < 1e-13


@SETTINGS
@given(vec3, st.floats(-2.0, 2.0), st.floats(-2 * PI, 2 * PI))
def test_exp_twist_non_unit_axis_equals_exp_se3(v, scale, theta):
    xi = np.concatenate((v, np.array([0.3, -0.2, 0.1]) * scale))
    assert np.abs(sc.exp_twist(xi, theta) - sc.exp_se3(xi * theta)).max() < 1e-15 * 8


@SETTINGS
@given(unit3, vec3, st.floats(-2 * PI, 2 * PI))
def test_revolute_twist_fixes_its_axis(w, q, theta):
    """eq. (2): e^{ξ̂θ} of ξ = [−ω × q; ω] rotates about the line through q along ω."""
    xi = sc.twist_revolute(w, q)
    g = sc.exp_twist(xi, theta)
    for point in (q, q + 0.7 * w):
        assert np.abs(g[:3, :3] @ point + g[:3, 3] - point).max() < 1e-14
    assert np.abs(g[:3, :3] - sc.exp_so3(w * theta)).max() < 1e-14


@SETTINGS
@given(unit3, lengths)
def test_prismatic_twist_translates(v, d):
    g = sc.exp_twist(sc.twist_prismatic(v), d)
    assert np.array_equal(g[:3, :3], np.eye(3))
    assert np.allclose(g[:3, 3], v * d, rtol=0, atol=1e-16)


@SETTINGS
@given(transforms)
def test_inverse_se3(g):
    assert np.abs(sc.inverse_se3(g) @ g - np.eye(4)).max() < 1e-15 * 8


# ---------------------------------------------------------------- adjoint, Lie bracket (eqs. 16, 39)


@SETTINGS
@given(transforms, vec6)
def test_adjoint_conjugates_the_twist(g, xi):
    lhs = sc.wedge(sc.adjoint(g) @ xi)
    rhs = g @ sc.wedge(xi) @ sc.inverse_se3(g)
    assert np.abs(lhs - rhs).max() < 1e-14


@SETTINGS
@given(transforms, transforms)
def test_adjoint_is_a_homomorphism(g1, g2):
    assert np.abs(sc.adjoint(g1 @ g2) - sc.adjoint(g1) @ sc.adjoint(g2)).max() < 1e-14
    assert np.abs(sc.adjoint(sc.inverse_se3(g1)) @ sc.adjoint(g1) - np.eye(6)).max() < 1e-14


@SETTINGS
@given(vec6, vec6)
def test_lie_bracket_is_the_commutator(a, b):
    A, B = sc.wedge(a), sc.wedge(b)
    assert np.abs(sc.lie_bracket(a, b) - sc.vee(A @ B - B @ A)).max() < 1e-14
    assert np.abs(sc.ad(a) @ b - sc.lie_bracket(a, b)).max() < 1e-14


@SETTINGS
@given(vec6, vec6, vec6)
def test_lie_bracket_antisymmetric_and_jacobi(a, b, c):
    br = sc.lie_bracket
    assert np.array_equal(br(a, b), -br(b, a))
    assert np.array_equal(br(a, a), np.zeros(6))
    jacobi = br(a, br(b, c)) + br(b, br(c, a)) + br(c, br(a, b))
    assert np.abs(jacobi).max() < 1e-13


@SETTINGS
@given(transforms, vec6, vec6)
def test_adjoint_preserves_brackets(g, a, b):
    Ad = sc.adjoint(g)
    lhs = Ad @ sc.lie_bracket(a, b)
    assert np.abs(lhs - sc.lie_bracket(Ad @ a, Ad @ b)).max() < 1e-13


@SETTINGS
@given(transforms, vec6)
def test_ad_is_the_derivative_of_adjoint(g, eta):
    """d/dt Ad_{exp(η̂t) g} at t = 0 equals ad(η) Ad_g (central differences)."""
    h = 1e-6
    Ap = sc.adjoint(sc.exp_se3(h * eta) @ g)
    Am = sc.adjoint(sc.exp_se3(-h * eta) @ g)
    assert np.abs((Ap - Am) / (2 * h) - sc.ad(eta) @ sc.adjoint(g)).max() < 1e-8


# ---------------------------------------------------------------- left Jacobian of SO(3)


@SETTINGS
@given(rotvec(st.one_of(tiny_angle, any_angle, st.just(0.0))))
def test_left_jacobian_inverse(w):
    prod = sc.left_jacobian_so3(w) @ sc.left_jacobian_so3_inv(w)
    assert np.abs(prod - np.eye(3)).max() < 1e-14


@SETTINGS
@given(rotvec(st.floats(0.0, PI - 1e-3)), unit3)
def test_left_jacobian_maps_rates_to_spatial_angular_velocity(w, dw):
    """Ṙ Rᵀ = (J_l(φ) φ̇)^ for R(t) = exp(φ + t φ̇) (central differences)."""
    h = 1e-6
    dR = (sc.exp_so3(w + h * dw) - sc.exp_so3(w - h * dw)) / (2 * h)
    omega = sc.vex(dR @ sc.exp_so3(w).T)
    assert np.abs(omega - sc.left_jacobian_so3(w) @ dw).max() < 1e-9


@SETTINGS
@given(rotvec(st.one_of(tiny_angle, st.floats(1e-6, 0.2))))
def test_left_jacobians_near_zero_match_series(w):
    W = sc.hat(w)
    Jl = np.eye(3) + W / 2 + W @ W / 6 + W @ W @ W / 24  # Σ Wᵏ/(k+1)!
    Jinv = np.eye(3) - W / 2 + W @ W / 12  # Bernoulli series, next term O(θ⁴)
    t = np.linalg.norm(w)
    assert np.abs(sc.left_jacobian_so3(w) - Jl).max() < 1e-16 + t**4 / 100
    assert np.abs(sc.left_jacobian_so3_inv(w) - Jinv).max() < 1e-16 + t**4 / 500


@SETTINGS
@given(vec6)
def test_exp_se3_translation_is_left_jacobian(xi):
    assert np.abs(sc.exp_se3(xi)[:3, 3] - sc.left_jacobian_so3(xi[3:]) @ xi[:3]).max() < 1e-15


# ---------------------------------------------------------------- argument checks

VEC3_FUNCS = [sc.hat, sc.exp_so3, sc.left_jacobian_so3, sc.left_jacobian_so3_inv, sc.twist_prismatic]
VEC6_FUNCS = [sc.wedge, sc.exp_se3, sc.ad, lambda x: sc.exp_twist(x, 0.1)]
MAT3_FUNCS = [sc.vex, sc.log_so3, sc.exp_coords_eq9]
MAT4_FUNCS = [sc.vee, sc.log_se3, sc.inverse_se3, sc.adjoint]


@pytest.mark.parametrize("f", VEC3_FUNCS + VEC6_FUNCS + MAT3_FUNCS + MAT4_FUNCS)
@pytest.mark.parametrize("bad", [[1.0, 2.0], np.zeros((2, 2)), np.zeros(5), "abc", None])
def test_bad_shapes_raise(f, bad):
    with pytest.raises(ShapeError):
        f(bad)


@pytest.mark.parametrize(
    ("f", "n"),
    [(f, (3,)) for f in VEC3_FUNCS]
    + [(f, (6,)) for f in VEC6_FUNCS]
    + [(f, (3, 3)) for f in MAT3_FUNCS]
    + [(f, (4, 4)) for f in MAT4_FUNCS],
)
@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_non_finite_raises(f, n, value):
    x = np.zeros(n)
    x.flat[-1] = value
    with pytest.raises(NonFiniteError):
        f(x)


def test_two_argument_checks():
    xi = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    with pytest.raises(NonFiniteError):
        sc.exp_twist(xi, np.nan)
    with pytest.raises(ShapeError):
        sc.exp_twist(xi, [0.1, 0.2])
    with pytest.raises(ShapeError):
        sc.lie_bracket(xi, xi[:5])
    with pytest.raises(NonFiniteError):
        sc.twist_revolute([0.0, 0.0, 1.0], [np.inf, 0.0, 0.0])
    with pytest.raises(ShapeError):
        sc.twist_revolute([0.0, 0.0, 1.0], [0.0, 0.0])
