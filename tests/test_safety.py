"""The SafeController (control.core.safety): each bad input gives the documented, finite, in-limit
torque (hold = the believed model's gravity computed here with Pinocchio, clamp = the clipped
demand) or the specific exception; adaptation frozen; events counted with their times."""

from __future__ import annotations

import logging
import math

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.core.safety import KINDS, SafeController
from youbot_model.exceptions import NonFiniteError, OptionError, SafetyError, ShapeError, UnknownNameError
from youbot_model.perturb import perturbed_model

T = 2.5e-3


@pytest.fixture(scope="module")
def models():
    model = ym.load("fixed").model
    return model, perturbed_model(model, 0.5, 0)


def _adaptive(models):
    model, believed = models
    return AdaptiveController(model, init=believed, period=T)


def _state(model):
    q = 0.5 * (model.lowerPositionLimit + model.upperPositionLimit)
    return q, np.full(model.nv, 0.01), q + 1e-4, np.zeros(model.nv), np.zeros(model.nv)


def _gravity(model, q):
    return pin.computeGeneralizedGravity(model, model.createData(), q).copy()


class Scripted:
    """A controller returning the torques it is given, one per call, recording its calls."""

    def __init__(self, nv, torques, effort_limit=None):
        self.nv, self.torques, self.calls = nv, list(torques), []
        if effort_limit is not None:
            self.effort_limit = effort_limit

    def torque(self, q, dq, q_d, dq_d, ddq_d, dt):
        self.calls.append((q.copy(), dq.copy(), q_d.copy(), dq_d.copy(), ddq_d.copy(), dt))
        tau = self.torques.pop(0)
        if isinstance(tau, Exception):
            raise tau
        return np.array(tau, dtype=float)


def test_good_samples_pass_through_unchanged(models):
    model, believed = models
    safe, ref = SafeController(_adaptive(models), believed), _adaptive(models)
    q, dq, qd, dqd, ddqd = _state(model)
    for k in range(5):
        tau = safe.torque(q + 1e-5 * k, dq, qd, dqd, ddqd, T)
        np.testing.assert_array_equal(tau, ref.torque(q + 1e-5 * k, dq, qd, dqd, ddqd, T))
    np.testing.assert_array_equal(safe.weights_vector, ref.weights_vector)
    assert sum(safe.counts.values()) == 0 and not safe.events


@pytest.mark.parametrize("field, joint, value, kind", [
    ("q", 1, math.nan, "non_finite_sample"),
    ("dq", 2, math.inf, "non_finite_sample"),
    ("q", 3, "upper+0.2", "position_range"),
    ("q", 0, "lower-0.2", "position_range"),
    ("dq", 4, 100.0, "velocity_range"),
])  # fmt: skip
def test_bad_sample_holds_at_the_last_good_configuration(models, field, joint, value, kind):
    model, believed = models
    ctrl = _adaptive(models)
    safe = SafeController(ctrl, believed, recovery_samples=3)
    q, dq, qd, dqd, ddqd = _state(model)
    safe.torque(q, dq, qd, dqd, ddqd, T)
    w = ctrl.weights_vector.copy()
    bad_q, bad_dq = q.copy() + 0.02, dq.copy()
    if value == "upper+0.2":
        value = model.upperPositionLimit[joint] + 0.2
    elif value == "lower-0.2":
        value = model.lowerPositionLimit[joint] - 0.2
    (bad_q if field == "q" else bad_dq)[joint] = value
    tau = safe.torque(bad_q, bad_dq, qd, dqd, ddqd, T)
    g = _gravity(believed, q)  # the believed model's gravity at the last good sample
    np.testing.assert_allclose(tau, g, rtol=0, atol=1e-12)
    assert np.isfinite(tau).all() and np.all(np.abs(tau) <= model.effortLimit)
    np.testing.assert_array_equal(ctrl.weights_vector, w)  # adaptation frozen
    assert safe.holding and safe.counts[kind] == 1 and safe.counts["hold"] == 1
    ev = safe.events[0]
    assert (ev.kind, ev.joint, ev.t) == (kind, joint, T)  # the clock: 0 at the first call, + dt
    assert ev.value == value or (math.isnan(ev.value) and math.isnan(value))


