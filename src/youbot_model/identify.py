"""Identification of the arm's inertial and friction parameters from a logged excitation run.

From a log of joint positions, velocities and torques (our ``log.npz`` or a CSV recorded from a
real arm, see :func:`load_recording`) this module estimates

1. the **base parameters** (the identifiable combinations of the 10 inertial parameters per
   body, :func:`youbot_model.dynamics.base_parameters`) and the **friction coefficients**
   (viscous ``d`` and Coulomb ``f`` per joint, thesis eq. 41) by weighted least squares, with
   their standard errors;
2. separately, a **physically consistent full parameter set**: every body parametrised by its
   10 log-Cholesky parameters (Rucker & Wensing 2022, ``pinocchio.LogCholeskyParameters``: any
   10 numbers are a body with a positive mass and a positive-definite inertia that satisfies the
   triangle inequality), fitted to the same torques by ``scipy.optimize.least_squares`` from the
   nominal model, with ``d ≥ 0``, ``f ≥ 0``.

The model (thesis eq. 24 with the friction of eq. 41; the rigid-body terms are eqs. 34–40)::

    τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + d ⊙ q̇ + f ⊙ tanh(q̇ / w)
      = Y(q, q̇, q̈) π + Y_F(q̇) [d; f]                 (Pinocchio's joint torque regressor)
      = Y_b(q, q̇, q̈) π_b + Y_F(q̇) [d; f]             (base regressor, π_b = K π)

``π`` holds 10 parameters per moving body in Pinocchio's order ``[m, m c_x, m c_y, m c_z, I_xx,
I_xy, I_yy, I_xz, I_yz, I_zz]`` [kg, kg·m, kg·m²], in the body's joint frame, the rotational
inertia about the joint frame's origin (:func:`youbot_model.dynamics.parameter_vector`).  For the
fixed-base arm (``youbot_model.load("fixed")``) body i is ``arm_link_i`` merged with the links
fixed to it: body 5 is ``arm_link_5`` + the gripper palm + the two (locked) fingers;
``arm_link_0`` is welded to the world and has no parameters.  The Coulomb sign is smoothed as
``tanh(q̇ / w)`` with ``w`` = :data:`COULOMB_WIDTH` = 1e-3 rad/s by default, the law of
:class:`control.sim.plants.PinocchioPlant` (below ``w`` the Coulomb torque is a steep viscous one).

Signal processing (:func:`prepare`), all zero-phase
--------------------------------------------------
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

Weighted least squares (:func:`identify`)
-----------------------------------------
The rows ``A = [Y_b, Y_F]`` (one per sample and joint) and the filtered torques ``y`` are solved
by ordinary least squares first; the residual of each joint gives its noise level
``σ_j² = Σ_k r_kj² / (N − p/n)`` (N samples, p = rank + 2n parameters, n joints); the rows of
joint ``j`` are weighted by ``1/σ_j`` and solved again (``iterations`` times, default 1; the
columns are scaled to unit norm for the solve, ``numpy.linalg.lstsq``).  With ``W = diag(1/σ_j)``
the weights of the last solve, ``Ã = W A`` and ``r̃ = W (y − A θ̂)``, the covariance and the
standard errors are::

    cov θ̂ = s² (ÃᵀÃ)⁻¹,   s² = ‖r̃‖² / (N n − p),   se_i = √(cov θ̂)_ii

(``s² ≈ 1`` after the re-weighting).

Physically consistent fit
-------------------------
Every body is a known part plus an identified physical part, ``π_b = k_b + π(θ_b)``: the known
part ``k`` (``gripper``, default: the palm and the two locked fingers of the ``kuka`` parameter
set, :func:`gripper_parameters`) is body 5's gripper, taken as known so that the fit identifies
``arm_link_5`` itself (and the write-back needs no guess how to split body 5); ``k = 0`` for the
other bodies.  With the economy QR factorisation ``Ã = Q_b R_b`` (``R_b`` square, full rank) the
weighted data term is exactly ``‖W (A x − y)‖² = ‖R_b x − Q_bᵀ W y‖² + const`` for
``x = [K π; d; f]``, so the fit minimises over the log-Cholesky parameters ``θ`` (10 per body) and
``ψ`` (2n)::

    ‖R_b [K (k + π(θ)); ψ²] − Q_bᵀ W y‖² + ε² ‖D (θ − θ_nom)‖²,     [d; f] = ψ² ≥ 0

``π(θ)`` and its Jacobian come from ``pinocchio.LogCholeskyParameters``; the inverse map (the
nominal start ``θ_nom``, of ``π_nom − k``) is the Cholesky factor of the pseudo-inertia
(:func:`log_cholesky`), written here because Pinocchio 4.1 has no Inertia → log-Cholesky
conversion.  The friction is
kept ≥ 0 by squaring, so that the unconstrained Levenberg–Marquardt solver of MINPACK
(``method="lm"``) can be used: it makes no LAPACK calls and is ~40× faster per iteration here
than the bounded trust-region solver.  The second term, weight ε = ``prior`` (default 3: changing
the log-scale of a body's mass or size by 1/3 costs as much as one noise-sized residual, against
the thousands of residuals of the data), is a weak prior towards the nominal body: it fixes the
combinations the data cannot see (the null space of ``K``) at the nominal values and bounds the
parameters the data barely see (the wrist's inertia), which otherwise make the fit creep for
thousands of iterations; ``D`` divides the length-like entries (``s``, ``t``) by the nominal
radius of gyration.  The identifiable
combinations are fitted to the data: with noise-free data the fit recovers the base parameters
to ~1e-10.  The fit stops after 400 evaluations at most: where the data leave a direction nearly
free the last steps creep along it, moving the base parameters by well under one standard error
(measured: < 0.7 standard errors after 5000 evaluations) and the held-out RMS by < 0.1 %.

Physical consistency of the WLS estimate
----------------------------------------
The physical fit is the physically consistent model nearest to the WLS estimate in the metric of
its covariance (plus the prior), so ``d² = ‖R_b (x_phys − x̂)‖² / s²`` is the squared Mahalanobis
distance from the WLS estimate to the physical set.  When the true robot is physical, ``d²`` is at
most the estimate's own distance from the truth, a χ²(p) variable; the WLS estimate is declared
*not physically consistent* when ``d²`` exceeds the χ²(p) quantile at :data:`CONSISTENCY_LEVEL`
(99.9 %).  The body responsible is then found by releasing one body at a time (its 10
parameters fitted as free numbers, the other bodies kept physical): the body whose release brings
``d²`` lowest (below the threshold: it alone explains the inconsistency).
``identify(..., physical=True)`` raises :class:`ParameterError` naming that body — the result is
refused; with ``physical=False`` the verdict is in :attr:`IdentificationResult.consistency`.

Write-back (:func:`write_params`) turns the identified robot into a parameter file that
``youbot_model.load("fixed", params=PATH)`` loads with exactly the identified inertias.
"""

