"""Fault injection (control.experiments.faults): simulate's sensor/actuator hooks do exactly what they say,
the sampled-loop norms agree with the continuous analysis, the a-priori criterion picks the
primary matrix's bandwidth from the delayed loop's margin, a short primary matrix run fresh here
(7 s, its bounds recomputed by the tool for that duration) keeps every row within its bound with
no non-finite or over-limit torque and counts the injected events exactly, every fault kind run
fresh on both plants (2.5 s or 7 s) has the outcome docs/results/faults.json documents, the noise bound is
not below the decoupled one computed here from the one-mode loop, and the summary and
docs/results/faults.md are what ``youbot faults`` renders from the committed docs/results/faults.json."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.apps.cli import main as youbot
from control.core.baselines import GravityCompensation
from control.core.gains import design_gains, sampled_error_matrix
from control.core.trajectories import JointSample
from control.experiments import faults as F
from control.experiments import scenarios
from control.sim.plants import PinocchioPlant
from control.sim.simulation import SimConfig, simulate
from youbot_model.conventions import TOOL_FRAME
from youbot_model.dynamics import symmetrised
from youbot_model.exceptions import OptionError

ROOT = Path(__file__).resolve().parents[1]
T = F.PERIOD


def _faults(argv):
    """The exit status of ``youbot faults ARGV`` (a usage error's too: argparse exits)."""
    try:
        return youbot(["faults", *argv])
    except SystemExit as exc:
        return int(exc.code or 0)


class Still:
    def __init__(self, q):
        self.q = q

    def sample(self, t):
        z = np.zeros_like(self.q)
        return JointSample(self.q.copy(), z, z.copy())


class Recorder:
    """Gravity compensation that records (dt, torque) of each call; each torque differs (+k·1e-3)."""

    def __init__(self, model):
        self.inner, self.calls, self.nv = GravityCompensation(model), [], model.nv
        self.effort_limit = self.inner.effort_limit

    def torque(self, q, dq, q_d, dq_d, ddq_d, dt):
        tau = self.inner.torque(q, dq, q_d, dq_d, ddq_d, dt) + 1e-3 * len(self.calls)
        self.calls.append((dt, tau.copy()))
        return tau


@pytest.fixture(scope="module")
def robot():
    return ym.load("fixed")


def _run(robot, **hooks):
    model = robot.model
    q0 = 0.5 * (model.lowerPositionLimit + model.upperPositionLimit)
    ctrl = Recorder(model)
    cfg = SimConfig(duration=12 * T, period=T, progress=False)
    res = simulate(PinocchioPlant(robot), ctrl, Still(q0), cfg, **hooks)
    return ctrl, res


def test_dropped_samples_hold_the_torque_and_carry_dt(robot):
    ctrl, res = _run(robot, sensor=F.DropEvery(3))
    K = len(res.log["t"])
    assert K == 12 and res.metrics["dropped_samples"] == K // 3
    dts = [dt for dt, _ in ctrl.calls]
    assert len(ctrl.calls) == K - K // 3
    # periods 2, 5, 8, 11 lost: calls at 0, 1, 3, 4, 6, 7, 9, 10; after a loss dt = 2T
    assert dts == pytest.approx([T, T, 2 * T, T, 2 * T, T, 2 * T, T], rel=1e-12)
    tau = res.log["tau"]
    for k in (2, 5, 8, 11):
        np.testing.assert_array_equal(tau[k], tau[k - 1])  # the previous command held


def test_actuator_delay_applies_the_previous_command(robot):
    ctrl, res = _run(robot, actuator=F.DelayOne())
    cmd = np.array([tau for _, tau in ctrl.calls])
    tau = res.log["tau"]
    np.testing.assert_array_equal(tau[0], cmd[0])
    np.testing.assert_array_equal(tau[1:], cmd[:-1])
    assert res.metrics["dropped_samples"] == 0


def test_first_sample_cannot_be_lost(robot):
    with pytest.raises(OptionError, match="first sample"):
        _run(robot, sensor=F.DropEvery(1))


def test_sampled_loop_matches_the_continuous_mode():
    L = F.sampled_loop(150.0, 150.0, T)
    assert L.g.sum() == pytest.approx(1 / 150.0**2, rel=1e-9)  # DC gain of ë + 2ωė + ω²e = d: 1/ω²
    # the free responses, by a plain simulation of the double integrator with the held feedback
    a, b = 300.0, 150.0**2
    for x0, peak in (((1.0, 0.0), L.peak_e), ((0.0, 1.0), L.peak_v)):
        e, v, worst = *x0, 0.0
        for _ in range(2000):
            worst = max(worst, abs(e))
            u = -b * e - a * v
            e, v = e + v * T + u * T * T / 2, v + u * T
        assert peak == pytest.approx(worst, rel=1e-9)
    assert L.peak_v < 1 / (math.e * 150.0)  # the samples miss the continuous peak t e^{-ωt} between them
    assert L.l1 >= L.g.sum() and L.spectral_radius < 1
    D = F.sampled_loop(150.0, 150.0, T, delay=1)
    assert 0.9 < D.spectral_radius < 1 and D.l1 > L.l1
    assert not math.isfinite(F.sampled_loop(150.0, 150.0, 3.5e-3, delay=1).l1)  # unstable: no bound


def test_corrupt_hook(robot):
    up = robot.model.upperPositionLimit
    hook = F.Corrupt({3: ("q", 1, ("beyond_upper", 1.0)), 4: ("dq", 2, 50.0)}, up)
    q, dq = np.zeros(5), np.zeros(5)
    assert hook(0, 0.0, q, dq)[0] is q
    assert hook(3, 0.0, q, dq)[0][1] == up[1] + 1.0 and q[1] == 0.0
    assert hook(4, 0.0, q, dq)[1][2] == 50.0


#: The fresh short matrix: the primary task on the Pinocchio plant, 7 s (the faults happen up to
#: t = 6.3 s), every row's bound recomputed by the tool for that run (e_ref of its own 7 s
#: fault-free run).
SHORT = 7.0
SHORT_FAULTS = ["none", "noise", "drop", "nan", "nan-raise", "limit", "push"]


@pytest.fixture(scope="module")
def matrix():
    rows = F.run_matrix(SHORT_FAULTS, ["pinocchio"], duration=SHORT, matrix="primary")
    return {r["fault"]: r for r in rows}


def test_short_primary_rows_pass_their_fresh_bounds(matrix):
    """The primary rows noise, drop, nan, limit and push, run here: each within the bound the tool
    derived for this run, its outcome the expected one, no non-finite torque, no torque or
    position over its limit, no torque clipped (the headroom) — the pass the README claims for the
    committed 10 s matrix, reproduced, not read back from docs/results/faults.json."""
    e_ref = matrix["none"]["max_joint_error_rad"]
    assert matrix["none"]["duration_s"] == pytest.approx(SHORT) and matrix["none"]["passed"]
    for name in ("noise", "drop", "nan", "limit", "push"):
        r = matrix[name]
        assert r["duration_s"] == pytest.approx(SHORT) and r["plant"] == "pinocchio", name
        assert r["e_ref"] == e_ref, name  # the bound is built on this run's own fault-free error
        assert r["bound"] is not None and math.isfinite(r["bound"]) and r["bound"] > e_ref, name
        assert r["measured"] <= r["bound"], (name, r["measured"], r["bound"])
        assert r["measured"] == r[r["measure"]], name  # the measure is the log's figure
        assert r["non_finite_torques"] == 0 and r["torque_limit_violations"] == 0, name
        assert r["position_limit_violations"] == 0 and r["max_limit_excursion_rad"] == 0.0, name
        assert r.get("safety_torque_clamp", 0) == 0, name
        assert r["outcome"] == r["expected"], name
        assert r["passed"] and not r["failures"], (name, r["failures"])


def test_short_matrix_no_bad_torque(matrix):
    for r in matrix.values():
        assert r["non_finite_torques"] == 0 and r["torque_limit_violations"] == 0, r["fault"]
        assert r["position_limit_violations"] == 0, r["fault"]


def test_short_matrix_counts_the_injected_events(matrix):
    drop = matrix["drop"]
    K = drop["periods"]
    assert K == round(7.0 / T)
    assert drop["dropped_samples"] == K // 10 and drop["safety_missed_cycle"] == K // 10 - (K % 10 == 0)
    assert drop["outcome"] == "stable" and drop["passed"], drop["failures"]
    nan = matrix["nan"]
    assert nan["safety_non_finite_sample"] == 2 and nan["safety_hold"] == 2 and nan["safety_resume"] == 2
    assert nan["safety_hold_time_s"] == pytest.approx(2 * 10 * T, rel=1e-9)  # 2 holds of M = 10 periods
    assert nan["outcome"] == "safe-hold" and nan["passed"], nan["failures"]
    raised = matrix["nan-raise"]
    assert raised["outcome"] == "raised" and raised["raised_t_s"] == pytest.approx(3.0)
    assert (raised["raised_kind"], raised["raised_joint"]) == ("non_finite_sample", 1)
    limit = matrix["limit"]  # one event per period whose reference the governor changed (from the log)
    assert limit["safety_reference_clamp"] == limit["governed_reference_samples"] > 0
    assert matrix["push"]["passed"], matrix["push"]["failures"]


#: The fault kinds the short matrix above does not run on the Pinocchio plant; with every fault
#: on MuJoCo they complete a fresh short run of the whole primary matrix on both plants.
REST_FAULTS = [n for n in F.FAULTS if n not in SHORT_FAULTS]
#: The faults that act from the start or at every period (noise, drop, delay, jitter, friction)
#: run 2.5 s; those injected later (payload, push at 5 s; limit ramp 3-7 s; nan, range at 3 s
#: and 6 s; nan-raise stops at 3 s) run SHORT.
EARLY = 2.5
EARLY_FAULTS = ["noise", "drop", "delay", "jitter", "friction"]


@pytest.fixture(scope="module")
def fresh_rows(matrix):
    """Every fault × plant of the primary matrix run fresh (the rows of the ``matrix`` fixture
    plus the rest on Pinocchio, all on MuJoCo), each row's bound derived by the tool for its own
    run (e_ref of the same plant's fault-free run of the same duration)."""
    crit = F.a_priori(F.get_matrix("primary"), 0, list(F.FAULTS))
    rows = {}
    for plant, names in (("pinocchio", REST_FAULTS), ("mujoco", list(F.FAULTS))):
        early = [n for n in names if n in EARLY_FAULTS]
        late = [n for n in names if n not in EARLY_FAULTS]
        for group, duration in ((early, EARLY), (late, SHORT)):
            for r in F.run_matrix(group, [plant], duration=duration, criterion=crit):
                rows[(plant, r["fault"])] = r | {"run_for_s": duration}
    for n, r in matrix.items():
        rows[("pinocchio", n)] = r | {"run_for_s": SHORT}
    return rows


@pytest.mark.parametrize("plant", list(F.PLANTS))
def test_every_fault_on_both_plants_run_fresh_has_its_documented_outcome(fresh_rows, doc, plant):
    """Each fault kind on each plant, run here (not read back from docs/results/faults.json): its
    outcome (stable / safe-hold / raised, from the log and the SafeController) is the one the
    fault expects and the one the committed 10 s primary matrix documents for that plant, the row
    passes its fresh bound and event counts, no torque is non-finite or over its limit, no joint
    beyond its position limit, and the SafeController clamped no torque (the headroom)."""
    documented = {(r["plant"], r["fault"]): r for r in _matrix_of(doc, "primary")["runs"]}
    assert set(F.FAULTS) <= {f for p, f in documented if p == plant}
    for name, fault in F.FAULTS.items():
        r, d = fresh_rows[(plant, name)], documented[(plant, name)]
        assert r["plant"] == plant, name
        assert name in EARLY_FAULTS or r["run_for_s"] == SHORT, name  # a late fault's run covers it
        if r["outcome"] != "raised":  # the logged time (jitter: the sampled periods end within 1 ms)
            assert r["duration_s"] == pytest.approx(r["run_for_s"], abs=2 * T), name
        assert r["outcome"] == fault.expect == d["outcome"], (name, r["outcome"], d["outcome"])
        assert r["passed"] == d["passed"] is True, (name, r["failures"])
        assert r["non_finite_torques"] == 0 and r["torque_limit_violations"] == 0, name
        assert r["position_limit_violations"] == 0, name
        if r["outcome"] != "raised":
            assert (r["measured"] <= r["bound"]) if fault.bound is not None else (r["bound"] is None), name
            assert r.get("safety_torque_clamp", 0) == 0, name
            for key, n in r["expected_events"].items():  # the injected events, counted exactly
                assert r.get(key, r.get(f"safety_{key}")) == n, (name, key)
        else:
            assert (r["raised_kind"], r["raised_joint"]) == ("non_finite_sample", 1), name
            assert r["raised_t_s"] == pytest.approx(3.0), name
    safe_hold = {n for n, f in F.FAULTS.items() if f.expect == "safe-hold"}
    assert safe_hold == {"nan", "range"}  # the two faults whose sample the SafeController refuses
    for name in safe_hold:
        assert fresh_rows[(plant, name)]["safety_hold"] == 2, name


def test_push_bound_is_the_static_deflection(matrix, robot):
    """The push's extra bound, recomputed here: ‖g‖₁ · max ‖M⁻¹ Jᵀ F‖∞ over the push window."""
    r = matrix["push"]
    model, data = robot.model, robot.model.createData()
    ref = scenarios.moderate_reference(model)
    F_w = np.array([0.0, 3.0, -4.0, 0.0, 0.0, 0.0])
    fid = model.getFrameId(TOOL_FRAME)
    worst = 0.0
    for t in np.arange(5.0, 5.3, 2 * T):
        q = ref.sample(float(t)).q
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        M = symmetrised(pin.crba(model, data, q))
        worst = max(worst, float(np.abs(np.linalg.solve(M, J.T @ F_w)).max()))
    w = r["bandwidth"]
    L = F.sampled_loop(w, w, T)
    assert r["bound"] == pytest.approx(r["e_ref"] + L.l1 * worst, rel=1e-3)


def test_delay_bandwidth_is_the_largest_with_margin_two():
    """ω of the primary matrix: the delayed loop keeps a gain margin ≥ 2 over the mode gains, the
    next grid point does not; at s = 1 the margin is design_gains(..., delay_steps=1)'s."""
    s_range = (0.5, 1.53)
    w = F.delay_bandwidth(T, s_range)
    assert F.delayed_margin(w, T, s_range) >= 2.0 > F.delayed_margin(w + 5.0, T, s_range)
    assert F.delayed_margin(w, T, (1.0, 1.0)) == pytest.approx(
        design_gains(w, 1.0, T, delay_steps=1).gain_margin, rel=1e-12)
    assert design_gains(150.0, 1.0, T, delay_steps=1).gain_margin < 1.2  # the stress matrix's ω


@pytest.fixture(scope="module")
def doc():
    return json.loads((ROOT / "docs" / "results" / "faults.json").read_text())


def _matrix_of(doc, name):
    return next(m for m in doc["matrices"] if m["name"] == name)


def test_docs_table_is_the_tools_rendering_of_docs(doc):
    """docs/results/faults.md is render_markdown of the committed faults.json, and
    docs/results/faults_summary.md (included by docs/safety.md) its render_summary, the short
    form: the primary matrix's whole table
    and notes, and one line per other matrix with its totals, its failed faults and the link to
    the full tables."""
    assert (ROOT / "docs" / "results" / "faults.md").read_text() == F.render_markdown(doc)
    assert [m["name"] for m in doc["matrices"]] == ["primary", "stress"]
    for m in doc["matrices"]:
        assert {(r["fault"], r["plant"]) for r in m["runs"]} == {(f, p) for f in F.FAULTS for p in F.PLANTS}
        assert sum(r["non_finite_torques"] + r["torque_limit_violations"] for r in m["runs"]) == 0
    summary = F.render_summary(doc, link="results/faults.md")
    primary, stress = _matrix_of(doc, "primary"), _matrix_of(doc, "stress")
    assert summary.startswith(f"**{primary['title']}**\n\nTask: {primary['reference']}; ")
    assert F.render_table(primary["runs"], reasons=False) in summary  # every primary row, its totals
    assert "Faults and bounds" not in summary  # the bounds' reasons are in the full tables only
    assert "Two bound derivations were corrected" in summary
    lines = [line for line in summary.splitlines() if line.startswith(f"**{stress['title']}**")]
    assert len(lines) == 1 and "([results/faults.md](results/faults.md)" in lines[0]
    n_fail = sum(not r["passed"] for r in stress["runs"])
    assert f"{len(stress['runs'])} runs, {n_fail} failed;" in lines[0] and "criterion not met" in lines[0]
    failed = [f for f in F.FAULTS if any(r["fault"] == f and not r["passed"] for r in stress["runs"])]
    named = lines[0].split(" Failed: ", 1)[1]  # each failed fault with the a-priori figure that predicted it
    assert failed and all(f"`{f}` (" in named for f in failed)
    assert F.render_summary(doc).count("([docs/faults.md](docs/faults.md)") == 1  # the default link
    # `youbot docs` writes the summary into docs/results/, and the safety page includes that file
    assert (ROOT / "docs" / "results" / "faults_summary.md").read_text() == summary
    page = (ROOT / "docs" / "safety.md").read_text()
    assert '\n--8<-- "docs/results/faults_summary.md"\n' in page
    commands = (ROOT / "README.md").read_text().split("## Commands", 1)[1]
    assert "`faults.py`" in commands and "`faults --out DIR`" in commands


def test_primary_criterion_is_met_and_recomputed(doc):
    """The committed criterion is what a_priori computes now, and it is met: demand ≤ 80 %,
    |q̇_d| ≤ 50 %, delayed-loop margin ≥ 2."""
    m = _matrix_of(doc, "primary")
    c = m["criterion"]
    assert c["passed"] and m["bandwidth_chosen"]
    assert max(f["demand_ratio"] for f in c["faults"].values()) <= F.DEMAND_FRACTION
    assert c["velocity_ratio"] <= F.VELOCITY_FRACTION and c["delay_margin"] >= F.DELAY_MARGIN
    now = F.a_priori(F.MATRICES["primary"], doc["seed"], ["payload", "friction"])
    assert now["bandwidth"] == c["bandwidth"]
    for name in ("payload", "friction"):
        ratio = c["faults"][name]["demand_ratio"]
        assert now["faults"][name]["demand_ratio"] == pytest.approx(ratio, rel=1e-9)
    stress = _matrix_of(doc, "stress")["criterion"]  # the saturating rows were predicted
    assert not stress["passed"]
    for name in ("payload", "friction", "limit"):
        assert stress["faults"][name]["demand_ratio"] > 1.0


def test_committed_rows_follow_from_their_numbers(doc):
    """docs/results/faults.json's verdicts are what its own numbers say (the rendering's input is not
    self-contradictory): a row passes only if its measure is within its bound, its outcome is the
    expected one and it has no violation, and the exit status --from-json gives is its verdict.
    Whether the rows pass is checked on fresh runs (test_short_primary_rows_pass_their_fresh_bounds)."""
    for m in doc["matrices"]:
        for r in m["runs"]:
            within = r["bound"] is None or (r["measured"] is not None and r["measured"] <= r["bound"])
            clean = not (r["non_finite_torques"] or r["torque_limit_violations"]
                         or r["position_limit_violations"])  # fmt: skip
            if r["passed"]:
                assert within and clean and r["outcome"] == r["expected"] and not r["failures"], r
            else:
                assert r["failures"], r
    primary = _matrix_of(doc, "primary")
    verdict = primary["criterion"]["passed"] and all(r["passed"] for r in primary["runs"])
    assert _faults(["--from-json", str(ROOT / "docs" / "results" / "faults.json")]) == (0 if verdict else 1)


def _one_mode(lam, k, period, sigma_q, sigma_dq):
    """The decoupled mode, computed here from control.core.gains.sampled_error_matrix (not from
    control.experiments.faults): the error's response g to a unit acceleration held over one period, and
    with the noise n = (n_q, n_q̇) entering as the feedback of the measurement error, u = b n_q
    + a n_q̇ (a = λ + k, b = λk), the stationary σ_e of x⁺ = A x + Γ u (discrete Lyapunov) and
    the ℓ1 gain b‖g‖₁ from a bounded n_q."""
    from scipy.linalg import solve_discrete_lyapunov

    A = sampled_error_matrix(lam, k, period)
    G = np.array([period**2 / 2, period])
    a, b = lam + k, lam * k
    x, g = G.copy(), [0.0]
    while abs(x).max() > 1e-14 * period**2 or len(g) < 10:
        g.append(x[0])
        x = A @ x
    g = np.array(g)
    X = solve_discrete_lyapunov(A, np.outer(G, G) * ((b * sigma_q) ** 2 + (a * sigma_dq) ** 2))
    return g, math.sqrt(X[0, 0]), b * np.abs(g).sum()


def test_noise_propagation_reduces_to_one_mode_with_a_correct_model(robot):
    """With believed = truth (P = I) the coupled loop is n copies of the decoupled mode: σ_e and
    the position-error ℓ1 gain on every joint are the one-mode values computed here (and σ_e =
    ‖g‖₂·√((λk σ_q)² + ((λ+k) σ_q̇)²), the closed form the tool's first derivation used).  The
    arm without viscous friction and no damping part of the feedback: the one mode is then exact."""
    model = robot.model.copy()
    model.damping[:] = 0.0
    Q = scenarios.moderate_reference(model).sample_many(np.arange(0.0, 1.0, T)).q
    sq, sdq, w = 2e-5, 1e-2, 65.0
    sig, l1, rho = F.noise_propagation(model, model, Q, w, w, T, sq, sdq, every=100)
    g, sigma1, l1_one = _one_mode(w, w, T, sq, sdq)
    assert sigma1 == pytest.approx(math.sqrt(g @ g) * math.hypot(w * w * sq, 2 * w * sdq), rel=1e-9)
    np.testing.assert_allclose(sig, sigma1, rtol=1e-6)
    np.testing.assert_allclose(l1, l1_one, rtol=1e-6)
    A = sampled_error_matrix(w, w, T)
    assert rho == pytest.approx(float(np.abs(np.linalg.eigvals(A)).max()), rel=1e-9)


def test_noise_propagation_with_friction_matches_a_simulated_sampled_loop(robot):
    """With the plant's viscous friction and the damping part of the feedback, the stationary σ_e
    of noise_propagation (a Lyapunov equation) against the sample standard deviation of the same
    linear loop simulated with random noise: A, B built independently here from scipy's expm."""
    import scipy.linalg

    model = robot.model
    q = scenarios.moderate_reference(model).sample(0.0).q
    Q = q[None, :]
    sq, sdq, w, g = 2e-5, 1e-2, 65.0, 0.25 * model.damping
    sig, _, rho = F.noise_propagation(model, model, Q, w, w, T, sq, sdq, every=1, damping_gain=g)
    n = model.nv
    M = ym.dynamics.mass_matrix(model, model.createData(), q)
    Minv = np.linalg.inv(M)
    C = np.zeros((3 * n, 3 * n))
    C[:n, n:2 * n], C[n:2 * n, n:2 * n], C[n:2 * n, 2 * n:] = np.eye(n), -Minv @ np.diag(model.damping), Minv
    E = scipy.linalg.expm(C * T)
    Ad, Bd = E[:2 * n, :2 * n], E[:2 * n, 2 * n:]
    Fb = np.hstack([w * w * M + w * np.diag(g), 2 * w * M + np.diag(g)])
    A = Ad - Bd @ Fb
    assert rho == pytest.approx(float(np.abs(np.linalg.eigvals(A)).max()), rel=1e-9)
    rng = np.random.default_rng(0)
    x, es = np.zeros(2 * n), []
    for k in range(60000):
        noise = np.r_[rng.normal(0, sq, n), rng.normal(0, sdq, n)]
        x = A @ x + Bd @ Fb @ noise
        if k > 2000:
            es.append(x[:n].copy())
    np.testing.assert_allclose(np.std(es, axis=0), sig, rtol=0.05)  # 58k correlated samples: ~2 %


def test_noise_bound_is_near_the_decoupled_one(matrix):
    """The fresh primary noise row: its bound (the coupled loop with P = M⁻¹M̂, the arm's viscous
    friction and the feedback's damping part) is close to the decoupled frictionless one computed
    here with the same noise — one encoder tick 2π/(4000·71) rad, the velocity noise √2σ/T of a
    two-sample difference, quantisation one tick — the same gains (the row's ω) and the same
    e_ref: e_ref + 5σ_e + λk‖g‖₁·Δ/2.  The coupling raises it, the friction lowers it (it damps
    the noise), so neither bounds the other; the coupled σ_e itself is checked against a
    simulation of the same loop in test_noise_propagation_with_friction_matches_a_simulated_sampled_loop."""
    r = matrix["noise"]
    tick = 2 * math.pi / (4000 * 71)
    assert F.MATRICES["primary"].noise == pytest.approx((tick, tick), rel=1e-12)
    w = r["bandwidth"]
    _, sigma1, l1_one = _one_mode(w, w, T, tick, math.sqrt(2) * tick / T)
    decoupled = r["e_ref"] + F.SIGMAS * sigma1 + l1_one * tick / 2
    assert decoupled / 1.5 < r["bound"] < decoupled * 1.5, (r["bound"], decoupled)
    assert "coupled sampled loop" in r["reason"] and "not bounded" in r["reason"]


def test_friction_bound_is_the_corrected_derivation(doc):
    """The friction bound charges the held wrist no Coulomb friction, so it is a bound that can
    fail (not 0.64 rad)."""
    rows = {(r["fault"], r["plant"]): r for r in _matrix_of(doc, "primary")["runs"]}
    for plant in F.PLANTS:
        friction = rows["friction", plant]
        assert "none on arm_joint_5" in friction["reason"]
        assert friction["bound"] < 0.1


@pytest.mark.parametrize("argv, text", [
    (["--fault", "bogus"], "invalid choice"),
    (["--matrix", "bogus"], "invalid choice"),
    (["--duration", "3"], "expected >= 7 s"),
    (["--duration", "-1"], "positive number"),
    (["--from-json", "/nonexistent/faults.json"], "No such file"),
    (["--seed", "-5"], "--seed: expected an integer >= 0, got '-5'"),
    (["--seed", "1.5"], "--seed: expected an integer >= 0"),
])  # fmt: skip
def test_tool_user_errors(argv, text, capsys):
    assert _faults(argv) == 2
    err = capsys.readouterr().err
    assert text in err and err.count("\n") == 1


def test_api_refuses_a_negative_seed():
    with pytest.raises(OptionError, match="seed: expected an integer >= 0, got -5"):
        F.run_fault("none", "pinocchio", seed=-5, bandwidth=50.0)
    with pytest.raises(OptionError, match="seed"):
        F.a_priori(F.MATRICES["primary"], seed=-1)


def _committed():
    return json.loads((ROOT / "docs" / "results" / "faults.json").read_text())


def _broken(name):
    doc = _committed()
    if name == "no criterion field":
        del doc["matrices"][0]["criterion"]["delay_margin"]
        return doc, "field 'matrices[0]': missing field 'delay_margin'"
    if name == "passed not a boolean":
        doc["matrices"][0]["runs"][2]["passed"] = "yes"
        return doc, "field 'matrices[0].runs[2].passed': expected true or false"
    raise AssertionError(name)


@pytest.mark.parametrize("content, says", [
    ("[1]", "expected a JSON object (a faults.json), got a JSON array"),
    ("{}", "field 'matrices': missing; expected the list of fault matrices"),
    ('{"matrices": {}}', "field 'matrices': expected the list of fault matrices"),
    ('{"matrices": [1]}', "field 'matrices[0]': expected a matrix"),
    ('{"matrices": [{"name": "primary"}]}', "field 'matrices[0].title': missing"),
    ("not json", "not JSON"),
    ("no criterion field", None),
    ("passed not a boolean", None),
])  # fmt: skip
def test_from_json_refuses_a_malformed_file_in_one_line(tmp_path, capsys, content, says):
    """A file that is not a faults.json: exit status 2, one line naming the file and the field."""
    if says is None:
        doc, says = _broken(content)
        content = json.dumps(doc)
    path = tmp_path / "faults.json"
    path.write_text(content)
    assert _faults(["--from-json", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"youbot faults: error: {path}: ") and says in err, err


@pytest.mark.parametrize("keep", [[], ["stress"]])
def test_from_json_without_a_checked_matrix_fails(tmp_path, capsys, keep):
    """Nothing checked is no pass: an empty matrices list, or only the (reported) stress matrix,
    exits 1 with one line saying so."""
    doc = _committed()
    doc["matrices"] = [m for m in doc["matrices"] if m["name"] in keep]
    path = tmp_path / "faults.json"
    path.write_text(json.dumps(doc))
    assert _faults(["--from-json", str(path)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nothing checked" in err and str(path) in err, err


def test_tool_script_seed_error_has_no_traceback():
    import subprocess
    import sys

    p = subprocess.run([sys.executable, str(ROOT / "tools" / "faults.py"), "--seed", "-5"],
                       capture_output=True, text=True, timeout=120)  # fmt: skip
    assert p.returncode == 2 and "Traceback" not in p.stderr
    want = "youbot faults: error: argument --seed: expected an integer >= 0, got '-5'"
    assert p.stderr.strip().splitlines() == [want]


def test_an_interrupted_faults_run_leaves_the_previous_outputs(tmp_path, monkeypatch):
    import logging

    import control.apps.faults as faults_app

    out = tmp_path / "faults"
    out.mkdir()
    old = {"faults.json": "{}\n", "faults.md": "old tables\n", "events.log": "old events\n"}
    for name, text in old.items():
        (out / name).write_text(text)

    def interrupted(*args, **kwargs):  # the first matrix logs a safety event, then Ctrl-C
        logging.getLogger("youbot.safety").info("t = 1.0 s: an event of the new run")
        raise KeyboardInterrupt

    monkeypatch.setattr(faults_app, "a_priori", interrupted)
    assert youbot(["faults", "--out", str(out), "--fault", "none"]) == 130  # interrupted: 128 + SIGINT
    assert {p.name: p.read_text() for p in out.iterdir()} == old  # never a new events.log beside an old json
    assert sorted(p.name for p in tmp_path.iterdir()) == ["faults"]  # no temporary left
