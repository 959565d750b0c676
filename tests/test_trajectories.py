"""Tests of control.core.trajectories: exact derivatives (by central differences), bounds, filter."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from control.core.trajectories import (
    PROFILES,
    CartesianSample,
    Circle,
    Excitation,
    JointSample,
    Line,
    ObjectCapture,
    OperatorFilter,
    smooth_step,
)
from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError, UnknownNameError, YoubotError
from youbot_model.screws import exp_so3, log_so3

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True)
H = 1e-5  # [s] finite-difference step


def Rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    w = rng.normal(size=3)
    return exp_so3(w / np.linalg.norm(w) * rng.uniform(0.1, 3.0))


def assert_cartesian_derivatives(sample, t: float, h: float = H, tol: float = 1e-6, kink: float = 0.0):
    """v = ṗ, a = v̇, Ṙ = ŵR, dw = ẇ at t by central differences (tolerances relative to scale).

    ``kink``: extra absolute tolerance of a, dw where the jerk jumps (there the central difference
    of v, w is only O(h) accurate: |error| <= jump h/4).
    """
    m, c, p = sample(t - h), sample(t), sample(t + h)

    def close(fd, exact, what, scale):
        err = np.max(np.abs(fd - exact))
        assert err <= tol * (1.0 + scale), f"{what} at t={t}: FD {fd} vs exact {exact} (err {err:.3g})"

    vs = max(np.max(np.abs(c.v)), 1.0)
    close((p.p - m.p) / (2 * h), c.v, "v", vs)
    close((p.v - m.v) / (2 * h), c.a, "a", max(np.max(np.abs(c.a)), vs) * 10 + kink / tol)
    close(log_so3(p.R @ m.R.T) / (2 * h), c.w, "w", max(np.max(np.abs(c.w)), 1.0))
    close((p.w - m.w) / (2 * h), c.dw, "dw", max(np.max(np.abs(c.dw)), 1.0) * 10 + kink / tol)
    # orientation stays a rotation
    assert np.allclose(c.R.T @ c.R, np.eye(3), atol=1e-12) and np.linalg.det(c.R) > 0.0


def assert_sample_shapes(s: CartesianSample) -> None:
    assert isinstance(s, CartesianSample)
    for name in ("p", "v", "w", "a", "dw"):
        x = getattr(s, name)
        assert isinstance(x, np.ndarray) and x.shape == (3,) and x.dtype == np.float64, name
    assert s.R.shape == (3, 3)


# ---------------------------------------------------------------- smooth steps


@pytest.mark.parametrize("profile", PROFILES)
def test_smooth_step_ends_integral_and_derivatives(profile):
    S0, s0, d0, dd0 = smooth_step(0.0, profile)
    S1, s1, d1, dd1 = smooth_step(1.0, profile)
    assert (S0, s0, d0, dd0) == (0.0, 0.0, 0.0, 0.0)
    assert S1 == pytest.approx(0.5, abs=1e-15) and s1 == pytest.approx(1.0, abs=1e-15)
    assert d1 == pytest.approx(0.0, abs=1e-12) and dd1 == pytest.approx(0.0, abs=1e-12)
    assert smooth_step(-3.0, profile)[1] == 0.0 and smooth_step(7.0, profile)[1] == 1.0
    x = np.linspace(0.001, 0.999, 400)
    h = 1e-6
    Sm, sm, dm, _ = smooth_step(x - h, profile)
    Sp, sp, dp, _ = smooth_step(x + h, profile)
    _, s, d, dd = smooth_step(x, profile)
    np.testing.assert_allclose((Sp - Sm) / (2 * h), s, atol=1e-8)
    np.testing.assert_allclose((sp - sm) / (2 * h), d, atol=1e-7)
    np.testing.assert_allclose((dp - dm) / (2 * h), dd, atol=1e-6)
    np.testing.assert_allclose(s + smooth_step(1.0 - x, profile)[1], 1.0, atol=1e-14)  # symmetric
    assert np.all(np.diff(s) > 0.0)


@pytest.mark.parametrize("profile", PROFILES)
def test_cell_maxima_are_the_maxima_on_each_cell(profile):
    """The per-cell maxima behind Excitation's fade-in bounds: upper bounds, and attained."""
    from control.core.trajectories import cell_maxima

    cells = 64
    hi, s_max, ds_max, dds_max = cell_maxima(profile, cells)
    np.testing.assert_allclose(hi, np.arange(1, cells + 1) / cells)
    u = np.linspace(0.0, 1.0, 2001)
    for i in range(cells):
        x = hi[i] - u / cells
        _, s, ds, dds = smooth_step(x, profile)
        for got, dense in ((s_max[i], s), (ds_max[i], np.abs(ds)), (dds_max[i], np.abs(dds))):
            assert dense.max() <= got + 1e-13
            assert got <= dense.max() + 1e-4
    _, _, ds, dds = smooth_step(np.linspace(0, 1, 200001), profile)
    assert ds_max.max() == pytest.approx(np.abs(ds).max(), rel=1e-9)
    assert dds_max.max() == pytest.approx(np.abs(dds).max(), rel=1e-8)


