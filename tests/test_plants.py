"""control.sim.plants: the Pinocchio and MuJoCo plants against references and against each other.

References: a fine-step RK4 of ``pinocchio.aba`` (friction-free), energy conservation, static
equilibria computed from Pinocchio's gravity and Jacobians, closed-form steady sliding speeds.
Everything is seeded or deterministic; runs that need "no end stops" start from a configuration
where the arm hangs down (a stable equilibrium out of the URDF ranges, fine for Pinocchio, which
has no limits, and for MuJoCo with its limit constraints disabled for that test).
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.core import fastpath
from control.sim import plants
from control.sim.plants import MuJoCoPlant, PinocchioPlant, make_plant
from control.sim.plants.friction import STRIBECK_STATIC_RATIO, STRIBECK_VELOCITY, FrictionLaw
from youbot_model.exceptions import (
    DescriptionError,
    NonFiniteError,
    OptionError,
    ShapeError,
    UnknownNameError,
    YoubotError,
)

mujoco = pytest.importorskip("mujoco")

KINDS = ("pinocchio", "mujoco")
DT = 1e-3
G = 9.81
#: A configuration well inside every joint range, away from singularities.
DQ_POSE = np.array([0.3, 0.4, -0.3, 0.2, 0.1])
#: Joint 2 turned by π from the candle: the arm hangs down (stable, no end stop reached).
HANG = np.array([0.2, 0.1 - np.pi, 0.2, -0.3, 0.2])


@functools.cache
def _robot():
    return ym.load()


def _q0() -> np.ndarray:
    return ym.pose("candle", _robot().model) + DQ_POSE


def _gravity(q) -> np.ndarray:
    model = _robot().model
    return pin.computeGeneralizedGravity(model, model.createData(), np.asarray(q))


def _jacobian(q, frame: str = ym.TOOL_FRAME) -> np.ndarray:
    model = _robot().model
    data = model.createData()
    return pin.computeFrameJacobian(model, data, q, model.getFrameId(frame), pin.LOCAL_WORLD_ALIGNED)


def _plant(kind: str, **options) -> plants.Plant:
    key = {"substep": "max_substep" if kind == "pinocchio" else "timestep"}
    options = {key.get(k, k): v for k, v in options.items()}
    return make_plant(kind, _robot(), **options)


def _no_limits(plant: plants.Plant) -> None:
    if isinstance(plant, MuJoCoPlant):
        plant.mj_model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)


def _run(plant: plants.Plant, tau, duration: float, dt: float = DT) -> None:
    for _ in range(round(duration / dt)):
        plant.step(tau if not callable(tau) else tau(plant), dt)


# --------------------------------------------------------------------------------- interface


@pytest.mark.parametrize("kind", KINDS)
def test_interface_state_and_copies(kind):
    p = _plant(kind)
    assert p.kind == kind and p.nv == 5 and p.joint_names == ym.ARM_JOINTS
    q0, v0 = _q0(), np.array([0.1, -0.2, 0.3, -0.1, 0.2])
    p.reset(q0, v0)
    assert p.t == 0.0
    np.testing.assert_array_equal(p.q, q0)
    np.testing.assert_array_equal(p.dq, v0)
    p.q[0] += 1.0  # copies: writing into them does not move the plant
    p.dq[0] += 1.0
    np.testing.assert_array_equal(p.q, q0)
    for _ in range(3):
        p.step(_gravity(p.q), DT)
    assert p.t == pytest.approx(3 * DT, abs=1e-15)
    p.reset(q0)
    np.testing.assert_array_equal(p.dq, np.zeros(5))
    assert p.t == 0.0
    assert isinstance(p.true_model, pin.Model)


def test_make_plant_rejects_unknown_kind_and_options():
    with pytest.raises(UnknownNameError) as info:
        make_plant("bullet", _robot())
    assert info.value.valid == plants.KINDS
    with pytest.raises(OptionError):
        make_plant("pinocchio", _robot(), timestep=1e-3)  # a MuJoCo option
    with pytest.raises(UnknownNameError):
        make_plant("mujoco", _robot(), integrator="verlet")


@pytest.mark.parametrize("kind", KINDS)
def test_inputs_are_validated_and_state_is_kept(kind):
    p = _plant(kind)
    q0 = _q0()
    p.reset(q0)
    tau = _gravity(q0)
    bad_tau = [np.zeros(4), np.zeros((5, 1)), "abc", [1.0, 2.0, np.nan, 0.0, 0.0], np.full(5, np.inf)]
    errors = [ShapeError, ShapeError, ShapeError, NonFiniteError, NonFiniteError]
    for bad, err in zip(bad_tau, errors, strict=True):
        with pytest.raises(err):
            p.step(bad, DT)
    for dt in (0.0, -1e-3, np.nan, np.inf, 10.0, "1ms", None):
        with pytest.raises(OptionError):
            p.step(tau, dt)
    with pytest.raises(ShapeError):
        p.reset(np.zeros(4))
    with pytest.raises(NonFiniteError):
        p.reset(q0, np.full(5, np.nan))
    with pytest.raises(ShapeError):
        p.set_external_torque(np.zeros(6))
    with pytest.raises(NonFiniteError):
        p.set_external_wrench(ym.TOOL_FRAME, [np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(ShapeError):
        p.set_external_wrench(ym.TOOL_FRAME, np.zeros(3))
    with pytest.raises(UnknownNameError):
        p.set_external_wrench("no_such_frame", np.zeros(6))
    for mass in (0.0, -0.5, np.nan):
        with pytest.raises(OptionError):
            p.add_payload(mass)
    with pytest.raises(UnknownNameError):
        p.add_payload(0.5, frame="no_such_frame")
    with pytest.raises(ShapeError):
        p.add_payload(0.5, com_offset=(0.0, 0.0))
    for scale in (-1.0, np.nan, "x"):
        with pytest.raises(OptionError):
            p.friction_scale = scale
    assert all(issubclass(e, YoubotError) for e in errors)
    np.testing.assert_array_equal(p.q, q0)  # nothing above moved the plant
    assert p.t == 0.0 and p.payload is None and p.friction_scale == 1.0


@pytest.mark.parametrize("kind", KINDS)
def test_absurd_torque_raises_and_keeps_the_state(kind, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its "simulation is unstable" to ./MUJOCO_LOG.TXT
    p = _plant(kind, friction_scale=0.0)
    q0 = _q0()
    p.reset(q0)
    with pytest.raises(NonFiniteError):
        p.step(np.full(5, 1e308), DT)
    np.testing.assert_array_equal(p.q, q0)
    np.testing.assert_array_equal(p.dq, np.zeros(5))
    p.step(_gravity(q0), DT)  # still usable
    assert np.all(np.isfinite(p.q))


def test_constructor_options_are_validated():
    robot = _robot()
    for bad in ({"substeps": 0}, {"substeps": 2.5}, {"coulomb_width": 0.0}, {"max_substep": -1.0},
                {"friction_scale": -1.0}, {"max_newton": 0}):  # fmt: skip
        with pytest.raises(OptionError):
            PinocchioPlant(robot, **bad)
    for bad in ({"timestep": 0.0}, {"noslip_iterations": -1}):
        with pytest.raises(OptionError):
            MuJoCoPlant(robot, **bad)
    with pytest.raises(OptionError):
        MuJoCoPlant(robot.model)  # a bare Model has no URDF to give MuJoCo
    with pytest.raises(OptionError):
        PinocchioPlant(42)


def test_mujoco_plant_refuses_a_urdf_of_another_robot():
    with pytest.raises(DescriptionError, match="joints differ"):
        MuJoCoPlant(ym.load(base="yaw"), urdf=ym.urdf_path("fixed"))
    with pytest.raises(DescriptionError, match="differs from the Pinocchio model"):
        MuJoCoPlant(ym.load(gripper=True), urdf=ym.urdf_path("fixed", gripper=False))


@pytest.mark.parametrize("base", ym.BASES)
def test_mujoco_plant_loads_every_base_from_the_robot_or_the_urdf(base):
    robot = ym.load(base=base)
    for source in (robot, robot.variant.urdf):
        p = MuJoCoPlant(source)
        assert p.joint_names == tuple(robot.model.names[1:])
    fingers = MuJoCoPlant(ym.load(base=base, fingers=True))  # fingers kept as joints
    assert fingers.nv == robot.model.nv + 2


# ------------------------------------------------------------------------------ integration


def _rk4_reference(q0, v0, tau, duration: float, h: float = 5e-5,
                   wrench: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Fine-step RK4 of q̈ = aba(q, q̇, τ + J(q)ᵀ w) (friction-free, τ constant; w a constant
    world-aligned wrench [N, N·m] at the tool frame, J its LOCAL_WORLD_ALIGNED Jacobian) [rad, rad/s]."""
    model = _robot().model
    data = model.createData()
    n = model.nv

    def f(x):
        t = tau if wrench is None else tau + _jacobian(x[:n]).T @ wrench
        return np.concatenate([x[n:], pin.aba(model, data, x[:n], x[n:], t)])

    x = np.concatenate([q0, v0])
    for _ in range(round(duration / h)):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x[:n], x[n:]


