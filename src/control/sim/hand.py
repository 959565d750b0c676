"""A person's hand at the tool: a spring-damper pulling the tool toward a moving hand point.

The thesis' chapter 5 ends on physical human–machine interaction: a gravity-compensated arm that
"an operator" programs "by physically guiding a manipulator through a series of motions", and a
tracking arm whose "external disturbances beyond an arbitrary threshold can be recognized as
physical human commands".  Both need a stand-in for the person.  A fixed force profile would not
do: a hand does not push with a given force, it moves, and the force is what the arm's
compliance makes of that motion.  So the hand here is a grip of stiffness ``K`` [N/m] and damping
``D`` [N·s/m] between the tool point ``p`` and a hand point ``h(t)`` that moves on its own::

    F = K (h(t) − p) + D (ḣ(t) − ṗ)        [N], world frame, at the tool point

while the hand is in contact (``t_on ≤ t < t_off``), zero otherwise.  A stiff arm that holds its
goal feels ``F ≈ K (h − h(t_on))``; an arm that gives way feels only what it takes to move it.

* :class:`HandPath` — the hand point: waypoints reached one after the other, each leg a
  minimum-jerk (quintic) step of :func:`control.core.trajectories.smooth_step`, at rest at every
  waypoint (a hand guiding the arm through "a series of motions").
* :func:`push_path` — a push: the hand meets the tool moving at ``speed`` along a direction and
  comes to rest ``distance`` further, ``h = L (1 − (1 − τ/T)³)`` with ``T = 3 L / speed``
  (from a fixed point, or from a moving one such as the arm's own goal).
* :class:`VirtualHand` — path + grip + contact window: the force at a tool state.
* :class:`HandOnPlant` — a plant wrapper: before every control period it reads the tool's
  position and velocity from the plant and applies the hand's force as an external wrench at the
  tool (:meth:`control.sim.plants.Plant.set_external_wrench`, held over the period as the torque is),
  and records it (``hand_t``, ``hand_force``, ``hand_point`` for the log).

Units: SI (m, m/s, N, s); every vector in the world frame (``base_footprint``).

Argument checks (every public constructor and function): a number that is not one, or a
stiffness, damping, distance, speed, window or release out of its range, raises
:class:`~youbot_model.exceptions.OptionError` naming the argument, its unit and the value; a NaN
or infinite time or state given at run time (``sample(t)``, ``force(t, p, v)``)
:class:`~youbot_model.exceptions.NonFiniteError`; a vector of the wrong shape
:class:`~youbot_model.exceptions.ShapeError`; a frame the plant does not have
:class:`~youbot_model.exceptions.UnknownNameError` (with the valid frames).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from control.core.trajectories import smooth_step
from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError
from youbot_model.robots import tool_frame as resolve_tool_frame
from youbot_model.validation import as_positive, as_vector

__all__ = ["HandOnPlant", "HandPath", "VirtualHand", "push_path"]


def _number(x: object, name: str, unit: str) -> float:
    """``x`` as a float (possibly NaN or infinite), or :class:`OptionError` naming it."""
    try:
        return float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise OptionError(f"{name}: expected a number [{unit}], got {x!r}") from None


def _time(t: object, name: str = "t") -> float:
    """A run-time ``t`` [s]: a finite float (:class:`OptionError` for a non-number,
    :class:`NonFiniteError` for NaN or infinity)."""
    v = _number(t, name, "s")
    if not math.isfinite(v):
        raise NonFiniteError(f"{name}: expected a finite time [s], got {t!r}")
    return v


class HandPath:
    """The hand point through waypoints, a minimum-jerk leg between successive ones.

    Args:
        times: the times [s] at which the waypoints are reached, increasing, (m,), m ≥ 1.
        points: the waypoints (m, 3) [m], world frame.

    Before ``times[0]`` the hand is at ``points[0]``, after ``times[-1]`` at ``points[-1]``; on
    the leg from waypoint i to i+1 it is ``p_i + s(x) (p_{i+1} − p_i)``, ``x = (t − t_i) /
    (t_{i+1} − t_i)``, with the quintic step ``s`` (velocity and acceleration zero at every
    waypoint).

    Raises:
        ShapeError: bad shapes or values that are not numbers; NonFiniteError: a NaN or infinite
            time or coordinate; OptionError: times not increasing.
    """

    def __init__(self, times: Sequence[float], points: object):
        try:
            t = np.array(times, dtype=np.float64)
        except (TypeError, ValueError):
            raise ShapeError(f"times: expected a vector of times [s], got {times!r}") from None
        try:
            p = np.array(points, dtype=np.float64)
        except (TypeError, ValueError):
            raise ShapeError(f"points: expected ({t.size}, 3) coordinates [m], got {points!r}") from None
        if t.ndim != 1 or t.size < 1:
            raise ShapeError(f"times: expected a non-empty vector [s], got shape {t.shape}")
        if p.shape != (t.size, 3):
            raise ShapeError(f"points: expected shape ({t.size}, 3) [m], got shape {p.shape}")
        if not np.isfinite(t).all():
            raise NonFiniteError(f"times: expected finite times [s], got {np.array2string(t)}")
        if not np.isfinite(p).all():
            bad = int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0])
            raise NonFiniteError(f"points: expected finite coordinates [m], got {np.array2string(p[bad])} "
                                 f"at waypoint {bad}")  # fmt: skip
        if np.any(np.diff(t) <= 0):
            raise OptionError(f"times: expected increasing times [s], got {np.array2string(t)}")
        self.times, self.points = t, p

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Hand point (3,) [m] and its velocity (3,) [m/s] at ``t`` [s], world frame.

        Raises:
            NonFiniteError: ``t`` NaN or infinite; OptionError: ``t`` not a number."""
        t = _time(t)
        ts, ps = self.times, self.points
        if t <= ts[0]:
            return ps[0].copy(), np.zeros(3)
        if t >= ts[-1]:
            return ps[-1].copy(), np.zeros(3)
        i = int(np.searchsorted(ts, t, side="right")) - 1
        dt = ts[i + 1] - ts[i]
        _, s, ds, _ = smooth_step((t - ts[i]) / dt)
        step = ps[i + 1] - ps[i]
        return ps[i] + s * step, (ds / dt) * step


