"""The faults as data (:data:`FAULTS`) and the two matrices they run in (:data:`MATRICES`).

**Two matrices**, the same faults, the adaptive controller with every body's mass, lever and
inertia off by up to ±50 % (:data:`PERTURB`, friction unknown) at the thesis hardware's period
T = 2.5 ms (:data:`PERIOD`), wrapped in a ``SafeController`` with ``policy="hold"``
(``on_missed="clamp"``), 10 s per run (:data:`DURATION`, one period of the excitation):
``primary``, a tracking task with headroom whose bandwidth is chosen a priori
(:func:`~control.experiments.faults.criterion.a_priori`), and ``stress``, ``frantic`` at
ω = 150 rad/s, at the torque limits.

**How each fault is applied**:

* ``noise``: encoder noise σ_q, the velocity noise of a two-sample difference σ_q̇ = √2 σ_q / T,
  quantisation Δ (:class:`~control.sim.simulation.SimConfig` fields): σ_q = Δ = 2.2e-5 rad
  (primary: one tick of the youBot's wrist encoder, 4000 ticks per motor turn through 1:71) or
  1e-4 rad (stress: 4.5-10 ticks, pessimistic);
* ``drop``: every 10th sample lost (the ``sensor`` hook of :func:`~control.sim.simulation.simulate`
  returns None): the controller is not called, the plant keeps the previous torque for that
  period, the next call gets dt = 2T — a missed cycle for the watchdog (budget 1.5 T), which the
  ``SafeController`` passes on clamped to 1.5 T;
* ``delay``: every torque applied one period late (the ``actuator`` hook);
* ``jitter``: periods uniform in 2.5 ± 1 ms (the controller is told each true dt);
* ``payload``: 0.5 kg picked up at the tool at t = 5 s (:class:`~control.sim.simulation.PayloadEvent`);
* ``friction``: the plant's damping and Coulomb friction twice the model's (``friction_scale=2``);
* ``push``: 5 N at the tool (3 N sideways, 4 N down) for 0.3 s from t = 5 s;
* ``limit``: from t = 3 s the reference of one joint (primary: ``arm_joint_4``, lower limit, 4 s
  ramp; stress: ``arm_joint_2``, upper limit, 2 s) is shifted (quintic ramp) until all of it lies
  at least 0.1 rad beyond the limit: the ``SafeController`` keeps q_d 0.05 rad inside the limits,
  so the joint waits there; unguarded, MuJoCo would press the joint into its end stop, and the
  Pinocchio plant, which has none, would let it pass through its limit;
* ``nan``: a NaN in the measured ``arm_joint_2`` angle at t = 3 s and 6 s (the safe state);
* ``range``: ``arm_joint_3`` read 1 rad beyond its upper limit at t = 3 s, ``arm_joint_4``'s
  velocity read 50 rad/s at t = 6 s (the safe state);
* ``nan-raise``: the NaN of ``nan`` under ``policy="raise"``: the run stops at t = 3 s.

The fault ``none`` is the fault-free run of the same plant and matrix: its maximum joint error
``e_ref`` is the base of the other bounds (:mod:`~control.experiments.faults.bounds`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from control.experiments import scenarios
from control.experiments.faults.bounds import (
    Bound,
    bound_delay,
    bound_drop,
    bound_friction,
    bound_hold,
    bound_jitter,
    bound_limit,
    bound_noise,
    bound_payload,
    bound_push,
)
from control.experiments.faults.injections import Corrupt, DelayOne, DropEvery, IntoLimit
from control.sim.plants import KINDS
from control.sim.simulation import Disturbance, PayloadEvent
from youbot_model.exceptions import UnknownNameError

__all__ = ["DURATION", "ENCODER_TICK", "FAULTS", "MATRICES", "PERIOD", "PERTURB", "PLANTS", "Fault", "Matrix",
           "faults_of", "get_matrix"]

#: The controller period [s] (the thesis hardware's) and the duration [s] of every run.
PERIOD, DURATION = 2.5e-3, 10.0
#: The parameter error of the controller's model (every body's mass, lever, inertia ±50 %).
PERTURB = 0.5
#: The plants every fault runs on (:data:`control.sim.plants.KINDS`).
PLANTS = KINDS
#: One encoder tick of the youBot's wrist joints [rad]: 4000 ticks per motor turn, gear 1:71.
ENCODER_TICK = 2 * math.pi / (4000 * 71)


class Matrix(NamedTuple):
    """A fault matrix: the task every fault is run on.

    Attributes:
        name, title: ``"primary"`` / ``"stress"`` and the table's heading.
        reference: ``f(model) -> joint reference`` (``sample``, ``sample_many``, ``period``, ``q0``).
        reference_name: what the reference is, for the tables.
        bandwidth: ω [rad/s] of the controller, or None: chosen a priori
            (:func:`~control.experiments.faults.criterion.delay_bandwidth`).
        limit: (joint index, side ±1, ramp [s]) of the ``limit`` fault.
        checked: whether the a-priori criterion is required (primary) or only reported (stress).
        noise: (σ_q, Δ) [rad] of the ``noise`` fault: the encoder noise and the quantisation.
        noise_source: where that noise level comes from, for the tables.
    """

    name: str
    title: str
    reference: Callable[[pin.Model], Any]
    reference_name: str
    bandwidth: float | None
    limit: tuple[int, int, float]
    checked: bool
    noise: tuple[float, float]
    noise_source: str


MATRICES: dict[str, Matrix] = {m.name: m for m in (
    Matrix("primary", "Primary matrix: a tracking task with headroom", scenarios.moderate_reference,
           "moderate (5-harmonic 10 s excitation, |q̇| ≤ 0.5/0.3/0.3/0.15 rad/s, |q̈| ≤ 1 rad/s², "
           "arm_joint_5 held)", None, (3, -1, 4.0), True, (ENCODER_TICK, ENCODER_TICK),
           "one encoder tick of the youBot's wrist: 2π/(4000 ticks × 71) = 2.2e-5 rad (youbot_driver's "
           "youbot-manipulator.cfg: EncoderTicksPerRound 4000, gear 1:156, 1:156, 1:100, 1:71, 1:71; the "
           "coarsest joint for all), the velocity a two-sample difference of it — pessimistic: the driver "
           "reports an integer motor rpm, 1.5e-3 rad/s at the wrist"),
    Matrix("stress", "Stress matrix: frantic, at the torque limits", scenarios.frantic_reference,
           "frantic (the hardware demo's excitation, |q̇| ≤ 1/0.8/0.8/0.45/0.4 rad/s, |q̈| ≤ 3 rad/s²)",
           150.0, (1, 1, 2.0), False, (1e-4, 1e-4),
           "1e-4 rad, 4.5-10 encoder ticks of the youBot (2.2e-5 rad at the wrist, 1e-5 rad at the "
           "shoulder): "
           "a deliberately pessimistic level"),
)}  # fmt: skip


def get_matrix(matrix: Matrix | str) -> Matrix:
    """``matrix`` itself, or the :data:`MATRICES` entry of that name.

    Raises:
        UnknownNameError: no such matrix.
    """
    if isinstance(matrix, Matrix):
        return matrix
    if matrix not in MATRICES:
        raise UnknownNameError("matrix", matrix, MATRICES)
    return MATRICES[matrix]


@dataclass(frozen=True)
class Fault:
    """A named fault: how it is applied, what is expected, its bound.

    Attributes:
        name, description: the fault.
        sim: extra :class:`~control.sim.simulation.SimConfig` fields (noise, jitter, payloads, ...).
        friction_scale: the plant's friction factor.
        sensor, actuator: factories ``f(model) -> hook`` of :func:`~control.sim.simulation.simulate`'s
            hooks (or None).
        reference: ``f(reference, model, matrix) -> reference`` (or None).
        safety: options of the :class:`~control.core.safety.SafeController` (policy, ...).
        expect: ``"stable"``, ``"safe-hold"`` or ``"raised"``.
        bound: ``f(context, fault) -> (bound [rad], reason)`` or None (``none``: the reference).
        measure: ``"max_joint_error_rad"`` or ``"max_governed_error_rad"`` (error to the reference
            the SafeController kept inside the limits, ``SafeController.reference``).
        events: ``f(K) -> {counter: count}`` expected over K periods (exact), or None.
    """

    name: str
    description: str
    sim: dict[str, Any] = field(default_factory=dict)
    friction_scale: float = 1.0
    sensor: Callable[[pin.Model], Any] | None = None
    actuator: Callable[[pin.Model], Any] | None = None
    reference: Callable[[Any, pin.Model, Matrix], Any] | None = None
    safety: dict[str, Any] = field(default_factory=dict)
    expect: str = "stable"
    bound: Bound | None = None
    measure: str = "max_joint_error_rad"
    events: Callable[[int], dict[str, int]] | None = None


def _at(t: float) -> int:
    return round(t / PERIOD)


def _nan_hook(model: pin.Model) -> Corrupt:
    return Corrupt({_at(3.0): ("q", 1, math.nan), _at(6.0): ("q", 1, math.nan)}, model.upperPositionLimit)


def _range_hook(model: pin.Model) -> Corrupt:
    return Corrupt({_at(3.0): ("q", 2, ("beyond_upper", 1.0)), _at(6.0): ("dq", 3, 50.0)},
                   model.upperPositionLimit)  # fmt: skip


def _into_limit(reference: Any, model: pin.Model, matrix: Matrix) -> IntoLimit:
    """The matrix's limit joint shifted so that its whole reference (the extreme over one
    excitation period) lies 0.1 rad beyond the limit of its side once the ramp is done."""
    j, side, ramp = matrix.limit
    q = reference.sample_many(np.arange(0.0, reference.period, PERIOD)).q[:, j]
    if side > 0:
        shift = model.upperPositionLimit[j] + 0.1 - q.min()
    else:
        shift = model.lowerPositionLimit[j] - 0.1 - q.max()
    return IntoLimit(reference, j, float(shift), 3.0, ramp)


_HOLD_EVENTS = {"hold": 2, "resume": 2, "missed_cycle": 0}
_CLEAN = {"missed_cycle": 0, "hold": 0, "non_finite_sample": 0, "position_range": 0, "velocity_range": 0}

FAULTS: dict[str, Fault] = {f.name: f for f in (
    Fault("none", "no fault: the reference run (e_ref)", events=lambda K: dict(_CLEAN)),
    Fault("noise", "encoder noise σ 1e-4 rad, velocity noise √2σ/T, quantisation 1e-4 rad",
          sim={"noise_q": 1e-4, "noise_dq": math.sqrt(2) * 1e-4 / PERIOD, "quantization": 1e-4},
          bound=bound_noise, events=lambda K: dict(_CLEAN)),
    Fault("drop", "every 10th sample lost: torque held, next dt = 2T", sensor=lambda m: DropEvery(10),
          bound=bound_drop,
          events=lambda K: {"dropped_samples": K // 10, "missed_cycle": K // 10 - (K % 10 == 0), "hold": 0}),
    Fault("delay", "every torque applied one period late", actuator=lambda m: DelayOne(),
          bound=bound_delay, events=lambda K: dict(_CLEAN)),
    Fault("jitter", "period 2.5 ± 1 ms (uniform)", sim={"jitter": 1e-3}, bound=bound_jitter,
          events=lambda K: dict(_CLEAN)),
    Fault("payload", "0.5 kg picked up at the tool at t = 5 s", sim={"payloads": (PayloadEvent(5.0, 0.5),)},
          bound=bound_payload, events=lambda K: dict(_CLEAN)),
    Fault("friction", "plant friction (viscous and Coulomb) twice the model's", friction_scale=2.0,
          bound=bound_friction, events=lambda K: dict(_CLEAN)),
    Fault("push", "5 N at the tool (0, 3, -4) N for 0.3 s at t = 5 s",
          sim={"disturbances": (Disturbance(5.0, 5.3, wrench=(0.0, 3.0, -4.0, 0.0, 0.0, 0.0)),)},
          bound=bound_push, events=lambda K: dict(_CLEAN)),
    Fault("limit", "from t = 3 s {joint}'s reference ramps (quintic, {ramp:g} s) to ≥ 0.1 rad beyond "
          "its {side} limit",
          reference=_into_limit, sim={"divergence": 2 * math.pi}, bound=bound_limit,
          measure="max_governed_error_rad", events=lambda K: dict(_CLEAN)),
    Fault("nan", "NaN in the measured arm_joint_2 angle at t = 3 s and 6 s", sensor=_nan_hook,
          expect="safe-hold", bound=bound_hold, events=lambda K: {**_HOLD_EVENTS, "non_finite_sample": 2}),
    Fault("range", "arm_joint_3 read 1 rad beyond its limit (3 s), arm_joint_4 at 50 rad/s (6 s)",
          sensor=_range_hook, expect="safe-hold", bound=bound_hold,
          events=lambda K: {**_HOLD_EVENTS, "position_range": 1, "velocity_range": 1}),
    Fault("nan-raise", "the NaN of 'nan' under policy='raise'", sensor=_nan_hook, safety={"policy": "raise"},
          expect="raised"),
)}  # fmt: skip


def faults_of(matrix: Matrix) -> dict[str, Fault]:
    """:data:`FAULTS` as the matrix runs them: the noise at the matrix's level, the limit fault on
    the matrix's joint and side."""
    out = dict(FAULTS)
    sq, dz = matrix.noise
    f = FAULTS["noise"]
    out["noise"] = replace(f, description=f"encoder noise σ {sq:.2g} rad, velocity noise √2σ/T, quantisation "
                           f"{dz:.2g} rad ({matrix.noise_source})",
                           sim={"noise_q": sq, "noise_dq": math.sqrt(2) * sq / PERIOD, "quantization": dz})
    j, side, ramp = matrix.limit
    f = FAULTS["limit"]
    out["limit"] = replace(f, description=f.description.format(joint=f"arm_joint_{j + 1}", ramp=ramp,
                                                               side="upper" if side > 0 else "lower"))
    return out
