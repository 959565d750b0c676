"""Lagrangian dynamics of a serial chain from its twists (thesis "Nonlinear Dynamics").

The thesis' eqs. (24)-(42), after Murray, Li & Sastry (1994, ch. 4), in plain numpy: an
independent reference for Pinocchio's recursive algorithms.  The robot is a
:class:`youbot_model.poe.PoEModel`: joint twists ``ξ_i`` (``[v; ω]``) in the reference frame at
``q_ref``, the pose ``g_sl(0)`` of each body's frame at ``q_ref`` and its spatial inertia
``𝓜_l`` in that frame.  The joint coordinates of the exponentials are ``θ = q − q_ref`` [rad or
m]; velocities and accelerations are those of ``q``.

Equation of motion, thesis eq. (24) without the disturbance ``τ_d``::

    M(θ) θ̈ + C(θ, θ̇) θ̇ + G(θ) + F(θ̇) = τ

Units: joint angles [rad] (prismatic joints [m]), velocities [rad/s] ([m/s]), accelerations
[rad/s²] ([m/s²]); torques [N·m] (forces [N]); inertia-matrix entries [kg·m²] between revolute
joints ([kg] between prismatic ones, [kg·m] mixed).  The chain must be serial: joint ``i``'s
body is the parent of joint ``i + 1``.
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np

from youbot_model.exceptions import ShapeError
from youbot_model.poe import PoEModel
from youbot_model.screws import ad, adjoint, exp_twist, inverse_se3
from youbot_model.validation import as_vector

__all__ = [
    "coriolis_matrix",
    "dynamics_matrices",
    "forward_dynamics",
    "friction",
    "gravity",
    "inverse_dynamics",
    "mass_matrix",
    "mass_matrix_derivatives",
    "potential_energy",
]


# --------------------------------------------------------------------------- building blocks


class _Bodies(NamedTuple):
    """What the dynamics needs of a PoE model that does not depend on ``q``."""

    xi: np.ndarray  # (n, 6) joint twists ξ_i as rows, reference frame
    ad_xi: np.ndarray  # (n, 6, 6) ad_{ξ_i} (thesis eq. (39))
    Mp: np.ndarray  # (n, 6, 6) 𝓜'_l of thesis eq. (36)
    m: np.ndarray  # (n,) masses m_l [kg]
    c0: np.ndarray  # (n, 4) centres of mass at q_ref, reference frame, homogeneous [m]


_BODIES: weakref.WeakKeyDictionary[PoEModel, _Bodies] = weakref.WeakKeyDictionary()


def _bodies(pm: PoEModel) -> _Bodies:
    """The constant part of ``pm`` (computed once per model; PoE models are immutable)."""
    if pm not in _BODIES:
        _BODIES[pm] = _constant_part(pm)
    return _BODIES[pm]


def _constant_part(pm: PoEModel) -> _Bodies:
    if pm.link_frames0 is None or pm.link_inertias is None:
        raise ShapeError("this PoEModel has no link_frames0 / link_inertias: no dynamics")
    xi = np.array(pm.twists, dtype=np.float64).T
    g0 = np.asarray(pm.link_frames0, dtype=np.float64)
    Ml = np.asarray(pm.link_inertias, dtype=np.float64)
    Ad = np.array([adjoint(inverse_se3(g)) for g in g0])  # Ad_{g_sl(0)⁻¹}
    m = Ml[:, 0, 0]
    # 𝓜_l = [[m I, −m ĉ], [m ĉ, I_o]]: the centre of mass is vex(m ĉ) / m (body frame)
    c = np.stack([Ml[:, 5, 1], Ml[:, 3, 2], Ml[:, 4, 0]], axis=1) / m[:, None]
    c0 = np.einsum("lab,lb->la", g0, np.hstack([c, np.ones((len(m), 1))]))
    return _Bodies(
        xi=xi,
        ad_xi=np.array([ad(x) for x in xi]),
        Mp=Ad.transpose(0, 2, 1) @ Ml @ Ad,  # thesis eq. (36)
        m=m,
        c0=c0,
    )


def _theta(pm: PoEModel, q: object) -> np.ndarray:
    """Joint coordinates θ = q − q_ref of the exponentials [rad or m]."""
    return as_vector(q, pm.n, "q", "rad or m") - pm.q_ref


def _exponentials(xi: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``E[i] = e^{ξ̂_i θ_i}`` (n, 4, 4), thesis eq. (6)."""
    return np.array([exp_twist(x, t) for x, t in zip(xi, theta, strict=True)])


