"""Cartesian paths of the thesis' ch. 4: the circles, the line trace and the object capture.

* :class:`Circle` — the thesis ch. 4 circles (20 mm, 90 mm, then 100 mm "flat circle directly
  adjacent the device base"), orientation held constant ("three static dimensions of
  orientation"), with an optional smooth spin-up from rest.
* :class:`Line` — the ch. 4 line trace (≈ 300 mm along x), minimum-jerk profile.
* :class:`ObjectCapture` — the ch. 4 object-capture mission: the base drives at a constant planar
  velocity while the effector, pointing down, matches a passing object.

Each returns a :class:`~control.core.trajectories.samples.CartesianSample` (world frame, exact
derivatives).
"""

from __future__ import annotations

import math

import numpy as np

from control.core.trajectories.checks import as_nonnegative, as_real, as_rotation, as_time
from control.core.trajectories.profiles import as_profile, smooth_step
from control.core.trajectories.samples import CartesianSample
from youbot_model.exceptions import OptionError, UnknownNameError
from youbot_model.screws import exp_so3, log_so3
from youbot_model.validation import as_positive, as_vector

__all__ = ["R_DOWN", "Circle", "Line", "ObjectCapture"]

#: The effector pointing down, ``Ry(π)``: its z axis along −z of the world (thesis ch. 4 capture).
R_DOWN = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])


class Circle:
    """A circle traced at constant angular rate, orientation held (thesis ch. 4 circles).

    ``p(t) = c + r (cos θ(t) u + sin θ(t) n × u)`` in the plane through ``c`` perpendicular to
    ``n``, run counter-clockwise about ``n`` (right-hand rule; flip ``normal`` to reverse it),
    with ``u`` the start direction.  The orientation ``R`` is constant, so ``w = dw = 0``.

    Without ramp the phase is ``θ = phase + 2π t / period`` for every t (a periodic trajectory,
    negative times included).  With ``ramp > 0`` the angular rate rises smoothly from 0 over
    ``[0, ramp]``, ``θ̇ = (2π/period) s(t/ramp)`` with the smooth step ``s`` of ``profile``
    (quintic: rate C², position C³), so the circle starts from rest at the start point; for
    ``t ≤ 0`` the trajectory holds the start point, and for ``t ≥ ramp``
    ``θ = phase + 2π (t − ramp/2) / period`` (the ramp costs half its duration).

    Args:
        center: centre ``c`` (3,) [m], world frame.
        radius: radius ``r`` > 0 [m].
        period: time of one revolution at full rate, > 0 [s].
        normal: plane normal ``n`` (3,) [1], world frame (normalised here).
        R: constant orientation (3, 3) (default identity).
        phase: start angle [rad], measured from ``start_direction`` about ``n``.
        ramp: spin-up duration >= 0 [s] (0: no spin-up).
        start_direction: direction (3,) [1], world frame, from the centre towards the point of
            phase 0, projected onto the plane; default: the world axis least aligned with ``n``
            (x for the default normal z).
        profile: smooth step of the ramp, ``"quintic"`` or ``"septic"``.

    Raises:
        ShapeError, NonFiniteError: malformed vectors or matrix.
        OptionError: non-positive radius or period, negative ramp, zero normal, a start
            direction parallel to the normal, or ``R`` not a rotation.
    """

    def __init__(
        self,
        center: object,
        radius: float,
        period: float,
        normal: object = (0.0, 0.0, 1.0),
        R: object = None,
        phase: float = 0.0,
        ramp: float = 0.0,
        start_direction: object = None,
        *,
        profile: str = "quintic",
    ):
        self.center = as_vector(center, 3, "center", "m")
        self.radius = as_positive(radius, "radius", "m")
        self.period = as_positive(period, "period", "s")
        n = as_vector(normal, 3, "normal", "1")
        nn = float(np.linalg.norm(n))
        if nn < 1e-12:
            raise OptionError(f"normal: expected a non-zero vector, got {np.array2string(n)}")
        n = n / nn
        if start_direction is None:
            d = np.zeros(3)
            d[int(np.argmin(np.abs(n)))] = 1.0
        else:
            d = as_vector(start_direction, 3, "start_direction", "1")
        u = d - (d @ n) * n
        nu = float(np.linalg.norm(u))
        if nu <= 1e-9 * max(float(np.linalg.norm(d)), 1e-300):
            raise OptionError(
                f"start_direction: expected a direction not parallel to the normal "
                f"{np.array2string(n)}, got {np.array2string(d)}"
            )
        self.normal = n
        self.u = u / nu
        self.v = np.cross(n, self.u)
        self.R = as_rotation(R, "R")
        self.phase = as_real(phase, "phase", "rad")
        self.ramp = as_nonnegative(ramp, "ramp", "s")
        self.profile = as_profile(profile)
        #: full angular rate 2π/period [rad/s]
        self.rate = 2.0 * math.pi / self.period

    def angle(self, t: float) -> tuple[float, float, float]:
        """Phase ``θ`` [rad] and its rates ``θ̇`` [rad/s], ``θ̈`` [rad/s²] at time ``t`` [s]."""
        t = as_time(t)
        W, Tr = self.rate, self.ramp
        if Tr == 0.0:
            return self.phase + W * t, W, 0.0
        if t <= 0.0:
            return self.phase, 0.0, 0.0
        if t >= Tr:
            return self.phase + W * (t - 0.5 * Tr), W, 0.0
        S, s, ds, _ = smooth_step(t / Tr, self.profile)
        return self.phase + W * Tr * S, W * s, W * ds / Tr

    def sample(self, t: float) -> CartesianSample:
        """The desired effector state at time ``t`` [s] (world frame, see the class docstring)."""
        th, dth, ddth = self.angle(t)
        c, s = math.cos(th), math.sin(th)
        e_r = c * self.u + s * self.v  # radial unit vector
        e_t = -s * self.u + c * self.v  # tangential unit vector
        r = self.radius
        z = np.zeros(3)
        return CartesianSample(
            p=self.center + r * e_r,
            R=self.R.copy(),
            v=(r * dth) * e_t,
            w=z,
            a=(r * ddth) * e_t - (r * dth * dth) * e_r,
            dw=z.copy(),
        )


