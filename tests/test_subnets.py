"""The ``structure="subnets"`` law of the adaptive controller, specified on its Python code.

The thesis' four functionally organised subnets (thesis Fig. 2-2, eqs. (61)–(64)) each have
their own weights and basis::

    τ = Y_M Ŵ_M + Y_C Ŵ_C + Y_G Ŵ_G + Y_F Ŵ_F + K_v r
    Ŵ_k ← Ŵ_k + T Γ_k (Y_kᵀ r − κ ‖r‖ Ŵ_k)          k ∈ {M, C, G, F}   (thesis eq. (57) + App. B)

with ``Y_M π = M(q) q̈_r``, ``Y_C π = C(q, q̇) q̇_r``, ``Y_G π = g(q)`` and
``Y_F = [diag(q̇_d), diag(tanh(q̇_d / w))]``.  The regressor blocks are built here column by
column from Pinocchio's mass matrix, Coriolis matrix and gravity (everything is linear in the
inertial parameters: column j is the change of ``M q̈_r``, ``C q̇_r``, ``g`` when parameter j
grows by one), not from the controller's regressor code; the update is then one line of numpy.

These tests run the controller's Python code: the compiled kernel (its twin, compared with it
in ``tests/test_fastpath.py``) is switched off by the ``python_path`` fixture, the switch
``YOUBOT_FASTPATH=0`` stands for (``control.core.fastpath.ext`` is None, so
``fastpath.available()`` is False).  The one-step specification also runs on the kernel (the
``path`` fixture), so that a bug both share would not pass as an agreement.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from conftest import random_state
from control.core import fastpath
from control.core.adaptive import AdaptiveController
from control.sim.plants import PinocchioPlant
from control.sim.simulation import SimConfig, simulate
from youbot_model import dynamics as dy
from youbot_model.perturb import perturbed_model


def _no_kernels(monkeypatch):
    monkeypatch.setattr(fastpath, "ext", None)
    monkeypatch.setattr(fastpath, "REASON", "disabled by YOUBOT_FASTPATH=0")
    monkeypatch.setenv("YOUBOT_FASTPATH", "0")  # for any subprocess


@pytest.fixture
def python_path(monkeypatch):
    """No compiled kernel for the controllers and plants built inside the test (what
    ``YOUBOT_FASTPATH=0`` does at import time, here for one test)."""
    _no_kernels(monkeypatch)


@pytest.fixture(params=["python", "kernel"])
def path(request, monkeypatch):
    """The Python code (kernel off, as ``python_path``), then the compiled kernel when built:
    the same hand-computed specification for both."""
    if request.param == "python":
        _no_kernels(monkeypatch)
    elif not fastpath.available():
        pytest.skip(fastpath.REASON or "no compiled kernel")
    return request.param


def _full(M: np.ndarray) -> np.ndarray:
    """The symmetric matrix of Pinocchio's crba (which may fill the upper triangle only)."""
    U = np.triu(M)
    return U + np.triu(M, 1).T


def regressor_blocks(model, q, dq, dq_r, ddq_r):
    """(Y_M, Y_C, Y_G) by hand: column j = the change of M(q) q̈_r, C(q, q̇) q̇_r and g(q) when
    inertial parameter j (Pinocchio's order, 10 per body) grows by 1 (exact: all three are
    linear in the parameters; the joints' armature cancels in the difference)."""
    pi0 = dy.parameter_vector(model)

    def terms(m):
        d = m.createData()
        M = _full(pin.crba(m, d, q))
        C = pin.computeCoriolisMatrix(m, d, q, dq).copy()
        g = pin.computeGeneralizedGravity(m, d, q).copy()
        return M @ ddq_r, C @ dq_r, g

    base = terms(model)
    cols = [[], [], []]
    for j in range(pi0.size):
        pj = pi0.copy()
        pj[j] += 1.0
        for part, t, t0 in zip(cols, terms(dy.set_parameter_vector(model, pj, physical=False)), base,
                               strict=True):  # fmt: skip
            part.append(t - t0)
    return tuple(np.column_stack(c) for c in cols)


def _state(model, seed):
    return random_state(model, seed, speed=0.5, error=2e-2)


