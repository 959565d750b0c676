"""Friction models of the identification: the laws, the stick band, the selection, the acceptance.

The truths are independent of the fit: the laws written out by hand; the URDF's damping and
friction loss of the MuJoCo plant (a true stiction) that makes the recordings; inverse dynamics
with a Stribeck or an asymmetric law written in the test.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.apps.cli import main
from control.experiments.recordings import record_excitation, write_recording
from control.experiments.setups import frantic_reference
from youbot_model import identify as idf
from youbot_model.exceptions import LogError, OptionError, UnknownNameError


@pytest.fixture(scope="module")
def model():
    return ym.load("fixed").model


@pytest.fixture(scope="module")
def mujoco_logs():
    """Two MuJoCo recordings (different excitations, different noise), 1 % of effort noise."""
    train = record_excitation(duration=20.0, seed=0, reference_seed=0)
    holdout = record_excitation(duration=20.0, seed=1, reference_seed=1)
    return train, holdout


@pytest.fixture(scope="module")
def mujoco_result(mujoco_logs):
    train, holdout = mujoco_logs
    return idf.identify(train, friction="auto", holdout=holdout, gripper=None)


# ----------------------------------------------------------------------------- the laws


def test_friction_model_names():
    assert idf.friction_model("stribeck-asymmetric+stick") == idf.FrictionModel(
        "stribeck-asymmetric+stick", True, True, True)
    assert idf.friction_model("coulomb").terms == 2
    assert idf.friction_model("stribeck-asymmetric").coefficient_names == ("d", "f", "fs-f", "delta")
    with pytest.raises(UnknownNameError, match="viscous"):
        idf.friction_model("viscous")


def test_friction_torque_is_the_law_written_out():
    """F = d q̇ + [f + (f_s − f) exp(−(q̇/v_s)²)] tanh(q̇/w) + δ |tanh(q̇/w)|, by hand, per joint."""
    rng = np.random.default_rng(4)
    n, w = 3, 1e-3
    dq = rng.normal(scale=0.05, size=(200, n))
    d, f, fs = [0.3, 1.0, 2.0], [0.4, 0.2, 0.1], [0.9, 0.2, 0.3]
    vs, delta = [0.02, 0.05, 0.1], [0.1, -0.05, 0.0]
    fm = idf.friction_model("stribeck-asymmetric")
    phi = np.concatenate([d, f, np.subtract(fs, f), delta])
    got = idf.friction_torque(fm, phi, dq, w, np.array(vs))
    for j in range(n):
        v = dq[:, j]
        sign = np.tanh(v / w)
        level = f[j] + (fs[j] - f[j]) * np.exp(-((v / vs[j]) ** 2))
        want = d[j] * v + level * sign + delta[j] * np.abs(sign)
        np.testing.assert_allclose(got[:, j], want, rtol=1e-13, atol=1e-15)


def test_nonnegative_map_keeps_both_directions_physical():
    """u ≥ 0 → d ≥ 0, f ≥ 0, f_s ≥ f and f ± δ ≥ 0 (the + and − levels are u's entries)."""
    n = 4
    fm = idf.friction_model("stribeck-asymmetric")
    T = fm.nonnegative_map(n)
    rng = np.random.default_rng(0)
    for _ in range(50):
        u = rng.uniform(0, 2, 4 * n)
        d, f, dfs, delta = (T @ u).reshape(4, n)
        assert np.all(d >= 0) and np.all(f >= 0) and np.all(dfs >= 0)
        np.testing.assert_allclose(f + delta, u[n : 2 * n])  # f⁺
        np.testing.assert_allclose(f - delta, u[3 * n :])  # f⁻
    np.testing.assert_array_equal(idf.friction_model("stribeck").nonnegative_map(n), np.eye(3 * n))


# ----------------------------------------------------------------------------- the stick band


def test_stuck_samples_need_the_dwell():
    """A 30 ms rest below the band is stuck; a 6 ms zero crossing (a reversal) is not."""
    h = 1e-3
    v = np.full((200, 1), 0.5)
    v[20:50, 0] = 1e-5  # 30 ms at rest
    v[100:106, 0] = np.linspace(-1e-4, 1e-4, 6)  # a reversal passing through the band
    stuck = idf.stuck_samples(v, np.array([1e-3]), h)
    assert stuck[20:50, 0].all()
    assert stuck.sum() == 30
    assert idf.STICK_DWELL == pytest.approx(0.02)


def test_velocity_noise_and_the_chosen_band():
    """The noise estimate of white noise on a smooth velocity is its σ (within 5 %); the band is
    4σ, above the 1e-3 relative floor; widened by 1/(2 f_c)."""
    rng = np.random.default_rng(1)
    t = np.arange(20000) * 1e-3
    smooth = np.column_stack([np.sin(t), 0.5 * np.cos(2 * t)])
    sigma = np.array([2e-3, 1e-4])
    measured = smooth + rng.normal(size=smooth.shape) * sigma
    est = idf.velocity_noise(measured, smooth)
    np.testing.assert_allclose(est, sigma, rtol=0.05)
    band = idf.stick_band(measured, smooth, 1e-3, 10.0)
    speed = np.percentile(np.abs(measured), 99.0, axis=0)
    np.testing.assert_allclose(band.velocity, np.maximum(4 * est, 1e-3 * speed))
    assert band.margin == pytest.approx(0.05)


# ----------------------------------------------------------------------------- MuJoCo: the acceptance


def test_mujoco_held_out_within_1_5_noise_floor(mujoco_logs, mujoco_result):
    """On MuJoCo (friction loss: a true stiction) the selected model predicts the held-out torques
    within 1.5× the noise floor on every joint; today's viscous + Coulomb does not."""
    res = mujoco_result
    _, holdout = mujoco_logs
    floor = holdout["tau_noise_std"]
    assert res.friction_model.stick, res.friction_model
    assert res.selected_on == "held-out"
    ev = res.predict(holdout)
    assert np.all(ev.rms / floor <= 1.5), ev.rms / floor
    coulomb = next(c for c in res.candidates if c.model.name == "coulomb")
    assert np.max(coulomb.holdout_rms / floor) > 1.5
    assert np.all(np.mean(ev.moving, axis=0) > 0.6)  # each joint's samples the RMS is taken on
    assert np.all(ev.in_static_band[ev.stuck_fraction > 0] >= 0.99)


def test_mujoco_friction_is_the_urdf(model, mujoco_result):
    """d, f and the static band against the URDF's damping and friction loss (MuJoCo's truth)."""
    res = mujoco_result
    n = res.n
    np.testing.assert_allclose(res.physical_friction[:n], model.damping, rtol=0.05)
    np.testing.assert_allclose(res.physical_friction[n : 2 * n], model.friction, rtol=0.03)
    stuck = res.stick.stuck_fraction > 0.01
    np.testing.assert_allclose(res.static_friction[stuck], model.friction[stuck], rtol=0.05)


def test_identified_params_file_carries_the_law(tmp_path, mujoco_result):
    path = idf.write_params(mujoco_result, tmp_path / "identified.yaml", "kuka")
    fp = ym.params.joint_friction(path)
    n = mujoco_result.n
    np.testing.assert_allclose(fp.damping, mujoco_result.physical_friction[:n])
    np.testing.assert_allclose(fp.coulomb, mujoco_result.physical_friction[n : 2 * n])
    np.testing.assert_allclose(fp.static, np.maximum(mujoco_result.static_friction, fp.coulomb))
    doc = ym.params.load_params(path)
    assert doc["identification"]["friction_model"] == mujoco_result.friction_model.name


# ----------------------------------------------------------------------------- inverse dynamics


def _inverse_dynamics_log(model, seed, law, duration=20.0, noise=0.01):
    """τ = RNEA(q, q̇, q̈) + law(q̇) + noise along frantic of ``seed`` (exact states)."""
    ref = frantic_reference(model, seed)
    t = np.arange(0.0, duration, 1e-3)
    js = ref.sample_many(t)
    data = model.createData()
    tau = np.array([pin.rnea(model, data, q, v, a) for q, v, a in zip(js.q, js.dq, js.ddq, strict=True)])
    tau += law(js.dq)
    std = noise * model.effortLimit
    tau += np.random.default_rng(seed + 50).normal(size=tau.shape) * std
    return {"t": t, "q": js.q, "dq": js.dq, "tau": tau, "tau_noise_std": std}


def test_stribeck_law_is_selected_and_recovered(model):
    """A Stribeck law (f_s = 1.6 f, v_s = 0.05 rad/s) is selected on held-out data; its static
    level is found within 5 % and its Stribeck velocity within 10 %."""
    f_s, v_s = 1.6 * model.friction, 0.05

    def law(dq):
        level = model.friction + (f_s - model.friction) * np.exp(-((dq / v_s) ** 2))
        return model.damping * dq + level * np.tanh(dq / 1e-3)

    train, held = (_inverse_dynamics_log(model, s, law) for s in (0, 1))
    res = idf.identify(train, friction="auto", holdout=held, gripper=None)
    assert res.friction_model.stribeck and not res.friction_model.asymmetric, res.friction_model
    np.testing.assert_allclose(res.static_friction, f_s, rtol=0.05)
    np.testing.assert_allclose(res.stribeck_velocity, v_s, rtol=0.1)
    assert np.all(res.predict(held).ratio <= 1.2)
    coulomb = next(c for c in res.candidates if c.model.name == "coulomb")
    assert np.max(coulomb.holdout_rms / held["tau_noise_std"]) > 1.5


def test_asymmetric_coulomb_is_selected_and_recovered(model):
    """f⁺ = 1.4 f, f⁻ = 0.6 f: the asymmetric law is selected, δ = 0.4 f within 4 of its
    standard errors and 15 %."""
    delta = 0.4 * model.friction

    def law(dq):
        s = np.tanh(dq / 1e-3)
        return model.damping * dq + model.friction * s + delta * np.abs(s)

    train, held = (_inverse_dynamics_log(model, s, law) for s in (2, 3))
    res = idf.identify(train, friction="auto", holdout=held, gripper=None)
    assert res.friction_model.asymmetric and not res.friction_model.stribeck, res.friction_model
    n = res.n
    d_wls, se = res.friction[2 * n :], res.friction_stderr[2 * n :]
    assert np.all(np.abs(d_wls - delta) <= 4 * se), (d_wls - delta) / se
    np.testing.assert_allclose(res.asymmetry, delta, rtol=0.15)
    assert np.all(res.predict(held).ratio <= 1.2)


def test_coulomb_data_keep_the_simplest_model(model):
    """Data of the plain law: cross-validation (no held-out log) keeps viscous + Coulomb."""

    def law(dq):
        return model.damping * dq + model.friction * np.tanh(dq / 1e-3)

    res = idf.identify(_inverse_dynamics_log(model, 4, law), friction="auto", gripper=None)
    assert res.friction_model.name == "coulomb"
    assert res.selected_on == "cross-validation"
    assert len(res.candidates) == 4  # no stuck samples: the +stick variants are the plain laws


# ----------------------------------------------------------------------------- bad recordings


def test_bad_recordings_are_refused(mujoco_logs):
    train, _ = mujoco_logs
    still = {k: np.array(v, copy=True) for k, v in train.items()}
    still["q"][:, 2] = still["q"][0, 2]
    still["dq"][:, 2] = 0.0
    with pytest.raises(LogError, match="arm_joint_3 never moves"):
        idf.identify(still, friction="auto", gripper=None)
    period = r"shorter than one excitation period: 20 s recorded, the period is 40 s"
    with pytest.raises(LogError, match=period):
        idf.identify(train, excitation_period=40.0, gripper=None)
    with pytest.raises(LogError, match="sticks throughout"):
        idf.identify(train, stick_velocity=10.0, gripper=None)
    with pytest.raises(OptionError, match="stick_velocity"):
        idf.identify(train, stick_velocity=-1.0, gripper=None)
    noisy = {k: np.array(v, copy=True) for k, v in train.items()}  # joint 5's motion lost in noise
    noisy["dq"][:, 4] = 0.003 * np.sin(noisy["t"]) + np.random.default_rng(2).normal(size=noisy["t"].size)
    with pytest.raises(LogError, match=r"arm_joint_5: .* outside the stick band"):
        idf.identify(noisy, gripper=None)


def test_identify_tool_exit_2_on_bad_recordings(tmp_path, mujoco_logs, capsys):
    train, _ = mujoco_logs
    path = write_recording(train, tmp_path / "run.csv")
    for extra, words in ((["--excitation-period", "40"], "shorter than one excitation period"),
                         (["--stick-velocity", "10"], "sticks throughout"),
                         (["--excitation-period", str(tmp_path / "missing.json")], "--excitation-period")):
        assert main(["identify", str(path), *extra, "--out", str(tmp_path / "p.yaml")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err


def test_identify_tool_prints_the_model_table(tmp_path, mujoco_logs, capsys):
    train, holdout = mujoco_logs
    a = write_recording(train, tmp_path / "a.npz")
    b = write_recording(holdout, tmp_path / "b.npz")
    status = main(["identify", str(a), "--holdout", str(b), "--whole-bodies", "--out",
                   str(tmp_path / "p.yaml"), "--states", "5"])
    out = capsys.readouterr().out
    assert status == 0
    assert "friction models (selected: " in out and "on the held-out log" in out
    for name in idf.FRICTION_MODELS:
        assert f" {name} " in out
    assert "held-out samples stuck" in out


def test_a_bad_held_out_recording_is_refused(mujoco_logs):
    """The held-out log gets the training log's checks: a still joint is named, not a traceback."""
    train, holdout = mujoco_logs
    still = {k: np.array(v, copy=True) for k, v in holdout.items()}
    still["q"][:, 1] = still["q"][0, 1]
    still["dq"][:, 1] = 0.0
    for friction in ("auto", "coulomb"):
        with pytest.raises(LogError, match="arm_joint_2 never moves"):
            idf.identify(train, friction=friction, holdout=still, gripper=None)


def test_physical_model_of_a_rich_law_has_one_coefficient_per_joint(model):
    """The model of an asymmetric fit carries d and the mean Coulomb level f, one per joint."""
    delta = 0.3 * model.friction

    def law(dq):
        s = np.tanh(dq / 1e-3)
        return model.damping * dq + model.friction * s + delta * np.abs(s)

    log = _inverse_dynamics_log(model, 5, law, duration=12.0)
    res = idf.identify(log, friction="asymmetric", gripper=None)
    m = res.physical_model()
    assert m.damping.shape == m.friction.shape == (model.nv,)
    np.testing.assert_allclose(m.friction, model.friction, rtol=0.05)


def test_cross_validation_folds_interleave(mujoco_logs):
    """A joint at rest for the first 55 % of the log: each fold of alternate 2 s blocks still
    sees it move, so the selection works where two halves could not; the stuck part is its band."""
    train, _ = mujoco_logs
    late = {k: np.array(v[:16000], copy=True) if k != "tau_noise_std" else v for k, v in train.items()}
    k = int(0.55 * late["t"].size)
    late["q"][:k, 2] = late["q"][k, 2]
    late["dq"][:k, 2] = 0.0
    res = idf.identify(late, friction="auto", gripper=None)
    assert res.selected_on == "cross-validation"
    assert all(np.isfinite(c.score) for c in res.candidates)
    assert res.friction_model.stick
    assert res.stick.stuck_fraction[2] > 0.5


def test_excitation_period_counts_every_sample(mujoco_logs):
    """N samples h apart hold N h seconds: a 20 s log at 1 kHz holds a 20 s period."""
    train, _ = mujoco_logs
    assert idf.identify(train, excitation_period=20.0, gripper=None).n == 5
    with pytest.raises(OptionError, match="excitation_period"):
        idf.identify(train, excitation_period=True, gripper=None)
