"""Closed-loop runs: short versions of every scenario on both plants, and the Lyapunov function."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.apps.cli import main
from control.core.adaptive import AdaptiveController
from control.experiments import scenarios
from control.sim.plants import PinocchioPlant
from control.sim.simulation import SimConfig, simulate
from youbot_model import dynamics as dy
from youbot_model.perturb import perturbed_model

SHORT = {"circle20": 3.0, "circle90": 3.0, "line300": 2.0, "flatcircle": 2.5, "frantic": 3.0, "hold": 3.0,
         "push": 3.0,  # push: the circle before the push (its own test: tests/test_observer.py)
         "teach": 2.0, "yield": 1.0}  # 2 s recorded + replayed; yield: both runs before the push
# (their own tests: tests/test_teach.py, tests/test_yield.py)


@pytest.mark.parametrize("plant", ["pinocchio", "mujoco"])
@pytest.mark.parametrize("name", sorted(scenarios.SCENARIOS))
def test_short_scenarios_run_stable_within_limits(name, plant):
    res = scenarios.run_scenario(name, plant=plant, duration=SHORT[name], progress=False)
    m = res.metrics
    assert m["stable"], m
    assert m["non_finite_torques"] == 0 and m["torque_limit_violations"] == 0
    assert m["max_torque_ratio"] <= 1.0
    if name == "hold":
        assert m["push_displacement_m"] > 1e-3          # the push moved the arm ...
        assert m["drift_after_release_m_per_s"] < 1e-3  # ... and it stays where it was left
    else:
        assert m["max_joint_error_rad"] < 0.05, m
        bound = tracking_error_bound(name, res)
        assert m["max_joint_error_rad"] <= bound, (m["max_joint_error_rad"], bound)


def tracking_error_bound(name, res):
    """The scenario's joint-error bound [rad], from its definition and the reference it ran, not
    from the error it got.

    The controller's error dynamics per joint (control.core.arm_gains), quasi-static:
    λ K_ii e_i = Δτ_i, with K_ii = k M̂_ii(q_d) + c D̂_i the diagonal of K_v (λ = k = ω, c = 0.25,
    M̂, D̂ of the believed model: the scenario's perturbed one) and Δτ what the initial weights
    get wrong: the fraction p of every rigid-body torque RNEA(q_d, q̇_d, q̈_d) of the true robot,
    and, when the friction is unknown (p > 0: ``friction_init="zero"``), all of the plant's
    friction d_i |q̇_d,i| + f_i.  The sampled loop adds one period of reference motion,
    T·max|q̇_d| (the guidance and the controller see the state of the period's start)::

        bound = max_t max_i Δτ_i(t) / (ω K_ii(t)) + T max_t,i |q̇_d,i(t)|

    It is the error the initial weights would leave with no adaptation at all (no credit taken for
    the learning; the transient that the start of a run excites is not modelled): a quasi-static
    estimate, not a proof.  Measured on the short runs: 11-60 times below it, the wrist's unknown
    friction the largest term of the perturbed scenarios."""
    sc = scenarios.SCENARIOS[name]
    p, period = res.metrics["perturb"], 1e-3
    model = ym.load(sc.base).model
    believed = perturbed_model(model, p, res.metrics["seed"]) if p > 0 else model
    w = sc.bandwidth
    log = res.log
    ok = np.isfinite(log["q_d"]).all(axis=1)
    Q, V, A = log["q_d"][ok], log["dq_d"][ok], log["ddq_d"][ok]
    data, data_b = model.createData(), believed.createData()
    worst = 0.0
    for q, v, a in zip(Q, V, A, strict=True):
        K = w * np.diag(pin.crba(believed, data_b, q)) + 0.25 * believed.damping
        dtau = p * np.abs(pin.rnea(model, data, q, v, a))
        if p > 0:
            dtau += model.damping * np.abs(v) + model.friction
        worst = max(worst, float((dtau / (w * K)).max()))
    return worst + period * float(np.abs(V).max())


def test_tracking_error_bound_is_tight_enough_to_matter():
    """The bound of a scenario with the model known (circle20: p = 0, friction nominal) is one
    period of reference motion, far below the 0.05 rad every scenario once shared."""
    res = scenarios.run_scenario("circle20", duration=0.5, progress=False)
    b = tracking_error_bound("circle20", res)
    assert b == pytest.approx(1e-3 * np.abs(res.log["dq_d"]).max(), rel=1e-12) and b < 1e-3


def test_adaptation_beats_frozen_weights_on_frantic():
    kw = dict(duration=8.0, progress=False)
    adaptive = scenarios.run_scenario("frantic", controller="adaptive", **kw).metrics
    frozen = scenarios.run_scenario("frantic", controller="adaptive-frozen", **kw).metrics
    assert adaptive["final_joint_error_rad"] * 10 < frozen["final_joint_error_rad"]


@pytest.mark.parametrize("plant", ["pinocchio", "mujoco"])
def test_nominal_weights_track_the_small_circle_closely(plant):
    """circle20, weights at their ideal values (thesis Fig. 4-4): after two revolutions the
    joint error is ~1e-5 rad (the acceptance run, 15 s, ends below 1e-5 rad)."""
    m = scenarios.run_scenario("circle20", plant=plant, duration=10.0, progress=False).metrics
    assert m["final_joint_error_rad"] < 3e-5 and m["final_position_error_m"] < 3e-6, m


def test_lyapunov_function_follows_eq_58_without_friction_and_e_modification():
    """Thesis eqs. 52-58: with the exact regressor structure, no disturbance and κ = 0,
    V = ½ rᵀ M r + ½ W̃ᵀ Γ⁻¹ W̃ obeys V̇ = −rᵀ K_v r: V never rises and its total fall equals
    ∫ rᵀ K_v r dt (up to the sampling)."""
    robot = ym.load()
    model = robot.model
    plant = PinocchioPlant(robot, friction_scale=0.0)
    ctrl = AdaptiveController(model, init=perturbed_model(model, 0.3, seed=4), kappa=0.0,
                              projection=None, effort_limit=np.full(5, 1e3))  # no saturation
    w_true = np.concatenate([dy.parameter_vector(model), np.zeros(2 * model.nv)])
    ref = scenarios.frantic_reference(model)
    data = model.createData()
    V, dissipated = [], [0.0]

    def record(t, q, dq, tau):
        r = ctrl.info.r
        V.append(ctrl.lyapunov(q, r, dy.mass_matrix(model, data, q), w_true))
        dissipated.append(dissipated[-1] + 1e-3 * float(r @ ctrl.feedback_matrices(q)[1] @ r))

    simulate(plant, ctrl, ref, SimConfig(duration=3.0, progress=False), on_step=record)
    V = np.array(V)
    assert np.diff(V).max() <= 1e-8 * V[0]                 # never rises (sampling noise only)
    fall, predicted = V[0] - V[-1], dissipated[-2] - dissipated[0]
    assert fall > 0 and abs(fall - predicted) < 0.1 * predicted, (fall, predicted)


def test_simulate_tool_writes_the_closed_loop_result(tmp_path):
    assert main(["simulate", "frantic", "--duration", "1.0", "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "result.json").read_text())
    for key in ("scenario", "plant", "controller", "period_s", "duration_s", "stable",
                "final_joint_error_rad", "max_joint_error_rad", "final_position_error_m",
                "max_torque_ratio", "wall_time_s", "realtime_factor"):
        assert key in result, key
    log = np.load(tmp_path / "log.npz")
    assert log["q"].shape[1] == 5 and log["t"].size >= 999
    assert str(log["base"]) == "fixed"


def test_payload_and_disturbance_reach_the_plant():
    robot = ym.load()
    plant = PinocchioPlant(robot)
    q = ym.pose("capture_start", robot.model)
    plant.reset(q)
    g0 = pin.computeGeneralizedGravity(plant.true_model, plant.true_model.createData(), q)
    plant.add_payload(0.5)
    g1 = pin.computeGeneralizedGravity(plant.true_model, plant.true_model.createData(), q)
    assert np.abs(g1 - g0).max() > 0.1
