"""The thesis' own adaptive controller: a functional-link network of four subnets.

Per control period (thesis eqs. (43), (49), (57), (61)–(64), Figure 2-2, Appendix B)::

    e = q_d − q,  ė = q̇_d − q̇,  r = Λe + ė                                   (eq. 43)
    v = q̈_d + Λė,  w = q̇_d + Λe
    τ = Ŵ_Mᵀφ_M(θ, v) + Ŵ_Cᵀφ_C(θ, θ̇, w) + Ŵ_Gᵀφ_G(θ) + Ŵ_Fᵀφ_F(u) + K_v r     (eqs. 49, 61–64)
    Ŵ_s ← Ŵ_s + T F_s ⊙ (φ_s rᵀ − κ ‖r‖ Ŵ_s)                                  (eq. 57 + App. B)

The basis sets φ_s are the independent functions of the arm's own Lagrangian dynamics
(:mod:`.expansion`, :mod:`.bases`); the initial weights are the believed model's coefficients, so
``Ŵ_sᵀφ_s`` is the believed M(θ)v, C(θ, θ̇)w, G(θ) and friction exactly.

.. math::

    \\hat W_{s,k+1} = \\hat W_{s,k} + T\\, F_s \\odot \\big(\\phi_s(x_k)\\, r_k^T
        - \\kappa \\lVert r_k\\rVert \\hat W_{s,k}\\big)

Signs: eq. (57) writes the weight *error* ``W̃ = W − Ŵ`` (eq. 51), ``dW̃/dt = −F φ rᵀ``, so the
estimate moves by ``+F φ rᵀ``; Appendix B's listing (``W = W + delta_t/2*s*(r*phiᵀ − k*‖r‖*W)``,
its W is Ŵᵀ) adds the e-modification ``−κ‖r‖Ŵ`` (κ = 1e-8 there and here) inside the gain.  The
listing integrates with ``delta_t/2``: here the step is explicit Euler with the call's period
``T``, the factor ½ being part of the gain ``F`` (and the listing's ``Wg`` line, which multiplies
``phi_c``, is read as ``phi_g``).  ``F_s`` is one gain per weight (:mod:`.gains`: eq. (57) column
by column, sized like the regressor law's Γ); the weights stay in a box of ``projection`` weight
sizes around the initial ones, as the regressor law's do.

Feedback, saturation and the friction input are those of
:class:`~control.core.adaptive.AdaptiveController`: ``Λ = λI``, ``K_v = k M̂(q) + c D̂`` on the
believed model (:mod:`control.core.arm_gains`, bandwidth from the period), torques clipped at
the effort limits and the update skipping the saturated joints; the friction subnet sees the
desired velocity ``u = q̇_d`` by default (a feed-forward; ``friction_velocity="measured"``: the
thesis' ``F(θ̇)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin

from control.core.adaptive_options import GainOptions
from control.core.arm_gains import default_bandwidth
from control.core.controller import StepInfo, TorqueController
from control.core.gains import GainDesign, design_gains, parameter_scales
from control.core.thesis_fln.bases import SUBNET_NAMES, Bases
from control.core.thesis_fln.cache import load_expansion
from control.core.thesis_fln.gains import FLNGains, fln_adaptation_gains
from youbot_model import dynamics, poe
from youbot_model.compare import believed_parameters
from youbot_model.exceptions import OptionError, UnknownNameError
from youbot_model.validation import is_real

__all__ = ["FLNOptions", "ThesisFLNController"]

_isfinite = math.isfinite


@dataclass(frozen=True)
class FLNOptions(GainOptions):
    """Options of :class:`ThesisFLNController` (SI): those of
    :class:`~control.core.adaptive_options.GainOptions` (here ``gamma`` is the γ of the inertia,
    Coriolis and gravity weights, F = γ s², capped; ``adapt`` integrates eq. (57)), and

    Attributes:
        friction_velocity: ``"desired"`` (u = q̇_d, default) or ``"measured"`` (u = q̇).
        cache_dir: folder of the expansion cache (None: :func:`~.cache.cache_directory`).
    """

    friction_velocity: Literal["desired", "measured"] = "desired"
    cache_dir: str | Path | None = None


class ThesisFLNController(TorqueController):
    """The functional-link network controller of the thesis (module docstring).

    Args:
        model: the robot's Pinocchio model or ``RobotWrapper``: a serial chain of 1-dof revolute
            or prismatic joints (:func:`youbot_model.poe.extract`); its kinematics define the bases.
        init: the belief the weights start from: ``"nominal"`` (``model``'s parameters), another
            ``pinocchio.Model`` / ``RobotWrapper`` of the same robot (e.g. perturbed), or an
            inertial parameter vector (10 per body, Pinocchio's order).
        effort_limit: torque limits [N·m] (default the model's).
        **options: fields of :class:`FLNOptions`.

    Attributes:
        bases: the :class:`~control.core.thesis_fln.bases.Bases`; ``bases.counts`` the sizes.
        adaptation: the :class:`~control.core.thesis_fln.gains.FLNGains`.
        from_cache: whether the expansion was read from the cache.
    """

    def __init__(self, model: object, init: object = "nominal", effort_limit: object = None,
                 **options: object):  # fmt: skip
        super().__init__(model, effort_limit)
        m: pin.Model = self.model
        names = {f.name for f in fields(FLNOptions)}
        unknown = set(options) - names
        if unknown:
            raise UnknownNameError("option", sorted(unknown)[0], sorted(names))
        self.options = opt = FLNOptions(**options)  # type: ignore[arg-type]
        self._check_options(opt)
        gm, pi0 = believed_parameters(m, init, names=("nominal",))
        self._gain_model, self._gain_data = gm, gm.createData()
        pm = poe.extract(m, tool_frame=m.frames[m.nframes - 1].name)
        expansion, self.from_cache = load_expansion(pm, opt.cache_dir)
        self.bases = bases = Bases(expansion, np.asarray(pm.q_ref, dtype=np.float64))
        w = default_bandwidth(opt.period) if opt.bandwidth is None else opt.bandwidth
        self.gains: GainDesign = design_gains(w, opt.zeta, opt.period, model=m)
        self._lam, self._kv = float(self.gains.lam), float(self.gains.kv)
        #: (nv,) the damping part c·D̂ [N·m·s/rad] of K_v
        self.damping_gain = opt.damping_shaping * np.maximum(np.asarray(gm.damping, dtype=np.float64), 0.0)
        n = self.nv
        if opt.friction_init in ("nominal", "identified"):
            known = m if opt.friction_init == "nominal" else gm  # the believed model's for "identified"
            d0, f0 = np.asarray(known.damping, dtype=np.float64), np.asarray(known.friction, dtype=np.float64)
        else:
            d0, f0 = np.zeros(n), np.zeros(n)
        floor = np.repeat(np.asarray(opt.friction_scale, dtype=np.float64), n)
        s_f = np.maximum(np.abs(np.concatenate([gm.damping, gm.friction])), floor)
        W0 = bases.weights(pi0, d0, f0)
        scales = bases.weight_scales(parameter_scales(dynamics.parameter_vector(gm)), s_f)
        tau_a = 10.0 * opt.period if opt.adaptation_time is None else opt.adaptation_time
        if not (is_real(tau_a) and tau_a > 0):
            raise OptionError(f"adaptation_time: expected a time > 0 [s] or None, got {tau_a!r}")
        self.adaptation: FLNGains = fln_adaptation_gains(bases, gm, scales, opt.gamma, opt.gamma_friction,
                                                         self._kv, self.damping_gain, tau_a)  # fmt: skip
        self._shapes = [W0[s].shape for s in SUBNET_NAMES]
        flat = lambda d: np.concatenate([d[s].reshape(-1) for s in SUBNET_NAMES])  # noqa: E731
        self._w0 = flat(W0)
        self._gamma = flat(self.adaptation.gains)
        s_all = flat(scales)  # 0: a structural zero (F = 0, the box pins it too)
        half = np.zeros_like(s_all)
        half[s_all > 0] = np.inf if opt.projection is None else s_all[s_all > 0] * opt.projection
        self._lo, self._hi = self._w0 - half, self._w0 + half
        self.weights_vector = self._w0.copy()
        self._views()
        # the update touches only the weights with F > 0 (the structural zeros stay put)
        self._act = np.flatnonzero(self._gamma > 0)
        offsets = np.cumsum([0] + [s[0] for s in self._shapes])  # rows of φ_all = concat(φ_s)
        sizes = [s[0] * s[1] for s in self._shapes]
        sub = np.searchsorted(np.cumsum(sizes), self._act, side="right")
        local = self._act - np.concatenate([[0], np.cumsum(sizes)])[sub]
        self._act_row = offsets[sub] + local // n
        self._act_col = local % n
        self._act_lo, self._act_hi = self._lo[self._act], self._hi[self._act]
        self._project = opt.projection is not None
        self._dt_gamma: tuple[float, np.ndarray] = (math.nan, self._gamma[self._act])
        q0 = pin.integrate(gm, pin.neutral(gm), 0.3 * np.sin(np.arange(1.0, n + 1.0)))
        M0 = pin.crba(gm, self._gain_data, q0)
        self._crba_full = bool(np.array_equal(M0, M0.T))
        self._width = float(opt.coulomb_width)
        self._measured_friction = opt.friction_velocity == "measured"

    # ---------------------------------------------------------------- set-up
    @staticmethod
    def _check_options(opt: FLNOptions) -> None:
        for name in ("gamma", "gamma_friction", "kappa"):
            v = getattr(opt, name)
            if not (is_real(v) and v >= 0):
                raise OptionError(f"{name}: expected a finite number >= 0, got {v!r}")
        if not (is_real(opt.coulomb_width) and opt.coulomb_width > 0):
            raise OptionError(f"coulomb_width: expected a positive width [rad/s], got {opt.coulomb_width!r}")
        if not (is_real(opt.damping_shaping) and 0.0 <= opt.damping_shaping < 1.0):
            raise OptionError(f"damping_shaping: expected a number in [0, 1), got {opt.damping_shaping!r}")
        if opt.projection is not None and not (is_real(opt.projection) and opt.projection > 0):
            raise OptionError(f"projection: expected a number > 0 or None, got {opt.projection!r}")
        if opt.friction_init not in ("zero", "nominal", "identified"):
            raise UnknownNameError("friction_init", opt.friction_init, ("zero", "nominal", "identified"))
        if opt.friction_velocity not in ("desired", "measured"):
            raise UnknownNameError("friction_velocity", opt.friction_velocity, ("desired", "measured"))

    def _views(self) -> None:
        """``self.W[subnet]``: (n_basis, n) views into :attr:`weights_vector` (updated in place)."""
        out, start = {}, 0
        for name, shape in zip(SUBNET_NAMES, self._shapes, strict=True):
            size = shape[0] * shape[1]
            out[name] = self.weights_vector[start:start + size].reshape(shape)
            start += size
        self.W = out

    @property
    def initial_weights(self) -> np.ndarray:
        """The weights :meth:`reset` restores (the belief's), over :attr:`weights_vector` (a copy)."""
        return self._w0.copy()

    @property
    def gamma_vector(self) -> np.ndarray:
        """F of eq. (57) per weight, over :attr:`weights_vector` (a copy)."""
        return self._gamma.copy()

    @property
    def weight_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box ``(lo, hi)`` of the weights over :attr:`weights_vector` (copies)."""
        return self._lo.copy(), self._hi.copy()

    @property
    def n_weights(self) -> dict[str, int]:
        """Weights per subnet (n_basis × n)."""
        return {name: int(np.prod(s)) for name, s in zip(SUBNET_NAMES, self._shapes, strict=True)}

    def reset(self) -> None:
        """Restore the initial weights and forget the last step."""
        super().reset()
        self.weights_vector[:] = self._w0

    def feedback_matrices(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """(λ [1/s], K_v(q) = k M̂(q) + diag(c D̂) [N·m·s/rad]) at configuration ``q``."""
        M = pin.crba(self._gain_model, self._gain_data, np.asarray(q, dtype=np.float64))
        if not self._crba_full:
            M = dynamics.symmetrised(M)
        else:
            M = M.copy()
        Kv = self._kv * M
        Kv.flat[:: self.nv + 1] += self.damping_gain
        return self._lam, Kv

    # ---------------------------------------------------------------- the law
    def torque(self, q, dq, q_d, dq_d, ddq_d, dt) -> np.ndarray:
        """One control step (module docstring): the torque [N·m] for the measured ``q`` [rad],
        ``dq`` [rad/s], the desired ``q_d``, ``dq_d``, ``ddq_d`` and the period ``dt`` [s]."""
        q, dq, q_d, dq_d, ddq_d = self._inputs(q, dq, q_d, dq_d, ddq_d, dt)
        dt = float(dt)
        lam = self._lam
        _, Kv = self.feedback_matrices(q)
        e = q_d - q if self._euclid else self.joint_error(q, q_d)
        de = dq_d - dq
        r = lam * e + de
        w = dq_d + lam * e
        v = ddq_d + lam * de
        u = dq if self._measured_friction else dq_d
        phis = self.bases.phi(q, dq, v, w, u, self._width)
        W = self.W
        parts = [phi @ W[name] for name, phi in zip(SUBNET_NAMES, phis, strict=True)]
        tau_fb = Kv @ r
        demand = parts[0] + parts[1] + parts[2] + parts[3] + tau_fb
        if not _isfinite(sum(demand.tolist())):
            self._finite_or_raise(demand, (q, "q"), (dq, "dq"), (q_d, "q_d"), (dq_d, "dq_d"),
                                  (ddq_d, "ddq_d"))  # fmt: skip
        tau, sat = self._saturate(demand, dt)
        subnets = None
        if self.options.record_subnets:
            subnets = {name: p for name, p in zip(SUBNET_NAMES, parts, strict=True)}
            subnets["feedback"] = tau_fb
        if self.options.adapt:
            r_u = np.where(sat, 0.0, r) if self._any_saturated else r
            self._update(phis, r_u, dt)
        self.info = StepInfo(e, de, r, tau, demand, sat, subnets)
        return tau

    def _update(self, phis, r, dt: float) -> None:
        """Ŵ_s ← Ŵ_s + T F_s ⊙ (φ_s rᵀ − κ‖r‖Ŵ_s), then the box (thesis eq. (57), App. B), on the
        weights with F > 0 (``φ rᵀ`` gathered at their (basis, joint) pairs)."""
        dt_last, dt_gamma = self._dt_gamma
        if dt != dt_last:
            dt_gamma = dt * self._gamma[self._act]
            self._dt_gamma = (dt, dt_gamma)
        phi = np.concatenate(phis)
        act = self._act
        w = self.weights_vector[act]
        step = phi[self._act_row] * r[self._act_col]
        step -= (self.options.kappa * math.sqrt(float(r @ r))) * w
        step *= dt_gamma
        w += step
        if self._project:
            np.maximum(w, self._act_lo, out=w)
            np.minimum(w, self._act_hi, out=w)
        self.weights_vector[act] = w