# ---------------------------------------------------------------- line


class Line:
    """A straight line from ``start`` to ``end`` with a smooth start and stop (thesis ch. 4 line).

    ``p(t) = start + s((t − t0)/duration) (end − start)`` with the minimum-jerk quintic
    (default) or the septic smooth step ``s``: at rest at ``start`` for ``t ≤ t0`` and at ``end``
    for ``t ≥ t0 + duration``, velocity and acceleration continuous everywhere.

    The orientation is ``R`` throughout, or, if ``R_end`` is given, turns about the fixed world
    axis of ``log(R_end Rᵀ)`` with the same profile: ``R(t) = exp(s φ̂) R``, ``w = ṡ φ``,
    ``dw = s̈ φ`` (world frame), ``φ = log_so3(R_end Rᵀ)``.

    Args:
        start, end: end points (3,) [m], world frame (equal points give a stationary pose).
        duration: travel time > 0 [s].
        R: orientation (3, 3) at the start (default identity).
        t0: start time [s] (any finite number).
        R_end: orientation (3, 3) at the end (default: ``R``, held).
        profile: ``"quintic"`` (minimum jerk) or ``"septic"`` (jerk continuous too).

    Raises:
        ShapeError, NonFiniteError: malformed vectors or matrices.
        OptionError: non-positive duration, non-finite t0, or a matrix that is not a rotation.
    """

    def __init__(
        self,
        start: object,
        end: object,
        duration: float,
        R: object = None,
        t0: float = 0.0,
        *,
        R_end: object = None,
        profile: str = "quintic",
    ):
        self.start = as_vector(start, 3, "start", "m")
        self.end = as_vector(end, 3, "end", "m")
        self.duration = as_positive(duration, "duration", "s")
        self.R = as_rotation(R, "R")
        self.t0 = as_real(t0, "t0", "s")
        self.R_end = self.R.copy() if R_end is None else as_rotation(R_end, "R_end")
        self.profile = as_profile(profile)
        self._delta = self.end - self.start
        #: rotation vector [rad] (world frame) from R to R_end
        self.rotation = log_so3(self.R_end @ self.R.T) if R_end is not None else np.zeros(3)

    @property
    def length(self) -> float:
        """Distance from start to end [m]."""
        return float(np.linalg.norm(self._delta))

    @property
    def t_end(self) -> float:
        """Arrival time ``t0 + duration`` [s]."""
        return self.t0 + self.duration

    def sample(self, t: float) -> CartesianSample:
        """The desired effector state at time ``t`` [s] (world frame, see the class docstring)."""
        t = as_time(t)
        D = self.duration
        _, s, ds, dds = smooth_step((t - self.t0) / D, self.profile)
        ds /= D
        dds /= D * D
        phi = self.rotation
        R = exp_so3(s * phi) @ self.R if s != 0.0 and phi.any() else self.R.copy()
        return CartesianSample(
            p=self.start + s * self._delta,
            R=R,
            v=ds * self._delta,
            w=ds * phi,
            a=dds * self._delta,
            dw=dds * phi,
        )


