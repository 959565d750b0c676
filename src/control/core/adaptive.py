"""Adaptive torque control from the Slotine–Li regressor (thesis eqs. 43–64, Appendix B).

The law, per control period::

    e = q_d − q,  ė = q̇_d − q̇,  r = Λ e + ė                          (thesis eq. 43)
    q̇_r = q̇_d + Λ e,  q̈_r = q̈_d + Λ ė
    τ = Ŵᵀ φ(x) + K_v r                                               (thesis eq. 49)
      = Y_M π̂_M + Y_C π̂_C + Y_G π̂_G + Y_F θ̂_F + K_v r               (thesis eqs. 61–64)
    Ŵ ← Ŵ + T Γ (φ rᵀ − κ ‖r‖ Ŵ)                                      (eq. 57 + App. B)

where ``Y_M π = M(q) q̈_r``, ``Y_C π = C(q, q̇) q̇_r`` (Christoffel C), ``Y_G π = g(q)`` are the
parts of Pinocchio's Slotine–Li regressor (:mod:`youbot_model.dynamics`) — the thesis' inertia,
Coriolis and gravity subnets with φ the regressor columns — and the friction subnet has the
thesis' viscous + Coulomb basis (eq. 41) evaluated on the *desired* velocity,
``Y_F = [diag(q̇_d), diag(tanh(q̇_d / w))]``, the sign smoothed over ``w``: a pure feed-forward.
On the measured velocity the sign chatters and learns noise; on the reference velocity
``q̇_r = q̇_d + Λe`` the viscous weight multiplies ``Λe`` and becomes a position gain — on the
youBot's wrist (M₅₅ ≈ 2e-4 kg·m²) a weight of a few 0.01 N·m·s/rad doubles the stiffness and,
when the estimate goes negative, destabilises the sampled loop.  The mismatch with the plant's
``d q̇`` is ``−d ė``, extra damping.

Weight structures (``structure=``):

* ``"shared"`` (default): one physical parameter vector π̂ for the M, C and G subnets
  (Slotine & Li 1987) plus the friction weights: ``τ = Y π̂ + Y_F θ̂_F + K_v r``, updated with the
  whole regressor.  10 parameters per body; two regressor calls per step; converges on the
  physics (the same π explains inertia, Coriolis and gravity).
* ``"subnets"``: independent weights per subnet, the thesis' four networks (Fig. 2-2), each
  updated with its own regressor.  Three times the inertial parameters and four regressor calls.

Feedback: ``Λ = λ I`` and ``K_v = k M̂(q) + c D̂`` shaped by the controller's initial inertia model
(see :mod:`control.core.gains`: joint-by-joint gains go unstable in discrete time on the youBot's
wrist) plus a damping part on its viscous coefficients D̂ (:mod:`control.core.arm_gains`: a joint
whose friction dominates its inertia keeps a slow pole otherwise); ω follows from the period.
Adaptation gains ``Γ = γ diag(s²)`` scale with the size ``s`` of each parameter
(:func:`control.core.gains.parameter_scales`), capped so that no weight adapts faster than
``adaptation_time`` on the inertia it acts on (:func:`control.core.gains.adaptation_gains`: a
friction weight of the 2e-4 kg·m² wrist would otherwise adapt in 0.1 ms and burst the loop).

Learned residual subnet (thesis ch. 5, ``nn_hidden > 0``): a two-layer sigmoid network parallel
to the regressor subnets, tuned on line (:mod:`control.core.residual`, its law and its bounds).
Boundedness: the regressor and friction weights carry the e-modification term ``−κ‖r‖Ŵ`` of
Appendix B (thesis: κ = 1e-8, too small to bound them by itself) and a box projection of every
weight onto ``reference ± projection·s``.  Torques are saturated at the effort limits and both
updates skip the joints that saturated (no wind-up).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from control.core import fastpath
from control.core.adaptive_options import FRICTION_INITS, STRUCTURES, SUBNETS, AdaptiveOptions
from control.core.arm_gains import ArmGains, arm_gains, default_bandwidth
from control.core.controller import StepInfo, TorqueController
from control.core.gains import SHAPINGS, GainDesign, adaptation_gains, design_gains, parameter_scales
from control.core.residual import ResidualSubnet
from youbot_model import dynamics
from youbot_model.compare import believed_parameters
from youbot_model.exceptions import OptionError, UnknownNameError
from youbot_model.validation import is_real

__all__ = ["STRUCTURES", "SUBNETS", "SUBNET_TORQUES", "SUBNET_TORQUES_NN", "AdaptiveController",
           "AdaptiveOptions"]  # fmt: skip

_isfinite = math.isfinite
#: the rows of :meth:`AdaptiveController.last_subnet_torques` (the keys of ``info.subnets``)
SUBNET_TORQUES = (*SUBNETS, "feedback")
#: the same with the learned residual subnet (``nn_hidden > 0``)
SUBNET_TORQUES_NN = (*SUBNET_TORQUES, "nn")


class AdaptiveController(ResidualSubnet, TorqueController):
    """The thesis' adaptive torque controller on Pinocchio's regressor.

    Args:
        model: the robot's Pinocchio model or ``RobotWrapper``, any serial chain (revolute,
            prismatic or continuous joints; ``q`` and ``q_d`` are its configurations).  Its
            kinematics define the regressor; its inertial parameters are the *nominal* weights.
            The gains follow from the believed model (``init``'s when it is a model) and the
            ``period``: :mod:`control.core.arm_gains`.
        init: initial weights: ``"nominal"`` (``model``'s parameters), ``"zero"``, another
            ``pinocchio.Model`` of the same robot (e.g. with perturbed parameters), or a
            parameter vector (10 per body, Pinocchio's order).
        effort_limit: torque limits [N·m] (default the model's).
        **options: fields of :class:`AdaptiveOptions`.

    Use::

        ctrl = AdaptiveController(model, period=1e-3)     # gains for a 1 ms loop, from the arm
        tau = ctrl.torque(q, dq, q_d, dq_d, ddq_d, 1e-3)  # every period
    """

    _info: StepInfo | None  # the last step's, or None (see :attr:`info`)
    _rows: np.ndarray | None  # the compiled kernel's output of the last step, until info reads it

    def __init__(self, model: object, init: object = "nominal", effort_limit: object = None,
                 **options: object):  # fmt: skip
        super().__init__(model, effort_limit)
        m: pin.Model = self.model  # a RobotWrapper's model
        unknown = set(options) - set(AdaptiveOptions.__dataclass_fields__)
        if unknown:
            raise UnknownNameError("option", sorted(unknown)[0], sorted(AdaptiveOptions.__dataclass_fields__))
        self.options = opt = AdaptiveOptions(**options)  # type: ignore[arg-type]
        if opt.structure not in STRUCTURES:
            raise UnknownNameError("structure", opt.structure, STRUCTURES)
        if opt.shaping not in SHAPINGS:
            raise UnknownNameError("shaping", opt.shaping, SHAPINGS)
        if opt.friction_init not in FRICTION_INITS:
            raise UnknownNameError("friction_init", opt.friction_init, FRICTION_INITS)
        for name in ("gamma", "gamma_friction", "kappa"):
            v = getattr(opt, name)
            if not (is_real(v) and v >= 0):
                raise OptionError(f"{name}: expected a finite number >= 0, got {v!r}")
        if opt.coulomb_width <= 0 or not np.isfinite(opt.coulomb_width):
            raise OptionError(f"coulomb_width: expected a positive width [rad/s], got {opt.coulomb_width!r}")
        self._gain_model, pi0 = believed_parameters(m, init)
        self._gain_data, gm = self._gain_model.createData(), self._gain_model
        w = default_bandwidth(opt.period) if opt.bandwidth is None else opt.bandwidth
        self.gains: GainDesign = design_gains(w, opt.zeta, opt.period, shaping=opt.shaping, model=m)
        self._arm_gains: ArmGains | None = None
        self._check_damping_shaping()
        #: (nv,) the damping part c·D̂ [N·m·s/rad] of K_v = k M̂(q) + diag(c D̂) (control.core.arm_gains)
        self.damping_gain = opt.damping_shaping * np.maximum(np.asarray(gm.damping, dtype=np.float64), 0.0)
        self.damping_gain.setflags(write=False)  # the compiled kernel holds its own copy
        self.pi_reference = dynamics.parameter_vector(gm)
        s = parameter_scales(self.pi_reference)
        known = {"nominal": m, "identified": gm}.get(opt.friction_init)  # whose d, f start the weights
        friction0 = (np.concatenate([known.damping, known.friction]).astype(np.float64)
                     if known is not None else np.zeros(2 * self.nv))  # fmt: skip
        #: (2·nv,) sizes of the viscous [N·m·s/rad] and Coulomb [N·m] weights: the believed model's
        #: coefficients, at least ``friction_scale``
        floor = np.repeat(np.asarray(opt.friction_scale, dtype=np.float64), self.nv)
        s_f = self.friction_scales = np.maximum(np.abs(np.concatenate([gm.damping, gm.friction])), floor)
        copies = 1 if opt.structure == "shared" else 3
        tau_a = 10.0 * opt.period if opt.adaptation_time is None else opt.adaptation_time
        if not (is_real(tau_a) and tau_a > 0):
            raise OptionError(f"adaptation_time: expected a time > 0 [s] or None, got {tau_a!r}")
        self.adaptation = adaptation_gains(gm, self.pi_reference, opt.gamma, opt.gamma_friction, s_f,
                                           self.gains.kv, tau_a, damping_gain=self.damping_gain)  # fmt: skip
        self._gamma = np.concatenate([np.tile(self.adaptation.inertial, copies), self.adaptation.friction])
        self._w0 = np.concatenate([np.tile(pi0, copies), friction0])
        center = np.concatenate([np.tile(self.pi_reference, copies), friction0])
        half = np.concatenate([np.tile(s, copies), s_f]) * (opt.projection or np.inf)
        self._lo, self._hi = center - half, center + half
        self._np = self.pi_reference.size
        self.weights_vector = self._w0.copy()
        self._nn_setup()
        self._hot_path_setup()

    # ---------------------------------------------------------------- set-up
    def _check_damping_shaping(self) -> None:
        c = self.options.damping_shaping
        if not (is_real(c) and 0.0 <= c < 1.0):
            raise OptionError(f"damping_shaping: expected a number in [0, 1), got {c!r}")

    @property
    def arm_gains(self) -> ArmGains:
        """The exact sampled-loop analysis of this controller's feedback on its believed model
        (:func:`control.core.arm_gains.arm_gains`, one period of delay; computed once, on demand);
        it analyses the inertia shaping (``shaping="inertia"``, the default) whatever ``shaping``."""
        if self._arm_gains is None:
            o = self.options
            self._arm_gains = arm_gains(self._gain_model, o.period, self.gains.bandwidth, o.zeta,
                                        damping_shaping=o.damping_shaping)  # fmt: skip
        return self._arm_gains

    def _hot_path_setup(self) -> None:
        """Buffers and constants of :meth:`torque` (no per-step allocation beyond its results).

        ``Y_F`` is preallocated and only its two diagonals are written each step; the update
        works in one preallocated vector.  ``pinocchio.crba`` of the Python bindings returns the
        full symmetric M (checked here once, at a generic configuration; otherwise
        :meth:`feedback_matrices` symmetrises every step).
        """
        n, opt = self.nv, self.options
        self._Y_F = np.zeros((n, 2 * n))
        flat = self._Y_F.reshape(-1)  # a view: Y_F is C-contiguous
        self._Y_F_viscous = flat[0 :: 2 * n + 1]  # Y_F[i, i]
        self._Y_F_coulomb = flat[n :: 2 * n + 1]  # Y_F[i, n + i]
        self._sign_buf = np.empty(n)
        self._grad = np.empty(self.weights_vector.size)
        self._step_buf = np.empty(self.weights_vector.size)
        self._dt_gamma: tuple[float, np.ndarray] = (math.nan, self._gamma)
        self._project = opt.projection is not None
        self._lam, self._kv = float(self.gains.lam), float(self.gains.kv)
        self._width = float(opt.coulomb_width)
        self._shared = opt.structure == "shared"
        self._fast = self._shared and not opt.record_subnets
        self._adapt, self._kappa = bool(opt.adapt), float(opt.kappa)
        v = 0.3 * np.sin(np.arange(1.0, self.nv + 1.0))
        q = pin.integrate(self._gain_model, pin.neutral(self._gain_model), v)
        M = pin.crba(self._gain_model, self._gain_data, q)
        self._crba_full = bool(np.array_equal(M, M.T))
        self._kernel = None
        self._diagonal = opt.shaping != "inertia"
        self._kv_fixed: np.ndarray | None = None  # diag M̂(q₀), "constant" shaping, set at the first step
        if (opt.fast and not self._diagonal and fastpath.available()
                and fastpath.unsupported_joint(self.model) is None):  # fmt: skip
            self._kernel = fastpath.ext.AdaptiveKernel(
                fastpath.model_spec(self.model), fastpath.model_spec(self._gain_model), self._shared,
                bool(opt.record_subnets), self._lam, self._kv, self._width, self._kappa, self._adapt,
                self._project, self.saturate, self._gamma, self._lo, self._hi, self.effort_limit)  # fmt: skip
            if self.damping_gain.any():
                self._kernel.set_damping_gain(self.damping_gain)
            if self._nn:  # the kernel updates nn_W, nn_V in place
                self._kernel.set_nn(float(opt.nn_gain_w), float(opt.nn_gain_v), float(opt.nn_kappa),
                                    self.nn_output_scale, self.nn_center, self._nn_inv_scale,
                                    np.zeros(0) if self._nn_w_bound is None else self._nn_w_bound,
                                    float(opt.nn_v_bound or 0.0), self._nn_squash, self._nn_W,
                                    self._nn_V)  # fmt: skip
            self._kernel_shape = (self._kernel.rows, n)  # after set_nn: the rows count the nn row

    @property
    def compiled(self) -> bool:
        """Whether :meth:`torque` runs in the compiled kernel (:mod:`control.core.fastpath`)."""
        return self._kernel is not None

    @property
    def kernel(self) -> object | None:
        """The compiled ``AdaptiveKernel`` of :meth:`torque` (None: the Python code runs), for a
        caller that runs it itself (:class:`control.core.loop.CartesianLoop`; then
        :meth:`record_kernel_step`)."""
        return self._kernel

    @property
    def kernel_output_shape(self) -> tuple[int, int]:
        """Shape ``(rows, nv)`` of the array the compiled kernel writes a step into (rows
        ``fastpath.ROW_*``: e, ė, r, τ, demand, saturated, then the per-part torques)."""
        return self._kernel_shape

    def record_kernel_step(self, flags: int, out: np.ndarray, dt: float | None = None) -> np.ndarray:
        """Book a step of the compiled kernel (run by :meth:`torque`, or by the caller on
        :attr:`kernel`) that succeeded: :attr:`info` and :meth:`last_subnet_torques` are then read from
        ``out`` (:attr:`kernel_output_shape`); ``flags``: the kernel's flags (``fastpath.A_SATURATED``);
        ``dt``: its period [s] for :attr:`saturation` (None: not counted).  Returns ``out``'s torque row."""
        self._rows, self._any_saturated = out, bool(flags & fastpath.A_SATURATED)
        self.saturation.update(dt, out[fastpath.ROW_SATURATED].tolist() if self._any_saturated else None)
        return out[fastpath.ROW_TAU]

    @property
    def gamma_vector(self) -> np.ndarray:
        """Γ of thesis eq. (57), the diagonal adaptation gains over :attr:`weights_vector` (a copy):
        :attr:`adaptation` ``.inertial`` once per inertial weight block, then ``.friction``."""
        return self._gamma.copy()

    @property
    def weight_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box ``(lo, hi)`` of the weight projection over :attr:`weights_vector` (copies;
        ``∓inf`` with ``projection=None``), in the units of the weights."""
        return self._lo.copy(), self._hi.copy()

    @property
    def initial_weights(self) -> np.ndarray:
        """The weights :meth:`reset` restores (those of ``init``), over :attr:`weights_vector`."""
        return self._w0.copy()

    def reset(self) -> None:
        """Restore the initial weights (and, for "constant" shaping, tune again at the next step)."""
        super().reset()
        self.weights_vector = self._w0.copy()
        if self._nn:  # in place: the compiled kernel holds these arrays
            self._nn_W[:] = self._nn_W0
            self._nn_V[:] = self._nn_V0
        self._kv_fixed = None

    # ---------------------------------------------------------------- views
    @property
    def weights(self) -> dict[str, np.ndarray]:
        """Current weights per subnet (copies): inertial parameters of the inertia, Coriolis and
        gravity subnets (the same vector for the shared structure) and the friction weights
        ``[d_1..d_n, f_1..f_n]`` [N·m·s/rad, N·m]."""
        w, p, n = self.weights_vector, self._np, self.nv
        if self.options.structure == "shared":
            parts = [w[:p]] * 3
        else:
            parts = [w[:p], w[p:2 * p], w[2 * p:3 * p]]
        out = {name: part.copy() for name, part in zip(SUBNETS[:3], parts, strict=True)}
        out["friction"] = w[-2 * n:].copy()
        return out

    @property
    def friction_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """Estimated viscous d̂ [N·m·s/rad] and Coulomb f̂ [N·m] coefficients."""
        f = self.weights_vector[-2 * self.nv:]
        return f[: self.nv].copy(), f[self.nv:].copy()

    def feedback_matrices(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """(λ [1/s], K_v(q) = k M̂(q) + diag(c D̂) [N·m·s/rad]) at configuration ``q``."""
        return self.gains.lam, self._feedback_gain(q, fix=False)

    def _feedback_gain(self, q: np.ndarray, fix: bool = True) -> np.ndarray:
        """K_v = k·(shaped M̂(q)) + diag(c D̂) [N·m·s/rad], a fresh array (``fix``: see below)."""
        Kv = self._shaped_inertia(q, fix)
        Kv *= self._kv
        Kv.flat[:: self.nv + 1] += self.damping_gain
        return Kv

    def _shaped_inertia(self, q: np.ndarray, fix: bool = True) -> np.ndarray:
        """M̂(q), diag M̂(q) or the fixed diag M̂(q₀) [kg·m²] per ``options.shaping`` (a fresh
        array); ``fix``: a first call with "constant" shaping fixes q₀ = q."""
        if self.options.shaping == "constant" and self._kv_fixed is not None:
            return np.diag(self._kv_fixed)
        M = pin.crba(self._gain_model, self._gain_data, q)
        if not self._crba_full:
            M = dynamics.symmetrised(M)
        if self._diagonal:
            M = np.diag(np.diag(M))
            if fix and self.options.shaping == "constant":
                self._kv_fixed = np.diag(M).copy()
        return M

    # ---------------------------------------------------------------- the law
    def torque(self, q, dq, q_d, dq_d, ddq_d, dt) -> np.ndarray:
        """One control step: the torque [N·m] for the measured (q, q̇) and the desired sample.

        Args:
            q, dq: measured joint positions [rad] and velocities [rad/s].
            q_d, dq_d, ddq_d: desired positions [rad], velocities [rad/s], accelerations [rad/s²].
            dt: time since the previous call [s] (integrates the weight update).

        Returns:
            (nv,) torque, finite and within the effort limits.
        """
        if (kernel := self._kernel) is not None:  # it checks the values: only convert what is not an array
            if not self.is_loop_call(q, dq, q_d, dq_d, ddq_d, dt):
                q, dq, q_d, dq_d, ddq_d = self._inputs(q, dq, q_d, dq_d, ddq_d, dt)
                dt = float(dt)  # a real number in PERIOD_RANGE (checked by _inputs): the kernel's type
            return self._torque_compiled(kernel, q, dq, q_d, dq_d, ddq_d, dt)
        q, dq, q_d, dq_d, ddq_d = self._inputs(q, dq, q_d, dq_d, ddq_d, dt)
        lam = self._lam
        Kv = self._feedback_gain(q)
        e = q_d - q if self._euclid else self.joint_error(q, q_d)
        de = dq_d - dq
        le = lam * e
        r = le + de
        dq_r = dq_d + le
        ddq_r = lam * de
        ddq_r += ddq_d
        Y_F, sb = self._Y_F, self._sign_buf
        self._Y_F_viscous[:] = dq_d
        np.divide(dq_d, self._width, out=sb)
        np.tanh(sb, out=sb)
        self._Y_F_coulomb[:] = sb
        w, p = self.weights_vector, self._np
        if self._fast:  # shared weights, no subnet torques: the two-call regressor
            Y = dynamics.slotine_li_regressor_unchecked(self.model, self.data, q, dq, dq_r, ddq_r)
            Ys: tuple[np.ndarray, ...] = (Y,)
            tau_model = Ys[0] @ w[:p]
            parts = None
        else:
            parts = dynamics.slotine_li_regressor_parts_unchecked(self.model, self.data, q, dq, dq_r, ddq_r)
            if self._shared:
                Y_M, Y_C, Y_G = parts
                Ys = (Y_M + Y_C + Y_G,)
                tau_model = Ys[0] @ w[:p]
            else:
                Ys = parts
                tau_model = parts[0] @ w[:p] + parts[1] @ w[p:2 * p] + parts[2] @ w[2 * p:3 * p]
        tau_f = Y_F @ w[-2 * self.nv:]
        tau_fb = Kv @ r
        demand = tau_model + tau_f
        demand += tau_fb
        tau_nn = None
        if self._nn:  # the learned residual subnet, parallel to the regressor subnets
            tau_nn = self._nn_forward(q, dq, q_d, dq_d, ddq_d)
            demand += tau_nn
        if not _isfinite(sum(demand.tolist())):
            self._finite_or_raise(demand, (q, "q"), (dq, "dq"), (q_d, "q_d"), (dq_d, "dq_d"),
                                  (ddq_d, "ddq_d"))  # fmt: skip
        tau, sat = self._saturate(demand, dt)
        # the subnet torques with the weights that made tau (before the update)
        subnets = None if parts is None else self._subnet_torques(parts, tau_f, tau_fb)
        if subnets is not None and tau_nn is not None:
            subnets["nn"] = tau_nn
        if self._adapt:
            r_u = np.where(sat, 0.0, r) if self._any_saturated else r
            self._update(Ys, Y_F, r_u, dt)
            if self._nn:
                self._nn_update(r_u, dt)
        self.info = StepInfo(e, de, r, tau, demand, sat, subnets)
        return tau

    def _torque_compiled(self, kernel, q, dq, q_d, dq_d, ddq_d, dt) -> np.ndarray:
        """:meth:`torque` in the compiled ``kernel``: the same law, one call.  The kernel refuses
        non-finite inputs and demands before it updates anything; the checks here then name the
        culprit.  :attr:`info` is built from the kernel's rows (e, ė, r, τ, demand, saturated,
        then the subnet torques) when it is read."""
        out = np.empty(self._kernel_shape)
        flags = kernel.step(q, dq, q_d, dq_d, ddq_d, dt, self.weights_vector, out)
        if flags & fastpath.A_NONFINITE:
            q, dq, q_d, dq_d, ddq_d = self._inputs(q, dq, q_d, dq_d, ddq_d, dt)  # raises for inputs
            self._finite_or_raise(np.full(self.nv, np.nan), (q, "q"), (dq, "dq"), (q_d, "q_d"),
                                  (dq_d, "dq_d"), (ddq_d, "ddq_d"))  # fmt: skip
        return self.record_kernel_step(flags, out, dt)

    @property
    def info(self) -> StepInfo | None:
        """What the last :meth:`torque` call computed (:class:`~control.core.controller.StepInfo`)."""
        out = self._rows
        if out is not None:
            fp = fastpath
            rows = (fp.ROW_INERTIA, fp.ROW_CORIOLIS, fp.ROW_GRAVITY, fp.ROW_FRICTION, fp.ROW_FEEDBACK,
                    fp.ROW_NN)  # in the order of subnet_names
            subnets = ({name: out[i] for name, i in zip(self.subnet_names, rows, strict=False)}
                       if len(out) > fp.ROWS_PLAIN else None)  # fmt: skip
            self._info = StepInfo(out[fp.ROW_E], out[fp.ROW_DE], out[fp.ROW_R], out[fp.ROW_TAU],
                                  out[fp.ROW_DEMAND], out[fp.ROW_SATURATED] != 0.0, subnets)  # fmt: skip
            self._rows = None
        return self._info

    @info.setter
    def info(self, value: StepInfo | None) -> None:
        self._info, self._rows = value, None

    def last_subnet_torques(self) -> np.ndarray | None:
        """The per-part torques [N·m] of the last :meth:`torque` call as one (5, nv) array, rows
        inertia, Coriolis, gravity, friction, feedback (thesis eqs. 61–64 and K_v r) and, with
        ``nn_hidden > 0``, a sixth row: the learned residual subnet's torque; or None
        when not recorded (``record_subnets=False``).  The same numbers as ``info.subnets``,
        without building the dictionary (for loggers)."""
        if not self.options.record_subnets:
            return None
        out = self._rows
        if out is not None:  # the per-part rows follow each other in the order of subnet_names
            return out[fastpath.ROW_INERTIA:fastpath.ROW_INERTIA + len(self.subnet_names)]
        sub = self._info.subnets if self._info is not None else None
        return None if sub is None else np.array([sub[k] for k in self.subnet_names])

    @property
    def subnet_names(self) -> tuple[str, ...]:
        """The rows of :meth:`last_subnet_torques`: :data:`SUBNET_TORQUES`, plus ``"nn"`` with the
        learned residual subnet."""
        return SUBNET_TORQUES_NN if self._nn else SUBNET_TORQUES

    def _update(self, Ys, Y_F, r, dt) -> None:
        """Ŵ ← Ŵ + T Γ (φ rᵀ − κ‖r‖Ŵ), then the box projection (thesis eq. 57, App. B).

        ``Ys``: the regressor of each inertial weight block (one for ``"shared"``, Y_M, Y_C,
        Y_G for ``"subnets"``).  In place, in preallocated vectors: each ``φ rᵀ`` is written
        into its slice of one gradient vector, ``T Γ`` is cached for the period,
        ``‖r‖ = √(r·r)`` (what ``numpy.linalg.norm`` computes)."""
        grad, buf, p, w = self._grad, self._step_buf, self._np, self.weights_vector
        for i, Y in enumerate(Ys):
            np.matmul(Y.T, r, out=grad[i * p:(i + 1) * p])
        np.matmul(Y_F.T, r, out=grad[-2 * self.nv:])
        dt_last, dt_gamma = self._dt_gamma
        if dt != dt_last:
            dt_gamma = float(dt) * self._gamma
            self._dt_gamma = (dt, dt_gamma)
        np.multiply(w, self._kappa * math.sqrt(r.dot(r)), out=buf)
        np.subtract(grad, buf, out=buf)
        buf *= dt_gamma
        w += buf
        if self._project:  # np.clip(w, lo, hi) without its Python-level wrapper
            np.maximum(w, self._lo, out=w)
            np.minimum(w, self._hi, out=w)

    def _subnet_torques(self, parts, tau_f, tau_fb) -> dict[str, np.ndarray]:
        Y_M, Y_C, Y_G = parts
        w, p = self.weights_vector, self._np
        if self._shared:
            wm = wc = wg = w[:p]
        else:
            wm, wc, wg = w[:p], w[p:2 * p], w[2 * p:3 * p]
        return {"inertia": Y_M @ wm, "coriolis": Y_C @ wc, "gravity": Y_G @ wg,
                "friction": tau_f, "feedback": tau_fb}  # fmt: skip

    def lyapunov(self, q: np.ndarray, r: np.ndarray, M: np.ndarray, w_true: np.ndarray) -> float:
        """Thesis eq. (52): ½ rᵀ M r + ½ W̃ᵀ Γ⁻¹ W̃ (for analysis, with the true weights)."""
        wt = np.asarray(w_true, dtype=np.float64) - self.weights_vector
        g = np.where(self._gamma > 0, self._gamma, np.inf)
        return float(0.5 * r @ M @ r + 0.5 * np.sum(wt * wt / g))