@functools.cache
def _short_run():
    """A 0.2 s friction-free run: the arm falls from near the candle (velocities up to 9 rad/s)."""
    q0 = ym.pose("candle", _robot().model) + np.array([0.2, -0.3, 0.4, -0.3, 0.2])
    v0 = np.array([0.3, -0.4, 0.5, -0.6, 0.8])
    tau = _gravity(q0) + np.array([0.3, -0.2, 0.1, 0.05, 0.01])
    return q0, v0, tau, _rk4_reference(q0, v0, tau, 0.2)


@pytest.mark.parametrize(("kind", "order", "tol_1ms"), [("pinocchio", 2, 2e-5), ("mujoco", 1, 1e-2)])
def test_friction_free_run_converges_to_rk4_with_the_expected_order(kind, order, tol_1ms):
    """Measured q errors after 0.2 s: Pinocchio 6.3e-6, 1.6e-6, 3.9e-7 rad at h = 1, 0.5,
    0.25 ms (second order); MuJoCo implicitfast 5.6e-3, 2.8e-3, 1.4e-3 rad (first order)."""
    q0, v0, tau, (q_ref, v_ref) = _short_run()
    errors = []
    for h in (1e-3, 5e-4, 2.5e-4):
        p = _plant(kind, friction_scale=0.0, substep=h)
        p.reset(q0, v0)
        _run(p, tau, 0.2)
        errors.append(np.abs(p.q - q_ref).max())
        assert np.abs(p.dq - v_ref).max() < 50 * tol_1ms * h / 1e-3
    assert errors[0] < tol_1ms
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    np.testing.assert_allclose(ratios, 2.0**order, rtol=0.1)