from __future__ import annotations

import copy
import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
import scipy.interpolate
import scipy.linalg
import scipy.optimize
import scipy.signal
import scipy.stats
import yaml

from youbot_model import dynamics
from youbot_model.exceptions import LogError, OptionError, ParameterError, YoubotError
from youbot_model.params import ARM_LINK_NAMES, check_inertia, inertia_matrix, load_params, params_path

__all__ = [
    "CONSISTENCY_LEVEL",
    "COULOMB_WIDTH",
    "CSV_COLUMNS",
    "DEFAULT_CUTOFF",
    "PARAMETER_NAMES",
    "Consistency",
    "Evaluation",
    "FilterSettings",
    "IdentificationResult",
    "Recording",
    "Samples",
    "base_parameter_labels",
    "gripper_parameters",
    "identify",
    "load_recording",
    "log_cholesky",
    "perturbed_robot",
    "prepare",
    "save_csv",
    "synthetic_log",
    "write_params",
]

#: Default cut-off of the zero-phase Butterworth filter [Hz].
DEFAULT_CUTOFF = 10.0
#: Default filter order (of the one-way filter; forwards-backwards squares its magnitude).
DEFAULT_ORDER = 4
#: Width ``w`` of the smoothed Coulomb sign ``tanh(q̇ / w)`` [rad/s], as control.sim.plants.PinocchioPlant.
COULOMB_WIDTH = 1e-3
#: Level of the χ² test of the WLS estimate's physical consistency.
CONSISTENCY_LEVEL = 0.999
#: Names of the 10 inertial parameters of a body, in Pinocchio's order, and their units.
PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
PARAMETER_UNITS = ("kg", "kg*m", "kg*m", "kg*m", *(["kg*m^2"] * 6))

_SG_WINDOW, _SG_DEGREE = 9, 6  # Savitzky-Golay differentiator: 9 samples, degree 6
_DECIMATED_RATE = 2.5  # the fit's sampling rate, in multiples of the cut-off
_UNIFORM = 0.01  # relative spread of the sample periods accepted as uniform
_MIN_SAMPLES = 20  # samples the processing needs at least after trimming
_FIT = {"ftol": 1e-6, "xtol": 1e-10, "gtol": 1e-10, "max_nfev": 400}  # least_squares(method="lm")


# --------------------------------------------------------------------------------------------
# input: log.npz or CSV
# --------------------------------------------------------------------------------------------


