"""Teach and repeat: the hand, the limit-respecting smoothing, the replay, the tool (``youbot teach``)."""

from __future__ import annotations

import inspect
import json
import math
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import youbot_model as ym
from control.apps import cli
from control.core.safety import SafeController
from control.core.trajectories import smooth_step
from control.experiments import scenarios, setups
from control.experiments import teach as teach_module
from control.experiments.teach import (
    ACCELERATION_LIMIT,
    BYTES_PER_SAMPLE,
    MEMORY_BUDGET,
    POSITION_MARGIN,
    RECORD_TOLERANCE,
    Limits,
    check_memory,
    limit_margins,
    repeat,
    smooth_within_limits,
)
from control.sim.hand import HandOnPlant, HandPath, VirtualHand, push_path
from control.sim.plants import make_plant

TOOL = Path(__file__).resolve().parents[1] / "tools" / "teach.py"
MODEL = ym.load("fixed").model


def main(argv: list[str]) -> int:
    """``youbot teach ARGV`` (its usage errors raise SystemExit, as argparse's do)."""
    return cli.main(["teach", *argv])


# ------------------------------------------------------------------------------------ hand


def test_hand_force_is_the_spring_damper_inside_the_contact_window():
    path = HandPath([0.0, 1.0], [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    hand = VirtualHand(path, stiffness=300.0, damping=20.0, t_on=0.2, t_off=0.9, release=0.2)
    p, v = np.array([0.01, 0.02, 0.0]), np.array([0.0, 0.1, 0.0])
    t = 0.5  # the middle of the quintic leg: h = 0.05 m, ḣ = 1.875 · 0.1 m/s along x
    want = 300.0 * (np.array([0.05, 0.0, 0.0]) - p) + 20.0 * (np.array([0.1875, 0.0, 0.0]) - v)
    np.testing.assert_allclose(hand.force(t, p, v), want, atol=1e-12)
    assert not hand.force(0.1, p, v).any() and not hand.force(0.9, p, v).any()  # before / after contact
    # half-way through the release the quintic step is 1/2: half the force
    h, dh = path.sample(0.8)
    np.testing.assert_allclose(hand.force(0.8, p, v), 0.5 * (300.0 * (h - p) + 20.0 * (dh - v)), atol=1e-12)


def test_push_path_meets_the_tool_at_speed_and_stops_at_the_distance():
    push = push_path([0.0, 0.0, 0.0], [0.0, 3.0, 4.0], distance=0.05, speed=0.1, t0=1.0)
    d = np.array([0.0, 0.6, 0.8])
    h0, v0 = push.sample(1.0)
    np.testing.assert_allclose(h0, 0.0, atol=1e-15)
    np.testing.assert_allclose(v0, 0.1 * d, atol=1e-15)
    h1, v1 = push.sample(1.0 + 3 * 0.05 / 0.1)  # T = 3 L / v
    np.testing.assert_allclose(h1, 0.05 * d, atol=1e-15)
    np.testing.assert_allclose(v1, 0.0, atol=1e-15)
    t = np.linspace(1.0, 2.5, 3001)  # the velocity is the derivative of the position
    H = np.array([push.sample(x)[0] for x in t])
    V = np.array([push.sample(x)[1] for x in t])
    np.testing.assert_allclose(np.gradient(H, t, axis=0)[1:-1], V[1:-1], atol=2e-6)


def test_hand_refuses_bad_arguments_naming_them():
    """NaN times, non-numbers and unknown frames are refused where they are given (not later, as
    an IndexError, a NaN hand point or a failure in the first step)."""
    path = HandPath([0.0, 1.0], [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    push = push_path([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    hand = VirtualHand(path, 100.0, 1.0)
    plant = make_plant("pinocchio", ym.load("fixed"))
    cases = [
        (lambda: path.sample(math.nan), ym.NonFiniteError, "t: expected a finite time [s], got nan"),
        (lambda: push.sample(math.nan), ym.NonFiniteError, "t: expected a finite time [s], got nan"),
        (lambda: push_path([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], t0=math.nan), ym.NonFiniteError, "t0"),
        (lambda: push_path([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], t0="soon"), ym.OptionError, "t0"),
        (lambda: push_path([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]), ym.OptionError, "direction"),
        (lambda: push_path([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], speed=-1.0), ym.OptionError, "speed"),
        (lambda: VirtualHand(path, 1, "x"), ym.OptionError, "damping: expected a number [N·s/m], got 'x'"),
        (lambda: VirtualHand(path, "stiff", 0.0), ym.OptionError, "stiffness"),
        (lambda: VirtualHand(path, math.nan, 0.0), ym.OptionError, "stiffness"),
        (lambda: VirtualHand(path, 1.0, -1.0), ym.OptionError, "damping"),
        (lambda: VirtualHand(path, 1.0, 0.0, t_on=math.nan), ym.OptionError, "t_on, t_off"),
        (lambda: VirtualHand(path, 1.0, 0.0, t_on=math.inf), ym.OptionError, "t_on, t_off"),
        (lambda: VirtualHand(path, 1.0, 0.0, t_on="x"), ym.OptionError, "t_on"),
        (lambda: VirtualHand(path, 1.0, 0.0, 0.0, 1.0, release=2.0), ym.OptionError, "release"),
        (lambda: VirtualHand([0.0, 0.0, 0.0], 1.0, 0.0), ym.OptionError, "path"),
        (lambda: hand.force(math.nan, np.zeros(3), np.zeros(3)), ym.NonFiniteError, "t"),
        (lambda: hand.force(0.5, np.full(3, math.nan), np.zeros(3)), ym.NonFiniteError, "p"),
        (lambda: HandPath([0.0, "later"], np.zeros((2, 3))), ym.ShapeError, "times"),
        (lambda: HandPath([0.0, math.nan], np.zeros((2, 3))), ym.NonFiniteError, "times"),
        (lambda: HandPath([0.0, 1.0], [[0.0, 0.0, 0.0], [math.inf, 0.0, 0.0]]), ym.NonFiniteError, "points"),
        (lambda: HandPath([1.0, 0.0], np.zeros((2, 3))), ym.OptionError, "increasing"),
        (lambda: HandOnPlant(plant, hand, frame="nope"), ym.UnknownNameError, "unknown frame 'nope'"),
        (lambda: HandOnPlant(plant, hand, frame="arm_link_3"), ym.OptionError,
         f"tool frame '{ym.TOOL_FRAME}'"),
        (lambda: HandOnPlant(plant, path), ym.OptionError, "hand"),
    ]  # fmt: skip
    for call, error, says in cases:
        with pytest.raises(error, match=re.escape(says)):
            call()
    with pytest.raises(ym.UnknownNameError) as info:
        HandOnPlant(plant, hand, frame="nope")
    assert ym.TOOL_FRAME in info.value.valid and "arm_link_5" in info.value.valid
    HandOnPlant(plant, hand)  # the plant's tool frame: accepted


# ------------------------------------------------------------------------------- smoothing


def _fast_recording():
    """4 s at 1 kHz that break every limit: joint 1 at ~3 rad/s (v limit 1.57), joint 3 at
    ~12 rad/s² (a limit 3), joint 4 up to 0.08 rad across its upper position limit (inside the
    0.1 rad that is clipped: an arm pressed against its end stop), plus 1 mrad noise."""
    t = np.arange(0.0, 4.0, 1e-3)
    rng = np.random.default_rng(1)
    lo, hi = MODEL.lowerPositionLimit, MODEL.upperPositionLimit
    q = np.tile(0.5 * (lo + hi), (t.size, 1))
    ramp = np.sin(np.pi * t / 4.0) ** 2  # from rest to rest
    q[:, 0] += 1.5 * ramp * np.sin(2.0 * t)
    q[:, 2] += 0.3 * ramp * np.sin(2 * np.pi * 1.0 * t)
    q[:, 3] = hi[3] - 0.3 + 0.38 * ramp  # 0.08 rad beyond the upper limit at t = 2 s (+ noise)
    q += rng.normal(0.0, 1e-3, q.shape)
    return t, q


def test_smoothed_trajectory_respects_position_velocity_acceleration_limits_exactly():
    t, q = _fast_recording()
    limits = Limits.of(MODEL)
    traj = smooth_within_limits(t, q, limits)
    assert traj.scale > 1.5  # the recording was too fast: slowed down
    assert traj.squeeze[3] < 1.0 and np.all(traj.squeeze[[0, 1, 2, 4]] == 1.0)
    grid = np.linspace(-0.5, traj.duration + 0.5, 400_001)  # ~30 µs steps, and beyond both ends
    s = traj.sample_many(grid)
    lo, hi = limits.lower + POSITION_MARGIN, limits.upper - POSITION_MARGIN
    assert np.all(s.q >= lo) and np.all(s.q <= hi)  # exactly: no tolerance
    assert np.all(np.abs(s.dq) <= limits.velocity) and np.all(np.abs(s.ddq) <= limits.acceleration)
    # the scaling is not wasteful: some joint reaches its velocity or acceleration bound
    use = np.maximum(np.abs(s.dq) / limits.velocity, np.sqrt(np.abs(s.ddq) / limits.acceleration))
    assert use.max() > 0.999
    # the analytic derivatives are the derivatives of q (central differences, step 1e-5 s:
    # truncation h² max|q'''| / 6 < 1e-9, rounding 1e-16 / h ~ 1e-11 rad/s; second: h² q''''/12,
    # rounding 1e-16 / h² ~ 1e-6 rad/s²)
    h = 1e-5
    tt = grid[(grid > h) & (grid < traj.duration - h)][::50]
    qp, qm, q0 = traj.sample_many(tt + h).q, traj.sample_many(tt - h).q, traj.sample_many(tt)
    np.testing.assert_allclose((qp - qm) / (2 * h), q0.dq, atol=1e-7)
    np.testing.assert_allclose((qp - 2 * q0.q + qm) / h**2, q0.ddq, atol=2e-3)
    assert np.all(np.abs((qp - qm) / (2 * h)) <= limits.velocity * (1 + 1e-6))
    # the exact extremes are the dense grid's (up to the grid)
    e = traj.extremes()
    assert np.all(e["dq_max"] <= limits.velocity) and np.all(e["ddq_max"] <= limits.acceleration)
    np.testing.assert_allclose(e["dq_max"], np.abs(s.dq).max(axis=0), rtol=1e-6, atol=1e-12)
    # from rest at the first pose to rest at the last
    for x in (0.0, traj.duration):
        z = traj.sample(x)
        np.testing.assert_allclose(z.dq, 0.0, atol=1e-12)
        np.testing.assert_allclose(z.ddq, 0.0, atol=1e-9)


def test_smoothed_path_stays_close_to_a_slow_recording():
    """A slow path (a 0.5 rad minimum-jerk step over 4 s, from rest to rest) plus 1 mrad white
    noise.  Tolerance 5e-4 rad from the noise-free path: the smoothing's bias is about
    q''''/ω_c⁴ = 0.70 rad/s⁴ / (4π rad/s)⁴ = 2.8e-5 rad; it passes white noise with a
    variance gain 2Δt f_c 3π/(8√2) ≈ 3.3e-3, leaving σ ≈ 6e-5 rad, ~2.3e-4 rad at 4σ.  At the
    ends the jerk steps from 0 (rest) to 0.47 rad/s³, a kink the low-pass rounds off by a fraction
    of q'''/ω_c³ = 2.4e-4 rad (measured 7e-5 rad): the noise-free path stays within 1e-4 rad, the
    noisy one within 2.6e-4 + 1e-4 rad, rounded up to 5e-4 rad."""
    t = np.arange(0.0, 4.0, 1e-3)
    c = 0.5 * (MODEL.lowerPositionLimit + MODEL.upperPositionLimit)
    true = c + 0.5 * smooth_step(t / 4.0)[1][:, None] * np.ones(MODEL.nv)
    lim = Limits.of(MODEL)
    clean = smooth_within_limits(t, true, lim)
    assert np.abs(clean.sample_many(t).q - true).max() < 1e-4
    traj = smooth_within_limits(t, true + np.random.default_rng(2).normal(0.0, 1e-3, true.shape), lim)
    assert traj.scale == pytest.approx(1.0, abs=1e-8)  # slow enough: not rescaled
    assert np.abs(traj.sample_many(t).q - true).max() < 5e-4


def test_smoothing_refuses_bad_input():
    t, q = _fast_recording()
    lim = Limits.of(MODEL)
    with pytest.raises(ym.ShapeError):
        smooth_within_limits(t, q[:, :3], lim)
    with pytest.raises(ym.OptionError, match="increasing"):
        smooth_within_limits(t[::-1], q, lim)
    with pytest.raises(ym.OptionError, match="cutoff"):
        smooth_within_limits(t, q, lim, cutoff=0.0)
    with pytest.raises(ym.OptionError, match="margin"):
        smooth_within_limits(t, q, lim, margin=10.0)
    with pytest.raises(ym.OptionError, match="knot spacings"):
        smooth_within_limits(t[:60], q[:60], lim)
    bad = q.copy()
    bad[7, 2] = math.nan
    with pytest.raises(ym.NonFiniteError, match="sample 7"):
        smooth_within_limits(t, bad, lim)


def test_limits_are_checked_where_they_are_made_and_used():
    """Limits that would not limit (a negative or zero velocity or acceleration bound, lower ≥
    upper, NaN) or do not fit the joints are refused, naming the field, the joint and the value —
    at construction, and again by smooth_within_limits (which once returned scale 1.0 for
    Limits(lo, hi, −v, a): the velocity limit not enforced)."""
    t, q = _fast_recording()
    lo, hi, v, a = Limits.of(MODEL)
    cases = [
        (lambda: Limits(lo, hi, -v, a), ym.OptionError, "limits.velocity: expected a bound > 0 [rad/s]"),
        (lambda: Limits(lo, hi, v, 0.0 * a), ym.OptionError, "limits.acceleration: expected a bound > 0"),
        (lambda: Limits(hi, lo, v, a), ym.OptionError, "expected lower < upper on every joint, got joint 0"),
        (lambda: Limits(lo, lo, v, a), ym.OptionError, "lower < upper"),
        (lambda: Limits(lo, hi, v[:3], a), ym.ShapeError, "'velocity': (3,)"),
        (lambda: Limits(lo, hi, v, np.full(5, math.nan)), ym.NonFiniteError, "limits.acceleration"),
        (lambda: Limits(lo, hi, v, "fast"), ym.ShapeError, "limits.acceleration"),
        (lambda: smooth_within_limits(t, q, (lo, hi, -v, a)), ym.OptionError, "limits.velocity"),
        (lambda: smooth_within_limits(t, q, Limits.of(MODEL)._replace(velocity=-v)), ym.OptionError,
         "limits.velocity"),
        (lambda: smooth_within_limits(t, q[:, :4], Limits.of(MODEL)), ym.ShapeError,
         "expected 4 values each"),
        (lambda: smooth_within_limits(t, q, "fast"), ym.OptionError, "limits: expected a Limits"),
        (lambda: Limits.of(MODEL, acceleration=-3.0), ym.OptionError, "acceleration"),
    ]  # fmt: skip
    for call, error, says in cases:
        with pytest.raises(error, match=re.escape(says)):
            call()
    traj = smooth_within_limits(t, q, Limits.of(MODEL))
    with pytest.raises(ym.ShapeError, match="expected 5 values each"):
        limit_margins(traj, Limits(lo[:4], hi[:4], v[:4], a[:4]))
    lim = Limits.of(MODEL)
    assert all(x.dtype == np.float64 for x in lim) and lim.lower is not MODEL.lowerPositionLimit


def test_recording_far_outside_the_limits_is_refused_not_clipped():
    """A recording with q = 50 rad on every joint (no pose of the arm) raised nothing: clipped to
    the bounds, it replayed a constant pose "stable".  Now a sample more than RECORD_TOLERANCE
    (the SafeController's default position_margin, 0.1 rad) outside a joint's limits is a
    LogError naming the joint, the sample and the value; a sample just beyond (end-stop noise) is
    still clipped into the margined range."""
    assert RECORD_TOLERANCE == inspect.signature(SafeController).parameters["position_margin"].default
    t = np.arange(0.0, 2.0, 1e-3)
    lim = Limits.of(MODEL)
    with pytest.raises(ym.LogError, match="outside its limits") as info:
        smooth_within_limits(t, np.full((t.size, MODEL.nv), 50.0), lim)
    assert info.value.field == "q" and "q = 50 rad" in str(info.value)
    rest = np.tile(setups.arm_pose(MODEL, [0.0, 30.0, 50.0, -60.0, 0.0]), (t.size, 1))
    for beyond, refused in ((0.09, False), (0.11, True)):
        q = rest.copy()
        q[1000:1200, 3] = lim.upper[3] + beyond
        if refused:
            with pytest.raises(ym.LogError, match=r"joint 3: sample 1000 .* 0\.11 rad outside"):
                smooth_within_limits(t, q, lim)
        else:
            s = smooth_within_limits(t, q, lim).sample_many(np.linspace(0.0, 2.0, 2001))
            assert s.q[:, 3].max() <= lim.upper[3] - POSITION_MARGIN
    with pytest.raises(ym.OptionError, match="tolerance"):
        smooth_within_limits(t, rest, lim, tolerance=-1.0)


# ---------------------------------------------------------------------------------- replay


def test_teach_scenario_records_smooths_and_replays_within_bounds():
    """The full scenario (10 s of hand guiding, replay under the adaptive controller with ±50 %
    weights).  Bounds, with their reasons:

    * replay joint error < 5e-3 rad: the adaptive controller's start-up error from ±50 % weights
      on the slow taught motion (measured 1.0e-3 rad; the 5 mm-per-rad tool lever makes it
      < 1 mm at the tool, the bound below);
    * tool error < 1 mm and replayed-vs-recorded tool path < 3 mm: the smoothing's 2 Hz low-pass
      takes off what the friction's stick-slip added to the guided motion and (f/f_c)⁴ ~ 0.4 % of
      the ~10 cm legs at their ~0.5 Hz (measured 0.85 mm);
    * the limits: velocity and acceleration ratios ≤ 1, the position margin kept.
    """
    m = scenarios.run_scenario("teach", progress=False).metrics
    assert m["stable"] and m["record_stable"], m
    assert m["replay_max_joint_error_rad"] < 5e-3
    assert m["replay_max_tool_error_m"] < 1e-3
    assert m["smoothing_max_deviation_m"] < 3e-3 and m["path_max_error_m"] < 3e-3
    assert max(m["velocity_ratio"]) <= 1.0 and max(m["acceleration_ratio"]) <= 1.0
    assert min(m["position_margin_rad"]) >= POSITION_MARGIN
    assert m["torque_limit_violations"] == 0 and m["hand_peak_force_N"] > 1.0


# ------------------------------------------------------------------------------------ tool


def _synthetic_log(path: Path) -> Path:
    t = np.arange(0.0, 2.0, 1e-3)
    q = np.tile(setups.arm_pose(MODEL, [0.0, 30.0, 50.0, -60.0, 0.0]), (t.size, 1))
    q[:, 0] += 0.2 * np.sin(np.pi * t / 2.0) ** 2
    np.savez(path, t=t, q=q)
    return path


def test_tool_replays_any_log_with_t_and_q(tmp_path):
    log = _synthetic_log(tmp_path / "mine.npz")
    assert main(["replay", str(log), "--out", str(tmp_path / "out"), "--perturb", "0"]) == 0
    r = json.loads((tmp_path / "out" / "result.json").read_text())
    assert r["stable"] and r["replay_max_joint_error_rad"] < 1e-3
    assert max(r["velocity_ratio"]) <= 1 and max(r["acceleration_ratio"]) <= 1
    assert len(r["position_margin_rad"]) == 5 and r["time_scale"] >= 1.0
    assert (tmp_path / "out" / "log.npz").exists()


def test_tool_records_a_log_the_replay_reads(tmp_path):
    assert main(["record", "--out", str(tmp_path / "rec"), "--duration", "1.0"]) == 0
    z = np.load(tmp_path / "rec" / "log.npz")
    assert z["q"].shape == (1000, 5) and z["hand_force"].shape == (1000, 3)
    assert json.loads((tmp_path / "rec" / "result.json").read_text())["controller"] == "gravity"


@pytest.mark.parametrize("args, says", [
    (["replay", "{tmp}/missing.npz", "--out", "{tmp}/o"], "no such log file"),
    (["replay", "{tmp}/only_t.npz", "--out", "{tmp}/o"], "'q'"),
    (["replay", "{tmp}/mine.npz", "--out", "{tmp}/o", "--cutoff", "-1"], "--cutoff"),
    (["replay", "{tmp}/mine.npz", "--out", "{tmp}/o", "--plant", "gazebo"], "--plant"),
    (["record"], "--out"),
    (["record", "--out", "{tmp}/r", "--seed", "-1"], "argument --seed: expected an integer >= 0, got '-1'"),
    (["replay", "{tmp}/mine.npz", "--out", "{tmp}/o", "--seed", "x"], "argument --seed: expected an integer"),
    (["record", "--out", "{tmp}/r", "--period", "1"], "argument --period: expected a control period in"),
    (["replay", "{tmp}/mine.npz", "--out", "{tmp}/o", "--period", "0"], "argument --period"),
    (["replay", "{tmp}/far.npz", "--out", "{tmp}/o"], "far.npz: field 'q': joint 2: sample 0"),
    (["replay", "{tmp}/renamed.npz", "--out", "{tmp}/o"], "renamed.npz: "),  # a .npy renamed
    (["replay", "{tmp}/text_q.npz", "--out", "{tmp}/o"], "text_q.npz: field 'q': "),  # q as strings
    (["replay", "{tmp}/text_t.npz", "--out", "{tmp}/o"], "text_t.npz: field 't': "),
])  # fmt: skip
def test_tool_user_errors_exit_2_with_one_line(tmp_path, capsys, args, says):
    np.savez(tmp_path / "only_t.npz", t=np.arange(10.0))
    z = np.load(_synthetic_log(tmp_path / "mine.npz"))
    np.save(tmp_path / "array.npy", z["q"])
    (tmp_path / "array.npy").rename(tmp_path / "renamed.npz")
    np.savez(tmp_path / "text_q.npz", t=z["t"], q=z["q"].astype(str))
    np.savez(tmp_path / "text_t.npz", t=z["t"].astype(str), q=z["q"])
    far = np.arange(0.0, 2.0, 1e-3)
    np.savez(tmp_path / "far.npz", t=far, q=np.full((far.size, 5), 50.0))  # q = 50 rad: no pose
    try:
        rc = main([a.format(tmp=tmp_path) for a in args])
    except SystemExit as exc:  # argparse's usage errors
        rc = exc.code
    lines = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and says in lines[0], lines


def test_tool_script_reports_a_bad_log_in_one_line_without_traceback(tmp_path):
    p = subprocess.run([sys.executable, str(TOOL), "replay", str(tmp_path / "nothing.npz"), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, timeout=120)  # fmt: skip
    assert p.returncode == 2 and "Traceback" not in p.stderr
    missing = tmp_path / "nothing.npz"
    assert p.stderr.strip().splitlines() == [f"youbot teach: error: {missing}: no such log file"]


# ------------------------------------------------------------------- limits that stay limits


def _run(argv: list[str], capsys) -> tuple[int, list[str]]:
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        rc = exc.code
    return rc, capsys.readouterr().err.strip().splitlines()


def test_a_given_limit_may_only_tighten_the_models(tmp_path, capsys):
    """``--vmax 1000 --amax 100`` replayed at 3 rad/s against the URDF's 1.57 rad/s, exit 0, and
    reported velocity_ratio 0.003 (of the user's 1000).  Now a value above the model's limit (the
    URDF's velocity limit; the toolkit's ACCELERATION_LIMIT, the model has none) is exit 2 and one
    line giving the model's limit, in the tool and in the library."""
    log = _synthetic_log(tmp_path / "mine.npz")
    v_model = float(MODEL.velocityLimit[0])
    for extra, says in ((["--vmax", "1000", "--amax", "100"], f"--vmax: velocity limit 1000 rad/s is above "
                         f"the model's {v_model:.8g} rad/s"),
                        (["--vmax", "1.5708"], "above the model's 1.5707963 rad/s (joint 'arm_joint_1'"),
                        (["--amax", "100"], f"--amax: acceleration limit 100 rad/s² is above the toolkit's "
                         f"{ACCELERATION_LIMIT:g} rad/s²")):  # fmt: skip
        rc, lines = _run(["replay", str(log), "--out", str(tmp_path / "o"), *extra], capsys)
        assert rc == 2 and len(lines) == 1 and says in lines[0], (extra, lines)
    assert not (tmp_path / "o").exists()
    with pytest.raises(ym.OptionError, match="above the model's"):
        Limits.of(MODEL, velocity=2 * v_model)
    with pytest.raises(ym.OptionError, match="above the toolkit's 3 rad/s²"):
        Limits.of(MODEL, acceleration=3.5)
    lim = Limits.of(MODEL)
    t = np.arange(0.0, 2.0, 1e-3)
    q = np.tile(setups.arm_pose(MODEL, [0.0, 30.0, 50.0, -60.0, 0.0]), (t.size, 1))
    for looser in (lim._replace(velocity=2 * lim.velocity), lim._replace(acceleration=2 * lim.acceleration),
                   lim._replace(upper=lim.upper + 1.0)):  # fmt: skip
        with pytest.raises(ym.OptionError, match="may only tighten them"):
            repeat(t, q, ym.load("fixed"), limits=looser)


def test_replay_ratios_are_measured_against_the_models_limits(tmp_path):
    """A tighter ``--vmax`` is obeyed, and the reported ratios are of the model's limits: the
    velocity ratio times the URDF limit is the replayed reference's own top speed (read from the
    replay's log, every control period), not that speed over the user's value."""
    log = _synthetic_log(tmp_path / "mine.npz")  # joint 0 at up to 0.31 rad/s: 0.1 rad/s slows it
    assert main(["replay", str(log), "--out", str(tmp_path / "o"), "--perturb", "0", "--vmax", "0.1",
                 "--amax", "2"]) == 0  # fmt: skip
    r = json.loads((tmp_path / "o" / "result.json").read_text())
    dq_d = np.load(tmp_path / "o" / "log.npz")["dq_d"]
    ddq_d = np.load(tmp_path / "o" / "log.npz")["ddq_d"]
    top, top_a = np.nanmax(np.abs(dq_d), axis=0), np.nanmax(np.abs(ddq_d), axis=0)
    assert r["time_scale"] > 1.2 and top[0] == pytest.approx(0.1, rel=1e-3)  # the bound binds
    np.testing.assert_allclose(np.array(r["velocity_ratio"]) * MODEL.velocityLimit, top, rtol=1e-3, atol=1e-9)
    np.testing.assert_allclose(np.array(r["acceleration_ratio"]) * ACCELERATION_LIMIT, top_a, rtol=2e-2,
                               atol=1e-9)  # fmt: skip
    assert r["model_velocity_limit_rad_s"] == MODEL.velocityLimit.tolist()
    assert r["velocity_limit_rad_s"] == [0.1] * 5 and r["acceleration_limit_rad_s2"] == [2.0] * 5


def test_huge_runs_are_refused_before_any_work(tmp_path, capsys, monkeypatch):
    """``teach record --duration 86400`` and ``teach replay --knot-spacing 1e-9`` ended in a
    MemoryError.  Now the memory is estimated first (control periods × BYTES_PER_SAMPLE, knots ×
    BYTES_PER_KNOT) and a run above MEMORY_BUDGET (2 GB) is exit 2 and one line, at once;
    ``--force`` goes past the budget."""
    log = _synthetic_log(tmp_path / "mine.npz")
    out = tmp_path / "o"
    cases = [
        (["record", "--out", str(out), "--duration", "86400"],
         f"86400001 × 1.2 kB is about {86400001 * BYTES_PER_SAMPLE / 1e9:.3g} GB of memory, more than the "
         "2 GB"),
        (["replay", str(log), "--out", str(out), "--knot-spacing", "1e-9"], "knot spacing 1e-09 s"),
        (["replay", str(log), "--out", str(out), "--knot-spacing", "1e-320"], "knot spacing"),
        (["replay", str(log), "--out", str(out), "--vmax", "1e-9"], "replay of"),  # time scale ~3e8
    ]  # fmt: skip
    for argv, says in cases:
        start = time.perf_counter()
        rc, lines = _run(argv, capsys)
        assert rc == 2 and len(lines) == 1 and says in lines[0] and "memory budget" in lines[0], (argv, lines)
        assert time.perf_counter() - start < 20.0 and not out.exists()
    assert MEMORY_BUDGET == 2e9 and BYTES_PER_SAMPLE * 1.6e6 < MEMORY_BUDGET  # 26 min at 1 kHz fit
    # --force lifts the budget (here made tiny, so that a 0.5 s recording exceeds it)
    monkeypatch.setattr(teach_module, "MEMORY_BUDGET", 1e4)
    rc, lines = _run(["record", "--out", str(out), "--duration", "0.5"], capsys)
    assert rc == 2 and "more than the 10 kB memory budget" in lines[0], lines
    assert main(["record", "--out", str(out), "--duration", "0.5", "--force"]) == 0
    # the library's own checks, with their budget argument
    t, q = _fast_recording()
    with pytest.raises(ym.OptionError, match="memory budget"):
        smooth_within_limits(t, q, Limits.of(MODEL), memory_budget=1e4)  # 81 knots × 1 kB
    assert smooth_within_limits(t, q, Limits.of(MODEL), memory_budget=math.inf).scale > 1.0
    with pytest.raises(ym.OptionError, match="memory_budget: expected a number of bytes > 0"):
        check_memory(1, 1, "x", math.nan)
