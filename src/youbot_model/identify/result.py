"""What an identification found: :class:`IdentificationResult`, its :class:`Evaluation` on a log
and the :class:`Consistency` test of its WLS estimate; the labels of the parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from youbot_model import dynamics
from youbot_model.exceptions import LogError, OptionError, ParameterError
from youbot_model.identify.friction import (
    FrictionModel,
    StickBand,
    friction_columns,
    friction_model,
    friction_torque,
    stick_band,
)
from youbot_model.identify.preprocessing import FilterSettings, make_lowpass, prepare, regressors
from youbot_model.identify.recording import Recording, load_recording
from youbot_model.identify.wls import masked_rms

if TYPE_CHECKING:
    from youbot_model.identify.selection import Candidate

__all__ = [
    "CONSISTENCY_LEVEL",
    "PARAMETER_NAMES",
    "PARAMETER_UNITS",
    "Consistency",
    "Evaluation",
    "IdentificationResult",
    "base_parameter_labels",
    "body_labels",
]

#: Level of the χ² test of the WLS estimate's physical consistency.
CONSISTENCY_LEVEL = 0.999
#: Names of the 10 inertial parameters of a body, in Pinocchio's order, and their units.
PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
PARAMETER_UNITS = ("kg", "kg*m", "kg*m", "kg*m", *(["kg*m^2"] * 6))


class Evaluation(NamedTuple):
    """Torques predicted by an identified model along a log, against the measured ones.

    Attributes:
        t: times (N,) [s] (the log's, trimmed).
        tau_measured: measured torques (N, n) [N·m] (unfiltered).
        tau_predicted: predicted torques (N, n) [N·m] at the filtered states.
        rms: per-joint RMS of ``tau_measured − tau_predicted`` (n,) [N·m]; with a perfect
            model, the noise's standard deviation (the noise floor).
        rms_filtered: the same against the filtered torques (n,) [N·m] (the in-band error).
        noise_std: the log's torque-noise standard deviation (n,) [N·m] if known, else None.
        model: ``"base"`` (WLS base parameters + friction) or ``"physical"``.
        moving: (N, n) each joint's samples outside its stick band (widened,
            :func:`~youbot_model.identify.friction.stick_band`, at the identification's stick
            velocities): the samples whose torque a law of the velocity can predict.
        rms_moving: the per-joint RMS over each joint's ``moving`` samples (n,) [N·m] (NaN for
            a joint stuck throughout); a stiction-aware model's :attr:`rms` is this one.
        stuck_fraction: the fraction of each joint's samples stuck (n,).
        in_static_band: per joint, the fraction of its stuck samples whose friction torque
            (measured minus the rigid-body and viscous torques) lies within the identified static
            band ``±f_s`` widened by three noise standard deviations (n,) (NaN: never stuck).
    """

    t: np.ndarray
    tau_measured: np.ndarray
    tau_predicted: np.ndarray
    rms: np.ndarray
    rms_filtered: np.ndarray
    noise_std: np.ndarray | None
    model: str
    moving: np.ndarray | None = None
    rms_moving: np.ndarray | None = None
    stuck_fraction: np.ndarray | None = None
    in_static_band: np.ndarray | None = None

    @property
    def ratio(self) -> np.ndarray | None:
        """``rms / noise_std`` per joint (None when the noise is not known)."""
        if self.noise_std is None:
            return None
        return self.rms / np.where(self.noise_std > 0, self.noise_std, np.nan)


class Consistency(NamedTuple):
    """The χ² test of the WLS estimate's physical consistency (:mod:`youbot_model.identify.physical`).

    Attributes:
        distance2: ``d²``, the squared Mahalanobis distance from the WLS estimate (base
            parameters and friction) to the physical fit.
        threshold: the χ²(p) quantile at :data:`CONSISTENCY_LEVEL`.
        dof: p, the number of WLS parameters.
        worst: label of the WLS parameter the physical fit moved most (``arm_link_4.Izz (+2)``,
            ``arm_joint_3.f``), and ``worst_z`` that move in standard errors.
        body: when the test fails, the body (link) that makes the estimate inconsistent: the
            one whose release (its 10 parameters free, the other bodies kept physical) brings
            ``d²`` lowest; None when the test passes.
        body_distance2: ``d²`` with that body released (≤ ``threshold``: that body alone
            explains the inconsistency).
    """

    distance2: float
    threshold: float
    dof: int
    worst: str
    worst_z: float
    body: str | None = None
    body_distance2: float | None = None

    @property
    def consistent(self) -> bool:
        """True when ``d²`` is within the threshold."""
        return bool(self.distance2 <= self.threshold)


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """What :func:`~youbot_model.identify.fit.identify` found.  Torques in N·m; units of π:
    :data:`PARAMETER_UNITS`.

    Attributes:
        model: the kinematic model identified (its nominal inertias are the prior and start).
        base: the base-parameter structure (``π_b = base.regroup @ π``).
        base_values: WLS base parameters π_b (rank,) [units of their independent columns].
        base_stderr: their standard errors (rank,) (the formula of :mod:`~youbot_model.identify.wls`).
        friction: WLS friction coefficients (terms n,): ``[d; f]`` [N·m·s/rad, N·m], then the
            blocks of :attr:`friction_model` [N·m] (unconstrained: may be negative).
        friction_stderr: their standard errors (2n,).
        sigma: per-joint noise level of the weighted fit (n,) [N·m], on the filtered torques
            (the last weights were ``1/sigma``).
        residual_rms: per-joint RMS residual of the WLS fit on the filtered torques (n,) [N·m].
        physical: the physically consistent parameters π (10 nb,): every body has m > 0 and an
            inertia I ≻ 0 within the triangle inequality (and so has ``physical − known``, the
            identified part); joint frames, about the joint origins.
        physical_friction: its friction coefficients (terms n,): ``[d; f]`` then the blocks of
            :attr:`friction_model` (``f_s − f``, ``δ``); ``d, f, f_s − f ≥ 0`` and ``f ± δ ≥ 0``.
        physical_residual_rms: per-joint RMS residual of the physical fit, filtered torques (n,).
        physical_status: the optimiser's message and its number of evaluations.
        consistency: :class:`Consistency` of the WLS estimate.
        condition: condition number of the weighted, column-scaled regressor ``[Y_b, Y_F]``.
        settings: the signal processing used (:meth:`predict` applies the same to other logs).
        n_samples: samples per joint in the fit.
        recording: the identification log (:attr:`training` evaluates the model on it).
        known: the known parts (10 nb,) held fixed in the physical fit (the gripper's share of
            body 5, :func:`~youbot_model.identify.params_io.gripper_parameters`; zeros when every body
            was identified whole).
        friction_model: the friction model fitted (:mod:`~youbot_model.identify.friction`);
            :attr:`friction` and :attr:`physical_friction` hold its coefficient blocks
            (``friction_model.coefficient_names``: ``d``, ``f``, then ``f_s − f`` and ``δ``).
        stribeck_velocity: its Stribeck velocities (n,) [rad/s] (a Stribeck law), else None.
        stick: the training log's stick band.
        static_friction: the static friction level ``f_s`` per joint (n,) [N·m]
            (:func:`~youbot_model.identify.friction.static_band`).
        candidates: every friction model fitted, with its selection score
            (:mod:`~youbot_model.identify.selection`).
        selected_on: ``"held-out"``, ``"cross-validation"``, ``"given"`` (a single model asked
            for) or ``"too short"`` (``"auto"`` on a log too short to cross-validate: ``coulomb``).
    """

    model: pin.Model = field(repr=False)
    base: dynamics.BaseParameters = field(repr=False)
    base_values: np.ndarray
    base_stderr: np.ndarray
    friction: np.ndarray
    friction_stderr: np.ndarray
    sigma: np.ndarray
    residual_rms: np.ndarray
    physical: np.ndarray
    physical_friction: np.ndarray
    physical_residual_rms: np.ndarray
    physical_status: str
    consistency: Consistency
    condition: float
    settings: FilterSettings
    n_samples: int
    recording: Recording = field(repr=False)
    known: np.ndarray = field(repr=False)
    friction_model: FrictionModel = field(default_factory=lambda: friction_model("coulomb"))
    stribeck_velocity: np.ndarray | None = None
    stick: StickBand | None = field(default=None, repr=False)
    static_friction: np.ndarray | None = None
    candidates: tuple[Candidate, ...] = field(default=(), repr=False)
    selected_on: str = "given"

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.model.nv

    @property
    def source(self) -> str:
        """Where the identification log came from."""
        return self.recording.source

    @property
    def labels(self) -> list[str]:
        """Labels of the base parameters (:func:`base_parameter_labels`)."""
        return base_parameter_labels(self.model, self.base)

    @property
    def physical_base_values(self) -> np.ndarray:
        """The base parameters of the physical model, ``regroup @ physical`` (rank,)."""
        return self.base.regroup @ self.physical

    @cached_property
    def training(self) -> Evaluation:
        """:meth:`predict` of the physical model on the identification log itself."""
        return self.predict(self.recording)

    @property
    def asymmetry(self) -> np.ndarray:
        """The physical Coulomb asymmetry ``δ`` per joint (n,) [N·m] (zeros for a symmetric law)."""
        n = self.n
        if not self.friction_model.asymmetric:
            return np.zeros(n)
        return self.physical_friction[(self.friction_model.terms - 1) * n :].copy()

    def physical_model(self) -> pin.Model:
        """A copy of :attr:`model` with the physical inertias, ``damping`` = d, ``friction`` = f."""
        m = dynamics.set_parameter_vector(self.model, self.physical, physical=True)
        n = self.n
        m.damping = self.physical_friction[:n].copy()
        m.friction = self.physical_friction[n : 2 * n].copy()
        return m

    def predict(self, log: object, which: str = "physical") -> Evaluation:
        """Torques predicted along another log (its states filtered like the identification's).

        Args:
            log: anything :func:`~youbot_model.identify.recording.load_recording` reads (the same
                joints).
            which: ``"physical"`` (the physically consistent model) or ``"base"`` (the WLS base
                parameters and friction).

        Returns:
            :class:`Evaluation` against the log's measured (unfiltered) torques; the Coulomb
            term uses ``tanh(q̇/w)`` of the filtered velocity (its low-passed version for
            ``rms_filtered``).
        """
        if which not in ("physical", "base"):
            raise OptionError(f"which: expected 'physical' or 'base', got {which!r}")
        rec = load_recording(log)
        if rec.n != self.n:
            raise LogError(f"expected {self.n} joints, got {rec.n}", rec.source, "q")
        s = prepare(rec, self.settings)
        Y, _ = regressors(self.model, s, 1, self.settings.coulomb_width, filtered=False)
        n, fm, w = self.n, self.friction_model, self.settings.coulomb_width
        if which == "physical":
            phi = self.physical_friction
            rigid = (Y @ self.physical).reshape(-1, n)
        else:
            phi = self.friction
            rigid = (dynamics.base_regressor(Y, self.base) @ self.base_values).reshape(-1, n)
        tau = rigid + friction_torque(fm, phi, s.dq, w, self.stribeck_velocity)
        lowpass = make_lowpass(self.settings, s.period, s.dq_untrimmed.shape[0])
        cols = friction_columns(fm, s.dq_untrimmed, w, self.stribeck_velocity, lowpass, 1, s.trimmed)
        tau_f = rigid + (cols @ phi).reshape(-1, n)
        band = stick_band(s.dq_measured, s.dq, s.period, self.settings.cutoff,
                          None if self.stick is None else self.stick.velocity)  # fmt: skip
        moving = ~band.excluded
        none = moving.sum(axis=0) == 0  # a joint stuck throughout: no RMS (NaN)
        err, err_f = s.tau_raw - tau, s.tau - tau_f
        rms_all = np.sqrt(np.mean(err**2, axis=0))
        rms_moving = np.where(none, np.nan, masked_rms(err, moving))
        rms_f = (np.where(none, np.nan, masked_rms(err_f, moving)) if fm.stick
                 else np.sqrt(np.mean(err_f**2, axis=0)))  # fmt: skip
        rms = rms_moving if fm.stick else rms_all
        inside = self._in_static_band(s.tau - rigid - phi[:n] * s.dq, band, rec.noise_std)
        return Evaluation(s.t, s.tau_raw, tau, rms, rms_f, rec.noise_std, which, moving, rms_moving,
                          band.stuck_fraction, inside)

    def _in_static_band(self, r: np.ndarray, band: StickBand, noise: np.ndarray | None) -> np.ndarray:
        """Per joint, the fraction of stuck samples with ``|r| ≤ f_s + 3σ`` (NaN: none stuck)."""
        f_s = self.static_friction
        if f_s is None:
            f_s = self.physical_friction[self.n : 2 * self.n]
        sig = np.zeros(self.n) if noise is None else noise
        out = np.full(self.n, np.nan)
        for j in range(self.n):
            k = band.stuck[:, j]
            if np.any(k):
                out[j] = float(np.mean(np.abs(r[k, j]) <= f_s[j] + 3.0 * sig[j]))
        return out

    def rms_on(self, log: object, which: str = "physical") -> np.ndarray:
        """Per-joint torque-prediction RMS (n,) [N·m] on another log (:meth:`predict`)."""
        return self.predict(log, which).rms

    def check_physical(self) -> None:
        """Refuse a WLS estimate that is not physically consistent (the χ² test).

        Raises:
            ParameterError: naming the body that makes it inconsistent (``consistency.body``).
        """
        c = self.consistency
        if c.consistent:
            return
        alone = c.body_distance2 is not None and c.body_distance2 <= c.threshold
        verdict = "consistent" if alone else "the lowest of all bodies"
        raise ParameterError(
            f"the WLS estimate is not physically consistent: the nearest physical model is at d² = "
            f"{c.distance2:.4g} > {c.threshold:.4g} (χ²({c.dof}) at {CONSISTENCY_LEVEL:.1%}); with this "
            f"body's parameters unconstrained d² = {c.body_distance2:.4g} ({verdict}); largest move: "
            f"{c.worst}, {c.worst_z:+.3g} standard errors",
            self.source, c.body,
        )  # fmt: skip

    def friction_summary(self) -> dict[str, Any]:
        """The friction model, its selection and its per-joint law (JSON-ready, SI units)."""
        n, fm = self.n, self.friction_model
        vs = self.stribeck_velocity
        return {
            "name": fm.name, "selected_on": self.selected_on,
            "damping": self.physical_friction[:n].tolist(),
            "coulomb": self.physical_friction[n : 2 * n].tolist(),
            "static": None if self.static_friction is None else self.static_friction.tolist(),
            "stribeck_velocity": None if vs is None else vs.tolist(),
            "asymmetry": self.asymmetry.tolist(),
            "stick_velocity": None if self.stick is None else self.stick.velocity.tolist(),
            "stuck_fraction": None if self.stick is None else self.stick.stuck_fraction.tolist(),
            "candidates": [{"name": c.model.name, "score": c.score if math.isfinite(c.score) else None,
                            "parameters": c.parameters,
                            "holdout_rms_Nm": None if c.holdout_rms is None else c.holdout_rms.tolist(),
                            "holdout_rms_all_Nm": (None if c.holdout_rms_all is None
                                                   else c.holdout_rms_all.tolist())}
                           for c in self.candidates],
        }  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (lists of floats, SI units)."""
        n = self.n
        c = self.consistency
        return {
            "source": self.source,
            "settings": self.settings._asdict(),
            "n_samples_per_joint": self.n_samples,
            "condition": self.condition,
            "base_parameters": [{"label": lb, "value": float(v), "stderr": float(e), "physical": float(p)}
                                for lb, v, e, p in zip(self.labels, self.base_values, self.base_stderr,
                                                       self.physical_base_values, strict=True)],
            "friction_model": self.friction_summary(),
            "friction_wls": {"damping": self.friction[:n].tolist(),
                             "damping_stderr": self.friction_stderr[:n].tolist(),
                             "coulomb": self.friction[n : 2 * n].tolist(),
                             "coulomb_stderr": self.friction_stderr[n : 2 * n].tolist()},
            "sigma_Nm": self.sigma.tolist(),
            "residual_rms_Nm": self.residual_rms.tolist(),
            "consistency": {**c._asdict(), "consistent": c.consistent},
            "physical": {"parameters": self.physical.tolist(),
                         "damping": self.physical_friction[:n].tolist(),
                         "coulomb": self.physical_friction[n : 2 * n].tolist(),
                         "residual_rms_Nm": self.physical_residual_rms.tolist(),
                         "status": self.physical_status},
        }  # fmt: skip


def body_labels(model: pin.Model) -> list[str]:
    """For each moving body (joint 1 ..), the name of the link frame its joint carries (e.g.
    ``arm_link_2``), else the joint's name."""
    labels = []
    for j in range(1, model.njoints):
        names = [f.name for f in model.frames if f.parentJoint == j and f.type == pin.FrameType.BODY]
        labels.append(names[0] if names else model.names[j])
    return labels


def base_parameter_labels(model: pin.Model, base: dynamics.BaseParameters) -> list[str]:
    """A label per base parameter: ``<body>.<parameter>`` of its independent column, with
    ``(+k)`` when k other parameters are regrouped into it (e.g. ``arm_link_2.Izz (+4)``)."""
    bodies = body_labels(model)
    out = []
    for i, col in enumerate(base.independent):
        others = int(np.count_nonzero(base.regroup[i])) - 1
        out.append(f"{bodies[col // 10]}.{PARAMETER_NAMES[col % 10]}" + (f" (+{others})" if others else ""))
    return out