def _prefix(E: np.ndarray) -> np.ndarray:
    """``F[l] = e^{ξ̂_1θ_1} ⋯ e^{ξ̂_lθ_l}`` (n + 1, 4, 4), ``F[0] = I`` (thesis eq. (7))."""
    F = np.empty((len(E) + 1, 4, 4))
    F[0] = np.eye(4)
    for l, e in enumerate(E):
        F[l + 1] = F[l] @ e
    return F


def _A(E: np.ndarray) -> np.ndarray:
    """The adjoints ``A[l, i] = A_li`` (n, n, 6, 6) of thesis eq. (34).

    ``A_li = Ad((e^{ξ̂_{i+1}θ_{i+1}} ⋯ e^{ξ̂_l θ_l})⁻¹)`` for ``l > i``, ``I`` for ``l = i`` and ``0``
    for ``l < i``; built as ``A_li = A_{l,i+1} Ad(e^{−ξ̂_{i+1}θ_{i+1}})``.
    """
    n = len(E)
    Ad_inv = np.array([adjoint(inverse_se3(e)) for e in E])
    A = np.zeros((n, n, 6, 6))
    for l in range(n):
        A[l, l] = np.eye(6)
        for i in range(l - 1, -1, -1):
            A[l, i] = A[l, i + 1] @ Ad_inv[i + 1]
    return A


def _mass_matrix(AXi: np.ndarray, Mp: np.ndarray) -> np.ndarray:
    """Thesis eq. (35) from ``AXi[l, i] = A_li ξ_i``, which is zero for ``i > l``: that restricts
    the sum to ``l ≥ max(i, j)``."""
    return np.einsum("lia,lja->ij", AXi, AXi @ Mp)


def _mass_matrix_derivatives(b: _Bodies, A: np.ndarray, AXi: np.ndarray) -> np.ndarray:
    """Thesis eq. (38): ``dM[k, i, j] = ∂M_ij/∂θ_k``.

    ``B[k, i] = [A_ki ξ_i, ξ_k] = −ad_{ξ_k} A_ki ξ_i`` (Lie bracket, eq. (39)) is zero for
    ``i ≥ k``; the first term of (38) is ``T[k, i, j] = Σ_l (A_lk B[k, i])ᵀ 𝓜'_l A_lj ξ_j`` and the
    second is ``T[k, j, i]``.
    """
    B = -np.einsum("kia,kba->kib", AXi, b.ad_xi)
    Z = np.einsum("lkab,kib->lkia", A, B)  # Z[l, k, i] = A_lk [A_ki ξ_i, ξ_k]
    T = np.einsum("lkia,lja->kij", Z, AXi @ b.Mp)  # (AXi @ Mp)[l, j] = 𝓜'_l A_lj ξ_j
    return T + T.transpose(0, 2, 1)


