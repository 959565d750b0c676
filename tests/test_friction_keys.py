"""The optional friction keys of a parameter file (f_s, v_s, δ): validation, the plant's law, the
controllers' friction_init="identified".

The law of the contract, written out by hand here (not through the code under test)::

    F(q̇) = d q̇ + [f + (f_s − f) exp(−(q̇/v_s)²)] tanh(q̇/w) + δ |tanh(q̇/w)|
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import yaml

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.sim.plants import PinocchioPlant, make_plant
from youbot_model.exceptions import ParameterError, UnknownNameError
from youbot_model.params import FRICTION_KEYS, PARAM_SETS, joint_friction, load_params

DT = 1e-3
#: the keys written into the test file (kuka.yaml: d = 1, 1, 1, 1, 0.5; f = 0.5 on every joint)
KEYS = {
    "arm_joint_1": {"friction_static": 0.8, "stribeck_velocity": 0.03, "friction_asymmetry": 0.1},
    "arm_joint_2": {"friction_static": 0.3, "stribeck_velocity": 0.1},
    "arm_joint_4": {"friction_asymmetry": -0.2},
}
D = np.array([1.0, 1.0, 1.0, 1.0, 0.5])
F = np.full(5, 0.5)
F_S = np.array([0.8, 0.3, 0.5, 0.5, 0.5])
V_S = np.array([0.03, 0.1, 1.0, 1.0, 1.0])  # joints 3-5: no Stribeck term (f_s = f), v_s unused
DELTA = np.array([0.1, 0.0, 0.0, -0.2, 0.0])


def _write(path, keys=KEYS, drop=()):
    data = load_params("kuka")
    for joint, kv in keys.items():
        data["joints"][joint].update(kv)
    for joint, key in drop:
        del data["joints"][joint][key]
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def rich_file(tmp_path_factory):
    return _write(tmp_path_factory.mktemp("friction") / "rich.yaml")


@pytest.fixture(scope="module")
def rich_robot(rich_file):
    return ym.load("fixed", params=rich_file)


def _law(v, w, d=D, f=F, f_s=F_S, v_s=V_S, delta=DELTA):
    """The contract's law, by hand."""
    out = np.empty(5)
    for i in range(5):
        s = math.tanh(v[i] / w)
        g = f[i] + (f_s[i] - f[i]) * math.exp(-((v[i] / v_s[i]) ** 2))
        out[i] = d[i] * v[i] + g * s + delta[i] * abs(s)
    return out


# ------------------------------------------------------------------------------ parameter file


def test_a_file_with_the_keys_loads_and_gives_them_per_joint(rich_file, rich_robot):
    assert FRICTION_KEYS == ("friction_static", "stribeck_velocity", "friction_asymmetry")
    load_params(rich_file)  # valid
    fp = joint_friction(rich_file)
    for got, want in ((fp.damping, D), (fp.coulomb, F), (fp.static, F_S), (fp.asymmetry, DELTA)):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(fp.stribeck_velocity[:2], V_S[:2])
    assert np.all(fp.stribeck_velocity > 0) and not fp.plain
    assert fp.joints == tuple(f"arm_joint_{i}" for i in range(1, 6))
    attached = rich_robot.friction_parameters  # what youbot_model.load attaches: the same numbers
    assert all(np.array_equal(a, b) for a, b in zip(attached[:5], fp[:5], strict=True))
    v = np.array([0.01, -0.02, 0.3, -0.001, 0.05])
    np.testing.assert_allclose(fp.torque(v, 1e-3), _law(v, 1e-3), rtol=1e-14, atol=1e-15)


BAD = [
    ("arm_joint_1", {"friction_static": -0.1, "stribeck_velocity": 0.05}, (), "friction_static"),
    ("arm_joint_2", {"friction_static": 0.7, "stribeck_velocity": 0.0}, (), "stribeck_velocity"),
    ("arm_joint_3", {"friction_static": 0.7, "stribeck_velocity": -1.0}, (), "stribeck_velocity"),
    ("arm_joint_4", {"friction_static": 0.7, "stribeck_velocity": float("nan")}, (), "stribeck_velocity"),
    ("arm_joint_5", {"friction_static": float("inf"), "stribeck_velocity": 0.05}, (), "friction_static"),
    ("arm_joint_1", {"friction_static": "high", "stribeck_velocity": 0.05}, (), "friction_static"),
    ("arm_joint_2", {"friction_static": 0.7}, (), "stribeck_velocity"),  # both or neither
    ("arm_joint_3", {"stribeck_velocity": 0.05}, (), "friction_static"),
    ("arm_joint_4", {"friction_asymmetry": 0.6}, (), "friction_asymmetry"),  # |δ| > f = 0.5
    ("arm_joint_5", {"friction_asymmetry": -0.51}, (), "friction_asymmetry"),
    ("arm_joint_1", {"friction_asymmetry": float("-inf")}, (), "friction_asymmetry"),
    ("arm_joint_2", {"friction_static": 0.7, "stribeck_velocity": 1e9}, (), "stribeck_velocity"),
]


