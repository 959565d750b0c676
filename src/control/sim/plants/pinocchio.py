"""Pinocchio as the plant: :class:`PinocchioPlant`, ABA with the friction of :mod:`.friction`."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from control.core import fastpath
from control.sim.plants.base import MAX_DT, Plant, as_bounded_positive, default_configuration, robot_model
from control.sim.plants.friction import (
    FRICTION_LAWS,
    STRIBECK_STATIC_RATIO,
    STRIBECK_VELOCITY,
    FrictionLaw,
    joint_law,
)
from youbot_model import dynamics
from youbot_model.exceptions import NonFiniteError, OptionError, ShapeError, UnknownNameError
from youbot_model.validation import as_vector

__all__ = ["PinocchioPlant"]

_isfinite = math.isfinite
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _at_kink(v: list[float], vn: list[float], w: float) -> bool:
    """Whether a substep from velocities ``v`` to ``vn`` [rad/s or m/s] crossed zero beyond the
    width ``w``, or entered or left the kink of tanh (a change > w/2 with one end within 3w): the
    substep the linearised friction cannot resolve (class docstring).  False for a non-finite
    ``vn`` (refused by the caller).  On Python floats: cheaper than a dozen small numpy calls."""
    if not _isfinite(sum(vn)):
        return False
    w2, w3 = 0.5 * w, 3.0 * w
    return any((x * y < 0.0 and abs(y) > w) or (abs(y - x) > w2 and min(abs(x), abs(y)) < w3)
               for x, y in zip(v, vn, strict=True))  # fmt: skip


class PinocchioPlant(Plant):
    """Pinocchio forward dynamics (ABA) with viscous + smoothed Coulomb friction.

    Model (thesis eqs. 41, 42): ``M q̈ = τ + τ_ext + Σ Jᵀ w − C q̇ − g − F(q̇)`` with
    ``F = d ⊙ q̇ + f ⊙ tanh(q̇ / w)``, ``d = model.damping``, ``f = model.friction`` (the URDF's
    ``<dynamics damping friction>``) times ``friction_scale``.  The width ``w`` (default
    1e-3 rad/s) is part of the plant's friction model: below it the Coulomb torque is a steep
    viscous one (``f / w`` = 500 N·m·s/rad for the youBot), so a joint decelerates to rest and,
    under a load below ``f``, creeps at ``w · atanh(load / f)`` (< w up to 76 % of ``f``): a
    smoothed stiction, not a true one (:class:`~control.sim.plants.MuJoCoPlant` has the true
    one).  Joint limits are not enforced (no end stops).

    ``friction="stribeck"``: the Coulomb level ``f`` becomes ``g(q̇) = F_c + (F_s − F_c)
    exp(−(q̇/v_s)²)`` (F_c = f, F_s = ``static_ratio``·f, defaults
    :data:`~control.sim.plants.friction.STRIBECK_STATIC_RATIO`,
    :data:`~control.sim.plants.friction.STRIBECK_VELOCITY`), evaluated at each substep's start
    velocity (explicit; its negative slope, down to −0.86 (F_s − F_c)/v_s ≈ −4.3 N·m·s/rad, would
    make the implicit matrix ``M + h ∂F/∂q̇`` indefinite on the wrist), the sign ``tanh``
    implicit as above.  The law and its implicit treatment are one definition,
    :class:`~control.sim.plants.friction.FrictionLaw`, which the compiled kernel implements.

    ``friction="params"`` (the default for a robot whose parameter file has the optional
    friction keys, :mod:`youbot_model.params`): per joint
    ``F = d q̇ + (f + (f_s − f) exp(−(q̇/v_s)²)) tanh(q̇/w) + δ |tanh(q̇/w)|`` with the file's
    f_s, v_s, δ (``friction_scale`` scales f_s and δ with d and f); the level explicit as for
    the Stribeck law, the sign and the asymmetry implicit (with |δ| <= f the frozen law is
    monotone).  The compiled kernel does not implement per-joint Stribeck terms or the asymmetry:
    such a plant runs the Python integrator.

    Integration, substep ``h`` (``max_substep``, default 1 ms: one per 1 ms control period,
    three per 2.5 ms), the torque held over the period:

    1. rigid body, second order (a position-midpoint, velocity-Verlet-like step):
       ``q_m = q + h/2 q̇``; the midpoint velocity that the Coriolis term sees is predicted
       from the previous substep's acceleration, ``q̇_m = q̇ + h/2 q̈_prev``;
    2. friction, linearly-implicit (backward) Euler with the friction Jacobian implicit —
       L-stable, so the stiff terms (on the wrist ``d/M₅₅`` ≈ 2.5·10³ s⁻¹, ``f/(w M₅₅)`` ≈
       2.5·10⁶ s⁻¹) can neither ring nor blow up::

           (M(q_m) + h ∂F/∂q̇) Δq̇ = h (τ − C(q_m, q̇_m) q̇_m − g(q_m) − F(q̇)),
           ∂F/∂q̇ = diag(d + f/w · sech²(q̇/w)),

       solved by one ABA call with ``h ∂F/∂q̇`` as joint armature (ABA solves
       ``(M + diag(armature)) q̈ = τ − nle``): O(n), no matrix formed, no factorisation;
    3. ``q̇⁺ = q̇ + Δq̇``, ``q⁺ = q_m + h/2 q̇⁺`` (= ``q + h (q̇ + q̇⁺)/2``).

    The linearisation is blind to the kink of ``tanh``: a joint sliding just above ``w`` would
    get the full explicit Coulomb increment ``h f / M`` (0.5 rad/s on the wrist at 0.2 ms) and
    chatter ±0.5 rad/s; one at rest would take several steps to break away.  So a substep in
    which a velocity crosses zero beyond ``w``, or enters or leaves the kink (a change > w/2 with
    one end within 3w), is re-solved by Newton iterations on the same implicit equation (crossing
    joints restarted from 0, where ``tanh`` is steepest): a few more ABA calls, only at such
    events (~1 % of the substeps in a tracking run).

    Measured (5-joint arm): friction-free, the error vs a fine RK4 of ``pinocchio.aba`` falls
    ×4 per halving of ``h`` (6.3e-6, 1.6e-6, 3.9e-7 rad after a 0.2 s fall at h = 1, 0.5,
    0.25 ms; semi-implicit Euler at 0.25 ms: 1.4e-3 rad); with friction it is first order
    (1.8e-4 … 5e-4 rad over 2 s of closed-loop tracking at 1 ms vs h = 1e-5 s, about the
    difference between this friction model and MuJoCo's).

    Two implementations of this scheme: the Python reference (numpy vectors, any joint types:
    ``pinocchio.integrate`` moves q when ``nq != nv``, external wrenches included) and the
    compiled ``PlantKernel`` of :mod:`control.core.fastpath` (``q ∈ ℝⁿ``, no external wrench),
    used when available unless ``fast=False``; the tests compare them.
    """

    kind = "pinocchio"

    def __init__(
        self,
        robot_or_model: object,
        substeps: int | None = None,
        coulomb_width: float = 1e-3,
        max_substep: float = 1e-3,
        friction_scale: float = 1.0,
        tool_frame: str | None = None,
        max_newton: int = 8,
        fast: bool = True,
        friction: str | None = None,
        static_ratio: float = STRIBECK_STATIC_RATIO,
        stribeck_velocity: float = STRIBECK_VELOCITY,
    ):
        """
        Args:
            robot_or_model: ``pinocchio.RobotWrapper`` (e.g. ``youbot_model.load()``), a
                ``pinocchio.Model`` or a URDF path.  Copied: later changes do not reach the plant.
            substeps: fixed number of substeps per :meth:`step`; default None: as many as
                needed to keep ``h <= max_substep``.
            coulomb_width: ``w`` of ``tanh(q̇/w)`` [rad/s or m/s], > 0.
            max_substep: longest substep [s] when ``substeps`` is None.
            friction_scale: factor on ``d`` and ``f`` (0: friction-free).
            tool_frame: frame of :meth:`tool_pose` and :meth:`tool_velocity` (:attr:`tool_frame`);
                default :func:`youbot_model.tool_frame`'s: the RobotWrapper's ``tool_frame``,
                ``gripper_tip`` for the youBot, else the model's last frame.
            max_newton: cap on the Newton iterations of a substep at the kink of ``tanh``.
            fast: integrate in the compiled kernel (:mod:`control.core.fastpath`) when it is
                available, ``q ∈ ℝⁿ`` and no external wrench is applied (the same arithmetic);
                False: always the Python code.
            friction: ``"coulomb"`` (viscous + smoothed Coulomb, thesis eq. 41),
                ``"stribeck"``: ``F = (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇/w) + d q̇`` with
                ``F_c = f``, ``F_s = static_ratio·f``
                (:data:`~control.sim.plants.friction.STRIBECK_STATIC_RATIO`), or ``"params"``:
                the law of the robot's parameter file (``robot.friction_parameters`` of
                ``youbot_model.load``: per-joint f_s, v_s, δ; the plain law for a joint, or a
                model, without them).  Default None: ``"params"`` when the robot's file has a
                Stribeck or asymmetry key, else ``"coulomb"``.
            static_ratio: F_s / F_c of the Stribeck law (≥ 1).
            stribeck_velocity: v_s [rad/s or m/s] of the Stribeck law.

        Raises:
            UnknownNameError: ``tool_frame`` is not a frame of the model (lists the frames).
            OptionError: an option out of its range.
        """
        model, _ = robot_model(robot_or_model)
        super().__init__(model, tool_frame, friction_scale, robot_or_model)
        if substeps is not None and (not isinstance(substeps, int) or isinstance(substeps, bool)
                                     or not 1 <= substeps <= 10000):  # fmt: skip
            raise OptionError(f"substeps: expected an integer in 1..10000 or None, got {substeps!r}")
        self._substeps = substeps
        self._max_h = as_bounded_positive(max_substep, "max_substep", "s", MAX_DT)
        self._w = as_bounded_positive(coulomb_width, "coulomb_width", "rad/s or m/s", 1e3)
        if not isinstance(max_newton, int) or max_newton < 1:
            raise OptionError(f"max_newton: expected a positive integer, got {max_newton!r}")
        self._max_newton = max_newton
        file_law = joint_law(model, getattr(robot_or_model, "friction_parameters", None))
        if friction is None:
            friction = "coulomb" if file_law is None else "params"
        if friction not in FRICTION_LAWS:
            raise UnknownNameError("friction", friction, FRICTION_LAWS)
        #: the file's (F_s or NaN, v_s, δ) per velocity [N·m, rad/s, N·m], unscaled; None: plain
        self._file_law = file_law if friction == "params" else None
        self._stribeck = friction == "stribeck"
        self._static_ratio = float(static_ratio)
        if not (math.isfinite(self._static_ratio) and self._static_ratio >= 1.0):
            raise OptionError(f"static_ratio: expected F_s / F_c >= 1, got {static_ratio!r}")
        self._vs = as_bounded_positive(stribeck_velocity, "stribeck_velocity", "rad/s or m/s", 1e3)
        self._friction_law = friction
        self._euclid = model.nq == model.nv  # q ← q + h q̇ is exact (no quaternions, no SO(2))
        self._model = self._truth.copy()  # integration copy: its armature holds h ∂F/∂q̇
        self._data = self._model.createData()
        self._arm0 = self._nominal.armature.copy()
        self._kernel = None
        if (fast and self._euclid and self._file_law is None and fastpath.available()
                and fastpath.unsupported_joint(model) is None):  # fmt: skip
            self._kernel = fastpath.ext.PlantKernel(fastpath.model_spec(self._model), self._w, max_newton)
            if self._stribeck:
                self._kernel.set_stribeck(self._static_ratio, self._vs)
        self._update_truth()
        q0 = default_configuration(model)
        self._set_state(q0, np.zeros(self.nv))

    # --- engine hooks

    def _max_substep(self) -> float:
        return self._max_h

    def _set_dt(self, dt: float) -> None:
        super()._set_dt(dt)
        if self._substeps is not None:
            self._n_last, self._h_last = self._substeps, self._dt_last / self._substeps

    def _get_q(self) -> np.ndarray:
        return self._q.copy()

    def _get_dq(self) -> np.ndarray:
        return self._v.copy()

    def _set_state(self, q: np.ndarray, dq: np.ndarray) -> None:
        self._q, self._v = q.astype(np.float64), dq.astype(np.float64)
        self._a = np.zeros(self.nv)  # acceleration of the previous substep (midpoint predictor)

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` integrates in the compiled kernel (without external wrenches)."""
        return self._kernel is not None

    def _externals_changed(self) -> None:
        pass

    def _truth_changed(self) -> None:
        model, truth = self._model, self._truth
        for j in range(1, truth.njoints):
            model.inertias[j] = truth.inertias[j]
        if self._file_law is None:
            self._law = FrictionLaw(truth.damping, truth.friction, self._w, self._friction_law,
                                    self._static_ratio, self._vs)  # fmt: skip
        else:
            f_s, v_s, delta = self._file_law
            s = self._friction_scale
            self._law = FrictionLaw(truth.damping, truth.friction, self._w, "params", stribeck_velocity=v_s,
                                    static=np.where(np.isnan(f_s), truth.friction, s * np.nan_to_num(f_s)),
                                    asymmetry=s * delta)  # fmt: skip
        model.armature = self._arm0
        if self._kernel is not None:
            pi = dynamics.parameter_vector(truth).reshape(-1, fastpath.INERTIA_SIZE)  # per body
            self._kernel.set_truth(pi, self._law.damping, self._law.coulomb, self._arm0)

    # --- integration

    def _advance(self, tau: np.ndarray, n: int, h: float) -> None:
        tau_tot = tau + self._tau_ext if self._has_tau_ext else tau
        if self._kernel is not None and not self._wrenches:
            q, v, a = np.empty(self.nv), np.empty(self.nv), np.empty(self.nv)
            if self._kernel.advance(self._q, self._v, self._a, tau_tot, n, h, q, v, a) & fastpath.P_NONFINITE:
                raise NonFiniteError(f"the plant state became non-finite over the step (tau = {tau}); "
                                     "state kept")  # fmt: skip
        else:
            with np.errstate(over="ignore", invalid="ignore"):  # absurd torques: refused just below
                q, v, a = self._integrate(tau_tot, n, h)
            if not (_isfinite(sum(v.tolist())) and _isfinite(sum(q.tolist()))):
                raise NonFiniteError(f"the plant state became non-finite over the step (tau = {tau}); "
                                     "state kept")  # fmt: skip
        self._q, self._v, self._a = q, v, a

    def _integrate(self, tau: np.ndarray, n: int, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The Python reference of the integrator (class docstring): ``n`` substeps of length ``h``
        from the state, the torque ``tau`` held; returns the new ``(q, q̇, q̈_prev)``."""
        model, data, aba, law = self._model, self._data, pin.aba, self._law
        wrenches, euclid, arm0, w = self._wrenches, self._euclid, self._arm0, self._w
        hh = 0.5 * h
        q, v, a = self._q, self._v, self._a
        qm = q + hh * v if euclid else pin.integrate(model, q, hh * v)
        for i in range(n):
            vm = v + hh * a
            tt = tau if not wrenches else tau + self._wrench_torque(qm)
            g = law.level(v)  # the Coulomb level of the substep (its start velocity)
            arm, friction = law.implicit_terms(v, v, g, h)
            model.armature = arm0 + arm
            a = aba(model, data, qm, vm, tt - friction)
            vn = v + h * a
            if law.has_coulomb and _at_kink(v.tolist(), vn.tolist(), w):
                vn, a = self._newton(qm, vm, v, tt, h, vn, g)
            v = vn
            if i + 1 < n:
                qm = qm + h * v if euclid else pin.integrate(model, qm, h * v)
        q = qm + hh * v if euclid else pin.integrate(model, qm, hh * v)
        return q, v, a

    def _newton(self, qm: np.ndarray, vm: np.ndarray, v: np.ndarray, tt: np.ndarray, h: float,
                vn: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """``(q̇⁺, q̈)`` of the implicit friction step, by Newton iterations from ``vn``.

        The equation is ``G(x) = M (x − q̇) + h (F(x) − tt + nle) = 0`` (M, nle at the substep's
        midpoint, the Coulomb level ``g`` of the substep).  A Newton step from ``x_k`` is
        ``(M + h D_k)(x − q̇) = h (tt − nle − F(x_k) − D_k (q̇ − x_k))``: one ABA with armature
        ``h D_k`` (:meth:`~control.sim.plants.friction.FrictionLaw.implicit_terms`).  Joints
        whose velocity jumped across zero beyond ``w`` restart from 0, where the tangent of
        ``tanh`` is steepest and Newton approaches the root monotonically.
        """
        w, law, model, data, arm0 = self._w, self._law, self._model, self._data, self._arm0
        tol = 1e-3 * w
        vk = vn.copy()
        vk[(v * vn < 0.0) & (np.abs(vn) > w)] = 0.0
        for _ in range(self._max_newton):
            arm, friction = law.implicit_terms(v, vk, g, h)
            model.armature = arm0 + arm
            a = pin.aba(model, data, qm, vm, tt - friction)
            vn = v + h * a
            cross = (vk * vn < 0.0) & (np.abs(vn) > w)
            if cross.any():
                vn[cross] = 0.0
            elif np.abs(vn - vk).max() <= tol:
                break
            vk = vn
        return vn, (vn - v) / h

    def _wrench_torque(self, q: np.ndarray) -> np.ndarray:
        """``Σ J(q)ᵀ w`` [N·m or N] of the external wrenches, J the world-aligned frame Jacobian."""
        total = np.zeros(self.nv)
        model, data = self._model, self._data
        for fid, w in self._wrenches.values():
            J = pin.computeFrameJacobian(model, data, q, fid, _LWA)
            total += J.T @ w
        return total

    # --- queries

    def tool_pose(self) -> np.ndarray:
        """Pose of the tool frame in the world, 4×4 homogeneous [m]."""
        fid = self._tool()
        pin.forwardKinematics(self._truth, self._qdata, self._q)
        return pin.updateFramePlacement(self._truth, self._qdata, fid).homogeneous

    def tool_poses(self, q: np.ndarray, out: tuple[np.ndarray, np.ndarray] | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Tool poses at many configurations (for logs, after a run): what :meth:`tool_pose`
        gives with the plant at each row of ``q`` (kinematics only; the state is not touched).

        Args:
            q: ``(N, nq)`` configurations [rad or m].
            out: optional ``((N, 3), (N, 3, 3))`` arrays to fill.

        Returns:
            ``(positions (N, 3) [m], rotations (N, 3, 3))``, world frame.
        """
        q = np.asarray(q, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != self.nq:
            raise ShapeError(f"q: expected shape (N, {self.nq}), got shape {q.shape}")
        fid = self._tool()
        pos, rot = out if out is not None else (np.empty((len(q), 3)), np.empty((len(q), 3, 3)))
        model, data, fk, place = self._truth, self._qdata, pin.forwardKinematics, pin.updateFramePlacement
        for i in range(len(q)):
            fk(model, data, q[i])
            T = place(model, data, fid)
            pos[i], rot[i] = T.translation, T.rotation
        return pos, rot

    def tool_velocity(self) -> np.ndarray:
        """Tool frame velocity ``[v; ω]`` [m/s, rad/s], world-aligned, at its origin."""
        fid = self._tool()
        pin.forwardKinematics(self._truth, self._qdata, self._q, self._v)
        return pin.getFrameVelocity(self._truth, self._qdata, fid, _LWA).vector.copy()

    def energy(self) -> float:
        """Kinetic + potential energy [J] of the true model (payload included); potential
        ``−Σ m gᵀ c`` of the moving bodies, zero at the world origin."""
        q, v = self._q, self._v
        ke = pin.computeKineticEnergy(self._truth, self._qdata, q, v)
        pe = pin.computePotentialEnergy(self._truth, self._qdata, q)
        return float(ke + pe)

    @property
    def coulomb_width(self) -> float:
        """``w`` of the smoothed Coulomb sign ``tanh(q̇/w)`` [rad/s or m/s]."""
        return self._w

    @property
    def friction_law(self) -> str:
        """``"coulomb"``, ``"stribeck"`` or ``"params"`` (see the constructor)."""
        return self._friction_law

    def friction_torque(self, dq: object) -> np.ndarray:
        """The true friction torque F(q̇) [N·m or N] the plant applies at velocity ``dq``
        [rad/s or m/s]: ``d q̇ + f tanh(q̇/w)``, or with ``friction="stribeck"``
        ``d q̇ + (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇/w)`` (F_c = f, F_s = static_ratio·f;
        the integrator evaluates the Stribeck level at each substep's start velocity), or with
        ``friction="params"`` the file's per-joint law, ``+ δ |tanh(q̇/w)|``:
        :meth:`~control.sim.plants.friction.FrictionLaw.torque`."""
        return self._law.torque(as_vector(dq, self.nv, "dq", "rad/s or m/s"))

    @property
    def true_friction(self) -> FrictionLaw:
        """The plant's true friction law (coefficients times ``friction_scale``), as its
        integrators use it."""
        return self._law