class _PushPath:
    """``h = base(t) + L (1 − (1 − τ/T)³) d`` for ``0 ≤ τ = t − t0 ≤ T`` (see :func:`push_path`)."""

    def __init__(self, base: Any, direction: np.ndarray, distance: float, speed: float, t0: float):
        self.base, self.d, self.L, self.t0 = base, direction, distance, t0
        self.T = 3.0 * distance / speed

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Hand point (3,) [m] and velocity (3,) [m/s] at ``t`` [s] (NonFiniteError for NaN)."""
        t = _time(t)
        x = min(max((t - self.t0) / self.T, 0.0), 1.0)
        y = 1.0 - x
        s = 1.0 - y**3
        ds = 3.0 * y * y / self.T if 0.0 <= t - self.t0 < self.T else 0.0
        if isinstance(self.base, np.ndarray):
            p, v = self.base, np.zeros(3)
        else:
            b = self.base.sample(t)
            p, v = b.p, b.v
        return p + (self.L * s) * self.d, v + (self.L * ds) * self.d


def push_path(start: object, direction: object, distance: float = 0.05, speed: float = 0.1,
              t0: float = 0.0) -> _PushPath:  # fmt: skip
    """A push: the hand meets the tool at time ``t0`` [s], moving at ``speed`` [m/s] along
    ``direction`` (world, normalised here) relative to ``start``, and decelerates to rest
    ``distance`` [m] further, ``h(τ) = start + L (1 − (1 − τ/T)³) d`` with ``T = 3 L / speed``
    [s] (cubic ease-out: ḣ(0) = speed, ḣ(T) = ḧ(T) = 0, relative to ``start``).

    ``start`` is a point (3,) [m], or a moving one: a Cartesian reference (``sample(t)`` with
    ``.p`` [m] and ``.v`` [m/s], world), e.g. the arm's own goal: a hand that goes along with the
    tracked motion and pushes the tool aside from it.

    Raises:
        ShapeError: bad vectors; NonFiniteError: a NaN or infinite vector or ``t0``;
        OptionError: non-positive distance or speed, zero direction, ``t0`` not a number.
    """
    if hasattr(start, "sample"):
        if not callable(start.sample):
            raise OptionError(f"start: expected a point (3,) [m] or a reference with sample(t), "
                              f"got {start!r}")  # fmt: skip
        base = start
    else:
        base = as_vector(start, 3, "start", "m")
    d = as_vector(direction, 3, "direction", "1")
    n = float(np.linalg.norm(d))
    if n < 1e-12:
        raise OptionError(f"direction: expected a non-zero vector, got {np.array2string(d)}")
    return _PushPath(base, d / n, as_positive(distance, "distance", "m"), as_positive(speed, "speed", "m/s"),
                     _time(t0, "t0"))  # fmt: skip


class VirtualHand:
    """A hand gripping the tool through a spring-damper (module docstring).

    Args:
        path: the hand point, anything with ``sample(t) -> (h [m], ḣ [m/s])`` (world frame):
            :class:`HandPath` or :func:`push_path`.
        stiffness: K [N/m] of the grip, > 0.
        damping: D [N·s/m] of the grip, ≥ 0.
        t_on, t_off: contact window [s]: the hand touches the tool from ``t_on`` and lets go at
            ``t_off`` (default: always in contact).
        release: the grip relaxes over this long [s] before ``t_off``: the force is scaled by
            ``1 − s(x)``, s the quintic step, ``x = (t − t_off + release) / release`` (default 0:
            it lets go at once).  A person lets go by relaxing, not by a jump.

    Raises:
        OptionError: a path without ``sample``; a stiffness, damping, window or release that is not
            a number or out of range (stiffness finite > 0, damping finite ≥ 0, ``t_on`` < +∞,
            ``t_off`` > −∞, neither NaN, ``t_on < t_off``, release finite in [0, t_off − t_on]).
    """

    def __init__(self, path: Any, stiffness: float, damping: float, t_on: float = -math.inf,
                 t_off: float = math.inf, release: float = 0.0):  # fmt: skip
        if not callable(getattr(path, "sample", None)):
            raise OptionError(f"path: expected a hand path with sample(t) -> (h [m], ḣ [m/s]) (HandPath or "
                              f"push_path), got {type(path).__name__}")  # fmt: skip
        self.path = path
        self.stiffness = as_positive(stiffness, "stiffness", "N/m")
        d = _number(damping, "damping", "N·s/m")
        if not (math.isfinite(d) and d >= 0.0):
            raise OptionError(f"damping: expected a finite number >= 0 [N·s/m], got {damping!r}")
        self.damping = d
        on, off = _number(t_on, "t_on", "s"), _number(t_off, "t_off", "s")
        if not (on < off and on < math.inf and off > -math.inf):  # False for NaN too
            raise OptionError(f"t_on, t_off: expected t_on < t_off [s] (t_on < inf, t_off > -inf, not NaN), "
                              f"got {t_on!r}, {t_off!r}")  # fmt: skip
        self.t_on, self.t_off = on, off
        r = _number(release, "release", "s")
        if not (math.isfinite(r) and 0.0 <= r <= self.t_off - self.t_on):
            raise OptionError(f"release: expected a time in [0, t_off - t_on] = "
                              f"[0, {self.t_off - self.t_on:g}] [s], got {release!r}")  # fmt: skip
        self.release = r

    def in_contact(self, t: float) -> bool:
        """Whether the hand touches the tool at ``t`` [s] (NonFiniteError for a NaN time)."""
        t = _time(t)
        return self.t_on <= t < self.t_off

    def force(self, t: float, p: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The force (3,) [N] on the tool at time ``t`` [s], tool point ``p`` [m] and its linear
        velocity ``v`` [m/s], world frame: ``K (h − p) + D (ḣ − v)`` in contact, else zero.

        Raises:
            NonFiniteError: NaN or infinite ``t``, ``p`` or ``v``; ShapeError: ``p``, ``v`` not (3,)."""
        t = _time(t)
        p, v = as_vector(p, 3, "p", "m"), as_vector(v, 3, "v", "m/s")
        if not self.in_contact(t):
            return np.zeros(3)
        h, dh = self.path.sample(t)
        F = self.stiffness * (h - p) + self.damping * (dh - v)
        if self.release > 0.0 and t > self.t_off - self.release:
            _, s, _, _ = smooth_step((t - self.t_off + self.release) / self.release)
            F = (1.0 - s) * F
        return F


