"""The options of :class:`~control.core.adaptive.AdaptiveController` (re-exported there).

:data:`STRUCTURES` (the weight structures), :data:`SUBNETS`, :class:`GainOptions` (what the
thesis' FLN controller shares) and :class:`AdaptiveOptions`, every field documented with its
unit; the law itself is in :mod:`control.core.adaptive`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["FRICTION_INITS", "STRUCTURES", "SUBNETS", "AdaptiveOptions", "GainOptions"]

#: Weight structures of the controller (``structure=``): one parameter vector, or one per subnet.
STRUCTURES = ("shared", "subnets")
#: The regressor subnets of thesis eqs. (61)–(64), in the order of their weights.
SUBNETS = ("inertia", "coriolis", "gravity", "friction")
#: Initial friction weights (``friction_init=``): none, the kinematic model's, the believed model's.
FRICTION_INITS = ("zero", "nominal", "identified")


@dataclass(frozen=True)
class GainOptions:
    """The options :class:`AdaptiveOptions` and the thesis' FLN controller's
    :class:`~control.core.thesis_fln.FLNOptions` share: the gain design, the adaptation and the
    friction weights (all SI).

    Attributes:
        period: nominal control period T [s] for the gain design (the call's dt is used to
            integrate the update).
        bandwidth: ω [rad/s] of the joint error dynamics (Λ, K_v from :func:`design_gains`);
            None: from the period, :func:`control.core.arm_gains.default_bandwidth` (150 rad/s
            at 1 ms, 85 rad/s at 2.5 ms).
        damping_shaping: c ∈ [0, 1) of the damping part of the feedback,
            K_v = k M̂(q) + c·diag(D̂) with D̂ the believed model's viscous coefficients
            (:mod:`control.core.arm_gains`: on a joint whose friction dominates its inertia the
            inertia-shaped feedback alone leaves a slow pole at kλM/D).
        zeta: damping ratio (≥ 1).
        gamma: adaptation gain of the inertial parameters [1/(N·m·rad)·(unit of s)² ...]:
            Γ = gamma·diag(s²).
        gamma_friction: adaptation gain of the friction weights, Γ_F = gamma_friction·diag(s_F²).
        kappa: e-modification coefficient κ (thesis App. B: "typ k=1e-08", the default).  The
            term pulls every weight towards zero, the unidentifiable ones too (e.g. the mass of
            link 1, which turns about a vertical axis), so a large κ makes the estimate drift
            where the torque does not see it; boundedness comes from the projection.
        coulomb_width: w [rad/s] of the smoothed Coulomb sign tanh(q̇_d / w).
        projection: half-width of the weight box in units of the parameter scale (None: off).
        adapt: integrate the update (False: the same controller with frozen weights).
        friction_init: ``"zero"`` (friction unknown), ``"nominal"`` (the kinematic model's own
            damping and Coulomb coefficients) or ``"identified"`` (the believed model's, ``init``'s:
            e.g. an identified parameter file's; ``"nominal"`` when ``init`` is not a model)
            (:data:`FRICTION_INITS`).
        record_subnets: compute the per-subnet torques every step (two more regressor calls
            for the shared structure).
        friction_scale: the least size of a viscous [N·m·s/rad] and a Coulomb [N·m] coefficient,
            scaling Γ_F and the friction box; each joint's size is the larger of this and the
            believed model's coefficient (``friction_scales`` of the controller).
        adaptation_time: τ_a [s]: no weight may adapt faster than this (Γ capped per parameter
            by the inertia it acts on, :func:`control.core.gains.adaptation_gains`); None: ten
            control periods.
    """

    period: float = 1e-3
    bandwidth: float | None = None
    damping_shaping: float = 0.25
    zeta: float = 1.0
    gamma: float = 200.0
    gamma_friction: float = 200.0
    kappa: float = 1e-8
    coulomb_width: float = 0.005
    projection: float | None = 2.0
    adapt: bool = True
    friction_init: Literal["zero", "nominal", "identified"] = "zero"
    record_subnets: bool = True
    friction_scale: tuple[float, float] = (1.0, 1.0)
    adaptation_time: float | None = None


@dataclass(frozen=True)
class AdaptiveOptions(GainOptions):
    """Options of :class:`~control.core.adaptive.AdaptiveController` (all SI): those of
    :class:`GainOptions`, and

    Attributes:
        structure: ``"shared"`` or ``"subnets"`` (see the module docstring).
        shaping: ``"inertia"``: K_v = k M̂(q) (the default); ``"diagonal"``: K_v = k diag(M̂(q)),
            joint by joint — the usual tuning, for comparison (it loses stability at several
            times lower bandwidths on the youBot's coupled wrist, :mod:`control.core.gains`);
            ``"constant"``: K_v = k diag(M̂(q₀)) fixed, tuned once at the first measured
            configuration q₀ (independent-joint PD with constant gains).  The two joint-by-joint
            shapings run on the Python code.
        fast: run the step in the compiled kernel (:mod:`control.core.fastpath`) when it is
            available and implements the model's joints (the same arithmetic; False: the
            Python code, for comparison and debugging).
        nn_hidden: hidden units L of the learned residual subnet (0: off; see the module
            docstring).
        nn_gain_w: F, adaptation gain of the output weights Ŵ [N·m / (kg·m²·rad)]: Ŵ_j
            changes by F·S_j·σ·r_j [N·m/s] (S_j [kg·m²], σ ∈ (0, 1), r_j [rad/s]).
        nn_gain_v: G, adaptation gain of the hidden weights V̂ [1/(N·m·rad)]: V̂ changes by
            G·x̄·(σ′ᵀŴr) [1/s].
        nn_kappa: e-modification coefficient κ_NN, the paper's one κ for both layers (unit-free
            there; here [1/(N·m)] against Ŵ and [N·m] against V̂).
        (The defaults of the ``nn_*`` options are the values tuned for ``frantic`` with ±50 %
        parameter error and the rich friction, README "Learned residual subnet".)
        nn_init_std: standard deviation of the initial hidden weights V̂ (dimensionless: the
            inputs are normalised).
        nn_seed: seed of the initial V̂.
        nn_velocity_scale: velocity normalisation s_v [rad/s] of q̇ and q̇_d (None: the model's
            velocity limits).
        nn_accel_scale: acceleration normalisation [rad/s²] of q̈_d.
        nn_damping_time: T_d [s] of the output scaling S = diag M̂(q_c) + T_d·diag(d) (d the
            model's viscous coefficients [N·m·s/rad]): the joint's impedance over T_d, so that a
            damping-dominated joint (the wrist: d/M₅₅ ≈ 2.6e3 s⁻¹) learns as fast as an
            inertia-dominated one (0: S = diag M̂(q_c)).
        nn_squash: the velocity inputs enter as tanh(q̇ / s_v), tanh(q̇_d / s_v) (bounded,
            one-to-one, finest near rest, where friction changes fastest) instead of q̇ / s_v.
        nn_bound: bound of the NN torque per joint as a fraction of its effort limit (None:
            no projection of Ŵ).
        nn_v_bound: bound of ‖V̂‖_F (None: no projection of V̂).
    """

    structure: Literal["shared", "subnets"] = "shared"
    shaping: Literal["inertia", "diagonal", "constant"] = "inertia"
    fast: bool = True
    nn_hidden: int = 0
    nn_gain_w: float = 5000.0
    nn_gain_v: float = 300.0
    nn_kappa: float = 0.01
    nn_init_std: float = 1.0
    nn_seed: int = 0
    nn_velocity_scale: float | None = 0.05
    nn_accel_scale: float = 3.0
    nn_squash: bool = True
    nn_damping_time: float = 0.01
    nn_bound: float | None = 0.5
    nn_v_bound: float | None = 100.0