def test_recovery_after_m_good_samples(models):
    model, believed = models
    ctrl, ref = _adaptive(models), _adaptive(models)
    safe = SafeController(ctrl, believed, recovery_samples=3)
    q, dq, qd, dqd, ddqd = _state(model)
    np.testing.assert_array_equal(safe.torque(q, dq, qd, dqd, ddqd, T), ref.torque(q, dq, qd, dqd, ddqd, T))
    safe.torque(np.full(model.nv, np.nan), dq, qd, dqd, ddqd, T)
    for k in (1, 2):  # good samples 1 and 2 of 3: still holding, at the newest good configuration
        qk = q + 1e-5 * k
        np.testing.assert_allclose(safe.torque(qk, dq, qd, dqd, ddqd, T), _gravity(believed, qk), atol=1e-12)
        assert safe.holding
    q3 = q + 3e-5  # the third: the inner controller resumes, with this call's dt
    np.testing.assert_array_equal(safe.torque(q3, dq, qd, dqd, ddqd, T), ref.torque(q3, dq, qd, dqd, ddqd, T))
    np.testing.assert_array_equal(ctrl.weights_vector, ref.weights_vector)
    assert not safe.holding and safe.counts["resume"] == 1
    assert safe.hold_time == pytest.approx(3 * T, abs=1e-15)
    assert safe.metrics()["safety_hold_time_s"] == pytest.approx(3 * T, abs=1e-15)
    assert [e.kind for e in safe.events] == ["non_finite_sample", "hold", "resume"]
    assert [e.t for e in safe.events] == pytest.approx([T, T, 4 * T])


def test_missed_cycle_clamp_hold_raise(models):
    model, believed = models
    q, dq, qd, dqd, ddqd = _state(model)
    ctrl, ref = _adaptive(models), _adaptive(models)
    safe = SafeController(ctrl, believed)  # on_missed="clamp", budget 1.5
    safe.torque(q, dq, qd, dqd, ddqd, T)
    ref.torque(q, dq, qd, dqd, ddqd, T)
    tau = safe.torque(q, dq, qd, dqd, ddqd, 2 * T)  # one lost period
    np.testing.assert_array_equal(tau, ref.torque(q, dq, qd, dqd, ddqd, 1.5 * T))  # dt clamped to the budget
    np.testing.assert_array_equal(ctrl.weights_vector, ref.weights_vector)
    assert safe.metrics()["safety_watchdog"] == 1 and safe.events[0].value == 2 * T
    assert safe.events[0].t == pytest.approx(2 * T)  # 0, then + 2T
    safe.torque(q, dq, qd, dqd, ddqd, 1.4 * T)  # within the budget (jitter): no event
    assert safe.counts["missed_cycle"] == 1

    hold = SafeController(_adaptive(models), believed, on_missed="hold")
    hold.torque(q, dq, qd, dqd, ddqd, T)
    np.testing.assert_allclose(hold.torque(q, dq, qd, dqd, ddqd, 3 * T), _gravity(believed, q), atol=1e-12)
    assert hold.holding and hold.counts["missed_cycle"] == 1

    strict = SafeController(_adaptive(models), believed, on_missed="raise")
    strict.torque(q, dq, qd, dqd, ddqd, T)
    with pytest.raises(SafetyError) as exc:
        strict.torque(q, dq, qd, dqd, ddqd, 2 * T)
    assert exc.value.event.kind == "missed_cycle" and exc.value.event.value == 2 * T


def test_over_limit_demand_is_clipped_and_counted(models):
    model, believed = models
    lim = model.effortLimit
    demand = np.array([3.0, -3.0, 0.5, 2.0, -1.5]) * lim
    inner = Scripted(model.nv, [demand])
    safe = SafeController(inner, believed, period=T)
    q, dq, qd, dqd, ddqd = _state(model)
    tau = safe.torque(q, dq, qd, dqd, ddqd, T)
    np.testing.assert_array_equal(tau, np.clip(demand, -lim, lim))
    assert safe.counts["torque_clamp"] == 1 and safe.events[0].joint == 0 and safe.events[0].value == 3.0


