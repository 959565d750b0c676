"""The four basis sets φ_M, φ_C, φ_G, φ_F of the functional-link network (thesis Figure 2-2).

:class:`Bases` evaluates them in numpy from the index arrays of an
:class:`~control.core.thesis_fln.expansion.Expansion`: the trigonometric modes once per step,

.. math::

    m_r(\\theta) = \\mathrm{trig}_r(k_r\\cdot\\theta)\\prod_p \\theta_p^{n_{r,p}}, \\qquad
    \\theta = q - q_{ref},

then every basis function is a product of a mode and the inputs of x (thesis eq. (46)):

.. math::

    \\phi_M = m_r\\, v_j, \\quad \\phi_C = m_r\\, \\dot\\theta_k\\, w_j, \\quad \\phi_G = m_r, \\quad
    \\phi_F = [u_i,\\ \\tanh(u_i / w_c)]

with ``v = θ̈_d + Λė`` [rad/s²] (thesis eq. (61)), ``w = θ̇_d + Λe`` [rad/s] (eq. (62)), and the
friction input ``u`` [rad/s] (eq. (64), viscous + Coulomb of eq. (41), the sign smoothed over
``w_c`` [rad/s]).  The initial weights are the linear map of the believed parameters,
``W_s = A_s · π`` (:meth:`Bases.weights`): ``Ŵ_sᵀ φ_s`` is then the believed model's torque
exactly (``ε_s = 0``, thesis ch. 2).

:meth:`Bases.expressions` renders the basis as sympy expressions (for reading and documentation;
:meth:`Bases.lambdified` compiles them with ``sympy.lambdify(cse=True)``, an independent check of
the numpy evaluation).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from control.core.thesis_fln.expansion import Expansion
from youbot_model.exceptions import ShapeError

__all__ = ["SUBNET_NAMES", "Bases"]

#: The subnets of thesis eqs. (61)–(64), in the order of the weight vector.
SUBNET_NAMES = ("inertia", "coriolis", "gravity", "friction")


class Bases:
    """Evaluate the basis sets of one arm (see the module docstring).

    Args:
        expansion: the arm's :class:`Expansion` (from :func:`~.cache.load_expansion`).
        q_ref: (n,) the reference configuration of the expansion [rad | m] (``θ = q − q_ref``).

    Attributes:
        n: joints.
        counts: basis functions per subnet, ``{"inertia": n_M, ...}`` (friction: ``2 n``).
    """

    def __init__(self, expansion: Expansion, q_ref: np.ndarray):
        ex = self.expansion = expansion
        self.n = n = int(ex.n)
        self.q_ref = np.array(q_ref, dtype=np.float64)
        if self.q_ref.shape != (n,):
            raise ShapeError(f"q_ref: expected {n} entries, got shape {self.q_ref.shape}")
        self._freqs = np.ascontiguousarray(ex.mode_freqs, dtype=np.float64)
        self._sin = np.flatnonzero(ex.mode_sin)
        self._prism = bool(ex.prismatic.any())
        self._powers = ex.mode_powers
        self._m_mode, self._m_j = ex.inertia_index[:, 0].copy(), ex.inertia_index[:, 1].copy()
        self._c_mode = ex.coriolis_index[:, 0].copy()
        self._c_kj = ex.coriolis_index[:, 1] * n + ex.coriolis_index[:, 2]  # into (θ̇ ⊗ w).ravel()
        self._g_mode = ex.gravity_index.copy()
        self._modes = np.empty(len(self._freqs))
        self.counts = {"inertia": len(self._m_mode), "coriolis": len(self._c_mode),
                       "gravity": len(self._g_mode), "friction": 2 * n}  # fmt: skip

    # ------------------------------------------------------------------ evaluation
    def modes(self, q: np.ndarray) -> np.ndarray:
        """The mode values ``m_r(q − q_ref)`` (n_modes,) [1, or m^k with prismatic joints]; the
        returned array is a buffer reused by the next call."""
        th = q - self.q_ref
        ang = self._freqs @ th
        out = self._modes
        np.cos(ang, out=out)
        out[self._sin] = np.sin(ang[self._sin])
        if self._prism:
            out *= np.prod(th[None, :] ** self._powers, axis=1)
        return out

    def phi(self, q: np.ndarray, dq: np.ndarray, v: np.ndarray, w: np.ndarray, u: np.ndarray,
            width: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
        """``(φ_M, φ_C, φ_G, φ_F)`` at the measured ``q`` [rad], ``dq`` [rad/s], ``v = θ̈_d + Λė``
        [rad/s²], ``w = θ̇_d + Λe`` [rad/s] and the friction input ``u`` [rad/s] (Coulomb sign
        smoothed as ``tanh(u / width)``, ``width`` [rad/s])."""
        m = self.modes(q)
        phi_m = m[self._m_mode] * v[self._m_j]
        phi_c = m[self._c_mode] * np.multiply.outer(dq, w).ravel()[self._c_kj]
        phi_g = m[self._g_mode]
        phi_f = np.concatenate([u, np.tanh(u / width)])
        return phi_m, phi_c, phi_g, phi_f

    # ------------------------------------------------------------------ weights
    def weights(self, pi: np.ndarray, damping: np.ndarray, friction: np.ndarray) -> dict[str, np.ndarray]:
        """The weights ``Ŵ_s`` (n_basis_s, n) that make ``Ŵ_sᵀ φ_s`` the model with inertial
        parameters ``pi`` (10 n, Pinocchio's order [kg, kg·m, kg·m²]), viscous coefficients
        ``damping`` [N·m·s/rad] and Coulomb coefficients ``friction`` [N·m] (fresh arrays)."""
        pi = np.asarray(pi, dtype=np.float64)
        n, ex = self.n, self.expansion
        if pi.shape != (10 * n,):
            raise ShapeError(f"pi: expected {10 * n} inertial parameters, got shape {pi.shape}")
        W_f = np.zeros((2 * n, n))
        W_f[np.arange(n), np.arange(n)] = damping
        W_f[n + np.arange(n), np.arange(n)] = friction
        return {"inertia": ex.inertia @ pi, "coriolis": ex.coriolis @ pi, "gravity": ex.gravity @ pi,
                "friction": W_f}  # fmt: skip

    def weight_scales(self, pi_scales: np.ndarray, friction_scales: np.ndarray) -> dict[str, np.ndarray]:
        """Size of every weight (n_basis_s, n): ``Σ_p |A_s[b, i, p]| s_p`` for parameter sizes
        ``pi_scales`` (10 n) — how far the weight moves when every parameter is off by its size;
        zero exactly where the weight is zero for every parameter value (a structural zero).
        Friction: ``friction_scales`` (2 n: viscous [N·m·s/rad], then Coulomb [N·m]) on the
        diagonal."""
        s = np.asarray(pi_scales, dtype=np.float64)
        ex, n = self.expansion, self.n
        S_f = np.zeros((2 * n, n))
        fs = np.asarray(friction_scales, dtype=np.float64)
        S_f[np.arange(n), np.arange(n)] = fs[:n]
        S_f[n + np.arange(n), np.arange(n)] = fs[n:]
        return {"inertia": np.abs(ex.inertia) @ s, "coriolis": np.abs(ex.coriolis) @ s,
                "gravity": np.abs(ex.gravity) @ s, "friction": S_f}  # fmt: skip

    # ------------------------------------------------------------------ sympy
    def symbols(self) -> dict[str, Any]:
        """The sympy symbols of x: ``q`` (θ = q − q_ref), ``dq``, ``v``, ``w``, ``u`` (lists of n)."""
        import sympy as sp

        n = self.n
        return {name: list(sp.symbols(f"{name}1:{n + 1}", real=True)) for name in ("q", "dq", "v", "w", "u")}

    def expressions(self, width: float = 0.005) -> dict[str, list[Any]]:
        """The basis functions as sympy expressions of :meth:`symbols`, per subnet (thesis
        eqs. (61)–(65)); e.g. ``sin(q3 + q4 + q5)``-like gravity modes."""
        import sympy as sp

        x = self.symbols()
        th = [qi - sp.Float(r) if r else qi for qi, r in zip(x["q"], self.q_ref, strict=True)]
        ex = self.expansion
        modes = []
        for f, s, pw in zip(ex.mode_freqs, ex.mode_sin, ex.mode_powers, strict=True):
            terms = (int(k) * t for k, t, p in zip(f, th, ex.prismatic, strict=True) if not p)
            arg = sum(terms, sp.Integer(0))
            mono = sp.Mul(*(t ** int(e) for t, e, p in zip(th, pw, ex.prismatic, strict=True) if p))
            modes.append((sp.sin(arg) if s else sp.cos(arg)) * mono)
        u = x["u"]
        return {
            "inertia": [modes[r] * x["v"][j] for r, j in ex.inertia_index],
            "coriolis": [modes[r] * x["dq"][k] * x["w"][j] for r, k, j in ex.coriolis_index],
            "gravity": [modes[r] for r in ex.gravity_index],
            "friction": [*u, *(sp.tanh(ui / sp.Float(width)) for ui in u)],
        }

    def lambdified(self, width: float = 0.005):
        """``f(q, dq, v, w, u) -> [φ_M, φ_C, φ_G, φ_F]`` compiled by ``sympy.lambdify`` with common
        subexpression elimination (``cse=True``) into numpy."""
        import sympy as sp

        x = self.symbols()
        exprs = self.expressions(width)
        flat = [e for name in SUBNET_NAMES for e in exprs[name]]
        f = sp.lambdify([x["q"], x["dq"], x["v"], x["w"], x["u"]], flat, modules="numpy", cse=True)
        sizes = np.cumsum([len(exprs[name]) for name in SUBNET_NAMES])[:-1]

        def evaluate(q, dq, v, w, u):
            out = np.array(f(q, dq, v, w, u), dtype=np.float64)
            return np.split(out, sizes)

        return evaluate
