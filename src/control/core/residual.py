"""The learned residual subnet of the adaptive controller (thesis ch. 5, "Future Work").

"A multilayer sigmoid activation network parallel to the established subnets" (``nn_hidden > 0``
of :class:`~control.core.adaptive.AdaptiveController`): a two-layer network

    f̂_NN(x) = Ŵᵀ σ(V̂ᵀ x̄),   x̄ = [1; (x − c) / s],   x = [q, q̇, q_d, q̇_d, q̈_d]     (thesis eq. 46)

with ``L = nn_hidden`` sigmoid hidden units plus a bias unit (σ = [1; 1/(1 + e^−z)]), its torque
added to the regressor subnets' before saturation, tuned on line with the laws of Lewis,
Yeşildirek & Liu (1996, "Multilayer neural-net robot controller with guaranteed tracking
performance", IEEE TNN 7(2): its weight tuning theorem, without the robustifying term)::

    Ŵ̇ = F [σ̂ rᵀ − σ̂′ V̂ᵀ x̄ rᵀ − κ_NN ‖r‖ Ŵ] S,    V̂̇ = G [x̄ (σ̂′ᵀ Ŵ r)ᵀ − κ_NN ‖r‖ V̂]

σ̂′ = ∂σ/∂z = [0; diag(σ(1 − σ))] (the bias row zero), F = nn_gain_w, G = nn_gain_v (scalars),
integrated with the same dt as the other weights, from r with the saturated joints left out.
``S = diag(M̂(q_c)) + T_d diag(d)`` (the controller's inertia at the centre of the joint ranges
plus the model's viscous coefficients times ``T_d = nn_damping_time``: the joint's impedance
over T_d; constant) scales each output column by what it drives, as Γ does for the regressor
weights: with a common F the wrist (M₅₅ ≈ 2e-4 kg·m²) would otherwise learn 10³ times faster
than the shoulder, and with S = diag M̂ alone ten times slower than its friction needs (its
viscous term d/M₅₅ ≈ 2.6e3 s⁻¹ dominates its dynamics).  S is a constant positive diagonal
right factor, so the paper's Lyapunov function with ``½ tr(W̃ᵀ F⁻¹ W̃ S⁻¹)`` gives the same proof
(S = I is the paper's law).  Normalisation: c, s the centre and half-width of the joint ranges for
q and q_d (a continuous joint enters as its angle atan2(sin, cos) ∈ (−π, π], centre 0 and scale π:
its input steps from +1 to −1 where the angle wraps); q̇ and q̇_d as tanh(q̇ / s_v) with
s_v = ``nn_velocity_scale`` = 0.05 rad/s
(``nn_squash``; bounded, one-to-one, finest near rest, where friction changes fastest; without
squashing q̇ / s_v, s_v defaulting to the velocity limits); q̈_d / ``nn_accel_scale`` (3 rad/s², the
excitations' bound).  Initial weights: Ŵ = 0, V̂ ~ N(0, nn_init_std²) seeded (``nn_seed``).
Boundedness: the NN weights carry their own e-modification (κ_NN), which keeps them uniformly
ultimately bounded for ``K_v,min`` large enough (the paper's bounds are
of the form ‖r‖ ends below (κ Z_B²/4 + C₀)/K_v,min, ‖Z̃‖_F below C₃/2 + √(C₃²/4 + C₀/κ)); with
the small ‖r‖ of a well-tuned loop it leaks slowly, so each output column of Ŵ is also projected
onto the ball ‖Ŵ_j‖ ≤ nn_bound·τ_max,j / √(L + 1) (so |f̂_NN,j| ≤ nn_bound·τ_max,j) and V̂ onto
‖V̂‖_F ≤ nn_v_bound: projections onto convex sets that contain the ideal weights do not increase
W̃ᵀW̃ (the proof's condition: the ideal weights lie inside the balls).

:class:`ResidualSubnet` holds this part of the controller (its set-up, input, forward pass and
update); :class:`~control.core.adaptive.AdaptiveController` adds it to the regressor subnets'
torque before saturation, and the compiled kernel runs the same arithmetic.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from control.core.adaptive_options import AdaptiveOptions
from youbot_model import dynamics
from youbot_model.configuration import JointCoordinates, configuration, tangent_limits
from youbot_model.exceptions import OptionError
from youbot_model.validation import as_seed, is_integer, is_real

__all__ = ["ResidualSubnet"]


class ResidualSubnet:
    """The learned residual subnet's state and arithmetic, mixed into the adaptive controller
    (module docstring); ``nn_hidden == 0`` leaves it off (``nn_weights`` None)."""

    # provided by the controller that mixes this in
    options: AdaptiveOptions
    nv: int
    model: pin.Model
    effort_limit: np.ndarray
    _euclid: bool
    _gain_model: pin.Model
    _gain_data: Any

    def _nn_setup(self) -> None:
        """Options, normalisation, output scaling and initial weights of the learned residual
        subnet (module docstring); ``self._nn`` is False when ``nn_hidden == 0``."""
        opt, n, L = self.options, self.nv, self.options.nn_hidden
        if not (is_integer(L) and L >= 0):
            raise OptionError(f"nn_hidden: expected an integer >= 0 (hidden units; 0: off), got {L!r}")
        as_seed(opt.nn_seed, "nn_seed")
        for name in ("nn_gain_w", "nn_gain_v", "nn_kappa", "nn_init_std", "nn_damping_time"):
            v = getattr(opt, name)
            if not (is_real(v) and v >= 0):
                raise OptionError(f"{name}: expected a finite number >= 0, got {v!r}")
        if not (is_real(opt.nn_accel_scale) and opt.nn_accel_scale > 0):
            raise OptionError(f"nn_accel_scale: expected a positive acceleration [rad/s²], "
                              f"got {opt.nn_accel_scale!r}")
        for name in ("nn_velocity_scale", "nn_bound", "nn_v_bound"):
            v = getattr(opt, name)
            if v is not None and not (is_real(v) and v > 0):
                raise OptionError(f"{name}: expected a positive number or None, got {v!r}")
        if not isinstance(opt.nn_squash, (bool, np.bool_)):
            raise OptionError(f"nn_squash: expected True or False, got {opt.nn_squash!r}")
        self._nn, self._nn_squash = L > 0, bool(opt.nn_squash)
        if not self._nn:
            self.nn_W = self.nn_V = None
            return
        m, self._nn_angles = self.model, None if self._euclid else JointCoordinates(self.model)
        lo, hi = tangent_limits(m)  # (nv,) [rad, m]: ±inf on continuous joints (centre 0, scale π)
        finite = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
        q_c = 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0))  # (no inf − inf)
        q_s = np.where(finite, 0.5 * (hi - lo), math.pi)  # unlimited joints: ±π
        if opt.nn_velocity_scale is not None:
            v_s = np.full(n, float(opt.nn_velocity_scale))
        else:
            vl = np.asarray(m.velocityLimit, dtype=np.float64)
            v_s = np.where(np.isfinite(vl) & (vl > 0), vl, 1.0)
        a_s, z = np.full(n, float(opt.nn_accel_scale)), np.zeros(n)
        #: centre and scale of x = [q, q̇, q_d, q̇_d, q̈_d] [rad, rad/s, rad, rad/s, rad/s²]
        self.nn_center = np.concatenate([q_c, z, q_c, z, z])
        self.nn_scale = np.concatenate([q_s, v_s, q_s, v_s, a_s])
        self._nn_inv_scale = 1.0 / self.nn_scale
        M_c = dynamics.symmetrised(pin.crba(self._gain_model, self._gain_data, configuration(
            m, np.clip(q_c, lo, hi) if finite.all() else q_c)))
        #: S = diag M̂(q_c) + T_d·diag(d) [kg·m²] (T_d = nn_damping_time [s], d the model's viscous
        #: coefficients [N·m·s/rad]), the output scaling of the Ŵ law (module docstring)
        damping = np.asarray(self._gain_model.damping, dtype=np.float64)
        self.nn_output_scale = np.diag(M_c) + opt.nn_damping_time * damping
        ni, rng = 5 * n, np.random.default_rng(opt.nn_seed)
        self._nn_V0 = np.ascontiguousarray(opt.nn_init_std * rng.standard_normal((ni + 1, L)))
        self._nn_W0 = np.zeros((L + 1, n))
        #: Ŵ, V̂ (None when nn_hidden == 0): updated in place only (the compiled kernel holds them)
        self.nn_W, self.nn_V = self._nn_W, self._nn_V = self._nn_W0.copy(), self._nn_V0.copy()
        self._nn_w_bound = (None if opt.nn_bound is None
                            else opt.nn_bound * self.effort_limit / math.sqrt(L + 1))  # fmt: skip
        self._nn_xb = np.ones(ni + 1)  # x̄: entry 0 the bias, the rest written by every step
        self._nn_sig = np.ones(L + 1)  # σ: entry 0 the bias unit, the rest written by every step

    @property
    def nn_weights(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Copies of the learned residual subnet's weights (Ŵ (L+1, nv) [N·m], V̂ (5nv+1, L)),
        row 0 of each the bias; None when ``nn_hidden == 0``."""
        if not self._nn:
            return None
        return self._nn_W.copy(), self._nn_V.copy()

    def nn_input(self, q, dq, q_d, dq_d, ddq_d) -> np.ndarray:
        """x̄ = [1; (x − c)/s] for x = [q, q̇, q_d, q̇_d, q̈_d] (thesis eq. 46), a fresh array."""
        return self._fill_nn_input(q, dq, q_d, dq_d, ddq_d).copy()

    def _fill_nn_input(self, q, dq, q_d, dq_d, ddq_d) -> np.ndarray:
        """x̄ written into its buffer (returned): the normalised input, velocities squashed."""
        xb, n = self._nn_xb, self.nv
        if self._nn_angles is not None:  # continuous joints: their angles atan2(sin, cos), not (cos, sin)
            q, q_d = self._nn_angles.angles(q), self._nn_angles.angles(q_d)
        for k, v in enumerate((q, dq, q_d, dq_d, ddq_d)):
            xb[1 + k * n:1 + (k + 1) * n] = v
        xb[1:] -= self.nn_center
        xb[1:] *= self._nn_inv_scale
        if self._nn_squash:
            np.tanh(xb[1 + n:1 + 2 * n], out=xb[1 + n:1 + 2 * n])
            np.tanh(xb[1 + 3 * n:1 + 4 * n], out=xb[1 + 3 * n:1 + 4 * n])
        return xb

    def _nn_forward(self, q, dq, q_d, dq_d, ddq_d) -> np.ndarray:
        """f̂_NN = Ŵᵀσ(V̂ᵀx̄) [N·m]; leaves x̄, σ and z = V̂ᵀx̄ in the buffers for the update."""
        xb, sig = self._fill_nn_input(q, dq, q_d, dq_d, ddq_d), self._nn_sig
        z = xb @ self._nn_V
        self._nn_z = z
        sig[1:] = 1.0 / (1.0 + np.exp(-z))
        return sig @ self._nn_W

    def _nn_update(self, r: np.ndarray, dt: float) -> None:
        """One Euler step of the Lewis–Yeşildirek–Liu laws (module docstring), both layers from
        the weights before the step, then the ball projections."""
        opt = self.options
        W, V, xb, sig, z = self._nn_W, self._nn_V, self._nn_xb, self._nn_sig, self._nn_z
        s = sig[1:]
        sp = s * (1.0 - s)  # σ′ on the hidden units (the bias unit's row is zero)
        nr = math.sqrt(r.dot(r))
        a = sig.copy()
        a[1:] -= sp * z  # σ̂ − σ̂′ V̂ᵀ x̄
        dW = np.outer(a, r)
        dW -= opt.nn_kappa * nr * W
        dW *= (dt * opt.nn_gain_w) * self.nn_output_scale
        dV = np.outer(xb, sp * (W[1:] @ r))
        dV -= opt.nn_kappa * nr * V
        dV *= dt * opt.nn_gain_v
        W += dW
        V += dV
        if self._nn_w_bound is not None:
            norms = np.sqrt(np.einsum("ij,ij->j", W, W))
            over = norms > self._nn_w_bound
            if over.any():
                W[:, over] *= self._nn_w_bound[over] / norms[over]
        if opt.nn_v_bound is not None:
            nv = math.sqrt(np.einsum("ij,ij->", V, V))
            if nv > opt.nn_v_bound:
                V *= opt.nn_v_bound / nv