class HandOnPlant:
    """A plant with a :class:`VirtualHand` on its tool (module docstring).

    Everything but :meth:`step` is the wrapped plant's.  :meth:`step` evaluates the hand force
    at the plant's state at the start of the period (the state the controller measured) and
    applies it as the wrench ``[F; 0]`` at the tool frame for the period, after whatever the
    simulation applied (:func:`control.sim.simulation.simulate` clears the externals every period;
    a disturbance at the tool frame itself would be replaced).

    Args:
        plant: a :class:`control.sim.plants.Plant`.
        hand: the :class:`VirtualHand`.
        frame: the tool frame the hand grips (default the plant's ``tool_frame``, else
            :func:`youbot_model.tool_frame`'s default of the plant's model): the force is
            computed at the plant's tool point, so it must be applied there.

    Raises:
        UnknownNameError: ``frame`` is not a frame of the plant's model (the message lists the
            valid ones); OptionError: ``frame`` is not the plant's tool frame, ``hand`` has no
            ``force``/``path``, or ``plant`` is not a :class:`control.sim.plants.Plant`.
    """

    def __init__(self, plant: Any, hand: VirtualHand, frame: str | None = None):
        model = getattr(plant, "true_model", None)
        if model is None or not all(callable(getattr(plant, a, None)) for a in
                                    ("step", "tool_pose", "tool_velocity", "set_external_wrench")):
            raise OptionError(f"plant: expected a control.sim.plants.Plant, got {type(plant).__name__}")
        tool = getattr(plant, "tool_frame", None)
        tool = resolve_tool_frame(model, tool if isinstance(tool, str) else None)
        frame = resolve_tool_frame(model, tool if frame is None else frame)
        if frame != tool:
            raise OptionError(f"frame: the hand's force is computed at the plant's tool frame {tool!r}, "
                              f"so it must be applied there; got {frame!r}")  # fmt: skip
        if not (callable(getattr(hand, "force", None)) and callable(getattr(getattr(hand, "path", None),
                                                                            "sample", None))):  # fmt: skip
            raise OptionError(f"hand: expected a VirtualHand, got {type(hand).__name__}")
        self._plant, self.hand, self.frame = plant, hand, frame
        self._t: list[float] = []
        self._f: list[np.ndarray] = []
        self._h: list[np.ndarray] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self._plant, name)

    def reset(self, q: object, dq: object = None) -> None:
        """The plant's reset; the hand's record starts afresh."""
        self._plant.reset(q, dq)
        self._t, self._f, self._h = [], [], []

    def step(self, tau: object, dt: float) -> None:
        """Apply the hand's force at the current tool state, then the plant's step."""
        plant, t = self._plant, self._plant.t
        T = plant.tool_pose()
        v = plant.tool_velocity()[:3]
        F = self.hand.force(t, T[:3, 3], v)
        plant.set_external_wrench(self.frame, np.concatenate([F, np.zeros(3)]))
        self._t.append(t)
        self._f.append(F)
        self._h.append(self.hand.path.sample(t)[0])
        plant.step(tau, dt)

    def log(self) -> dict[str, np.ndarray]:
        """``hand_t`` (n,) [s], ``hand_force`` (n, 3) [N] (the true force on the tool) and
        ``hand_point`` (n, 3) [m], world frame, one row per period."""
        return {"hand_t": np.array(self._t), "hand_force": np.array(self._f).reshape(-1, 3),
                "hand_point": np.array(self._h).reshape(-1, 3)}  # fmt: skip
