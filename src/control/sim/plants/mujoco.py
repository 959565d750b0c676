"""MuJoCo as the plant: :class:`MuJoCoPlant`, an independent engine on the same URDF."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from control.sim.plants.base import MAX_DT, Plant, as_bounded_positive, default_configuration, robot_model
from youbot_model.exceptions import DescriptionError, NonFiniteError, OptionError, UnknownNameError

__all__ = ["INTEGRATORS", "MuJoCoPlant"]

_isfinite = math.isfinite

#: MuJoCo integrators of :class:`MuJoCoPlant` (``integrator=``).
INTEGRATORS = ("euler", "implicit", "implicitfast", "rk4")


def _drop_meshes(mujoco: Any, spec: Any) -> None:
    """Remove the mesh geoms and the meshes of a URDF's spec: with contacts off the plant never
    uses them, the dynamics are the URDF's ``<inertial>`` (as Pinocchio's, which ignores the
    geometry), and a ``package://`` URI (which MuJoCo cannot resolve) no longer matters."""
    mesh_type = mujoco.mjtGeom.mjGEOM_MESH
    for geom in list(spec.geoms):
        if geom.type == mesh_type or geom.meshname:
            spec.delete(geom)
    for mesh in list(spec.meshes):
        spec.delete(mesh)