def test_plants_agree_with_each_other_when_friction_free():
    q0, v0, tau, (q_ref, _) = _short_run()
    runs = []
    for kind in KINDS:
        p = _plant(kind, friction_scale=0.0, substep=1e-4)
        p.reset(q0, v0)
        _run(p, tau, 0.2)
        runs.append(p.q)
    assert np.abs(runs[0] - runs[1]).max() < 2e-3  # MuJoCo's first-order error at 0.1 ms
    assert np.abs(runs[0] - q_ref).max() < 2e-7


def test_python_reference_with_a_wrench_converges_to_rk4():
    """The wrench path (Python only: the kernel takes no wrench) in motion: a constant tool wrench
    on the falling arm, against a fine RK4 of aba(q, q̇, τ + J(q)ᵀ w); the plant is second order
    (its error at h = 0.25 ms is a quarter of that at 0.5 ms, within 10 %)."""
    q0, v0, tau, _ = _short_run()
    w = np.array([4.0, -3.0, 6.0, 0.2, -0.1, 0.3])
    q_ref, _ = _rk4_reference(q0, v0, tau, 0.2, wrench=w)
    errors = []
    for h in (5e-4, 2.5e-4):
        p = _plant("pinocchio", friction_scale=0.0, substep=h)
        p.reset(q0, v0)
        p.set_external_wrench(ym.TOOL_FRAME, w)
        _run(p, tau, 0.2)
        errors.append(np.abs(p.q - q_ref).max())
    effect = np.abs(q_ref - _rk4_reference(q0, v0, tau, 0.2)[0]).max()  # what the wrench moves
    assert effect > 1e-2 and errors[1] < 1e-4, (effect, errors)  # a wrong wrench: errors ~ effect
    np.testing.assert_allclose(errors[0] / errors[1], 4.0, rtol=0.1)


