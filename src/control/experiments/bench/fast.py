"""The toolkit's own quantities, timed: the control step, its parts and one plant step.

Each is a public call of the toolkit on the states of a :class:`~control.experiments.bench.cases.Case`
(the compiled kernels where available; the ``*_python`` twins on the Python code).
:func:`time_controller_steps` times the regressor law (compiled and Python) and the thesis'
functional-link network (``thesis-fln``, numpy) on the same states, one after the other in one
run: the benchmark's rows and the reproduction page's step-time table.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pinocchio as pin

from control.core.adaptive import AdaptiveController
from control.core.guidance import JacobianGuidance
from control.core.saturation import SaturationWarning
from control.experiments.bench.cases import PERIOD, Case, hold_torque
from control.experiments.bench.timing import time_both
from youbot_model import dynamics

__all__ = ["CONTROLLER_STEPS", "time_controller_steps", "time_fast", "time_plant"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: The keys of :func:`time_controller_steps`: the step (guidance update + torque) and the torque
#: alone of the regressor law compiled, on the Python code, and of the thesis' functional-link
#: network (the ``*_thesis_fln`` keys; absent for an arm it cannot expand).
CONTROLLER_STEPS = ("control_step_composed", "control_step_python", "control_step_thesis_fln",
                    "torque", "torque_python", "torque_thesis_fln")  # fmt: skip


def time_controller_steps(case: Case, n: int, warmup: int) -> dict[str, dict[str, float]]:
    """The controllers' steps on the states of ``case``, ``n`` calls each after ``warmup``, one
    controller after the other in this call (wall and CPU time [µs],
    :func:`~control.experiments.bench.timing.time_both`), by key of :data:`CONTROLLER_STEPS`:
    ``control_step_*`` = :meth:`JacobianGuidance.update` then the controller's ``torque``
    (``_python``: both on the Python code; ``_thesis_fln``: the compiled guidance, the network in
    numpy); ``torque*`` = the torque alone at the guidance's targets.  Every controller starts
    from the same belief (``case.believed``), reset to it before each row, and adapts while it is
    timed.  The cycle of states is not a motion of the arm: adapting on it, the weights drift
    until some torques reach the effort limits (the functional-link network, whose weights adapt
    within ten periods, after tens of calls; the regressor law after thousands), so the
    :class:`~control.core.saturation.SaturationWarning` is silenced here (the saturated joints
    only skip their weight update)."""
    qs, dqs, ss, targets, N = case.q_list, case.dq_list, case.samples, case.targets, case.N
    fln = case.ctrl_fln
    steps: list[tuple[str, Any, JacobianGuidance]] = [
        ("", case.ctrl, case.guidance),
        ("_python", case.ctrl_py, case.guidance_py),
    ]
    if fln is not None:
        steps.append(("_thesis_fln", fln, case.guidance))
    out: dict[str, dict[str, float]] = {}

    def step_of(c: Any, g: JacobianGuidance) -> Any:
        def step(i: int) -> None:
            q, dq = qs[i % N], dqs[i % N]
            res = g.update(q, dq, ss[i % N])
            c.torque(q, dq, g.target_configuration(q, res.e_q), res.dq_d, res.ddq_d, PERIOD)

        return step

    def torque_of(c: Any) -> Any:
        def torque(i: int) -> None:
            k = i % N
            qd, dqd, ddqd = targets[k]
            c.torque(qs[k], dqs[k], qd, dqd, ddqd, PERIOD)

        return torque

    for kind in ("control_step", "torque"):
        for suffix, c, g in steps:
            fn = step_of(c, g) if kind == "control_step" else torque_of(c)
            key = f"{kind}{suffix or ('_composed' if kind == 'control_step' else '')}"
            c.reset()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", SaturationWarning)
                out[key] = time_both(fn, n, warmup)
    return out


def time_fast(case: Case, n: int, warmup: int) -> dict[str, dict[str, float]]:
    """The toolkit's own quantities of ``case``, ``n`` calls each after ``warmup`` (wall and CPU
    time, :func:`~control.experiments.bench.timing.time_both`): the control step (the loop, the
    composed calls, on the Python code, of the thesis' functional-link network
    (:func:`time_controller_steps`), with the subnet torques, with the learned subnet), the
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
    out.update(time_controller_steps(case, n, warmup))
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
