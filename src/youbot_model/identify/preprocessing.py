"""Signal processing of a recording before the fit: resampling, filtering, differentiation, trimming.

:func:`prepare` turns a :class:`~youbot_model.identify.recording.Recording` into
:class:`Samples` under :class:`FilterSettings` (:func:`filter_settings` checks them and resolves
the defaults); :func:`regressors` stacks the rigid-body and friction regressor rows of the
samples.  All of it is zero-phase:

* The log must be uniformly sampled (period spread ≤ 1 %); otherwise it is resampled onto a
  uniform grid of its median period by cubic splines (``scipy.interpolate.CubicSpline``).
* ``q``, ``q̇`` and ``τ`` are filtered by the **same** Butterworth low-pass of order ``order``
  (default 4) and cut-off ``cutoff`` (default :data:`DEFAULT_CUTOFF` = 10 Hz), run forwards and
  backwards (``scipy.signal.butter`` + ``sosfiltfilt``: zero phase, magnitude
  ``1/(1 + (f/f_c)^(2·order))``), padded by an odd extension of ``3/cutoff`` s at both ends.
  Without ``q̇`` in the log, ``q̇`` is the derivative of the filtered ``q``.
* ``q̈`` is the derivative of the filtered ``q̇``: a Savitzky–Golay differentiator
  (``scipy.signal.savgol_filter``, 9 samples, degree 6, error O(h⁶)), flat far beyond the cut-off.
* The Coulomb regressor ``tanh(q̇/w)`` is low-passed by the same filter too: the measured torque's
  Coulomb steps at velocity reversals are smeared by the filter, and a sharp regressor against a
  smeared torque biases the friction (by several standard errors in the acceptance experiment).
* ``trim`` seconds (default ``3/cutoff``) are dropped at both ends (the filter's edge transients);
  the fit then uses every ``decimate``-th sample (default: the sampling rate reduced to about
  ``2.5 × cutoff``, the "parallel decimation" of identification practice: fewer and nearly
  uncorrelated rows, so that the standard errors of white-noise least squares apply).
* ``cutoff=None`` turns the filter off (noise-free or pre-filtered data): the states and torques
  are used as logged and ``q̈`` is the same differentiator applied to the logged ``q̇``.

The Coulomb sign is smoothed as ``tanh(q̇ / w)`` with ``w`` = :data:`COULOMB_WIDTH` = 1e-3 rad/s
by default, the law of :class:`control.sim.plants.PinocchioPlant` (below ``w`` the Coulomb torque
is a steep viscous one).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
import scipy.interpolate
import scipy.signal

from youbot_model import dynamics
from youbot_model.exceptions import LogError, OptionError
from youbot_model.identify.recording import load_recording

__all__ = [
    "COULOMB_WIDTH",
    "DEFAULT_CUTOFF",
    "DEFAULT_ORDER",
    "FilterSettings",
    "Samples",
    "filter_settings",
    "make_lowpass",
    "prepare",
    "regressors",
    "sample_period",
]

#: Default cut-off of the zero-phase Butterworth filter [Hz].
DEFAULT_CUTOFF = 10.0
#: Default filter order (of the one-way filter; forwards-backwards squares its magnitude).
DEFAULT_ORDER = 4
#: Width ``w`` of the smoothed Coulomb sign ``tanh(q̇ / w)`` [rad/s], as control.sim.plants.PinocchioPlant.
COULOMB_WIDTH = 1e-3

_SG_WINDOW, _SG_DEGREE = 9, 6  # Savitzky-Golay differentiator: 9 samples, degree 6
_DECIMATED_RATE = 2.5  # the fit's sampling rate, in multiples of the cut-off
_UNIFORM = 0.01  # relative spread of the sample periods accepted as uniform
_MIN_SAMPLES = 20  # samples the processing needs at least after trimming


class FilterSettings(NamedTuple):
    """How torques and states are filtered and sampled (see the module docstring).

    Attributes:
        cutoff: Butterworth cut-off [Hz], or None for no filter.
        order: Butterworth order (one way).
        trim: time dropped at each end [s].
        decimate: the fit uses every ``decimate``-th sample.
        coulomb_width: ``w`` of ``tanh(q̇/w)`` [rad/s].
    """

    cutoff: float | None
    order: int
    trim: float
    decimate: int
    coulomb_width: float


class Samples(NamedTuple):
    """Processed samples of a recording (after resampling, filtering and trimming; full rate).

    Attributes:
        t: times (N,) [s].
        q, dq, ddq: filtered joint positions [rad], velocities [rad/s] and accelerations
            [rad/s²] (N, n).
        tau: filtered torques (N, n) [N·m] (what the fit uses).
        tau_raw: the measured torques at the same times (N, n) [N·m] (what predictions are
            compared with).
        coulomb: the Coulomb regressor ``tanh(q̇/w)`` of the filtered velocity, low-passed by
            the same filter as the torques (N, n) (the torque's Coulomb steps are smeared by the
            filter; the regressor's must be too, or the friction estimate is biased).
        period: sampling period [s].
        resampled: True when the log was not uniformly sampled and was resampled.
        dq_measured: the velocities as logged (N, n) [rad/s], unfiltered (the derivative of the
            logged positions when the log has none): the stick band is detected on them
            (:mod:`~youbot_model.identify.friction`).
        dq_untrimmed: the filtered velocities before the trimming (N + 2 k, n) [rad/s] (friction
            columns are filtered on the whole log, like :attr:`coulomb`, and then trimmed).
        trimmed: k, the samples dropped at each end.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    tau_raw: np.ndarray
    coulomb: np.ndarray
    period: float
    resampled: bool
    dq_measured: np.ndarray
    dq_untrimmed: np.ndarray
    trimmed: int


def filter_settings(cutoff: Any, order: Any, trim: Any, decimate: Any, coulomb_width: Any,
                    period: float) -> FilterSettings:  # fmt: skip
    """Checked :class:`FilterSettings`, the defaults (None) resolved for a log's sampling period.

    Args:
        cutoff: Butterworth cut-off [Hz], or None for no filter; below the Nyquist frequency.
        order: Butterworth order, an integer in 1..12.
        trim: time dropped at each end [s] >= 0; None: ``3/cutoff`` (0 without a filter).
        decimate: the fit uses every k-th sample, k >= 1; None: about ``2.5 × cutoff`` samples
            per second (1 without a filter).
        coulomb_width: ``w`` of ``tanh(q̇/w)`` [rad/s] > 0.
        period: the log's sampling period [s] (:func:`sample_period`).

    Raises:
        OptionError: a value out of its range, naming the option.
    """
    fs = 1.0 / period
    if cutoff is not None:
        try:
            cutoff = float(cutoff)
        except (TypeError, ValueError):
            raise OptionError(f"cutoff: expected a frequency [Hz] or None, got {cutoff!r}") from None
        if not (math.isfinite(cutoff) and 0.0 < cutoff < fs / 2):
            raise OptionError(f"cutoff: expected 0 < cutoff < {fs / 2:g} Hz (the Nyquist frequency of "
                              f"the log), got {cutoff!r}")  # fmt: skip
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= order <= 12:
        raise OptionError(f"order: expected an integer filter order in 1..12, got {order!r}")
    if trim is None:
        trim = 3.0 / cutoff if cutoff is not None else 0.0
    trim = float(trim)
    if not (math.isfinite(trim) and trim >= 0.0):
        raise OptionError(f"trim: expected a time >= 0 [s], got {trim!r}")
    if decimate is None:
        decimate = max(1, round(fs / (_DECIMATED_RATE * cutoff))) if cutoff is not None else 1
    if isinstance(decimate, bool) or not isinstance(decimate, (int, np.integer)) or decimate < 1:
        raise OptionError(f"decimate: expected an integer >= 1, got {decimate!r}")
    w = float(coulomb_width) if isinstance(coulomb_width, (int, float)) else math.nan
    if not (math.isfinite(w) and w > 0.0):
        raise OptionError(f"coulomb_width: expected a velocity > 0 [rad/s], got {coulomb_width!r}")
    return FilterSettings(cutoff, int(order), trim, int(decimate), w)


def sample_period(t: np.ndarray) -> tuple[float, bool]:
    """(median sampling period [s], whether the sample times are uniform: every period within
    1 % of the median) of sample times ``t`` (N,) [s]."""
    dt = np.diff(t)
    h = float(np.median(dt))
    return h, bool(np.max(np.abs(dt - h)) <= _UNIFORM * h)


def make_lowpass(settings: FilterSettings, period: float, size: int):
    """The zero-phase low-pass of ``settings`` (module docstring) for signals of ``size`` samples
    ``period`` [s] apart, a function of an (N, ...) array; the identity without a filter.

    Raises:
        OptionError: the filter cannot be computed at this sampling rate.
    """
    if settings.cutoff is None:
        return lambda x: x
    cutoff = settings.cutoff
    sos = scipy.signal.butter(settings.order, cutoff, fs=1.0 / period, output="sos")
    pad = min(size - 1, math.ceil(3.0 / (cutoff * period)))

    def lowpass(x: np.ndarray) -> np.ndarray:
        try:
            y = scipy.signal.sosfiltfilt(sos, x, axis=0, padtype="odd", padlen=pad)
        except (np.linalg.LinAlgError, ValueError) as exc:
            y, why = None, f" ({type(exc).__name__}: {exc})"
        else:
            why = ""
        if y is None or not np.all(np.isfinite(y)):
            raise OptionError(f"cutoff: a {cutoff:g} Hz filter of a log sampled at {1.0 / period:.6g} Hz "
                              f"cannot be computed{why}: is the time column in seconds? (--cutoff 0: "
                              "no filter)") from None  # fmt: skip
        return y

    return lowpass


def prepare(recording: object, settings: FilterSettings) -> Samples:
    """Resample (if needed), filter, differentiate and trim a recording (module docstring).

    Args:
        recording: anything :func:`load_recording` reads.
        settings: :func:`filter_settings`, or the ``settings`` of an identification
            (:class:`~youbot_model.identify.result.IdentificationResult`).

    Raises:
        LogError: too few samples are left after trimming.
    """
    r = load_recording(recording)
    h, uniform = sample_period(r.t)
    t, q, dq, tau = r.t, r.q, r.dq, r.tau
    if not uniform:
        t = r.t[0] + h * np.arange(math.floor((r.t[-1] - r.t[0]) / h + 1e-9) + 1)
        q, tau = (scipy.interpolate.CubicSpline(r.t, x, axis=0)(t) for x in (r.q, r.tau))
        dq = None if r.dq is None else scipy.interpolate.CubicSpline(r.t, r.dq, axis=0)(t)
    need = max(_SG_WINDOW, 3 * settings.order * 2 + 1) + 1
    if t.size < need:
        raise LogError(f"too short: {t.size} samples, the filter needs at least {need}", r.source, "t")
    lowpass = make_lowpass(settings, h, t.size)

    def derivative(x: np.ndarray) -> np.ndarray:
        return scipy.signal.savgol_filter(x, _SG_WINDOW, _SG_DEGREE, deriv=1, delta=h, axis=0)

    qf = lowpass(q)
    dqf = derivative(qf) if dq is None else lowpass(dq)
    dq_measured = derivative(q) if dq is None else dq
    ddqf = derivative(dqf)
    tauf = lowpass(tau)
    coulomb = lowpass(np.tanh(dqf / settings.coulomb_width))
    k = math.ceil(settings.trim / h - 1e-9)
    keep = slice(k, t.size - k)
    if t.size - 2 * k < _MIN_SAMPLES:
        left = t.size - 2 * k
        raise LogError(f"too short: {t.size} samples, {left} left after trimming {settings.trim:g} s at "
                       f"each end (at least {_MIN_SAMPLES} needed)", r.source, "t")  # fmt: skip
    return Samples(t[keep], qf[keep], dqf[keep], ddqf[keep], tauf[keep], tau[keep], coulomb[keep], h,
                   not uniform, dq_measured[keep], dqf, k)


def regressors(model: pin.Model, s: Samples, every: int, w: float,
               filtered: bool) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Stacked joint-torque regressor (N n, 10 nb) and friction regressor (N n, 2n) of every
    ``every``-th sample; rows ordered sample by sample, joint by joint.

    ``w`` is the Coulomb width [rad/s]; the joint-torque regressor's columns are in the units of
    the inertial parameters' torques per parameter (N·m per kg, kg·m, kg·m²), the friction
    regressor's in rad/s (viscous) and 1 (Coulomb).

    The friction regressor has the layout of :func:`youbot_model.dynamics.friction_regressor`
    (``[diag(q̇), diag(tanh(q̇/w))]`` per sample); with ``filtered`` its Coulomb columns are the
    low-passed ``s.coulomb`` (for the fit against filtered torques), else ``tanh(q̇/w)``."""
    data = model.createData()
    idx = np.arange(0, s.t.size, every)
    Y = np.vstack([dynamics.joint_torque_regressor(model, data, s.q[k], s.dq[k], s.ddq[k]) for k in idx])
    n = model.nv
    sign = s.coulomb[idx] if filtered else np.tanh(s.dq[idx] / w)
    F = np.zeros((idx.size, n, 2 * n))
    j = np.arange(n)
    F[:, j, j] = s.dq[idx]
    F[:, j, n + j] = sign
    return Y, F.reshape(-1, 2 * n)