class MuJoCoPlant(Plant):
    """MuJoCo on the same URDF as the Pinocchio model: an independent engine as the plant.

    * The URDF is loaded directly (``mujoco.MjSpec.from_file``) without its meshes (contacts
      are off and the dynamics are the ``<inertial>`` elements); the joints the Pinocchio model
      has locked (the youBot's fingers, the panda's) are welded at zero (``spec.delete``), and
      the remaining joints must be the Pinocchio model's, one to one (:class:`DescriptionError`
      otherwise).  The mass matrix
      and gravity torque are compared with Pinocchio's at construction (relative 1e-6).
    * Continuous joints (Pinocchio's ``JointModelRUB*``: ``q`` holds ``(cos θ, sin θ)``) are
      MuJoCo's unlimited hinges (what MuJoCo makes of a URDF ``continuous`` joint): :attr:`q`
      reads ``(cos θ, sin θ)`` of the hinge angle, :meth:`reset` writes ``atan2(sin, cos)``;
      their friction is the same (``damping``, ``friction``), and they have no end stops.
    * Contacts are disabled (the links would collide with each other), so is MuJoCo's silent
      reset to ``qpos0`` on a bad acceleration (:meth:`step` raises instead).  Joint limits stay
      active: the end stops of the real arm (MuJoCo's soft limit constraints).
    * Friction: the URDF's ``damping`` → ``dof_damping`` (implicit in ``implicitfast``),
      ``friction`` → ``dof_frictionloss``: a constraint, i.e. stiction up to ``f``.  MuJoCo's
      default *soft* constraint lets a loaded joint creep (measured: 0.44 rad in 1 s on the
      wrist at 60 % of ``f``).  ``stiff_friction`` (default) sets the friction-loss ``solimp``
      to (0.9999, 0.9999) (the stiffest MuJoCo allows) and its time constant to two steps
      (creep then ~8e-5 rad/s at 60 % of ``f``), and ``noslip_iterations`` (default 10) runs
      MuJoCo's no-slip pass, which removes the softness: measured drift ≤ 3e-6 rad in 1 s at
      40 … 90 % of ``f``.
    * ``τ`` and the external torque go to ``qfrc_applied`` (held over the period); wrenches to
      ``xfrc_applied`` of the body carrying the frame, which MuJoCo applies at the body's centre
      of mass, so the moment ``(p_frame − p_com) × f`` is added, recomputed every step from the
      current kinematics (``mj_step1`` → forces → ``mj_step2``).
    * Payload: the point mass is merged into ``body_mass``, ``body_ipos``, ``body_iquat``,
      ``body_inertia`` of the body carrying the frame (``gripper_tip`` itself: the URDF keeps it
      as a body, ``fusestatic="false"``), then ``mj_setConst`` (which moves ``qpos`` to
      ``qpos0``; the state is put back).

    ``timestep`` (default 0.5 ms, two steps per 1 ms period) is the longest MuJoCo step.
    ``implicitfast`` is first order (semi-implicit Euler with implicit damping): measured
    5.6e-3, 2.8e-3, 1.4e-3 rad after a 0.2 s friction-free fall at 1, 0.5, 0.25 ms (Pinocchio's
    plant: 6.3e-6 rad at 1 ms), energy drift 9e-4 J in 1 s at 0.5 ms; 0.5 ms halves the
    error of 1 ms.
    """

    kind = "mujoco"

    def __init__(
        self,
        robot_or_urdf: object,
        timestep: float = 5e-4,
        integrator: str = "implicitfast",
        friction_scale: float = 1.0,
        tool_frame: str | None = None,
        stiff_friction: bool = True,
        noslip_iterations: int = 10,
        urdf: str | Path | None = None,
    ):
        """
        Args:
            robot_or_urdf: ``pinocchio.RobotWrapper`` from ``youbot_model.load`` (its
                ``variant.urdf`` is loaded), a URDF path (the finger joints are then locked), or
                a RobotWrapper / Model with ``urdf`` given.
            timestep: longest MuJoCo step [s].
            integrator: ``"implicitfast"`` (default), ``"implicit"``, ``"euler"`` or ``"rk4"``.
            friction_scale: factor on damping and friction loss (0: friction-free).
            tool_frame: frame of :meth:`tool_pose` and :meth:`tool_velocity` (:attr:`tool_frame`);
                default :func:`youbot_model.tool_frame`'s: the RobotWrapper's ``tool_frame``,
                ``gripper_tip`` for the youBot, else the model's last frame.
            stiff_friction: stiffen the friction-loss constraints (see the class docstring).
            noslip_iterations: iterations of MuJoCo's no-slip pass on the friction loss (0: off).
            urdf: the URDF to load, overriding the robot's (default its ``variant.urdf`` or
                ``urdf``: ``youbot_model.load`` and ``youbot_model.load_robot`` set them).

        Raises:
            UnknownNameError: ``tool_frame`` is not a frame of the model (lists the frames).
            OptionError: no URDF; DescriptionError: MuJoCo's reading of it is another robot.
        """
        import mujoco  # optional dependency: only this plant needs it

        self._mj = mujoco
        model, path = robot_model(robot_or_urdf)
        if urdf is not None:
            path = Path(urdf)
        if path is None:
            raise OptionError("MuJoCoPlant needs the URDF: pass a youbot_model.load() robot or urdf=PATH")
        if not path.is_file():
            raise DescriptionError(path, "no such URDF file")
        super().__init__(model, tool_frame, friction_scale, robot_or_urdf)
        self._urdf = path
        self._max_h = as_bounded_positive(timestep, "timestep", "s", MAX_DT)
        if integrator not in INTEGRATORS:
            raise UnknownNameError("integrator", integrator, INTEGRATORS)
        if not isinstance(noslip_iterations, int) or noslip_iterations < 0:
            raise OptionError(f"noslip_iterations: expected an integer >= 0, got {noslip_iterations!r}")
        self._stiff = bool(stiff_friction)

        spec = mujoco.MjSpec.from_file(str(path))
        _drop_meshes(mujoco, spec)
        welded = set()
        for joint in list(spec.joints):
            if not model.existJointName(joint.name):
                welded.add(joint.name)
                spec.delete(joint)  # welds it (q = 0: the youBot's fingers closed) like Pinocchio's locking
        for eq in list(spec.equalities):  # a mimic joint's coupling to a welded joint goes with it
            if {eq.name1, eq.name2} & welded:
                spec.delete(eq)
        try:
            m = spec.compile()
        except Exception as exc:  # mujoco raises ValueError with the compiler's message
            raise DescriptionError(path, f"MuJoCo cannot compile it: {exc}") from exc
        self._m, self._d = m, mujoco.MjData(m)
        self._map_joints(path)
        # no contacts; no silent reset to qpos0 on a bad acceleration (step raises instead)
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
            mujoco.mjtDisableBit.mjDSBL_AUTORESET
        )
        m.opt.integrator = int(getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}"))
        m.opt.noslip_iterations = noslip_iterations
        m.opt.timestep = self._max_h
        self._damping0 = m.dof_damping.copy()
        self._frictionloss0 = m.dof_frictionloss.copy()
        self._body0 = (m.body_mass.copy(), m.body_ipos.copy(), m.body_iquat.copy(), m.body_inertia.copy())
        self._payload_body: int | None = None
        self._xfrc: list[tuple[int, np.ndarray, np.ndarray]] = []  # (body, offset in body, wrench)
        self._check_dynamics(path)
        self._update_truth()
        self._set_state(default_configuration(model), np.zeros(self.nv))

    # --- construction helpers

    def _map_joints(self, path: Path) -> None:
        m, model, mj = self._m, self._nominal, self._mj
        mj_names = [m.joint(i).name for i in range(m.njnt)]
        pin_names = list(model.names[1:])
        if sorted(mj_names) != sorted(pin_names):
            raise DescriptionError(
                path,
                "MuJoCo and Pinocchio joints differ: only in MuJoCo "
                f"{sorted(set(mj_names) - set(pin_names))}, only in Pinocchio "
                f"{sorted(set(pin_names) - set(mj_names))}",
            )
        qadr, dadr = np.zeros(model.nq, dtype=np.intp), np.zeros(model.nv, dtype=np.intp)
        hinge = int(mj.mjtJoint.mjJNT_HINGE)
        ok_types = (hinge, int(mj.mjtJoint.mjJNT_SLIDE))
        flat: list[tuple[int, int]] = []  # (Pinocchio q index, MuJoCo qpos address): q = qpos
        circle: list[tuple[int, int]] = []  # the same of continuous joints: q = (cos, sin) of qpos
        for j in range(1, model.njoints):
            name, pj = model.names[j], model.joints[j]
            jm = m.joint(name)
            continuous = pj.nq == 2 and pj.nv == 1 and int(m.jnt_type[jm.id]) == hinge
            if int(m.jnt_type[jm.id]) not in ok_types or (pj.nq != 1 and not continuous):
                raise DescriptionError(path, f"joint {name!r}: only 1-dof hinge/slide joints supported")
            if np.any(m.jnt_pos[jm.id] != 0.0):
                raise DescriptionError(path, f"joint {name!r}: MuJoCo joint not at its body's origin")
            qadr[pj.idx_q:pj.idx_q + pj.nq] = m.jnt_qposadr[jm.id]
            dadr[pj.idx_v] = m.jnt_dofadr[jm.id]
            (circle if continuous else flat).append((pj.idx_q, int(m.jnt_qposadr[jm.id])))
        self._identity = bool(np.array_equal(qadr, np.arange(m.nq)) and np.array_equal(dadr, np.arange(m.nv)))
        self._qadr, self._dadr = qadr, dadr
        #: continuous joints: (Pinocchio flat q indices, their qpos, cos indices, their qpos), else None
        self._circle = None if not circle else tuple(np.array(c, dtype=np.intp).reshape(-1, 2).T
                                                     for c in (flat, circle))  # fmt: skip

    def _write_qpos(self, q: np.ndarray) -> None:
        """``d.qpos`` from the Pinocchio configuration ``q`` (a continuous joint's hinge angle:
        ``atan2(sin θ, cos θ)`` [rad])."""
        qpos = self._d.qpos
        if self._circle is None:
            qpos[self._qadr] = q
            return
        (pf, mf), (pc, mc) = self._circle
        qpos[mf] = q[pf]
        qpos[mc] = np.arctan2(q[pc + 1], q[pc])

    def _read_q(self) -> np.ndarray:
        """The Pinocchio configuration (nq,) of ``d.qpos`` (continuous joints: ``(cos, sin)``)."""
        (pf, mf), (pc, mc) = self._circle  # type: ignore[misc]
        qpos, q = self._d.qpos, np.empty(self.nq)
        q[pf] = qpos[mf]
        q[pc], q[pc + 1] = np.cos(qpos[mc]), np.sin(qpos[mc])
        return q

    def _check_dynamics(self, path: Path) -> None:
        """The Pinocchio model and MuJoCo's reading of the URDF must be the same robot."""
        mj, m, d, model = self._mj, self._m, self._d, self._nominal
        q = default_configuration(model) + 0.1 if self._circle is None else pin.integrate(
            model, default_configuration(model), np.full(model.nv, 0.1))
        self._write_qpos(q)
        d.qvel[:] = 0.0
        mj.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mj.mj_fullM(m, d, M)
        M = M[np.ix_(self._dadr, self._dadr)]
        data = model.createData()
        M_pin = pin.crba(model, data, q)
        g_pin = pin.computeGeneralizedGravity(model, data, q)
        err_M = np.abs(M - M_pin).max() / max(1e-12, np.abs(M_pin).max())
        err_g = np.abs(d.qfrc_bias[self._dadr] - g_pin).max() / max(1e-12, np.abs(g_pin).max(initial=1.0))
        if err_M > 1e-6 or err_g > 1e-6:
            raise DescriptionError(
                path,
                f"MuJoCo's model of this URDF differs from the Pinocchio model (relative error "
                f"M {err_M:.1e}, g {err_g:.1e}): pass the robot loaded from this URDF",
            )

    def _body_of(self, fid: int) -> tuple[int, pin.SE3]:
        """(MuJoCo body, frame placement in that body) carrying the Pinocchio frame ``fid``."""
        model, m = self._nominal, self._m
        frame = model.frames[fid]
        bid = self._mj.mj_name2id(m, int(self._mj.mjtObj.mjOBJ_BODY), frame.name)
        if bid >= 0 and frame.type == pin.FrameType.BODY:
            return bid, pin.SE3.Identity()
        j = frame.parentJoint
        if j == 0:
            return 0, frame.placement  # the world body is the Pinocchio universe here
        return int(m.jnt_bodyid[m.joint(model.names[j]).id]), frame.placement

    # --- engine hooks

    def _max_substep(self) -> float:
        return self._max_h

    def _set_dt(self, dt: float) -> None:
        super()._set_dt(dt)
        h = self._h_last
        self._m.opt.timestep = h
        if self._stiff:
            self._m.dof_solimp[:, :2] = 0.9999
            self._m.dof_solref[:, 0] = 2.0 * h
            self._m.dof_solref[:, 1] = 1.0

    def _get_q(self) -> np.ndarray:
        if self._circle is not None:
            return self._read_q()
        return self._d.qpos.copy() if self._identity else self._d.qpos[self._qadr]

    def _get_dq(self) -> np.ndarray:
        return self._d.qvel.copy() if self._identity else self._d.qvel[self._dadr]

    def _set_state(self, q: np.ndarray, dq: np.ndarray) -> None:
        mj, m, d = self._mj, self._m, self._d
        mj.mj_resetData(m, d)
        self._write_qpos(q)
        d.qvel[self._dadr] = dq
        mj.mj_forward(m, d)

    def _externals_changed(self) -> None:
        self._d.xfrc_applied[:] = 0.0
        self._xfrc = []
        for fid, w in self._wrenches.values():
            bid, X = self._body_of(fid)
            self._xfrc.append((bid, X.translation.copy(), w))

    def _truth_changed(self) -> None:
        mj, m = self._mj, self._m
        s = self._friction_scale
        m.dof_damping[:] = self._damping0 * s
        m.dof_frictionloss[:] = self._frictionloss0 * s
        mass0, ipos0, iquat0, inertia0 = self._body0
        if self._payload_body is not None:
            b = self._payload_body
            m.body_mass[b], m.body_ipos[b] = mass0[b], ipos0[b]
            m.body_iquat[b], m.body_inertia[b] = iquat0[b], inertia0[b]
            self._payload_body = None
        if self._payload is not None:
            frame, mass, offset = self._payload
            b, X = self._body_of(self._nominal.getFrameId(frame))
            p = X.act(offset)
            self._merge_point_mass(b, mass, p)
            self._payload_body = b
        d = self._d
        qpos, qvel, t = d.qpos.copy(), d.qvel.copy(), d.time
        mj.mj_setConst(m, d)  # it leaves d at qpos0: put the state back
        d.qpos[:], d.qvel[:], d.time = qpos, qvel, t
        mj.mj_forward(m, d)

    def _merge_point_mass(self, b: int, mass: float, p: np.ndarray) -> None:
        """Add a point mass [kg] at ``p`` [m] (body frame) to MuJoCo body ``b``'s inertia."""
        m = self._m
        m0, c0 = float(m.body_mass[b]), m.body_ipos[b].copy()
        R9 = np.zeros(9)
        self._mj.mju_quat2Mat(R9, m.body_iquat[b])
        R0 = R9.reshape(3, 3)
        I0 = R0 @ np.diag(m.body_inertia[b]) @ R0.T  # about c0, body axes
        mt = m0 + mass
        c = (m0 * c0 + mass * p) / mt

        def shift(mk: float, r: np.ndarray) -> np.ndarray:
            return mk * (float(r @ r) * np.eye(3) - np.outer(r, r))

        I = I0 + shift(m0, c0 - c) + shift(mass, p - c)
        vals, vecs = np.linalg.eigh(0.5 * (I + I.T))
        if np.linalg.det(vecs) < 0:
            vecs[:, 0] = -vecs[:, 0]
        quat = np.zeros(4)
        self._mj.mju_mat2Quat(quat, vecs.reshape(-1))
        m.body_mass[b], m.body_ipos[b] = mt, c
        m.body_iquat[b], m.body_inertia[b] = quat, np.maximum(vals, 0.0)

    # --- integration

    def _advance(self, tau: np.ndarray, n: int, h: float) -> None:
        mj, m, d = self._mj, self._m, self._d
        q0, v0 = d.qpos.copy(), d.qvel.copy()
        if self._identity:
            d.qfrc_applied[:] = tau + self._tau_ext if self._has_tau_ext else tau
        else:
            d.qfrc_applied[self._dadr] = tau + self._tau_ext
        if not self._xfrc:
            mj.mj_step(m, d, n)
        else:
            for _ in range(n):
                mj.mj_step1(m, d)
                self._apply_wrenches()
                mj.mj_step2(m, d)
        if not (_isfinite(sum(d.qvel.tolist())) and _isfinite(sum(d.qpos.tolist()))):
            d.qpos[:], d.qvel[:] = q0, v0
            mj.mj_forward(m, d)
            raise NonFiniteError(f"the plant state became non-finite over the step (tau = {tau}); state kept")

    def _apply_wrenches(self) -> None:
        """xfrc_applied for the current kinematics: MuJoCo applies it at the body's COM."""
        d = self._d
        d.xfrc_applied[:] = 0.0
        for bid, offset, w in self._xfrc:
            p = d.xpos[bid] + d.xmat[bid].reshape(3, 3) @ offset
            f = w[:3]
            d.xfrc_applied[bid, :3] += f
            d.xfrc_applied[bid, 3:] += w[3:] + np.cross(p - d.xipos[bid], f)

    # --- queries

    def _frame_kinematics(self, fid: int) -> tuple[np.ndarray, np.ndarray, int, pin.SE3]:
        mj, m, d = self._mj, self._m, self._d
        mj.mj_kinematics(m, d)
        bid, X = self._body_of(fid)
        return d.xpos[bid].copy(), d.xmat[bid].reshape(3, 3).copy(), bid, X

    def tool_pose(self) -> np.ndarray:
        """Pose of the tool frame in the world, 4×4 homogeneous [m], from MuJoCo's kinematics."""
        p, R, _, X = self._frame_kinematics(self._tool())
        T = np.eye(4)
        T[:3, :3] = R @ X.rotation
        T[:3, 3] = p + R @ X.translation
        return T

    def tool_velocity(self) -> np.ndarray:
        """Tool frame velocity ``[v; ω]`` [m/s, rad/s], world-aligned, at its origin (MuJoCo)."""
        mj, m, d = self._mj, self._m, self._d
        p, R, bid, X = self._frame_kinematics(self._tool())
        mj.mj_comPos(m, d)
        mj.mj_comVel(m, d)
        res = np.zeros(6)
        mj.mj_objectVelocity(m, d, int(mj.mjtObj.mjOBJ_BODY), bid, res, 0)  # [ω; v] at the COM
        w, v = res[:3], res[3:]
        return np.concatenate([v + np.cross(w, p + R @ X.translation - d.xipos[bid]), w])

    def energy(self) -> float:
        """Kinetic + potential energy [J] from MuJoCo (``mj_energyPos``, ``mj_energyVel``);
        the potential includes the welded bodies, so it differs from :class:`PinocchioPlant`'s
        by a constant."""
        mj, m, d = self._mj, self._m, self._d
        mj.mj_forward(m, d)
        mj.mj_energyPos(m, d)
        mj.mj_energyVel(m, d)
        return float(d.energy[0] + d.energy[1])

    @property
    def mj_model(self) -> Any:
        """The ``mujoco.MjModel`` (for viewers and tests; changing it changes the plant)."""
        return self._m

    @property
    def mj_data(self) -> Any:
        """The ``mujoco.MjData``."""
        return self._d
