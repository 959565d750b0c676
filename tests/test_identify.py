"""youbot_model.identify and ``youbot identify``: base parameters, friction, the physically
consistent fit, write-back, and the acceptance experiment of the identification deliverable.

The data are inverse dynamics of a "true" robot (every body's mass, lever and inertia and every
joint's friction off nominal by up to ±50 %) along the ``frantic`` excitation, with Gaussian
torque noise of 1 % of each joint's effort limit; seed 0 of the excitation identifies, seed 1 is
the held-out run.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

import youbot_model as ym
from control.apps.cli import main
from control.experiments.scenarios import frantic_reference
from youbot_model import dynamics
from youbot_model import identify as idf
from youbot_model.exceptions import LogError, OptionError, ParameterError
from youbot_model.validate import validate_model

ROOT = Path(__file__).resolve().parents[1]
DURATION = 30.0  # [s] per run (three periods of the excitation)


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    """URDFs expanded from written parameter files go to a temporary cache, not ~/.cache."""
    monkeypatch.setenv("YOUBOT_CACHE", str(tmp_path_factory.getbasetemp() / "urdf-cache"))


@pytest.fixture(scope="module")
def model() -> pin.Model:
    return ym.load("fixed").model


@pytest.fixture(scope="module")
def base(model) -> dynamics.BaseParameters:
    return dynamics.base_parameters(model)


@pytest.fixture(scope="module")
def true_robot(model) -> pin.Model:
    return idf.perturbed_robot(model, 0.5, seed=3)


@pytest.fixture(scope="module")
def logs(model, true_robot) -> dict[str, dict]:
    """train / holdout (1 % noise) and their noise-free twins."""
    out = {}
    for name, ref_seed, noise_seed in (("train", 0, 13), ("holdout", 1, 23)):
        ref = frantic_reference(model, seed=ref_seed)
        out[name] = idf.synthetic_log(true_robot, ref, DURATION, noise=0.01, seed=noise_seed)
        out[name + "_clean"] = idf.synthetic_log(true_robot, ref, DURATION, noise=0.0)
    return out


@pytest.fixture(scope="module")
def result(logs, model, base) -> idf.IdentificationResult:
    """The acceptance identification; ``physical=True``: valid noisy data must not be refused."""
    return idf.identify(logs["train"], model, base=base, physical=True)


def _true_x(bp, robot) -> np.ndarray:
    """True [base parameters; d; f]."""
    pi, phi = dynamics.parameter_vector(robot), dynamics.friction_parameters(robot)
    return np.concatenate([bp.regroup @ pi, phi])


# --------------------------------------------------------------------------- acceptance


def test_acceptance_held_out_rms_within_1_2_noise_floor(result, logs):
    floor = logs["holdout"]["tau_noise_std"]
    assert np.allclose(floor, 0.01 * np.array([9.5, 9.5, 6.0, 2.0, 1.0]))
    evs = {which: result.predict(logs["holdout"], which) for which in ("base", "physical")}
    for which, ev in evs.items():
        assert ev.model == which and ev.noise_std is not None and np.array_equal(ev.noise_std, floor)
        assert np.all(ev.rms <= 1.2 * floor), (which, ev.rms / floor)
        assert np.all(ev.ratio > 0.9)  # the RMS is the noise, not a lucky fit of it
    # the physical model predicts the held-out torques as well as the unconstrained WLS one
    assert np.all(evs["physical"].rms <= 1.01 * evs["base"].rms)
    # and the identification run's own residual is the noise too
    assert np.all(np.abs(result.training.rms / logs["train"]["tau_noise_std"] - 1.0) < 0.05)


def test_acceptance_estimates_and_standard_errors(result, true_robot):
    x = np.concatenate([result.base_values, result.friction])
    se = np.concatenate([result.base_stderr, result.friction_stderr])
    z = (x - _true_x(result.base, true_robot)) / se
    assert np.all(np.abs(z) < 5.0), z
    assert 0.5 < np.sqrt(np.mean(z**2)) < 1.6  # calibrated standard errors
    assert result.consistency.consistent and result.consistency.body is None
    assert result.base.rank == 29 and result.n_samples > 500
    assert result.settings.decimate == 40 and result.settings.trim == pytest.approx(0.3)
    # the friction of the true robot within a few per cent, and physical
    assert np.allclose(result.physical_friction, dynamics.friction_parameters(true_robot), rtol=0.03)


def test_acceptance_physical_model_passes_the_model_checks(result, tmp_path):
    pi = result.physical
    for b in range(5):
        p = pi[10 * b : 10 * b + 10]
        assert p[0] > 0
        ym.params.check_inertia(pin.Inertia.FromDynamicParameters(p).inertia, f"body {b}")
    path = idf.write_params(result, tmp_path / "identified.yaml")
    robot = ym.load("fixed", params=path)
    checks = validate_model(robot.model, ym.TOOL_FRAME, n_states=10)
    assert all(c.passed for c in checks), [c for c in checks if not c.passed]


# ------------------------------------------------------------------ exact recovery, noise-free


def test_exact_recovery_on_noise_free_data(logs, model, base, true_robot):
    res = idf.identify(logs["train_clean"], model, base=base, cutoff=None, decimate=20, physical=True)
    x_true = _true_x(base, true_robot)
    x = np.concatenate([res.base_values, res.friction])
    scale = np.abs(x_true).max()
    # 1e-8 relative, and 1e-10 of the largest parameter for the parameters near zero (the true
    # arm_link_5.Ixy is 1e-8 kg·m²); what is left is the differentiator's error where the
    # excitation's C³ fade-in ends (|Δq̈| ~ 1e-8 rad/s² at t = 1 s)
    assert np.allclose(x, x_true, rtol=1e-8, atol=1e-10 * scale)
    assert np.abs(x - x_true).max() <= 1e-10 * scale
    # the physically consistent fit too (the true robot is physical)
    assert np.allclose(res.physical_base_values, x_true[: base.rank], rtol=1e-8, atol=1e-10 * scale)
    assert np.allclose(res.physical_friction, x_true[base.rank :], rtol=1e-8)
    # and the torques, on the identification run and on the other one
    effort = model.effortLimit
    assert np.all(res.training.rms <= 1e-8 * effort)
    for which in ("base", "physical"):
        assert np.all(res.rms_on(logs["holdout_clean"], which) <= 1e-8 * effort)
    assert res.consistency.consistent


def test_noise_free_data_through_the_default_filter(logs, model, base, true_robot):
    """The filter's own error (edge transients trimmed, nonlinearity of filtering τ and the
    states separately) is far below any realistic noise."""
    res = idf.identify(logs["train_clean"], model, base=base)
    assert np.all(res.rms_on(logs["holdout_clean"]) <= 2e-5 * model.effortLimit)
    big = np.abs(_true_x(base, true_robot)[: base.rank]) > 1e-2
    assert np.allclose(res.base_values[big], _true_x(base, true_robot)[: base.rank][big], rtol=1e-3)


# --------------------------------------------------------------------- physical consistency


def test_rejection_of_a_physically_invalid_result(model, base, tmp_path, capsys):
    """A 'robot' whose arm_link_2 has a negative moment of inertia: its WLS estimate cannot
    belong to any physical robot; physical=True refuses it and names the body."""
    pi = dynamics.parameter_vector(model)
    pi[10 * 1 + 6] = -0.02  # arm_link_2's I_yy about its joint origin [kg·m²]
    impossible = dynamics.set_parameter_vector(model, pi, physical=False)
    impossible.damping[:], impossible.friction[:] = model.damping, model.friction
    log = idf.synthetic_log(impossible, frantic_reference(model, seed=0), 20.0, noise=0.01, seed=5)
    res = idf.identify(log, model, base=base)
    c = res.consistency
    assert not c.consistent and c.distance2 > c.threshold
    assert c.body == "arm_link_2" and c.body_distance2 <= c.threshold
    with pytest.raises(ParameterError) as err:
        res.check_physical()
    assert err.value.item == "arm_link_2" and "not physically consistent" in str(err.value)
    # identify(physical=True) refuses it: through the tool, exit status 2 and one line naming the body
    path = tmp_path / "impossible.npz"
    np.savez(path, **log)
    assert _identify([str(path), "--physical", "--out", str(tmp_path / "x.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'arm_link_2'" in err and "not physically consistent" in err
    assert not (tmp_path / "x.yaml").exists()
    # the physical fit is still a physical robot (just not a good one)
    dynamics.set_parameter_vector(model, res.physical, physical=True)
    assert np.all(res.physical_friction >= 0)


def test_log_cholesky_round_trip_and_refusal():
    rng = np.random.default_rng(0)
    for _ in range(20):  # random physical bodies: solid boxes, moved and turned
        box = pin.Inertia.FromBox(rng.uniform(0.1, 2.0), *rng.uniform(0.01, 0.3, 3))
        inertia = box.se3Action(pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.1, size=3)))
        pi = inertia.toDynamicParameters()
        theta = idf.log_cholesky(pi)
        assert np.allclose(pin.LogCholeskyParameters(theta).toDynamicParameters(), pi, rtol=1e-12, atol=1e-12)
        back = pin.Inertia.FromLogCholeskyParameters(pin.LogCholeskyParameters(theta))
        assert back.isApprox(inertia, 1e-10)
        # any 10 numbers are a physical body
        p = pin.LogCholeskyParameters(rng.normal(size=10)).toDynamicParameters()
        assert p[0] > 0
        ym.params.check_inertia(pin.Inertia.FromDynamicParameters(p).inertia, "random body")
    bad = pin.Inertia(1.0, np.zeros(3), np.diag([1.0, 1.0, 3.0])).toDynamicParameters()  # triangle
    with pytest.raises(ParameterError, match="pseudo-inertia") as err:
        idf.log_cholesky(bad, "arm_link_4")
    assert err.value.item == "arm_link_4"


# ---------------------------------------------------------------------------- write-back


def test_write_params_reloads_exactly_the_identified_robot(result, tmp_path):
    path = idf.write_params(result, tmp_path / "ident.yaml")
    reloaded = ym.load("fixed", params=path).model
    pi = dynamics.parameter_vector(reloaded)
    assert np.allclose(pi, result.physical, rtol=1e-9, atol=1e-15)
    assert np.allclose(reloaded.damping, result.physical_friction[:5], rtol=1e-12)
    assert np.allclose(reloaded.friction, result.physical_friction[5:], rtol=1e-12)
    in_memory = result.physical_model()
    assert np.allclose(dynamics.parameter_vector(in_memory), result.physical, rtol=1e-12, atol=1e-18)
    assert np.array_equal(in_memory.damping, reloaded.damping)
    # everything not identified is the base file's
    kuka, mine = ym.load_params("kuka"), yaml.safe_load(path.read_text())
    assert mine["links"]["arm_link_0"] == kuka["links"]["arm_link_0"]
    assert mine["base"] == kuka["base"] and mine["arm_mount"] == kuka["arm_mount"]
    for j in kuka["joints"]:
        assert {k: v for k, v in mine["joints"][j].items() if k not in ("damping", "friction")} == \
               {k: v for k, v in kuka["joints"][j].items() if k not in ("damping", "friction")}
    # the gripper was the known part of body 5: it is the base file's, and arm_link_5 the identified link
    assert mine["gripper"] == kuka["gripper"] and mine["identification"]["gripper_mass_scale"] == 1.0
    assert np.allclose(result.known[40:], idf.gripper_parameters("kuka")[40:])
    assert not np.any(result.known[:40])
    link5 = idf.link_parameters(mine["links"]["arm_link_5"])
    assert np.allclose(link5, result.physical[40:] - result.known[40:], rtol=1e-9, atol=1e-15)
    # the kinematics are unchanged, so every other variant loads the identified arm too
    yaw = ym.load("yaw", params=path).model
    assert np.allclose(dynamics.parameter_vector(yaw)[10:], result.physical, rtol=1e-9, atol=1e-15)


def test_identify_whole_bodies(logs, model, base):
    """gripper=None: body 5 identified whole (arm_link_5 + gripper as one log-Cholesky body)."""
    res = idf.identify(logs["train"], model, base=base, gripper=None)
    assert not np.any(res.known)
    assert np.all(res.predict(logs["holdout"]).ratio <= 1.2)
    with pytest.raises(OptionError, match="gripper"):
        idf.identify(logs["train"], model, base=base, gripper=np.zeros(7))


def test_write_params_shrinks_the_gripper_when_the_identified_wrist_is_lighter(result, model, tmp_path):
    """Body 5 identified whole and lighter than the nominal gripper alone: the palm and finger
    masses are scaled down so that arm_link_5 stays a physical link, and the reloaded body is
    still exact."""
    pi = result.physical.copy()
    pi[40:] = pin.Inertia(0.08, np.array([0.0, 0.0, 0.02]), np.diag([3e-5, 3e-5, 2e-5])).toDynamicParameters()
    light = dataclasses.replace(result, physical=pi, known=np.zeros(50))
    path = idf.write_params(light, tmp_path / "light.yaml")
    data = yaml.safe_load(path.read_text())
    scale = data["identification"]["gripper_mass_scale"]
    assert 0.0 < scale < 1.0
    assert data["gripper"]["palm"]["mass"] == pytest.approx(0.1 * scale)
    reloaded = dynamics.parameter_vector(ym.load("fixed", params=path).model)
    assert np.allclose(reloaded, pi, rtol=1e-9, atol=1e-15)


def test_write_params_errors(result, tmp_path):
    with pytest.raises(OptionError, match=r"\.yaml"):
        idf.write_params(result, tmp_path / "ident.txt")
    with pytest.raises(OptionError, match="another arm"):  # thesis.yaml turns joint 1 by 169°, not 170°
        idf.write_params(result, tmp_path / "ident.yaml", base_params="thesis")
    assert not (tmp_path / "ident.yaml").exists()


# ------------------------------------------------------------------------- input formats


def test_csv_round_trip_gives_the_same_identification(result, logs, model, base, tmp_path):
    path = idf.save_csv(logs["train"], tmp_path / "run.csv")
    header = path.read_text().splitlines()[0]
    assert header == "t," + ",".join(f"q{i}" for i in range(1, 6)) + "," + \
        ",".join(f"dq{i}" for i in range(1, 6)) + "," + ",".join(f"tau{i}" for i in range(1, 6))
    rec = idf.load_recording(path)
    assert np.array_equal(rec.tau, logs["train"]["tau"]) and np.array_equal(rec.q, logs["train"]["q"])
    res = idf.identify(path, model, base=base)
    assert np.allclose(res.base_values, result.base_values, rtol=1e-12, atol=1e-15)


def test_csv_with_ros_names_and_no_velocities(logs, model, base, tmp_path):
    """A real-arm recording: the JointState names, other columns, no velocity (q̇ from the filtered q)."""
    log = logs["train"]
    cols = {"time": log["t"], "seq": np.arange(log["t"].size)}
    for i in range(5):
        cols[f"arm_joint_{i + 1}_effort"] = log["tau"][:, i]
        cols[f"arm_joint_{i + 1}_position"] = log["q"][:, i]
    path = tmp_path / "joint_states.csv"
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="",
               fmt="%.17g")  # fmt: skip
    rec = idf.load_recording(path)
    assert rec.dq is None and rec.joint_names == ym.ARM_JOINTS
    res = idf.identify(path, model, base=base)
    holdout = dict(logs["holdout"])
    del holdout["dq"]
    assert np.all(res.predict(holdout).ratio <= 1.2)


def test_closed_loop_simulation_log(model, base, tmp_path):
    """Our log.npz as `youbot simulate frantic --out DIR` writes it (the nominal plant under the
    adaptive controller): no added noise, but the controller's torque ripple.  30 s: the first
    seconds, while the weights adapt, bias the wrist's viscous estimate (measured: 14 % after
    12 s, 9.7 % after 20 s, 7.5 % after 30 s)."""
    from control.experiments.scenarios import run_scenario

    run_scenario("frantic", duration=30.0, out=tmp_path)
    res = idf.identify(tmp_path, model, base=base)  # the folder holding log.npz
    assert res.source.endswith("log.npz")
    x_true = _true_x(base, model)
    assert np.allclose(res.friction, x_true[base.rank :], rtol=0.1)
    assert np.allclose(res.physical_friction, x_true[base.rank :], rtol=0.1)
    big = np.abs(x_true[: base.rank]) > 0.05  # the gravity combinations m·c [kg·m]
    assert np.allclose(res.physical_base_values[big], x_true[: base.rank][big], rtol=0.05)
    assert np.all(res.training.rms_filtered <= 0.05 * model.effortLimit)


def test_non_uniform_sampling_is_resampled(model):
    ref = frantic_reference(model, seed=0)
    rng = np.random.default_rng(1)
    t = np.cumsum(np.r_[0.0, rng.uniform(0.5e-3, 1.5e-3, 6000)])
    q, dq, ddq = ref.sample_many(t)
    data = model.createData()
    tau = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, dq, ddq, strict=True)])
    settings = idf.FilterSettings(10.0, 4, 0.3, 1, idf.COULOMB_WIDTH)
    s = idf.prepare({"t": t, "q": q, "dq": dq, "tau": tau}, settings)
    assert s.resampled and np.allclose(np.diff(s.t), s.period)
    exact = ref.sample_many(s.t)
    assert np.abs(s.q - exact.q).max() < 1e-6
    assert np.abs(s.ddq - exact.ddq).max() < 1e-3 * np.abs(exact.ddq).max()


def test_friction_regressor_layout_is_the_dynamics_one(logs, model):
    settings = idf.FilterSettings(None, 4, 0.0, 7, 2e-3)
    s = idf.prepare({k: logs["train"][k][:500] for k in ("t", "q", "dq", "tau")}, settings)
    Y, F = idf.regressors(model, s, 7, 2e-3, filtered=False)
    data = model.createData()
    rows = range(0, 500, 7)
    assert np.array_equal(F, np.vstack([dynamics.friction_regressor(s.dq[k], 2e-3) for k in rows]))
    regressors = [dynamics.joint_torque_regressor(model, data, s.q[k], s.dq[k], s.ddq[k]) for k in rows]
    assert np.array_equal(Y, np.vstack(regressors))


@pytest.mark.parametrize(
    "change, error, words",
    [
        (lambda d: d.pop("tau"), LogError, "field 'tau'"),
        (lambda d: d.update(q=d["q"][:, :4], dq=d["dq"][:, :4], tau=d["tau"][:, :4]), LogError,
         "expected 5 joints"),
        (lambda d: d["tau"].__setitem__((100, 2), np.nan), LogError,
         r"non-finite value nan at sample 100, column 2 \(t = 0\.1 s\)"),
        (lambda d: d["t"].__setitem__(50, d["t"][49]), LogError, "do not increase at sample 50"),
        (lambda d: d.update(dq=d["dq"][:10]), LogError, "field 'dq'"),
        (lambda d: d.update(t=d["t"][:30], q=d["q"][:30], dq=d["dq"][:30], tau=d["tau"][:30]), LogError,
         "too short"),
        (lambda d: d.update(q=np.tile(d["q"][:1], (d["t"].size, 1)), dq=0 * d["dq"]), LogError, "excite"),
    ],
)
def test_bad_logs_raise_log_errors(logs, model, base, change, error, words):
    log = {k: np.array(v, copy=True) for k, v in logs["train"].items() if k in ("t", "q", "dq", "tau")}
    log = {k: v[:4000] for k, v in log.items()}
    change(log)
    with pytest.raises(error, match=words):
        idf.identify(log, model, base=base)


def test_bad_files_and_options(tmp_path, logs, model, base, result):
    with pytest.raises(LogError, match="no such log file"):
        idf.load_recording(tmp_path / "missing.npz")
    (tmp_path / "a.txt").write_text("t,q1\n")
    with pytest.raises(LogError, match="unknown log format"):
        idf.load_recording(tmp_path / "a.txt")
    (tmp_path / "b.csv").write_text("time,q1,tau1\n0,1,2\n0.001,x,3\n")
    with pytest.raises(LogError, match="line 3: not a number: 'x'") as err:
        idf.load_recording(tmp_path / "b.csv")
    assert err.value.field == "q1"
    (tmp_path / "c.csv").write_text("t,q1,q2,tau1\n0,1,2,3\n")
    with pytest.raises(LogError, match=r"missing column.*tau2"):
        idf.load_recording(tmp_path / "c.csv")
    (tmp_path / "d.csv").write_text("t,q1,q2,dq1,tau1,tau2\n0,1,2,3,4,5\n")
    with pytest.raises(LogError, match="all joints or none; missing dq2"):
        idf.load_recording(tmp_path / "d.csv")
    (tmp_path / "e.csv").write_text("q1,tau1\n1,2\n")
    with pytest.raises(LogError, match="no time column"):
        idf.load_recording(tmp_path / "e.csv")
    log = {k: logs["train"][k][:4000] for k in ("t", "q", "dq", "tau")}
    bad_options = (({"cutoff": 600.0}, "Nyquist"), ({"cutoff": -1.0}, "cutoff"), ({"order": 0}, "order"),
                   ({"decimate": 0}, "decimate"), ({"trim": -1.0}, "trim"), ({"prior": 0.0}, "prior"),
                   ({"coulomb_width": 0.0}, "coulomb_width"), ({"iterations": -1}, "iterations"))
    for kwargs, words in bad_options:
        with pytest.raises(OptionError, match=words):
            idf.identify(log, model, base=base, **kwargs)
    with pytest.raises(OptionError, match="which"):
        result.predict(log, "bogus")
    with pytest.raises(LogError, match="expected 5 joints"):
        result.predict({k: v[:, :3] if v.ndim == 2 else v for k, v in log.items()})


# ----------------------------------------------------------------------------------- tool


def _identify(argv: list[str]) -> int:
    """``youbot identify ARGV`` in this process; its exit status."""
    return main(["identify", *argv])


def test_tool_identifies_validates_and_writes(logs, tmp_path, capsys):
    train, hold = tmp_path / "train.npz", tmp_path / "holdout.npz"
    np.savez(train, **logs["train"])
    np.savez(hold, **logs["holdout"])
    out, report = tmp_path / "robot.yaml", tmp_path / "r.json"
    code = _identify([str(train), "--holdout", str(hold), "--out", str(out), "--json", str(report),
                      "--states", "8"])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0, text
    assert "base parameters (29) by weighted least squares" in text and "std. error" in text
    assert "noise floor" in text and "all checks passed" in text and "consistent" in text
    doc = json.loads(report.read_text())
    assert doc["validation"]["passed"] is True
    assert all(r <= 1.2 for r in doc["holdout"]["ratio_physical"] + doc["holdout"]["ratio_base"])
    assert len(doc["identification"]["base_parameters"]) == 29
    assert np.allclose(dynamics.parameter_vector(ym.load("fixed", params=out).model),
                       doc["identification"]["physical"]["parameters"], rtol=1e-9, atol=1e-15)  # fmt: skip


def test_tool_user_errors_exit_2_with_one_line(tmp_path, logs, capsys, model):
    run = subprocess.run([sys.executable, str(ROOT / "tools" / "identify.py"), str(tmp_path / "none.npz")],
                         capture_output=True, text=True)  # fmt: skip
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.count("\n") == 1 and "no such log file" in run.stderr
    with pytest.raises(SystemExit) as exit_:  # argparse: one usage line, status 2
        _identify([str(tmp_path / "x.npz"), "--cutoff", "fast"])
    assert exit_.value.code == 2
    capsys.readouterr()
    assert _identify([]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing LOG" in err


# ------------------------------------------------------------------ logs the fit cannot use


@pytest.fixture(scope="module")
def short_log(model) -> dict:
    """10 s of the excitation at 1 kHz with 1 % noise (enough to identify)."""
    return idf.synthetic_log(model, frantic_reference(model, seed=0), 10.0, noise=0.01, seed=1)


def _one_line(capsys, argv: list[str]) -> str:
    code = _identify(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "Traceback" not in "\n".join(err)
    errors = [e for e in err if ": error: " in e]
    assert len(errors) == 1 and err[-1] == errors[0], err
    return errors[0]


def test_all_zero_torques_are_refused_not_divided_by(short_log, model, tmp_path, capsys):
    log = {**short_log, "tau": np.zeros_like(short_log["tau"])}
    with pytest.raises(LogError, match="field 'tau': every torque is zero"):
        idf.identify(log, model)
    np.savez(tmp_path / "zero.npz", **log)
    line = _one_line(capsys, [str(tmp_path / "zero.npz"), "--out", str(tmp_path / "p.yaml")])
    assert "every torque is zero" in line and not (tmp_path / "p.yaml").exists()


def test_times_in_the_wrong_unit_are_refused_even_with_force(short_log, model, tmp_path, capsys):
    """Times scaled by 1e-9 (ns read as s): a 10 Hz filter at 1e12 Hz is singular."""
    log = {**short_log, "t": short_log["t"] * 1e-9}
    rec = idf.load_recording(log, force=True)  # the sample-time check let through, as --force does
    with pytest.raises(OptionError, match=r"cutoff: a 10 Hz filter of a log sampled at 1e\+12 Hz cannot be"):
        idf.identify(rec, model)
    np.savez(tmp_path / "ns.npz", **log)
    line = _one_line(capsys, [str(tmp_path / "ns.npz"), "--force", "--out", str(tmp_path / "p.yaml")])
    assert "is the time column in seconds?" in line and not (tmp_path / "p.yaml").exists()
    line = _one_line(capsys, [str(tmp_path / "ns.npz"), "--out", str(tmp_path / "p.yaml")])
    assert "implausibly short" in line  # without --force the sample-time check refuses it first


def test_the_identification_still_runs_on_a_good_short_log(short_log, model):
    res = idf.identify(short_log, model)
    assert res.consistency.distance2 >= 0 and np.all(np.isfinite(res.base_values))
