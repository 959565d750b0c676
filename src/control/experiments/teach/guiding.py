"""Step 1 of teach and repeat: the gravity-compensated arm guided by a virtual hand, recorded.

:func:`record_hand_guided` runs the arm under :class:`~control.core.baselines.GravityCompensation`
with :func:`teaching_hand` (a :class:`~control.sim.hand.VirtualHand` visiting
:data:`TEACH_WAYPOINTS`) on its tool, from :data:`TEACH_START_DEG`, and records ``(t, q)`` and the
hand's force (see :mod:`control.experiments.teach`).  Units: SI (rad, m, N, s), world frame.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from control.core.baselines import GravityCompensation
from control.experiments.setups import Hold, arm_pose
from control.experiments.teach.budget import BYTES_PER_SAMPLE, MEMORY_BUDGET, check_memory
from control.sim.hand import HandOnPlant, HandPath, VirtualHand
from control.sim.plants import make_plant
from control.sim.simulation import SimConfig, SimResult, simulate
from youbot_model.conventions import TOOL_FRAME
from youbot_model.validation import as_positive

__all__ = [
    "TEACH_DURATION",
    "TEACH_HAND_DAMPING",
    "TEACH_HAND_STIFFNESS",
    "TEACH_START_DEG",
    "TEACH_TIMES",
    "TEACH_WAYPOINTS",
    "record_hand_guided",
    "teaching_hand",
]

#: The hand's grip: stiffness [N/m] and damping [N·s/m].
TEACH_HAND_STIFFNESS = 400.0
TEACH_HAND_DAMPING = 15.0
#: Thesis-convention arm angles [deg] of the teaching start (the ``hold`` scenario's pose).
TEACH_START_DEG = (0.0, 30.0, 50.0, -60.0, 0.0)
#: Where the hand takes the tool [m] (world axes, relative to the start tool position) and when
#: [s]: out forward-left and up, across to the right, back and down, home.
TEACH_WAYPOINTS = ((0.0, 0.0, 0.0), (0.06, 0.08, 0.05), (0.10, -0.04, 0.0), (-0.02, -0.08, -0.04),
                   (0.0, 0.0, 0.0))  # fmt: skip
TEACH_TIMES = (0.5, 2.5, 4.5, 6.5, 8.5)
#: The recording's length [s] (the hand is home at 8.5 s; the rest lets the arm settle).
TEACH_DURATION = 10.0


def teaching_hand(model: pin.Model, q0: np.ndarray, stiffness: float = TEACH_HAND_STIFFNESS,
                  damping: float = TEACH_HAND_DAMPING) -> VirtualHand:  # fmt: skip
    """The teaching hand: grips the tool at the start pose ``q0`` [rad] and visits
    :data:`TEACH_WAYPOINTS` (relative to that tool position [m], world) at :data:`TEACH_TIMES` [s]."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q0)
    p0 = data.oMf[model.getFrameId(TOOL_FRAME)].translation.copy()
    return VirtualHand(HandPath(TEACH_TIMES, p0 + np.array(TEACH_WAYPOINTS)), stiffness, damping)


def record_hand_guided(robot: pin.RobotWrapper, plant: str = "pinocchio", q0: object = None,
                       duration: float = TEACH_DURATION, period: float = 1e-3, seed: int = 0,
                       hand: VirtualHand | None = None, progress: bool | None = False, jitter: float = 0.0,
                       memory_budget: float = MEMORY_BUDGET) -> SimResult:  # fmt: skip
    """The guided phase (:mod:`control.experiments.teach`, step 1): gravity compensation with the
    hand on the tool.

    Args:
        robot: the youBot variant (plant and the compensated gravity: the nominal model).
        plant: ``"pinocchio"`` or ``"mujoco"``.
        q0: start configuration [rad] (default :data:`TEACH_START_DEG`, arm at rest).
        duration: recording length [s]; period: control period [s]; seed: the simulation's seed;
            jitter: the period's jitter half-width [s].
        hand: the :class:`VirtualHand` (default :func:`teaching_hand`).
        memory_budget: the bound [bytes] on the recording's estimated memory
            (:mod:`~control.experiments.teach.budget`; ``math.inf``: none).

    Returns:
        the run (:class:`SimResult`); its log also holds ``hand_t``, ``hand_force`` [N],
        ``hand_point`` [m] (world).

    Raises:
        OptionError: ``duration`` / ``period`` not positive finite numbers, or a recording whose
            estimated memory exceeds ``memory_budget`` (checked before any work).
    """
    duration = as_positive(duration, "duration", "s")
    period = as_positive(period, "period", "s")
    check_memory(duration / period + 1, BYTES_PER_SAMPLE,
                 f"recording of duration {duration:g} s at period {period:g} s (control periods)",
                 memory_budget)  # fmt: skip
    model = robot.model
    q0 = arm_pose(model, list(TEACH_START_DEG)) if q0 is None else np.asarray(q0, dtype=np.float64)
    hand = teaching_hand(model, q0) if hand is None else hand
    guided = HandOnPlant(make_plant(plant, robot), hand, TOOL_FRAME)
    # no goal: q_d is the start pose and is ignored; 10 rad (more than any joint's range) turns
    # the divergence test on q_d − q off
    config = SimConfig(duration=duration, period=period, jitter=jitter, seed=seed, divergence=10.0,
                       progress=progress, memory_budget=memory_budget)  # fmt: skip
    res = simulate(guided, GravityCompensation(model), Hold(q0), config, q0=q0)
    log = {**res.log, **guided.log()}
    F = np.linalg.norm(log["hand_force"], axis=1)
    metrics = {**res.metrics, "hand_stiffness_N_per_m": hand.stiffness, "hand_damping_Ns_per_m": hand.damping,
               "hand_peak_force_N": float(F.max()) if F.size else math.nan}  # fmt: skip
    return SimResult(log, metrics)