def test_smooth_step_unknown_profile():
    with pytest.raises(UnknownNameError, match="cubic"):
        smooth_step(0.5, "cubic")


# ---------------------------------------------------------------- circle


def test_circle_geometry_period_and_direction():
    c = np.array([0.3, -0.1, 0.2])
    n = np.array([0.0, 1.0, 1.0]) / math.sqrt(2.0)
    circ = Circle(c, 0.05, 4.0, normal=[0, 2, 2], phase=0.3, start_direction=[1, 0, 0])
    for t in np.linspace(-3.0, 13.0, 97):
        s = circ.sample(t)
        assert_sample_shapes(s)
        d = s.p - c
        assert np.linalg.norm(d) == pytest.approx(0.05, abs=1e-15)
        assert d @ n == pytest.approx(0.0, abs=1e-15)
        assert s.v @ n == pytest.approx(0.0, abs=1e-15)
        # constant speed r·2π/T, counter-clockwise about the normal, centripetal acceleration
        assert np.linalg.norm(s.v) == pytest.approx(0.05 * 2 * math.pi / 4.0, rel=1e-13)
        assert np.cross(d, s.v) @ n > 0.0
        np.testing.assert_allclose(s.a, -((2 * math.pi / 4.0) ** 2) * d, atol=1e-15)
        np.testing.assert_array_equal(s.w, 0.0)
        np.testing.assert_array_equal(s.R, np.eye(3))
        np.testing.assert_allclose(circ.sample(t + 4.0).p, s.p, atol=1e-15)  # period
    # phase 0 of the start direction: at t = 0 the point sits 0.3 rad from c + r x̂
    p0 = circ.sample(0.0).p - c
    assert math.acos(p0 @ np.array([1.0, 0, 0]) / 0.05) == pytest.approx(0.3, abs=1e-12)
    # a quarter period is a quarter turn
    q = circ.sample(1.0).p - c
    assert p0 @ q == pytest.approx(0.0, abs=1e-15)


def test_circle_default_start_direction_and_orientation():
    R = Rz(0.7)
    circ = Circle([0, 0, 0.1], 0.1, 2.0, R=R)
    np.testing.assert_allclose(circ.sample(0.0).p, [0.1, 0.0, 0.1], atol=1e-16)
    np.testing.assert_allclose(circ.sample(0.5).p, [0.0, 0.1, 0.1], atol=1e-16)  # ccw about +z
    np.testing.assert_allclose(circ.sample(1.3).R, R, atol=1e-15)


def test_circle_ramp_starts_from_rest_and_reaches_full_rate():
    circ = Circle([0.2, 0.0, 0.05], 0.045, 3.0, ramp=1.5)
    start = circ.sample(0.0)
    np.testing.assert_allclose(start.p, [0.245, 0.0, 0.05], atol=1e-16)
    np.testing.assert_array_equal(start.v, 0.0)
    np.testing.assert_array_equal(start.a, 0.0)
    for t in (-5.0, -1e-9):  # before the start: held at rest
        s = circ.sample(t)
        np.testing.assert_array_equal(s.p, start.p)
        np.testing.assert_array_equal(s.v, 0.0)
    W = 2 * math.pi / 3.0
    for t in np.linspace(0.0, 1.5, 31):
        th, dth, ddth = circ.angle(t)
        assert 0.0 <= dth <= W + 1e-15
    for t in (1.5, 2.0, 7.3):  # after the ramp: full rate, the ramp cost half its duration
        th, dth, ddth = circ.angle(t)
        assert (dth, ddth) == (W, 0.0)
        assert th == pytest.approx(W * (t - 0.75), abs=1e-13)
    np.testing.assert_allclose(circ.sample(2.0 + 3.0).p, circ.sample(2.0).p, atol=1e-15)


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("ramp", [0.0, 0.8])
def test_circle_derivatives_by_finite_differences(profile, ramp):
    circ = Circle([0.1, 0.2, 0.3], 0.09, 2.5, normal=[0.3, -0.2, 1.0], phase=-1.0, ramp=ramp, profile=profile)
    for t in [*np.linspace(-0.5, 6.0, 53), 0.0, ramp, ramp / 2]:
        assert_cartesian_derivatives(circ.sample, float(t))


@SETTINGS
@given(
    center=st.tuples(*(st.floats(-1, 1),) * 3),
    radius=st.floats(0.005, 0.5),
    period=st.floats(0.5, 20.0),
    normal=st.tuples(*(st.floats(-1, 1),) * 3).filter(lambda n: np.linalg.norm(n) > 0.1),
    phase=st.floats(-7.0, 7.0),
    ramp=st.one_of(st.just(0.0), st.floats(0.2, 3.0)),
    t=st.floats(-1.0, 10.0),
)
def test_circle_property_on_circle_and_consistent(center, radius, period, normal, phase, ramp, t):
    circ = Circle(center, radius, period, normal=normal, phase=phase, ramp=ramp)
    s = circ.sample(t)
    n = np.asarray(normal) / np.linalg.norm(normal)
    assert np.linalg.norm(s.p - center) == pytest.approx(radius, rel=1e-12)
    assert (s.p - center) @ n == pytest.approx(0.0, abs=1e-12)
    assert_cartesian_derivatives(circ.sample, t)


