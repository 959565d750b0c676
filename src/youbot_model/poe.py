"""Product of exponentials (thesis eqs. (7), (10), (11), (14)-(18)) for any serial robot.

:func:`extract` reads a serial Pinocchio model *once*, at a reference configuration ``q_ref``,
into a :class:`PoEModel`: the joint twists ``ξᵢ`` and the tool pose ``g_st(0)`` in a reference
frame ``s``, plus what the thesis' Lagrangian dynamics needs (link frames, spatial inertias,
gravity, damping, friction).  Everything else here is plain numpy on top of
:mod:`youbot_model.screws`, an independent check of Pinocchio's own kinematics:

* :func:`fk`: ``g_st(q) = e^{ξ̂₁θ₁} ⋯ e^{ξ̂ₙθₙ} g_st(0)``, ``θ = q − q_ref`` (thesis eq. (7));
* :func:`spatial_jacobian` (eqs. (14)-(16), Pinocchio ``WORLD``), :func:`body_jacobian`
  (Pinocchio ``LOCAL``), :func:`world_jacobian` (eqs. (17)-(18), Pinocchio
  ``LOCAL_WORLD_ALIGNED``) and its time derivative :func:`world_jacobian_dot`;
* :func:`pose_vector` ``x = [p; ωθ]`` (eq. (10)) and its :func:`analytic_jacobian` (eq. (11));
* :func:`tool_kinematics`: ``g_st``, ``J`` and ``J̇ q̇`` together, from one pass of the products.

Frames: ``s`` is the reference frame, a frame *fixed in space* that coincides with the model's
``base_frame`` at ``q_ref`` (default: Pinocchio's world, ``"universe"``).  Twists are
``[v; ω]`` (v first).  Units: joint coordinates in rad (revolute) or m (prismatic), positions in
m, inertias in kg, kg·m, kg·m².
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from youbot_model import screws
from youbot_model.conventions import TOOL_FRAME
from youbot_model.exceptions import (
    NonFiniteError,
    ShapeError,
    UnknownNameError,
    UnsupportedModelError,
)
from youbot_model.models import as_model
from youbot_model.validation import as_matrix, as_vector

__all__ = [
    "PRISMATIC_JOINTS",
    "REVOLUTE_JOINTS",
    "PoEModel",
    "UnsupportedModelError",
    "analytic_jacobian",
    "body_jacobian",
    "extract",
    "fk",
    "link_poses",
    "pose_vector",
    "spatial_jacobian",
    "tool_kinematics",
    "world_jacobian",
    "world_jacobian_dot",
]

#: Pinocchio joint models read as revolute (one rotation, unit axis).
REVOLUTE_JOINTS = frozenset({"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"})
#: Pinocchio joint models read as prismatic (one translation, unit axis).
PRISMATIC_JOINTS = frozenset({"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"})
_UNIT_TOL = 1e-9  # tolerance on |ω| = 1 (revolute) and |v| = 1, ω = 0 (prismatic)


@dataclass(frozen=True, eq=False)
class PoEModel:
    """A serial robot as a product of exponentials (thesis eqs. (2), (7), (27)-(36)).

    All arrays are float64 and read-only.  ``n`` joints; frame ``s`` = the reference frame.

    Attributes:
        twists: (6, n) joint twists ``ξᵢ = [vᵢ; ωᵢ]`` in ``s`` at ``q_ref`` (thesis eq. (2));
            |ω| = 1 for revolute joints, ω = 0 and |v| = 1 for prismatic ones.
        g_st0: (4, 4) tool pose in ``s`` at ``q_ref``, p [m] (thesis eq. (7), ``g_st(0)``).
        q_ref: (n,) reference configuration [rad | m]; ``θ = q − q_ref``.
        joint_types: ``'revolute'`` or ``'prismatic'`` per joint (default: from the twists).
        link_frames0: (n, 4, 4) pose ``g_sl_i(0)`` in ``s`` of body i's frame (Pinocchio's joint
            frame i, where ``model.inertias[i]`` is expressed) at ``q_ref`` (thesis eq. (30)),
            or None if not known.
        link_inertias: (n, 6, 6) spatial inertia ``𝓜ᵢ`` of body i in its own frame, ``[v; ω]``
            ordering, ``[[m I, −m ĉ], [m ĉ, I_c − m ĉĉ]]`` (= Pinocchio ``Inertia.matrix()``;
            thesis eq. (27)) [kg, kg·m, kg·m²], or None.
        gravity: (3,) gravitational acceleration [m/s²] in ``s``.
        damping: (n,) viscous coefficients dᵢ [N·m·s/rad | N·s/m] (thesis eq. (41)).
        friction: (n,) Coulomb coefficients fᵢ [N·m | N] (thesis eq. (41)).
        base_frame: name of the frame ``s`` coincides with at ``q_ref``.
        tool_frame: name of the tool frame.
        joint_names: name per joint.
        n_tool: the tool is carried by body ``n_tool``: joints ``n_tool+1 … n`` do not move it
            (their Jacobian columns are zero); ``n`` for a tool on the last body.
    """

    twists: np.ndarray
    g_st0: np.ndarray
    q_ref: np.ndarray | None = None
    joint_types: tuple[str, ...] | None = None
    link_frames0: np.ndarray | None = None
    link_inertias: np.ndarray | None = None
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    damping: np.ndarray | None = None
    friction: np.ndarray | None = None
    base_frame: str = "universe"
    tool_frame: str = "tool"
    joint_names: tuple[str, ...] | None = None
    n_tool: int | None = None
    # precomputed per joint for the screw motions (thesis eq. (6)), see _joint_exponentials
    _W: np.ndarray = field(init=False, repr=False)  # (n, 3, 3) ω̂
    _W2: np.ndarray = field(init=False, repr=False)  # (n, 3, 3) ω̂²
    _c: np.ndarray = field(init=False, repr=False)  # (n, 3) ω × v (0 for prismatic)
    _a: np.ndarray = field(init=False, repr=False)  # (n, 3) ωωᵀv (v for prismatic)

    def __post_init__(self) -> None:
        xi = np.asarray(self.twists, dtype=np.float64)
        if xi.ndim != 2 or xi.shape[0] != 6:
            raise ShapeError(f"twists: expected shape (6, n), got {xi.shape}")
        n = xi.shape[1]
        if not np.all(np.isfinite(xi)):
            raise NonFiniteError("twists: expected finite values")
        types = self.joint_types or tuple(_twist_type(xi[:, i]) for i in range(n))
        _check_twists(xi, types, self.joint_names)
        xi = np.array(xi)
        xi[3:, [i for i, t in enumerate(types) if t == "prismatic"]] = 0.0  # exactly ω = 0
        put = self._put
        put("twists", _frozen(xi))
        put("joint_types", tuple(types))
        put("g_st0", _frozen(as_matrix(self.g_st0, (4, 4), "g_st0", "m")))
        put("q_ref", _frozen(_vector_or(self.q_ref, n, "q_ref", "rad or m", 0.0)))
        put("gravity", _frozen(as_vector(self.gravity, 3, "gravity", "m/s^2")))
        put("damping", _frozen(_vector_or(self.damping, n, "damping", "N·m·s/rad", 0.0)))
        put("friction", _frozen(_vector_or(self.friction, n, "friction", "N·m", 0.0)))
        put("link_frames0", _array_or_none(self.link_frames0, (n, 4, 4), "link_frames0"))
        put("link_inertias", _array_or_none(self.link_inertias, (n, 6, 6), "link_inertias"))
        names = tuple(self.joint_names or (f"joint_{i + 1}" for i in range(n)))
        if len(names) != n:
            raise ShapeError(f"joint_names: expected {n} names, got {len(names)}")
        put("joint_names", names)
        n_tool = n if self.n_tool is None else int(self.n_tool)
        if not 0 <= n_tool <= n:
            raise ShapeError(f"n_tool: expected 0 … {n}, got {self.n_tool}")
        put("n_tool", n_tool)
        self._precompute(tuple(types))

    def _put(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)

    def _precompute(self, joint_types: tuple[str, ...]) -> None:
        """Fill ``_W, _W2, _c, _a`` from the twists and the (checked) joint types."""
        v, w = self.twists[:3].T, self.twists[3:].T  # (n, 3) each
        W = np.array([screws.hat(wi) for wi in w]).reshape(-1, 3, 3)
        rev = np.array([t == "revolute" for t in joint_types], dtype=np.bool_)
        self._put("_W", _frozen(W))
        self._put("_W2", _frozen(W @ W))
        self._put("_c", _frozen(_cross(w.T, v.T).T))
        axial = np.where(rev[:, None], w * np.sum(w * v, axis=1)[:, None], v)
        self._put("_a", _frozen(axial))

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.twists.shape[1]


# ---------------------------------------------------------------- kinematics (numpy only)


def _q(pm: PoEModel, q: object) -> np.ndarray:
    return as_vector(q, pm.n, "q", "rad or m")


def _joint_exponentials(pm: PoEModel, q: np.ndarray) -> np.ndarray:
    """(n, 4, 4) screw motions ``e^{ξ̂ᵢθᵢ}`` of every joint at once (thesis eq. (6))."""
    t = q - pm.q_ref
    s, vers = np.sin(t)[:, None, None], 2.0 * np.sin(0.5 * t)[:, None, None] ** 2  # 1 − cos t
    E = np.zeros((pm.n, 4, 4))
    R = np.eye(3) + s * pm._W + vers * pm._W2  # Rodrigues; prismatic: ω̂ = 0, R = I
    E[:, :3, :3] = R
    E[:, :3, 3] = pm._c - np.einsum("nij,nj->ni", R, pm._c) + pm._a * t[:, None]
    E[:, 3, 3] = 1.0
    return E


def _prefix_products(pm: PoEModel, q: np.ndarray) -> np.ndarray:
    """(n+1, 4, 4): ``G[i] = e^{ξ̂₁θ₁} ⋯ e^{ξ̂ᵢθᵢ}``, ``G[0] = I``."""
    E = _joint_exponentials(pm, q)
    G = np.empty((pm.n + 1, 4, 4))
    G[0] = np.eye(4)
    for i in range(pm.n):
        G[i + 1] = G[i] @ E[i]
    return G


def _fk(pm: PoEModel, G: np.ndarray) -> np.ndarray:
    return G[pm.n_tool] @ pm.g_st0


def fk(pm: PoEModel, q: object) -> np.ndarray:
    """Tool pose ``g_st(q) = Π e^{ξ̂ᵢ(qᵢ − q_refᵢ)} g_st(0)`` in frame ``s`` (thesis eq. (7)).

    Args:
        pm: the robot.
        q: (n,) joint coordinates [rad | m].

    Returns:
        4x4 homogeneous transform of the tool frame in ``s``, p [m].
    """
    return _fk(pm, _prefix_products(pm, _q(pm, q)))


def link_poses(pm: PoEModel, q: object) -> np.ndarray:
    """Poses ``g_sl_i(q) = e^{ξ̂₁θ₁} ⋯ e^{ξ̂ᵢθᵢ} g_sl_i(0)`` of every body frame in ``s``
    (thesis eqs. (7), (30)).

    Args:
        pm: the robot (with ``link_frames0``).
        q: (n,) joint coordinates [rad | m].

    Returns:
        (n, 4, 4) homogeneous transforms, p [m].
    """
    if pm.link_frames0 is None:
        raise ShapeError("link_poses: this PoEModel has no link_frames0")
    G = _prefix_products(pm, _q(pm, q))
    return G[1:] @ pm.link_frames0


def _spatial(pm: PoEModel, G: np.ndarray) -> np.ndarray:
    """``ξ'ᵢ = Ad_{G[i−1]} ξᵢ`` as columns, zero past ``n_tool`` (thesis eqs. (14)-(16))."""
    R, p = G[:-1, :3, :3], G[:-1, :3, 3].T
    w = np.einsum("nij,jn->in", R, pm.twists[3:])
    v = np.einsum("nij,jn->in", R, pm.twists[:3]) + _cross(p, w)
    J = np.concatenate((v, w))
    J[:, pm.n_tool :] = 0.0
    return J


