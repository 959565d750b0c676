"""The fast paths of the control loop compute what the plain ones do; the kernel contract."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.core import fastpath
from control.core.adaptive import AdaptiveController
from control.experiments.scenarios import frantic_reference
from control.sim.plants import PinocchioPlant
from control.sim.simulation import SimConfig, simulate
from youbot_model import dynamics as dy
from youbot_model.perturb import perturbed_model


class _ScalarOnly:
    """A reference without ``sample_many``: the loop samples it period by period."""

    def __init__(self, ref):
        self.ref = ref

    def sample(self, t):
        return self.ref.sample(t)


class _PerStepPoses(PinocchioPlant):
    """A Pinocchio plant whose tool pose the loop must query every period."""

    tool_poses = None


def _run(plant, reference, **config):
    model = plant.true_model
    ctrl = AdaptiveController(model, init=perturbed_model(model, 0.5, 0))
    return simulate(plant, ctrl, reference, SimConfig(duration=0.6, progress=False, **config)).log


def test_block_sampled_reference_and_post_run_poses_match_the_per_period_loop():
    robot = ym.load()
    ref = frantic_reference(robot.model)
    fast = _run(PinocchioPlant(robot), ref)
    plain = _run(_PerStepPoses(robot), _ScalarOnly(ref))
    assert fast.keys() == plain.keys()
    for key in ("q_d", "dq_d", "ddq_d"):  # vectorised and scalar sampling agree to rounding
        np.testing.assert_allclose(fast[key], plain[key], rtol=0, atol=2e-15)
    for key in ("q", "dq", "tool_pos", "tool_rot", "tool_pos_d", "tool_rot_d"):
        np.testing.assert_allclose(fast[key], plain[key], rtol=0, atol=1e-12)
    for key in ("tau", "tau_inertia", "tau_coriolis", "tau_gravity", "tau_friction", "tau_feedback"):
        np.testing.assert_allclose(fast[key], plain[key], rtol=0, atol=1e-9)
    # with the same (scalar) reference the post-run poses are the per-period ones, exactly
    same = _run(PinocchioPlant(robot), _ScalarOnly(ref))
    for key in plain:
        assert np.array_equal(same[key], plain[key], equal_nan=True), key


def test_jittered_loop_still_samples_period_by_period():
    robot = ym.load()
    ref = frantic_reference(robot.model)
    a = _run(PinocchioPlant(robot), ref, jitter=2e-4, seed=3)
    b = _run(PinocchioPlant(robot), _ScalarOnly(ref), jitter=2e-4, seed=3)
    for key in a:
        assert np.array_equal(a[key], b[key], equal_nan=True), key


def test_tool_poses_are_the_tool_pose_at_each_configuration():
    robot = ym.load()
    plant = PinocchioPlant(robot)
    rng = np.random.default_rng(0)
    Q = ym.pose("candle", robot.model) + rng.normal(0, 0.3, (5, 5))
    pos, rot = plant.tool_poses(Q)
    for q, p, R in zip(Q, pos, rot, strict=True):
        plant.reset(q)
        T = plant.tool_pose()
        assert np.array_equal(T[:3, 3], p) and np.array_equal(T[:3, :3], R)
    with pytest.raises(ym.ShapeError):
        plant.tool_poses(Q[:, :4])


@pytest.mark.parametrize("record", [False, True])
def test_adaptive_step_accepts_lists_and_other_dtypes_like_arrays(record):
    model = ym.load().model
    rng = np.random.default_rng(1)
    q = ym.pose("capture_start", model)
    args = (q, rng.normal(0, 0.2, 5), q + 1e-4, rng.normal(0, 0.2, 5), rng.normal(0, 0.2, 5))
    a = AdaptiveController(model, record_subnets=record)
    b = AdaptiveController(model, record_subnets=record)
    tau_a = a.torque(*args, 1e-3)
    tau_b = b.torque(*(x.tolist() for x in args), np.float64(1e-3))  # (the checked slow path)
    assert np.array_equal(tau_a, tau_b) and np.array_equal(a.weights_vector, b.weights_vector)


def test_saturated_step_masks_the_update_of_the_saturated_joints_only():
    model = ym.load().model
    data = model.createData()
    q = ym.pose("capture_start", model)
    dq, dq_d, ddq_d = np.zeros(5), np.zeros(5), np.zeros(5)
    q_d = q.copy()
    q_d[1] += 0.5  # only joint 2's demand exceeds its limit
    ctrl = AdaptiveController(model, projection=None)
    w0 = ctrl.weights_vector.copy()
    ctrl.torque(q, dq, q_d, dq_d, ddq_d, 1e-3)
    sat = ctrl.info.saturated
    assert sat[1] and not sat.all()
    r = np.where(sat, 0.0, ctrl.info.r)
    lam = ctrl.gains.lam
    Y = dy.slotine_li_regressor(model, data, q, dq, dq_d + lam * (q_d - q), ddq_d + lam * (dq_d - dq))
    Y_F = np.hstack([np.diag(dq_d), np.diag(np.tanh(dq_d / ctrl.options.coulomb_width))])
    grad = np.concatenate([Y.T @ r, Y_F.T @ r])
    expected = w0 + 1e-3 * ctrl.gamma_vector * (grad - ctrl.options.kappa * np.linalg.norm(r) * w0)
    np.testing.assert_allclose(ctrl.weights_vector, expected, rtol=1e-12, atol=1e-15)
    assert np.all(np.abs(ctrl.info.tau) <= model.effortLimit)


def test_crba_of_the_python_bindings_is_full_and_symmetric():
    """The adaptive controller relies on it (else it symmetrises the upper triangle)."""
    model = ym.load("planar").model
    data = model.createData()
    M = pin.crba(model, data, pin.neutral(model) + 0.3)
    assert np.array_equal(M, M.T) and np.all(np.diag(M) > 0)
    assert AdaptiveController(model)._crba_full


# ------------------------------------------------------------------------- the kernel contract


def test_the_kernel_contract_is_the_same_on_both_sides():
    """Every constant the extension exports (flag bits, output layout, mode codes, sizes, joint
    type codes) equals the Python side's: what control.core.fastpath exposes and its fallbacks
    for a build without the extension.  Run whenever the extension is built, also with
    YOUBOT_FASTPATH=0 (the constants are read even when the kernels are not used)."""
    compiled = fastpath.compiled_constants()
    if compiled is None:
        pytest.skip(fastpath.REASON)
    types = compiled.pop("JOINT_TYPES")
    assert types == fastpath.JOINT_TYPES == fastpath.FALLBACK_JOINT_TYPES
    assert set(compiled) == set(fastpath.FALLBACK_CONSTANTS)
    for name, value in compiled.items():
        assert getattr(fastpath, name) == value == fastpath.FALLBACK_CONSTANTS[name], name
        assert name in fastpath.__all__


_WITHOUT_EXTENSION = """
import sys
sys.modules["control.core.fastpath._ext"] = None  # import fails: a build without the extension
import numpy as np, youbot_model as ym
from control.core import fastpath
from control.core.adaptive import AdaptiveController
from control.core.guidance import JacobianGuidance
from control.core.loop import CartesianLoop
from control.core.trajectories import CartesianSample
from control.sim.plants import PinocchioPlant
assert fastpath.ext is None and not fastpath.available() and fastpath.compiled_constants() is None
assert all(getattr(fastpath, k) == v for k, v in fastpath.FALLBACK_CONSTANTS.items())
assert fastpath.JOINT_TYPES == fastpath.FALLBACK_JOINT_TYPES
robot = ym.load()
loop = CartesianLoop(JacobianGuidance(robot), AdaptiveController(robot.model))
plant = PinocchioPlant(robot)
assert not (loop.compiled or plant.compiled)
q = ym.POSES["capture_start"]
plant.reset(q)
T = plant.tool_pose()
s = CartesianSample(T[:3, 3] + 0.01, T[:3, :3], *np.zeros((4, 3)))
tau = loop.step(q, np.zeros(5), s, 1e-3)
plant.step(tau, 1e-3)
print(np.isfinite(tau).all() and np.isfinite(plant.q).all(), loop.guidance_result.status)
"""


def test_the_python_code_runs_without_the_extension():
    """With the extension missing, the constants are the documented fallbacks and the loop, the
    guidance, the controller and the plant run their Python code."""
    out = subprocess.run([sys.executable, "-c", _WITHOUT_EXTENSION], check=True, capture_output=True,
                         text=True).stdout.split()  # fmt: skip
    assert out[0] == "True"