# ---------------------------------------------------------------- line


def test_line_rest_at_both_ends_and_holds():
    a, b = np.array([0.3, 0.1, 0.05]), np.array([0.0, 0.1, 0.05])
    line = Line(a, b, 3.0, t0=0.5)
    assert line.length == pytest.approx(0.3) and line.t_end == 3.5
    for t in (-10.0, 0.0, 0.5):
        s = line.sample(t)
        np.testing.assert_array_equal(s.p, a)
        np.testing.assert_array_equal(s.v, 0.0)
        np.testing.assert_array_equal(s.a, 0.0)
    for t in (3.5, 4.0, 1e6):
        s = line.sample(t)
        np.testing.assert_allclose(s.p, b, atol=1e-16)
        np.testing.assert_allclose(s.v, 0.0, atol=1e-15)
        np.testing.assert_allclose(s.a, 0.0, atol=1e-14)
    mid = line.sample(2.0)  # minimum jerk: half way at half time, peak speed 15/8 L/T
    np.testing.assert_allclose(mid.p, (a + b) / 2, atol=1e-15)
    assert np.linalg.norm(mid.v) == pytest.approx(15 / 8 * 0.3 / 3.0, rel=1e-12)
    # on the segment, monotone progress
    prev = -1.0
    for t in np.linspace(0.5, 3.5, 61):
        s = line.sample(t)
        lam = (s.p - a) @ (b - a) / 0.09
        np.testing.assert_allclose(s.p, a + lam * (b - a), atol=1e-15)
        assert lam >= prev
        prev = lam


@pytest.mark.parametrize("profile", PROFILES)
def test_line_derivatives_including_boundaries_and_rotation(profile):
    rng = np.random.default_rng(3)
    R0, R1 = random_rotation(rng), random_rotation(rng)
    line = Line([0.1, 0.2, 0.3], [-0.2, 0.25, 0.1], 1.7, R=R0, t0=-0.4, R_end=R1, profile=profile)
    np.testing.assert_allclose(line.sample(-1.0).R, R0, atol=1e-15)
    np.testing.assert_allclose(line.sample(1.3).R, R1, atol=1e-12)
    ts = [*np.linspace(-1.0, 2.0, 41), -0.4, 1.3, -0.4 + 1e-4, 1.3 - 1e-4]
    jump = 60.0 / 1.7**3 * (line.length + np.linalg.norm(line.rotation)) if profile == "quintic" else 0.0
    for t in ts:
        assert_cartesian_derivatives(line.sample, float(t), tol=1e-6, kink=jump * H / 4 * 1.01)


@SETTINGS
@given(
    start=st.tuples(*(st.floats(-1, 1),) * 3),
    end=st.tuples(*(st.floats(-1, 1),) * 3),
    duration=st.floats(0.3, 10.0),
    t0=st.floats(-2.0, 2.0),
    seed=st.integers(0, 2**16),
    u=st.floats(-0.2, 1.2),
    profile=st.sampled_from(PROFILES),
)
def test_line_property_derivatives(start, end, duration, t0, seed, u, profile):
    rng = np.random.default_rng(seed)
    R0, R1 = random_rotation(rng), random_rotation(rng)
    line = Line(start, end, duration, R=R0, t0=t0, R_end=R1, profile=profile)
    # the quintic's jerk jumps by 60/D³ (L + |φ|) at both ends
    jump = 60.0 / duration**3 * (line.length + np.linalg.norm(line.rotation)) if profile == "quintic" else 0.0
    assert_cartesian_derivatives(line.sample, t0 + u * duration, tol=1e-5, kink=jump * H / 4 * 1.01)


def test_line_zero_length_is_stationary():
    line = Line([0.1, 0, 0], [0.1, 0, 0], 1.0)
    s = line.sample(0.5)
    np.testing.assert_array_equal(s.v, 0.0)
    np.testing.assert_array_equal(s.p, [0.1, 0, 0])


# ---------------------------------------------------------------- excitation

YOUBOT_LO = np.array([-2.9496, -1.1345, -2.6354, -1.7890, -2.9234])  # ~ the arm's limits [rad]
YOUBOT_HI = np.array([2.9496, 1.5708, 2.5482, 1.7890, 2.9234])
Q0 = np.array([0.3, 0.2, -0.4, 0.1, 0.0])


