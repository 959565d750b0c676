"""Property-based fuzz tests (hypothesis): at least 10,000 cases per property.

Each property draws ``FUZZ_CASES`` cases (environment ``YOUBOT_FUZZ_EXAMPLES``, default 10,000)
in hypothesis examples of ``batch`` cases each, counts the cases it actually checked and fails
if the count falls short (hypothesis stops early when it exhausts a small search space).  Runs
are reproducible (``derandomize=True``, no example database).  See tests/strategies.py for how a
case is drawn (hypothesis for the hard part, a seeded numpy generator for the bulk).

Properties, and what makes each check independent of the code under test:

1. Screws (:mod:`youbot_model.screws`, numpy only).
   * SO(3): rotations built from unit quaternions (not Rodrigues), at angles anywhere in [0, π],
     within 1e-9..1e-3 rad of 0 and of π, and at exactly 0 and π: ``exp_so3(θa)`` equals the
     quaternion matrix, ``log_so3`` inverts it (θ < π) or, in the band of rounding around π where
     both ``±πa`` are right, returns one of them with ``exp(log R) = R``, ``|log R| ≤ π``; both
     agree with Pinocchio's ``exp3``/``log3`` (a separate C++ implementation); the 2π − θ
     rotation about −a gives the same matrix (the large-angle branch).
   * SE(3): ``log_se3(exp_se3(ξ)) = ξ``, ``exp_se3`` = ``pinocchio.exp6``, ``log_se3`` =
     ``pinocchio.log6``, ``exp_twist`` = ``exp_se3`` for unit axes, ``adjoint`` = Pinocchio's
     action matrix, the homomorphism ``Ad(g₁g₂) = Ad(g₁)Ad(g₂)``, ``wedge(Ad_g ξ) = g ξ̂ g⁻¹``,
     ``inverse_se3(g) g = I``.
   * ``left_jacobian_so3(w) left_jacobian_so3_inv(w) = I`` for |w| ≤ 2π − 0.01, ``J_l(w) =
     exp(w) J_l(−w)``, and both equal the transposes of Pinocchio's ``Jexp3`` / ``Jlog3``.
2. Regressors over random physically valid models (every body of the 5-joint arm replaced by a
   random mass, centre of mass and rotated inertia with positive second moments):
   * Pinocchio's joint torque regressor times ``dynamics.parameter_vector`` equals RNEA (checks
     the toolkit's column order and frames);
   * ``dynamics.slotine_li_regressor`` and ``slotine_li_regressor_parts`` reproduce
     ``M q̈_r``, ``C(q, q̇) q̇_r`` and ``g`` computed from ``crba`` (symmetrised from its upper
     triangle), ``computeCoriolisMatrix`` and ``computeGeneralizedGravity``;
   * ``AdaptiveController`` (compiled kernel ``fast=True`` and Python ``fast=False``, with and
     without the subnet torques) with frozen weights: the torque demand and each subnet torque
     equal the same independent quantities plus ``k M(q) r``;
   * ``description.check_model_inertias`` and ``set_parameter_vector`` accept every generated
     model, and refuse it (``ParameterError`` naming the joint) after one body is made invalid
     (mass ≤ 0 or NaN, a negative principal moment, the triangle inequality broken by 1e-6..1).
3. Guidance (``control.core.guidance.JacobianGuidance``, kernel and Python) at random configurations
   and within 1e-6..1e-2 rad of the singular ones (elbow stretched, wrist aligned, candle), with
   targets up to 100 m away and rates up to 1e4: every output is finite, the flags match the
   numbers (``NEAR_SINGULAR`` ⇔ damping > 0 ≤ λ_max, ``JOINT_LIMIT`` ⇔ ``limited``), the
   ``"clamp"`` output is exactly the documented transform of the unclamped (``"off"``) solution,
   ``"redirect"`` holds its limited joints and keeps the others' prediction inside the band, and
   kernel and Python agree.
4. Loaders.  Params: mutated parameter mappings (missing keys, wrong types, NaN/inf, huge
   integers, wrong lengths, negative masses, non-positive-definite or triangle-violating
   inertias, valid random inertias) through ``validate_params``, and arbitrary files (broken
   YAML, bad bytes, wrong layouts, huge integers, deep nesting, mutated copies of kuka.yaml)
   through ``load_params``.  URDF: mutated copies of the generated URDF (deleted or duplicated
   elements and attributes, numbers made strings, NaN, negative, huge, broken XML, invalid
   inertias) through ``load_urdf``.  Every case either loads into a model that an independent
   check finds valid (positive finite masses, valid inertias, finite placements, ordered limits,
   unit axes) or raises the documented ``DescriptionError`` / ``ParameterError`` naming the file.
5. The safe state (``control.core.safety.SafeController``) behind an inner controller that returns
   what the case says (torques up to 1e6 N·m, NaN, ±inf, not a torque, or an exception of any
   type), with good, NaN/inf, out-of-range and absurdly fast samples, bad references and missed
   cycles, under both policies: every torque returned is finite and within the model's effort
   limits (exactly), a SafetyError comes only where documented, and the bad samples given
   (counted here) equal the controller's counters.  A believed model of another robot is refused.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import youbot_model as ym
from control.core import fastpath
from control.core.adaptive import AdaptiveController
from control.core.guidance import Damping, GuidanceStatus, JacobianGuidance
from control.core.trajectories import CartesianSample
from strategies import (
    ANGLES,
    PI,
    SEEDS,
    left_jacobians_longdouble,
    log_uniform,
    physical_inertia_ok,
    quaternion_matrix,
    random_axes,
    random_bodies,
    random_rotations,
    set_inertias,
    signed,
)
from youbot_model import description, dynamics, params
from youbot_model import screws as sc
from youbot_model.exceptions import DescriptionError, ParameterError

pytestmark = pytest.mark.fuzz

#: fuzz cases per property (the acceptance asks for at least 10,000)
FUZZ_CASES = int(os.environ.get("YOUBOT_FUZZ_EXAMPLES", 10_000))

_COUNT = [0]


def fuzz(batch: int):
    """Settings for a property whose examples hold ``batch`` cases each."""
    return settings(
        max_examples=max(1, math.ceil(FUZZ_CASES / batch)),
        deadline=None,
        derandomize=True,
        database=None,
        # no shrinking: a batch of cases shrinks slowly (minutes); each assertion names its case
        phases=(Phase.explicit, Phase.generate),
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                               HealthCheck.filter_too_much],
    )  # fmt: skip


def batches(case: st.SearchStrategy, batch: int) -> st.SearchStrategy[list]:
    return st.lists(case, min_size=batch, max_size=batch)


def count_cases(prop) -> int:
    """Run the hypothesis property ``prop`` and return how many cases it checked."""
    _COUNT[0] = 0
    prop()
    return _COUNT[0]


def checked() -> None:
    _COUNT[0] += 1


def close(a, b, atol: float) -> bool:
    return bool(np.all(np.abs(np.asarray(a) - np.asarray(b)) <= atol))


# ============================================================================= 1. screws
# Tolerance: 1e-12 (≈ 4500 ε) on quantities of size ≤ π: exp and log are well conditioned on
# |θ| ≤ π (the log's derivative is J_l⁻¹, finite up to π), so any error above a few ulps is a bug.
TOL = 1e-12
#: Pinocchio, the independent reference, is itself accurate to ~1e-11 only in places (found by
#: this fuzz: ``log3`` is 3e-12 off the exact rotation vector at θ = 3.1328 rad, where the
#: toolkit's ``log_so3`` is exact to 4e-16; ``Jexp3`` 1.5e-14 off at θ = 2e-3 rad): it is held
#: to 1e-10, the toolkit to TOL against exact references (quaternions, long double)
PIN_TOL = 1e-10
#: below this distance from π [rad] the rounding of R can put the angle on either side of π:
#: both rotation vectors ±(π − δ)a are then correct
PI_BAND = 1e-12

# Hypothesis draws the angles (its float search finds the ends, subnormals, values next to π);
# the axes come from a seeded generator (tests/strategies.py: uniform, ±e_k, one zero component).


@fuzz(batch=25)
@given(batches(ANGLES, 25), SEEDS)
def _so3_cases(angles, seed):
    for a, theta in zip(random_axes(np.random.default_rng(seed), len(angles)), angles, strict=True):
        w = theta * a  # [rad]
        R = quaternion_matrix(a, theta)
        assert close(sc.exp_so3(w), R, TOL), (a, theta)
        assert close(pin.exp3(w), R, PIN_TOL), (a, theta)
        assert close(sc.exp_so3(-(2 * PI - theta) * a), R, TOL), (a, theta)  # |w| in [π, 2π]
        log = sc.log_so3(R)
        assert np.linalg.norm(log) <= PI + TOL, (a, theta, log)
        assert close(sc.exp_so3(log), R, TOL), (a, theta, log)
        plog = pin.log3(R)
        if theta < PI - PI_BAND:
            assert close(log, w, TOL), (a, theta, log)
            assert close(sc.log_so3(sc.exp_so3(w)), w, TOL), (a, theta)
            assert close(plog, log, PIN_TOL), (a, theta, plog, log)
        else:  # at π: either antipode
            assert close(log, w, TOL) or close(log, -w, TOL), (a, theta, log)
            assert close(plog, log, PIN_TOL) or close(plog, -log, PIN_TOL), (a, theta, plog, log)
        checked()


def test_so3_exp_log_round_trip_and_pinocchio():
    assert count_cases(_so3_cases) >= FUZZ_CASES


def _twist(rng, a, theta):
    """[v; ω] with v [m] of random direction and a size log-uniform in 1e-3..10 m."""
    v = rng.normal(size=3)
    v *= 10.0 ** rng.uniform(-3.0, 1.0) / np.linalg.norm(v)
    return np.concatenate((v, theta * a))


@fuzz(batch=20)
@given(batches(st.tuples(ANGLES, ANGLES), 20), SEEDS)
def _se3_cases(angles, seed):
    rng = np.random.default_rng(seed)
    axes = random_axes(rng, 2 * len(angles))
    for (t1, t2), a1, a2 in zip(angles, axes[0::2], axes[1::2], strict=True):
        xi1, xi2 = _twist(rng, a1, t1), _twist(rng, a2, t2)
        g1, g2 = sc.exp_se3(xi1), sc.exp_se3(xi2)
        P1 = pin.exp6(pin.Motion(xi1[:3], xi1[3:]))
        s1 = 1.0 + np.linalg.norm(xi1[:3])  # [m] the size of the translation
        assert close(g1, P1.homogeneous, PIN_TOL * s1), (xi1,)
        log1 = sc.log_se3(g1)
        assert close(sc.exp_se3(log1), g1, TOL * s1), (xi1, log1)
        if t1 < PI - PI_BAND:
            assert close(log1, xi1, TOL * s1), (xi1, log1)
            assert close(pin.log6(P1).vector, log1, PIN_TOL * s1), (xi1,)
        # exp_twist of a unit-axis joint twist = exp_se3 of the scaled twist (thesis eq. 6)
        if t1 >= 1e-9:  # v/θ of the unit twist: its rounding in (I − R)(ω × v) grows like 1/θ
            unit = np.concatenate((xi1[:3] / t1, a1))
            assert close(sc.exp_twist(unit, t1), g1, TOL * s1 * (1.0 + 1.0 / t1)), (xi1,)
        # adjoint: Pinocchio's action matrix, the homomorphism, the conjugation
        s2 = 1.0 + np.linalg.norm(xi2[:3])
        A1, A2 = sc.adjoint(g1), sc.adjoint(g2)
        assert close(A1, P1.action, PIN_TOL * s1), (xi1,)
        assert close(sc.adjoint(g1 @ g2), A1 @ A2, 4 * TOL * s1 * s2), (xi1, xi2)
        conj = g1 @ sc.wedge(xi2) @ sc.inverse_se3(g1)
        assert close(sc.wedge(A1 @ xi2), conj, 4 * TOL * s1 * s2), (xi1, xi2)
        inv = sc.inverse_se3(g1)
        assert close(inv @ g1, np.eye(4), TOL * s1), (xi1,)
        assert close(inv, P1.inverse().homogeneous, PIN_TOL * s1), (xi1,)
        checked()


def test_se3_round_trip_adjoint_homomorphism_and_pinocchio():
    assert count_cases(_se3_cases) >= FUZZ_CASES


#: angles [rad] for the left Jacobian: anywhere in [0, 2π − 0.01], near 0, on both sides of π
JL_ANGLES = st.one_of(
    st.floats(0.0, 2 * PI - 0.01),
    log_uniform(1e-9, 1e-3),
    signed(log_uniform(1e-9, 1e-3)).map(lambda d: PI + d),
    st.sampled_from((0.0, PI, 2 * PI - 0.01)),
)


@fuzz(batch=25)
@given(batches(JL_ANGLES, 25), SEEDS)
def _left_jacobian_cases(angles, seed):
    for a, theta in zip(random_axes(np.random.default_rng(seed), len(angles)), angles, strict=True):
        w = theta * a
        J, Jinv = sc.left_jacobian_so3(w), sc.left_jacobian_so3_inv(w)
        # the product's rounding error grows with the condition number (~2π/(2π − θ) near 2π)
        cond = max(1.0, float(np.abs(Jinv).sum()))
        assert close(J @ Jinv, np.eye(3), TOL * cond), (a, theta)
        assert close(Jinv @ J, np.eye(3), TOL * cond), (a, theta)
        assert close(J, sc.exp_so3(w) @ sc.left_jacobian_so3(-w), TOL), (a, theta)
        J_ref, Jinv_ref = left_jacobians_longdouble(w)
        assert close(J, J_ref, TOL), (a, theta)
        assert close(Jinv, Jinv_ref, TOL * cond), (a, theta)
        # Pinocchio's Jexp3/Jlog3 are right Jacobians (J_r = J_lᵀ); Jlog3 takes R, whose log
        # must be w itself (θ < π).  Jlog3 cancels catastrophically at small angles (found by
        # this fuzz: 1e-9 off the long-double reference at θ = 2.4e-4 rad, where the toolkit is
        # within 1e-16), so it is a reference from 0.01 rad on only
        assert close(J, pin.Jexp3(w).T, PIN_TOL), (a, theta)
        if 0.01 <= theta < PI - PI_BAND:
            assert close(Jinv, pin.Jlog3(pin.exp3(w)).T, PIN_TOL * cond), (a, theta)
        checked()


def test_left_jacobian_times_inverse_is_identity_and_pinocchio():
    assert count_cases(_left_jacobian_cases) >= FUZZ_CASES


# ============================================================================= 2. regressors
# Tolerance: 1e-10 relative to the sum of the magnitudes of the terms each torque is made of
# (|Y||π|, |M||q̈_r|, |C(q, q̇)||q̇_r| ...): the two sides are the same sums evaluated in a
# different order (RNEA, CRBA, the Coriolis matrix, the polarised regressor), whose rounding is a
# few ε times those magnitudes; 1e-10 ≈ 5e5 ε leaves room for the ~50-term sums and nothing else.
REG_RTOL = 1e-10

_ARM = ym.load().model  # the 5-joint arm (fixed base, fingers locked): 5 bodies
_LO, _HI = _ARM.lowerPositionLimit.copy(), _ARM.upperPositionLimit.copy()

#: per case: (velocity scale [rad/s], acceleration scale [rad/s²]); the rest from the seed
STATE_CASE = st.tuples(log_uniform(1e-3, 1e2), log_uniform(1e-3, 1e3))
_NB = _ARM.njoints - 1  # bodies


def _random_models(rng, n: int):
    """``n`` copies of the arm, each with random physically valid bodies (a generator)."""
    m, c, I = random_bodies(rng, n * _NB)
    for i in range(n):
        model = _ARM.copy()
        k = slice(i * _NB, (i + 1) * _NB)
        set_inertias(model, m[k], c[k], I[k])
        yield model


def _vec(rng, scale):
    return rng.normal(size=_ARM.nv) * scale


def _reference_terms(model, data, q, dq, dq_r, ddq_r):
    """``(M q̈_r, C(q, q̇) q̇_r, g, M, scale)`` from crba (upper triangle symmetrised), the
    Coriolis matrix and the gravity torque; ``scale`` [N·m] bounds the size of every term."""
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    C = pin.computeCoriolisMatrix(model, data, q, dq).copy()
    C_r = pin.computeCoriolisMatrix(model, data, q, dq_r).copy()
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    aC, aCr, adq, adqr = np.abs(C), np.abs(C_r), np.abs(dq), np.abs(dq_r)
    # the polarised regressor forms C(q, q̇ ± q̇_r)(q̇ ± q̇_r): all four products count
    scale = np.abs(M) @ np.abs(ddq_r) + np.abs(g) + aC @ (adq + adqr) + aCr @ (adq + adqr)
    return M @ ddq_r, C @ dq_r, g, M, scale


@fuzz(batch=20)
@given(batches(STATE_CASE, 20), SEEDS)
def _rnea_regressor_cases(cases, seed):
    data, data2 = _ARM.createData(), _ARM.createData()
    rng = np.random.default_rng(seed)
    for (vs, acc), model in zip(cases, _random_models(rng, len(cases)), strict=True):
        q, v, a = rng.uniform(_LO, _HI), _vec(rng, vs), _vec(rng, acc)  # [rad], [rad/s], [rad/s²]
        Y = pin.computeJointTorqueRegressor(model, data, q, v, a)
        pi = dynamics.parameter_vector(model)
        tau = pin.rnea(model, data2, q, v, a)  # [N·m]
        scale = np.abs(Y) @ np.abs(pi)
        assert np.all(np.abs(Y @ pi - tau) <= REG_RTOL * scale), (seed, vs, acc)
        assert close(dynamics.joint_torque_regressor(model, data, q, v, a), Y, 0.0), seed
        checked()


def test_joint_torque_regressor_times_parameters_is_rnea_on_random_models():
    assert count_cases(_rnea_regressor_cases) >= FUZZ_CASES


@fuzz(batch=20)
@given(batches(STATE_CASE, 20), SEEDS)
def _slotine_li_cases(cases, seed):
    data, ref = _ARM.createData(), _ARM.createData()
    rng = np.random.default_rng(seed)
    for (vs, acc), model in zip(cases, _random_models(rng, len(cases)), strict=True):
        q = rng.uniform(_LO, _HI)
        dq, dq_r, ddq_r = _vec(rng, vs), _vec(rng, vs), _vec(rng, acc)
        Mddq, Cdq, g, _, scale = _reference_terms(model, ref, q, dq, dq_r, ddq_r)
        pi = dynamics.parameter_vector(model)
        Y = dynamics.slotine_li_regressor(model, data, q, dq, dq_r, ddq_r)
        tol = REG_RTOL * (scale + np.abs(Y) @ np.abs(pi))
        assert np.all(np.abs(Y @ pi - (Mddq + Cdq + g)) <= tol), (seed, vs, acc)
        Y_M, Y_C, Y_G = dynamics.slotine_li_regressor_parts(model, data, q, dq, dq_r, ddq_r)
        assert np.all(np.abs(Y_M @ pi - Mddq) <= tol), (seed, vs, acc)
        assert np.all(np.abs(Y_C @ pi - Cdq) <= tol), (seed, vs, acc)
        assert np.all(np.abs(Y_G @ pi - g) <= tol), (seed, vs, acc)
        checked()


def test_slotine_li_regressor_and_parts_reproduce_crba_coriolis_gravity():
    assert count_cases(_slotine_li_cases) >= FUZZ_CASES


#: per example (one random model: the controllers are built once for it): the seed; per case:
#: (error scale [rad], velocity scale [rad/s], acceleration scale [rad/s²])
CONTROLLER_CASE = st.tuples(log_uniform(1e-6, 1.0), log_uniform(1e-3, 1e2), log_uniform(1e-3, 1e3))
CONTROLLER_BATCH = 100  # building the four controllers costs ~40 ms: 100 random models
_BIG = np.full(_ARM.nv, 1e12)  # effort limit [N·m]: the demand is compared before saturation


@fuzz(batch=CONTROLLER_BATCH)
@given(SEEDS, batches(CONTROLLER_CASE, CONTROLLER_BATCH))
def _controller_cases(model_seed, cases):
    rng = np.random.default_rng(model_seed)
    model = next(_random_models(rng, 1))
    ctrls = {
        (fast, rec): AdaptiveController(model, effort_limit=_BIG, adapt=False, record_subnets=rec, fast=fast)
        for fast in (True, False)
        for rec in (True, False)
    }
    if fastpath.available():
        assert ctrls[True, False].compiled and ctrls[True, True].compiled
    assert not ctrls[False, False].compiled and not ctrls[False, True].compiled
    lam, k = float(ctrls[False, False].gains.lam), float(ctrls[False, False].gains.kv)  # [1/s], [1/s]
    ref = model.createData()
    for i, (es, vs, acc) in enumerate(cases):
        q = rng.uniform(_LO, _HI)
        q_d, dq, dq_d, ddq_d = q + _vec(rng, es), _vec(rng, vs), _vec(rng, vs), _vec(rng, acc)
        e, de = q_d - q, dq_d - dq
        r, dq_r, ddq_r = lam * e + de, dq_d + lam * e, ddq_d + lam * de
        Mddq, Cdq, g, M, scale = _reference_terms(model, ref, q, dq, dq_r, ddq_r)
        d = 0.25 * np.maximum(model.damping, 0.0) * r  # the damping part c·D r, c = 0.25 [N·m]
        feedback = k * (M @ r) + d  # K_v r, K_v = k M(q) + c·diag(D) [N·m]
        tol = REG_RTOL * (scale + k * np.abs(M) @ np.abs(r) + np.abs(d))
        for (fast, rec), ctrl in ctrls.items():
            tau = ctrl.torque(q, dq, q_d, dq_d, ddq_d, 1e-3)
            info = ctrl.info
            assert np.all(np.isfinite(tau)), (model_seed, i, fast, rec)
            assert np.all(np.abs(info.tau_demand - (Mddq + Cdq + g + feedback)) <= tol), (
                model_seed, i, fast, rec)  # fmt: skip
            if rec:
                sub = info.subnets
                parts = (("inertia", Mddq), ("coriolis", Cdq), ("gravity", g), ("feedback", feedback))
                for name, want in parts:
                    assert np.all(np.abs(sub[name] - want) <= tol), (model_seed, i, fast, name)
                assert np.all(sub["friction"] == 0.0), (model_seed, i, fast)  # friction_init="zero"
            else:
                assert info.subnets is None
        checked()


def test_adaptive_controller_regressors_reproduce_independent_dynamics():
    assert count_cases(_controller_cases) >= FUZZ_CASES


#: how to make one body invalid: kind, relative size δ of the violation
INVALID_BODY = st.tuples(
    st.sampled_from(("zero mass", "negative mass", "nan mass", "negative moment", "triangle", "nan inertia")),
    log_uniform(1e-6, 1.0),
)


@fuzz(batch=20)
@given(batches(st.tuples(st.integers(1, _NB), INVALID_BODY), 20), SEEDS)
def _validator_cases(cases, seed):
    rng = np.random.default_rng(seed)
    for (j, (kind, delta)), model in zip(cases, _random_models(rng, len(cases)), strict=True):
        description.check_model_inertias(model)  # every generated model is accepted ...
        # ... and refused once body j is made invalid
        m, c, I = model.inertias[j].mass, model.inertias[j].lever.copy(), model.inertias[j].inertia.copy()
        ev, V = np.linalg.eigh(I)  # principal moments [kg·m²] and axes
        if kind == "zero mass":
            m = 0.0
        elif kind == "negative mass":
            m = -m * delta
        elif kind == "nan mass":
            m = math.nan
        elif kind == "negative moment":
            I = V @ np.diag([-delta * ev[0], ev[1], ev[2]]) @ V.T
        elif kind == "triangle":
            I = V @ np.diag([ev[0], ev[1], (ev[0] + ev[1]) * (1.0 + delta)]) @ V.T
        else:
            I[0, 0] = math.nan
        bad = model.copy()
        if "mass" in kind:
            bad.inertias[j] = pin.Inertia(m, c, I)
        else:  # pin.Inertia refuses such matrices: set the dynamic parameters, I about the origin
            I = np.triu(I) + np.triu(I, 1).T  # exactly symmetric
            I_o = I + m * (c @ c * np.eye(3) - np.outer(c, c))  # parallel axes [kg·m²]
            p = np.r_[m, m * c, I_o[0, 0], I_o[0, 1], I_o[1, 1], I_o[0, 2], I_o[1, 2], I_o[2, 2]]
            bad.inertias[j] = pin.Inertia.FromDynamicParameters(p)
        with pytest.raises(ParameterError) as err:
            description.check_model_inertias(bad, "fuzz.urdf")
        assert (err.value.item, err.value.path) == (model.names[j], "fuzz.urdf"), (seed, kind, str(err.value))
        if "nan" not in kind:  # (a NaN parameter vector is refused earlier, as NonFiniteError)
            with pytest.raises(ParameterError) as err:
                dynamics.set_parameter_vector(model, dynamics.parameter_vector(bad), physical=True)
            assert err.value.item == model.names[j], (seed, kind, str(err.value))
        checked()


def test_validator_accepts_random_valid_models_and_refuses_one_bad_body():
    assert count_cases(_validator_cases) >= FUZZ_CASES


# ============================================================================= 3. guidance
_ROBOT = ym.load()
_GUIDES = {(fast, limits): JacobianGuidance(_ROBOT, limits=limits, fast=fast)
           for fast in (True, False) for limits in ("clamp", "redirect", "off")}  # fmt: skip
_REF = _GUIDES[False, "off"]  # the unclamped Python solution
_BAND_LO, _BAND_HI = _REF.limit_band  # limits less the margin [rad]
_H = _REF.limit_horizon  # [s]
_LAMBDA_MAX = Damping().lambda_max
_EPS = Damping().epsilon
#: joints 2, 3, 4 at the thesis' zero (the candle pose, arm straight up) are singular: joint 3
#: alone stretches the elbow, 3 + 4 also align the wrist, 2 + 3 + 4 put joints 1 and 5 on one axis
_SINGULAR = ym.THESIS_OFFSETS  # driver convention [rad]
REGIMES = {"random": (), "elbow": (2,), "elbow+wrist": (2, 3), "candle": (1, 2, 3), "at limits": ()}
#: offset [rad] from the singular value of a joint: 0, or ±1e-6..1e-2
OFFSETS = st.one_of(st.just(0.0), signed(log_uniform(1e-6, 1e-2)))
GUIDANCE_CASE = st.tuples(st.sampled_from(tuple(REGIMES)), OFFSETS)
# Kernel vs Python: the same damped least squares in a different order.  The Gram matrix
# G + λ²I has a condition number ≤ ~‖J‖²/ε² ≈ 1e3 (σ_min < ε is damped), so the solutions agree
# to ~ε·1e3·n relative to their size; 1e-9 leaves a factor 1000.
AGREE_RTOL = 1e-9
_COVERAGE: dict[str, int] = {}


def _guidance_state(rng, regime, offset):
    """(q, q̇, sample): the singular joints of ``regime`` at ``offset`` [rad] from their singular
    value (the first; the others at offset × U(−1, 1)), the other joints uniform in the limits."""
    q = rng.uniform(_LO, _HI)  # [rad]
    for n, k in enumerate(REGIMES[regime]):
        d = offset if n == 0 else offset * rng.uniform(-1.0, 1.0)
        q[k] = min(max(_SINGULAR[k] + d, _LO[k]), _HI[k])
    if regime == "at limits":  # some joints exactly at a limit (outside the guidance's band)
        at = rng.random(_ARM.nv) < 0.5
        q[at] = np.where(rng.random(int(at.sum())) < 0.5, _LO[at], _HI[at])
    dq = rng.normal(size=_ARM.nv) * 10.0 ** rng.uniform(-3.0, 1.0)  # [rad/s]
    u = rng.normal(size=3)
    p = _REF.shoulder + u / np.linalg.norm(u) * 10.0 ** rng.uniform(-3.0, 2.0)  # up to 100 m away
    R = random_rotations(rng, 1)[0]
    rates = [rng.normal(size=3) * 10.0 ** rng.uniform(-3.0, e) for e in (3.0, 3.0, 4.0, 4.0)]
    return q, dq, CartesianSample(p, R, *rates)  # v [m/s], w [rad/s], a [m/s²], dw [rad/s²]


def _check_result(res, where):
    X = np.stack((res.e_q, res.dq_d, res.ddq_d), axis=1)
    assert np.all(np.isfinite(X)) and np.all(np.isfinite(res.task_error)), where
    for x in (res.manipulability, res.sigma_min, res.damping, res.residual):
        assert math.isfinite(x) and x >= 0.0, (where, res)
    assert res.damping <= _LAMBDA_MAX, (where, res.damping)
    assert (res.damping > 0.0) == (res.sigma_min < _EPS) == bool(res.status & GuidanceStatus.NEAR_SINGULAR), (
        where, res.sigma_min, res.damping, res.status)  # fmt: skip
    limit_flag = bool(res.status & GuidanceStatus.JOINT_LIMIT)
    assert limit_flag == bool(res.limited), (where, res.status, res.limited)
    assert set(res.limited) <= set(_REF.joint_names), where
    return X


def _agree(a, b, where):
    scale = max(1.0, float(np.abs(b).max()))
    assert np.all(np.abs(a - b) <= AGREE_RTOL * scale), (where, np.abs(a - b).max(), scale)


@fuzz(batch=20)
@given(batches(GUIDANCE_CASE, 20), SEEDS)
def _guidance_cases(cases, seed):
    rng = np.random.default_rng(seed)
    names = _REF.joint_names
    for i, (regime, offset) in enumerate(cases):
        q, dq, sample = _guidance_state(rng, regime, offset)
        where = (seed, i, regime, offset)
        results, Xs = {}, {}
        for key, guide in _GUIDES.items():
            guide.reset()
            results[key] = guide.update(q, dq, sample)
            Xs[key] = _check_result(results[key], (*where, key))
        X0 = Xs[False, "off"]
        assert results[False, "off"].limited == () and results[True, "off"].limited == (), where
        # the documented clamp, applied to the unclamped solution (Python floats, as the class)
        pred = q + X0[:, 0] + X0[:, 1] * _H
        side = np.where(pred > _BAND_HI, 1.0, np.where(pred < _BAND_LO, -1.0, 0.0))
        want = X0.copy()
        for j in np.flatnonzero(side):
            want[j, 0] = min(max(q[j] + X0[j, 0], _BAND_LO[j]), _BAND_HI[j]) - q[j]
            want[j, 1:] = np.where(side[j] * X0[j, 1:] > 0.0, 0.0, X0[j, 1:])
        limited = tuple(names[j] for j in np.flatnonzero(side))
        clamp = results[False, "clamp"]
        X = Xs[False, "clamp"]
        assert np.array_equal(X, want) and clamp.limited == limited, (where, X, want, clamp.limited)
        # redirect: limited joints held in the band, no motion; the others predicted inside it
        red = results[False, "redirect"]
        assert set(limited) <= set(red.limited), (where, limited, red.limited)
        for j, name in enumerate(names):
            e, v, a = red.e_q[j], red.dq_d[j], red.ddq_d[j]
            if name in red.limited:
                assert e == min(max(q[j], _BAND_LO[j]), _BAND_HI[j]) - q[j] and v == 0.0 and a == 0.0, where
            else:
                assert _BAND_LO[j] <= q[j] + e + v * _H <= _BAND_HI[j], (where, name)
        # the compiled kernel (or its fallback) agrees with the Python code
        for limits in ("off", "clamp", "redirect"):
            f, p = results[True, limits], results[False, limits]
            assert f.status == p.status and f.limited == p.limited, (where, limits, f.status, p.status)
            for j in range(3):  # e_θ, q̇_d, q̈_d: each against its own size
                _agree(Xs[True, limits][:, j], Xs[False, limits][:, j], (*where, limits, j))
            _agree(f.task_error, p.task_error, (*where, limits))
            # σ_min comes from an eigenvalue of G = JJᵀ or JᵀJ: σ² is exact to ~nε‖G‖ (‖G‖ < 1 here),
            # σ itself only to that over 2σ (both read ~1e-8 at a singularity: the docstring's limit)
            assert abs(f.sigma_min**2 - p.sigma_min**2) <= 1e-12, (where, limits, f.sigma_min, p.sigma_min)
            _agree(np.array([f.damping]), np.array([p.damping]), (*where, limits))
        for flag in (GuidanceStatus.NEAR_SINGULAR, GuidanceStatus.JOINT_LIMIT, GuidanceStatus.UNREACHABLE):
            _COVERAGE[flag.name] = _COVERAGE.get(flag.name, 0) + bool(clamp.status & flag)
        checked()


def test_guidance_outputs_finite_limits_as_documented_kernel_agrees():
    assert _GUIDES[True, "clamp"].compiled == fastpath.available()
    _COVERAGE.clear()
    n = count_cases(_guidance_cases)
    assert n >= FUZZ_CASES
    # not vacuous: singular, limited and unreachable cases were all met, many times
    assert all(_COVERAGE[k] >= 0.05 * n for k in ("NEAR_SINGULAR", "JOINT_LIMIT", "UNREACHABLE")), _COVERAGE


def test_the_singular_poses_of_the_guidance_fuzz_are_singular():
    """The regimes' exact poses have σ_min ≈ 0 (else "near-singular" above would be a misnomer)."""
    rng = np.random.default_rng(0)
    for regime in ("elbow", "elbow+wrist", "candle"):
        for _ in range(5):
            q, _, _ = _guidance_state(rng, regime, 0.0)
            assert _REF.pseudo_inverse(q)[2] < 1e-6, (regime, q)