class Recording(NamedTuple):
    """A logged run, as read (SI units, joint space of the fixed-base arm).

    Attributes:
        t: sample times (N,) [s], increasing.
        q: joint positions (N, n) [rad].
        dq: joint velocities (N, n) [rad/s], or None (then derived from the filtered ``q``).
        tau: measured joint torques (N, n) [N·m].
        joint_names: names of the n columns.
        source: where it came from (a path, or ``"<memory>"``), for messages.
        noise_std: the torque noise's standard deviation per joint [N·m] when known
            (synthetic logs store it as ``tau_noise_std``), else None.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray | None
    tau: np.ndarray
    joint_names: tuple[str, ...]
    source: str = "<memory>"
    noise_std: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])


#: CSV spellings accepted per joint i (1-based) with name J (e.g. arm_joint_1): quantity -> forms.
CSV_COLUMNS = {
    "q": ("q{i}", "{J}_position"),
    "dq": ("dq{i}", "{J}_velocity"),
    "tau": ("tau{i}", "{J}_effort"),
}
CSV_TIME = ("t", "time")


def load_recording(source: object, joint_names: tuple[str, ...] | None = None) -> Recording:
    """Read a logged run from a ``.npz`` or ``.csv`` file, a mapping, or pass a Recording through.

    ``.npz`` (``control.experiments.scenarios.save``, :func:`synthetic_log`): arrays ``t`` (N,) [s], ``q``,
    ``dq``, ``tau`` (N, n) [rad, rad/s, N·m]; optional ``joint_names`` (n,) and ``tau_noise_std``
    (n,) [N·m].  A mapping (e.g. ``SimResult.log``) is read the same way.

    ``.csv``: one header row, then one row per sample, comma-separated numbers.  Columns (any
    order, names case-sensitive, other columns ignored):

    * time: ``t`` or ``time`` [s];
    * per joint i = 1..n: position ``q{i}`` [rad], velocity ``dq{i}`` [rad/s] (optional: without
      it every velocity is derived from the filtered positions), torque ``tau{i}`` [N·m]; or the
      same with the joint's name, ``arm_joint_{i}_position``, ``arm_joint_{i}_velocity``,
      ``arm_joint_{i}_effort`` (the fields of a ROS ``sensor_msgs/JointState``).

    The number of joints n is the largest i with a position column; positions and torques are
    required for every joint, velocities for all or none.

    Args:
        source: path (``str`` or ``Path``), a mapping of arrays, or a :class:`Recording`.
        joint_names: names for the CSV name forms (default ``arm_joint_1`` …).

    Raises:
        LogError: a missing file or field, unreadable content, wrong shapes, non-finite values,
            times that do not increase; the message names the file and the field.
    """
    if isinstance(source, Recording):
        return _checked(source)
    if isinstance(source, Mapping):
        return _from_arrays(source, "<memory>")
    if not isinstance(source, (str, Path)):
        raise LogError(f"expected a path, a mapping of arrays or a Recording, got {type(source).__name__}")
    path = Path(source)
    if path.is_dir() and (path / "log.npz").is_file():
        path = path / "log.npz"
    if not path.is_file():
        raise LogError("no such log file", path)
    if path.suffix == ".npz":
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except (OSError, ValueError) as exc:
            raise LogError(f"not a readable .npz file: {exc}", path) from exc
        return _from_arrays(arrays, str(path))
    if path.suffix == ".csv":
        return _read_csv(path, joint_names)
    raise LogError(f"unknown log format {path.suffix!r}; expected .npz or .csv", path)


def _from_arrays(arrays: Mapping[str, Any], where: str) -> Recording:
    for key in ("t", "q", "tau"):
        if key not in arrays:
            raise LogError("missing field", where, key)
    try:
        t = np.asarray(arrays["t"], dtype=float)
        q = np.asarray(arrays["q"], dtype=float)
        tau = np.asarray(arrays["tau"], dtype=float)
        dq = None if arrays.get("dq") is None else np.asarray(arrays["dq"], dtype=float)
        noise = arrays.get("tau_noise_std")
        noise = None if noise is None else np.asarray(noise, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise LogError(f"not numeric: {exc}", where) from exc
    n = q.shape[1] if q.ndim == 2 else 0
    names = arrays.get("joint_names")
    names = tuple(str(s) for s in np.asarray(names).reshape(-1)) if names is not None else _names(n)
    return _checked(Recording(t, q, dq, tau, names, where, noise))


def _names(n: int) -> tuple[str, ...]:
    return tuple(f"arm_joint_{i}" for i in range(1, n + 1))


def _checked(r: Recording) -> Recording:
    """Shape, finiteness and time checks of a recording (LogError naming the field)."""
    where = r.source
    if r.t.ndim != 1 or r.t.size < 2:
        raise LogError(f"expected a vector of at least 2 sample times [s], got shape {r.t.shape}", where, "t")
    N = r.t.size
    if r.q.ndim != 2 or r.q.shape[0] != N or r.q.shape[1] < 1:
        raise LogError(f"expected positions [rad] of shape ({N}, n), got shape {r.q.shape}", where, "q")
    n = r.q.shape[1]
    for name, a, unit in (("dq", r.dq, "rad/s"), ("tau", r.tau, "N*m")):
        if a is not None and a.shape != (N, n):
            raise LogError(f"expected shape ({N}, {n}) [{unit}], got shape {a.shape}", where, name)
    for name, a in (("t", r.t), ("q", r.q), ("dq", r.dq), ("tau", r.tau)):
        if a is not None and not np.all(np.isfinite(a)):
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
            k, col = bad[0], (f", column {bad[1]}" if len(bad) > 1 else "")
            when = f" (t = {float(r.t[k])!r} s)" if name != "t" else ""
            raise LogError(f"non-finite value {float(a[bad])!r} at sample {k}{col}{when}", where, name)
    if not np.all(np.diff(r.t) > 0):
        k = int(np.flatnonzero(np.diff(r.t) <= 0)[0])
        raise LogError(f"sample times do not increase at sample {k + 1} ({r.t[k]!r} -> {r.t[k + 1]!r} s)",
                       where, "t")  # fmt: skip
    if len(r.joint_names) != n:
        raise LogError(f"expected {n} joint names, got {len(r.joint_names)}", where, "joint_names")
    if r.noise_std is not None and (r.noise_std.shape != (n,) or not np.all(np.isfinite(r.noise_std))
                                    or np.any(r.noise_std < 0)):  # fmt: skip
        raise LogError(f"expected {n} finite values >= 0 [N*m], got {r.noise_std}", where, "tau_noise_std")
    return r


def _read_csv(path: Path, joint_names: tuple[str, ...] | None) -> Recording:
    try:
        with path.open(newline="") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise LogError(f"not a readable CSV file: {exc}", path) from exc
    if len(rows) < 2:
        raise LogError("expected a header row and at least one data row", path)
    header = [h.strip() for h in rows[0]]
    col = {h: k for k, h in enumerate(header)}
    tcol = next((c for c in CSV_TIME if c in col), None)
    if tcol is None:
        raise LogError(f"no time column ({' or '.join(CSV_TIME)}); header: {header}", path, "t")
    names = joint_names or _names(max(len(header), 1))

    def column(kind: str, i: int) -> str | None:
        for form in CSV_COLUMNS[kind]:
            name = form.format(i=i, J=names[i - 1] if i <= len(names) else f"arm_joint_{i}")
            if name in col:
                return name
        return None

    n = 0
    while column("q", n + 1) is not None:
        n += 1
    if n == 0:
        raise LogError(f"no position column (q1 or {names[0]}_position); header: {header}", path, "q1")
    cols: dict[str, list[str | None]] = {k: [column(k, i) for i in range(1, n + 1)] for k in CSV_COLUMNS}
    for kind in ("tau", "q"):
        missing = [CSV_COLUMNS[kind][0].format(i=i + 1) for i, c in enumerate(cols[kind]) if c is None]
        if missing:
            raise LogError(f"missing column(s) {', '.join(missing)} (n = {n} joints)", path, missing[0])
    present = [c is not None for c in cols["dq"]]
    if any(present) and not all(present):
        missing = [f"dq{i + 1}" for i, p in enumerate(present) if not p]
        raise LogError(f"velocities must be given for all joints or none; missing {', '.join(missing)}",
                       path, missing[0])  # fmt: skip
    wanted = [tcol, *cols["q"], *(cols["dq"] if all(present) else []), *cols["tau"]]
    idx = [col[c] for c in wanted]  # type: ignore[index]
    data = np.empty((len(rows) - 1, len(idx)))
    for r, row in enumerate(rows[1:]):
        if len(row) < len(header):
            raise LogError(f"line {r + 2}: expected {len(header)} values, got {len(row)}", path)
        for c, k in enumerate(idx):
            try:
                data[r, c] = float(row[k])
            except ValueError:
                raise LogError(f"line {r + 2}: not a number: {row[k]!r}", path, wanted[c]) from None
    q = data[:, 1 : 1 + n]
    dq = data[:, 1 + n : 1 + 2 * n] if all(present) else None
    tau = data[:, -n:]
    return _checked(Recording(data[:, 0], q, dq, tau, tuple(names[:n]), str(path)))


def save_csv(recording: object, path: str | Path) -> Path:
    """Write a recording as the CSV that :func:`load_recording` reads (``t, q1.., dq1.., tau1..``).

    Numbers are written with 17 significant digits (exact round trip).
    """
    r = load_recording(recording)
    n = r.n
    header = ["t", *[f"q{i}" for i in range(1, n + 1)]]
    parts = [r.t[:, None], r.q]
    if r.dq is not None:
        header += [f"dq{i}" for i in range(1, n + 1)]
        parts.append(r.dq)
    header += [f"tau{i}" for i in range(1, n + 1)]
    parts.append(r.tau)
    path = Path(path)
    np.savetxt(path, np.hstack(parts), delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    return path


# --------------------------------------------------------------------------------------------
# signal processing
# --------------------------------------------------------------------------------------------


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


def _settings(cutoff, order, trim, decimate, coulomb_width, period: float) -> FilterSettings:
    """Checked settings, the defaults resolved for a sampling period [s]."""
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


def _period(t: np.ndarray) -> tuple[float, bool]:
    """(median period [s], uniform?)."""
    dt = np.diff(t)
    h = float(np.median(dt))
    return h, bool(np.max(np.abs(dt - h)) <= _UNIFORM * h)


def prepare(recording: object, settings: FilterSettings) -> Samples:
    """Resample (if needed), filter, differentiate and trim a recording (module docstring).

    Args:
        recording: anything :func:`load_recording` reads.
        settings: from :meth:`IdentificationResult.settings` or built by :func:`identify`.

    Raises:
        LogError: too few samples are left after trimming.
    """
    r = load_recording(recording)
    h, uniform = _period(r.t)
    t, q, dq, tau = r.t, r.q, r.dq, r.tau
    if not uniform:
        t = r.t[0] + h * np.arange(math.floor((r.t[-1] - r.t[0]) / h + 1e-9) + 1)
        q, tau = (scipy.interpolate.CubicSpline(r.t, x, axis=0)(t) for x in (r.q, r.tau))
        dq = None if r.dq is None else scipy.interpolate.CubicSpline(r.t, r.dq, axis=0)(t)
    need = max(_SG_WINDOW, 3 * settings.order * 2 + 1) + 1
    if t.size < need:
        raise LogError(f"too short: {t.size} samples, the filter needs at least {need}", r.source, "t")
    if settings.cutoff is not None:
        sos = scipy.signal.butter(settings.order, settings.cutoff, fs=1.0 / h, output="sos")
        pad = min(t.size - 1, math.ceil(3.0 / (settings.cutoff * h)))

        def lowpass(x: np.ndarray) -> np.ndarray:
            return scipy.signal.sosfiltfilt(sos, x, axis=0, padtype="odd", padlen=pad)
    else:

        def lowpass(x: np.ndarray) -> np.ndarray:
            return x

    def derivative(x: np.ndarray) -> np.ndarray:
        return scipy.signal.savgol_filter(x, _SG_WINDOW, _SG_DEGREE, deriv=1, delta=h, axis=0)

    qf = lowpass(q)
    dqf = derivative(qf) if dq is None else lowpass(dq)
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
                   not uniform)


def _regressors(model: pin.Model, s: Samples, every: int, w: float,
                filtered: bool) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Stacked joint-torque regressor (N n, 10 nb) and friction regressor (N n, 2n) of every
    ``every``-th sample; rows ordered sample by sample, joint by joint.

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


# --------------------------------------------------------------------------------------------
# log-Cholesky parametrisation
# --------------------------------------------------------------------------------------------


def log_cholesky(pi: object, item: str = "body") -> np.ndarray:
    """The log-Cholesky parameters θ (10,) of a body: the inverse of
    ``pinocchio.LogCholeskyParameters(θ).toDynamicParameters()``.

    The pseudo-inertia ``J = [[Σ, h], [hᵀ, m]]`` (``pinocchio.PseudoInertia``, Σ = ∫ r rᵀ dm) is
    factored as ``J = U Uᵀ`` with ``U`` upper triangular (the Cholesky factor of the reversed
    matrix); ``U = e^α [[e^d1, s12, s13, t1], [0, e^d2, s23, t2], [0, 0, e^d3, t3], [0, 0, 0, 1]]``
    gives θ = (α, d1, d2, d3, s12, s23, s13, t1, t2, t3) in Pinocchio's order.

    Args:
        pi: 10 dynamic parameters [kg, kg·m, kg·m²] (order of :data:`PARAMETER_NAMES`).
        item: the body's name, for the error.

    Raises:
        ParameterError: the body is not physical (its pseudo-inertia is not positive definite).
    """
    pi = np.asarray(pi, dtype=float).reshape(10)
    J = pin.PseudoInertia.FromDynamicParameters(pi).toMatrix()
    P = np.eye(4)[::-1]
    try:
        L = np.linalg.cholesky(P @ J @ P)
    except np.linalg.LinAlgError:
        raise ParameterError("not a physical body: its pseudo-inertia is not positive definite "
                             f"(eigenvalues {np.linalg.eigvalsh(J).tolist()})", item=item) from None
    U = P @ L @ P
    alpha = math.log(U[3, 3])
    U = U / U[3, 3]
    return np.array([alpha, *np.log(np.diag(U)[:3]), U[0, 1], U[1, 2], U[0, 2], *U[:3, 3]])


def _from_log_cholesky(theta: np.ndarray, nb: int, free: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """π (10 nb,) and the block-diagonal Jacobian ∂π/∂θ (10 nb, 10 nb) of nb bodies; the block
    of body ``free`` (if any) holds its dynamic parameters themselves (identity Jacobian)."""
    pi = np.empty(10 * nb)
    jac = np.zeros((10 * nb, 10 * nb))
    for b in range(nb):
        block = slice(10 * b, 10 * b + 10)
        if b == free:
            pi[block] = theta[block]
            jac[block, block] = np.eye(10)
            continue
        lc = pin.LogCholeskyParameters(theta[block])
        pi[block] = lc.toDynamicParameters()
        jac[block, block] = lc.calculateJacobian()
    return pi, jac


def _pseudo_inertia(pi10: np.ndarray) -> np.ndarray:
    return pin.PseudoInertia.FromDynamicParameters(np.asarray(pi10, dtype=float)).toMatrix()


def _gyration(p: np.ndarray) -> tuple[float, float]:
    """(mass [kg], radius of gyration about the joint origin [m]) of a body's parameters."""
    m = max(abs(float(p[0])), 1e-12)
    return m, math.sqrt(max(float(p[4] + p[6] + p[9]), 1e-12 * m) / (2.0 * m))


