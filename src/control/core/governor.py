"""The reference governor of :class:`~control.core.safety.SafeController`: a desired joint motion
brought to rest inside the joint limits at a deceleration the arm can produce.

A joint whose desired motion would leave ``[lo, hi]`` [rad or m] — its position outside, or its
stopping point ``q_d + q̇_d |q̇_d| / (2 a)`` beyond — is *governed*: from that call on its reference
decelerates at ``a`` [rad/s²] (q̈_d = −a, fed forward) and comes to rest at the bound, where it
waits; it is released when the given reference is back inside, at or behind the governed
position (its velocity is then taken over as given).  A bare clamp would step q̇_d to zero at the
bound, a deceleration the torque limits cannot produce: the arm would overshoot into its end stop.

The coordinates are the joints' tangent coordinates (one per velocity,
:func:`youbot_model.configuration.angles`); a continuous joint has infinite bounds and is never
governed.  All arithmetic is on Python floats (a handful of joints, one call per control period).
"""

from __future__ import annotations

__all__ = ["govern"]


def govern(qs: list[float], vs: list[float], lo: list[float], hi: list[float], a: float,
           governed: list[list[float] | None], dt: float
           ) -> dict[int, tuple[float, float, float]]:  # fmt: skip
    """One period of the governor (module docstring), in place on its state.

    Args:
        qs, vs: the given reference's positions [rad or m] and velocities [rad/s or m/s] per joint.
        lo, hi: the bounds the reference is kept within [rad or m] per joint (±inf: unbounded).
        a: the deceleration of a governed joint [rad/s²], > 0.
        governed: per joint, ``[position, velocity, side]`` of its governed reference (side +1:
            the upper bound, −1: the lower one) or None; updated in place.
        dt: the time since the previous call [s].

    Returns:
        ``{joint: (q_d, q̇_d, q̈_d)}`` of the joints governed in this call (the others keep the
        given reference); empty when none is.
    """
    out: dict[int, tuple[float, float, float]] = {}
    for j in range(len(qs)):
        r, rv, g = qs[j], vs[j], governed[j]
        if g is None:
            stop = r + rv * abs(rv) / (2 * a)
            side: float = 1 if (r > hi[j] or stop > hi[j]) else -1 if (r < lo[j] or stop < lo[j]) else 0
            if not side:
                continue
            bound = hi[j] if side > 0 else lo[j]
            if side * (r - bound) >= 0:  # already beyond: wait at the bound
                governed[j] = [bound, 0.0, side]
                out[j] = (bound, 0.0, 0.0)
                continue
            governed[j] = [r, rv, side]  # brake from the given state: at rest at the bound
            out[j] = (r, rv, -side * a)
            continue
        p, v, side = g
        bound = hi[j] if side > 0 else lo[j]
        v1 = max(side * v - a * dt, 0.0) * side
        p1 = p + 0.5 * (v + v1) * dt
        if side * (p1 - bound) >= 0:
            p1, v1 = bound, 0.0
        if side * (r - p1) <= 0:  # the given reference is back inside, at or behind: release
            governed[j] = None
            continue
        g[0], g[1] = p1, v1
        out[j] = (p1, v1, -side * a if v1 != 0.0 else 0.0)
    return out
