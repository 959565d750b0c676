"""The fail-safe wrapper of a torque controller: a bad sample, a missed cycle or a bad
demand gives a finite torque within the effort limits, or an exception, never anything else;
every such event is counted and logged with its time.

::

    safe = SafeController(AdaptiveController(model, init=believed), believed, policy="hold")
    tau = safe.torque(q, dq, q_d, dq_d, ddq_d, dt)     # the call of control.core.controller, same units
    safe.events[-1], safe.counts["missed_cycle"], safe.metrics()

Each call, in this order:

1. **The period.** ``dt > missed_budget × period`` is a missed cycle (one or more periods
   without a call): the watchdog counts it (``missed_cycle``).  ``on_missed="clamp"`` (default):
   the inner controller runs with ``dt = missed_budget × period``, so the adaptation does not
   integrate its update over the gap (thesis eq. 57 is an Euler step of length dt);
   ``"hold"``: the safe state below; ``"raise"``: :class:`~youbot_model.exceptions.SafetyError`.
2. **The sample.** Finite (``non_finite_sample``); ``q`` within
   ``[lower − position_margin, upper + position_margin]`` [rad] (bounded joints only; a continuous
   joint's (cos, sin) within 1e-6 of the unit circle; ``position_range``: an encoder reading beyond
   the end stops by more than their compliance and the encoder's power-up offset is a glitch);
   ``|q̇| ≤ velocity_bound`` [rad/s] (``velocity_range``; default twice the model's velocity limits,
   a speed the drives cannot produce).  A bad sample, per ``policy``: ``"hold"`` (default) goes to
   the safe state, ``"raise"`` raises.  The inner controller is not called for a bad sample, so its
   adaptation is frozen: no update from a sample it cannot trust.
3. **The reference.** Non-finite (``non_finite_reference``): as a bad sample.  A joint whose
   desired motion would leave ``[lower + reference_margin, upper − reference_margin]`` — its
   position outside, or its stopping point ``q_d + q̇_d|q̇_d| / (2 a)`` beyond, with
   ``a = reference_deceleration`` — is *governed*: from that call on its reference decelerates at
   ``a`` (q̈_d = −a, fed forward) and comes to rest at the bound, where it waits; it is released
   when the given reference is back inside, at or behind the governed position (its velocity is
   then taken over as given).  A bare clamp would step q̇_d to zero at the bound, a deceleration
   the torque limits cannot produce: the arm would overshoot into its end stop (measured on the
   ``limit`` fault of :mod:`control.experiments.faults`; the governor: :mod:`control.core.governor`;
   a continuous joint is never governed).  ``reference_clamp``: one event per call in which a
   joint is governed, the first joint named.
4. **The inner controller.** A torque from it that is not a finite (nv,) vector
   (``non_finite_torque``), or any ``Exception`` it raises (``controller_error``, the exception's
   type and message in the detail: a :class:`~youbot_model.exceptions.YoubotError`, the
   ``RuntimeError`` of a C++ binding, a ``KeyError``, ``MemoryError``, ``OSError``, a torque that
   is not numbers, ...): as a bad sample.  ``KeyboardInterrupt`` and ``SystemExit`` (not
   exceptions of the ``Exception`` class: a request to stop) pass through unchanged.
5. **The torque.** A demand beyond the effort limits is clipped (``torque_clamp``: counted when
   the returned torque exceeds the limits and when the inner controller had to saturate its own
   demand, read from its ``info.saturated``); then, with ``torque_rate_limit`` [N·m/s], each joint
   moves at most ``rate × dt`` from the previous torque (``rate_limit``).  The result is checked
   finite and within the limits once more.

**The safe state** (``hold``): ``τ = ĝ(q_good)``, gravity compensation with the *believed* model
``model`` (the controller's own estimate of the robot, never the truth) at the last good
configuration — the hardware's hold mode of the thesis (ch. 4), in which the arm floats and a
person can guide it.  Entering it is an event (``hold``).  **Recovery**: each good sample updates
``q_good``; the ``recovery_samples``-th consecutive good sample ends the hold (``resume``) and that
call already runs the inner controller, with its own ``dt`` (the inner controller never sees the
gap).  One isolated bad sample therefore holds for ``recovery_samples`` periods.  Before the first
good sample there is no configuration to hold: a bad first sample raises ``SafetyError`` whatever
the policy.

Whatever the inner controller does, a call returns a finite torque within the effort limits, a
new array each call (the caller may scale it in place), or raises ``SafetyError``.

Events (:mod:`control.core.safety_events`) are :class:`SafetyEvent` tuples (time [s], kind, joint
index or None, value, detail) in :attr:`SafeController.events` (the first ``max_events``; the
counters :attr:`SafeController.counts` are always complete), and records of the logger
``"youbot.safety"`` (WARNING for faults, INFO for clamps, rate limits and resumption; a
``NullHandler`` is attached: configure logging to see them).
The time is the ``t=`` argument, or the controller's own clock: 0 at the first call, then the sum
of the ``dt`` passed (what :func:`control.sim.simulation.simulate` uses as its time).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from control.core.adaptive import SUBNET_TORQUES
from control.core.controller import PERIOD_RANGE, StepInfo, check_period
from control.core.governor import govern
from control.core.safety_events import KINDS, MISSED_POLICIES, POLICIES, EventLog, SafetyEvent
from youbot_model.compare import check_same_robot
from youbot_model.configuration import JointCoordinates
from youbot_model.description import check_model_inertias
from youbot_model.exceptions import OptionError, SafetyError, ShapeError, UnknownNameError
from youbot_model.models import as_model
from youbot_model.validation import as_float_vector, is_integer, is_real

__all__ = ["KINDS", "MISSED_POLICIES", "POLICIES", "SafeController", "SafetyEvent"]

_isfinite = math.isfinite


def _describe(exc: BaseException) -> str:
    """``"Type: message"`` of an exception, even one whose ``str`` fails."""
    try:
        return f"{type(exc).__name__}: {exc}"
    except Exception:  # a broken __str__ must not escape the safety layer
        return f"{type(exc).__name__}: (its message cannot be formatted)"


def _limits(x: object, n: int, name: str, unit: str) -> np.ndarray:
    """A finite positive bound [unit] per joint from a scalar or an (n,) vector, or OptionError
    (an infinite bound would switch its check off without saying so)."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise OptionError(f"{name}: expected a number or {n} numbers [{unit}], got {x!r}") from None
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ShapeError(f"{name}: expected a number or {n} numbers [{unit}], got shape {a.shape}")
    if not (np.all(np.isfinite(a)) and np.all(a > 0)):
        raise OptionError(f"{name}: expected finite positive bounds [{unit}], got {np.array2string(a)}")
    return a