def test_adaptive_saturation_is_counted(models):
    model, believed = models
    safe = SafeController(_adaptive(models), believed)
    q, dq, _, dqd, ddqd = _state(model)
    tau = safe.torque(q, dq, q + 0.5, dqd, ddqd, T)  # 0.5 rad of error: the demand saturates
    assert np.all(np.abs(tau) <= model.effortLimit) and safe.counts["torque_clamp"] == 1
    assert safe.events[0].value > 1.0  # the demand / limit ratio


def test_rate_limit(models):
    model, believed = models
    rate = 100.0  # N·m/s: 0.25 N·m per 2.5 ms
    a, b = np.full(model.nv, 0.5), np.full(model.nv, -0.5)
    safe = SafeController(Scripted(model.nv, [a, b, b, b, b], model.effortLimit), believed, period=T,
                          torque_rate_limit=rate)  # fmt: skip
    q, dq, qd, dqd, ddqd = _state(model)
    out = [safe.torque(q, dq, qd, dqd, ddqd, T) for _ in range(5)]
    expected = [0.5, 0.25, 0.0, -0.25, -0.5]
    for tau, x in zip(out, expected, strict=True):
        np.testing.assert_allclose(tau, x, atol=1e-12)
    assert safe.counts["rate_limit"] == 3
    assert safe.events[0].value == pytest.approx(-1.0 / T)  # the slew asked for [N·m/s]


def test_non_finite_torque_and_controller_error_hold(models):
    model, believed = models
    q, dq, qd, dqd, ddqd = _state(model)
    nan = np.full(model.nv, np.nan)
    script = [np.zeros(model.nv), nan, NonFiniteError("weights corrupt")]
    inner = Scripted(model.nv, script, model.effortLimit)
    safe = SafeController(inner, believed, period=T, recovery_samples=1)  # resume at the next good sample
    safe.torque(q, dq, qd, dqd, ddqd, T)
    for kind in ("non_finite_torque", "controller_error"):
        tau = safe.torque(q, dq, qd, dqd, ddqd, T)
        np.testing.assert_allclose(tau, _gravity(believed, q), atol=1e-12)
        assert safe.counts[kind] == 1
    assert safe.counts["hold"] == 2 and safe.counts["resume"] == 1 and len(inner.calls) == 3
    strict = SafeController(Scripted(model.nv, [np.zeros(model.nv), nan]), believed, period=T, policy="raise")
    strict.torque(q, dq, qd, dqd, ddqd, T)  # a good step first: there is a configuration to hold
    with pytest.raises(SafetyError) as exc:
        strict.torque(q, dq, qd, dqd, ddqd, T)
    assert exc.value.event.kind == "non_finite_torque"


def test_raise_policy_and_bad_first_sample(models):
    model, believed = models
    q, dq, qd, dqd, ddqd = _state(model)
    ctrl = _adaptive(models)
    safe = SafeController(ctrl, believed, policy="raise")
    safe.torque(q, dq, qd, dqd, ddqd, T)
    w = ctrl.weights_vector.copy()
    bad = q.copy()
    bad[2] = np.nan
    with pytest.raises(SafetyError) as exc:
        safe.torque(bad, dq, qd, dqd, ddqd, T)
    ev = exc.value.event
    assert (ev.kind, ev.joint, ev.t) == ("non_finite_sample", 2, T) and "joint 2" in str(exc.value)
    np.testing.assert_array_equal(ctrl.weights_vector, w)
    first = SafeController(_adaptive(models), believed)  # no good configuration to hold yet
    with pytest.raises(SafetyError, match="non_finite_sample"):
        first.torque(bad, dq, qd, dqd, ddqd, T)


def test_reference_kept_inside_the_limits(models):
    model, believed = models
    q, dq, qd, dqd, ddqd = _state(model)
    inner = Scripted(model.nv, [np.zeros(model.nv)] * 2, model.effortLimit)
    safe = SafeController(inner, believed, period=T, reference_margin=0.05)
    qd = qd.copy()
    qd[1] = model.upperPositionLimit[1] + 0.3
    dqd, ddqd = np.ones(model.nv), np.ones(model.nv)
    safe.torque(q, dq, qd, dqd, ddqd, T)
    _, _, got_qd, got_dqd, got_ddqd, _ = inner.calls[0]
    assert got_qd[1] == model.upperPositionLimit[1] - 0.05
    np.testing.assert_array_equal(np.delete(got_qd, 1), np.delete(qd, 1))
    assert got_dqd[1] == got_ddqd[1] == 0.0 and got_dqd[0] == got_ddqd[0] == 1.0
    assert safe.counts["reference_clamp"] == 1 and safe.events[0].joint == 1
    qd[1] = np.nan
    tau = safe.torque(q, dq, qd, dqd, ddqd, T)
    np.testing.assert_allclose(tau, _gravity(believed, q), atol=1e-12)
    assert safe.counts["non_finite_reference"] == 1 and len(inner.calls) == 1


