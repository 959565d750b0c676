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
from youbot_model.identify.params_io import gripper_parameters
from youbot_model.identify.physical import consistency_test, physical_fit, reduce_problem
from youbot_model.identify.preprocessing import (
    COULOMB_WIDTH,
    DEFAULT_CUTOFF,
    DEFAULT_ORDER,
    filter_settings,
    prepare,
    regressors,
    sample_period,
)
from youbot_model.identify.recording import load_recording
from youbot_model.identify.result import IdentificationResult
from youbot_model.identify.wls import weighted_least_squares
from youbot_model.params import ARM_LINK_NAMES

__all__ = ["identify"]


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
) -> IdentificationResult:
    """Identify base parameters, friction and a physically consistent model from a log.

    See :mod:`youbot_model.identify` for the model, and its modules for the filter
    (:mod:`~youbot_model.identify.preprocessing`), the WLS (:mod:`~youbot_model.identify.wls`), the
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

    Returns:
        :class:`~youbot_model.identify.result.IdentificationResult`.

    Raises:
        LogError: an unreadable, too short or non-exciting log, or a joint count ≠ ``model.nv``.
        OptionError: a bad option.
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
    if rec.n != model.nv or model.nq != model.nv:
        raise LogError(f"expected {model.nv} joints (the model's), got {rec.n}", rec.source, "q")
    if not np.any(rec.tau):
        raise LogError("every torque is zero: there is nothing to identify (efforts not recorded?)",
                       rec.source, "tau")  # fmt: skip
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 0:
        raise OptionError(f"iterations: expected an integer >= 0, got {iterations!r}")
    eps = float(prior) if isinstance(prior, (int, float)) and not isinstance(prior, bool) else math.nan
    if not (math.isfinite(eps) and eps > 0.0):
        raise OptionError(f"prior: expected a weight > 0, got {prior!r}")
    known = _known(model, gripper)
    settings = filter_settings(cutoff, order, trim, decimate, coulomb_width, sample_period(rec.t)[0])
    s = prepare(rec, settings)
    n = model.nv
    Y, F = regressors(model, s, settings.decimate, settings.coulomb_width, filtered=True)
    N = Y.shape[0] // n
    bp = base if base is not None else dynamics.base_parameters(model)
    A = np.hstack([dynamics.base_regressor(Y, bp), F])
    y = s.tau[:: settings.decimate].reshape(-1)
    if N * n <= 2 * A.shape[1]:
        raise LogError(f"too short: {N} samples per joint for {A.shape[1]} parameters "
                       f"(decimate = {settings.decimate})", rec.source, "t")  # fmt: skip
    wls = weighted_least_squares(A, y, n, int(iterations), rec.source)
    r = bp.rank
    res_rms = np.sqrt(np.mean((y - A @ wls.theta).reshape(-1, n) ** 2, axis=0))
    red = reduce_problem(A, y, wls, bp)
    pi_phys, phi_phys, status = physical_fit(model, red, wls.theta[r:], eps, known)
    x_phys = np.concatenate([bp.regroup @ pi_phys, phi_phys])
    phys_rms = np.sqrt(np.mean((y - A @ x_phys).reshape(-1, n) ** 2, axis=0))
    consistency = consistency_test(model, bp, red, wls, pi_phys, phi_phys, eps, known)
    result = IdentificationResult(
        model=model, base=bp, base_values=wls.theta[:r], base_stderr=wls.stderr[:r], friction=wls.theta[r:],
        friction_stderr=wls.stderr[r:], sigma=wls.sigma, residual_rms=res_rms, physical=pi_phys,
        physical_friction=phi_phys, physical_residual_rms=phys_rms, physical_status=status,
        consistency=consistency, condition=wls.condition, settings=settings, n_samples=N, recording=rec,
        known=known,
    )  # fmt: skip
    if physical:
        result.check_physical()
    return result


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
