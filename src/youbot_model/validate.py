"""Model validation: the thesis' formulas (PoE, Lagrange) against Pinocchio, quantity by quantity.

:func:`validate_model` evaluates both implementations at seeded random states and returns one
:class:`Check` per quantity (forward kinematics, Jacobian, J̇, M, C, g, inverse dynamics, the
regressor identities, base parameters, physical consistency).  :func:`gravity_coefficients`
fits the youBot's pitch-joint gravity onto the thesis' basis of eq. (65) and compares the
coefficients with eq. (66) and with the thesis' hardware C++ gravity model.

``tools/validate_model.py`` (``youbot validate``) prints these as tables.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from youbot_model import dynamics, lagrange, poe
from youbot_model.conventions import ARM_JOINTS, from_thesis, to_thesis
from youbot_model.exceptions import ParameterError, UnknownNameError, UnsupportedModelError
from youbot_model.params import check_inertia

__all__ = [
    "THESIS_EQ66_NM",
    "THESIS_HARDWARE_NM",
    "Check",
    "GravityFit",
    "gravity_basis",
    "gravity_coefficients",
    "physical_consistency_check",
    "random_states",
    "validate_model",
]


class Check(NamedTuple):
    """One row of the validation table.

    Attributes:
        quantity: what was compared.
        max_error: max |reference − Pinocchio| over the states, relative to ``max(1, |Pinocchio|)``
            where ``relative`` (unitless), else in the quantity's unit.
        tolerance: the bound ``max_error`` must not exceed.
        unit: unit of ``max_error`` (``"rel"`` for relative errors).
        reference: what Pinocchio was compared with.
    """

    quantity: str
    max_error: float
    tolerance: float
    unit: str
    reference: str

    @property
    def passed(self) -> bool:
        """True when the error is finite and within the tolerance."""
        return bool(math.isfinite(self.max_error) and self.max_error <= self.tolerance)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a − b| / max(1, max |b|)."""
    return float(np.abs(a - b).max() / max(1.0, float(np.abs(b).max())))


#: Pinocchio's continuous (unbounded revolute) joint models.
_CONTINUOUS = ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned")


def _unsupported(model: pin.Model, exc: UnsupportedModelError) -> str:
    """What :func:`validate_model` says of a model the thesis' formulas cannot represent."""
    name = exc.joint
    if name is not None and model.existJointName(name):
        kind = model.joints[model.getJointId(name)].shortname()
        if kind in _CONTINUOUS:
            return (f"a continuous joint ({kind}): the PoE/Lagrange comparison supports revolute and "
                    f"prismatic joints only (lock it: --lock {name}; or give it limits: type=\"revolute\")")
    return f"{exc.problem}; the PoE/Lagrange comparison supports serial chains of 1-dof joints"