def test_events_are_logged_with_their_time(models, caplog):
    model, believed = models
    safe = SafeController(_adaptive(models), believed)
    q, dq, qd, dqd, ddqd = _state(model)
    safe.torque(q, dq, qd, dqd, ddqd, T, t=10.0)
    with caplog.at_level(logging.INFO, logger="youbot.safety"):
        safe.torque(np.full(model.nv, np.nan), dq, qd, dqd, ddqd, T, t=10.0025)
    msgs = [r.getMessage() for r in caplog.records if r.name == "youbot.safety"]
    assert msgs[0].startswith("t=10.002500 s non_finite_sample joint=0")
    assert any("hold" in m for m in msgs) and caplog.records[0].levelno == logging.WARNING
    m = safe.metrics()
    assert set(f"safety_{k}" for k in KINDS) <= set(m) and m["safety_events"] == 2


def test_options_are_checked(models):
    model, believed = models
    ctrl = _adaptive(models)
    with pytest.raises(UnknownNameError, match="policy"):
        SafeController(ctrl, believed, policy="ignore")
    with pytest.raises(UnknownNameError, match="on_missed"):
        SafeController(ctrl, believed, on_missed="skip")
    for kw, text in [({"missed_budget": 1.0}, "1.0"), ({"position_margin": -0.1}, "-0.1"),
                     ({"reference_margin": 3.0}, "3.0"), ({"recovery_samples": 0}, "0"),
                     ({"velocity_bound": -1.0}, "-1"), ({"torque_rate_limit": 0.0}, "0"),
                     ({"missed_budget": 100.0}, "100")]:  # fmt: skip
        with pytest.raises(OptionError, match=text):
            SafeController(ctrl, believed, **kw)
    with pytest.raises(ShapeError):
        SafeController(ctrl, believed, velocity_bound=[1.0, 2.0])
    with pytest.raises(OptionError, match="period"):
        SafeController(Scripted(model.nv, []), believed)
    with pytest.raises(ShapeError):
        SafeController(ctrl, ym.load("yaw").model)
    safe = SafeController(ctrl, believed)
    q, dq, qd, dqd, ddqd = _state(model)
    with pytest.raises(ShapeError):
        safe.torque(q[:3], dq, qd, dqd, ddqd, T)
    with pytest.raises(OptionError, match="dt"):
        safe.torque(q, dq, qd, dqd, ddqd, -T)


def test_reference_governor_brakes_to_rest_at_the_bound(models):
    """A reference running at 1 rad/s into the upper limit: from the call whose stopping point
    passes the bound, q̇_d falls by a·dt per call, q̈_d = −a, and q_d comes to rest at the bound;
    released once the given reference is back behind the governed one."""
    model, believed = models
    n, a, j = model.nv, 4.0, 1
    inner = Scripted(n, [np.zeros(n)] * 400, model.effortLimit)
    safe = SafeController(inner, believed, period=T, reference_margin=0.05, reference_deceleration=a)
    bound = model.upperPositionLimit[j] - 0.05
    q, dq, _, _, _ = _state(model)
    start = bound - 0.3  # stopping distance at 1 rad/s: 1/(2a) = 0.125 rad
    out = []
    for k in range(300):
        qd = q.copy()
        qd[j] = start + k * T if k < 250 else bound - 1.0  # then jumps back well inside
        dqd = np.zeros(n)
        dqd[j] = 1.0 if k < 250 else 0.0
        safe.torque(q, dq, qd, dqd, np.zeros(n), T)
        out.append((qd[j], *(x[j] for x in inner.calls[-1][2:5])))
    out = np.array(out)
    k0 = int(np.argmax(out[:, 1] != out[:, 0]))  # the first call whose position is governed
    braking = out[k0 - 1:, :]
    stop = out[:, 1] + 1.0 / (2 * a)  # the stopping point of the given motion
    assert stop[k0 - 1] > bound - 1e-9 and stop[k0 - 2] <= bound + 1e-9
    v = braking[:, 2]
    moving = v > 0
    np.testing.assert_allclose(np.diff(v)[moving[1:]], -a * T, atol=1e-12)  # v falls by a·dt
    assert np.all(braking[moving, 3] == -a)
    assert out[:, 1].max() <= bound and out[249, 1] == bound and out[249, 2] == 0.0
    assert out[-1, 1] == bound - 1.0  # released: the given reference again
    assert safe.counts["reference_clamp"] == 250 - (k0 - 1)