@pytest.mark.parametrize("fade_mode", ["window", "warp"])
@pytest.mark.parametrize("seed", [0, 1, 7, 123])
def test_excitation_bounds_hold_on_dense_grid(seed, fade_mode):
    vmax = np.array([1.0, 0.8, 1.2, 1.5, 2.0])
    exc = Excitation(Q0, YOUBOT_LO, YOUBOT_HI, vmax, 3.0, seed=seed, fade_mode=fade_mode)
    ts = np.linspace(-1.0, 4 * exc.period + 1.0, 20001)
    s = exc.sample_many(ts)
    assert s.q.shape == s.dq.shape == s.ddq.shape == (ts.size, 5)
    tol = 1e-12
    assert np.all(s.q >= exc.lo - tol) and np.all(s.q <= exc.hi + tol)
    assert np.all(np.abs(s.dq) <= vmax + tol)
    assert np.all(np.abs(s.ddq) <= 3.0 + tol)
    # the analytic bounds are bounds (and the binding one equals its limit)
    assert np.all(np.abs(s.q - Q0) <= exc.position_bound + tol)
    assert np.all(np.abs(s.dq) <= exc.velocity_bound + tol)
    assert np.all(np.abs(s.ddq) <= exc.acceleration_bound + tol)
    room = np.minimum(Q0 - exc.lo, exc.hi - Q0)
    bounds = [exc.position_bound / room, exc.velocity_bound / vmax, exc.acceleration_bound / 3.0]
    use = np.max(np.stack(bounds), 0)
    np.testing.assert_allclose(use, 1.0, rtol=1e-12)
    # "frantic": every joint moves a good part of the way to its binding limit
    reach = np.max(
        np.stack([np.abs(s.q - Q0).max(0) / room, np.abs(s.dq).max(0) / vmax, np.abs(s.ddq).max(0) / 3.0]), 0
    )
    assert np.all(reach >= (0.15 if fade_mode == "window" else 0.4)), reach


@pytest.mark.parametrize("fade_mode", ["window", "warp"])
def test_excitation_starts_at_rest_and_is_periodic(fade_mode):
    exc = Excitation(Q0, YOUBOT_LO, YOUBOT_HI, 1.0, 3.0, period=6.0, seed=5, fade=1.5, fade_mode=fade_mode)
    s0 = exc.sample(0.0)
    assert isinstance(s0, JointSample)
    np.testing.assert_array_equal(s0.q, Q0)
    np.testing.assert_array_equal(np.abs(s0.dq), 0.0)
    np.testing.assert_array_equal(np.abs(s0.ddq), 0.0)
    for t in (-100.0, -0.3):
        s = exc.sample(t)
        np.testing.assert_array_equal(s.q, Q0)
        np.testing.assert_array_equal(np.abs(s.dq) + np.abs(s.ddq), 0.0)
    # it moves, and repeats itself after the fade
    assert np.max(np.abs(exc.sample(3.0).q - Q0)) > 0.05
    for t in (1.5, 2.2, 9.9):
        a, b = exc.sample(t), exc.sample(t + 6.0)
        np.testing.assert_allclose(b.q, a.q, atol=1e-12)
        np.testing.assert_allclose(b.dq, a.dq, atol=1e-12)
    if fade_mode == "window":  # the series passes through q0 at multiples of the period
        np.testing.assert_allclose(exc.sample(12.0).q, Q0, atol=1e-12)
    # scalar and vector sampling agree
    ts = np.array([0.2, 1.0, 4.4])
    many = exc.sample_many(ts)
    for i, t in enumerate(ts):
        one = exc.sample(float(t))
        np.testing.assert_allclose(one.q, many.q[i], atol=1e-15)
        np.testing.assert_allclose(one.ddq, many.ddq[i], atol=1e-15)


@pytest.mark.parametrize("fade_mode", ["window", "warp"])
@pytest.mark.parametrize("fade", [0.0, 0.7])
def test_excitation_derivatives_by_finite_differences(fade, fade_mode):
    exc = Excitation(
        Q0, YOUBOT_LO, YOUBOT_HI, 1.5, 4.0, period=5.0, harmonics=6, seed=11, fade=fade, fade_mode=fade_mode
    )
    ts = np.concatenate([np.linspace(-0.5, 11.0, 400), [0.0, fade, fade / 2]])
    m, c, p = exc.sample_many(ts - H), exc.sample_many(ts), exc.sample_many(ts + H)
    np.testing.assert_allclose((p.q - m.q) / (2 * H), c.dq, atol=1e-8)
    np.testing.assert_allclose((p.dq - m.dq) / (2 * H), c.ddq, atol=1e-7)