# ============================================================================= 4. loaders
_KUKA_TEXT = (params.urdf_dir() / "params" / "kuka.yaml").read_text()
_KUKA = yaml.safe_load(_KUKA_TEXT)
_LOADER_ERRORS = (DescriptionError, ParameterError)
_LOADER_COVERAGE: dict[str, int] = {}
_TMP: list[Path] = []  # the directory of the properties that write files


@pytest.fixture
def fuzz_dir(tmp_path):
    """A scratch directory in memory (/dev/shm) where there is one: writing a file to this
    machine's /tmp costs ~4 ms, 40 s for 10,000 cases; to /dev/shm 0.04 ms."""
    shm = Path("/dev/shm")
    if not (shm.is_dir() and os.access(shm, os.W_OK)):
        yield tmp_path
        return
    d = Path(tempfile.mkdtemp(prefix="youbot-fuzz-", dir=shm))
    try:
        yield d
    finally:
        shutil.rmtree(d, ignore_errors=True)


def _run_in(directory: Path, prop) -> int:
    _TMP[:] = [directory]
    return count_cases(prop)


def _tally(key: str) -> None:
    _LOADER_COVERAGE[key] = _LOADER_COVERAGE.get(key, 0) + 1


# -- an independent statement of what an accepted parameter mapping holds (module docstring of
#    youbot_model.params, and every entry the xacro source reads)