def test_a_cartesian_loop_holds_on_a_nan_sample_the_guidance_never_sees():
    """circle90 (Cartesian, thesis ch. 4) with a NaN encoder reading at two periods: the
    guidance would raise on it; through guided_targets the SafeController holds and resumes,
    the run completes, every torque finite and within the limits."""
    from control.core.guidance import JacobianGuidance
    from control.experiments import scenarios
    from control.experiments.faults import Corrupt
    from control.sim.plants import make_plant
    from control.sim.simulation import SimConfig, simulate

    sc = scenarios.get("circle90")
    robot = ym.load(sc.base)
    setup = sc.build(robot)
    model = robot.model
    believed = perturbed_model(model, 0.5, 0)
    cfg = SimConfig(duration=1.0, period=1e-3)
    hook = Corrupt({300: ("q", 1, math.nan), 600: ("dq", 2, math.inf)}, model.upperPositionLimit)

    def run(controller):
        return simulate(make_plant("pinocchio", robot), controller, setup.reference, cfg,
                        guidance=JacobianGuidance(model, scenarios.TOOL), q0=setup.q0, dq0=setup.dq0,
                        sensor=hook)  # fmt: skip

    with pytest.raises(NonFiniteError):  # without the safety layer the guidance refuses the sample
        run(AdaptiveController(model, init=believed, period=1e-3))
    safe = SafeController(AdaptiveController(model, init=believed, period=1e-3), believed)
    res = run(safe)
    tau, lim = res.log["tau"], model.effortLimit
    assert res.metrics["stable"] and np.isfinite(tau).all() and np.all(np.abs(tau) <= lim)
    assert safe.counts["non_finite_sample"] == 2 and safe.counts["hold"] == 2 and safe.counts["resume"] == 2
    assert safe.counts["guidance_error"] == 0
    assert [round(e.t / 1e-3) for e in safe.events if e.kind == "non_finite_sample"] == [300, 600]
    assert res.metrics["final_joint_error_rad"] < 0.01


def test_a_guidance_error_is_an_event_and_holds(models):
    """A non-finite Cartesian sample makes the guidance raise: guided_targets hands the error
    to the next torque() call, which counts ``guidance_error`` at that call's time and holds."""
    from control.core.guidance import JacobianGuidance
    from control.core.trajectories import CartesianSample

    model, believed = models
    safe = SafeController(_adaptive(models), believed)
    q, dq, *_ = _state(model)
    z3 = np.zeros(3)
    bad = CartesianSample(np.full(3, np.nan), np.eye(3), z3, z3, z3, z3)
    good = q + 0.0
    safe.torque(good, dq, good, np.zeros(model.nv), np.zeros(model.nv), T, t=0.0)
    q_d, dq_d, ddq_d, _ = safe.guided_targets(JacobianGuidance(model), q, dq, bad)
    np.testing.assert_array_equal(q_d, q)
    tau = safe.torque(q, dq, q_d, dq_d, ddq_d, T, t=T)
    np.testing.assert_allclose(tau, _gravity(believed, q), rtol=0, atol=1e-12)
    ev = [e for e in safe.events if e.kind == "guidance_error"]
    assert len(ev) == 1 and ev[0].t == T and "NonFiniteError" in ev[0].detail and safe.holding
    strict = SafeController(_adaptive(models), believed, policy="raise")
    strict.torque(good, dq, good, np.zeros(model.nv), np.zeros(model.nv), T, t=0.0)
    strict.guided_targets(JacobianGuidance(model), q, dq, bad)
    with pytest.raises(SafetyError, match="guidance_error"):
        strict.torque(q, dq, q, np.zeros(model.nv), np.zeros(model.nv), T, t=T)