@pytest.mark.skipif(not fastpath.available(), reason=fastpath.REASON or "no kernels")
def test_python_reference_and_compiled_kernel_agree():
    """The plant's two implementations, the Python reference and the compiled kernel, are the same
    scheme (the kernel takes no external wrench: an external torque here)."""
    q0 = _q0()
    runs = []
    for fast in (True, False):
        p = PinocchioPlant(_robot(), max_substep=5e-4, fast=fast)
        assert p.compiled == fast
        p.reset(q0, np.array([0.3, -0.3, 0.02, -0.5, 0.01]))
        p.set_external_torque([0.1, 0.0, -0.1, 0.0, 0.05])
        _run(p, lambda p: _gravity(p.q) + 0.6 * np.sin(40 * p.t + np.arange(5)), 0.3)
        runs.append(np.concatenate([p.q, p.dq]))
    np.testing.assert_allclose(runs[0], runs[1], rtol=0, atol=1e-12)


def _friction_model(mode: str) -> pin.Model:
    """The youBot arm with the friction of ``mode``: the URDF's (``"coulomb"``, ``"stribeck"``),
    viscous only, or none."""
    model = _robot().model.copy()
    if mode in ("viscous", "none"):
        model.friction = np.zeros(model.nv)
    if mode == "none":
        model.damping = np.zeros(model.nv)
    return model


FRICTION_MODES = ("coulomb", "stribeck", "viscous", "none")


def _sech2(x):
    """sech² x = 4 e^(−2|x|) / (1 + e^(−2|x|))², without overflow."""
    e = np.exp(-2.0 * np.abs(x))
    return 4.0 * e / (1.0 + e) ** 2