def spatial_jacobian(pm: PoEModel, q: object) -> np.ndarray:
    """Spatial Jacobian ``J^s_st = [ξ₁ ξ'₂ ⋯ ξ'ₙ]``, ``ξ'ᵢ = Ad_{e^{ξ̂₁θ₁}⋯e^{ξ̂ᵢ₋₁θᵢ₋₁}} ξᵢ``
    (thesis eqs. (14)-(16)).

    ``J^s q̇ = (ġ_st g_st⁻¹)^∨``: the tool's spatial twist in ``s`` (the velocity of the body
    point at the origin of ``s``, and ω in ``s``) = Pinocchio's ``WORLD`` frame Jacobian.

    Args:
        pm: the robot.
        q: (n,) joint coordinates [rad | m].

    Returns:
        (6, n) matrix, rows ``[v; ω]`` [m/s, rad/s per unit q̇].
    """
    return _spatial(pm, _prefix_products(pm, _q(pm, q)))


def body_jacobian(pm: PoEModel, q: object) -> np.ndarray:
    """Body Jacobian ``J^b_st = Ad_{g_st⁻¹} J^s_st`` (MLS ch. 3; thesis eqs. (16), (29)).

    ``J^b q̇ = (g_st⁻¹ ġ_st)^∨``: the tool's velocity in the tool frame = Pinocchio's ``LOCAL``.

    Args:
        pm: the robot.
        q: (n,) joint coordinates [rad | m].

    Returns:
        (6, n) matrix, rows ``[v; ω]`` in the tool frame.
    """
    G = _prefix_products(pm, _q(pm, q))
    g = _fk(pm, G)
    Js = _spatial(pm, G)
    R, p = g[:3, :3], g[:3, 3]
    Jw = _world(Js, p)  # Ad_{g⁻¹} = diag(Rᵀ, Rᵀ) Ad_{[I, −p; 0, 1]}
    return np.concatenate((R.T @ Jw[:3], R.T @ Jw[3:]))