def test_the_torque_never_exceeds_the_models_effort_limit_whatever_the_inner_limits(models):
    """The hardware limit (the believed model's effortLimit) caps an inner controller's own,
    larger, effort_limit and an explicit one; an infinite limit is refused."""
    model, believed = models
    q, dq, q_d, dq_d, ddq_d = _state(model)
    big = Scripted(model.nv, [np.full(model.nv, 1e6)] * 2, effort_limit=np.full(model.nv, 1e9))
    tau = SafeController(big, believed, period=T).torque(q, dq, q_d, dq_d, ddq_d, T)
    np.testing.assert_array_equal(np.abs(tau), believed.effortLimit)
    explicit = SafeController(Scripted(model.nv, [np.full(model.nv, 1e6)]), believed, period=T,
                              effort_limit=np.full(model.nv, 50.0))  # fmt: skip
    np.testing.assert_array_equal(np.abs(explicit.torque(q, dq, q_d, dq_d, ddq_d, T)), believed.effortLimit)
    for bad in (np.inf, np.nan, -1.0, "x"):
        with pytest.raises(OptionError, match="effort_limit"):
            SafeController(Scripted(model.nv, []), believed, period=T, effort_limit=bad)


def test_a_believed_model_with_a_nan_mass_is_refused(models):
    from youbot_model.exceptions import ParameterError

    model, believed = models
    broken = believed.copy()
    inertia = broken.inertias[2]
    broken.inertias[2] = pin.Inertia(float("nan"), inertia.lever, inertia.inertia)
    with pytest.raises(ParameterError, match="nan"):
        SafeController(Scripted(model.nv, []), broken, period=T)


def test_bad_call_arguments_raise_the_documented_errors(models):
    model, believed = models
    q, dq, q_d, dq_d, ddq_d = _state(model)
    safe = SafeController(Scripted(model.nv, [np.zeros(model.nv)] * 3), believed, period=T)
    with pytest.raises(ShapeError, match="'abc'"):
        safe.torque("abc", dq, q_d, dq_d, ddq_d, T)
    for t in (float("nan"), "x"):
        with pytest.raises(OptionError, match="t: expected"):
            safe.torque(q, dq, q_d, dq_d, ddq_d, T, t=t)
    for name, value in (("velocity_bound", np.inf), ("torque_rate_limit", np.inf), ("max_events", True),
                        ("recovery_samples", 2.5), ("missed_budget", True)):  # fmt: skip
        with pytest.raises(OptionError, match=name):
            SafeController(Scripted(model.nv, []), believed, period=T, **{name: value})
    ok = SafeController(Scripted(model.nv, []), believed, period=T, recovery_samples=np.int64(3),
                        missed_budget=np.float64(2.0))  # fmt: skip
    assert ok.recovery_samples == 3 and ok.missed_budget == 2.0


class _OwnError(Exception):
    """An exception type of the inner controller's own."""


@pytest.mark.parametrize("error", [RuntimeError("pinocchio: bad alloc"), KeyError("gravity"),
                                   IndexError("index 9 is out of bounds"),
                                   AttributeError("'NoneType' object has no attribute 'tau'"),
                                   MemoryError("out of memory"), OSError(5, "Input/output error"),
                                   _OwnError("its own"), np.linalg.LinAlgError("singular"),
                                   FloatingPointError("overflow"), ZeroDivisionError("0")])  # fmt: skip