def _number(x, positive=False, nonneg=False) -> bool:
    if type(x) not in (int, float):  # (bool is not a number here)
        return False
    try:
        v = float(x)
    except OverflowError:
        return False
    return math.isfinite(v) and (v > 0 if positive else v >= 0 if nonneg else True)


def _vector(v, n, positive=False) -> bool:
    return type(v) in (list, tuple) and len(v) == n and all(_number(x, positive) for x in v)


def _joint_ok(j, damping=True) -> bool:
    if type(j) is not dict or not all(_vector(j.get(k), 3) for k in ("xyz", "rpy", "axis")):
        return False
    if abs(math.sqrt(sum(float(a) ** 2 for a in j["axis"])) - 1.0) > 1e-9:
        return False
    if not (_number(j.get("lower")) and _number(j.get("upper")) and j["lower"] < j["upper"]):
        return False
    if not (_number(j.get("effort"), positive=True) and _number(j.get("velocity"), positive=True)):
        return False
    return not damping or (_number(j.get("damping"), nonneg=True) and _number(j.get("friction"), nonneg=True))


def _body_ok(b) -> bool:
    if type(b) is not dict or not _number(b.get("mass"), positive=True) or not _vector(b.get("com"), 3):
        return False
    if not _vector(b.get("inertia"), 6):
        return False
    ixx, ixy, ixz, iyy, iyz, izz = (float(x) for x in b["inertia"])
    return physical_inertia_ok(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))


