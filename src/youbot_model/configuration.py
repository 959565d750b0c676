"""Configurations and their tangent coordinates: models whose joints have more positions than speeds.

Pinocchio builds a URDF ``continuous`` joint as ``JointModelRUBX``/``RUBY``/``RUBZ`` (or
``RevoluteUnboundedUnaligned``): two configuration coordinates ``(cos θ, sin θ)`` and one velocity
``θ̇``.  On such a model ``q`` (a configuration, ``model.nq`` entries) and ``q̇``, ``q̈``, ``τ``
(``model.nv`` entries) differ in length, and a configuration error is not ``q_d − q`` but the
tangent vector ``q_d ⊖ q`` (``pinocchio.difference``); a configuration moves by ``q ⊕ v``
(``pinocchio.integrate``).  Revolute and prismatic joints have ``nq = nv = 1``, where both are the
plain difference and sum.

* :func:`is_euclidean`: ``nq == nv`` (every joint revolute, prismatic or otherwise flat).
* :func:`difference`, :func:`integrate`: ``q1 ⊖ q0`` (nv) and ``q ⊕ v`` (nq).
* :func:`angles`: the nv *tangent coordinates* of q relative to ``pinocchio.neutral``: q itself on
  a revolute or prismatic joint [rad or m], ``atan2(sin θ, cos θ)`` [rad] in (−π, π] on a
  continuous one; :func:`configuration` is its inverse, :func:`tangent_limits` their bounds
  (±inf on a continuous joint).
* :class:`JointCoordinates`: the same maps with the joint indices computed once (for loops).

Joints of other kinds (free flyer, spherical, planar) are handled through Pinocchio's
``difference``/``integrate`` from the neutral configuration, unbounded.  Every function accepts a
``pinocchio.Model`` or a ``RobotWrapper`` (:func:`youbot_model.models.as_model`); frames are not
involved (joint space only).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from youbot_model.models import as_model
from youbot_model.validation import as_vector

__all__ = ["JointCoordinates", "angles", "configuration", "difference", "integrate", "is_euclidean",
           "tangent_limits"]  # fmt: skip

_UNIT = "rad or m"


def _is_unbounded_revolute(joint: object) -> bool:
    """A continuous joint: one velocity, the configuration ``(cos θ, sin θ)``."""
    name = joint.shortname()  # type: ignore[attr-defined]
    return joint.nq == 2 and joint.nv == 1 and ("RUB" in name or "RevoluteUnbounded" in name)  # type: ignore[attr-defined]


class JointCoordinates:
    """The configuration ↔ tangent-coordinate maps of one model, its joint indices computed once.

    The methods take float64 arrays of the right lengths and do not check them (the module's
    functions do); :meth:`angles` and :meth:`configuration` also take stacks of rows
    (``(..., nq)`` and ``(..., nv)``).

    Args:
        model: a ``pinocchio.Model`` or ``RobotWrapper``.

    Attributes:
        model: the ``pinocchio.Model``.
        euclidean: ``nq == nv`` (then :meth:`angles` and :meth:`configuration` return copies of
            their argument).
        continuous: (nv,) bool, the velocity coordinates of continuous joints.
        q_index: (nv,) int, per velocity coordinate the index of its joint's first configuration
            coordinate (``cos θ`` of a continuous joint; ``q[q_index[j]]`` is coordinate j's
            position on a revolute or prismatic joint).
        lower, upper: (nv,) bounds of the tangent coordinates [rad or m] (:func:`tangent_limits`).
    """

    def __init__(self, model: object):
        m: pin.Model = as_model(model)
        self.model, self.euclidean = m, m.nq == m.nv
        lo, hi = np.asarray(m.lowerPositionLimit, float), np.asarray(m.upperPositionLimit, float)
        self.lower, self.upper = np.full(m.nv, -np.inf), np.full(m.nv, np.inf)
        self.continuous = np.zeros(m.nv, dtype=bool)
        self.q_index = np.zeros(m.nv, dtype=int)
        flat_q: list[int] = []
        flat_v: list[int] = []
        cos_q: list[int] = []
        other = False
        for joint in list(m.joints)[1:]:
            iq, iv = joint.idx_q, joint.idx_v
            self.q_index[iv:iv + joint.nv] = iq + np.arange(joint.nv) if joint.nq == joint.nv else iq
            if joint.nq == joint.nv:
                flat_q += range(iq, iq + joint.nq)
                flat_v += range(iv, iv + joint.nv)
                self.lower[iv:iv + joint.nv] = lo[iq:iq + joint.nq]
                self.upper[iv:iv + joint.nv] = hi[iq:iq + joint.nq]
            elif _is_unbounded_revolute(joint):
                cos_q.append(iq)
                self.continuous[iv] = True
            else:
                other = True
        self._flat_q, self._flat_v = np.array(flat_q, dtype=int), np.array(flat_v, dtype=int)
        self._cos = np.array(cos_q, dtype=int)
        self._sin = self._cos + 1
        self._rub_v = np.flatnonzero(self.continuous)
        self._other = other  # joints of other kinds: through pin.difference / pin.integrate
        self._neutral = pin.neutral(m)

    def angles(self, q: np.ndarray) -> np.ndarray:
        """The (nv,) tangent coordinates [rad or m] of the configuration ``q`` (nq,) (NaN for a
        continuous joint whose cos or sin is not finite)."""
        if self.euclidean:
            return q.copy()
        th = np.empty((*q.shape[:-1], self.model.nv))
        if self._other:  # the joints of other kinds: from the neutral configuration
            th.reshape(-1, self.model.nv)[:] = [pin.difference(self.model, self._neutral, row)
                                                for row in q.reshape(-1, self.model.nq)]  # fmt: skip
        th[..., self._flat_v] = q[..., self._flat_q]
        c, s = q[..., self._cos], q[..., self._sin]
        a = np.arctan2(s, c)
        a[a == -math.pi] = math.pi  # (−π, π]
        a[~(np.isfinite(c) & np.isfinite(s))] = math.nan  # (atan2(s, ±inf) is finite)
        th[..., self._rub_v] = a
        return th

    def configuration(self, theta: np.ndarray) -> np.ndarray:
        """The (nq,) configuration whose tangent coordinates are ``theta`` (nv,) [rad or m]
        (exact on revolute and prismatic joints: ``q = θ``; ``(cos θ, sin θ)`` on continuous ones)."""
        if self.euclidean:
            return theta.copy()
        q = np.empty((*theta.shape[:-1], self.model.nq))
        if self._other:
            q.reshape(-1, self.model.nq)[:] = [pin.integrate(self.model, self._neutral, row)
                                               for row in theta.reshape(-1, self.model.nv)]  # fmt: skip
        q[..., self._flat_q] = theta[..., self._flat_v]
        th = theta[..., self._rub_v]
        q[..., self._cos], q[..., self._sin] = np.cos(th), np.sin(th)
        return q

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """``q1 ⊖ q0`` (nv,) [rad or m] (``q1 − q0`` when :attr:`euclidean`)."""
        return q1 - q0 if self.euclidean else pin.difference(self.model, q0, q1)

    def integrate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``q ⊕ v`` (nq,): the configuration reached from ``q`` along the tangent ``v`` [rad or m]
        (``q + v`` when :attr:`euclidean`)."""
        return q + v if self.euclidean else pin.integrate(self.model, q, v)


