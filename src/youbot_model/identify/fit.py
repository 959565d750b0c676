"""The identification pipeline: :func:`identify` a log, from the recording to the checked result.

The steps are those of the modules of :mod:`youbot_model.identify`: read the log
(:mod:`~youbot_model.identify.recording`), filter and sample it
(:mod:`~youbot_model.identify.preprocessing`), solve the weighted least squares of the base
parameters and the friction (:mod:`~youbot_model.identify.wls`), fit the physically consistent
model and test the WLS estimate (:mod:`~youbot_model.identify.physical`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from youbot_model import dynamics
from youbot_model.exceptions import LogError, OptionError
from youbot_model.identify.friction import (
    FRICTION_MODELS,
    FrictionModel,
    StickBand,
    friction_model,
    static_band,
    stick_band,
)
from youbot_model.identify.params_io import gripper_parameters
from youbot_model.identify.physical import consistency_test, physical_fit, reduce_problem
from youbot_model.identify.preprocessing import (
    COULOMB_WIDTH,
    DEFAULT_CUTOFF,
    DEFAULT_ORDER,
    FilterSettings,
    filter_settings,
    make_lowpass,
    prepare,
    regressors,
    sample_period,
)
from youbot_model.identify.recording import Recording, load_recording
from youbot_model.identify.result import IdentificationResult
from youbot_model.identify.selection import FitData, HeldOut, cross_validation, fit_candidate, select_model
from youbot_model.identify.wls import masked_rms
from youbot_model.params import ARM_LINK_NAMES

__all__ = ["MIN_MOVING", "MIN_RANGE", "identify"]


def identify(
    log: object,
    model: pin.Model | None = None,
    *,
    cutoff: float | None = DEFAULT_CUTOFF,
    order: int = DEFAULT_ORDER,
    trim: float | None = None,
    decimate: int | None = None,
    coulomb_width: float = COULOMB_WIDTH,
    iterations: int = 1,
    physical: bool = False,
    prior: float = 3.0,
    gripper: object = "kuka",
    base: dynamics.BaseParameters | None = None,
    friction: str = "coulomb",
    holdout: object = None,
    stick_velocity: object = None,
    excitation_period: float | None = None,
) -> IdentificationResult:
    """Identify base parameters, friction and a physically consistent model from a log.

    See :mod:`youbot_model.identify` for the model, and its modules for the filter
    (:mod:`~youbot_model.identify.preprocessing`), the friction models and the stick band
    (:mod:`~youbot_model.identify.friction`), their selection
    (:mod:`~youbot_model.identify.selection`), the WLS (:mod:`~youbot_model.identify.wls`), the
    physical fit and the test (:mod:`~youbot_model.identify.physical`).

    Args:
        log: the excitation run: a ``.npz`` / ``.csv`` path, a mapping or a
            :class:`~youbot_model.identify.recording.Recording`.
        model: the kinematic model (default ``youbot_model.load("fixed").model``); its
            parameters are the prior and the start of the physical fit.
        cutoff: Butterworth cut-off [Hz] (default 10), or None for no filter.
        order: Butterworth order (default 4).
        trim: time dropped at both ends [s] (default ``3/cutoff``; 0 without a filter).
        decimate: the fit uses every k-th sample (default: about ``2.5 × cutoff`` samples/s;
            1 without a filter).
        coulomb_width: ``w`` of ``tanh(q̇/w)`` [rad/s] (default 1e-3, the Pinocchio plant's).
        iterations: re-weightings after the OLS solve (default 1).
        physical: refuse a WLS estimate that is not physically consistent (raise).
        prior: weight ε > 0 of the log-Cholesky prior of the physical fit (default 3).
        gripper: the known parts merged into the bodies, kept fixed by the physical fit (which
            identifies the rest of each body,
            :func:`~youbot_model.identify.params_io.gripper_parameters`): a parameter set
            (``"kuka"``, the default, ``"thesis"`` or a path) whose palm and locked fingers are
            body 5's known part; an explicit ``(10 nb,)`` vector [kg, kg·m, kg·m²]; or None to
            identify every body whole.
        base: a precomputed :func:`youbot_model.dynamics.base_parameters` of ``model``.
        friction: the friction model, one of
            :data:`~youbot_model.identify.friction.FRICTION_MODELS` (default ``"coulomb"``,
            viscous + Coulomb, thesis eq. 41), or ``"auto"``: every one is fitted and
            :func:`~youbot_model.identify.selection.select_model` picks one, on ``holdout`` when
            given, else by two-fold cross-validation on alternate 2 s blocks of the log
            (``youbot identify``'s default); a log too short for the folds to excite every
            parameter keeps ``"coulomb"`` (``selected_on = "too short"``).
        holdout: a different run of the same arm (anything ``log`` can be) to select the
            friction model on (its torques are predicted, never fitted).
        stick_velocity: the stick band's velocity [rad/s] (a scalar or one per joint) instead
            of the data's choice (:func:`~youbot_model.identify.friction.stick_band`).
        excitation_period: the excitation's period [s]: a log shorter than one period is
            refused (it cannot hold the excitation the trajectory was designed to be).

    Returns:
        :class:`~youbot_model.identify.result.IdentificationResult`.

    Raises:
        LogError: an unreadable, too short or non-exciting log, a joint that never moves or is
            stuck in its stick band throughout, a joint count ≠ ``model.nv``.
        OptionError: a bad option.
        UnknownNameError: an unknown friction model.
        ParameterError: ``physical=True`` and the WLS estimate is not physically consistent
            (the message names the body,
            :meth:`~youbot_model.identify.result.IdentificationResult.check_physical`).
    """
    rec = load_recording(log)
    if model is None:
        from youbot_model.description import load

        model = load("fixed").model
    if not isinstance(model, pin.Model):
        raise OptionError(f"model: expected a pinocchio.Model, got {type(model).__name__}")
    _check_log(rec, model, excitation_period)
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 0:
        raise OptionError(f"iterations: expected an integer >= 0, got {iterations!r}")
    eps = float(prior) if isinstance(prior, (int, float)) and not isinstance(prior, bool) else math.nan
    if not (math.isfinite(eps) and eps > 0.0):
        raise OptionError(f"prior: expected a weight > 0, got {prior!r}")
    names = FRICTION_MODELS if friction == "auto" else (friction_model(friction).name,)
    known = _known(model, gripper)
    settings = filter_settings(cutoff, order, trim, decimate, coulomb_width, sample_period(rec.t)[0])
    s = prepare(rec, settings)
    _check_motion(rec, model)
    n = model.nv
    band = stick_band(s.dq_measured, s.dq, s.period, settings.cutoff, _stick_velocity(stick_velocity, n))
    _check_moving(band, model, rec.source)
    Y, _ = regressors(model, s, settings.decimate, settings.coulomb_width, filtered=True)
    N = Y.shape[0] // n
    bp = base if base is not None else dynamics.base_parameters(model)
    Yb = dynamics.base_regressor(Y, bp)
    y = s.tau[:: settings.decimate].reshape(-1)
    p_max = bp.rank + max(friction_model(m).terms for m in names) * n
    if N * n <= 2 * p_max:
        raise LogError(f"too short: {N} samples per joint for {p_max} parameters "
                       f"(decimate = {settings.decimate})", rec.source, "t")  # fmt: skip
    lowpass = make_lowpass(settings, s.period, s.dq_untrimmed.shape[0])
    if not np.any(band.stuck):  # the stiction-aware variants are the plain laws
        names = tuple(m for m in names if not m.endswith("+stick")) or names
    held = None if holdout is None else _held_out(holdout, model, bp, settings, band.velocity)
    data = FitData(Yb, y, s.dq_untrimmed, s.trimmed, settings.decimate, settings.coulomb_width, band,
                   lowpass if settings.cutoff is not None else None, int(iterations), rec.source,
                   s.period)  # fmt: skip
    cands = [fit_candidate(friction_model(m), data) for m in names]
    cv = None
    selected_on = "given" if len(cands) == 1 else "held-out" if held is not None else "cross-validation"
    if held is None and len(cands) > 1:
        cv = [_cross_validated(c.model, data, c.v_s) for c in cands]
        if all(v is None for v in cv):  # too short to split: the thesis' law, and the report says why
            cands, cv, selected_on = [c for c in cands if c.model.name == "coulomb"], None, "too short"
    cands, k = select_model(cands, bp.rank, settings.coulomb_width, held, cv)
    chosen = cands[k]
    fm, wls, mask = chosen.model, chosen.wls, chosen.mask
    A = data.design(fm, chosen.v_s)
    r = bp.rank
    M = mask.reshape(-1, n)
    R = (y - A @ wls.theta).reshape(-1, n)
    res_rms = masked_rms(R, M)
    T = fm.nonnegative_map(n)
    red = reduce_problem(A, y, wls, bp)
    pi_phys, phi_phys, status = physical_fit(model, red, wls.theta[r:], eps, known, T=T)
    x_phys = np.concatenate([bp.regroup @ pi_phys, phi_phys])
    R = (y - A @ x_phys).reshape(-1, n)
    phys_rms = masked_rms(R, M)
    consistency = consistency_test(model, bp, red, wls, pi_phys, phi_phys, eps, known, T,
                                   fm.coefficient_names)  # fmt: skip
    static = static_band(fm, phi_phys, pi_phys, s, band, model, settings.coulomb_width, chosen.v_s)
    result = IdentificationResult(
        model=model, base=bp, base_values=wls.theta[:r], base_stderr=wls.stderr[:r], friction=wls.theta[r:],
        friction_stderr=wls.stderr[r:], sigma=wls.sigma, residual_rms=res_rms, physical=pi_phys,
        physical_friction=phi_phys, physical_residual_rms=phys_rms, physical_status=status,
        consistency=consistency, condition=wls.condition, settings=settings, n_samples=N, recording=rec,
        known=known, friction_model=fm, stribeck_velocity=chosen.v_s, stick=band, static_friction=static,
        candidates=tuple(cands), selected_on=selected_on,
    )  # fmt: skip
    if physical:
        result.check_physical()
    return result


#: A joint whose recorded positions span less than this [rad] never moved.
MIN_RANGE = 1e-3
#: Least fraction of a joint's samples outside its stick band.
MIN_MOVING = 0.02


def _check_log(rec: Recording, model: pin.Model, excitation_period: object) -> None:
    """The recording's fitness for identification: joints, torques, motion, length."""
    if rec.n != model.nv or model.nq != model.nv:
        raise LogError(f"expected {model.nv} joints (the model's), got {rec.n}", rec.source, "q")
    if not np.any(rec.tau):
        raise LogError("every torque is zero: there is nothing to identify (efforts not recorded?)",
                       rec.source, "tau")  # fmt: skip
    if excitation_period is not None:
        T = math.nan
        if isinstance(excitation_period, (int, float)) and not isinstance(excitation_period, bool):
            T = float(excitation_period)
        if not (math.isfinite(T) and T > 0):
            raise OptionError(f"excitation_period: expected a period > 0 [s], got {excitation_period!r}")
        length = float(rec.t[-1] - rec.t[0]) + sample_period(rec.t)[0]  # N samples span N periods
        if length < T * (1.0 - 1e-9):
            raise LogError(f"shorter than one excitation period: {length:.6g} s recorded, the period is "
                           f"{T:g} s", rec.source, "t")  # fmt: skip


def _check_motion(rec: Recording, model: pin.Model) -> None:
    """A joint that never moves is refused: the log does not excite its dynamics."""
    span = np.ptp(rec.q, axis=0)
    still = np.flatnonzero(span < MIN_RANGE)
    if still.size:
        j = int(still[0])
        raise LogError(f"joint {model.names[j + 1]} never moves (its positions span {span[j]:.3g} rad < "
                       f"{MIN_RANGE:g} rad): the log does not excite its dynamics; record an excitation "
                       "that moves every joint", rec.source, "q")  # fmt: skip


def _stick_velocity(v: object, n: int) -> np.ndarray | None:
    """The checked ``stick_velocity`` option (n,) [rad/s], or None (the data's choice)."""
    if v is None:
        return None
    try:
        arr = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise OptionError(f"stick_velocity: expected a velocity [rad/s] or {n} of them, got {v!r}") from None
    if not np.all(np.isfinite(arr) & (arr > 0)):
        raise OptionError(f"stick_velocity: expected velocities > 0 [rad/s], got {v!r}")
    return arr


def _check_moving(band: StickBand, model: pin.Model, where: str) -> None:
    """A joint with (almost) every sample in its stick band is refused."""
    frac = band.moving_fraction
    bad = np.flatnonzero(frac < MIN_MOVING)
    if bad.size:
        j = int(bad[0])
        raise LogError(f"joint {model.names[j + 1]}: {frac[j]:.1%} of the samples outside the stick band "
                       f"|dq| < {band.velocity[j]:.3g} rad/s (at least {MIN_MOVING:.0%} needed): the joint "
                       "sticks throughout and its friction cannot be identified", where, "dq")  # fmt: skip


def _cross_validated(fm: FrictionModel, data: FitData, v_s: np.ndarray | None) -> np.ndarray | None:
    """:func:`~youbot_model.identify.selection.cross_validation`, or None when a fold of the log
    does not excite every parameter (the candidate then cannot be scored)."""
    try:
        return cross_validation(fm, data, v_s)
    except LogError:
        return None


def _held_out(log: object, model: pin.Model, bp: dynamics.BaseParameters, settings: FilterSettings,
              stick_velocity: np.ndarray) -> HeldOut:  # fmt: skip
    """The held-out recording prepared like the training one (:class:`HeldOut`), its stick band
    that of the training log's velocities ``stick_velocity`` (n,) [rad/s]."""
    rec = load_recording(log)
    if rec.n != model.nv:
        raise LogError(f"expected {model.nv} joints (the model's), got {rec.n}", rec.source, "q")
    s = prepare(rec, settings)
    _check_motion(rec, model)
    band = stick_band(s.dq_measured, s.dq, s.period, settings.cutoff, stick_velocity)
    _check_moving(band, model, rec.source)
    Y, _ = regressors(model, s, 1, settings.coulomb_width, filtered=False)
    return HeldOut(dynamics.base_regressor(Y, bp), s.dq, s.tau_raw, band)


def _known(model: pin.Model, gripper: object) -> np.ndarray:
    """The checked known parts (10 nb,) [kg, kg·m, kg·m²] of :func:`identify`'s ``gripper`` argument."""
    P = dynamics.n_parameters(model)
    if gripper is None:
        return np.zeros(P)
    if isinstance(gripper, (str, Path)):
        if model.njoints - 1 != len(ARM_LINK_NAMES) - 1:
            raise OptionError(f"gripper={gripper!r}: the youBot gripper needs the 5-joint arm; pass None "
                              f"or a vector of {P} known parameters")  # fmt: skip
        return gripper_parameters(gripper)
    try:
        known = np.asarray(gripper, dtype=float)
    except (TypeError, ValueError):
        raise OptionError(f"gripper: expected a parameter set, None or {P} numbers, "
                          f"got {gripper!r}") from None
    if known.shape != (P,) or not np.all(np.isfinite(known)):
        raise OptionError(f"gripper: expected {P} finite known parameters [kg, kg*m, kg*m^2], got shape "
                          f"{known.shape}")  # fmt: skip
    return known
