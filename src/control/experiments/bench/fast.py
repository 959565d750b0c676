"""The toolkit's own quantities, timed: the control step, its parts and one plant step.

Each is a public call of the toolkit on the states of a :class:`~control.experiments.bench.cases.Case`
(the compiled kernels where available; the ``*_python`` twins on the Python code).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from control.core.adaptive import AdaptiveController
from control.core.guidance import JacobianGuidance
from control.experiments.bench.cases import PERIOD, Case, hold_torque
from control.experiments.bench.timing import time_both
from youbot_model import dynamics

__all__ = ["time_fast", "time_plant"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def time_fast(case: Case, n: int, warmup: int) -> dict[str, dict[str, float]]:
    """The toolkit's own quantities of ``case``, ``n`` calls each after ``warmup`` (wall and CPU
    time, :func:`~control.experiments.bench.timing.time_both`): the control step (the loop, the
    composed calls, on the Python code, with the subnet torques, with the learned subnet), the
    guidance, the torque, the regressor, the kinematics and one plant step of each plant."""
    m, d, fid = case.model, case.data, case.fid
    qs, dqs, ss = case.q_list, case.dq_list, case.samples
    g, ctrl, ctrl_sub = case.guidance, case.ctrl, case.ctrl_sub
    N = case.N
    zero = np.zeros(m.nv)
    out: dict[str, dict[str, float]] = {}

    def step(i: int, c: AdaptiveController = ctrl, g: JacobianGuidance = g) -> None:
        q, dq = qs[i % N], dqs[i % N]
        res = g.update(q, dq, ss[i % N])
        c.torque(q, dq, g.target_configuration(q, res.e_q), res.dq_d, res.ddq_d, PERIOD)

    loop = case.loop
    out["control_step"] = time_both(lambda i: loop.step(qs[i % N], dqs[i % N], ss[i % N], PERIOD), n,
                                    warmup)  # fmt: skip
    out["control_step_composed"] = time_both(step, n, warmup)
    out["control_step_python"] = time_both(lambda i: step(i, case.ctrl_py, case.guidance_py), n, warmup)
    out["control_step_subnets"] = time_both(lambda i: step(i, ctrl_sub), n, warmup)
    loop_nn = case.loop_nn
    out["control_step_nn"] = time_both(lambda i: loop_nn.step(qs[i % N], dqs[i % N], ss[i % N], PERIOD), n,
                                       warmup)  # fmt: skip
    out["control_step_nn_python"] = time_both(lambda i: step(i, case.ctrl_nn_py, case.guidance_py), n,
                                              warmup)  # fmt: skip
    out["guidance"] = time_both(lambda i: g.update(qs[i % N], dqs[i % N], ss[i % N]), n, warmup)
    gp = case.guidance_py
    out["guidance_python"] = time_both(lambda i: gp.update(qs[i % N], dqs[i % N], ss[i % N]), n, warmup)
    targets = case.targets

    def torque(i: int, c: AdaptiveController = ctrl) -> None:
        k = i % N
        qd, dqd, ddqd = targets[k]
        c.torque(qs[k], dqs[k], qd, dqd, ddqd, PERIOD)

    out["torque"] = time_both(torque, n, warmup)
    out["torque_python"] = time_both(lambda i: torque(i, case.ctrl_py), n, warmup)
    out["torque_nn"] = time_both(lambda i: torque(i, case.ctrl_nn), n, warmup)
    out["torque_nn_python"] = time_both(lambda i: torque(i, case.ctrl_nn_py), n, warmup)

    def regressor(i: int) -> None:
        k = i % N
        _, dqd, ddqd = targets[k]
        dynamics.slotine_li_regressor(m, d, qs[k], dqs[k], dqd, ddqd)

    out["regressor"] = time_both(regressor, n, warmup)

    def kinematics(i: int) -> None:
        k = i % N
        pin.forwardKinematics(m, d, qs[k], dqs[k], zero)
        pin.computeJointJacobians(m, d)
        pin.updateFramePlacement(m, d, fid)
        pin.getFrameJacobian(m, d, fid, _LWA)
        pin.getFrameClassicalAcceleration(m, d, fid, _LWA)

    out["kinematics"] = time_both(kinematics, n, warmup)
    for kind, plant in case.plants.items():
        out[f"plant_step_{kind}"] = time_plant(case, plant, n, warmup)
    out["plant_step_pinocchio_python"] = time_plant(case, case.plant_py, n, warmup)
    return out


def time_plant(case: Case, plant: Any, n: int, warmup: int) -> dict[str, float]:
    """One 1 ms step under an inertia-shaped PD + gravity torque towards the cycle of states
    (the torque is computed untimed, before each step)."""
    m, d = case.model, case.model.createData()
    qs, N = case.q, case.N
    plant.reset(qs[0])
    tau = [np.zeros(m.nv)]

    def setup(i: int) -> None:
        tau[0] = hold_torque(m, d, plant.q, plant.dq, qs[i % N])

    return time_both(lambda i: plant.step(tau[0], PERIOD), n, warmup, setup)