@pytest.mark.parametrize(("joint", "keys", "drop", "key"), BAD)
def test_each_bad_friction_value_is_refused_naming_the_joint_and_key(tmp_path, joint, keys, drop, key):
    path = _write(tmp_path / "bad.yaml", {joint: keys}, drop)
    with pytest.raises(ParameterError) as info:
        load_params(path)
    msg = str(info.value)
    assert joint in msg and key in msg, msg
    with pytest.raises(ParameterError):
        ym.load("fixed", params=path)


def test_the_limits_themselves_are_accepted(tmp_path):
    """|δ| = f and f_s = 0 are on the allowed side of the contract's bounds."""
    keys = {"arm_joint_1": {"friction_asymmetry": -0.5},
            "arm_joint_2": {"friction_static": 0.0, "stribeck_velocity": 1e-3}}
    path = _write(tmp_path / "edge.yaml", keys)
    fp = joint_friction(path)
    assert fp.asymmetry[0] == -0.5 and fp.static[1] == 0.0


def test_a_file_without_the_keys_is_the_viscous_coulomb_law():
    for params in PARAM_SETS:
        fp = joint_friction(params)
        data = load_params(params)
        d = np.array([data["joints"][f"arm_joint_{i}"]["damping"] for i in range(1, 6)])
        f = np.array([data["joints"][f"arm_joint_{i}"]["friction"] for i in range(1, 6)])
        assert fp.plain and np.array_equal(fp.static, f) and not np.any(fp.asymmetry)
        v = np.array([0.2, -1e-3, 4e-4, -0.05, 1.0])
        np.testing.assert_allclose(fp.torque(v, 1e-3), d * v + f * np.tanh(v / 1e-3), rtol=1e-14)


# ------------------------------------------------------------------------------ the plant


def test_plant_of_a_file_with_the_keys_applies_the_law_per_joint(rich_robot):
    p = make_plant("pinocchio", rich_robot)
    assert p.friction_law == "params" and not p.compiled
    w = p.coulomb_width
    for v in (np.zeros(5), np.array([0.01, -0.02, 0.3, -0.001, 0.05]),
              np.array([-0.03, 0.1, -2e-3, 5e-4, -1.0])):
        np.testing.assert_allclose(p.friction_torque(v), _law(v, w), rtol=1e-13, atol=1e-15)
    # friction_scale scales d, f, f_s and δ alike (v_s is a velocity): F doubles
    p.friction_scale = 2.0
    v = np.array([0.02, -0.05, 0.01, -0.003, 0.2])
    np.testing.assert_allclose(p.friction_torque(v), 2.0 * _law(v, w), rtol=1e-13)


def test_a_mobile_base_keeps_the_plain_law_on_its_own_joints(rich_file):
    """The yaw-base youBot of the rich file: the arm joints have the file's law, the base joint
    (not an arm joint of the file) its URDF's viscous + Coulomb law."""
    robot = ym.load("yaw", params=rich_file)
    p = make_plant("pinocchio", robot)
    m = robot.model
    assert p.friction_law == "params" and m.nv == 6
    v = np.array([0.02, 0.01, -0.02, 0.3, -0.001, 0.05])
    w = p.coulomb_width
    arm = [m.joints[m.getJointId(f"arm_joint_{i}")].idx_v for i in range(1, 6)]
    base = [i for i in range(6) if i not in arm]
    F_plant = p.friction_torque(v)
    np.testing.assert_allclose(F_plant[arm], _law(v[arm], w), rtol=1e-13, atol=1e-15)
    d, f = m.damping[base], m.friction[base]
    np.testing.assert_allclose(F_plant[base], d * v[base] + f * np.tanh(v[base] / w), rtol=1e-13, atol=1e-15)