def _prior_scale(pi_nominal: np.ndarray) -> np.ndarray:
    """``D`` (10 nb,): 1 for the log-scales (α, d1..d3), 1/r [1/m] for the length-like entries
    (s12, s23, s13, t1..t3), r the body's nominal radius of gyration about its joint origin."""
    bodies = pi_nominal.reshape(-1, 10)
    return np.concatenate([[1.0, 1.0, 1.0, 1.0, *[1.0 / _gyration(p)[1]] * 6] for p in bodies])


def _parameter_scale(p: np.ndarray) -> np.ndarray:
    """Scale (10,) of a body's dynamic parameters: m, m r (×3), m r² (×6) [kg, kg·m, kg·m²]."""
    m, r = _gyration(p)
    return np.array([m, *[m * r] * 3, *[m * r * r] * 6])


# --------------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------------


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
    """

    t: np.ndarray
    tau_measured: np.ndarray
    tau_predicted: np.ndarray
    rms: np.ndarray
    rms_filtered: np.ndarray
    noise_std: np.ndarray | None
    model: str

    @property
    def ratio(self) -> np.ndarray | None:
        """``rms / noise_std`` per joint (None when the noise is not known)."""
        if self.noise_std is None:
            return None
        return self.rms / np.where(self.noise_std > 0, self.noise_std, np.nan)


class Consistency(NamedTuple):
    """The χ² test of the WLS estimate's physical consistency (module docstring).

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
    """What :func:`identify` found.  Torques in N·m; units of π: :data:`PARAMETER_UNITS`.

    Attributes:
        model: the kinematic model identified (its nominal inertias are the prior and start).
        base: the base-parameter structure (``π_b = base.regroup @ π``).
        base_values: WLS base parameters π_b (rank,) [units of their independent columns].
        base_stderr: their standard errors (rank,) (module docstring formula).
        friction: WLS ``[d; f]`` (2n,) [N·m·s/rad, N·m] (unconstrained: may be negative).
        friction_stderr: their standard errors (2n,).
        sigma: per-joint noise level of the weighted fit (n,) [N·m], on the filtered torques
            (the last weights were ``1/sigma``).
        residual_rms: per-joint RMS residual of the WLS fit on the filtered torques (n,) [N·m].
        physical: the physically consistent parameters π (10 nb,): every body has m > 0 and an
            inertia I ≻ 0 within the triangle inequality (and so has ``physical − known``, the
            identified part); joint frames, about the joint origins.
        physical_friction: its ``[d; f]`` (2n,), all ≥ 0.
        physical_residual_rms: per-joint RMS residual of the physical fit, filtered torques (n,).
        physical_status: the optimiser's message and its number of evaluations.
        consistency: :class:`Consistency` of the WLS estimate.
        condition: condition number of the weighted, column-scaled regressor ``[Y_b, Y_F]``.
        settings: the signal processing used (:meth:`predict` applies the same to other logs).
        n_samples: samples per joint in the fit.
        recording: the identification log (:attr:`training` evaluates the model on it).
        known: the known parts (10 nb,) held fixed in the physical fit (the gripper's share of
            body 5, :func:`gripper_parameters`; zeros when every body was identified whole).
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

    def physical_model(self) -> pin.Model:
        """A copy of :attr:`model` with the physical inertias, ``damping`` = d, ``friction`` = f."""
        m = dynamics.set_parameter_vector(self.model, self.physical, physical=True)
        n = self.n
        m.damping = self.physical_friction[:n].copy()
        m.friction = self.physical_friction[n:].copy()
        return m

    def predict(self, log: object, which: str = "physical") -> Evaluation:
        """Torques predicted along another log (its states filtered like the identification's).

        Args:
            log: anything :func:`load_recording` reads (the same joints).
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
        Y, F = _regressors(self.model, s, 1, self.settings.coulomb_width, filtered=False)
        n = self.n
        if which == "physical":
            phi = self.physical_friction
            rigid = Y @ self.physical
        else:
            phi = self.friction
            rigid = dynamics.base_regressor(Y, self.base) @ self.base_values
        tau = (rigid + F @ phi).reshape(-1, n)
        tau_f = tau + (s.coulomb - np.tanh(s.dq / self.settings.coulomb_width)) * phi[n:]
        rms = np.sqrt(np.mean((s.tau_raw - tau) ** 2, axis=0))
        rms_f = np.sqrt(np.mean((s.tau - tau_f) ** 2, axis=0))
        return Evaluation(s.t, s.tau_raw, tau, rms, rms_f, rec.noise_std, which)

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
            "friction_wls": {"damping": self.friction[:n].tolist(),
                             "damping_stderr": self.friction_stderr[:n].tolist(),
                             "coulomb": self.friction[n:].tolist(),
                             "coulomb_stderr": self.friction_stderr[n:].tolist()},
            "sigma_Nm": self.sigma.tolist(),
            "residual_rms_Nm": self.residual_rms.tolist(),
            "consistency": {**c._asdict(), "consistent": c.consistent},
            "physical": {"parameters": self.physical.tolist(),
                         "damping": self.physical_friction[:n].tolist(),
                         "coulomb": self.physical_friction[n:].tolist(),
                         "residual_rms_Nm": self.physical_residual_rms.tolist(),
                         "status": self.physical_status},
        }  # fmt: skip