def params_ok(d) -> bool:
    """Whether the mapping ``d`` describes a physically valid youBot (independent of the loader)."""
    if type(d) is not dict or not all(type(d.get(k)) is dict for k in ("arm_mount", "joints", "links",
                                                                         "gripper", "base")):  # fmt: skip
        return False
    if not (_vector(d["arm_mount"].get("xyz"), 3) and _vector(d["arm_mount"].get("rpy"), 3)):
        return False
    if not all(_joint_ok(d["joints"].get(f"arm_joint_{i}")) for i in range(1, 6)):
        return False
    b, g = d["base"], d["gripper"]
    if not (all(_body_ok(d["links"].get(f"arm_link_{i}")) for i in range(6)) and _body_ok(b)):
        return False
    if not (
        _vector(b.get("box_size"), 3, True)
        and _vector(b.get("caster_offsets"), 3)
        and all(_number(b.get(k), positive=True) for k in ("wheel_radius", "wheel_width", "wheel_mass"))
    ):
        return False  # fmt: skip
    plate = b.get("plate")
    if type(plate) is not dict or not _number(plate.get("mass"), positive=True):
        return False
    if not (_vector(plate.get("xyz"), 3) and _vector(plate.get("size"), 3, True)):
        return False
    palm, finger, fj = g.get("palm"), g.get("finger"), g.get("finger_joints")
    if type(palm) is not dict or type(finger) is not dict or type(fj) is not dict:
        return False
    for part in (palm, finger):
        if not (_number(part.get("mass"), positive=True) and _vector(part.get("size"), 3, True)):
            return False
    if not all(_vector(palm.get(k), 3) for k in ("xyz", "rpy", "com")) or not _vector(g.get("tip_xyz"), 3):
        return False
    return all(_joint_ok(fj.get(n), damping=False) for n in ym.FINGER_JOINTS)