def _christoffel(dM: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Thesis eq. (37): ``C_ij = ½ Σ_k (∂M_ij/∂θ_k + ∂M_ik/∂θ_j − ∂M_kj/∂θ_i) θ̇_k``."""
    return 0.5 * (
        np.einsum("kij,k->ij", dM, dq) + np.einsum("jik,k->ij", dM, dq) - np.einsum("ikj,k->ij", dM, dq)
    )


def _gravity(pm: PoEModel, b: _Bodies, F: np.ndarray) -> np.ndarray:
    """Thesis eq. (40) from the prefix products ``F`` (see :func:`gravity`)."""
    f = np.outer(b.m, pm.gravity)  # m_l g [N]
    c = np.einsum("lab,lb->la", F[1:], b.c0)[:, :3]  # c_l(θ) [m]
    W = np.hstack([f, np.cross(c, f)])  # gravity wrenches [N; N·m] at the origin of s
    W = np.cumsum(W[::-1], axis=0)[::-1]  # Σ_{l ≥ i}
    xi_s = np.array([adjoint(g) @ x for g, x in zip(F[:-1], b.xi, strict=True)])  # eq. (15)
    return -np.einsum("ia,ia->i", xi_s, W)


def _dynamics_terms(pm: PoEModel, q: object, dq: np.ndarray, with_friction: bool):
    """``M(θ)`` and ``C(θ, θ̇) θ̇ + G(θ) [+ F(θ̇)]`` from one pass over the chain."""
    b, E, A, AXi = _chain(pm, q)
    h = _christoffel(_mass_matrix_derivatives(b, A, AXi), dq) @ dq + _gravity(pm, b, _prefix(E))
    if with_friction:
        h = h + friction(pm, dq)
    return _mass_matrix(AXi, b.Mp), h


def _chain(pm: PoEModel, q: object) -> tuple[_Bodies, np.ndarray, np.ndarray, np.ndarray]:
    """``(bodies, E, A, AXi)`` at ``q``: the exponentials (eq. (6)), the adjoints of eq. (34)
    and the transported twists ``AXi[l, i] = A_li ξ_i``."""
    b = _bodies(pm)
    E = _exponentials(b.xi, _theta(pm, q))
    A = _A(E)
    return b, E, A, np.einsum("liab,ib->lia", A, b.xi)


# --------------------------------------------------------------------------- public functions


def mass_matrix(pm: PoEModel, q: object) -> np.ndarray:
    """Joint-space inertia matrix ``M(θ)`` [kg·m²], thesis eqs. (34)-(36).

    ``M_ij = Σ_{l ≥ max(i,j)} ξ_iᵀ A_liᵀ 𝓜'_l A_lj ξ_j``.

    Args:
        pm: the robot's twists and body inertias.
        q: joint positions (n,) [rad; m for prismatic joints].

    Returns:
        Symmetric positive-definite (n, n) matrix [kg·m²; kg for prismatic, kg·m mixed].

    Raises:
        ShapeError, NonFiniteError: ``q`` of the wrong length or not finite.
    """
    b, _, _, AXi = _chain(pm, q)
    return _mass_matrix(AXi, b.Mp)


def mass_matrix_derivatives(pm: PoEModel, q: object) -> np.ndarray:
    """Partial derivatives of the inertia matrix, thesis eqs. (38)-(39).

    Args:
        pm: the robot's twists and body inertias.
        q: joint positions (n,) [rad; m].

    Returns:
        (n, n, n) array ``dM`` with ``dM[k] = ∂M/∂θ_k`` [kg·m²/rad] (symmetric in its last two
        indices).

    Raises:
        ShapeError, NonFiniteError: ``q`` of the wrong length or not finite.
    """
    b, _, A, AXi = _chain(pm, q)
    return _mass_matrix_derivatives(b, A, AXi)


def coriolis_matrix(pm: PoEModel, q: object, dq: object) -> np.ndarray:
    """Coriolis and centrifugal matrix ``C(θ, θ̇)`` [kg·m²/s], thesis eq. (37).

    The Christoffel form: ``Ṁ − 2C`` is skew-symmetric and ``C(θ, a) b = C(θ, b) a``.

    Args:
        pm: the robot's twists and body inertias.
        q: joint positions (n,) [rad; m].
        dq: joint velocities (n,) [rad/s; m/s].

    Returns:
        (n, n) matrix; ``C @ dq`` is the Coriolis/centrifugal torque [N·m].

    Raises:
        ShapeError, NonFiniteError: an argument of the wrong length or not finite.
    """
    dq = as_vector(dq, pm.n, "dq", "rad/s or m/s")
    return _christoffel(mass_matrix_derivatives(pm, q), dq)


def dynamics_matrices(pm: PoEModel, q: object, dq: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``M(θ)``, ``C(θ, θ̇)`` and ``G(θ)`` of thesis eq. (24) from one pass over the chain.

    The values of :func:`mass_matrix` (eqs. (34)-(36)), :func:`coriolis_matrix` (eqs. (37)-(39))
    and :func:`gravity` (eq. (40)), with the exponentials, the adjoints ``A_li`` and the
    transported twists ``A_li ξ_i`` computed once: what a model-based controller or an
    integrator of eq. (42) needs at every step.

    Args:
        pm: the robot's twists, body inertias and gravity [m/s²] (reference frame).
        q: joint positions (n,) [rad; m].
        dq: joint velocities (n,) [rad/s; m/s].

    Returns:
        ``(M, C, G)``: the (n, n) inertia matrix [kg·m²], the (n, n) Coriolis and centrifugal
        matrix [kg·m²/s] (``C @ dq`` [N·m]) and the (n,) gravity torques [N·m] (prismatic
        joints: kg, kg/s and N).

    Raises:
        ShapeError, NonFiniteError: an argument of the wrong length or not finite.
    """
    dq = as_vector(dq, pm.n, "dq", "rad/s or m/s")
    b, E, A, AXi = _chain(pm, q)
    M = _mass_matrix(AXi, b.Mp)
    C = _christoffel(_mass_matrix_derivatives(b, A, AXi), dq)
    return M, C, _gravity(pm, b, _prefix(E))


def potential_energy(pm: PoEModel, q: object) -> float:
    """Gravitational potential energy ``P(θ) = −Σ_l m_l gᵀ c_l(θ)`` [J], thesis eqs. (25), (27).

    ``g`` is ``pm.gravity`` [m/s²] and ``c_l`` the centre of mass of body ``l`` [m], both in the
    reference frame (so ``P`` is zero when every centre of mass is at its origin).

    Raises:
        ShapeError, NonFiniteError: ``q`` of the wrong length or not finite.
    """
    b = _bodies(pm)
    F = _prefix(_exponentials(b.xi, _theta(pm, q)))
    c = np.einsum("lab,lb->la", F[1:], b.c0)[:, :3]  # c_l(θ) [m]
    return float(-b.m @ (c @ pm.gravity))


def gravity(pm: PoEModel, q: object) -> np.ndarray:
    """Gravity torque ``G(θ) = ∂P/∂θ`` [N·m], thesis eq. (40).

    Body ``l`` moves with ``∂c_l/∂θ_i = v'_i + ω'_i × c_l`` for ``i ≤ l``, where
    ``ξ'_i = [v'_i; ω'_i] = Ad(e^{ξ̂_1θ_1} ⋯ e^{ξ̂_{i−1}θ_{i−1}}) ξ_i`` is joint ``i``'s current
    twist (thesis eq. (15)); so ``G_i = −ξ'_iᵀ Σ_{l ≥ i} [m_l g; c_l × m_l g]``, the work rate of
    the gravity wrench of the bodies beyond joint ``i``.

    Args:
        pm: the robot's twists, body inertias and gravity [m/s²] (reference frame).
        q: joint positions (n,) [rad; m].

    Returns:
        (n,) joint torques [N·m] (forces [N] for prismatic joints) that hold the robot still.

    Raises:
        ShapeError, NonFiniteError: ``q`` of the wrong length or not finite.
    """
    b = _bodies(pm)
    return _gravity(pm, b, _prefix(_exponentials(b.xi, _theta(pm, q))))


def friction(pm: PoEModel, dq: object, d: object | None = None, f: object | None = None) -> np.ndarray:
    """Joint friction ``F_i = d_i θ̇_i + f_i sgn(θ̇_i)`` [N·m], thesis eq. (41).

    Args:
        pm: the robot (its ``damping`` and ``friction`` are the defaults).
        dq: joint velocities (n,) [rad/s; m/s].
        d: viscous damping (n,) [N·m·s/rad]; default ``pm.damping``.
        f: Coulomb friction (n,) [N·m]; default ``pm.friction``.  ``sgn(0) = 0``.

    Returns:
        (n,) friction torques [N·m] (forces [N] for prismatic joints), opposing ``τ`` in eq. (24).

    Raises:
        ShapeError, NonFiniteError: an argument of the wrong length or not finite.
    """
    n = pm.n
    dq = as_vector(dq, n, "dq", "rad/s or m/s")
    d = as_vector(pm.damping if d is None else d, n, "d", "N·m·s/rad")
    f = as_vector(pm.friction if f is None else f, n, "f", "N·m")
    return d * dq + f * np.sign(dq)


def inverse_dynamics(
    pm: PoEModel, q: object, dq: object, ddq: object, with_friction: bool = False
) -> np.ndarray:
    """Joint torques ``τ = M(θ) θ̈ + C(θ, θ̇) θ̇ + G(θ) [+ F(θ̇)]`` [N·m], thesis eq. (24) with
    ``τ_d = 0``.

    Args:
        pm: the robot.
        q: joint positions (n,) [rad; m].
        dq: joint velocities (n,) [rad/s; m/s].
        ddq: joint accelerations (n,) [rad/s²; m/s²].
        with_friction: add ``F(θ̇)`` of eq. (41) with ``pm.damping`` and ``pm.friction``.

    Returns:
        (n,) joint torques [N·m] (forces [N] for prismatic joints).

    Raises:
        ShapeError, NonFiniteError: an argument of the wrong length or not finite.
    """
    n = pm.n
    dq = as_vector(dq, n, "dq", "rad/s or m/s")
    ddq = as_vector(ddq, n, "ddq", "rad/s² or m/s²")
    M, h = _dynamics_terms(pm, q, dq, with_friction)
    return M @ ddq + h


def forward_dynamics(
    pm: PoEModel, q: object, dq: object, tau: object, with_friction: bool = False
) -> np.ndarray:
    """Joint accelerations ``θ̈ = M(θ)⁻¹ [τ − F(θ̇) − G(θ) − C(θ, θ̇) θ̇]`` [rad/s²], thesis eq. (42).

    ``M`` is not inverted: the linear system is solved.

    Args:
        pm: the robot.
        q: joint positions (n,) [rad; m].
        dq: joint velocities (n,) [rad/s; m/s].
        tau: joint torques (n,) [N·m; N for prismatic joints].
        with_friction: subtract ``F(θ̇)`` of eq. (41) (``pm.damping``, ``pm.friction``).

    Returns:
        (n,) joint accelerations [rad/s²; m/s² for prismatic joints].

    Raises:
        ShapeError, NonFiniteError: an argument of the wrong length or not finite.
    """
    n = pm.n
    dq = as_vector(dq, n, "dq", "rad/s or m/s")
    tau = as_vector(tau, n, "tau", "N·m or N")
    M, h = _dynamics_terms(pm, q, dq, with_friction)
    return np.linalg.solve(M, tau - h)