def _world(Js: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``Ad_{[I, −p; 0, 1]} J^s``: ``v + ω × p`` is the tool point's velocity (thesis eq. (18))."""
    return np.concatenate((Js[:3] - _cross(p[:, None], Js[3:]), Js[3:]))


def world_jacobian(pm: PoEModel, q: object) -> np.ndarray:
    """Geometric Jacobian ``J = Ad_{[I, −p; 0, 1]} J^s_st`` (thesis eqs. (17)-(18)).

    ``J q̇ = [ṗ; ω]``: the velocity of the tool origin and the tool's angular velocity, both in
    the orientation of ``s`` = Pinocchio's ``LOCAL_WORLD_ALIGNED``.

    Args:
        pm: the robot.
        q: (n,) joint coordinates [rad | m].

    Returns:
        (6, n) matrix, rows ``[ṗ; ω]`` [m/s, rad/s per unit q̇] in ``s``'s orientation.
    """
    G = _prefix_products(pm, _q(pm, q))
    return _world(_spatial(pm, G), _fk(pm, G)[:3, 3])


def world_jacobian_dot(pm: PoEModel, q: object, dq: object) -> np.ndarray:
    """Time derivative ``J̇(q, q̇)`` of :func:`world_jacobian` (thesis eqs. (11), (12), (22)).

    Analytic: the spatial columns move as ``d/dt ξ'ᵢ = [Σ_{j<i} ξ'ⱼ q̇ⱼ, ξ'ᵢ]`` (Lie bracket,
    thesis eq. (39)), and ``d/dt (v − p × ω) = v̇ − ṗ × ω − p × ω̇``.  Equals Pinocchio's
    ``getFrameJacobianTimeVariation(..., LOCAL_WORLD_ALIGNED)``; ``p̈ = J q̈ + J̇ q̇``.

    Args:
        pm: the robot.
        q: (n,) joint coordinates [rad | m].
        dq: (n,) joint velocities [rad/s | m/s].

    Returns:
        (6, n) matrix, the units of :func:`world_jacobian` per second, orientation of ``s``.
    """
    q = _q(pm, q)
    dq = as_vector(dq, pm.n, "dq", "rad/s or m/s")
    G = _prefix_products(pm, q)
    p = _fk(pm, G)[:3, 3]
    Js = _spatial(pm, G)
    return _world_dot(Js, _world(Js, p), p, dq)


def tool_kinematics(pm: PoEModel, q: object, dq: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tool pose, geometric Jacobian and ``J̇ q̇`` from one pass of the prefix products.

    The values of :func:`fk` (thesis eq. (7)), :func:`world_jacobian` (eqs. (14)-(18)) and
    ``world_jacobian_dot(pm, q, dq) @ dq`` (eqs. (11), (12), (22)), with the exponentials
    ``e^{ξ̂ᵢθᵢ}``, their prefix products and the spatial columns ``ξ'ᵢ`` computed once: what a
    Cartesian controller needs every period (``p̈ = J q̈ + J̇ q̇``, twist acceleration in the
    orientation of ``s``).

    Args:
        pm: the robot.
        q: (n,) joint coordinates [rad | m].
        dq: (n,) joint velocities [rad/s | m/s].

    Returns:
        ``(g_st, J, J̇q̇)``: the (4, 4) tool pose in ``s`` (p [m]); the (6, n) Jacobian, rows
        ``[ṗ; ω]`` [m/s, rad/s per unit q̇]; the (6,) vector ``J̇ q̇`` [m/s², rad/s²].

    Raises:
        ShapeError, NonFiniteError: ``q`` or ``dq`` of the wrong length or not finite.
    """
    q = _q(pm, q)
    dq = as_vector(dq, pm.n, "dq", "rad/s or m/s")
    G = _prefix_products(pm, q)
    g = _fk(pm, G)
    p = g[:3, 3]
    Js = _spatial(pm, G)
    J = _world(Js, p)
    return g, J, _world_dot(Js, J, p, dq) @ dq


def _world_dot(Js: np.ndarray, J: np.ndarray, p: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """``J̇`` from the spatial columns ``Js``, ``J = _world(Js, p)`` and ``q̇`` (see
    :func:`world_jacobian_dot`)."""
    V = np.cumsum(Js * dq, axis=1) - Js * dq  # V[:, i] = Σ_{j<i} ξ'ⱼ q̇ⱼ
    dJs = _brackets(V, Js)
    dp = J[:3] @ dq
    dv = dJs[:3] - _cross(dp[:, None], Js[3:]) - _cross(p[:, None], dJs[3:])
    return np.concatenate((dv, dJs[3:]))


def _brackets(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Column-wise Lie brackets ``[Aᵢ, Bᵢ]`` of (6, n) twist arrays (thesis eq. (39))."""
    va, wa, vb, wb = A[:3], A[3:], B[:3], B[3:]
    return np.concatenate((_cross(wa, vb) - _cross(wb, va), _cross(wa, wb)))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Column-wise cross products of (3, n) arrays (broadcasting; np.cross is slow on small ones)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


def pose_vector(pm: PoEModel, q: object) -> np.ndarray:
    """Task vector ``x = [p; ωθ]``, ``ω̂θ = log_m R`` of the tool pose (thesis eq. (10)).

    Args:
        pm: the robot.
        q: (n,) joint coordinates [rad | m].

    Returns:
        6-vector: tool position p [m] in ``s`` and rotation vector ωθ [rad] of ``R_st``,
        θ in [0, π] (:func:`youbot_model.screws.log_so3`).
    """
    g = fk(pm, q)
    return np.concatenate((g[:3, 3], screws.log_so3(g[:3, :3])))


def analytic_jacobian(pm: PoEModel, q: object) -> np.ndarray:
    """Analytic Jacobian ``∂x/∂q`` of :func:`pose_vector` (thesis eq. (11)).

    ``ṗ`` rows as in :func:`world_jacobian`; ``d(ωθ)/dt = J_l⁻¹(ωθ) ω_s``
    (:func:`youbot_model.screws.left_jacobian_so3_inv`).  The rotation vector jumps at θ = π
    (ω and −ω describe the same half turn): there ``x`` is not differentiable.

    Args:
        pm: the robot.
        q: (n,) joint coordinates [rad | m].

    Returns:
        (6, n) matrix [m, rad per unit q].
    """
    G = _prefix_products(pm, _q(pm, q))
    g = _fk(pm, G)
    J = _world(_spatial(pm, G), g[:3, 3])
    phi = screws.log_so3(g[:3, :3])
    J[3:] = screws.left_jacobian_so3_inv(phi) @ J[3:]
    return J


# ---------------------------------------------------------------- extraction (Pinocchio, once)


def extract(
    model: Any,
    tool_frame: str = TOOL_FRAME,
    q_ref: object = None,
    base_frame: str | None = None,
) -> PoEModel:
    """Read a serial Pinocchio model into a :class:`PoEModel` (one kinematics pass at ``q_ref``).

    The joint twists are the columns of Pinocchio's world joint Jacobian at ``q_ref``
    (``computeJointJacobians``), moved to the reference frame ``s`` by ``Ad_{g_ws⁻¹}``; ``s`` is
    the frame ``base_frame`` *at q_ref*, fixed in space afterwards (if ``base_frame`` is carried
    by a joint, e.g. ``base_link`` of the planar youBot, later motion of that joint does not
    move ``s``).  Then ``fk(pm, q)`` equals ``oMf[base](q_ref)⁻¹ · oMf[tool](q)``.

    Args:
        model: ``pinocchio.Model`` or ``pinocchio.RobotWrapper``; every joint 1-dof revolute
            (RX, RY, RZ, RevoluteUnaligned) or prismatic (PX, PY, PZ, PrismaticUnaligned),
            joint i the child of joint i−1.
        tool_frame: name of the tool frame.
        q_ref: (nq,) reference configuration [rad | m]; default ``pinocchio.neutral(model)``.
        base_frame: name of the frame that defines ``s``; default the world (``"universe"``).

    Returns:
        The :class:`PoEModel`.

    Raises:
        UnsupportedModelError: a joint of another type, or a non-serial chain.
        UnknownNameError: ``tool_frame`` or ``base_frame`` is not a frame of the model.
        ShapeError, NonFiniteError: bad ``q_ref``.
    """
    import pinocchio as pin  # the only place Pinocchio is used

    model = as_model(model)
    types = _joint_types(model)
    q0 = pin.neutral(model) if q_ref is None else as_vector(q_ref, model.nq, "q_ref", "rad or m")
    tool_id = _frame_id(model, tool_frame)
    base_id = _frame_id(model, "universe" if base_frame is None else base_frame)
    data = model.createData()
    pin.computeJointJacobians(model, data, q0)  # also the joint placements oMi
    pin.updateFramePlacements(model, data)
    g_sw = screws.inverse_se3(data.oMf[base_id].homogeneous)  # world -> s
    n = model.njoints - 1
    return PoEModel(
        twists=screws.adjoint(g_sw) @ np.asarray(data.J),
        g_st0=g_sw @ data.oMf[tool_id].homogeneous,
        q_ref=q0,
        joint_types=types,
        link_frames0=np.array([g_sw @ data.oMi[i].homogeneous for i in range(1, n + 1)]),
        link_inertias=np.array([model.inertias[i].matrix() for i in range(1, n + 1)]),
        gravity=g_sw[:3, :3] @ np.asarray(model.gravity.linear),
        damping=np.array(model.damping, dtype=np.float64),
        friction=np.array(model.friction, dtype=np.float64),
        base_frame=model.frames[base_id].name,
        tool_frame=tool_frame,
        joint_names=tuple(model.names[1:]),
        n_tool=int(model.frames[tool_id].parentJoint),
    )


def _joint_types(model: Any) -> tuple[str, ...]:
    if model.njoints < 2:
        raise UnsupportedModelError("the model has no joints")
    types = []
    for i in range(1, model.njoints):
        jm, name = model.joints[i], model.names[i]
        kind = jm.shortname()
        if kind in REVOLUTE_JOINTS:
            types.append("revolute")
        elif kind in PRISMATIC_JOINTS:
            types.append("prismatic")
        else:
            raise UnsupportedModelError(
                f"{kind} is not a 1-dof revolute or prismatic joint "
                f"(supported: {', '.join(sorted(REVOLUTE_JOINTS | PRISMATIC_JOINTS))})",
                name,
            )
        if model.parents[i] != i - 1 or jm.idx_q != i - 1 or jm.idx_v != i - 1:
            raise UnsupportedModelError(
                f"not a serial chain: parent is joint {model.parents[i]}, expected {i - 1}", name
            )
    return tuple(types)


def _frame_id(model: Any, name: object) -> int:
    if not isinstance(name, str) or not model.existFrame(name):
        raise UnknownNameError("frame", name, [f.name for f in model.frames])
    return int(model.getFrameId(name))


# ---------------------------------------------------------------- helpers


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64)  # a private copy
    a.setflags(write=False)
    return a


def _vector_or(x: object, n: int, name: str, unit: str, default: float) -> np.ndarray:
    return np.full(n, default) if x is None else as_vector(x, n, name, unit)


def _array_or_none(x: object, shape: tuple[int, ...], name: str) -> np.ndarray | None:
    if x is None:
        return None
    a = np.asarray(x, dtype=np.float64)
    if a.shape != shape:
        raise ShapeError(f"{name}: expected shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name}: expected finite values")
    return _frozen(a)


def _twist_type(xi: np.ndarray) -> str:
    return "prismatic" if not xi[3:].any() else "revolute"


def _check_twists(xi: np.ndarray, types: tuple[str, ...], names: tuple[str, ...] | None) -> None:
    if len(types) != xi.shape[1]:
        raise ShapeError(f"joint_types: expected {xi.shape[1]} entries, got {len(types)}")
    for i, kind in enumerate(types):
        label = names[i] if names else f"joint_{i + 1}"
        v, w = np.linalg.norm(xi[:3, i]), np.linalg.norm(xi[3:, i])
        if kind == "revolute":
            ok = abs(w - 1.0) <= _UNIT_TOL
        elif kind == "prismatic":
            ok = w <= _UNIT_TOL and abs(v - 1.0) <= _UNIT_TOL
        else:
            raise UnsupportedModelError(f"joint type {kind!r}, expected revolute/prismatic", label)
        if not ok:
            raise UnsupportedModelError(
                f"{kind} twist {np.array2string(xi[:, i])} does not have a unit axis", label
            )