@pytest.mark.parametrize("base", ["fixed", "yaw"])
def test_one_update_step_of_every_subnet_is_eq_57_by_hand(path, base):
    """Three steps from distinct subnet weights: each step's torque is the sum of the four
    subnets' outputs with *their own* weights, and each subnet's new weights are
    Ŵ_k + T Γ_k (Y_kᵀ r − κ‖r‖Ŵ_k) with *its own* regressor block (thesis eqs. (57), (61)–(64))."""
    model = ym.load(base=base).model
    n, p = model.nv, dy.n_parameters(model)
    kappa, width = 0.3, 0.005
    ctrl = AdaptiveController(model, structure="subnets", kappa=kappa, projection=None,
                              coulomb_width=width, friction_init="nominal",
                              effort_limit=np.full(n, 1e9))  # no saturation: every joint adapts
    assert ctrl.compiled == (path == "kernel")
    # distinct weights per subnet, so that a subnet reading another's weights shows at once
    rng = np.random.default_rng(1)
    pi = dy.parameter_vector(model)
    W = {k: pi * rng.uniform(0.5, 1.5, p) for k in ("inertia", "coriolis", "gravity")}
    W["friction"] = np.concatenate([model.damping, model.friction]) * rng.uniform(0.5, 1.5, 2 * n)
    ctrl.weights_vector[:] = np.concatenate([W["inertia"], W["coriolis"], W["gravity"], W["friction"]])
    W0 = dict(W)
    gam = ctrl.adaptation  # Γ of each inertial subnet: the same capped gains (control.core.gains)
    Gamma = {"inertia": gam.inertial, "coriolis": gam.inertial, "gravity": gam.inertial,
             "friction": gam.friction}  # fmt: skip
    np.testing.assert_array_equal(ctrl.gamma_vector, np.concatenate(list(Gamma.values())))
    lam, kv = ctrl.gains.lam, ctrl.gains.kv
    data = model.createData()
    for step, dt in enumerate((1e-3, 2e-3, 5e-4)):
        q, dq, q_d, dq_d, ddq_d = _state(model, 10 * step + (base == "yaw"))
        tau = ctrl.torque(q, dq, q_d, dq_d, ddq_d, dt)
        e, de = q_d - q, dq_d - dq
        r = lam * e + de
        blocks = regressor_blocks(model, q, dq, dq_d + lam * e, ddq_d + lam * de)
        Y = dict(zip(("inertia", "coriolis", "gravity"), blocks, strict=True))
        Y["friction"] = np.hstack([np.diag(dq_d), np.diag(np.tanh(dq_d / width))])
        Kv = kv * _full(pin.crba(model, data, q)) + np.diag(0.25 * model.damping)
        outputs = {k: Y[k] @ W[k] for k in W}
        sub = ctrl.info.subnets
        for k in W:  # each subnet's torque with its own weights (before the update)
            np.testing.assert_allclose(sub[k], outputs[k], rtol=1e-9, atol=1e-10, err_msg=k)
        np.testing.assert_allclose(tau, sum(outputs.values()) + Kv @ r, rtol=1e-9, atol=1e-9)
        norm_r = np.sqrt(r @ r)
        W = {k: W[k] + dt * Gamma[k] * (Y[k].T @ r - kappa * norm_r * W[k]) for k in W}
        got = ctrl.weights
        for k in W:
            atol = 1e-12 * np.abs(W[k]).max()
            np.testing.assert_allclose(got[k], W[k], rtol=1e-9, atol=atol, err_msg=f"step {step}: {k}")
    # the three inertial subnets really learned differently (their regressors differ)
    changes = [got[k] - W0[k] for k in ("inertia", "coriolis", "gravity")]
    for a, b in ((0, 1), (0, 2), (1, 2)):
        assert np.abs(changes[a] - changes[b]).max() > 1e-3 * np.abs(changes[a]).max()


def test_hand_regressor_blocks_sum_to_the_slotine_li_torque():
    """The hand-built blocks above are right: (Y_M + Y_C + Y_G) π = M q̈_r + C q̇_r + g with the
    true parameters π, and they agree with the toolkit's split regressor (thesis eqs. 61–63)."""
    model = ym.load(base="yaw").model
    data = model.createData()
    q, dq, dq_r, ddq_r, _ = _state(model, 4)
    Y_M, Y_C, Y_G = regressor_blocks(model, q, dq, dq_r, ddq_r)
    pi = dy.parameter_vector(model)
    M = dy.mass_matrix(model, data, q) - np.diag(model.armature)  # the regressor has no armature
    np.testing.assert_allclose(Y_M @ pi, M @ ddq_r, atol=1e-10)
    np.testing.assert_allclose(Y_C @ pi, dy.coriolis_matrix(model, data, q, dq) @ dq_r, atol=1e-10)
    np.testing.assert_allclose(Y_G @ pi, dy.gravity(model, data, q), atol=1e-10)
    parts = dy.slotine_li_regressor_parts(model, data, q, dq, dq_r, ddq_r)
    for mine, theirs in zip((Y_M, Y_C, Y_G), parts, strict=True):
        np.testing.assert_allclose(mine, theirs, atol=1e-9)


def _run(robot, adapt, duration):
    from control.experiments.setups import frantic_reference

    model = robot.model
    ref = frantic_reference(model)
    ctrl = AdaptiveController(model, init=perturbed_model(model, 0.5, seed=0), structure="subnets",
                              adapt=adapt)  # fmt: skip
    plant = PinocchioPlant(robot)
    assert not ctrl.compiled and not plant.compiled
    res = simulate(plant, ctrl, ref, SimConfig(duration=duration, progress=False), q0=ref.sample(0.0).q)
    return res, ctrl


def test_subnets_adapt_and_converge_in_closed_loop(python_path):
    """frantic (thesis Fig. 4-16) on the Pinocchio plant with ±50 % parameter error and the
    friction unknown, 3 s: with the four subnets adapting, the RMS joint error over the last
    second is below 5 % of the frozen-weight controller's (measured: 0.3 %) and below 30 % of
    its own first second's (measured: 9 %)."""
    robot = ym.load()
    duration = 3.0
    adapted, ctrl = _run(robot, True, duration)
    frozen, _ = _run(robot, False, duration)

    def rms(res, t0, t1):
        t, e = res.log["t"], res.log["e"]
        w = (t >= t0) & (t < t1)
        return float(np.sqrt(np.mean(e[w] ** 2)))

    assert adapted.metrics["stable"] and frozen.metrics["stable"]
    late_a, late_f = rms(adapted, duration - 1, duration), rms(frozen, duration - 1, duration)
    early_a = rms(adapted, 0.0, 1.0)
    assert late_a < 0.05 * late_f, (late_a, late_f)
    assert late_a < 0.3 * early_a, (late_a, early_a)
    w = ctrl.weights
    assert not np.allclose(w["inertia"], w["coriolis"])  # the subnets learned separately