def test_excitation_seeds_and_no_fade():
    a = Excitation(Q0, YOUBOT_LO, YOUBOT_HI, 1.0, 3.0, seed=2)
    b = Excitation(Q0, YOUBOT_LO, YOUBOT_HI, 1.0, 3.0, seed=2)
    c = Excitation(Q0, YOUBOT_LO, YOUBOT_HI, 1.0, 3.0, seed=3)
    np.testing.assert_array_equal(a.a, b.a)
    assert not np.allclose(a.a, c.a)
    assert a.a.shape == a.b.shape == (5, 5) and a.n == 5
    raw = Excitation(Q0, YOUBOT_LO, YOUBOT_HI, 1.0, 3.0, seed=2, fade=0.0)  # periodic for all t
    np.testing.assert_array_equal(raw.sample(0.0).q, Q0)
    assert np.max(np.abs(raw.sample(0.0).dq)) > 0.0
    np.testing.assert_allclose(raw.sample(-3.0).q, raw.sample(7.0).q, atol=1e-12)
    s = raw.sample_many(np.linspace(-20, 20, 8001))
    assert np.all(np.abs(s.dq) <= 1.0 + 1e-12) and np.all(np.abs(s.ddq) <= 3.0 + 1e-12)
    one = raw.sample(-7.3)
    for x, y in zip(one, raw.sample_many([-7.3]), strict=True):
        np.testing.assert_allclose(x, y[0], atol=1e-15)


def test_excitation_q0_on_the_margin_does_not_move_that_joint():
    lo, hi = -np.ones(2), np.ones(2)
    exc = Excitation([0.8, 0.0], lo, hi, 1.0, 1.0, margin=0.1)  # joint 0 exactly at hi = 0.8
    s = exc.sample_many(np.linspace(0, 20, 2001))
    np.testing.assert_array_equal(s.q[:, 0], 0.8)
    assert np.ptp(s.q[:, 1]) > 0.1



def test_excitation_within_a_euclidean_model_is_the_constructors():
    import youbot_model as ym

    m = ym.load("fixed").model
    q0 = 0.5 * (m.lowerPositionLimit + m.upperPositionLimit)
    a = Excitation.within(m, vmax=0.8, amax=2.0, period=6.0, harmonics=4, q0=q0, margin=0.15, seed=3,
                          fade=0.5, fade_mode="warp")  # fmt: skip
    b = Excitation(q0, m.lowerPositionLimit, m.upperPositionLimit, 0.8, 2.0, 6.0, 4, 3, 0.15, 0.5,
                   fade_mode="warp")  # fmt: skip
    t = np.linspace(0.0, 12.0, 1201)
    for x, y in zip(a.sample_many(t), b.sample_many(t), strict=True):
        np.testing.assert_array_equal(x, y)
    for x, y in zip(a.sample(4.321), b.sample(4.321), strict=True):
        np.testing.assert_array_equal(x, y)
    # the default centre: the middle of each range
    np.testing.assert_array_equal(Excitation.within(m, 0.8, 2.0).q0, q0)

# ---------------------------------------------------------------- object capture