def is_euclidean(model: object) -> bool:
    """Whether the model's configuration and velocity have the same length (``nq == nv``: every
    joint revolute, prismatic or otherwise flat, so that ``q_d − q`` is the configuration error)."""
    m = as_model(model)
    return bool(m.nq == m.nv)


def difference(model: object, q0: object, q1: object) -> np.ndarray:
    """``q1 ⊖ q0`` (nv,) [rad or m]: the velocity that moves ``q0`` to ``q1`` in unit time
    (``pinocchio.difference``; ``q1 − q0`` on revolute and prismatic joints, the shortest signed
    angle [rad] in [−π, π] on a continuous one).

    Raises:
        ShapeError: ``q0`` or ``q1`` is not an (nq,) vector.  NonFiniteError: NaN or infinity.
    """
    m = as_model(model)
    a, b = as_vector(q0, m.nq, "q0", _UNIT), as_vector(q1, m.nq, "q1", _UNIT)
    return np.asarray(pin.difference(m, a, b))


def integrate(model: object, q: object, v: object) -> np.ndarray:
    """``q ⊕ v`` (nq,): the configuration ``q`` (nq,) moved along the tangent ``v`` (nv,)
    [rad or m] for unit time (``pinocchio.integrate``; ``q + v`` on revolute and prismatic joints).

    Raises:
        ShapeError: a vector of the wrong length.  NonFiniteError: NaN or infinity.
    """
    m = as_model(model)
    qa, va = as_vector(q, m.nq, "q", _UNIT), as_vector(v, m.nv, "v", _UNIT)
    return np.asarray(pin.integrate(m, qa, va))


def angles(model: object, q: object) -> np.ndarray:
    """The (nv,) tangent coordinates [rad or m] of the configuration ``q`` (nq,) relative to
    ``pinocchio.neutral``: ``q`` itself on revolute and prismatic joints, ``atan2(sin θ, cos θ)``
    in (−π, π] on continuous ones (joints of other kinds: ``pinocchio.difference(neutral, q)``).

    Raises:
        ShapeError: ``q`` is not an (nq,) vector.  NonFiniteError: NaN or infinity.
    """
    c = JointCoordinates(model)
    return c.angles(as_vector(q, c.model.nq, "q", _UNIT))


def configuration(model: object, theta: object) -> np.ndarray:
    """The (nq,) configuration of the tangent coordinates ``theta`` (nv,) [rad or m], the inverse
    of :func:`angles` (``theta`` itself on revolute and prismatic joints, exactly;
    ``(cos θ, sin θ)`` on continuous ones, any θ: ``angles`` returns it wrapped to (−π, π]).

    Raises:
        ShapeError: ``theta`` is not an (nv,) vector.  NonFiniteError: NaN or infinity.
    """
    c = JointCoordinates(model)
    return c.configuration(as_vector(theta, c.model.nv, "theta", _UNIT))


def tangent_limits(model: object) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` (nv,) [rad or m]: the position limits of the tangent coordinates of
    :func:`angles` — the model's ``lowerPositionLimit``/``upperPositionLimit`` on revolute and
    prismatic joints, ``-inf``/``+inf`` on continuous joints and joints of other kinds (fresh
    arrays)."""
    c = JointCoordinates(model)
    return c.lower.copy(), c.upper.copy()
