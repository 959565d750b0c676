"""The friction law of :class:`~control.sim.plants.PinocchioPlant`, and its implicit treatment.

One definition, used by the plant's Python integrator and implemented, the same arithmetic, by
the compiled ``PlantKernel`` (:mod:`control.core.fastpath`; ``tests/test_plants.py`` compares the
two on every law the kernel implements)::

    F(q̇) = d ⊙ q̇ + g(q̇) ⊙ tanh(q̇ / w) + δ ⊙ |tanh(q̇ / w)|                     (thesis eq. 41)
    g(q̇) = f                                 friction="coulomb"
    g(q̇) = f + (F_s − f) exp(−(q̇ / v_s)²)    friction="stribeck" (F_s = static_ratio · f)
                                              friction="params": F_s, v_s per joint

with ``d`` the viscous coefficients [N·m·s/rad], ``f`` the Coulomb levels [N·m], ``w`` the
width of the smoothed sign [rad/s] (all per joint; N, m for prismatic joints) and ``δ`` the
asymmetry [N·m] (zero but for ``friction="params"``: the level is f + δ moving in the positive
direction, f − δ in the negative one).  ``friction="params"`` is the law of a parameter file
(:class:`youbot_model.params.FrictionParameters`: per joint F_s, v_s, δ).

The integrator treats ``F`` linearly implicitly (:meth:`FrictionLaw.implicit_terms`): the
Coulomb level ``g`` is taken at the substep's start velocity (explicit: the negative slope of the
Stribeck dip would make the implicit matrix indefinite), the rest is linearised at a velocity
``v_k`` (the substep's start, then the Newton iterates at the kink of tanh)::

    F(x) ≈ F(v_k) + D_k (x − v_k),    D_k = diag(d + max(g + δ sgn v_k, 0)/w · sech²(v_k / w))

(``D_k = ∂F/∂q̇ (v_k)`` with ``g`` frozen: ``g tanh + δ|tanh| = (g + δ sgn q̇) tanh``; the
asymmetry term is even in q̇, so with |δ| <= g the frozen law is monotone and ``D_k >= d``), and
``h D_k`` goes into ABA as joint armature, so that one ABA call solves
``(M + h D_k) q̈ = τ − nle − F(v_k) − D_k (q̇ − v_k)`` (see the plant's class docstring).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from youbot_model.exceptions import UnknownNameError
from youbot_model.params import FrictionParameters

__all__ = ["FRICTION_LAWS", "STRIBECK_STATIC_RATIO", "STRIBECK_VELOCITY", "FrictionLaw", "joint_law"]

#: Friction laws of :class:`~control.sim.plants.PinocchioPlant` (``friction=``).
FRICTION_LAWS = ("coulomb", "stribeck", "params")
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
        law: ``"coulomb"``, ``"stribeck"`` or ``"params"`` (:data:`FRICTION_LAWS`).
        static_ratio: F_s / F_c of the Stribeck law (``"stribeck"``).
        stribeck_velocity: v_s [rad/s or m/s] of the Stribeck law: a number, or (nv,) per joint
            (``"params"``).
        static: F_s (nv,) [N·m or N] per joint (``"params"``; default ``f``: no Stribeck term).
        asymmetry: δ (nv,) [N·m or N] per joint (``"params"``; default 0).

    The arguments are not checked beyond ``law`` (the plant checks its options, the parameter
    file its keys).
    """

    def __init__(self, damping: np.ndarray, coulomb: np.ndarray, width: float, law: str = "coulomb",
                 static_ratio: float = STRIBECK_STATIC_RATIO,
                 stribeck_velocity: float | np.ndarray = STRIBECK_VELOCITY, *,
                 static: np.ndarray | None = None, asymmetry: np.ndarray | None = None):  # fmt: skip
        if law not in FRICTION_LAWS:
            raise UnknownNameError("friction", law, FRICTION_LAWS)
        self.law = law
        self.damping = np.array(damping, dtype=np.float64)
        self.coulomb = np.array(coulomb, dtype=np.float64)
        self.width = float(width)
        self.static_ratio = float(static_ratio)
        per_joint = law == "params"
        vs = np.asarray(stribeck_velocity, dtype=np.float64)
        #: v_s [rad/s or m/s]: a number (``"coulomb"``, ``"stribeck"``) or (nv,) (``"params"``)
        self.stribeck_velocity: float | np.ndarray = (np.broadcast_to(vs, self.coulomb.shape).copy()
                                                      if per_joint else float(vs))  # fmt: skip
        self._iw = 1.0 / self.width
        self._ivs = 1.0 / self.stribeck_velocity
        #: F_s (nv,) [N·m or N]: the level at rest of the Stribeck law (= f for the Coulomb law)
        if per_joint and static is not None:
            self.static = np.array(static, dtype=np.float64)
        else:
            self.static = self.static_ratio * self.coulomb if law == "stribeck" else self.coulomb.copy()
        #: δ (nv,) [N·m or N]: the asymmetry (zero but for ``"params"``)
        self.asymmetry = (np.array(asymmetry, dtype=np.float64) if per_joint and asymmetry is not None
                          else np.zeros_like(self.coulomb))  # fmt: skip
        self._static = self.static
        #: whether any joint has Coulomb friction (else F is linear: no kink for Newton to resolve)
        self.has_coulomb = bool(np.any(self.coulomb > 0.0) or np.any(self.static > 0.0))
        if law == "stribeck":
            self._stribeck = self.has_coulomb
        else:
            self._stribeck = per_joint and not np.array_equal(self.static, self.coulomb)
        self._asym = bool(np.any(self.asymmetry))

    @property
    def compiled_law(self) -> bool:
        """Whether the compiled ``PlantKernel`` implements this law: the Coulomb one, or the
        Stribeck one of a single F_s / F_c ratio and v_s, without asymmetry."""
        return self.law != "params" or not (self._stribeck or self._asym)

    def level(self, dq: np.ndarray) -> np.ndarray:
        """The Coulomb level ``g(q̇)`` (nv,) [N·m or N] at velocity ``dq``: ``f``, or the Stribeck
        ``f + (F_s − f) exp(−(q̇/v_s)²)`` (not a copy for the Coulomb law: do not modify it)."""
        if not self._stribeck:
            return self.coulomb
        u = dq * self._ivs
        return self.coulomb + (self._static - self.coulomb) * np.exp(-(u * u))

    def torque(self, dq: np.ndarray) -> np.ndarray:
        """``F(q̇)`` (nv,) [N·m or N] at velocity ``dq`` [rad/s or m/s]."""
        t = np.tanh(dq * self._iw)
        if self._asym:
            return self.damping * dq + self.level(dq) * t + self.asymmetry * np.abs(t)
        return self.damping * dq + self.level(dq) * t

    def implicit_terms(self, dq: np.ndarray, dq_k: np.ndarray, level: np.ndarray,
                       h: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The linearly-implicit friction of a substep of length ``h`` [s] from velocity ``dq``,
        linearised at ``dq_k`` (``dq`` itself for the substep, the iterate for Newton), with the
        Coulomb level ``level`` (:meth:`level` at the substep's start velocity).

        Returns:
            ``(h D_k, F_k)``: the armature [kg·m² or kg] that makes ABA solve the implicit step,
            ``h (d + max(g + δ sgn dq_k, 0)/w sech²(dq_k/w))``, and the torque [N·m or N] on the
            right-hand side, ``d dq_k + g tanh(dq_k/w) + δ |tanh(dq_k/w)| + D_k (dq − dq_k)``
            (``F(dq)`` for ``dq_k = dq``).
        """
        t = np.tanh(dq_k * self._iw)
        if self._asym:  # g tanh + δ|tanh| = (g + δ sgn) tanh; the slope of a level < 0 not taken
            lev = level + self.asymmetry * np.sign(t)
            slope = self.damping + np.maximum(lev, 0.0) * self._iw * (1.0 - t * t)
        else:
            lev = level
            slope = self.damping + level * self._iw * (1.0 - t * t)
        if dq_k is dq:
            return h * slope, self.damping * dq + lev * t
        return h * slope, self.damping * dq_k + lev * t + slope * (dq - dq_k)


def joint_law(model: Any, parameters: FrictionParameters | None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:  # fmt: skip
    """A parameter file's per-joint law on the velocities of ``model`` (a ``pinocchio.Model``):
    ``(F_s, v_s, δ)``, each (nv,): F_s [N·m or N] of a joint with a Stribeck term, NaN for one
    without (its level at rest is then its Coulomb level, whatever the model's friction), v_s
    [rad/s or m/s] (1 where unused) and δ [N·m or N].  None when ``parameters`` is not a
    :class:`~youbot_model.params.FrictionParameters` (None: a bare model) or its law is viscous +
    Coulomb only.  Joints of ``model`` that
    ``parameters`` does not name (a mobile base) have the plain law.
    """
    if not isinstance(parameters, FrictionParameters) or parameters.plain:
        return None
    nv = int(model.nv)
    static, vs, asym = np.full(nv, np.nan), np.ones(nv), np.zeros(nv)
    for k, name in enumerate(parameters.joints):
        if not model.existJointName(name) or model.joints[model.getJointId(name)].nv != 1:
            continue
        i = model.joints[model.getJointId(name)].idx_v
        if parameters.static[k] != parameters.coulomb[k]:
            static[i], vs[i] = float(parameters.static[k]), float(parameters.stribeck_velocity[k])
        asym[i] = float(parameters.asymmetry[k])
    if np.all(np.isnan(static)) and not np.any(asym):
        return None
    return static, vs, asym