def _paths(node, prefix=()):
    """Every path (tuple of keys and indices) into the nested mapping, the root excluded."""
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        out.append((*prefix, k))
        out.extend(_paths(v, (*prefix, k)))
    return out


_PARAM_PATHS = _paths(_KUKA)
_INERTIA_PATHS = [p for p in _PARAM_PATHS if p[-1] == "inertia"]

#: replacement values: wrong types, non-finite and huge numbers, wrong lengths
BAD_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=4),
    st.floats(),  # NaN, ±inf, subnormals, ±1.8e308 ...
    st.integers(-(2**70), 2**70),
    st.sampled_from((10**400, -(10**400), 10**5000, [10**5000] * 3)),
    st.lists(st.floats(-10.0, 10.0), max_size=7),
    st.dictionaries(st.sampled_from(("mass", "xyz", "x")), st.integers(-2, 2), max_size=2),
)
#: an inertia [ixx, ixy, ixz, iyy, iyz, izz] [kg·m²]: valid (random), or breaking positive
#: definiteness or the triangle inequality by a relative δ
INERTIA_EDIT = st.tuples(
    st.sampled_from(("valid", "negative moment", "triangle")), log_uniform(1e-6, 1.0), SEEDS
)
PARAM_EDIT = st.one_of(
    st.tuples(st.just("delete"), st.integers(0, len(_PARAM_PATHS) - 1)),
    st.tuples(st.just("replace"), st.integers(0, len(_PARAM_PATHS) - 1), BAD_VALUES),
    st.tuples(st.just("scale"), st.integers(0, len(_PARAM_PATHS) - 1), st.sampled_from((-1.0, 0, 0.5, 2.0))),
    st.tuples(st.just("inertia"), st.integers(0, len(_INERTIA_PATHS) - 1), INERTIA_EDIT),
)


