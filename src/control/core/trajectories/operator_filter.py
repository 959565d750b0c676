"""The thesis' operator-input filter: an operator's heading turned into a smooth desired state.

:class:`OperatorFilter` — the ch. 1 ("Kinematic Guidance", last paragraphs) operator-input
filter: "the absence of input declares the current position as the desired state, otherwise the
input heading is linearly filtered to determine desired position, velocity and acceleration
states".  It returns :class:`~control.core.trajectories.samples.CartesianSample` (world frame).
"""

from __future__ import annotations

import math

import numpy as np

from control.core.trajectories.checks import as_rotation
from control.core.trajectories.samples import CartesianSample
from youbot_model.screws import exp_so3
from youbot_model.validation import as_positive, as_vector

__all__ = ["OperatorFilter"]


def _clip_norm(u: np.ndarray, limit: float) -> np.ndarray:
    """``u`` scaled down to norm ``limit`` if longer (the heading is kept)."""
    n = math.sqrt(float(u @ u))
    return u * (limit / n) if n > limit else u


class OperatorFilter:
    """The thesis' operator-input filter (ch. 1, "Kinematic Guidance", last paragraphs).

    The operator gives a heading: a desired linear velocity ``u_lin`` [m/s] and angular velocity
    ``u_ang`` [rad/s], world frame, each clipped in norm (direction kept) to ``max_speed`` and
    ``max_rate``.  The desired velocity follows it through a first-order linear filter,
    ``v̇ = (u − v)/τ`` and ``ẇ = (u_ang − w)/τ``, and the desired pose integrates it, ``ṗ = v``,
    ``Ṙ = ŵ R``.  "The absence of input declares the current position as the desired state":
    with zero input the velocity decays to zero and the pose settles where it is (at rest, it
    does not move at all; moving, it coasts a further ``v τ``).

    :meth:`update` holds the input over the step and uses the *exact* solution of the linear
    system (zero-order hold), ``e = exp(−dt/τ)``:

        ``v⁺ = u + (v − u) e``,  ``p⁺ = p + u dt + (v − u) τ (1 − e)``,  ``a⁺ = (u − v⁺)/τ``,

    so the result does not depend on how a time interval is cut into steps, and p, v, a are the
    values of one smooth trajectory.  The angular velocity is filtered the same way, and the
    orientation is updated with its exact integral, ``R⁺ = exp(θ̂) R``,
    ``θ = u_ang dt + (w − u_ang) τ (1 − e)``: exact whenever the angular velocity keeps its axis
    over the step (rotation about a fixed axis, spin-up from rest, decay to rest); otherwise the
    neglected commutator term of the Magnus series is about ``|u_ang × w| dt³/(12 τ)`` [rad] per
    step (≤ 1e-10 rad at dt = 1 ms, τ = 0.2 s and the default limits).

    Args:
        p0: initial desired position (3,) [m], world frame.
        R0: initial desired orientation (3, 3) (default identity).
        time_constant: τ > 0 [s].
        max_speed: bound on |u_lin| > 0 [m/s].
        max_rate: bound on |u_ang| > 0 [rad/s].

    Raises:
        ShapeError, NonFiniteError: malformed vectors or matrix.
        OptionError: non-positive τ or bounds, ``R0`` not a rotation.
    """

    def __init__(
        self,
        p0: object,
        R0: object = None,
        time_constant: float = 0.2,
        max_speed: float = 0.2,
        max_rate: float = 0.5,
    ):
        self.time_constant = as_positive(time_constant, "time_constant", "s")
        self.max_speed = as_positive(max_speed, "max_speed", "m/s")
        self.max_rate = as_positive(max_rate, "max_rate", "rad/s")
        self.reset(p0, R0)

    def reset(self, p0: object, R0: object = None) -> None:
        """Restart at rest at the pose ``p0`` (3,) [m], ``R0`` (3, 3), world frame; time 0."""
        self._p = as_vector(p0, 3, "p0", "m").copy()
        self._R = as_rotation(R0, "R0")
        self._v = np.zeros(3)
        self._w = np.zeros(3)
        self._a = np.zeros(3)
        self._dw = np.zeros(3)
        #: the last (clipped) inputs [m/s], [rad/s], world frame
        self.u_lin = np.zeros(3)
        self.u_ang = np.zeros(3)
        #: time since the last reset [s] (sum of the steps)
        self.time = 0.0

    @property
    def state(self) -> CartesianSample:
        """The current desired state (copies), world frame; ``a``, ``dw`` for the last input."""
        return CartesianSample(
            self._p.copy(), self._R.copy(), self._v.copy(), self._w.copy(), self._a.copy(), self._dw.copy()
        )

    def update(self, u_lin: object, u_ang: object, dt: float) -> CartesianSample:
        """Advance by ``dt`` [s] with the input held; return the state at the end of the step.

        Args:
            u_lin: desired linear velocity (3,) [m/s], world frame (clipped to ``max_speed``).
            u_ang: desired angular velocity (3,) [rad/s], world frame (clipped to ``max_rate``).
            dt: step > 0 [s].

        Returns:
            The desired state at ``time + dt`` (world frame); ``a`` and ``dw`` are those at the
            end of the step under this step's input (``(u − v⁺)/τ``).
        """
        ul = _clip_norm(as_vector(u_lin, 3, "u_lin", "m/s"), self.max_speed)
        ua = _clip_norm(as_vector(u_ang, 3, "u_ang", "rad/s"), self.max_rate)
        dt = as_positive(dt, "dt", "s")
        tau = self.time_constant
        x = dt / tau
        e = math.exp(-x)
        one_e = -math.expm1(-x)  # 1 − e without cancellation
        dv = self._v - ul
        dw = self._w - ua
        self._p = self._p + ul * dt + dv * (tau * one_e)
        self._v = ul + dv * e
        self._a = (ul - self._v) / tau
        theta = ua * dt + dw * (tau * one_e)
        if theta.any():
            self._R = exp_so3(theta) @ self._R
        self._w = ua + dw * e
        self._dw = (ua - self._w) / tau
        self.u_lin, self.u_ang = ul, ua
        self.time += dt
        return self.state