def _body_labels(model: pin.Model) -> list[str]:
    """For each moving body, the name of the link frame its joint carries (e.g. arm_link_2)."""
    labels = []
    for j in range(1, model.njoints):
        names = [f.name for f in model.frames if f.parentJoint == j and f.type == pin.FrameType.BODY]
        labels.append(names[0] if names else model.names[j])
    return labels


def base_parameter_labels(model: pin.Model, base: dynamics.BaseParameters) -> list[str]:
    """A label per base parameter: ``<body>.<parameter>`` of its independent column, with
    ``(+k)`` when k other parameters are regrouped into it (e.g. ``arm_link_2.Izz (+4)``)."""
    bodies = _body_labels(model)
    out = []
    for i, col in enumerate(base.independent):
        others = int(np.count_nonzero(base.regroup[i])) - 1
        out.append(f"{bodies[col // 10]}.{PARAMETER_NAMES[col % 10]}" + (f" (+{others})" if others else ""))
    return out


# --------------------------------------------------------------------------------------------
# identification
# --------------------------------------------------------------------------------------------


def _per_joint(r: np.ndarray, n: int, dof: float) -> np.ndarray:
    """Per-joint residual standard deviation from stacked residuals (N n,)."""
    R = r.reshape(-1, n)
    return np.sqrt(np.sum(R * R, axis=0) / max(R.shape[0] - dof, 1.0))


class _WLS(NamedTuple):
    theta: np.ndarray  # (p,)
    stderr: np.ndarray  # (p,)
    sigma: np.ndarray  # (n,) [N·m]
    weights: np.ndarray  # (N n,) [1/(N·m)]
    s2: float
    condition: float


