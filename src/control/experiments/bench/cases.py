"""The states the benchmark cycles through, and the objects it times (:class:`Case`).

For one youBot variant (or any other arm, ``Case(..., robot=)``): the controllers (adaptive, with
the subnet torques recorded, on the Python code, with the learned residual subnet; the thesis'
functional-link network, built on first use), the guidance,
the loops, the plants, and a cycle of consistent states near the circles' start pose (away from
singularities; another arm: the middle of its joint ranges): joint states, the Cartesian samples
the guidance tracks (the tool's own pose moved by :data:`OFFSET`: a tracking error of ~1e-4 rad,
no torque saturates) and the guidance's targets at each.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.core.adaptive import AdaptiveController
from control.core.guidance import JacobianGuidance
from control.core.loop import CartesianLoop
from control.core.thesis_fln import ThesisFLNController
from control.core.trajectories import CartesianSample
from control.experiments.controllers import NN_OPTIONS
from control.experiments.setups import CIRCLE_START_DEG, arm_pose, range_center
from youbot_model import poe
from youbot_model.perturb import perturbed_model

__all__ = ["OFFSET", "PERIOD", "Case", "hold_torque"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: The control period [s] of every timed step.
PERIOD = 1e-3
#: Distance [m] of the sample from the tool: a tracking error of ~1e-4 rad, which the
#: 150 rad/s loop turns into torques inside the limits (as in a converged run).
OFFSET = 2e-5


class Case:
    """Model, controllers, guidance, plants and a cycle of states for one model variant.

    Args:
        base: the youBot variant (``"fixed"``, ``"yaw"``, ``"planar"``; the planar model's
            guidance solves every joint, ``base="freedoms"``); with ``robot``, its label.
        with_mujoco: also build the MuJoCo plant.
        n_states: the number of states in the cycle.
        robot: another arm (a RobotWrapper of :func:`youbot_model.load_robot`) instead of the
            youBot: its states cycle around the middle of its joint ranges
            (:func:`~control.experiments.setups.range_center`), its tool frame is ``tool`` (default
            :func:`youbot_model.tool_frame`'s) and the MuJoCo plant needs its URDF.
        tool: the tool frame of ``robot``.

    Attributes:
        q, dq: (N, nv) states [rad, rad/s] near :data:`~control.experiments.setups.CIRCLE_START_DEG`
            (``q_list``, ``dq_list`` the same rows as a list); ``samples``: the Cartesian samples,
            the tool's own pose moved by ``OFFSET`` [m]; ``targets``: the guidance's
            ``(q_d, q̇_d, q̈_d)`` at each state; ``pm``: the PoE model (:mod:`youbot_model.poe`);
            the controllers (``ctrl``, ``ctrl_sub``, ``ctrl_py``, ``ctrl_nn``, ``ctrl_nn_py``), the
            guidance (``guidance``, ``guidance_py``), the loops (``loop``, ``loop_nn``) and the
            plants (``plants``, ``plant_py``) that are timed; ``believed``: the model the
            controllers start from (±50 % parameter error, seed 0); :attr:`ctrl_fln`: the thesis'
            functional-link network on the same belief; ``youbot``: the model is a youBot variant
            (no ``robot`` given).
    """

    def __init__(self, base: str, with_mujoco: bool, n_states: int = 1000, robot: Any = None,
                 tool: str | None = None):  # fmt: skip
        self.base = base
        self.N = N = n_states
        self.youbot = robot is None
        self.robot = robot = ym.load(base) if robot is None else robot
        self.model = m = robot.model
        self.data = m.createData()
        self.nv = m.nv
        self.tool = tool = ym.tool_frame(robot, tool)  # gripper_tip for the youBot
        self.fid = m.getFrameId(tool)
        self.believed = believed = perturbed_model(m, 0.5, 0)
        self._ctrl_fln: ThesisFLNController | None = None
        self.ctrl = AdaptiveController(m, init=believed, record_subnets=False)
        self.ctrl_sub = AdaptiveController(m, init=believed, record_subnets=True)
        mode = "arm" if base != "planar" else "freedoms"
        self.guidance = JacobianGuidance(m, tool, base=mode)
        # the same objects on the Python code (fast=False), timed side by side
        self.ctrl_py = AdaptiveController(m, init=believed, record_subnets=False, fast=False)
        # with the learned residual subnet ("adaptive-nn", NN_OPTIONS)
        self.ctrl_nn = AdaptiveController(m, init=believed, record_subnets=False, **NN_OPTIONS)
        self.ctrl_nn_py = AdaptiveController(m, init=believed, record_subnets=False, fast=False, **NN_OPTIONS)
        self.guidance_py = JacobianGuidance(m, tool, base=mode, fast=False)
        self.loop = CartesianLoop(self.guidance, self.ctrl)
        self.loop_nn = CartesianLoop(self.guidance, self.ctrl_nn)
        # the circles' start: tool forward and down, no singularity (another arm: mid-range)
        q_c = arm_pose(m, CIRCLE_START_DEG) if m.existJointName(ym.ARM_JOINTS[0]) else range_center(m)
        k = np.arange(N)[:, None]
        j = np.arange(m.nv)[None, :]
        dev = 0.05 * np.sin(2 * np.pi * k / N * (1 + j))  # (N, nv) about q_c, in the tangent space
        self.q = np.array([pin.integrate(m, q_c, v) for v in dev]) if m.nq != m.nv else q_c + dev
        self.dq = 0.2 * np.cos(2 * np.pi * k / N * (1 + j) + j)
        self.samples = []
        d = self.data
        for i in range(N):
            q = self.q[i]
            pin.computeJointJacobians(m, d, q)
            J = pin.getFrameJacobian(m, d, self.fid, _LWA)
            # the velocity the least squares reproduce (redundant models: no null-space motion)
            self.dq[i] = dq = np.linalg.pinv(J) @ (J @ self.dq[i])
            pin.forwardKinematics(m, d, q, dq, np.zeros(m.nv))
            T = pin.updateFramePlacement(m, d, self.fid)
            tw = J @ dq
            ph = 2 * np.pi * i / N
            p = T.translation + OFFSET * np.array([math.cos(ph), math.sin(ph), 0.0])
            self.samples.append(CartesianSample(p, T.rotation.copy(), tw[:3].copy(), tw[3:].copy(),
                                                np.zeros(3), np.zeros(3)))  # fmt: skip
        self.q_list = list(self.q)
        self.dq_list = list(self.dq)
        self.targets = []  # (q_d, dq_d, ddq_d) of the guidance at each state
        for q, dq, s in zip(self.q_list, self.dq_list, self.samples, strict=True):
            res = self.guidance.update(q, dq, s)
            self.targets.append((self.guidance.target_configuration(q, res.e_q), res.dq_d, res.ddq_d))
        #: the PoE model of the numpy formulas (None: a joint they do not represent, e.g. continuous)
        self.pm = poe.extract(m, tool) if all(j.nq == 1 for j in m.joints[1:]) else None
        self.plants: dict[str, Any] = {}
        from control.sim.plants import MuJoCoPlant, PinocchioPlant

        self.plants["pinocchio"] = PinocchioPlant(robot, tool_frame=tool)
        self.plant_py = PinocchioPlant(robot, fast=False, tool_frame=tool)
        if with_mujoco:
            self.plants["mujoco"] = MuJoCoPlant(robot, tool_frame=tool)

    @property
    def ctrl_fln(self) -> ThesisFLNController | None:
        """The thesis' functional-link network (:class:`~control.core.thesis_fln.ThesisFLNController`,
        ``--controller thesis-fln``) starting from :attr:`believed`, subnet torques not recorded;
        None on another arm than the youBot (the expansion grows fast with the joints: 5275
        weights on the 5-joint youBot arm, about 1.9 million on a 7-joint Panda).  Built on first
        use (its basis expansion is read from, or written to, the cache)."""
        if self._ctrl_fln is None and self.youbot and self.pm is not None:
            self._ctrl_fln = ThesisFLNController(self.model, init=self.believed, record_subnets=False)
        return self._ctrl_fln


def hold_torque(m: pin.Model, d: pin.Data, q: np.ndarray, dq: np.ndarray, q_t: np.ndarray) -> np.ndarray:
    """g + M (ω² (q_t ⊖ q) − 2ω q̇), ω = 20 rad/s: keeps the plants near the cycle of states."""
    e = q_t - q if m.nq == m.nv else pin.difference(m, q, q_t)
    return pin.computeGeneralizedGravity(m, d, q) + pin.crba(m, d, q) @ (400.0 * e - 40.0 * dq)