_FRAMES = ("world", "base")


def _rot2(c: float, s: float, x: float, y: float) -> tuple[float, float]:
    return c * x - s * y, s * x + c * y


class ObjectCapture:
    """The thesis' object-capture mission (ch. 4): the base drives by, the effector tracks an object.

    The object (and so the desired effector pose) moves at a constant world velocity,
    ``p_obj(t) = start + object_velocity t``, orientation ``R`` held (default pointing down,
    ``Ry(π)``): a static object on the floor by default, which the effector must hold still in
    the world while the base keeps driving ("the robot base continues while the end-effector
    temporarily matches speed with the target").  The motion is defined for every t (there is
    no hold); ``duration`` is the length of the mission [s] (e.g. for a simulation), not a
    limit of :meth:`sample`.

    The base moves with a constant planar velocity ``(vx, vy, wz)`` from the pose
    ``base_start = (x0, y0, yaw0)``.  With ``velocity_frame="world"`` (default) ``(vx, vy)`` is
    constant in the world: ``x = x0 + vx t``, ``y = y0 + vy t``, ``yaw = yaw0 + wz t``.  With
    ``velocity_frame="base"`` it is constant in the base frame (the youBot driver's
    ``setBaseVelocity`` convention): the base follows a circular arc,
    ``xy(t) = xy0 + t sinc(wz t/2) Rz(yaw0 + wz t/2) (vx, vy)``.  Both coincide when ``wz = 0``
    and ``yaw0 = 0``.

    The base frame B has its origin at ``(x, y, 0)`` (the floor-level frame of the planar base
    joints) and its x axis along ``yaw``.

    Args:
        start: object (desired effector) position at t = 0 (3,) [m], world frame.
        base_velocity: ``(vx, vy, wz)`` [m/s, m/s, rad/s], in ``velocity_frame``.
        object_velocity: object velocity (3,) [m/s], world frame.
        R: object (desired effector) orientation (3, 3); default ``Ry(π)``, pointing down.
        duration: mission length > 0 [s].
        base_start: base pose ``(x0, y0, yaw0)`` at t = 0 [m, m, rad], world frame.
        velocity_frame: ``"world"`` or ``"base"``, the frame of ``(vx, vy)``.

    Raises:
        ShapeError, NonFiniteError: malformed vectors or matrix.
        OptionError: non-positive duration or ``R`` not a rotation.
        UnknownNameError: an unknown ``velocity_frame``.
    """

    def __init__(
        self,
        start: object,
        base_velocity: object = (0.1, 0.0, 0.0),
        object_velocity: object = (0.0, 0.0, 0.0),
        R: object = None,
        duration: float = 3.0,
        *,
        base_start: object = (0.0, 0.0, 0.0),
        velocity_frame: str = "world",
    ):
        self.start = as_vector(start, 3, "start", "m")
        self.base_velocity_command = as_vector(base_velocity, 3, "base_velocity", "m/s, m/s, rad/s")
        self.object_velocity = as_vector(object_velocity, 3, "object_velocity", "m/s")
        self.R = R_DOWN.copy() if R is None else as_rotation(R, "R")
        self.duration = as_positive(duration, "duration", "s")
        self.base_start = as_vector(base_start, 3, "base_start", "m, m, rad")
        if velocity_frame not in _FRAMES:
            raise UnknownNameError("velocity_frame", velocity_frame, _FRAMES)
        self.velocity_frame = str(velocity_frame)

    # -- the base

    def _base(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Base pose (x, y, yaw), world velocity (vx, vy, wz), world acceleration (ax, ay, 0)."""
        x0, y0, psi0 = self.base_start
        vx, vy, wz = self.base_velocity_command
        psi = psi0 + wz * t
        if self.velocity_frame == "world":
            return (
                np.array([x0 + vx * t, y0 + vy * t, psi]),
                np.array([vx, vy, wz]),
                np.zeros(3),
            )
        h = 0.5 * wz * t  # ∫₀ᵗ Rz(ψ0 + wz τ) dτ = t sinc(h) Rz(ψ0 + h), h = wz t/2
        k = t * float(np.sinc(h / math.pi))
        dx, dy = _rot2(math.cos(psi0 + h), math.sin(psi0 + h), vx, vy)
        wx, wy = _rot2(math.cos(psi), math.sin(psi), vx, vy)
        return (
            np.array([x0 + k * dx, y0 + k * dy, psi]),
            np.array([wx, wy, wz]),
            np.array([-wz * wy, wz * wx, 0.0]),
        )

    def base_pose(self, t: float) -> np.ndarray:
        """Base pose ``(x, y, yaw)`` (3,) [m, m, rad] in the world at time ``t`` [s]."""
        return self._base(as_time(t))[0]

    def base_velocity(self, t: float) -> np.ndarray:
        """Base velocity ``(vx, vy, wz)`` (3,) [m/s, m/s, rad/s] in the world at time ``t`` [s]."""
        return self._base(as_time(t))[1]

    # -- the object / desired effector

    def sample(self, t: float) -> CartesianSample:
        """The desired effector state (the object's) at time ``t`` [s], world frame."""
        t = as_time(t)
        z = np.zeros(3)
        return CartesianSample(
            p=self.start + self.object_velocity * t,
            R=self.R.copy(),
            v=self.object_velocity.copy(),
            w=z,
            a=z.copy(),
            dw=z.copy(),
        )

    def sample_in_base(self, t: float) -> CartesianSample:
        """The desired effector state at time ``t`` [s] expressed in the moving base frame B.

        With ``Rb = Rz(yaw(t))``, ``d = p_obj − p_b`` (``p_b = (x, y, 0)``) and the base's world
        angular velocity ``Ω = (0, 0, wz)`` (constant):

        * ``p = Rbᵀ d`` [m], ``v = ṗ = Rbᵀ (ḋ − Ω × d)`` [m/s],
          ``a = v̇ = Rbᵀ (d̈ − 2 Ω × ḋ + Ω × (Ω × d))`` [m/s²];
        * ``R = Rbᵀ R_obj``, ``w = Rbᵀ (w_obj − Ω)`` [rad/s] with ``Ṙ = ŵ R`` in B coordinates,
          ``dw = ẇ = −Rbᵀ Ω × (w_obj − Ω)`` [rad/s²] (zero here: ``w_obj = 0``).

        For ``wz = 0`` and ``yaw = 0`` these are the plain differences ``p_obj − p_b``,
        ``v_obj − v_b``, ``a_obj − a_b``.  All derivatives are exact.
        """
        t = as_time(t)
        pose, vel, acc = self._base(t)
        psi, wz = pose[2], vel[2]
        c, s = math.cos(psi), math.sin(psi)
        RbT = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        Om = np.array([0.0, 0.0, wz])
        obj = self.sample(t)
        d = obj.p - np.array([pose[0], pose[1], 0.0])
        dd = obj.v - np.array([vel[0], vel[1], 0.0])
        ddd = obj.a - np.array([acc[0], acc[1], 0.0])
        Om_d = np.cross(Om, d)
        Om_dd = np.cross(Om, dd)
        w_rel = obj.w - Om
        return CartesianSample(
            p=RbT @ d,
            R=RbT @ obj.R,
            v=RbT @ (dd - Om_d),
            w=RbT @ w_rel,
            a=RbT @ (ddd - 2.0 * Om_dd + np.cross(Om, Om_d)),
            dw=RbT @ (obj.dw - np.cross(Om, w_rel)),
        )