class SafeController:
    """Any torque controller behind the checks of the module docstring; the same call.

    Args:
        controller: the inner controller (``torque(q, dq, q_d, dq_d, ddq_d, dt)``, e.g.
            :class:`~control.core.adaptive.AdaptiveController`).
        model: the believed Pinocchio model (the controller's joints; continuous ones too, then
            ``q``, ``q_d`` are (nq,) configurations and the checks see their angles): its
            gravity is the hold torque, its limits the checks' defaults.
        policy: ``"hold"`` or ``"raise"`` on a bad sample, reference or demand.
        on_missed: ``"clamp"``, ``"hold"`` or ``"raise"`` on a missed cycle.
        period: nominal control period T [s] (default: ``controller.options.period``).
        missed_budget: a call with ``dt > missed_budget × T`` is a missed cycle (> 1; the default
            1.5 tolerates a jitter up to ±0.5 T and flags a single lost period, dt = 2T).
        position_margin: how far [rad] a measured q may lie outside the joint limits.
        velocity_bound: largest plausible |q̇| [rad/s], a number or one per joint (default
            ``2 × model.velocityLimit``).
        reference_margin: q_d is kept this far [rad] inside the joint limits.
        reference_deceleration: the deceleration [rad/s²] of a governed reference (> 0; default
            3 rad/s², the acceleration bound of the ``frantic`` excitation, which the arm follows
            within its torque limits by construction).
        torque_rate_limit: largest torque slew [N·m/s], a number or one per joint (None: off).
        recovery_samples: consecutive good samples that end a hold (≥ 1).
        effort_limit: torque limits [N·m] (default the inner controller's ``effort_limit``, else
            ``model.effortLimit``); always capped at ``model.effortLimit``, the hardware's, and
            finite.
        max_events: events kept in :attr:`events` (the counters are never truncated).

    Raises:
        UnknownNameError: an unknown policy.  OptionError: a value out of range (it is named).
        ShapeError: a per-joint vector of the wrong length, a model of other joints.
        RobotMismatchError: ``model`` describes another robot than ``controller.model`` (other
            joint names, types or kinematics: :mod:`youbot_model.compare`; its inertial
            parameters may differ).
    """

    def __init__(self, controller: Any, model: pin.Model, policy: str = "hold", on_missed: str = "clamp",
                 period: float | None = None, missed_budget: float = 1.5, position_margin: float = 0.1,
                 velocity_bound: object = None, reference_margin: float = 0.05,
                 reference_deceleration: float = 3.0,
                 torque_rate_limit: object = None, recovery_samples: int = 10, effort_limit: object = None,
                 max_events: int = 100_000):  # fmt: skip
        if not callable(getattr(controller, "torque", None)):
            raise OptionError(f"controller: expected an object with a torque(q, dq, q_d, dq_d, ddq_d, dt) "
                              f"method, got {type(controller).__name__}")  # fmt: skip
        model = as_model(model)  # a Model or a RobotWrapper, else OptionError
        check_model_inertias(model)  # the hold torque is its gravity: NaN or negative masses refused
        n = model.nv
        if getattr(controller, "nv", n) != n:
            raise ShapeError(f"model: {n} joints, the controller drives {controller.nv}")
        inner = getattr(controller, "model", None)  # the robot the controller drives, when it says
        if isinstance(inner, pin.Model) or isinstance(getattr(inner, "model", None), pin.Model):
            check_same_robot(inner, model, "model", f"the model of the {type(controller).__name__}")
        if policy not in POLICIES:
            raise UnknownNameError("policy", policy, POLICIES)
        if on_missed not in MISSED_POLICIES:
            raise UnknownNameError("on_missed", on_missed, MISSED_POLICIES)
        if period is None:
            period = getattr(getattr(controller, "options", None), "period", None)
            if period is None:
                raise OptionError("period: the controller has no options.period; give the nominal "
                                  "control period [s]")  # fmt: skip
        self.period = check_period(period)
        if not (is_real(missed_budget) and missed_budget > 1):
            raise OptionError(f"missed_budget: expected a finite factor > 1 on the period, got "
                              f"{missed_budget!r}")
        if missed_budget * self.period > PERIOD_RANGE[1]:
            raise OptionError(f"missed_budget: {missed_budget!r} × period {self.period:g} s exceeds the "
                              f"longest period a controller accepts, {PERIOD_RANGE[1]:g} s")  # fmt: skip
        self.missed_budget = float(missed_budget)
        for name, v in (("position_margin", position_margin), ("reference_margin", reference_margin)):
            if not (is_real(v) and v >= 0):
                raise OptionError(f"{name}: expected a finite margin >= 0 [rad], got {v!r}")
        self._coords = c = JointCoordinates(model)  # the checks run on the angles (continuous: ±inf)
        lo, hi = c.lower, c.upper
        if np.any(hi - lo <= 2 * reference_margin):
            j = int(np.argmax(hi - lo <= 2 * reference_margin))
            raise OptionError(f"reference_margin: {reference_margin!r} rad leaves no range of joint {j} "
                              f"([{lo[j]:g}, {hi[j]:g}] rad)")  # fmt: skip
        self.position_margin, self.reference_margin = float(position_margin), float(reference_margin)
        a = reference_deceleration
        if not (is_real(a) and a > 0):
            raise OptionError(f"reference_deceleration: expected a positive deceleration [rad/s²], got {a!r}")
        self.reference_deceleration = float(a)
        if velocity_bound is None:
            velocity_bound = 2.0 * np.asarray(model.velocityLimit, dtype=np.float64)
            if not np.all(velocity_bound > 0):
                raise OptionError(f"velocity_bound: the model's velocity limits {model.velocityLimit} are "
                                  "not all positive; give the bound [rad/s]")  # fmt: skip
        self.velocity_bound = _limits(velocity_bound, n, "velocity_bound", "rad/s")
        self.torque_rate_limit = None
        if torque_rate_limit is not None:
            self.torque_rate_limit = _limits(torque_rate_limit, n, "torque_rate_limit", "N·m/s")
        if not (is_integer(recovery_samples) and recovery_samples >= 1):
            raise OptionError(f"recovery_samples: expected an integer >= 1, got {recovery_samples!r}")
        if not (is_integer(max_events) and max_events >= 0):
            raise OptionError(f"max_events: expected an integer >= 0, got {max_events!r}")
        # never above the hardware's limits (the model's), whatever the inner controller uses
        hardware = np.asarray(model.effortLimit, dtype=np.float64)
        limit = effort_limit if effort_limit is not None else getattr(controller, "effort_limit", None)
        limit = hardware if limit is None else np.minimum(_limits(limit, n, "effort_limit", "N·m"), hardware)
        self.effort_limit = _limits(limit, n, "effort_limit (capped by model.effortLimit)", "N·m")
        self.controller, self.model, self.data, self.nv = controller, model, model.createData(), n
        self.policy, self.on_missed, self.recovery_samples = policy, on_missed, recovery_samples
        self.max_events = max_events
        # plain Python bounds: the checks run on floats (one list per vector, no numpy call)
        self._q_lo, self._q_hi = (lo - self.position_margin).tolist(), (hi + self.position_margin).tolist()
        self._r_lo, self._r_hi = (lo + self.reference_margin).tolist(), (hi - self.reference_margin).tolist()
        self._v_max = self.velocity_bound.tolist()
        self._q_index = [int(i) for i in c.q_index]  # per velocity: its configuration index
        self._lim = self.effort_limit.tolist()
        self._budget_dt = self.missed_budget * self.period
        self.reset(inner=False)

    # ------------------------------------------------------------------ state
    def reset(self, inner: bool = True) -> None:
        """Forget the state, the events and the counters (and reset the inner controller)."""
        if inner and callable(getattr(self.controller, "reset", None)):
            self.controller.reset()
        self._log = EventLog(self.max_events)  # the events and counters (control.core.safety_events)
        self.events: list[SafetyEvent] = self._log.events
        self.counts: dict[str, int] = self._log.counts
        self.holding = False
        self._q_good: np.ndarray | None = None
        self._good_run = 0
        self._hold_t0 = 0.0
        self._hold_time = 0.0
        self._clock: float | None = None
        self._tau_prev: np.ndarray | None = None
        self._info: StepInfo | None = None
        self._ran = False  # whether the inner controller made the last torque
        self._pending: str | None = None  # a guidance error of guided_targets, for the next torque()
        self._governed: list[list[float] | None] = [None] * self.nv  # per joint [q, dq, side] or None
        #: (q_d, dq_d, ddq_d) of the last call after the governor (what the inner controller got or
        #: would have got); None after a non-finite reference
        self.reference: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _event(self, t: float, kind: str, joint: int | None, value: float, detail: str) -> SafetyEvent:
        return self._log.record(t, kind, joint, value, detail)

    # ------------------------------------------------------------------ checks
    def _angles(self, q: np.ndarray) -> np.ndarray:
        """The (nv,) joint angles the position check sees: ``q`` itself when nq == nv (NaN where
        a coordinate is not finite); a continuous joint whose (cos, sin) is off the unit circle by
        more than 1e-6 reads as +inf, outside every range (the position check names it)."""
        c = self._coords
        if c.euclidean:
            return q
        theta, i, j = c.angles(q), c.q_index[c.continuous], np.flatnonzero(c.continuous)
        ok = np.isfinite(q[i]) & np.isfinite(q[i + 1])  # else a non-finite sample: NaN
        theta[j[~ok]], theta[j[ok & (np.abs(q[i] ** 2 + q[i + 1] ** 2 - 1.0) > 1e-6)]] = math.nan, math.inf
        return theta

    def _sample_fault(self, t: float, q: list, dq: list) -> SafetyEvent | None:
        """The event of a bad sample (finite, position range, velocity range), or None."""
        problem = self._sample_problem(q, dq)
        return None if problem is None else self._event(t, *problem)

    def _sample_problem(self, q: list, dq: list) -> tuple[str, int, float, str] | None:
        """(kind, joint, value, detail) of the first check a sample fails, or None (no event)."""
        bad = [j for j, (a, b) in enumerate(zip(q, dq, strict=True)) if not (_isfinite(a) and _isfinite(b))]
        if bad:
            j = bad[0]
            if q[j] == math.inf and not math.isfinite(self._q_hi[j]):  # _angles' mark: off the circle
                return ("position_range", j, q[j], f"expected the (cos, sin) of continuous joint {j} on "
                        "the unit circle (within 1e-6)")  # fmt: skip
            return ("non_finite_sample", j, q[j] if not _isfinite(q[j]) else dq[j],
                    f"expected finite q [rad] and dq [rad/s]; joints {bad} are not")  # fmt: skip
        lo, hi = self._q_lo, self._q_hi
        bad = [j for j, x in enumerate(q) if not lo[j] <= x <= hi[j]]
        if bad:
            j = bad[0]
            return ("position_range", j, q[j], f"expected q in the joint limits ± "
                    f"{self.position_margin:g} rad, [{lo[j]:.6g}, {hi[j]:.6g}] rad for joint {j}; "
                    f"joints {bad} are outside")  # fmt: skip
        vmax = self._v_max
        bad = [j for j, v in enumerate(dq) if abs(v) > vmax[j]]
        if bad:
            j = bad[0]
            return ("velocity_range", j, dq[j], f"expected |dq| <= {vmax[j]:.6g} rad/s for joint {j}; "
                    f"joints {bad} exceed their bound")  # fmt: skip
        return None

    def govern_reference(self, t: float, q_d: np.ndarray, dq_d: np.ndarray, ddq_d: np.ndarray,
                         dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | SafetyEvent:  # fmt: skip
        """The reference of one call governed inside the limits (module docstring, 3.).

        What :meth:`torque` does with its reference, on its own (for a planner that wants the
        governed reference of a whole trajectory: call it period by period, in order, on a
        fresh controller).  Updates the governor's state and counts the ``reference_clamp``
        event of the call.

        Args:
            t: the time of the call [s] (for the event).
            q_d, dq_d, ddq_d: the desired positions [rad] (float64 (nq,) array: a configuration),
                velocities [rad/s] and accelerations [rad/s²] (float64 (nv,) arrays).
            dt: the time since the previous call [s].

        Returns:
            ``(q_d, dq_d, ddq_d)`` governed (the arrays given when no joint is governed, else
            copies), or the ``non_finite_reference`` :class:`SafetyEvent` (counted).
        """
        qs, vs = q_d.tolist(), dq_d.tolist()
        if not _isfinite(sum(qs) + sum(vs) + sum(ddq_d.tolist())):
            for name, arr in (("q_d", q_d), ("dq_d", dq_d), ("ddq_d", ddq_d)):
                bad = np.flatnonzero(~np.isfinite(arr))
                if bad.size:
                    j = int(bad[0])
                    return self._event(t, "non_finite_reference", j, arr[j], f"expected a finite {name}; "
                                       f"joints {bad.tolist()} are not")  # fmt: skip
        if not self._coords.euclidean:  # the governor works on the angles (nv)
            qs = self._coords.angles(q_d).tolist()
        lo, hi, a = self._r_lo, self._r_hi, self.reference_deceleration
        out = govern(qs, vs, lo, hi, a, self._governed, dt)
        if out:
            j = min(out)
            self._event(t, "reference_clamp", j, qs[j], f"q_d governed {self.reference_margin:g} rad inside "
                        f"the limits, [{lo[j]:.6g}, {hi[j]:.6g}] rad for joint {j}, decelerating at {a:g} "
                        f"rad/s²; joints {sorted(out)} governed")  # fmt: skip
            q_d, dq_d, ddq_d = q_d.copy(), dq_d.copy(), ddq_d.copy()
            iq = self._q_index  # a governed joint is bounded: one coordinate, q_d[iq[j]]
            for j, (p, v, acc) in out.items():
                q_d[iq[j]], dq_d[j], ddq_d[j] = p, v, acc
        return q_d, dq_d, ddq_d

    # ------------------------------------------------------------------ the call
    def torque(self, q, dq, q_d, dq_d, ddq_d, dt, t: float | None = None) -> np.ndarray:
        """One control step: the inner controller's torque [N·m], or the hold torque, after the
        checks of the module docstring; always finite and within the effort limits.

        Args:
            q, dq: measured joint positions [rad] and velocities [rad/s].
            q_d, dq_d, ddq_d: desired positions [rad], velocities [rad/s], accelerations [rad/s²].
            dt: time since the previous call [s] (> 0).
            t: the time of the call [s] for the events (default: the controller's clock).

        Raises:
            SafetyError: per ``policy`` / ``on_missed`` "raise", or a bad first sample.
            ShapeError: an argument of the wrong shape; OptionError: dt not a positive number.
        """
        n, nq = self.nv, self.model.nq
        q, dq, q_d, dq_d, ddq_d = (as_float_vector(x, k, name) for x, name, k in
                                   ((q, "q", nq), (dq, "dq", n), (q_d, "q_d", nq), (dq_d, "dq_d", n),
                                    (ddq_d, "ddq_d", n)))  # fmt: skip
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise OptionError(f"dt: expected the time since the previous call [s], got {dt!r}") from None
        if not (_isfinite(dt) and dt > 0):
            raise OptionError(f"dt: expected a positive time since the previous call [s], got {dt!r}")
        if t is None:
            t = 0.0 if self._clock is None else self._clock + dt
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise OptionError(f"t: expected the time of the call [s], got {t!r}") from None
        if not _isfinite(t):
            raise OptionError(f"t: expected a finite time [s], got {t!r}")
        self._clock = t
        bad: SafetyEvent | None = None
        if self._pending is not None:  # the guidance failed on this period's sample (guided_targets)
            pending, self._pending = self._pending, None
            bad = self._bad(self._event(t, "guidance_error", None, math.nan, pending))
        dt_inner = dt
        if dt > self._budget_dt:  # the watchdog
            ev = self._event(t, "missed_cycle", None, dt, f"expected dt <= {self.missed_budget:g} × "
                             f"{self.period:g} s = {self._budget_dt:g} s")  # fmt: skip
            if self.on_missed == "raise":
                raise SafetyError(ev)
            if self.on_missed == "hold":
                bad = ev
            dt_inner = self._budget_dt
        fault = self._sample_fault(t, self._angles(q).tolist(), dq.tolist())
        if fault is None:
            self._q_good = q.copy()
        else:
            if self.policy == "raise" or self._q_good is None:
                raise SafetyError(fault)
            bad = fault
        ref = self.govern_reference(t, q_d, dq_d, ddq_d, dt)  # every call: the governor follows the time
        if isinstance(ref, SafetyEvent):
            self.reference = None
            bad = bad or self._bad(ref)
        else:
            self.reference = ref
            q_r, dq_r, ddq_r = ref  # for the inner call below (bad is set on the other branch)
        tau = None
        if bad is None and self.holding:
            self._good_run += 1
            if self._good_run >= self.recovery_samples:
                self.holding = False
                self._hold_time += t - self._hold_t0
                self._event(t, "resume", None, t - self._hold_t0,
                            f"{self._good_run} consecutive good samples: the controller resumes")  # fmt: skip
        if bad is None and not self.holding:
            tau, bad = self._inner(t, q, dq, q_r, dq_r, ddq_r, dt_inner)
        if tau is None:
            tau = self._hold(t, bad, q_d)
        else:
            self._ran = True
        return self._limit(t, tau, dt)

    def _inner(self, t, q, dq, q_d, dq_d, ddq_d, dt):
        """(torque, None) from the inner controller, or (None, the event of what went wrong)."""
        try:
            tau, info = self._inner_call(t, q, dq, q_d, dq_d, ddq_d, dt)
        except Exception as exc:  # whatever it raises (KeyboardInterrupt, SystemExit pass): hold
            return None, self._bad(self._event(t, "controller_error", None, math.nan, _describe(exc)))
        if isinstance(tau, SafetyEvent):
            return None, self._bad(tau)
        self._info = info
        return tau, None

    def _inner_call(self, t, q, dq, q_d, dq_d, ddq_d, dt) -> tuple[np.ndarray | SafetyEvent, Any]:
        """(the inner torque, its info), or (the ``non_finite_torque`` event, None); raises what the
        inner controller raises (its call, its result's conversion, its ``info``)."""
        ctrl = self.controller
        tau = np.array(ctrl.torque(q, dq, q_d, dq_d, ddq_d, dt), dtype=np.float64)  # our own copy
        vals = tau.tolist()
        if tau.shape != (self.nv,) or not all(map(_isfinite, vals)):
            j = next((i for i, v in enumerate(vals) if not _isfinite(v)), None) if tau.ndim == 1 else None
            value = vals[j] if j is not None else math.nan
            ev = self._event(t, "non_finite_torque", j, value, f"expected a finite ({self.nv},) torque [N·m] "
                             f"from {type(ctrl).__name__}, got {np.array2string(tau)}")  # fmt: skip
            return ev, None
        info: Any = getattr(ctrl, "info", None)  # a property of the inner controller: it may raise
        sat = getattr(info, "saturated", None)
        over = any(abs(v) > lim for v, lim in zip(vals, self._lim, strict=True))
        if sat is not None and bool(np.any(sat)) and not over:
            demand = np.asarray(info.tau_demand, dtype=np.float64)
            ratio = np.abs(demand) / self.effort_limit
            j = int(np.argmax(ratio))
            self._event(t, "torque_clamp", j, float(ratio[j]), f"the demand exceeded the effort limit of "
                        f"joint {j}, {self._lim[j]:g} N·m ({type(ctrl).__name__} saturated it)")  # fmt: skip
        return tau, info

    def _bad(self, ev: SafetyEvent) -> SafetyEvent:
        if self.policy == "raise":
            raise SafetyError(ev)
        return ev

    def _hold(self, t: float, cause: SafetyEvent | None, q_d: np.ndarray) -> np.ndarray:
        """ĝ(q_good) [N·m] of the believed model; enters the safe state on a new ``cause``."""
        if cause is not None:
            self._good_run = 0
            if not self.holding:
                self.holding = True
                self._hold_t0 = t
                self._event(t, "hold", cause.joint, cause.value, f"safe state after {cause.kind}: gravity "
                            "compensation of the believed model at the last good configuration")  # fmt: skip
        q_good = self._q_good
        assert q_good is not None  # torque() raises on a bad first sample: never a hold without one
        g = pin.computeGeneralizedGravity(self.model, self.data, q_good).copy()
        self._ran = False
        z = np.zeros(self.nv)
        e = self._coords.difference(q_good, q_d) if np.isfinite(q_d).all() else np.full(self.nv, np.nan)
        self._info = StepInfo(e, z, z, g, g, np.abs(g) > self.effort_limit, {"gravity": g})
        return g

    def _limit(self, t: float, tau: np.ndarray, dt: float) -> np.ndarray:
        """Clip at the effort limits, then the rate limit; the last check."""
        lim = self.effort_limit
        vals = tau.tolist()
        over = [j for j, v in enumerate(vals) if abs(v) > self._lim[j]]
        if over:
            j = over[0]
            self._event(t, "torque_clamp", j, vals[j] / self._lim[j], f"|tau| clipped at the effort limit, "
                        f"{self._lim[j]:g} N·m for joint {j}; joints {over}")  # fmt: skip
            tau = np.minimum(np.maximum(tau, -lim), lim)
        rate, prev = self.torque_rate_limit, self._tau_prev
        if rate is not None and prev is not None:
            step = rate * dt
            lo, hi = prev - step, prev + step
            out = np.flatnonzero((tau < lo) | (tau > hi))
            if out.size:
                j = int(out[0])
                self._event(t, "rate_limit", j, float((tau[j] - prev[j]) / dt), f"torque slew limited to "
                            f"{rate[j]:g} N·m/s for joint {j}; joints {out.tolist()}")  # fmt: skip
                tau = np.minimum(np.maximum(tau, lo), hi)
        if not (np.isfinite(tau).all() and np.all(np.abs(tau) <= lim)):  # pragma: no cover - by construction
            raise SafetyError(SafetyEvent(t, "non_finite_torque", None, math.nan, "internal: the checked "
                                          f"torque {np.array2string(tau)} is not finite and within limits"))
        if self._info is not None and self._info.tau is not tau:
            self._info = self._info._replace(tau=tau)
        self._tau_prev = tau
        return tau.copy()  # the caller's own: scaling it in place changes neither the rate limit nor info

    # ------------------------------------------------------------------ Cartesian loops
    def guided_targets(self, guidance: Any, q, dq, sample) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """(q_d [rad], q̇_d [rad/s], q̈_d [rad/s²], guidance status) for a Cartesian loop, with the
        sample screened *before* the guidance sees it; call :meth:`torque` with them next.

        ``guidance.update(q, dq, sample)`` (thesis eqs. 21–22) needs a trustworthy sample: a NaN
        or an out-of-range encoder reading would make it raise (or solve for a pose the arm is
        not in).  So a sample that :meth:`torque` will refuse is not given to the guidance: the
        targets are then the last good configuration at rest, and the next :meth:`torque` call
        (same q, dq) counts the event and acts per ``policy``.  Any ``Exception`` of the guidance
        itself (a :class:`~youbot_model.exceptions.YoubotError`, e.g. a non-finite Cartesian
        sample or ``on_unreachable="raise"``; the ``RuntimeError`` of a binding, ...) is the event
        ``guidance_error`` (its type and message in the detail), handled
        by that :meth:`torque` call as a bad reference (hold, or raise).  Before any good sample
        there is no configuration to return: the targets are then q itself (and :meth:`torque`
        raises :class:`~youbot_model.exceptions.SafetyError`).

        Args:
            guidance: a :class:`~control.core.guidance.JacobianGuidance` of the controller's joints.
            q, dq: measured joint positions [rad] and velocities [rad/s].
            sample: the desired effector state (:class:`~control.core.trajectories.CartesianSample`,
                world frame).
        """
        n, nq = self.nv, self.model.nq
        qa, dqa = np.asarray(q, dtype=np.float64), np.asarray(dq, dtype=np.float64)
        if qa.shape != (nq,) or dqa.shape != (n,):
            raise ShapeError(f"q, dq: expected shapes ({nq},) and ({n},), got {qa.shape} and {dqa.shape}")
        z = np.zeros(n)
        if self._sample_problem(self._angles(qa).tolist(), dqa.tolist()) is not None:
            return (qa.copy() if self._q_good is None else self._q_good.copy()), z, z.copy(), 0
        try:
            g = guidance.update(qa, dqa, sample)
            q_d = qa + g.e_q if self._coords.euclidean else guidance.target_configuration(qa, g.e_q)
            out = q_d, g.dq_d, g.ddq_d, int(g.status)
        except Exception as exc:  # any error of the guidance (KeyboardInterrupt, SystemExit pass)
            self._pending = _describe(exc)  # the event is counted by torque(), at its time
            return qa.copy(), z, z.copy(), 0
        return out

    # ------------------------------------------------------------------ views
    @property
    def subnet_names(self) -> tuple[str, ...]:
        """The rows of :meth:`last_subnet_torques`: the inner controller's."""
        return tuple(getattr(self.controller, "subnet_names", SUBNET_TORQUES))

    @property
    def info(self) -> StepInfo | None:
        """What the last call computed (the inner controller's :class:`StepInfo`, its ``tau``
        the torque returned; for a hold: ``tau_demand`` the gravity torque)."""
        return self._info

    @property
    def weights_vector(self) -> np.ndarray:
        """The inner controller's weights (AttributeError when it has none)."""
        return self.controller.weights_vector

    def last_subnet_torques(self) -> np.ndarray | None:
        """Per-part torques [N·m] of the last call, rows :attr:`subnet_names` (inertia, Coriolis,
        gravity, friction, feedback[, nn]): the inner controller's when it ran, the gravity row
        alone for a hold; None when the inner controller does not record them."""
        f = getattr(self.controller, "last_subnet_torques", None)
        if f is None:
            return None
        if self._ran:
            return f()
        names = self.subnet_names
        rows = np.zeros((len(names), self.nv))
        rows[names.index("gravity")] = self._info.tau_demand if self._info is not None else np.nan
        return rows

    @property
    def hold_time(self) -> float:
        """Time spent in the safe state [s] (up to the last call when still holding)."""
        extra = (self._clock - self._hold_t0) if self.holding and self._clock is not None else 0.0
        return self._hold_time + extra

    def metrics(self) -> dict[str, Any]:
        """JSON-ready counters: ``safety_watchdog`` (missed cycles), ``safety_<kind>`` for every
        kind of :data:`KINDS`, ``safety_events`` (all), ``safety_events_dropped`` (beyond
        ``max_events``, counted but not kept), ``safety_hold_time_s``, ``safety_holding``."""
        return self._log.metrics(self.hold_time, self.holding)
