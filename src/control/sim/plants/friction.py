"""The friction law of :class:`~control.sim.plants.PinocchioPlant`, and its implicit treatment.

One definition, used by the plant's Python integrator and implemented, the same arithmetic, by
the compiled ``PlantKernel`` (:mod:`control.core.fastpath`; ``tests/test_plants.py`` compares the
two on every law)::

    F(q̇) = d ⊙ q̇ + g(q̇) ⊙ tanh(q̇ / w)                                        (thesis eq. 41)
    g(q̇) = f                                 friction="coulomb"
    g(q̇) = f + (F_s − f) exp(−(q̇ / v_s)²)    friction="stribeck" (F_s = static_ratio · f)

with ``d`` the viscous coefficients [N·m·s/rad], ``f`` the Coulomb levels [N·m], ``w`` the
width of the smoothed sign [rad/s] (all per joint; N, m for prismatic joints).

The integrator treats ``F`` linearly implicitly (:meth:`FrictionLaw.implicit_terms`): the
Coulomb level ``g`` is taken at the substep's start velocity (explicit: the negative slope of the
Stribeck dip would make the implicit matrix indefinite), the rest is linearised at a velocity
``v_k`` (the substep's start, then the Newton iterates at the kink of tanh)::

    F(x) ≈ F(v_k) + D_k (x − v_k),    D_k = ∂F/∂q̇ (v_k) = diag(d + g/w · sech²(v_k / w))

and ``h D_k`` goes into ABA as joint armature, so that one ABA call solves
``(M + h D_k) q̈ = τ − nle − F(v_k) − D_k (q̇ − v_k)`` (see the plant's class docstring).
"""

from __future__ import annotations

import numpy as np

from youbot_model.exceptions import UnknownNameError

__all__ = ["FRICTION_LAWS", "STRIBECK_STATIC_RATIO", "STRIBECK_VELOCITY", "FrictionLaw"]

#: Friction laws of :class:`~control.sim.plants.PinocchioPlant` (``friction=``).
FRICTION_LAWS = ("coulomb", "stribeck")
#: Stribeck law defaults (``friction="stribeck"``): static peak F_s = 1.5 F_c and Stribeck velocity
#: v_s = 0.05 rad/s.  Typical of geared joints: Armstrong-Hélouvry, Dupont & Canudas de Wit (1994,
#: "A survey of models, analysis tools and compensation methods for the control of machines with
#: friction", Automatica 30(7)) report static/Coulomb ratios of about 1.2–2 and Stribeck
#: velocities of 1e-3–0.1 (rad/s at the joint for harmonic drives); with the youBot URDF's
#: F_c = 0.5 N·m this is a 0.75 N·m breakaway, 25 % of which is gone at 0.027 rad/s and 98 % at
#: 0.1 rad/s.
STRIBECK_STATIC_RATIO = 1.5
STRIBECK_VELOCITY = 0.05


class FrictionLaw:
    """The friction torque ``F(q̇)`` of the module docstring, for one set of coefficients.

    Args:
        damping: ``d`` (nv,) [N·m·s/rad or N·s/m], ≥ 0.
        coulomb: ``f`` (nv,) [N·m or N], ≥ 0 (the Coulomb level F_c).
        width: ``w`` [rad/s or m/s], > 0.
        law: ``"coulomb"`` or ``"stribeck"`` (:data:`FRICTION_LAWS`).
        static_ratio: F_s / F_c of the Stribeck law.
        stribeck_velocity: v_s [rad/s or m/s] of the Stribeck law.

    The arguments are not checked beyond ``law`` (the plant checks its options).
    """

    def __init__(self, damping: np.ndarray, coulomb: np.ndarray, width: float, law: str = "coulomb",
                 static_ratio: float = STRIBECK_STATIC_RATIO,
                 stribeck_velocity: float = STRIBECK_VELOCITY):  # fmt: skip
        if law not in FRICTION_LAWS:
            raise UnknownNameError("friction", law, FRICTION_LAWS)
        self.law = law
        self.damping = np.array(damping, dtype=np.float64)
        self.coulomb = np.array(coulomb, dtype=np.float64)
        self.width = float(width)
        self.static_ratio = float(static_ratio)
        self.stribeck_velocity = float(stribeck_velocity)
        #: whether any joint has Coulomb friction (else F is linear: no kink for Newton to resolve)
        self.has_coulomb = bool(np.any(self.coulomb > 0.0))
        self._iw = 1.0 / self.width
        self._ivs = 1.0 / self.stribeck_velocity
        self._static = self.static_ratio * self.coulomb  # F_s of the Stribeck law
        self._stribeck = law == "stribeck" and self.has_coulomb

    def level(self, dq: np.ndarray) -> np.ndarray:
        """The Coulomb level ``g(q̇)`` (nv,) [N·m or N] at velocity ``dq``: ``f``, or the Stribeck
        ``f + (F_s − f) exp(−(q̇/v_s)²)`` (not a copy for the Coulomb law: do not modify it)."""
        if not self._stribeck:
            return self.coulomb
        u = dq * self._ivs
        return self.coulomb + (self._static - self.coulomb) * np.exp(-(u * u))

    def torque(self, dq: np.ndarray) -> np.ndarray:
        """``F(q̇)`` (nv,) [N·m or N] at velocity ``dq`` [rad/s or m/s]."""
        return self.damping * dq + self.level(dq) * np.tanh(dq * self._iw)

    def implicit_terms(self, dq: np.ndarray, dq_k: np.ndarray, level: np.ndarray,
                       h: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The linearly-implicit friction of a substep of length ``h`` [s] from velocity ``dq``,
        linearised at ``dq_k`` (``dq`` itself for the substep, the iterate for Newton), with the
        Coulomb level ``level`` (:meth:`level` at the substep's start velocity).

        Returns:
            ``(h D_k, F_k)``: the armature [kg·m² or kg] that makes ABA solve the implicit step,
            ``h (d + g/w sech²(dq_k/w))``, and the torque [N·m or N] on the right-hand side,
            ``d dq_k + g tanh(dq_k/w) + D_k (dq − dq_k)`` (``F(dq)`` for ``dq_k = dq``).
        """
        t = np.tanh(dq_k * self._iw)
        slope = self.damping + level * self._iw * (1.0 - t * t)
        if dq_k is dq:
            return h * slope, self.damping * dq + level * t
        return h * slope, self.damping * dq_k + level * t + slope * (dq - dq_k)