def test_object_capture_world_sample_and_defaults():
    cap = ObjectCapture([0.45, 0.25, 0.03])
    assert cap.duration == 3.0
    s = cap.sample(2.0)
    np.testing.assert_array_equal(s.p, [0.45, 0.25, 0.03])  # static object
    np.testing.assert_array_equal(s.v, 0.0)
    np.testing.assert_array_equal(s.R @ [0, 0, 1.0], [0, 0, -1.0])  # pointing down
    np.testing.assert_allclose(cap.base_pose(2.0), [0.2, 0.0, 0.0])
    np.testing.assert_allclose(cap.base_velocity(2.0), [0.1, 0.0, 0.0])
    b = cap.sample_in_base(2.0)  # plain differences without yaw
    np.testing.assert_allclose(b.p, [0.25, 0.25, 0.03], atol=1e-15)
    np.testing.assert_allclose(b.v, [-0.1, 0.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(b.a, 0.0)
    np.testing.assert_array_equal(b.w, 0.0)
    np.testing.assert_array_equal(b.R, s.R)
    moving = ObjectCapture([0.4, 0.2, 0.0], object_velocity=[0.05, 0.01, 0.0], duration=4.0)
    np.testing.assert_allclose(moving.sample(-2.0).p, [0.3, 0.18, 0.0])
    np.testing.assert_allclose(moving.sample_in_base(1.0).v, [-0.05, 0.01, 0.0], atol=1e-15)


@pytest.mark.parametrize("frame", ["world", "base"])
@pytest.mark.parametrize("wz", [0.0, 0.4, -1e-9])
def test_object_capture_in_base_consistent_and_exact(frame, wz):
    cap = ObjectCapture(
        [0.5, 0.3, 0.05],
        base_velocity=[0.12, -0.03, wz],
        object_velocity=[0.02, 0.04, 0.0],
        R=Rz(0.3) @ np.diag([-1.0, 1.0, -1.0]),
        base_start=[0.1, -0.2, 0.6],
        velocity_frame=frame,
    )
    for t in np.linspace(-1.0, 4.0, 23):
        t = float(t)
        pose = cap.base_pose(t)
        # base_velocity is the derivative of base_pose
        fd = (cap.base_pose(t + H) - cap.base_pose(t - H)) / (2 * H)
        np.testing.assert_allclose(fd, cap.base_velocity(t), atol=1e-9)
        # sample_in_base is sample seen from the base frame
        w, b = cap.sample(t), cap.sample_in_base(t)
        Rb = Rz(pose[2])
        np.testing.assert_allclose(Rb @ b.p + [pose[0], pose[1], 0.0], w.p, atol=1e-14)
        np.testing.assert_allclose(Rb @ b.R, w.R, atol=1e-14)
        assert_cartesian_derivatives(cap.sample_in_base, t)
        assert_cartesian_derivatives(cap.sample, t)
        np.testing.assert_allclose(b.w, [0.0, 0.0, -wz], atol=1e-15)
    if frame == "base":  # constant speed in the base frame: the world speed is constant too
        v0, v1 = cap.base_velocity(0.0), cap.base_velocity(3.0)
        assert np.hypot(*v1[:2]) == pytest.approx(np.hypot(0.12, 0.03), rel=1e-12)
        np.testing.assert_allclose(v0[:2], Rz(0.6)[:2, :2] @ [0.12, -0.03], atol=1e-15)


# ---------------------------------------------------------------- operator filter


def test_filter_zero_input_holds_pose_exactly():
    R0 = Rz(0.4) @ np.diag([-1.0, 1.0, -1.0])
    f = OperatorFilter([0.3, 0.1, 0.2], R0)
    for _ in range(2000):
        s = f.update([0, 0, 0], [0, 0, 0], 1e-3)
    np.testing.assert_array_equal(s.p, [0.3, 0.1, 0.2])
    np.testing.assert_array_equal(s.R, R0)
    for x in (s.v, s.w, s.a, s.dw):
        np.testing.assert_array_equal(x, 0.0)
    assert f.time == pytest.approx(2.0)


def test_filter_constant_input_closed_form_independent_of_steps():
    tau, T = 0.2, 1.3
    u, wu = np.array([0.05, -0.1, 0.02]), np.array([0.0, 0.0, 0.3])
    e = math.exp(-T / tau)
    v_ref = u * (1 - e)
    p_ref = np.array([0.1, 0.0, 0.3]) + u * (T - tau * (1 - e))
    R_ref = exp_so3(wu * (T - tau * (1 - e)))
    rng = np.random.default_rng(0)
    for steps in (np.full(13, 0.1), np.full(1300, 1e-3), rng.dirichlet(np.ones(57)) * T):
        f = OperatorFilter([0.1, 0.0, 0.3], time_constant=tau)
        for dt in steps:
            s = f.update(u, wu, float(dt))
        np.testing.assert_allclose(s.v, v_ref, atol=1e-14)
        np.testing.assert_allclose(s.p, p_ref, atol=1e-14)
        np.testing.assert_allclose(s.a, (u - v_ref) / tau, atol=1e-13)
        np.testing.assert_allclose(s.w, wu * (1 - e), atol=1e-14)
        np.testing.assert_allclose(s.R, R_ref, atol=1e-13)


def test_filter_converges_then_settles_where_released():
    tau = 0.1
    f = OperatorFilter(np.zeros(3), time_constant=tau, max_speed=0.2, max_rate=0.5)
    u = np.array([0.1, 0.05, 0.0])
    for _ in range(3000):
        s = f.update(u, [0.0, 0.2, 0.0], 1e-3)
    np.testing.assert_allclose(s.v, u, atol=1e-12)
    np.testing.assert_allclose(s.a, 0.0, atol=1e-11)
    np.testing.assert_allclose(s.w, [0.0, 0.2, 0.0], atol=1e-12)
    p_release, v_release = s.p, s.v
    for _ in range(5000):  # no input: decays, coasts v τ further and stays
        s = f.update([0, 0, 0], [0, 0, 0], 1e-3)
    np.testing.assert_allclose(s.v, 0.0, atol=1e-20)
    np.testing.assert_allclose(s.p, p_release + v_release * tau, atol=1e-15)
    p_rest, R_rest = s.p, s.R
    s = f.update([0, 0, 0], [0, 0, 0], 0.5)
    np.testing.assert_allclose(s.p, p_rest, atol=1e-20)
    np.testing.assert_allclose(s.R, R_rest, atol=1e-20)


def test_filter_derivatives_by_finite_differences():
    dt = 1e-4
    f = OperatorFilter([0.2, 0.0, 0.1], Rz(0.2), time_constant=0.15)
    for _ in range(500):  # spin about z first, so the later rate about x turns the axis
        f.update([0.1, 0.0, 0.0], [0.0, 0.0, 0.4], dt)
    hist = [f.update([-0.05, 0.1, 0.03], [0.3, 0.0, 0.0], dt) for _ in range(3000)]
    # central differences of the steps: truncation dt² x⃛/6, e.g. dt² ẅ/6 = dt² |dw|/(6τ) ≈ 2e-8
    for k in range(1, len(hist) - 1, 97):
        m, c, p = hist[k - 1], hist[k], hist[k + 1]
        np.testing.assert_allclose((p.p - m.p) / (2 * dt), c.v, rtol=0, atol=1e-7)
        np.testing.assert_allclose((p.v - m.v) / (2 * dt), c.a, rtol=0, atol=1e-6)
        np.testing.assert_allclose(log_so3(p.R @ m.R.T) / (2 * dt), c.w, rtol=0, atol=1e-7)
        np.testing.assert_allclose((p.w - m.w) / (2 * dt), c.dw, rtol=0, atol=1e-6)
        np.testing.assert_allclose(c.a, (np.array([-0.05, 0.1, 0.03]) - c.v) / 0.15, atol=1e-15)


def test_filter_clips_the_heading():
    f = OperatorFilter(np.zeros(3), max_speed=0.2, max_rate=0.5)
    for _ in range(400):
        s = f.update([3.0, 4.0, 0.0], [0.0, 0.0, -10.0], 0.01)
    np.testing.assert_allclose(s.v, [0.12, 0.16, 0.0], atol=1e-12)  # norm 0.2, heading kept
    np.testing.assert_allclose(s.w, [0.0, 0.0, -0.5], atol=1e-12)
    np.testing.assert_allclose(f.u_lin, [0.12, 0.16, 0.0])
    s = f.update([0.01, 0.0, 0.0], [0.0, 0.0, 0.0], 0.01)  # below the limit: untouched
    np.testing.assert_array_equal(f.u_lin, [0.01, 0.0, 0.0])
    f.reset([1.0, 2.0, 3.0])
    st0 = f.state
    np.testing.assert_array_equal(st0.p, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(st0.v, 0.0)
    assert f.time == 0.0


vec3_small = st.tuples(*(st.floats(-0.3, 0.3),) * 3).map(np.array)


@SETTINGS
@given(
    inputs=st.lists(
        st.tuples(vec3_small, st.floats(-0.6, 0.6), st.floats(1e-4, 0.2)), min_size=1, max_size=12
    ),
    tau=st.floats(0.02, 1.0),
)
def test_filter_property_exact_discretisation(inputs, tau):
    """Splitting every step in two changes nothing: the update is the exact ZOH solution."""
    axis = np.array([0.36, 0.48, 0.8])
    one, two = OperatorFilter(np.zeros(3), time_constant=tau), OperatorFilter(np.zeros(3), time_constant=tau)
    for u, r, dt in inputs:
        a = one.update(u, r * axis, dt)
        two.update(u, r * axis, dt / 2)
        b = two.update(u, r * axis, dt / 2)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_allclose(x, y, atol=1e-13)
        np.testing.assert_allclose(a.a, (one.u_lin - a.v) / tau, atol=1e-12)


# ---------------------------------------------------------------- samples


def test_sample_vectors_follow_eq19():
    line = Line([0, 0, 0], [0.3, 0, 0], 2.0, R=Rz(0.5), R_end=Rz(1.0))
    s = line.sample(1.0)
    x = s.pose_vector()
    np.testing.assert_allclose(x[:3], s.p)
    np.testing.assert_allclose(exp_so3(x[3:]), s.R, atol=1e-14)
    np.testing.assert_array_equal(s.twist(), np.concatenate([s.v, s.w]))
    np.testing.assert_array_equal(s.twist_rate(), np.concatenate([s.a, s.dw]))


# ---------------------------------------------------------------- bad inputs


@pytest.mark.parametrize(
    ("make", "error", "match"),
    [
        (lambda: Circle([0, 0], 0.1, 1.0), ShapeError, r"center.*\(3,\).*\(2,\)"),
        (lambda: Circle([0, np.nan, 0], 0.1, 1.0), NonFiniteError, "center"),
        (lambda: Circle([0, 0, 0], 0.0, 1.0), OptionError, "radius.*0.0"),
        (lambda: Circle([0, 0, 0], 0.1, -2.0), OptionError, "period.*-2.0"),
        (lambda: Circle([0, 0, 0], 0.1, math.nan), OptionError, "period"),
        (lambda: Circle([0, 0, 0], 0.1, 1.0, normal=[0, 0, 0]), OptionError, "normal.*non-zero"),
        (lambda: Circle([0, 0, 0], 0.1, 1.0, start_direction=[0, 0, 2]), OptionError, "start_dir.*parallel"),
        (lambda: Circle([0, 0, 0], 0.1, 1.0, R=2 * np.eye(3)), OptionError, "R: expected a rotation"),
        (lambda: Circle([0, 0, 0], 0.1, 1.0, R=np.diag([1.0, 1.0, -1.0])), OptionError, "det R"),
        (lambda: Circle([0, 0, 0], 0.1, 1.0, ramp=-1.0), OptionError, "ramp.*-1.0"),
        (lambda: Circle([0, 0, 0], 0.1, 1.0, phase=math.inf), OptionError, "phase"),
        (lambda: Circle([0, 0, 0], 0.1, 1.0, profile="cubic"), UnknownNameError, "profile 'cubic'.*quintic"),
        (lambda: Line([0, 0, 0], [1, 0, 0], 0.0), OptionError, "duration.*0.0"),
        (lambda: Line([0, 0, 0], [1, 0, 0, 0], 1.0), ShapeError, "end"),
        (lambda: Line([0, 0, 0], [1, 0, 0], 1.0, t0=math.nan), OptionError, "t0"),
        (lambda: Line([0, 0, 0], [1, 0, 0], 1.0, R_end=np.ones((3, 3))), OptionError, "R_end"),
        (lambda: Excitation([0.0, 3.0], [-1, -1], [1, 1], 1, 1), OptionError, r"q0.*joint 1.*3\.0"),
        (lambda: Excitation([0.0, 0.0], [-1, 1], [1, 1], 1, 1), OptionError, "lower < upper.*joint 1"),
        (lambda: Excitation([0.0, 0.0], [-1, -1], [1, 1], [1, 0], 1), OptionError, "vmax.*positive"),
        (lambda: Excitation([0.0, 0.0], [-1, -1], [1, 1], 1, -1), OptionError, "amax"),
        (lambda: Excitation([0.0, 0.0], [-1, -1], [1, 1, 1], 1, 1), ShapeError, "upper"),
        (lambda: Excitation([0.0, 0.0], [-1, -np.inf], [1, 1], 1, 1), NonFiniteError, "lower"),
        (lambda: Excitation([[0.0]], [-1], [1], 1, 1), ShapeError, "q0"),
        (lambda: Excitation([0.0], [-1], [1], 1, 1, harmonics=0), OptionError, "harmonics.*0"),
        (lambda: Excitation([0.0], [-1], [1], 1, 1, harmonics=2.5), OptionError, "harmonics"),
        (lambda: Excitation([0.0], [-1], [1], 1, 1, seed=-3), OptionError, "seed.*-3"),
        (lambda: Excitation([0.0], [-1], [1], 1, 1, margin=0.5), OptionError, "margin.*0.5"),
        (lambda: Excitation([0.0], [-1], [1], 1, 1, fade=-1.0), OptionError, "fade.*-1.0"),
        (lambda: Excitation([0.0], [-1], [1], 1, 1, period=0), OptionError, "period"),
        (lambda: Excitation([0.0], [-1], [1], 1, 1, fade_mode="hann"), UnknownNameError, "fade_mode 'hann'"),
        (lambda: ObjectCapture([0, 0]), ShapeError, "start"),
        (lambda: ObjectCapture([0, 0, 0], base_velocity=[0.1, 0]), ShapeError, "base_velocity"),
        (lambda: ObjectCapture([0, 0, 0], duration=0), OptionError, "duration"),
        (lambda: ObjectCapture([0, 0, 0], velocity_frame="odom"), UnknownNameError, "velocity_frame 'odom'"),
        (lambda: OperatorFilter([0, 0, 0], time_constant=0), OptionError, "time_constant"),
        (lambda: OperatorFilter([0, 0, 0], max_speed=-1), OptionError, "max_speed"),
        (lambda: OperatorFilter([0, 0, 0], R0=np.zeros((3, 3))), OptionError, "R0"),
        (lambda: OperatorFilter([0, 0, 0]).update([0, 0, 0], [0, 0, 0], 0.0), OptionError, "dt.*0.0"),
        (lambda: OperatorFilter([0, 0, 0]).update([0, 0], [0, 0, 0], 0.1), ShapeError, "u_lin"),
        (lambda: OperatorFilter([0, 0, 0]).update([0, 0, 0], [0, np.nan, 0], 0.1), NonFiniteError, "u_ang"),
    ],
)
def test_bad_arguments_raise_specific_errors(make, error, match):
    with pytest.raises(error, match=match) as info:
        make()
    assert isinstance(info.value, YoubotError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "traj",
    [
        Circle([0, 0, 0], 0.1, 1.0),
        Line([0, 0, 0], [1, 0, 0], 1.0),
        ObjectCapture([0, 0, 0]),
        Excitation([0.0], [-1], [1], 1, 1),
    ],
    ids=["circle", "line", "capture", "excitation"],
)
def test_bad_times_raise(traj):
    with pytest.raises(NonFiniteError, match="t: expected a finite time"):
        traj.sample(math.nan)
    with pytest.raises(NonFiniteError):
        traj.sample(-math.inf)
    with pytest.raises(ShapeError, match="one number"):
        traj.sample([0.0, 1.0])
    with pytest.raises(ShapeError):
        traj.sample("soon")
    traj.sample(np.float32(0.5))  # numpy scalars and ints are fine
    traj.sample(-3)


def test_bad_times_raise_in_capture_base_and_many():
    cap = ObjectCapture([0, 0, 0])
    for fn in (cap.base_pose, cap.base_velocity, cap.sample_in_base):
        with pytest.raises(NonFiniteError):
            fn(math.nan)
    exc = Excitation([0.0], [-1], [1], 1, 1)
    with pytest.raises(NonFiniteError, match="times"):
        exc.sample_many([0.0, math.inf])
    with pytest.raises(ShapeError, match="times"):
        exc.sample_many(np.zeros((2, 2)))