def _six(kind, delta, seed) -> list[float]:
    rng = np.random.default_rng(seed)
    _, _, I = random_bodies(rng, 1)
    ev, V = np.linalg.eigh(I[0])
    if kind == "negative moment":
        ev[0] = -delta * ev[0]
    elif kind == "triangle":
        ev[2] = (ev[0] + ev[1]) * (1.0 + delta)
    I = V @ np.diag(ev) @ V.T
    return [float(x) for x in (I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2])]


def _mutate(d, edit):
    """Apply one edit (see PARAM_EDIT) to the nested mapping ``d`` in place (a stale path: no-op)."""
    op = edit[0]
    path = _INERTIA_PATHS[edit[1]] if op == "inertia" else _PARAM_PATHS[edit[1]]
    node = d
    for k in path[:-1]:
        if (isinstance(node, dict) and k in node) or (isinstance(node, list) and k_ok(node, k)):
            node = node[k]
        else:
            return
    last = path[-1]
    if not ((isinstance(node, dict) and last in node) or (isinstance(node, list) and k_ok(node, last))):
        return
    if op == "delete":
        del node[last]
    elif op == "replace":
        node[last] = _copy(edit[2])
    elif op == "scale":
        if type(node[last]) in (int, float):
            node[last] = node[last] * edit[2]
    else:
        node[last] = _six(*edit[2])


def _copy(node):
    """A copy of the YAML tree (dicts, lists, scalars): copy.deepcopy is 5x slower."""
    if type(node) is dict:
        return {k: _copy(v) for k, v in node.items()}
    if type(node) is list:
        return [_copy(v) for v in node]
    return node


def k_ok(node, k) -> bool:
    return isinstance(k, int) and 0 <= k < len(node)


@fuzz(batch=20)
@given(batches(st.lists(PARAM_EDIT, min_size=1, max_size=3), 20))
def _params_dict_cases(cases):
    for edits in cases:
        d = _copy(_KUKA)
        for edit in edits:
            _mutate(d, edit)
        try:
            params.validate_params(d, "fuzz.yaml")
        except _LOADER_ERRORS as exc:
            assert str(exc).startswith("fuzz.yaml: "), (edits, str(exc))
            _tally("rejected")
        else:
            assert params_ok(d), edits  # accepted: it must really be valid
            _tally("accepted")
        checked()


def test_validate_params_on_mutated_mappings_accepts_only_valid_ones_or_raises_documented():
    assert params_ok(_KUKA)
    _LOADER_COVERAGE.clear()
    n = count_cases(_params_dict_cases)
    assert n >= FUZZ_CASES
    assert min(_LOADER_COVERAGE.get("accepted", 0), _LOADER_COVERAGE.get("rejected", 0)) >= 0.05 * n, (
        _LOADER_COVERAGE)  # fmt: skip


#: file contents that are not a parameter file, or barely: broken YAML, bad bytes, other layouts
_NASTY = (
    b"", b"\xff\xfe\x00", b"\x00\x01\x02", b"\xc3\x28 bad utf-8", "\ufeffarm_mount: 1".encode(),
    b"joints: [unclosed\n", b"a: b: c", b"- - -\n  - x", b"\t- tab", b"---\n---\n", b"%YAML 9.9\n---\n1",
    b"!!python/object/apply:os.system ['true']", b"&a [*a]", b"&a {joints: *a}", b"x: !!binary '@@@'",
    b"x: " + b"9" * 5000, b"arm_mount: &m {xyz: *m}",
    "name: kuka\n".encode("utf-16"), b"~", b"[1, 2, 3]", b"just a string", b"1e400", b"!!float nan",
)  # fmt: skip
YAML_SCALARS = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=5))
YAML_DOCS = st.recursive(YAML_SCALARS, lambda c: st.lists(c, max_size=3) | st.dictionaries(
    st.sampled_from(("arm_mount", "joints", "links", "gripper", "base", "mass", "xyz")), c, max_size=4),
    max_leaves=8)  # fmt: skip
_KUKA_LINES = _KUKA_TEXT.splitlines(keepends=True)
#: a line of kuka.yaml deleted, duplicated, cut, or given a stray character
KUKA_EDIT = st.tuples(
    st.sampled_from(("delete", "duplicate", "cut", "insert")),
    st.integers(0, len(_KUKA_LINES) - 1),
    st.floats(0.0, 1.0),
    st.sampled_from([*":-[]{}#&*!|>'\"%@`\t ,?", "\x00", "é"]),
)
PARAM_FILES = st.one_of(
    st.sampled_from(_NASTY).map(lambda b: ("nasty", b)),
    YAML_DOCS.map(lambda d: ("dump", yaml.safe_dump(d).encode())),
    st.text(max_size=40).map(lambda t: ("text", t.encode("utf-8", "surrogatepass"))),
    st.binary(max_size=40).map(lambda b: ("bytes", b)),
)
_EXAMPLES = [0]


def _edited_kuka(edit) -> bytes:
    """kuka.yaml with one line-level edit (a full parse costs ~25 ms: one example in four has one)."""
    op, i, frac, ch = edit
    lines = list(_KUKA_LINES)
    cut = int(frac * len(lines[i]))
    if op == "delete":
        del lines[i]
    elif op == "duplicate":
        lines.insert(i, lines[i])
    elif op == "cut":
        lines[i] = lines[i][:cut] + "\n"
    else:
        lines[i] = lines[i][:cut] + ch + lines[i][cut:]
    return "".join(lines).encode()


@fuzz(batch=20)
@given(batches(PARAM_FILES, 20), KUKA_EDIT)
def _params_file_cases(cases, kuka_edit):
    path = _TMP[0] / "fuzz.yaml"
    _EXAMPLES[0] += 1
    if _EXAMPLES[0] % 4 == 0:
        cases = [("kuka", kuka_edit), *cases[1:]]
    for kind, content in cases:
        path.write_bytes(_edited_kuka(content) if kind == "kuka" else content)
        try:
            data = params.load_params(path)
        except _LOADER_ERRORS as exc:
            assert "fuzz.yaml" in str(exc), (kind, content, str(exc))
            _tally(f"{kind} rejected")
        else:
            assert params_ok(data), (kind, content)
            _tally(f"{kind} accepted")
        checked()


def test_load_params_on_deeply_nested_yaml_raises_documented(tmp_path):
    """Nesting deeper than Python's recursion limit (RecursionError inside PyYAML); once each, not
    in the fuzz pool: a parse takes 0.1-0.3 s."""
    path = tmp_path / "deep.yaml"
    for text in (b"[" * 600 + b"]" * 600, b"{" * 600, b"a: " * 600):
        path.write_bytes(text)
        with pytest.raises(DescriptionError, match=r"deep\.yaml: not valid YAML"):
            params.load_params(path)


def test_load_params_on_broken_files_loads_valid_ones_or_raises_documented(fuzz_dir):
    _LOADER_COVERAGE.clear()
    assert _run_in(fuzz_dir, _params_file_cases) >= FUZZ_CASES
    assert _LOADER_COVERAGE.get("kuka accepted", 0) > 0 and _LOADER_COVERAGE.get("kuka rejected", 0) > 0, (
        _LOADER_COVERAGE)  # fmt: skip


# -- URDF: the generated URDF without its visual/collision elements and comments (half the text,
#    twice the speed; the dynamics path is the same), mutated as text

_URDF_TEXT = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>|<!--.*?-->|\n\s*\n", "\n",
                    ym.urdf_path().read_text(), flags=re.S)  # fmt: skip
_ATTR = re.compile(r'\s(\w+)="([^"]*)"')
_ELEMENT = re.compile(r"<(\w+)\b[^<>]*/>|<(link|joint|inertial|robot|mujoco)\b[^<>]*>.*?</\2>", re.S)
_INERTIA = re.compile(r"<inertia\b[^<>]*/>")
_LIMIT = re.compile(r'lower="([^"]*)" upper="([^"]*)"')
_TAGS = ("link", "joint", "inertial", "origin", "mass", "inertia", "axis", "limit", "dynamics", "parent",
         "child", "robot", "inertal", "Joint", "")  # fmt: skip
