"""Feel a push: a generalised-momentum observer, a contact detector, the force at the tool.

The thesis wished to tell a human's push from the robot's own motion with proprioception only
(q, q̇ and the commanded τ).  :class:`MomentumObserver` is the observer of De Luca and Mattone
(2005) on the controller's current model estimate::

    p = M̂(q) q̇                                          generalised momentum
    ṗ = τ + τ_ext − F̂(q̇) + Ĉᵀ(q, q̇) q̇ − ĝ(q)           (Ṁ = C + Cᵀ, thesis eqs. 34–42)
    r = K_O (p − p(0) − ∫ (τ − F̂ + Ĉᵀ q̇ − ĝ + r) dt)     →  ṙ = K_O (τ_ext − r)

so the residual ``r`` is the external joint torque seen through a first-order filter of
bandwidth ``K_O`` [rad/s], with no acceleration measurement.  Discretised with the period T:
the integral advances by ``T (τ_{k−1} + (β_{k−1} + β_k)/2 + r_{k−1})`` with
``β = Ĉᵀq̇ − ĝ − F̂`` (the torque τ_{k−1} is held over the period, the model terms follow the
trapezoid rule); stable for ``K_O T < 1``.

The model terms are evaluated with Pinocchio's joint-torque regressor ``Y(q, v, a)`` (linear in
the parameters, so any estimate works, physical or not): ``p = [Y(q, 0, q̇) − Y(q, 0, 0)] π̂``,
``ĝ = Y(q, 0, 0) π̂``, ``Ĉq̇ = Y(q, q̇, 0) π̂ − ĝ`` and ``Ĉᵀq̇ = Ṁq̇ − Ĉq̇`` with
``Ṁq̇ = ∂/∂s [M(q + s q̇)] q̇`` by a central difference in s (error O(s²), s = 1e-4 s).  With an
:class:`~control.core.adaptive.AdaptiveController` π̂ and the friction weights are its current
estimate (friction ``d̂ q̇ + f̂ tanh(q̇ / w)`` on the measured velocity); a fixed
``pinocchio.Model`` can be given instead.  The estimate is taken as a snapshot every
``refresh`` seconds, not at every sample: an adaptive controller also adapts to a push (its
weights absorb the external torque within its adaptation time), and a model that follows the
push would explain it away.  At a refresh the integral is reset so that ``r`` is continuous;
:meth:`MomentumObserver.freeze` stops the refreshes (during a contact).

:class:`ContactDetector` looks for what a push is and model error is not: an abrupt change.
Over a window of ``window`` seconds, ``δ_k = r_k − r_{k−m}``; a band follows the size of δ
without contact::

    band_i = floor_i + k · σ_i,   σ_i² ← σ_i² + (T / τ_band)(δ_i² − σ_i²)   (only off contact)

(and from every sample during the warm-up).  A contact starts when some |δ_i| stays above its
band for ``hold`` samples; the residual just
before, ``r_b = r_{k−m}``, is the model's own residual and ``τ̂_c = r − r_b`` the contact torque.
The contact ends when ``|τ̂_c|`` stays below ``release`` times its peak for ``hold`` samples
(the push let go), or after ``max_duration``; for one window after it, nothing new is
declared (the release is an abrupt change too).  Nothing is declared during the first ``warmup`` seconds.

:func:`tool_force` turns a contact torque into the force at the tool,
``F̂ = argmin |J_vᵀ F − τ̂_c|`` (J_v the world-aligned linear Jacobian of the tool frame), for a
pure force at the tool point; it is well defined where J_v has rank 3.

Reference: De Luca, A. and Mattone, R. (2005), "Sensorless robot collision detection and
hybrid force/motion control", Proc. IEEE ICRA, pp. 999–1004.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from control.core.adaptive import AdaptiveController
from youbot_model import dynamics
from youbot_model.configuration import JointCoordinates
from youbot_model.exceptions import OptionError
from youbot_model.models import as_model
from youbot_model.robots import tool_frame as resolve_tool_frame
from youbot_model.validation import as_positive, as_vector

__all__ = ["ContactDetector", "ContactEvent", "MomentumObserver", "ObserverRun", "tool_force"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_S = 1e-4  # [s] the central difference of Ṁq̇


class MomentumObserver:
    """External joint torque from proprioception (module docstring).

    Args:
        model: an :class:`~control.core.adaptive.AdaptiveController` (its current estimate is the
            model) or a ``pinocchio.Model`` / ``RobotWrapper`` (fixed model, friction from its
            ``damping`` and ``friction``).
        bandwidth: K_O [rad/s] (default 100: 63 % of a step in 10 ms).
        coulomb_width: w [rad/s] of the Coulomb term's tanh (default the controller's, 1e-3
            for a fixed model).
        refresh: how often [s] the controller's estimate is taken (default 0.02 s).
        model_time: the time constant [s] of the low-pass filter through which the snapshots
            follow the controller's estimate (default 1 s; the adaptive weights move within
            milliseconds, the observer's model should not).

    Raises:
        OptionError: a bad option.
    """

    def __init__(self, model: object, bandwidth: float = 100.0, coulomb_width: float | None = None,
                 refresh: float = 0.02, model_time: float = 1.0):  # fmt: skip
        self.controller = model if isinstance(model, AdaptiveController) else None
        base = self.controller.model if self.controller is not None else model
        if not isinstance(base, pin.Model) and isinstance(getattr(base, "model", None), pin.Model):
            base = as_model(base)
        if not isinstance(base, pin.Model):
            raise OptionError(f"model: expected an AdaptiveController or a Pinocchio model, "
                              f"got {type(model).__name__}")  # fmt: skip
        if self.controller is not None and self.controller.options.structure != "shared":
            raise OptionError("model: the observer needs the controller's shared parameter estimate "
                              "(structure='shared')")  # fmt: skip
        self.bandwidth = as_positive(bandwidth, "bandwidth", "rad/s")
        width = coulomb_width if coulomb_width is not None else (
            self.controller.options.coulomb_width if self.controller is not None else 1e-3)  # fmt: skip
        self.coulomb_width = as_positive(width, "coulomb_width", "rad/s")
        self.refresh = as_positive(refresh, "refresh", "s")
        self.model_time = as_positive(model_time, "model_time", "s")
        self.model, self.data = base, base.createData()
        self.nv, self._coords = base.nv, JointCoordinates(base)  # q ⊕ s q̇: pin.integrate if nq != nv
        self._pi = dynamics.parameter_vector(base)
        self._friction = (base.damping.copy(), base.friction.copy())
        self._zero = np.zeros(self.nv)
        self.reset()

    def reset(self) -> None:
        """Start again: the next :meth:`update` sets p(0) and r = 0."""
        self._p0: np.ndarray | None = None
        self._integral = np.zeros(self.nv)
        self._held = (np.zeros(self.nv), np.zeros(self.nv))  # τ and β of the previous sample
        self.residual = np.zeros(self.nv)
        self.frozen = False
        self._since = math.inf
        self._snapshot = self._estimate()

    def freeze(self, frozen: bool = True) -> None:
        """Stop (or resume) taking new snapshots of the controller's estimate."""
        self.frozen = bool(frozen)

    def _estimate(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = self.controller
        if c is None:
            return self._pi, *self._friction
        w, n = c.weights_vector.copy(), self.nv
        return w[: self._pi.size], w[-2 * n: -n], w[-n:]

    def _mq(self, q: np.ndarray, v: np.ndarray, pi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M(q) v, g(q)) [N·m·s, N·m] from two regressor calls."""
        reg, m, d = pin.computeJointTorqueRegressor, self.model, self.data
        g = reg(m, d, q, self._zero, self._zero) @ pi
        return reg(m, d, q, self._zero, v) @ pi - g, g

    def update(self, q: object, dq: object, tau: object, dt: float) -> np.ndarray:
        """Advance the observer by one sample.

        Args:
            q, dq: measured joint positions [rad] ((nq,): a configuration, ``(cos θ, sin θ)`` on a
                continuous joint) and velocities [rad/s] (nv,).
            tau: the torque [N·m] commanded at this sample (held over the next period).
            dt: the time since the previous sample [s].

        Returns:
            the residual r ≈ τ_ext [N·m] (a copy), joint space.
        """
        q = as_vector(q, self.model.nq, "q", "rad")
        dq = as_vector(dq, self.nv, "dq", "rad/s")
        tau = as_vector(tau, self.nv, "tau", "N·m")
        dt = as_positive(dt, "dt", "s", upper=0.1)
        self._since += dt
        refreshed = False
        if self._since >= self.refresh and not self.frozen:
            a = min(1.0, self._since / self.model_time)
            new = self._estimate()
            self._snapshot = tuple(x + a * (y - x) for x, y in zip(self._snapshot, new, strict=True))
            self._since, refreshed = 0.0, True
        pi, d_hat, f_hat = self._snapshot
        p, g = self._mq(q, dq, pi)
        Cq = pin.computeJointTorqueRegressor(self.model, self.data, q, dq, self._zero) @ pi - g
        step = self._coords.integrate  # q + s q̇ when nq == nv
        Mp, _ = self._mq(step(q, _S * dq), dq, pi)
        Mm, _ = self._mq(step(q, -_S * dq), dq, pi)
        CTq = (Mp - Mm) / (2.0 * _S) - Cq  # Ṁq̇ − Cq̇
        F = d_hat * dq + f_hat * np.tanh(dq / self.coulomb_width)
        beta = CTq - g - F
        if self._p0 is None:
            self._p0 = p
        else:  # the torque held over the period, the model terms by the trapezoid rule
            tau_prev, beta_prev = self._held
            self._integral += dt * (tau_prev + 0.5 * (beta_prev + beta) + self.residual)
            if refreshed:  # a new model: keep r continuous (p jumps with the parameters)
                self._integral = p - self._p0 - self.residual / self.bandwidth
            self.residual = self.bandwidth * (p - self._p0 - self._integral)
        self._held = (tau, beta)
        return self.residual.copy()


class ContactEvent(NamedTuple):
    """One declared contact: start and end times [s] (end NaN while it lasts)."""

    t_start: float
    t_end: float


class ContactDetector:
    """Contact from the observer residual, with a band that adapts (module docstring).

    Args:
        nv: number of joints.
        k: band width in σ of the residual's change (default 6).
        floor: the band's floor [N·m], scalar or per joint (default 0.15 N·m).
        window: the change is taken over this long [s] (default 0.02).
        band_time: τ_band [s], the time constant of σ (default 2 s).
        hold: consecutive samples outside the band that start (or end) a contact (default 3).
        release: the contact ends when ``|τ̂_c|`` falls below this fraction of its peak in the
            contact (default 0.3).
        max_duration: a contact ends after this long [s] whatever the torque (default 2 s).
        warmup: nothing declared before this time [s] (default 0.5 s).
        coulomb: per-joint Coulomb friction level [N·m] (scalar or per joint, default 0): a
            joint whose velocity reversed within the window gets ``2 · coulomb`` more band —
            the friction torque flips there by up to twice its level in a few milliseconds,
            which looks like a push unless the model's friction estimate is exact.
        slow_speed: a joint slower than this [rad/s] within the window counts as reversing
            (the smoothed signs of model and robot differ most there).
    """

    def __init__(self, nv: int, k: float = 6.0, floor: npt.ArrayLike = 0.15, window: float = 0.02,
                 band_time: float = 2.0, hold: int = 3, release: float = 0.3, max_duration: float = 2.0,
                 warmup: float = 0.5, coulomb: npt.ArrayLike = 0.0, slow_speed: float = 0.02):  # fmt: skip
        if not (isinstance(nv, int) and nv >= 1):
            raise OptionError(f"nv: expected a positive joint count, got {nv!r}")
        self.nv = nv
        self.k = as_positive(k, "k")
        fl = (np.full(nv, float(np.asarray(floor))) if np.ndim(floor) == 0
              else as_vector(floor, nv, "floor", "N·m"))  # fmt: skip
        if np.any(fl <= 0) or not np.isfinite(fl).all():
            raise OptionError(f"floor: expected positive torques [N·m], got {floor!r}")
        self.floor = fl
        self.window = as_positive(window, "window", "s")
        self.band_time = as_positive(band_time, "band_time", "s")
        if not (isinstance(hold, int) and hold >= 1):
            raise OptionError(f"hold: expected an integer >= 1, got {hold!r}")
        self.hold = hold
        self.release = as_positive(release, "release", upper=1.0)
        self.max_duration = as_positive(max_duration, "max_duration", "s")
        self.warmup = float(warmup)
        cf = (np.full(nv, float(np.asarray(coulomb))) if np.ndim(coulomb) == 0
              else as_vector(coulomb, nv, "coulomb", "N·m"))  # fmt: skip
        if np.any(cf < 0) or not np.isfinite(cf).all():
            raise OptionError(f"coulomb: expected friction levels >= 0 [N·m], got {coulomb!r}")
        self.coulomb = cf
        self.slow_speed = float(slow_speed)
        self.reset()

    def reset(self) -> None:
        """Forget the band, the history, the events and the time."""
        self.sigma2 = np.zeros(self.nv)
        self.t = 0.0
        self.in_contact = False
        self.baseline = np.zeros(self.nv)
        self.contact_torque = np.zeros(self.nv)
        self._count = 0
        self._peak = 0.0
        self._quiet = -math.inf
        self._history: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.events: list[ContactEvent] = []

    @property
    def band(self) -> np.ndarray:
        """The current band [N·m] per joint."""
        return self.floor + self.k * np.sqrt(self.sigma2)

    def update(self, residual: object, dt: float, dq: object = None) -> bool:
        """Feed one residual sample [N·m] (after a period of ``dt`` [s], with the measured joint
        velocity ``dq`` [rad/s] if the friction allowance is used); returns whether a contact is
        declared now (then :attr:`contact_torque` is τ̂_c [N·m])."""
        r = as_vector(residual, self.nv, "residual", "N·m")
        v = np.zeros(self.nv) if dq is None else as_vector(dq, self.nv, "dq", "rad/s")
        self.t += float(dt)
        hist = self._history
        hist.append((self.t, r, v))
        while len(hist) > 1 and hist[1][0] <= self.t - self.window:
            hist.pop(0)
        r_old = hist[0][1]
        band = self.band
        if dq is not None and np.any(self.coulomb > 0):
            V = np.array([h[2] for h in hist])
            slow = np.abs(V).min(axis=0) < self.slow_speed  # in or through the kink of the sign
            reversed_ = ((V.max(axis=0) > 0) & (V.min(axis=0) < 0)) | slow
            band = band + 2.0 * self.coulomb * reversed_
        if self.in_contact:
            self.contact_torque = tc = r - self.baseline
            size = float(np.sqrt(tc @ tc))
            self._peak = max(self._peak, size)
            inside = size < self.release * self._peak
            self._count = self._count + 1 if inside else 0
            if self._count >= self.hold or self.t - self.events[-1].t_start >= self.max_duration:
                self.in_contact, self._count = False, 0
                self.events[-1] = ContactEvent(self.events[-1].t_start, self.t)
                self.contact_torque = np.zeros(self.nv)
                self._history = [self._history[-1]]  # the release is a change too: start afresh
                self._quiet = self.t + self.window + self.hold * dt  # and let it settle
            return self.in_contact
        delta = r - r_old
        outside = bool(np.any(np.abs(delta) > band))
        if not outside or self.t < self.warmup:  # the warm-up learns the band from everything
            self.sigma2 += min(1.0, dt / self.band_time) * (delta * delta - self.sigma2)
        if self.t < self.warmup or self.t < self._quiet:
            self._count = 0
            return False
        self._count = self._count + 1 if outside else 0
        if self._count >= self.hold:
            self.in_contact, self._count = True, 0
            self.baseline = r_old.copy()
            self.contact_torque = r - self.baseline
            self._peak = float(np.sqrt(self.contact_torque @ self.contact_torque))
            self.events.append(ContactEvent(self.t, math.nan))
        return self.in_contact


def tool_force(model: object, q: object, tau_ext: object, frame: str | None = None) -> np.ndarray:
    """The force [N] at the tool point, world axes, that explains ``tau_ext`` [N·m] best:
    ``argmin |J_vᵀ F − τ_ext|`` (a pure force at the tool; module docstring).

    ``frame`` is the tool frame (default :func:`youbot_model.tool_frame`'s: ``gripper_tip`` for
    the youBot, else the model's last frame).

    Raises:
        UnknownNameError: ``frame`` is not a frame of the model (lists the frames).
    """
    m = as_model(model)
    q = as_vector(q, m.nq, "q", "rad")
    tau_ext = as_vector(tau_ext, m.nv, "tau_ext", "N·m")
    frame = resolve_tool_frame(model, frame)
    J = pin.computeFrameJacobian(m, m.createData(), q, m.getFrameId(frame), _LWA)[:3]
    F, *_ = np.linalg.lstsq(J.T, tau_ext, rcond=None)
    return F


class ObserverRun:
    """The observer and the detector attached to a simulation (``on_step``), and the numbers
    a run reports (used by :func:`control.experiments.scenarios.run_scenario` with ``observer=True``).

    Args:
        controller: the controller of the run (its estimate is the observer's model when it is
            an :class:`~control.core.adaptive.AdaptiveController`).
        model: the robot model (kinematics of :func:`tool_force`, the model otherwise).
        disturbances: the run's :class:`~control.sim.simulation.Disturbance` list (the truth the
            metrics compare with; wrenches only).
        period: the control period [s] (the first sample's dt).
        frame: the tool frame of the force estimate (default :func:`youbot_model.tool_frame`'s).
        direction_window: the estimate of the push direction is the mean tool force over this
            long [s] from the detection (or until the push ends).
        grace: a contact that starts up to this long [s] after a push ended still counts as
            that push (not a false alarm).
        recover: after a contact the observer keeps its pre-contact model this long [s] (the
            controller's weights absorbed the push and need time to come back).
    """

    def __init__(self, controller: object, model: pin.Model, disturbances: object, period: float,
                 frame: str | None = None, direction_window: float = 0.05, grace: float = 0.1,
                 recover: float = 3.0, observer_options: dict | None = None,
                 **detector_options: object):  # fmt: skip
        frame = resolve_tool_frame(model, frame)
        model = as_model(model)
        src = controller if isinstance(controller, AdaptiveController) else model
        self.observer = MomentumObserver(src, **(observer_options or {}))
        detector_options.setdefault("coulomb", np.asarray(model.friction, dtype=np.float64).copy())
        self.detector = ContactDetector(model.nv, **detector_options)  # type: ignore[arg-type]
        self.model, self.frame, self.period = model, frame, float(period)
        self.pushes = [d for d in disturbances if getattr(d, "wrench", None) is not None]  # type: ignore[attr-defined]
        self.direction_window, self.grace = float(direction_window), float(grace)
        self.recover, self._quiet_until = float(recover), -math.inf
        self._t: list[float] = []
        self._r: list[np.ndarray] = []
        self._c: list[bool] = []
        self._q: list[np.ndarray] = []
        self._tc: list[np.ndarray] = []

    def __call__(self, t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> None:
        dt = self.period if not self._t else t - self._t[-1]
        r = self.observer.update(q, dq, tau, dt)
        det = self.detector
        if det.in_contact:
            self._quiet_until = det.t + self.recover
        self.observer.freeze(det.in_contact or det.t < self._quiet_until)
        self._t.append(t)
        self._r.append(r)
        self._c.append(self.detector.update(r, dt, dq))
        self._q.append(np.array(q, dtype=np.float64))
        self._tc.append(self.detector.contact_torque.copy())

    def log(self) -> dict[str, np.ndarray]:
        """``observer_t`` [s], ``observer_residual`` (τ̂_ext [N·m]), ``observer_contact``."""
        nv = self.model.nv
        return {"observer_t": np.array(self._t), "observer_residual": np.array(self._r).reshape(-1, nv),
                "observer_contact_torque": np.array(self._tc).reshape(-1, nv),
                "observer_contact": np.array(self._c, dtype=bool)}  # fmt: skip

    def metrics(self) -> dict[str, object]:
        """``detected``, ``detection_latency_s`` [s], ``direction_error_deg`` (first push; None
        without one), ``false_alarms`` (contacts that start outside every push window and its
        grace), ``contacts`` (every (start, end) [s]; end None while it lasts), and
        ``force_estimate_N`` (the mean tool force over the direction window, world axes)."""
        t = np.array(self._t)
        c = np.array(self._c, dtype=bool)
        starts = t[1:][c[1:] & ~c[:-1]].tolist() if len(t) > 1 else []
        if len(c) and c[0]:
            starts.insert(0, float(t[0]))
        ends = t[1:][~c[1:] & c[:-1]].tolist() if len(t) > 1 else []
        windows = [(d.t_start, d.t_end + self.grace) for d in self.pushes]
        false = [s for s in starts if not any(a <= s <= b for a, b in windows)]
        ends = ends + [None] * (len(starts) - len(ends))  # a contact still on at the end
        contacts = [[s, e] for s, e in zip(starts, ends, strict=True)]
        out: dict[str, object] = {"false_alarms": len(false), "contacts": contacts}
        if not self.pushes:
            return {"detected": False, "detection_latency_s": None, "direction_error_deg": None, **out}
        push = self.pushes[0]
        hits = [s for s in starts if push.t_start <= s <= push.t_end + self.grace]
        if not hits:
            return {"detected": False, "detection_latency_s": None, "direction_error_deg": None, **out}
        t0 = hits[0]
        sel = (t >= t0) & (t < max(min(t0 + self.direction_window, push.t_end), t0 + 0.5 * self.period))
        R = np.array(self._tc)[sel]
        Q = np.array(self._q)[sel]
        F = np.mean([tool_force(self.model, q, r, self.frame) for q, r in zip(Q, R, strict=True)], axis=0)
        f_true = np.asarray(push.wrench[:3], dtype=np.float64)
        cosang = float(F @ f_true / (np.linalg.norm(F) * np.linalg.norm(f_true)))
        return {"detected": True, "detection_latency_s": float(t0 - push.t_start),
                "direction_error_deg": math.degrees(math.acos(max(-1.0, min(1.0, cosang)))),
                "force_estimate_N": F.tolist(), **out}  # fmt: skip