def test_implicit_terms_are_the_law_and_its_slope_with_the_level_frozen(rich_robot):
    """F_k = F(v_k) + D_k (v − v_k), D_k = ∂F/∂q̇ at v_k with the Stribeck level of the substep's
    start frozen: checked against central differences of the hand formula."""
    law = PinocchioPlant(rich_robot).true_friction
    w, h = law.width, 1e-3
    v = np.array([2e-3, -1.5e-3, 0.3, -2e-3, 4e-3])  # near the kink, away from 0
    g = law.level(v)
    vk = v + np.array([1e-4, -2e-4, 0.0, 1e-4, -1e-4])

    def frozen(x):  # the law with the Coulomb level g frozen
        return D * x + g * np.tanh(x / w) + DELTA * np.abs(np.tanh(x / w))

    eps = 1e-8
    slope = (frozen(vk + eps) - frozen(vk - eps)) / (2 * eps)
    arm, F_k = law.implicit_terms(v, vk, g, h)
    np.testing.assert_allclose(arm, h * slope, rtol=1e-5)
    np.testing.assert_allclose(F_k, frozen(vk) + slope * (v - vk), rtol=1e-6, atol=1e-9)
    _, F0 = law.implicit_terms(v, v, g, h)
    np.testing.assert_allclose(F0, _law(v, w), rtol=1e-13)


def test_plant_accelerates_with_the_file_law(rich_robot):
    """A 0.2 µs step in 1 ns substeps from velocities where every term matters (the Stribeck
    term near v_s, the asymmetric joints moving): q̈ = M⁻¹(τ − nle − F(q̇)), F by hand."""
    m = rich_robot.model
    data = m.createData()
    q0 = ym.pose("candle", m) + np.array([0.3, 0.4, -0.3, 0.2, 0.1])
    v0 = np.array([-0.03, 0.1, 0.05, -0.05, 0.05])
    p = PinocchioPlant(rich_robot, max_substep=1e-9)
    p.reset(q0, v0)
    tau = pin.computeGeneralizedGravity(m, data, q0)
    p.step(tau, 2e-7)
    a_plant = (p.dq - v0) / 2e-7
    a_law = pin.aba(m, data, q0, v0, tau - _law(v0, p.coulomb_width))
    a_plain = pin.aba(m, data, q0, v0, tau - (D * v0 + F * np.tanh(v0 / p.coulomb_width)))
    err = np.abs(a_plant - a_law).max()
    assert err < 0.01 * np.abs(a_law).max()
    assert err < 0.05 * np.abs(a_plain - a_law).max()  # the file's terms are resolved


def test_an_asymmetric_joint_holds_one_way_and_slides_the_other(tmp_path):
    """Joint 1 (vertical axis: no gravity torque) with f = 0.5, δ = 0.2: the level is 0.7 N·m
    turning positive, 0.3 N·m turning negative.  A 0.5 N·m push either way: held (creeps
    < 2w) pushing positive, slides pushing negative."""
    path = _write(tmp_path / "asym.yaml", {"arm_joint_1": {"friction_asymmetry": 0.2}})
    robot = ym.load("fixed", params=path)
    m = robot.model
    speeds = {}
    for sign in (1.0, -1.0):
        p = make_plant("pinocchio", robot)
        q0 = ym.pose("candle", m) + np.array([1.0, 0.4, -0.3, 0.2, 0.1])
        p.reset(q0, np.zeros(5))
        data = m.createData()
        for _ in range(200):
            load = np.zeros(5)
            load[0] = 0.5 * sign
            p.step(pin.computeGeneralizedGravity(m, data, p.q) + load, DT)
        speeds[sign] = p.dq[0]
    assert abs(speeds[1.0]) < 2 * p.coulomb_width
    assert speeds[-1.0] < -0.05


def test_the_file_law_dissipates_energy(rich_robot):
    """Released swinging, hanging down, with no torque: the energy (kinetic + potential) never
    grows and the motion dies out (the linearly-implicit treatment stays stable with the
    per-joint law)."""
    p = make_plant("pinocchio", rich_robot)
    m = rich_robot.model
    q0 = ym.pose("candle", m) + np.array([0.2, 0.1 - np.pi, 0.2, -0.3, 0.2])
    p.reset(q0, np.array([0.5, -0.5, 0.5, -0.6, 1.0]))
    e = [p.energy()]
    for _ in range(1000):
        p.step(np.zeros(5), DT)
        e.append(p.energy())
    assert np.all(np.isfinite(e)) and np.diff(e).max() < 1e-6
    assert np.abs(p.dq).max() < 1e-3