#: attribute values: not numbers, non-finite, huge, tiny, negative, too many or too few numbers
ATTR_VALUES = st.one_of(
    st.sampled_from(
        (
            "nan",
            "inf",
            "-inf",
            "abc",
            "",
            "1e400",
            "-1",
            "0",
            "1 2",
            "1,2,3",
            "0x10",
            "1e-300",
            "1e300",
            "0 0 0",
            "1e-300 0 0",
            "1e200 1e200 0",
            "nan 0 0",
            "-0",
            " 1 ",
            "neg",
            "dup",
            "drop",
            "fixed",
            "continuous",
            "floating",
            "prismatic",
            "arm_link_0",
            "nope",
        )
    ),
    st.floats().map(repr),
)
URDF_EDIT = st.one_of(
    st.tuples(st.just("attr"), st.integers(0, 10**6), ATTR_VALUES),
    st.tuples(st.sampled_from(("del_attr", "del_elem", "dup_elem", "swap_limits")), st.integers(0, 10**6)),
    st.tuples(st.just("rename"), st.integers(0, 10**6), st.sampled_from(_TAGS)),
    st.tuples(st.just("break"), st.floats(0.0, 1.0), st.sampled_from(("cut", "drop", *"<>&\"'="))),
    st.tuples(st.just("inertia"), st.integers(0, 10**6), INERTIA_EDIT),
)


def _edit_urdf(text: str, edit) -> str:
    op, i = edit[0], edit[1]
    if op == "break":
        k = int(i * len(text))
        return text[:k] if edit[2] == "cut" else text[:k] + text[k + 1 :] if edit[2] == "drop" else (
            text[:k] + edit[2] + text[k:])  # fmt: skip
    pattern = {"attr": _ATTR, "del_attr": _ATTR, "inertia": _INERTIA, "swap_limits": _LIMIT}.get(op, _ELEMENT)
    matches = list(pattern.finditer(text))
    if not matches:
        return text
    m = matches[i % len(matches)]
    a, b = m.span()
    if op == "attr":
        old, v = m.group(2), edit[2]
        v = {"neg": "-" + old, "dup": f"{old} {old}", "drop": " ".join(old.split()[:-1])}.get(v, v)
        return f'{text[:a]} {m.group(1)}="{v}"{text[b:]}'
    if op == "del_attr":
        return text[:a] + text[b:]
    if op == "del_elem":
        return text[:a] + text[b:]
    if op == "dup_elem":
        return text[:b] + m.group(0) + text[b:]
    if op == "swap_limits":
        return f'{text[:a]}lower="{m.group(2)}" upper="{m.group(1)}"{text[b:]}'
    if op == "rename":
        tag = m.group(1) or m.group(2)
        return text[:a] + m.group(0).replace(tag, edit[2], 1) + text[b:]
    six = _six(*edit[2])
    names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    attrs = " ".join(f'{n}="{x!r}"' for n, x in zip(names, six, strict=True))
    return f"{text[:a]}<inertia {attrs}/>{text[b:]}"


def model_ok(model: pin.Model) -> bool:
    """Whether a loaded model is physically valid (independent of the loader's own checks)."""
    for j in range(1, model.njoints):
        Y = model.inertias[j]
        if not (math.isfinite(Y.mass) and Y.mass > 0.0 and np.all(np.isfinite(Y.lever))):
            return False
        if not physical_inertia_ok(Y.inertia):
            return False
        if not np.all(np.isfinite(model.jointPlacements[j].homogeneous)):
            return False
        joint = model.joints[j]
        if joint.shortname().endswith("Unaligned") and abs(np.linalg.norm(joint.extract().axis) - 1.0) > 1e-9:
            return False
    if np.any(model.lowerPositionLimit > model.upperPositionLimit):
        return False
    for v in (model.damping, model.friction):
        if not np.all(np.isfinite(v) & (v >= 0.0)):
            return False
    return all(np.all(np.isfinite(f.placement.homogeneous)) for f in model.frames)


_FINGERS = tuple(ym.FINGER_JOINTS)


@fuzz(batch=20)
@given(batches(st.tuples(st.lists(URDF_EDIT, min_size=1, max_size=3), st.booleans()), 20))
def _urdf_cases(cases):
    path = _TMP[0] / "fuzz.urdf"
    for edits, lock in cases:
        text = _URDF_TEXT
        for edit in edits:
            text = _edit_urdf(text, edit)
        path.write_text(text)
        fixed = _FINGERS if lock else ()
        try:
            robot = ym.load_urdf(path, fixed_joints=fixed, geometry=False)
        except _LOADER_ERRORS as exc:
            assert str(exc).startswith(str(path)), (edits, str(exc))
            _tally("rejected")
        except ym.UnknownNameError as exc:  # documented: a joint to lock is gone
            assert lock and exc.kind == "joint" and exc.name in _FINGERS, (edits, str(exc))
            _tally("rejected")
        else:
            assert model_ok(robot.model), edits
            _tally("accepted")
        checked()


def test_load_urdf_on_mutated_files_loads_valid_models_or_raises_documented(fuzz_dir):
    (fuzz_dir / "base.urdf").write_text(_URDF_TEXT)
    assert model_ok(ym.load_urdf(fuzz_dir / "base.urdf", fixed_joints=_FINGERS, geometry=False).model)
    _LOADER_COVERAGE.clear()
    n = _run_in(fuzz_dir, _urdf_cases)
    assert n >= FUZZ_CASES
    assert min(_LOADER_COVERAGE.get("accepted", 0), _LOADER_COVERAGE.get("rejected", 0)) >= 0.05 * n, (
        _LOADER_COVERAGE)  # fmt: skip


# ============================================================================= 5. the safe state
# SafeController (control.core.safety) behind an inner controller that returns whatever the case
# says: a finite torque up to 1e6 N·m, NaN, ±inf, something that is not a torque (the wrong shape,
# a string, None, an object), or raises an exception of any type (a YoubotError, LinAlgError,
# FloatingPointError, RuntimeError, KeyError, IndexError, AttributeError, MemoryError, OSError,
# ZeroDivisionError, one of its own, ...), also from reading its ``info``; the caller may scale the
# returned torque in place.  The samples are good, NaN/inf, beyond the joint limits or absurdly fast;
# the references good, NaN or far outside the limits; dt a period, a missed cycle (up to 40 T) or
# a jittered period.  Whatever happens, every call returns a finite torque with |τ_j| ≤ the
# model's effort limit (exactly, no tolerance), or raises SafetyError — and only where the
# documentation says it does: policy "raise" on a bad input, or a bad first sample.  An
# independent count of the bad samples given must equal the controller's counters.

_SAFE_MODEL = ym.load().model
_SAFE_LIMIT = np.asarray(_SAFE_MODEL.effortLimit, dtype=np.float64)
_SAFE_LO = np.asarray(_SAFE_MODEL.lowerPositionLimit, dtype=np.float64)
_SAFE_HI = np.asarray(_SAFE_MODEL.upperPositionLimit, dtype=np.float64)
_SAFE_T = 2.5e-3  # [s]


class _CustomError(Exception):
    """An exception type of the inner controller's own (not a YoubotError)."""


#: What an inner controller may raise: anything of the ``Exception`` class (a C++ binding raises
#: RuntimeError; a bug KeyError, IndexError, AttributeError; the machine MemoryError, OSError).
_SAFE_RAISES = (lambda: ym.OptionError("scripted"), lambda: np.linalg.LinAlgError("singular"),
                lambda: FloatingPointError("overflow"), lambda: RuntimeError("pinocchio: bad alloc"),
                lambda: KeyError("gravity"), lambda: IndexError("index 7 is out of bounds"),
                lambda: AttributeError("'NoneType' object has no attribute 'tau'"), lambda: MemoryError(),
                lambda: OSError(5, "Input/output error"), lambda: ZeroDivisionError("float division"),
                lambda: _CustomError("custom"), lambda: RecursionError("maximum recursion depth"),
                lambda: NotImplementedError("torque"), lambda: StopIteration())  # fmt: skip
#: What an inner controller may return that is not a torque: the wrong shape, strings, None, ...
_SAFE_NOT_TORQUES = (lambda n: np.zeros(n + 1), lambda n: np.zeros((n, 1)), lambda n: np.zeros(0),
                     lambda n: "abc", lambda n: "1.0", lambda n: ["x"] * n, lambda n: None,
                     lambda n: object(), lambda n: np.full(n, np.inf), lambda n: 1.0,
                     lambda n: {"tau": np.zeros(n)}, lambda n: np.zeros(n, dtype=object))  # fmt: skip
