"""The Lagrangian dynamics of a serial arm expanded into the thesis' four basis sets.

From a :class:`~youbot_model.poe.PoEModel` (joint twists ``ξᵢ = [vᵢ; ωᵢ]`` in the reference frame
``s`` at ``q_ref``, body frames ``g_sl(0)``, gravity ``g`` [m/s²]) this module writes, exactly and
with the inertial parameters kept symbolic, the parts of thesis eqs. (61)–(63)

.. math::

    M(\\theta)\\,(\\ddot\\theta_d + \\Lambda\\dot e) = W_M^T \\phi_M(x), \\qquad
    C(\\theta, \\dot\\theta)\\,(\\dot\\theta_d + \\Lambda e) = W_C^T \\phi_C(x), \\qquad
    G(\\theta) = W_G^T \\phi_G(x),

as "a scalar sum of independent functions" (thesis ch. 2, Figure 2-2): every torque component
is a sum of trigonometric modes (:mod:`.trig`) times the velocity-like inputs, with scalar
coefficients.  The coefficients are linear in the inertial parameters π (10 per body, Pinocchio's
order ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`` in the body's joint frame
[kg, kg·m, kg·m²]), so the expansion is stored as a tensor ``A_s[b, i, p]`` and the weights of any
belief are ``W_s = A_s · π`` (no re-expansion for a ±50 % belief).

The dynamics follow thesis eqs. (34)–(40) (Murray, Li & Sastry ch. 4, the numpy version is
:mod:`youbot_model.lagrange`):

.. math::

    M_{ij} = \\sum_{l \\ge \\max(i,j)} (A_{li}\\xi_i)^T \\mathcal M'_l (A_{lj}\\xi_j), \\qquad
    C_{ij} = \\tfrac12 \\sum_k \\Big(\\frac{\\partial M_{ij}}{\\partial\\theta_k}
        + \\frac{\\partial M_{ik}}{\\partial\\theta_j}
        - \\frac{\\partial M_{kj}}{\\partial\\theta_i}\\Big)\\dot\\theta_k, \\qquad
    G_i = \\frac{\\partial P}{\\partial\\theta_i}, \\ P = -\\sum_l g^T (R_l h_l + p_l m_l),

with ``A_li ξ_i`` transported into body l's frame, where its spatial inertia is linear in π:
``𝓜_l = [[m I, −ĥ], [ĥ, I_o]]`` (``h = m c``, ``I_o`` about the frame's origin).

Basis functions (the rows of ``A_s``):

* inertia: ``mode(θ) · v_j`` with ``v = θ̈_d + Λė`` [rad/s²];
* Coriolis: ``mode(θ) · θ̇_k · w_j`` with ``w = θ̇_d + Λe`` [rad/s]; the Christoffel symbol is
  symmetric in (j, k) but ``θ̇_k w_j`` and ``θ̇_j w_k`` are different functions of x, so both count;
* gravity: ``mode(θ)``.

The friction subnet (thesis eq. (64)) needs no expansion: ``[θ̇ᵢ, sgn θ̇ᵢ]`` per joint
(:mod:`.bases`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from control.core.thesis_fln import trig
from control.core.thesis_fln.trig import Poly
from youbot_model.exceptions import ShapeError, UnsupportedModelError
from youbot_model.poe import PoEModel
from youbot_model.screws import adjoint, hat, inverse_se3

__all__ = ["PARAMETERS_PER_BODY", "Expansion", "expand"]

#: Inertial parameters per body (Pinocchio's ``toDynamicParameters`` order).
PARAMETERS_PER_BODY = 10
_PITCH_TOL = 1e-9


class Expansion(NamedTuple):
    """The expanded subnets of one arm (arrays; see the module docstring).

    Attributes:
        n: joints.
        prismatic: (n,) bool, the prismatic joints (their coordinate enters as a power).
        mode_freqs: (n_modes, n) int frequency vectors ``k`` of the modes (0 on prismatic joints).
        mode_sin: (n_modes,) bool: ``sin(k·θ)`` (else ``cos``).
        mode_powers: (n_modes, n) int powers of the prismatic coordinates.
        inertia_index: (n_M, 2) int rows ``(mode, j)``: ``φ = mode · v_j``.
        coriolis_index: (n_C, 3) int rows ``(mode, k, j)``: ``φ = mode · θ̇_k · w_j``.
        gravity_index: (n_G,) int: ``φ = mode``.
        inertia: (n_M, n, 10 n) ``A_M[b, i, p]``: ``W_M[b, i] = Σ_p A_M[b, i, p] π_p``.
        coriolis: (n_C, n, 10 n) ``A_C``.
        gravity: (n_G, n, 10 n) ``A_G``.
    """

    n: int
    prismatic: np.ndarray
    mode_freqs: np.ndarray
    mode_sin: np.ndarray
    mode_powers: np.ndarray
    inertia_index: np.ndarray
    coriolis_index: np.ndarray
    gravity_index: np.ndarray
    inertia: np.ndarray
    coriolis: np.ndarray
    gravity: np.ndarray


# ------------------------------------------------------------------ kinematics as polynomials
def _const(x: float) -> Poly:
    return {} if abs(x) <= trig.TOL else {trig.ONE: float(x)}


def _joint_motion(pm: PoEModel, i: int, inverse: bool) -> tuple[list[list[Poly]], list[Poly]]:
    """(R, p) of ``e^{±ξ̂ᵢθᵢ}`` as polynomials in θᵢ (thesis eq. (6)): revolute
    ``R = I ± sin θ ω̂ + (1 − cos θ) ω̂²``, ``p = (I − R)(ω × v)``; prismatic ``R = I``, ``p = ±vθ``."""
    v, w = pm.twists[:3, i], pm.twists[3:, i]
    sgn = -1.0 if inverse else 1.0
    if pm.joint_types is not None and pm.joint_types[i] == "prismatic":
        R = [[_const(1.0 if a == b else 0.0) for b in range(3)] for a in range(3)]
        return R, [trig.scale(trig.pow_var(i), sgn * v[a]) for a in range(3)]
    if abs(float(w @ v)) > _PITCH_TOL:
        raise UnsupportedModelError(f"joint {i + 1} is a screw (pitch {float(w @ v):.3g} m/rad): "
                                    "expected a revolute twist")  # fmt: skip
    W = hat(w)
    W2 = W @ W
    c, s = trig.cos_var(i), trig.sin_var(i)
    R = [[trig.add(_const(float(a == b) + W2[a, b]), trig.scale(s, sgn * W[a, b]), trig.scale(c, -W2[a, b]))
          for b in range(3)] for a in range(3)]  # fmt: skip
    q = np.cross(w, v)
    Wq, W2q = W @ q, W2 @ q  # (I − R) q = −(± s ω̂ q) − (1 − c) ω̂² q
    p = [trig.add(_const(-W2q[a]), trig.scale(s, -sgn * Wq[a]), trig.scale(c, W2q[a])) for a in range(3)]
    return R, p


def _matvec(R: list[list[Poly]], x: list[Poly]) -> list[Poly]:
    out = []
    for row in R:
        acc: Poly = {}
        for r, xb in zip(row, x, strict=True):
            if r and xb:
                trig.axpy(acc, 1.0, trig.mul(r, xb))
        out.append(trig.prune(acc))
    return out


def _cross(a: list[Poly], b: list[Poly]) -> list[Poly]:
    m = trig.mul
    return [trig.add(m(a[1], b[2]), trig.scale(m(a[2], b[1]), -1.0)),
            trig.add(m(a[2], b[0]), trig.scale(m(a[0], b[2]), -1.0)),
            trig.add(m(a[0], b[1]), trig.scale(m(a[1], b[0]), -1.0))]  # fmt: skip


def _const_apply(A: np.ndarray, x: list[Poly]) -> list[Poly]:
    out = []
    for row in A:
        acc: Poly = {}
        for a, xb in zip(row, x, strict=True):
            trig.axpy(acc, float(a), xb)
        out.append(trig.prune(acc))
    return out


def _body_columns(pm: PoEModel) -> list[list[list[Poly]]]:
    """``J[l][i]``: the twist ``A_li ξ_i`` (thesis eq. (34)) in body l's frame, i ≤ l, a 6-list
    ``[v; ω]`` of polynomials in θ_{i+1..l}."""
    n = pm.n
    inv = [_joint_motion(pm, i, inverse=True) for i in range(n)]
    cols: list[list[list[Poly]]] = []
    prev: list[list[Poly]] = []
    for l in range(n):
        R, p = inv[l]
        row = []
        for x in prev:  # Ad(e^{−ξ̂_l θ_l}) x = [R v + p × (R ω); R ω]
            Rv, Rw = _matvec(R, x[:3]), _matvec(R, x[3:])
            row.append([trig.add(a, b) for a, b in zip(Rv, _cross(p, Rw), strict=True)] + Rw)
        row.append([_const(x) for x in pm.twists[:, l]])
        cols.append(row)
        prev = row
    Ad0 = [adjoint(inverse_se3(g)) for g in pm.link_frames0]  # type: ignore[union-attr]
    return [[_const_apply(Ad0[l], x) for x in cols[l]] for l in range(n)]


def _inertia_forms(Ji: list[Poly], Jj: list[Poly]) -> list[Poly]:
    """``J_iᵀ (∂𝓜/∂π_k) J_j`` for the 10 parameters of one body (thesis eq. (35), 𝓜 linear in π)."""
    m = trig.mul
    vi, wi, vj, wj = Ji[:3], Ji[3:], Jj[:3], Jj[3:]
    mass = trig.add(*(m(vi[a], vj[a]) for a in range(3)))
    c1, c2 = _cross(vj, wi), _cross(vi, wj)  # h·(v_i × ω_j + v_j × ω_i)
    h = [trig.add(c1[a], c2[a]) for a in range(3)]

    def ww(a: int, b: int) -> Poly:
        return m(wi[a], wj[b]) if a == b else trig.add(m(wi[a], wj[b]), m(wi[b], wj[a]))

    return [mass, *h, ww(0, 0), ww(0, 1), ww(1, 1), ww(0, 2), ww(1, 2), ww(2, 2)]


def _mass_matrix(pm: PoEModel) -> dict[tuple[int, int, int], Poly]:
    """``M[(i, j, p)]``: the coefficient polynomial of π_p in M_ij (i ≤ j), thesis eq. (35)."""
    J = _body_columns(pm)
    out: dict[tuple[int, int, int], Poly] = {}
    for l in range(pm.n):
        for i in range(l + 1):
            for j in range(i, l + 1):
                for k, f in enumerate(_inertia_forms(J[l][i], J[l][j])):
                    if f:
                        out[(i, j, PARAMETERS_PER_BODY * l + k)] = f
    return out


def _potential(pm: PoEModel) -> dict[int, Poly]:
    """``P[p]``: the coefficient polynomial of π_p in the potential energy (thesis eqs. (25), (40))."""
    g = np.asarray(pm.gravity, dtype=np.float64)
    u = [_const(x) for x in g]  # gᵀ R_F (a row), R_F of the prefix product (thesis eq. (7))
    gp: Poly = {}  # gᵀ p_F
    out: dict[int, Poly] = {}
    for l in range(pm.n):
        R, p = _joint_motion(pm, l, inverse=False)
        gp = trig.add(gp, *(trig.mul(u[a], p[a]) for a in range(3)))
        u = [trig.add(*(trig.mul(u[a], R[a][b]) for a in range(3))) for b in range(3)]
        g0 = pm.link_frames0[l]  # type: ignore[index]
        R0, p0 = g0[:3, :3], g0[:3, 3]
        base = PARAMETERS_PER_BODY * l
        out[base] = trig.scale(trig.add(gp, *(trig.scale(u[a], p0[a]) for a in range(3))), -1.0)
        for c in range(3):  # m c_c: −gᵀ R_F R0[:, c]
            out[base + 1 + c] = trig.add(*(trig.scale(u[a], -R0[a, c]) for a in range(3)))
    return out


# ------------------------------------------------------------------ assembly
class _Table:
    """Rows of one subnet: a basis key -> row index, and the entries ``(row, i, p) -> value``."""

    def __init__(self) -> None:
        self.rows: dict[tuple, int] = {}
        self.entries: dict[tuple[int, int, int], float] = {}

    def add(self, basis: tuple, i: int, p: int, value: float) -> None:
        b = self.rows.setdefault(basis, len(self.rows))
        k = (b, i, p)
        self.entries[k] = self.entries.get(k, 0.0) + value

    def dense(self, n: int, n_par: int, modes: dict) -> tuple[np.ndarray, np.ndarray]:
        keep = {}
        for (b, i, p), v in self.entries.items():
            if abs(v) > trig.TOL:
                keep[(b, i, p)] = v
        used = sorted({b for b, _, _ in keep}, key=lambda b: b)
        order = sorted(used, key=lambda b: _sort_key(self._basis_of(b)))
        new = {b: r for r, b in enumerate(order)}
        A = np.zeros((len(order), n, n_par))
        for (b, i, p), v in keep.items():
            A[new[b], i, p] = v
        index = np.array([[modes.setdefault(self._basis_of(b)[0], len(modes)), *self._basis_of(b)[1:]]
                          for b in order], dtype=np.int64).reshape(len(order), -1)  # fmt: skip
        return index, A

    def _basis_of(self, b: int) -> tuple:
        if not hasattr(self, "_inv"):
            self._inv = {v: k for k, v in self.rows.items()}
        return self._inv[b]


def _sort_key(basis: tuple) -> tuple:
    (K, s, P), *rest = basis
    return (*rest, P, K, s)


def expand(pm: PoEModel) -> Expansion:
    """The four-subnet expansion of ``pm`` (module docstring): exact, parameters symbolic.

    Raises:
        ShapeError: ``pm`` has no link frames / inertias.
        UnsupportedModelError: a revolute twist with a pitch (a screw joint).
    """
    if pm.link_frames0 is None or pm.link_inertias is None:
        raise ShapeError("this PoEModel has no link_frames0 / link_inertias: no dynamics to expand")
    n = pm.n
    prism = [t == "prismatic" for t in pm.joint_types]  # type: ignore[union-attr]
    n_par = PARAMETERS_PER_BODY * n
    M = _mass_matrix(pm)
    inertia, coriolis, gravity = _Table(), _Table(), _Table()

    def entry(i: int, j: int, p: int) -> Poly:
        return M.get((min(i, j), max(i, j), p), {})

    dM: dict[tuple[int, int, int, int], Poly] = {}  # (k, i, j, p) -> ∂M_ij/∂θ_k, i ≤ j

    def dentry(k: int, i: int, j: int, p: int) -> Poly:
        key = (k, min(i, j), max(i, j), p)
        if key not in dM:
            dM[key] = trig.derivative(entry(i, j, p), k, prism[k])
        return dM[key]

    params = sorted({p for (_, _, p) in M})
    for p in params:
        for i in range(n):
            for j in range(n):
                for mode, c in entry(i, j, p).items():
                    inertia.add((mode, j), i, p, c)
                for k in range(n):  # Christoffel symbol c_ijk (thesis eq. (37)), times θ̇_k w_j
                    f: Poly = {}
                    trig.axpy(f, 0.5, dentry(k, i, j, p))
                    trig.axpy(f, 0.5, dentry(j, i, k, p))
                    trig.axpy(f, -0.5, dentry(i, k, j, p))
                    for mode, c in trig.prune(f).items():
                        coriolis.add((mode, k, j), i, p, c)
    for p, P in _potential(pm).items():
        for i in range(n):
            for mode, c in trig.derivative(P, i, prism[i]).items():
                gravity.add((mode,), i, p, c)
    modes: dict = {}
    iM, AM = inertia.dense(n, n_par, modes)
    iC, AC = coriolis.dense(n, n_par, modes)
    iG, AG = gravity.dense(n, n_par, modes)
    keys = sorted(modes, key=lambda k: modes[k])
    freqs = np.array([trig.digits(K, n, True) for K, _, _ in keys], dtype=np.int64).reshape(-1, n)
    powers = np.array([trig.digits(P, n, False) for _, _, P in keys], dtype=np.int64).reshape(-1, n)
    return Expansion(n=n, prismatic=np.array(prism, dtype=bool), mode_freqs=freqs,
                     mode_sin=np.array([s == 1 for _, s, _ in keys], dtype=bool), mode_powers=powers,
                     inertia_index=iM, coriolis_index=iC, gravity_index=iG.reshape(-1),
                     inertia=AM, coriolis=AC, gravity=AG)  # fmt: skip