def test_any_exception_of_the_inner_controller_holds_or_is_a_safety_error(models, error):
    """Whatever the inner controller raises (an ``Exception``) is the event ``controller_error``
    (type and message named) and the hold torque, the believed model's gravity; under
    ``policy="raise"`` a SafetyError of that event, never the raw exception."""
    model, believed = models
    q, dq, q_d, dq_d, ddq_d = _state(model)
    safe = SafeController(Scripted(model.nv, [np.zeros(model.nv), error]), believed, period=T)
    safe.torque(q, dq, q_d, dq_d, ddq_d, T)
    tau = safe.torque(q, dq, q_d, dq_d, ddq_d, T)
    np.testing.assert_allclose(tau, _gravity(believed, q), rtol=0, atol=1e-12)
    assert safe.counts["controller_error"] == 1 and safe.holding
    ev = safe.events[-2]
    assert ev.kind == "controller_error" and ev.detail == f"{type(error).__name__}: {error}"
    strict = SafeController(Scripted(model.nv, [np.zeros(model.nv), error]), believed, period=T,
                            policy="raise")  # fmt: skip
    strict.torque(q, dq, q_d, dq_d, ddq_d, T)
    with pytest.raises(SafetyError, match=f"controller_error .*{type(error).__name__}") as info:
        strict.torque(q, dq, q_d, dq_d, ddq_d, T)
    assert info.value.event.kind == "controller_error" and info.value.__context__ is error  # for debugging


@pytest.mark.parametrize("stop", [KeyboardInterrupt(), SystemExit(3)])
def test_a_request_to_stop_passes_through(models, stop):
    """KeyboardInterrupt and SystemExit are not faults of the controller: they pass unchanged."""
    model, believed = models
    q, dq, q_d, dq_d, ddq_d = _state(model)
    class Stopping(Scripted):
        def torque(self, *args):
            tau = super().torque(*args)
            if self.torques == [stop]:
                raise stop
            return tau

    safe = SafeController(Stopping(model.nv, [np.zeros(model.nv), np.zeros(model.nv), stop]), believed,
                          period=T)  # fmt: skip
    safe.torque(q, dq, q_d, dq_d, ddq_d, T)
    with pytest.raises(type(stop)):
        safe.torque(q, dq, q_d, dq_d, ddq_d, T)
    assert safe.counts["controller_error"] == 0


def test_an_info_that_raises_holds(models):
    """Reading the inner controller's ``info`` (its saturation) is part of its call: an
    exception there holds too."""
    model, believed = models
    q, dq, q_d, dq_d, ddq_d = _state(model)

    class BrokenInfo(Scripted):
        @property
        def info(self):
            raise RuntimeError("the kernel's rows are gone")

    safe = SafeController(BrokenInfo(model.nv, [np.zeros(model.nv)] * 2), believed, period=T)
    tau = safe.torque(q, dq, q_d, dq_d, ddq_d, T)  # a good first sample: the hold has its configuration
    np.testing.assert_allclose(tau, _gravity(believed, q), rtol=0, atol=1e-12)
    assert safe.counts["controller_error"] == 1 and safe.holding
    assert safe.events[0].detail == "RuntimeError: the kernel's rows are gone"


def test_the_returned_torque_is_the_callers_own_array(models):
    """Scaling the returned torque in place (``tau *= 2``) changes neither the next call (the rate
    limit's previous torque) nor ``info.tau``: the next torques equal those of an untouched twin."""
    model, believed = models
    q, dq, q_d, dq_d, ddq_d = _state(model)
    demand = [0.9 * believed.effortLimit] * 3
    opts = dict(period=T, torque_rate_limit=10.0, policy="hold")
    scaled, twin = (SafeController(Scripted(model.nv, demand), believed, **opts) for _ in range(2))
    for _ in range(3):
        tau, ref = scaled.torque(q, dq, q_d, dq_d, ddq_d, T), twin.torque(q, dq, q_d, dq_d, ddq_d, T)
        np.testing.assert_array_equal(tau, ref)
        tau *= 2.0  # the caller's business
    assert scaled.counts == twin.counts and scaled.counts["rate_limit"] == 0 and not scaled.holding
    hold = SafeController(Scripted(model.nv, []), believed, period=T, torque_rate_limit=1e4)
    first = hold.torque(q, dq, q_d, dq_d, ddq_d, T)  # the hold torque (no scripted torque: IndexError)
    first *= 0.0
    g = _gravity(believed, q)
    np.testing.assert_allclose(hold.info.tau, g, rtol=0, atol=1e-12)
    second = hold.torque(q, dq, q_d, dq_d, ddq_d, T)
    assert second is not first and hold.counts["rate_limit"] == 0
    np.testing.assert_allclose(second, g, rtol=0, atol=1e-12)