#: per call: (sample kind, reference kind, inner torque kind, dt kind); torque kinds 4-7 draw
#: from _SAFE_RAISES, 8 from _SAFE_NOT_TORQUES, 9 a finite torque with an ``info`` that raises
SAFE_CALL = st.tuples(st.integers(0, 5), st.integers(0, 3), st.integers(0, 9), st.integers(0, 2))


class _Inner:
    """An inner controller whose next output is set by the case (an exception is raised; an
    ``info_error`` is raised by reading its ``info``)."""

    nv = _SAFE_MODEL.nv

    def __init__(self):
        self.next: object = np.zeros(self.nv)
        self.info_error: BaseException | None = None

    def torque(self, q, dq, q_d, dq_d, ddq_d, dt):
        if isinstance(self.next, BaseException):
            _tally_safe(self.next)
            raise self.next
        return self.next

    @property
    def info(self):
        if self.info_error is not None:
            _tally_safe(self.info_error)
            raise self.info_error
        return None


#: how often each exception type was raised into the SafeController (its name: count)
_SAFE_COVERAGE: dict[str, int] = {}


def _tally_safe(exc: BaseException) -> None:
    _SAFE_COVERAGE[type(exc).__name__] = _SAFE_COVERAGE.get(type(exc).__name__, 0) + 1


def _safe_sample(kind: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, bool]:
    """(q [rad], dq [rad/s], whether SafeController must find it bad)."""
    q = rng.uniform(_SAFE_LO, _SAFE_HI)
    dq = rng.uniform(-1.0, 1.0, _SAFE_MODEL.nv)
    j = int(rng.integers(_SAFE_MODEL.nv))
    if kind == 1:
        q[j] = rng.choice((np.nan, np.inf, -np.inf))
    elif kind == 2:
        dq[j] = rng.choice((np.nan, np.inf, -np.inf))
    elif kind == 3:
        q[j] = _SAFE_HI[j] + 0.1 + 10.0 ** rng.uniform(-6, 3)  # beyond limit + position_margin
    elif kind == 4:
        dq[j] = rng.choice((-1.0, 1.0)) * (2.0 * _SAFE_MODEL.velocityLimit[j] + 10.0 ** rng.uniform(-6, 6))
    return q, dq, kind in (1, 2, 3, 4)


def _safe_reference(kind: int, q: np.ndarray, rng: np.random.Generator):
    n = _SAFE_MODEL.nv
    q_d, dq_d, ddq_d = q + rng.normal(0, 0.05, n), rng.normal(0, 0.5, n), rng.normal(0, 2.0, n)
    if kind == 1:
        q_d[int(rng.integers(n))] = np.nan
    elif kind == 2:
        q_d = q_d + rng.choice((-1.0, 1.0), n) * 10.0 ** rng.uniform(0, 3, n)  # far outside the range
        dq_d = dq_d * 100.0
    return np.where(np.isfinite(q), q_d, 0.0), dq_d, ddq_d


def _safe_inner_output(kind: int, rng: np.random.Generator):
    n = _SAFE_MODEL.nv
    if kind <= 2:
        return rng.normal(0, 1, n) * 10.0 ** rng.uniform(-3, 6, n)  # [N·m], often far over the limits
    if kind == 3:
        tau = rng.normal(0, 1, n)
        tau[int(rng.integers(n))] = rng.choice((np.nan, np.inf, -np.inf))
        return tau
    if kind <= 7:
        return _SAFE_RAISES[int(rng.integers(len(_SAFE_RAISES)))]()
    if kind == 8:
        return _SAFE_NOT_TORQUES[int(rng.integers(len(_SAFE_NOT_TORQUES)))](n)
    return rng.normal(0, 1, n)  # kind 9: with an info that raises (set by the case)


_SAFE_RAISED = ("non_finite_sample", "position_range", "velocity_range", "non_finite_reference",
                "controller_error", "non_finite_torque")
_SAMPLE_KINDS = ("non_finite_sample", "position_range", "velocity_range")


@fuzz(batch=25)
@given(batches(SAFE_CALL, 25), SEEDS, st.booleans(), st.booleans(), st.booleans())
def _safe_cases(calls, seed, raising, rate_limited, scaling):
    from control.core.safety import SafeController
    from youbot_model.exceptions import SafetyError

    rng = np.random.default_rng(seed)
    inner = _Inner()

    def start():
        return SafeController(inner, _SAFE_MODEL, policy="raise" if raising else "hold", period=_SAFE_T,
                              torque_rate_limit=500.0 if rate_limited else None)  # fmt: skip

    safe, good_seen, bad_samples = start(), False, 0
    for s_kind, r_kind, i_kind, d_kind in calls:
        q, dq, bad = _safe_sample(s_kind, rng)
        q_d, dq_d, ddq_d = _safe_reference(r_kind, q, rng)
        inner.next = _safe_inner_output(i_kind, rng)
        inner.info_error = _SAFE_RAISES[int(rng.integers(len(_SAFE_RAISES)))]() if i_kind == 9 else None
        dt = (_SAFE_T, _SAFE_T * rng.uniform(1.6, 40.0), _SAFE_T * rng.uniform(0.6, 1.4))[d_kind]
        bad_samples += bad
        try:
            tau = safe.torque(q, dq, q_d, dq_d, ddq_d, dt)
        except SafetyError as exc:
            assert raising or (bad and not good_seen), (s_kind, r_kind, i_kind, exc.event)
            assert exc.event.kind in _SAFE_RAISED, exc.event
            assert sum(safe.counts[k] for k in _SAMPLE_KINDS) == bad_samples, (safe.counts, bad_samples)
            safe, good_seen, bad_samples = start(), False, 0  # the loop stops; a new one starts
        else:
            assert tau.shape == (_SAFE_MODEL.nv,) and np.all(np.isfinite(tau)), tau
            assert np.all(np.abs(tau) <= _SAFE_LIMIT), (tau, _SAFE_LIMIT)
            good_seen = good_seen or not bad
            if scaling:  # the caller's array: scaling it in place must not reach the next call
                tau *= 10.0 ** rng.uniform(-3, 3)
        checked()
    assert sum(safe.counts[k] for k in _SAMPLE_KINDS) == bad_samples, (safe.counts, bad_samples)


def test_safe_controller_returns_finite_in_limit_torques_or_the_documented_error():
    _SAFE_COVERAGE.clear()
    n = count_cases(_safe_cases)
    assert n >= FUZZ_CASES
    raised = {type(make()).__name__ for make in _SAFE_RAISES}
    assert min(_SAFE_COVERAGE.get(k, 0) for k in raised) >= int(2e-3 * n), _SAFE_COVERAGE  # each type, often


@pytest.mark.parametrize("other", ["ur5", "ur10", "so100"])
def test_safe_controller_refuses_the_believed_model_of_another_robot(other):
    """A believed model must describe the robot the inner controller drives: another robot of the
    same joint count (6, as the youBot with its base yaw) is refused at construction (its gravity
    would be the hold torque), a Model or a RobotWrapper, behind the adaptive or a baseline
    controller, and as the adaptive controller's ``init``."""
    from control.core.baselines import PDGravity
    from control.core.safety import SafeController

    truth, robot = ym.load("yaw").model, ym.load_robot(other)
    assert robot.model.nv == truth.nv
    expected = f"joint 0: name {truth.names[1]!r} vs {robot.model.names[1]!r}"
    for inner in (AdaptiveController(truth, period=_SAFE_T), PDGravity(ym.load("yaw"))):
        for believed in (robot, robot.model):
            with pytest.raises(ym.RobotMismatchError, match=expected):
                SafeController(inner, believed, period=_SAFE_T)
    with pytest.raises(ym.RobotMismatchError, match="init: .*" + expected):
        AdaptiveController(truth, init=robot.model)
    ok = SafeController(AdaptiveController(truth, period=_SAFE_T), ym.perturbed_model(truth, 0.5, 3))
    assert ok.nv == truth.nv