@pytest.mark.parametrize("mode", FRICTION_MODES)
def test_friction_torque_is_the_friction_law(mode):
    """The plant's friction torque is FrictionLaw.torque, the closed forms of the module docstring
    of control.sim.plants.friction; its implicit terms are F and h ∂F/∂q̇ at the linearisation point."""
    model = _friction_model(mode)
    law_name = "stribeck" if mode == "stribeck" else "coulomb"
    p = PinocchioPlant(model, friction=law_name)
    law = p.true_friction
    assert isinstance(law, FrictionLaw) and law.law == law_name
    d, f, w = model.damping, model.friction, p.coulomb_width
    v = np.array([0.3, -2e-3, 4e-4, -0.05, 1.0])
    g = f
    if mode == "stribeck":
        g = f + (STRIBECK_STATIC_RATIO - 1.0) * f * np.exp(-((v / STRIBECK_VELOCITY) ** 2))
    F = d * v + g * np.tanh(v / w)
    np.testing.assert_allclose(p.friction_torque(v), F, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(law.torque(v), F, rtol=1e-14, atol=1e-15)
    h = 1e-3
    arm, F0 = law.implicit_terms(v, v, law.level(v), h)
    np.testing.assert_allclose(F0, F, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(arm, h * (d + g / w * _sech2(v / w)), rtol=1e-12, atol=1e-18)
    vk = v + np.array([1e-4, -1e-3, 2e-4, 0.0, -0.5])
    arm_k, F_k = law.implicit_terms(v, vk, law.level(v), h)  # F(v_k) + D_k (v − v_k), the level fixed
    D_k = d + g / w * _sech2(vk / w)
    np.testing.assert_allclose(F_k, d * vk + g * np.tanh(vk / w) + D_k * (v - vk), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(arm_k, h * D_k, rtol=1e-12, atol=1e-18)


@pytest.mark.skipif(not fastpath.available(), reason=fastpath.REASON or "no kernels")
@pytest.mark.parametrize("mode", FRICTION_MODES)
def test_friction_law_of_the_python_reference_is_the_compiled_kernels(mode):
    """Every friction mode of the kernel (control.core.fastpath: PlantKernel) against the Python
    reference, which uses FrictionLaw: velocities that cross zero and stick (the Newton path at
    the kink of tanh), substeps of a 2.5 ms period, a friction scale change."""
    model = _friction_model(mode)
    law_name = "stribeck" if mode == "stribeck" else "coulomb"
    plants = [PinocchioPlant(model, fast=fast, friction=law_name) for fast in (True, False)]
    assert [p.compiled for p in plants] == [True, False]
    rng = np.random.default_rng(21)
    q0 = _q0()
    for p in plants:
        p.reset(q0, np.array([0.05, -0.02, 0.3, -0.01, 0.002]))
    g = _gravity(q0)
    for k in range(400):
        tau = g + rng.normal(0, 0.4, 5) * (k % 40 < 20)
        if k == 200:
            for p in plants:
                p.friction_scale = 1.7
        for p in plants:
            p.step(tau, 2.5e-3 if k % 3 == 0 else 1e-3)
    fast, slow = plants
    np.testing.assert_allclose(fast.q, slow.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.dq, slow.dq, rtol=0, atol=1e-7)


def test_substeps_option_fixes_the_number_of_substeps():
    q0, v0, tau, _ = _short_run()
    a = PinocchioPlant(_robot(), substeps=4, friction_scale=0.0)
    b = PinocchioPlant(_robot(), max_substep=2.5e-4, friction_scale=0.0)
    for p in (a, b):
        p.reset(q0, v0)
        _run(p, tau, 0.05)
    np.testing.assert_array_equal(a.q, b.q)


# ----------------------------------------------------------------------------------- energy


@pytest.mark.parametrize(("kind", "tol"), [("pinocchio", 2e-5), ("mujoco", 2e-3)])
def test_energy_is_conserved_without_friction_and_torque(kind, tol):
    """Measured drift over 1 s (kinetic energy 0.13 J): Pinocchio 1.3e-5 J, MuJoCo 9e-4 J."""
    p = _plant(kind, friction_scale=0.0)
    _no_limits(p)
    q0 = ym.pose("candle", _robot().model) + HANG
    p.reset(q0, np.array([0.5, -0.5, 0.5, -0.6, 1.0]))
    e0 = p.energy()
    energies = [e0]
    for _ in range(1000):
        p.step(np.zeros(5), DT)
        energies.append(p.energy())
    assert np.abs(np.array(energies) - e0).max() < tol
    assert np.abs(p.dq).max() > 1.0  # it did swing


@pytest.mark.parametrize("kind", KINDS)
def test_energy_decreases_with_friction(kind):
    p = _plant(kind)
    _no_limits(p)
    q0 = ym.pose("candle", _robot().model) + HANG
    v0 = np.array([0.5, -0.5, 0.5, -0.6, 1.0])
    p.reset(q0, v0)
    energies = [p.energy()]
    for _ in range(1000):
        p.step(np.zeros(5), DT)
        energies.append(p.energy())
    e = np.array(energies)
    assert np.diff(e).max() < 1e-6  # never gains energy (beyond rounding)
    kinetic0 = 0.5 * v0 @ pin.crba(_robot().model, _robot().model.createData(), q0) @ v0
    assert e[0] - e[-1] > 0.9 * kinetic0  # the motion is dissipated
    assert np.abs(p.dq).max() < 1e-3


@pytest.mark.parametrize("kind", KINDS)
def test_energy_is_kinetic_plus_potential_of_the_true_model(kind):
    p = _plant(kind)
    q0, v0 = _q0(), np.array([0.2, -0.1, 0.3, 0.4, -0.5])
    p.add_payload(0.5)
    p.reset(q0, v0)
    tm = p.true_model
    td = tm.createData()
    expected = pin.computeKineticEnergy(tm, td, q0, v0) + pin.computePotentialEnergy(tm, td, q0)
    p.reset(q0)
    static = p.energy()
    p.reset(q0, v0)
    if kind == "pinocchio":
        assert p.energy() == pytest.approx(expected, abs=1e-12)
    else:  # MuJoCo's potential includes the welded platform: compare differences
        assert p.energy() - static == pytest.approx(pin.computeKineticEnergy(tm, td, q0, v0), abs=1e-12)


# --------------------------------------------------------------------------------- friction


def test_pinocchio_friction_brings_a_moving_arm_to_rest():
    """Gravity compensated, every joint launched at 0.5 rad/s: viscous + Coulomb friction stop
    it (measured: joint 2 in 0.28 s, the wrist within one substep) and it stays at rest."""
    p = PinocchioPlant(_robot())
    p.reset(_q0(), np.full(5, 0.5))
    speeds = []
    for _ in range(1000):
        p.step(_gravity(p.q), DT)
        speeds.append(np.abs(p.dq))
    speeds = np.array(speeds)
    assert np.all(np.isfinite(speeds))
    assert speeds.max() < 0.8  # no chattering blow-up (inertial coupling adds ≲ 0.2 rad/s)
    assert speeds[-300:].max() < p.coulomb_width
    kinetic = (speeds**2).sum(axis=1)
    assert kinetic[-1] < 1e-12


def test_pinocchio_coulomb_step_does_not_chatter_at_a_reversal():
    """The wrist (M₅₅ ≈ 2e-4 kg·m²) just above the smoothing width: the explicit Coulomb
    increment h f / M would throw it to ∓0.5 rad/s every step; the plant stops it instead."""
    p = PinocchioPlant(_robot())
    for v5 in (0.01, -0.01, 0.004):
        p.reset(_q0(), np.array([0.0, 0.0, 0.0, 0.0, v5]))
        wrist = []
        for _ in range(50):
            p.step(_gravity(p.q), DT)
            wrist.append(p.dq[4])
        assert np.abs(wrist).max() < p.coulomb_width
        assert abs(wrist[-1]) < 1e-6


def test_pinocchio_joint_breaks_away_in_one_step():
    """The wrist at rest, 1.5 N·m (3 f) beyond gravity: it slides from the first 1 ms step on
    (the linearised step alone would stay inside the kink for ~4 steps) and reaches
    (τ_x − f)/d = 2 rad/s, as the fine-step solution does (1.86 rad/s after 1 ms)."""
    extra = np.array([0.0, 0.0, 0.0, 0.0, 1.5])
    wrist = {}
    for h in (1e-3, 1e-5):
        p = PinocchioPlant(_robot(), max_substep=h)
        p.reset(_q0())
        wrist[h] = []
        for _ in range(6):
            p.step(_gravity(p.q) + extra, DT)
            wrist[h].append(p.dq[4])
    assert wrist[1e-3][0] > 1.2 and wrist[1e-5][0] > 1.8
    np.testing.assert_allclose(wrist[1e-3][-1], 2.0, rtol=2e-3)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_steady_sliding_friction_opposes_the_motion(kind, scale):
    """Wrist driven by τ_x = ±1.5 N·m beyond gravity: steady speed (τ_x − s f)/(s d)."""
    d, f = 0.5, 0.5  # the URDF's arm_joint_5 damping [N·m·s/rad] and friction [N·m]
    p = _plant(kind, friction_scale=scale)
    for sign in (1.0, -1.0):
        p.reset(_q0())
        extra = np.array([0.0, 0.0, 0.0, 0.0, 1.5 * sign])
        _run(p, lambda p, extra=extra: _gravity(p.q) + extra, 0.5)
        assert p.dq[4] == pytest.approx(sign * (1.5 - scale * f) / (scale * d), rel=1e-4)
        assert np.abs(p.dq[:4]).max() < 1e-4  # the other joints are held by their friction


@pytest.mark.parametrize("kind", KINDS)
def test_friction_scale_doubles_the_friction_torque(kind):
    """Friction torque from one tiny step: F = −M (q̈_friction − q̈_free), sliding state."""
    model = _robot().model
    q0, v0 = _q0(), np.array([0.2, -0.3, 0.25, -0.4, 0.5])
    M = pin.crba(model, model.createData(), q0)
    acc = {}
    for scale in (0.0, 1.0, 2.0):
        p = _plant(kind, friction_scale=scale)
        p.reset(q0, v0)
        p.step(_gravity(q0), 1e-6)
        acc[scale] = (p.dq - v0) / 1e-6
    F1, F2 = -M @ (acc[1.0] - acc[0.0]), -M @ (acc[2.0] - acc[0.0])
    np.testing.assert_allclose(F1, model.damping * v0 + model.friction * np.sign(v0), rtol=5e-3)
    np.testing.assert_allclose(F2, 2.0 * F1, rtol=1e-2)
    p = _plant(kind)
    p.friction_scale = 2.0
    np.testing.assert_array_equal(p.true_model.damping, 2.0 * model.damping)
    np.testing.assert_array_equal(p.true_model.friction, 2.0 * model.friction)
    if kind == "mujoco":
        np.testing.assert_array_equal(p.mj_model.dof_frictionloss, 2.0 * model.friction)


def test_mujoco_friction_loss_is_stiction():
    """Gravity compensated plus 0.2 N·m (40 % of the friction loss) on every joint: the arm
    holds (measured drift 1e-6 rad in 1 s); 0.8 N·m (160 %) moves it."""
    p = MuJoCoPlant(_robot())
    q0 = _q0()
    for extra, moves in ((0.2, False), (-0.45, False), (0.8, True)):
        p.reset(q0)
        _run(p, lambda p, extra=extra: _gravity(p.q) + extra, 1.0)
        drift = np.abs(p.q - q0).max()
        assert (drift > 1e-2) if moves else (drift < 1e-4), (extra, drift)


# ---------------------------------------------------------------------------- externals


@pytest.mark.parametrize("kind", KINDS)
def test_external_wrench_static_equilibrium(kind):
    """τ = g(q) − Jᵀ w holds the arm still (friction off, so any error would move it) when w is
    applied at the frame it was computed for; the same force at the wrist body's origin
    (6 cm + from the tip) moves it: the moment arm is right."""
    q0 = _q0()
    J = _jacobian(q0)
    for w, at, still in (
        (np.array([3.0, -2.0, 4.0, 0.0, 0.0, 0.0]), ym.TOOL_FRAME, True),
        (np.array([1.0, 2.0, -1.0, 0.1, -0.2, 0.05]), ym.TOOL_FRAME, True),
        (np.array([0.0, 0.0, 0.0, 0.1, -0.2, 0.05]), "arm_link_5", True),  # pure torque: anywhere
        (np.array([3.0, -2.0, 4.0, 0.0, 0.0, 0.0]), "arm_link_5", False),
    ):
        p = _plant(kind, friction_scale=0.0)
        p.reset(q0)
        p.set_external_wrench(at, w)
        _run(p, _gravity(q0) - J.T @ w, 0.3)
        drift = np.abs(p.q - q0).max()
        assert (drift < 1e-9) if still else (drift > 0.1), (at, w, drift)


@pytest.mark.parametrize("kind", KINDS)
def test_external_torque_adds_to_tau_and_clear_removes_everything(kind):
    q0 = _q0()
    tau_ext = np.array([0.2, -0.3, 0.1, 0.05, -0.02])
    a, b = _plant(kind), _plant(kind)
    a.reset(q0)
    b.reset(q0)
    a.set_external_torque(tau_ext)
    _run(a, lambda p: _gravity(p.q), 0.1)
    _run(b, lambda p: _gravity(p.q) + tau_ext, 0.1)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    for p in (a, b):
        p.reset(q0)
    a.set_external_wrench(ym.TOOL_FRAME, [5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    a.set_external_torque(np.ones(5))
    a.step(_gravity(q0), DT)
    a.reset(q0)
    a.clear_external()
    _run(a, lambda p: _gravity(p.q), 0.1)
    _run(b, lambda p: _gravity(p.q), 0.1)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------- payload


@pytest.mark.parametrize("kind", KINDS)
def test_payload_adds_its_gravity_torque(kind):
    """0.5 kg at gripper_tip: g(q) grows by the payload's weight through the tool Jacobian,
    g_true − g = −Jᵀ [0, 0, −0.5·9.81; 0], and the plant holds still only with that torque."""
    q0 = _q0()
    J = _jacobian(q0)
    weight = np.array([0.0, 0.0, -0.5 * G, 0.0, 0.0, 0.0])
    p = _plant(kind, friction_scale=0.0)
    p.add_payload(0.5)
    assert p.payload[0] == ym.TOOL_FRAME and p.payload[1] == 0.5
    tm = p.true_model
    g_true = pin.computeGeneralizedGravity(tm, tm.createData(), q0)
    np.testing.assert_allclose(g_true - _gravity(q0), -J.T @ weight, rtol=0, atol=1e-12)
    for tau, still in ((_gravity(q0) - J.T @ weight, True), (_gravity(q0), False)):
        p.reset(q0)
        _run(p, tau, 0.3)
        assert (np.abs(p.q - q0).max() < 1e-9) if still else (np.abs(p.q - q0).max() > 0.1)
    p.remove_payload()
    p.reset(q0)
    _run(p, _gravity(q0), 0.3)
    assert np.abs(p.q - q0).max() < 1e-9
    assert p.payload is None


@pytest.mark.parametrize("kind", KINDS)
def test_wrench_equilibrium_with_an_offset_payload(kind):
    """With a payload off the tool frame (MuJoCo: the body's COM moves away from its origin) the
    wrench still acts at the frame origin: τ = g_true(q) − Jᵀ w holds the arm."""
    q0 = _q0()
    w = np.array([2.0, 3.0, -1.0, 0.05, 0.0, -0.1])
    p = _plant(kind, friction_scale=0.0)
    p.add_payload(0.4, ym.TOOL_FRAME, (0.03, -0.02, 0.04))
    tm = p.true_model
    g_true = pin.computeGeneralizedGravity(tm, tm.createData(), q0)
    p.reset(q0)
    p.set_external_wrench(ym.TOOL_FRAME, w)
    _run(p, g_true - _jacobian(q0).T @ w, 0.3)
    assert np.abs(p.q - q0).max() < 1e-9


@pytest.mark.parametrize("frame", [ym.TOOL_FRAME, "arm_link_3", "gripper_palm_joint"])
def test_mujoco_payload_matches_the_true_model(frame):
    """A payload with a COM offset, on a massless body, a heavy link or a joint frame: MuJoCo's
    mass matrix and gravity equal those of the Pinocchio true model (which add_payload builds
    independently), and the state survives the change (mj_setConst moves qpos)."""
    p = MuJoCoPlant(_robot())
    q0, v0 = _q0(), np.full(5, 0.2)
    p.reset(q0, v0)
    p.add_payload(0.7, frame, (0.02, -0.03, 0.05))
    np.testing.assert_array_equal(p.q, q0)
    np.testing.assert_array_equal(p.dq, v0)
    tm = p.true_model
    td = tm.createData()
    m, d = p.mj_model, p.mj_data
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    M = np.zeros((5, 5))
    mujoco.mj_fullM(m, d, M)
    np.testing.assert_allclose(M, pin.crba(tm, td, q0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.qfrc_bias, pin.computeGeneralizedGravity(tm, td, q0), rtol=0, atol=1e-12)
    p.remove_payload()
    mujoco.mj_forward(m, d)
    mujoco.mj_fullM(m, d, M)
    model = _robot().model
    np.testing.assert_allclose(M, pin.crba(model, model.createData(), q0), rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- tool frame


@pytest.mark.parametrize("kind", KINDS)
def test_tool_pose_and_velocity(kind):
    """Against Pinocchio's forward kinematics (world-aligned [v; ω] at the frame origin) and a
    finite difference of the plant's own tool positions."""
    model = _robot().model
    data = model.createData()
    fid = model.getFrameId(ym.TOOL_FRAME)
    q0, v0 = _q0(), np.array([0.1, -0.2, 0.3, -0.4, 0.5])
    p = _plant(kind, friction_scale=0.0)
    p.reset(q0, v0)
    pin.forwardKinematics(model, data, q0, v0)
    pin.updateFramePlacements(model, data)
    np.testing.assert_allclose(p.tool_pose(), data.oMf[fid].homogeneous, rtol=0, atol=1e-12)
    V = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
    np.testing.assert_allclose(p.tool_velocity(), V, rtol=0, atol=1e-12)
    h = 1e-6
    p0 = p.tool_pose()[:3, 3]
    p.step(_gravity(q0), h)
    np.testing.assert_allclose((p.tool_pose()[:3, 3] - p0) / h, V[:3], rtol=0, atol=1e-4)


@pytest.mark.parametrize("base", ["yaw", "planar"])
def test_plants_on_the_mobile_bases_agree(base):
    """Six and eight joints (the planar base's x, y are prismatic [m]): both plants hold the
    gravity-compensated arm and agree on a short friction-free run."""
    robot = ym.load(base=base)
    model = robot.model
    q0 = ym.pose("candle", model)
    q0[-5:] += DQ_POSE
    v0 = np.linspace(-0.3, 0.3, model.nv)
    tau = pin.computeGeneralizedGravity(model, model.createData(), q0)
    runs = []
    for kind in KINDS:
        p = make_plant(kind, robot, friction_scale=0.0)
        assert p.nv == model.nv
        p.reset(q0, v0)
        _run(p, tau, 0.1)
        runs.append(p.q)
    assert np.abs(runs[0] - runs[1]).max() < 2e-3


def test_a_model_without_the_tool_frame():
    """A model without ``gripper_tip``: asking for it fails at construction (not later in
    ``tool_pose``); by default the plant's tool is the model's last frame (``tool0``)."""
    with pytest.raises(UnknownNameError):
        PinocchioPlant(ym.load_example_robot("ur5"), tool_frame=ym.TOOL_FRAME)
    p = PinocchioPlant(ym.load_example_robot("ur5"))
    p.step(np.zeros(p.nv), DT)
    assert p.tool_frame == "tool0" and p.tool_pose().shape == (4, 4)
    p = PinocchioPlant(ym.load_example_robot("ur5"), tool_frame="tool0")
    assert p.tool_pose().shape == (4, 4)
