"""The injections: :func:`~control.sim.simulation.simulate`'s ``sensor`` and ``actuator`` hooks
and the reference that drives a joint into its limit.

* :class:`DropEvery`: every n-th sample lost (the hook returns None): the controller is not
  called, the plant keeps the previous torque for that period, the next call gets dt = 2T;
* :class:`Corrupt`: a joint's measured q or q̇ set to a value (NaN, out of range) at given periods;
* :class:`DelayOne`: every torque applied one period late;
* :class:`IntoLimit`: one joint of a reference shifted along a quintic ramp.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from control.core.trajectories import JointSample

__all__ = ["Corrupt", "DelayOne", "DropEvery", "IntoLimit"]


class DropEvery:
    """``sensor`` hook: the sample of every period k with k % n == n − 1 is lost (None)."""

    def __init__(self, n: int):
        self.n = int(n)

    def __call__(self, k: int, t: float, q: np.ndarray, dq: np.ndarray):
        return None if k % self.n == self.n - 1 else (q, dq)

    def expected_drops(self, K: int) -> int:
        """Samples lost among K periods, and (equal when the last is not lost) missed cycles."""
        return K // self.n


class Corrupt:
    """``sensor`` hook: at the given periods, set a joint's measured q [rad] or q̇ [rad/s].

    Args:
        at: ``{k: (field, joint, value)}`` with field ``"q"`` or ``"dq"``; ``value`` a number, or
            ``("beyond_upper", x)``: x [rad] beyond the joint's upper limit.
        upper: the joint limits [rad] for "beyond_upper".
    """

    def __init__(self, at: dict[int, tuple[str, int, object]], upper: np.ndarray):
        self.at, self.upper = dict(at), np.asarray(upper)

    def __call__(self, k: int, t: float, q: np.ndarray, dq: np.ndarray):
        hit = self.at.get(k)
        if hit is None:
            return q, dq
        name, j, value = hit
        if isinstance(value, tuple):
            value = float(self.upper[j] + value[1])
        q, dq = q.copy(), dq.copy()
        (q if name == "q" else dq)[j] = value
        return q, dq


class DelayOne:
    """``actuator`` hook: the torque applied in period k is the command of period k − 1 (the first
    command is applied at once: the driver starts from it)."""

    def __init__(self) -> None:
        self.prev: np.ndarray | None = None

    def __call__(self, k: int, t: float, tau: np.ndarray) -> np.ndarray:
        out = tau if self.prev is None else self.prev
        self.prev = tau.copy()
        return out


class IntoLimit:
    """A joint reference with one joint shifted, from ``t0`` [s] over ``ramp`` [s] (quintic
    smoothstep, zero velocity and acceleration at both ends), by ``shift`` [rad]."""

    def __init__(self, reference: Any, joint: int, shift: float, t0: float, ramp: float):
        self.ref, self.joint, self.shift, self.t0, self.ramp = reference, joint, shift, t0, ramp

    def sample(self, t: float) -> JointSample:
        """The reference at ``t`` [s] with the joint's shift (and its derivatives) added."""
        s = self.ref.sample(t)
        x = min(max((t - self.t0) / self.ramp, 0.0), 1.0)
        A, R = self.shift, self.ramp
        q, dq, ddq = s.q.copy(), s.dq.copy(), s.ddq.copy()
        q[self.joint] += A * x**3 * (10 - 15 * x + 6 * x * x)
        dq[self.joint] += A / R * 30 * x * x * (1 - x) ** 2
        ddq[self.joint] += A / R**2 * 60 * x * (1 - x) * (1 - 2 * x)
        return JointSample(q, dq, ddq)