def _wls(A: np.ndarray, y: np.ndarray, n: int, iterations: int, where: str) -> _WLS:
    """OLS, then ``iterations`` re-weighted solves (module docstring)."""
    p = A.shape[1]
    col = np.linalg.norm(A, axis=0)
    if np.any(col == 0.0):
        raise LogError(f"the log does not excite regressor column(s) {np.flatnonzero(col == 0.0).tolist()}: "
                       "no torque depends on them", where)  # fmt: skip
    w = np.ones(A.shape[0])
    floor = 1e-15 * max(1.0, float(np.abs(y).max()))
    for it in range(iterations + 1):
        Aw = A * w[:, None] / col[None, :]
        z, _, rank, sv = np.linalg.lstsq(Aw, y * w, rcond=None)
        if rank < p:
            cond = sv[0] / sv[-1]
            raise LogError(f"the log does not excite the base parameters: the regressor has rank "
                           f"{rank} < {p} (condition {cond:.3g}); use an exciting trajectory",
                           where)  # fmt: skip
        theta = z / col
        sigma = np.maximum(_per_joint(y - A @ theta, n, p / n), floor)
        if it < iterations:
            w = np.tile(1.0 / sigma, A.shape[0] // n)
    rw = (y - A @ theta) * w
    s2 = float(rw @ rw) / max(A.shape[0] - p, 1)
    _, sv, Vt = np.linalg.svd(Aw, full_matrices=False)  # cov of z = s² (AwᵀAw)⁻¹
    se = np.sqrt(s2 * np.sum((Vt / sv[:, None]) ** 2, axis=0)) / col
    return _WLS(theta, se, sigma, w, s2, float(sv[0] / sv[-1]))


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

    See the module docstring for the model, the filter, the WLS, the physical fit and the test.

    Args:
        log: the excitation run: a ``.npz`` / ``.csv`` path, a mapping or a :class:`Recording`.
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
            identifies the rest of each body, :func:`gripper_parameters`): a parameter set
            (``"kuka"``, the default, ``"thesis"`` or a path) whose palm and locked fingers are
            body 5's known part; an explicit ``(10 nb,)`` vector [kg, kg·m, kg·m²]; or None to
            identify every body whole.
        base: a precomputed :func:`youbot_model.dynamics.base_parameters` of ``model``.

    Returns:
        :class:`IdentificationResult`.

    Raises:
        LogError: an unreadable, too short or non-exciting log, or a joint count ≠ ``model.nv``.
        OptionError: a bad option.
        ParameterError: ``physical=True`` and the WLS estimate is not physically consistent
            (the message names the body, :meth:`IdentificationResult.check_physical`).
    """
    rec = load_recording(log)
    if model is None:
        from youbot_model.description import load

        model = load("fixed").model
    if not isinstance(model, pin.Model):
        raise OptionError(f"model: expected a pinocchio.Model, got {type(model).__name__}")
    if rec.n != model.nv or model.nq != model.nv:
        raise LogError(f"expected {model.nv} joints (the model's), got {rec.n}", rec.source, "q")
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 0:
        raise OptionError(f"iterations: expected an integer >= 0, got {iterations!r}")
    eps = float(prior) if isinstance(prior, (int, float)) and not isinstance(prior, bool) else math.nan
    if not (math.isfinite(eps) and eps > 0.0):
        raise OptionError(f"prior: expected a weight > 0, got {prior!r}")
    known = _known(model, gripper)
    settings = _settings(cutoff, order, trim, decimate, coulomb_width, _period(rec.t)[0])
    s = prepare(rec, settings)
    n = model.nv
    Y, F = _regressors(model, s, settings.decimate, settings.coulomb_width, filtered=True)
    N = Y.shape[0] // n
    bp = base if base is not None else dynamics.base_parameters(model)
    A = np.hstack([dynamics.base_regressor(Y, bp), F])
    y = s.tau[:: settings.decimate].reshape(-1)
    if N * n <= 2 * A.shape[1]:
        raise LogError(f"too short: {N} samples per joint for {A.shape[1]} parameters "
                       f"(decimate = {settings.decimate})", rec.source, "t")  # fmt: skip
    wls = _wls(A, y, n, int(iterations), rec.source)
    r = bp.rank
    res_rms = np.sqrt(np.mean((y - A @ wls.theta).reshape(-1, n) ** 2, axis=0))
    red = _reduce(A, y, wls, bp)
    pi_phys, phi_phys, status = _physical_fit(model, red, wls.theta[r:], eps, known)
    x_phys = np.concatenate([bp.regroup @ pi_phys, phi_phys])
    phys_rms = np.sqrt(np.mean((y - A @ x_phys).reshape(-1, n) ** 2, axis=0))
    consistency = _consistency(model, bp, red, wls, pi_phys, phi_phys, eps, known)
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


def gripper_parameters(base_params: str | Path = "kuka") -> np.ndarray:
    """The gripper's share of the fixed arm's bodies (10 nb,) [kg, kg·m, kg·m²], joint frames.

    Body 5 of ``youbot_model.load("fixed", params=base_params)`` is ``arm_link_5`` merged with the
    palm and the two locked fingers; their share is body 5 minus the file's ``arm_link_5`` entry
    (Pinocchio's own merge, so it is exact); the other bodies have no gripper part (zeros).
    """
    from youbot_model.description import load

    model = load("fixed", params=base_params).model
    out = np.zeros(dynamics.n_parameters(model))
    link = load_params(base_params)["links"]["arm_link_5"]
    out[-10:] = dynamics.parameter_vector(model)[-10:] - _link_params(link)
    return out


def _known(model: pin.Model, gripper: object) -> np.ndarray:
    """The checked known parts (10 nb,) of :func:`identify`'s ``gripper`` argument."""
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


class _Reduced(NamedTuple):
    """The weighted data term reduced by QR: ``‖W (A x − y)‖² = ‖R_K π + R_f φ − c‖² + const``."""

    RK: np.ndarray  # (p, 10 nb): R_b[:, :rank] @ K
    Rf: np.ndarray  # (p, 2n)
    c: np.ndarray  # (p,)


def _reduce(A: np.ndarray, y: np.ndarray, wls: _WLS, bp: dynamics.BaseParameters) -> _Reduced:
    Q, R = np.linalg.qr(A * wls.weights[:, None], mode="reduced")
    return _Reduced(R[:, : bp.rank] @ bp.regroup, R[:, bp.rank :], Q.T @ (y * wls.weights))


def _physical_fit(model: pin.Model, red: _Reduced, phi_wls: np.ndarray, eps: float, known: np.ndarray,
                  free: int | None = None, max_nfev: int | None = None) -> tuple[np.ndarray, np.ndarray, str]:
    """The log-Cholesky fit (module docstring); returns (π, [d; f], status).

    Body b is ``known_b + π(θ_b)``.  ``free``: a body whose 10 parameters are fitted whole as plain
    (unconstrained, possibly non-physical) numbers instead, with the prior
    ``ε (π_b − π_b,nom) / scale`` (used to find which body makes an estimate inconsistent)."""  # fmt: skip
    n, nb = model.nv, model.njoints - 1
    P = 10 * nb
    pi_nom = dynamics.parameter_vector(model)
    known = known.copy()
    labels = _body_labels(model)
    theta0 = np.concatenate([log_cholesky((pi_nom - known)[10 * b : 10 * b + 10], labels[b])
                             for b in range(nb)])  # fmt: skip
    D = eps * _prior_scale(pi_nom - known)
    if free is not None:
        fb = slice(10 * free, 10 * free + 10)
        theta0[fb], known[fb] = pi_nom[fb], 0.0
        D[fb] = eps / _parameter_scale(pi_nom[fb])
    prior_jac = np.hstack([np.diag(D), np.zeros((P, 2 * n))])

    def params(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pi, jac = _from_log_cholesky(x[:P], nb, free)
        return pi + known, jac

    def residual(x: np.ndarray) -> np.ndarray:
        pi, _ = params(x)
        return np.concatenate([red.RK @ pi + red.Rf @ (x[P:] ** 2) - red.c, D * (x[:P] - theta0)])

    def jacobian(x: np.ndarray) -> np.ndarray:
        _, jac = params(x)
        return np.vstack([np.hstack([red.RK @ jac, red.Rf * (2.0 * x[P:])[None, :]]), prior_jac])

    psi0 = np.sqrt(np.maximum(phi_wls, 1e-3 * max(float(np.abs(phi_wls).max()), 1e-6)))
    options = dict(_FIT, max_nfev=max_nfev or _FIT["max_nfev"])
    sol = scipy.optimize.least_squares(residual, np.concatenate([theta0, psi0]), jac=jacobian, method="lm",
                                       x_scale="jac", **options)  # fmt: skip
    pi, _ = params(sol.x)
    return pi, sol.x[P:] ** 2, f"{sol.message} ({sol.nfev} evaluations)"


def _distance2(red: _Reduced, wls: _WLS, pi: np.ndarray, phi: np.ndarray) -> float:
    """``d²`` of the module docstring: ``‖R_b (x − x̂)‖² / s²`` (R_b x̂ = c, R_b square)."""
    v = red.RK @ pi + red.Rf @ phi - red.c
    return float(v @ v) / wls.s2


def _consistency(model: pin.Model, bp: dynamics.BaseParameters, red: _Reduced, wls: _WLS, pi: np.ndarray,
                 phi: np.ndarray, eps: float, known: np.ndarray) -> Consistency:  # fmt: skip
    """The χ² test of the module docstring; when it fails, the body whose release (its
    parameters unconstrained, the others kept physical) brings ``d²`` lowest."""
    d2 = _distance2(red, wls, pi, phi)
    p = bp.rank + 2 * model.nv
    threshold = float(scipy.stats.chi2.ppf(CONSISTENCY_LEVEL, p))
    z = (np.concatenate([bp.regroup @ pi, phi]) - wls.theta) / wls.stderr
    k = int(np.argmax(np.abs(z)))
    joints = list(model.names)[1:]
    if k < bp.rank:
        worst = base_parameter_labels(model, bp)[k]
    else:
        j = k - bp.rank
        worst = f"{joints[j % model.nv]}.{'d' if j < model.nv else 'f'}"
    body, body_d2 = None, None
    if d2 > threshold:
        released = []
        for b in range(model.njoints - 1):
            pi_b, phi_b, _ = _physical_fit(model, red, wls.theta[bp.rank :], eps, known, free=b, max_nfev=200)
            released.append(_distance2(red, wls, pi_b, phi_b))
        b = int(np.argmin(released))
        body, body_d2 = _body_labels(model)[b], released[b]
    return Consistency(d2, threshold, p, worst, float(z[k]), body, body_d2)


# --------------------------------------------------------------------------------------------
# write-back
# --------------------------------------------------------------------------------------------


def _inertial(pi10: np.ndarray) -> dict[str, Any]:
    """A parameter-file link entry {mass [kg], com [m], inertia about the COM [kg·m²]}."""
    I = pin.Inertia.FromDynamicParameters(np.asarray(pi10, dtype=float))
    c, Ic = I.lever, I.inertia
    return {"mass": float(I.mass), "com": [float(v) for v in c],
            "inertia": [float(Ic[0, 0]), float(Ic[0, 1]), float(Ic[0, 2]), float(Ic[1, 1]), float(Ic[1, 2]),
                        float(Ic[2, 2])]}  # fmt: skip


def _link_params(entry: Mapping[str, Any]) -> np.ndarray:
    """Dynamic parameters (10,) of a parameter-file link entry, in the link frame."""
    com = np.asarray(entry["com"], dtype=float)
    return pin.Inertia(float(entry["mass"]), com, inertia_matrix(entry["inertia"])).toDynamicParameters()


def _physical_with_margin(pi10: np.ndarray) -> bool:
    J = _pseudo_inertia(pi10)
    ev = np.linalg.eigvalsh(J)
    if not (pi10[0] > 0 and ev[0] > 1e-9 * ev[-1]):
        return False
    try:
        check_inertia(pin.Inertia.FromDynamicParameters(pi10).inertia, "body")
    except ParameterError:
        return False
    return True


def write_params(result: IdentificationResult, path: str | Path, base_params: str | Path = "kuka") -> Path:
    """Write the identified physical robot as a parameter file (layout of ``urdf/params/kuka.yaml``).

    Everything is copied from ``base_params`` (kinematics, limits, gripper, base) except:

    * ``links.arm_link_i`` (i = 1..4): mass, centre of mass [m] and inertia about it [kg·m²] of
      the identified body i (body i is arm_link_i alone);
    * ``links.arm_link_5``: the identified body 5 (arm_link_5 + palm + locked fingers) minus the
      base file's gripper share.  When the gripper was the known part of the fit (``identify``'s
      default ``gripper="kuka"`` with ``base_params="kuka"``), that is the identified
      ``arm_link_5`` itself, a physical link by construction, and the gripper is the base file's.
      Otherwise (body 5 identified whole) the remainder may not be a physical link: the gripper
      keeps its geometry but its palm and finger masses are scaled by a factor ``s`` (its
      inertias, boxes of fixed size, scale with them): ``s = 1`` when the remainder is physical,
      else half the largest factor that leaves a physical remainder (``scipy.linalg.eigh`` of the
      pseudo-inertias); ``identification.gripper_mass_scale`` records ``s``;
    * ``joints.arm_joint_i``: ``damping`` = d_i, ``friction`` = f_i of the physical fit;
    * ``name``, ``about`` and an ``identification`` section (source, settings, RMS).

    ``arm_link_0`` and the base are not identifiable on the fixed arm and are kept.  So
    ``youbot_model.load("fixed", params=path).model`` has exactly the identified inertias
    (:func:`youbot_model.dynamics.parameter_vector` equal to ``result.physical``) and friction.

    Args:
        result: from :func:`identify` on the fixed-base arm (5 joints, gripper mounted).
        path: the ``.yaml`` file to write.
        base_params: the parameter set to copy (``"kuka"``, ``"thesis"`` or a path); its
            kinematics must be those of ``result.model``.

    Returns:
        The path written.

    Raises:
        OptionError: ``path`` is not a ``.yaml`` file name, or ``base_params`` describes another
            arm (different joint placements) than the one identified.
        ParameterError: an identified body cannot be written as a physical link.
    """
    from youbot_model.description import load

    path = Path(path)
    if path.suffix not in (".yaml", ".yml"):
        raise OptionError(f"path: expected a .yaml file name (what load(params=...) accepts), "
                          f"got {str(path)!r}")
    model = result.model
    nominal = load("fixed", params=base_params).model
    if nominal.njoints != model.njoints or any(
        not nominal.jointPlacements[j].isApprox(model.jointPlacements[j], 1e-12)
        for j in range(1, model.njoints)
    ):
        raise OptionError(f"base_params {base_params!r} describes another arm than the identified model "
                          "(joint placements differ)")  # fmt: skip
    data = copy.deepcopy(load_params(base_params))
    nb = model.njoints - 1
    links = [f"arm_link_{i}" for i in range(1, nb + 1)]
    if nb != len(ARM_LINK_NAMES) - 1:
        raise OptionError(f"write_params: expected the 5-joint arm, got {nb} bodies")
    pi = result.physical
    for b, link in enumerate(links[:-1]):
        data["links"][link] = _inertial(pi[10 * b : 10 * b + 10])
    # body 5 = arm_link_5 + gripper share (palm + fingers, fixed to it in the locked model)
    last = 10 * (nb - 1)
    gripper = dynamics.parameter_vector(nominal)[last:] - _link_params(data["links"][links[-1]])
    body = pi[last:]
    scale = 1.0
    known_gripper = np.allclose(result.known[last:], gripper, rtol=1e-12, atol=1e-15)
    if not known_gripper and not _physical_with_margin(body - gripper):
        if np.allclose(gripper, 0.0):
            raise ParameterError("identified body is not a physical link", item=links[-1])
        lam = scipy.linalg.eigh(_pseudo_inertia(gripper), _pseudo_inertia(body), eigvals_only=True)
        scale = 0.5 / float(lam.max()) if lam.max() > 0 else 1.0
        scale = min(scale, 1.0)
    rest = body - scale * gripper
    if not known_gripper and not _physical_with_margin(rest):
        raise ParameterError("identified body minus the gripper is not a physical link", item=links[-1])
    data["links"][links[-1]] = _inertial(rest)
    if scale != 1.0:
        data["gripper"]["palm"]["mass"] = float(data["gripper"]["palm"]["mass"]) * scale
        data["gripper"]["finger"]["mass"] = float(data["gripper"]["finger"]["mass"]) * scale
    n = model.nv
    for i, jname in enumerate(model.names[1:]):
        data["joints"][jname]["damping"] = float(result.physical_friction[i])
        data["joints"][jname]["friction"] = float(result.physical_friction[n + i])
    data["name"] = path.stem
    data["about"] = f"identified from {result.source} (everything else from {params_path(base_params).name})"
    data["identification"] = {
        "source": result.source,
        "base_params": str(base_params),
        "settings": {k: v for k, v in result.settings._asdict().items()},
        "gripper_mass_scale": scale,
        "physical_residual_rms_Nm": [float(v) for v in result.physical_residual_rms],
    }
    header = ("# youBot parameters identified by youbot_model.identify (tools/identify.py).  SI units: m,\n"
              "# rad, kg, kg*m^2, N*m, N*m*s/rad.  Links arm_link_1..5 and the joints' damping and friction\n"
              "# are identified; everything else is copied from the base parameter set.\n")  # fmt: skip
    text = header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110)
    path.write_text(text)
    try:
        load_params(path)
    except YoubotError:
        path.unlink()
        raise
    return path


# --------------------------------------------------------------------------------------------
# synthetic data (the acceptance experiment)
# --------------------------------------------------------------------------------------------


def perturbed_robot(model: pin.Model, fraction: float, seed: int = 0) -> pin.Model:
    """A "true" robot: :func:`youbot_model.perturb.perturbed_model` (mass, lever and inertia of
    every body scaled by seeded factors in [1 − fraction, 1 + fraction]) with its viscous and
    Coulomb friction scaled the same way (seeded by ``seed + 1000``)."""
    from youbot_model.perturb import perturbed_model

    true = perturbed_model(model, fraction, seed)
    rng = np.random.default_rng(seed + 1000)
    p = float(fraction)
    true.damping = model.damping * rng.uniform(1 - p, 1 + p, model.nv)
    true.friction = model.friction * rng.uniform(1 - p, 1 + p, model.nv)
    return true


def synthetic_log(
    model: pin.Model,
    reference: Any,
    duration: float,
    rate: float = 1000.0,
    noise: float = 0.01,
    seed: int = 0,
    coulomb_width: float = COULOMB_WIDTH,
) -> dict[str, np.ndarray]:
    """Inverse-dynamics data of ``model`` along a joint trajectory, with Gaussian torque noise.

    ``τ = RNEA(q, q̇, q̈) + d ⊙ q̇ + f ⊙ tanh(q̇/w) + ε``, ``ε ~ N(0, (noise · effort_j)²)``
    independent per sample and joint, with ``d, f = model.damping, model.friction`` and the
    effort limits ``model.effortLimit`` [N·m].

    Args:
        model: the true robot.
        reference: a joint trajectory with ``sample_many(times) -> (q, dq, ddq)`` (e.g.
            ``control.experiments.scenarios.frantic_reference(model, seed)``).
        duration: length [s]; rate: sampling rate [Hz].
        noise: noise standard deviation as a fraction of each joint's effort limit.
        seed: seed of the noise.

    Returns:
        A log mapping (``numpy.savez`` it, or pass it to :func:`identify`): ``t``, ``q``, ``dq``,
        ``tau``, ``tau_noise_std`` (n,) [N·m], ``effort_limit``, ``joint_names``.
    """
    if not (math.isfinite(duration) and duration > 0 and math.isfinite(rate) and rate > 0):
        raise OptionError(f"duration, rate: expected positive numbers, got {duration!r}, {rate!r}")
    if not (math.isfinite(noise) and noise >= 0):
        raise OptionError(f"noise: expected a fraction >= 0, got {noise!r}")
    t = np.arange(round(duration * rate) + 1) / rate
    q, dq, ddq = reference.sample_many(t)
    data = model.createData()
    tau = np.array([dynamics.inverse_dynamics(model, data, a, b, c)
                    for a, b, c in zip(q, dq, ddq, strict=True)])  # fmt: skip
    tau += model.damping * dq + model.friction * np.tanh(dq / coulomb_width)
    std = noise * np.asarray(model.effortLimit, dtype=float)
    tau += np.random.default_rng(seed).standard_normal(tau.shape) * std
    return {"t": t, "q": np.asarray(q), "dq": np.asarray(dq), "tau": tau, "tau_noise_std": std,
            "effort_limit": np.asarray(model.effortLimit, dtype=float),
            "joint_names": np.array(list(model.names)[1:])}  # fmt: skip