def random_states(model: pin.Model, n: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    """``n`` states (q, q̇, q̈, q̇_r, q̈_r): q uniform in the limits (±π where unbounded),
    the rest standard normal [rad/s, rad/s²]."""
    rng = np.random.default_rng(seed)
    lo = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    bad = np.flatnonzero(~(lo <= hi))  # NaN too
    if bad.size:
        k = int(bad[0])
        joints = [j for j in range(1, model.njoints) if model.joints[j].idx_q <= k]
        a, b = float(model.lowerPositionLimit[k]), float(model.upperPositionLimit[k])
        raise ParameterError(f"lower position limit {a!r} exceeds the upper one {b!r}: no state to draw",
                             item=model.names[joints[-1]] if joints else None)  # fmt: skip
    return [
        (rng.uniform(lo, hi), *rng.standard_normal((4, model.nv)))
        for _ in range(n)
    ]


def validate_model(
    model: pin.Model,
    tool_frame: str,
    n_states: int = 50,
    seed: int = 0,
    tol: float = 1e-10,
) -> list[Check]:
    """Compare the thesis' formulas with Pinocchio on ``model`` (a serial chain).

    Args:
        model: the Pinocchio model (its inertias need not be physical: that is one of the checks).
        tool_frame: frame whose kinematics are compared.
        n_states: number of random states.
        seed: RNG seed.
        tol: relative tolerance of the formula checks (J̇ gets 10×: it sums more products).

    Returns:
        The checks, in table order.

    Raises:
        UnknownNameError: ``tool_frame`` is not a frame of ``model``.
        UnsupportedModelError: ``model`` is not a serial chain of revolute and prismatic joints
            (a continuous joint, a free-flyer, a branch), naming the joint.
        ParameterError: a joint's lower position limit exceeds its upper one.
    """
    if not model.existFrame(tool_frame):
        raise UnknownNameError("frame", tool_frame, [f.name for f in model.frames])
    try:
        pm = poe.extract(model, tool_frame)
    except UnsupportedModelError as exc:
        raise UnsupportedModelError(_unsupported(model, exc), exc.joint) from None
    data = model.createData()
    fid = model.getFrameId(tool_frame)
    pi = dynamics.parameter_vector(model)
    bp = dynamics.base_parameters(model, n_samples=max(30, 2 * len(pi) // model.nv), seed=seed + 1)
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    err: dict[str, float] = {}

    def record(name: str, value: float) -> None:
        err[name] = max(err.get(name, 0.0), value if math.isfinite(value) else math.inf)

    for q, dq, ddq, dq_r, ddq_r in random_states(model, n_states, seed):
        pin.computeJointJacobiansTimeVariation(model, data, q, dq)
        pin.updateFramePlacements(model, data)
        record("FK", _rel(poe.fk(pm, q), data.oMf[fid].homogeneous))
        record("J", _rel(poe.world_jacobian(pm, q), pin.getFrameJacobian(model, data, fid, LWA)))
        dJ = pin.getFrameJacobianTimeVariation(model, data, fid, LWA)
        record("dJ", _rel(poe.world_jacobian_dot(pm, q, dq), dJ))
        M = dynamics.mass_matrix(model, data, q)
        C = dynamics.coriolis_matrix(model, data, q, dq)
        g = dynamics.gravity(model, data, q)
        M_l, C_l, g_l = (lagrange.mass_matrix(pm, q), lagrange.coriolis_matrix(pm, q, dq),
                         lagrange.gravity(pm, q))  # fmt: skip
        record("M", _rel(M_l, M))
        record("C", _rel(C_l, C))
        record("g", _rel(g_l, g))
        tau = pin.rnea(model, data, q, dq, ddq)
        record("ID", _rel(lagrange.inverse_dynamics(pm, q, dq, ddq), tau))
        Y = dynamics.joint_torque_regressor(model, data, q, dq, ddq)
        record("Ypi", _rel(Y @ pi, tau))
        Y_sl = dynamics.slotine_li_regressor(model, data, q, dq, dq_r, ddq_r)
        record("YSL", _rel(Y_sl @ pi, M_l @ ddq_r + C_l @ dq_r + g_l))
        record("base", _rel(dynamics.base_regressor(Y, bp) @ (bp.regroup @ pi), tau))
        record("skew", _skew_error(model, data, q, dq, M, C))
        record("Mpd", 0.0 if np.linalg.eigvalsh(M)[0] > 0.0 else 1.0)

    table = [
        ("FK", "forward kinematics g_st (eq. 7)", tol, "rel", "framesForwardKinematics"),
        ("J", "Jacobian, world-aligned (eq. 14-18)", tol, "rel", "getFrameJacobian"),
        ("dJ", "Jacobian derivative J̇ (eq. 11, 22)", 10 * tol, "rel",
         "getFrameJacobianTimeVariation"),
        ("M", "mass matrix M (eq. 34-36)", tol, "rel", "crba"),
        ("C", "Coriolis matrix C (eq. 37-39)", tol, "rel", "Christoffel C (RNEA polarisation)"),
        ("g", "gravity G (eq. 40)", tol, "rel", "computeGeneralizedGravity"),
        ("ID", "inverse dynamics M q̈ + C q̇ + G (eq. 24)", tol, "rel", "rnea"),
        ("Ypi", "regressor Y(q, q̇, q̈) π = RNEA", tol, "rel", "rnea"),
        ("YSL", "Slotine-Li Y π = M q̈_r + C q̇_r + G", tol, "rel", "Lagrange M, C, G"),
        ("base", f"base parameters ({bp.rank}) Y_b π_b = Y π", tol, "rel", "rnea"),
        ("skew", "Ṁ − 2C skew-symmetric (finite differences)", 1e-6, "rel", "central FD of M"),
        ("Mpd", "M positive definite", 0.0, "fail", "eigvalsh"),
    ]
    checks = [Check(label, err[key], t, unit, ref) for key, label, t, unit, ref in table]
    checks.append(physical_consistency_check(model))
    return checks


def _skew_error(model, data, q, dq, M, C, h: float = 1e-6) -> float:
    """max |(Ṁ − 2C) + (Ṁ − 2C)ᵀ| / max(1, |Ṁ|), Ṁ by central differences along q̇."""
    Mp = dynamics.mass_matrix(model, data, pin.integrate(model, q, h * dq))
    Mm = dynamics.mass_matrix(model, data, pin.integrate(model, q, -h * dq))
    dM = (Mp - Mm) / (2 * h)
    S = dM - 2 * C
    return float(np.abs(S + S.T).max() / max(1.0, float(np.abs(dM).max())))


def physical_consistency_check(model: pin.Model) -> Check:
    """One check over all bodies: positive mass, positive-definite inertia, triangle inequality."""
    bad = 0
    for jid in range(1, model.njoints):
        I = model.inertias[jid]
        try:
            if not I.mass > 0.0:
                raise ParameterError("mass", item=model.names[jid])
            check_inertia(I.inertia, model.names[jid])
        except ParameterError:
            bad += 1
    return Check("bodies physically consistent (m > 0, I ≻ 0, triangle)", float(bad), 0.0,
                 "bodies failing", "params.check_inertia")  # fmt: skip


# -------------------------------------------------------------- gravity basis (eq. 65-67)


class GravityFit(NamedTuple):
    """Pitch-joint gravity of the youBot on the thesis' basis (eq. 65).

    Attributes:
        W: (3, 3) [N·m]; row k = arm joint k+2, column = coefficient of
            [sin(θ2+θ3+θ4), sin(θ2+θ3), sin(θ2)] (thesis convention θ = to_thesis(q)).
        residual: max |g − W φ| over the samples [N·m] (0 when eq. 65 is exact).
        other_joints: max |g| on base_yaw, arm joints 1 and 5 (the vertical axes) [N·m].
    """

    W: np.ndarray
    residual: float
    other_joints: float


def gravity_basis(theta: np.ndarray) -> np.ndarray:
    """Thesis eq. (65) for the arm: [sin(θ2+θ3+θ4), sin(θ2+θ3), sin(θ2)] (θ in the thesis'
    convention, arm joints 1..5)."""
    t2, t3, t4 = theta[1], theta[2], theta[3]
    return np.array([math.sin(t2 + t3 + t4), math.sin(t2 + t3), math.sin(t2)])


def gravity_coefficients(model: pin.Model, n_samples: int = 60, seed: int = 0) -> GravityFit:
    """Least-squares fit of the arm's pitch-joint gravity onto thesis eq. (65).

    The arm joints are drawn over ±π about the candle pose (thesis convention), the base joints
    (if any) over ±1; ``g(q)`` comes from Pinocchio.
    """
    data = model.createData()
    idx = [model.joints[model.getJointId(n)].idx_v for n in ARM_JOINTS]
    pitch, others = idx[1:4], [i for i in range(model.nv) if i not in idx[1:4]]
    rng = np.random.default_rng(seed)
    phi_rows: list[np.ndarray] = []
    g_rows: list[np.ndarray] = []
    other = 0.0
    for _ in range(n_samples):
        q = pin.neutral(model) + rng.uniform(-1.0, 1.0, model.nq)
        theta = rng.uniform(-np.pi, np.pi, 5)
        q[idx] = from_thesis(theta)
        g = pin.computeGeneralizedGravity(model, data, q)
        phi_rows.append(gravity_basis(to_thesis(q[idx])))
        g_rows.append(g[pitch])
        other = max(other, float(np.abs(g[others]).max()))
    Phi, G = np.array(phi_rows), np.array(g_rows)
    W, *_ = np.linalg.lstsq(Phi, G, rcond=None)
    return GravityFit(W.T, float(np.abs(Phi @ W - G).max()), other)


#: Thesis eq. (66) coefficients converted to N·m (its unit is kg·mm²/s² ×1e7; 1e6 of them = 1 N·m),
#: rows arm joints 2..4 (the thesis' 6-DOF joints 3..5).
THESIS_EQ66_NM = np.array(
    [[-0.2531, -0.4442, -3.0232], [-0.2531, -0.4442, 0.0], [-0.2531, 0.0, 0.0]]
) * 10.0

#: The thesis' hardware gravity model (ch. 4 C++ listing) [N·m], same layout.
THESIS_HARDWARE_NM = np.array(
    [
        [-77970861 / 50000000, -692273061 / 250000000, -493626447 / 100000000],
        [-77970861 / 50000000, -692273061 / 250000000, 0.0],
        [-77970861 / 50000000, 0.0, 0.0],
    ]
)