def test_plant_of_a_file_without_the_keys_behaves_exactly_as_before(tmp_path, rich_robot):
    """A file without the keys (a copy of kuka.yaml), the shipped sets and friction="coulomb"
    forced on the rich file: the plain law, in the compiled kernel, the same trajectory as the
    kuka plant's, step for step."""
    plain = tmp_path / "plain.yaml"
    plain.write_text(yaml.safe_dump(load_params("kuka"), sort_keys=False))
    robots = {"kuka": ym.load("fixed"), "copy": ym.load("fixed", params=plain)}
    plants = {k: make_plant("pinocchio", r) for k, r in robots.items()}
    plants["forced"] = make_plant("pinocchio", rich_robot, friction="coulomb")
    plants["model"] = make_plant("pinocchio", robots["kuka"].model)  # a bare model: the plain law
    m = robots["kuka"].model
    data = m.createData()
    q0 = ym.pose("candle", m) + np.array([0.3, 0.4, -0.3, 0.2, 0.1])
    for p in plants.values():
        assert p.friction_law == "coulomb"
        p.reset(q0, np.array([0.3, -0.3, 0.02, -0.5, 0.01]))
    for k in range(300):
        tau = pin.computeGeneralizedGravity(m, data, plants["kuka"].q)
        tau += 0.8 * np.sin(20 * k * DT + np.arange(5))
        for p in plants.values():
            p.step(tau, DT)
    for name, p in plants.items():
        assert p.compiled == plants["kuka"].compiled, name
        np.testing.assert_array_equal(p.q, plants["kuka"].q, err_msg=name)
        np.testing.assert_array_equal(p.dq, plants["kuka"].dq, err_msg=name)


# ------------------------------------------------------------------------------ friction_init


def _believed(model):
    b = model.copy()
    b.damping = model.damping * np.array([1.3, 0.7, 1.1, 0.9, 1.4])
    b.friction = model.friction * np.array([0.6, 1.2, 1.5, 0.8, 1.1])
    return b


@pytest.mark.parametrize("fast", [True, False])
def test_friction_init_identified_starts_from_the_believed_coefficients(fast):
    model = ym.load("fixed").model
    believed = _believed(model)
    n = model.nv
    want = {"identified": np.concatenate([believed.damping, believed.friction]),
            "nominal": np.concatenate([model.damping, model.friction]), "zero": np.zeros(2 * n)}
    for init, w in want.items():
        ctrl = AdaptiveController(model, init=believed, friction_init=init, fast=fast)
        np.testing.assert_array_equal(ctrl.weights_vector[-2 * n:], w, err_msg=init)
    # and its torque carries the believed friction: on the desired path (e = 0, at rest, q̇_d small
    # enough for no saturation) the difference to "zero" is d̂ q̇_d + f̂ tanh(q̇_d / w) exactly
    q, dq_d = ym.pose("candle", model) + 0.3, np.array([2e-3, -1e-3, 5e-4, -3e-3, 4e-3])
    taus = {}
    for init in ("identified", "zero"):
        ctrl = AdaptiveController(model, init=believed, friction_init=init, fast=fast, adapt=False)
        taus[init] = ctrl.torque(q, np.zeros(n), q, dq_d, np.zeros(n), DT)
    w = AdaptiveController(model).options.coulomb_width
    np.testing.assert_allclose(taus["identified"] - taus["zero"],
                               believed.damping * dq_d + believed.friction * np.tanh(dq_d / w), rtol=1e-9)
    with pytest.raises(UnknownNameError, match="friction_init"):
        AdaptiveController(model, friction_init="believed")


def test_thesis_fln_friction_init_identified(tmp_path):
    from control.core.thesis_fln import ThesisFLNController

    model = ym.load("fixed").model
    believed = _believed(model)
    n = model.nv
    for init, src in (("identified", believed), ("nominal", model)):
        ctrl = ThesisFLNController(model, init=believed, friction_init=init, cache_dir=tmp_path)
        W_f = ctrl.W["friction"]
        np.testing.assert_array_equal(np.diag(W_f[:n]), src.damping, err_msg=init)
        np.testing.assert_array_equal(np.diag(W_f[n:]), src.friction, err_msg=init)
    with pytest.raises(UnknownNameError, match="friction_init"):
        ThesisFLNController(model, friction_init="believed")