def test_a_believed_model_of_another_robot_is_refused():
    """A UR5 (6 joints) as the believed model of the youBot with its base yaw (6 joints) would make
    the hold torque the UR5's gravity (at q = 0: [0, -59.2, -15.7, 0, 0, 0] N·m against the arm's
    [0, 0, 2.1, -2.1, 0.5, 0]): refused at construction, the first difference named; a youBot
    with one joint moved by 1 mm too.  The same arm with other inertias (perturbed_model), as a
    Model or a RobotWrapper, and on a planar base, is accepted."""
    robot, ur5 = ym.load("yaw"), ym.load_robot("ur5")
    truth = robot.model
    g_ur5 = _gravity(ur5.model, pin.neutral(ur5.model))
    assert ur5.model.nv == truth.nv and np.abs(g_ur5 - _gravity(truth, pin.neutral(truth))).max() > 5.0
    inner = AdaptiveController(truth, period=T)
    with pytest.raises(ym.RobotMismatchError, match="model: describes another robot than the model of the "
                                                    "AdaptiveController: joint 0: name 'base_yaw' vs "
                                                    "'shoulder_pan_joint'"):  # fmt: skip
        SafeController(inner, ur5)
    moved = truth.copy()
    M = moved.jointPlacements[4].copy()
    M.translation = M.translation + np.array([0.0, 0.0, 1e-3])
    moved.jointPlacements[4] = M
    with pytest.raises(ym.RobotMismatchError, match=r"joint 3 \('arm_joint_3'\): placement translation "
                                                    r"\[0\. +0\. +0\.155\] m vs \[0\. +0\. +0\.156\] m"):
        SafeController(inner, moved)
    believed = perturbed_model(truth, 0.5, 0)
    for b in (believed, pin.RobotWrapper(believed), robot):
        assert SafeController(inner, b).nv == truth.nv
    arm = ym.load().model
    planar = ym.with_planar_base(arm)
    on_base = ym.with_planar_base(perturbed_model(arm, 0.5, 1))
    assert SafeController(AdaptiveController(planar, period=T), on_base).nv == planar.nv


def test_any_exception_of_the_guidance_is_a_guidance_error(models):
    """guided_targets: whatever the guidance raises (here the RuntimeError of a binding) is handed
    to the next torque() call as ``guidance_error`` and holds, never raised raw."""
    model, believed = models
    q, dq, *_ = _state(model)

    class Broken:
        def update(self, q, dq, sample):
            raise RuntimeError("hpp-fcl: bad geometry")

    safe = SafeController(_adaptive(models), believed)
    z = np.zeros(model.nv)
    safe.torque(q, dq, q, z, z, T, t=0.0)
    q_d, dq_d, ddq_d, status = safe.guided_targets(Broken(), q, dq, None)
    np.testing.assert_array_equal(q_d, q)
    assert status == 0 and not dq_d.any() and not ddq_d.any()
    tau = safe.torque(q, dq, q_d, dq_d, ddq_d, T, t=T)
    np.testing.assert_allclose(tau, _gravity(believed, q), rtol=0, atol=1e-12)
    ev = [e for e in safe.events if e.kind == "guidance_error"]
    assert len(ev) == 1 and ev[0].detail == "RuntimeError: hpp-fcl: bad geometry" and safe.holding


def test_an_exception_whose_message_cannot_be_formatted_holds(models):
    """Even an exception whose ``str`` raises is a ``controller_error`` (its type named), not an
    escape from the safety layer."""
    model, believed = models
    q, dq, q_d, dq_d, ddq_d = _state(model)

    class Unprintable(Exception):
        def __str__(self):
            raise ValueError("no message")

    safe = SafeController(Scripted(model.nv, [np.zeros(model.nv), Unprintable()]), believed, period=T)
    safe.torque(q, dq, q_d, dq_d, ddq_d, T)
    tau = safe.torque(q, dq, q_d, dq_d, ddq_d, T)
    np.testing.assert_allclose(tau, _gravity(believed, q), rtol=0, atol=1e-12)
    assert safe.counts["controller_error"] == 1 and safe.events[-2].detail.startswith("Unprintable: ")
