"""Periodic joint references that start and end at rest: a rest-to-rest Fourier series, a table.

:class:`FourierExcitation` — the finite Fourier series of Swevers, Ganseman, Tükel, De Schutter
and Van Brussel (1997, "Optimal robot excitation and identification") per joint, with the two
conditions ``q̇(0) = q̈(0) = 0`` built in, so that a driver can start it from rest at ``q(0)`` and
repeat it period after period (the optimal excitation of
:mod:`control.core.trajectories.design` is one).

:class:`TabulatedTrajectory` — a reference tabulated at sample times (one period, first and last
row the same state), interpolated by cubic Hermite polynomials and repeated periodically;
:func:`write_trajectory` writes the CSV that :func:`load_trajectory` reads (and that
``youbot simulate frantic --trajectory FILE.csv`` or a real arm's driver plays).

Units: SI, ``q`` [rad] (m for a prismatic joint), ``q̇`` [rad/s], ``q̈`` [rad/s²], ``t`` [s].
Both return :class:`~control.core.trajectories.samples.JointSample` (one time, or (N, n) fields
for many).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from control.core.trajectories.checks import as_time, as_times
from control.core.trajectories.samples import JointSample
from youbot_model.exceptions import LogError, ShapeError
from youbot_model.files import atomic_path
from youbot_model.validation import as_matrix, as_positive, as_vector

__all__ = ["PERIODIC_TOL", "FourierExcitation", "TabulatedTrajectory", "load_trajectory", "trajectory_header",
           "write_trajectory"]  # fmt: skip

#: Relative tolerance [1] to which the last row of a periodic table must repeat its first (per
#: column group, relative to the group's largest magnitude and at least 1).
PERIODIC_TOL = 1e-6


class FourierExcitation:
    """A finite Fourier series per joint that starts (and every period ends) at rest.

    With base pulsation ``ω_f = 2π/T`` and ``ω_l = l ω_f`` (``l = 1..L``), joint ``i`` follows
    Swevers et al. (1997)

    .. math::

        q_i(t) = q_{0,i} + \\sum_{l=1}^{L} \\frac{a_{il}}{ω_l} \\sin ω_l t
                 - \\frac{b_{il}}{ω_l} \\cos ω_l t, \\qquad
        \\dot q_i = \\sum_l a_{il} \\cos ω_l t + b_{il} \\sin ω_l t, \\qquad
        \\ddot q_i = \\sum_l -a_{il} ω_l \\sin ω_l t + b_{il} ω_l \\cos ω_l t

    (``q0`` is the mean position over a period).  At rest at t = 0 (and so at every multiple of
    T) means ``Σ_l a_il = 0`` and ``Σ_l l b_il = 0``: :meth:`rest_to_rest` eliminates ``a_i1`` and
    ``b_i1`` by them.  The constructor takes any coefficients; :attr:`rest_error` says how far
    they are from rest.

    Args:
        q0: the offsets (n,) [rad or m].
        a, b: the coefficients (n, L) [rad/s or m/s].
        period: T > 0 [s].

    Raises:
        ShapeError, NonFiniteError: malformed arrays.  OptionError: a bad period.
    """

    def __init__(self, q0: object, a: object, b: object, period: float):
        q0a = np.asarray(q0, dtype=np.float64) if isinstance(q0, (list, tuple, np.ndarray)) else None
        if q0a is None or q0a.ndim != 1 or q0a.size == 0:
            raise ShapeError(f"q0: expected a non-empty vector of offsets [rad or m], got {q0!r:.80}")
        n = q0a.size
        self.q0 = as_vector(q0, n, "q0", "rad or m")
        shape = np.shape(a) if isinstance(a, (list, tuple, np.ndarray)) else ()
        L = shape[1] if len(shape) == 2 else 0
        if L < 1:
            raise ShapeError(f"a: expected an (n, L) matrix of coefficients [rad/s], got shape {shape}")
        self.a = as_matrix(a, (n, L), "a", "rad/s or m/s")
        self.b = as_matrix(b, (n, L), "b", "rad/s or m/s")
        self.period = as_positive(period, "period", "s")
        #: base pulsation ω_f = 2π/T [rad/s]
        self.omega_f = 2.0 * math.pi / self.period
        self._wl = self.omega_f * np.arange(1, L + 1)  # (L,) [rad/s]
        self._A, self._B = self.a / self._wl, self.b / self._wl  # (n, L) [rad]
        self._Aw, self._Bw = self.a * self._wl, self.b * self._wl  # (n, L) [rad/s²]

    @classmethod
    def rest_to_rest(cls, q0: object, a: object, b: object, period: float) -> FourierExcitation:
        """The series from its free coefficients: ``a``, ``b`` (n, L − 1) are ``a_il, b_il`` of
        ``l = 2..L``; ``a_i1 = −Σ_{l≥2} a_il`` and ``b_i1 = −Σ_{l≥2} l b_il`` put it at rest at
        t = 0 (L ≥ 2: one harmonic alone cannot start at rest and move)."""
        try:
            a2, b2 = (np.atleast_2d(np.asarray(x, dtype=np.float64)) for x in (a, b))
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"a, b: expected two (n, L - 1) matrices of numbers [rad/s]: {exc}") from exc
        if a2.ndim != 2 or a2.shape != b2.shape or a2.shape[1] < 1:
            raise ShapeError(f"a, b: expected two (n, L - 1) matrices with L >= 2, got shapes "
                             f"{a2.shape}, {b2.shape}")  # fmt: skip
        ls = np.arange(2, a2.shape[1] + 2)
        a_full = np.hstack([-a2.sum(axis=1, keepdims=True), a2])
        b_full = np.hstack([-(b2 * ls).sum(axis=1, keepdims=True), b2])
        return cls(q0, a_full, b_full, period)

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.q0.size

    @property
    def harmonics(self) -> int:
        """Number of harmonics L."""
        return self.a.shape[1]

    @property
    def rest_error(self) -> float:
        """``max(|q̇(0)|, |q̈(0)| / ω_f)`` [rad/s]: 0 (to rounding) for a rest-to-rest series."""
        return float(max(np.abs(self.a.sum(axis=1)).max(), np.abs(self._Bw.sum(axis=1)).max() / self.omega_f))

    def scaled(self, k: float) -> FourierExcitation:
        """The series with its motion about ``q0`` scaled by ``k`` (``q0 + k (q − q0)``; velocity
        and acceleration times ``k``); rest at t = 0 is kept."""
        return FourierExcitation(self.q0, k * self.a, k * self.b, self.period)

    def _eval(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ph = t[:, None] * self._wl[None, :]  # (N, L)
        sn, cs = np.sin(ph), np.cos(ph)
        q = self.q0 + sn @ self._A.T - cs @ self._B.T
        return q, cs @ self.a.T + sn @ self.b.T, cs @ self._Bw.T - sn @ self._Aw.T

    def sample(self, t: float) -> JointSample:
        """The joint state at time ``t`` [s] (any t: the series is periodic)."""
        q, dq, ddq = self._eval(np.array([as_time(t)]))
        return JointSample(q[0], dq[0], ddq[0])

    def sample_many(self, times: object) -> JointSample:
        """:meth:`sample` at many times (N,) [s]: fields (N, n)."""
        return JointSample(*self._eval(as_times(times)))


class TabulatedTrajectory:
    """A joint reference tabulated over one period, repeated periodically.

    Between two rows ``k, k+1`` (``s = (t − t_k)/h``, ``h = t_{k+1} − t_k``) ``q`` is the cubic
    Hermite polynomial of ``(q_k, q̇_k, q_{k+1}, q̇_{k+1})``, ``q̇`` that of ``(q̇, q̈)`` and ``q̈``
    the straight line (all three exact at the rows; errors O(h⁴), O(h⁴), O(h²)).  The period is
    ``T = t_last − t_first``; a time outside ``[t_first, t_last]`` is taken modulo T (so before
    ``t_first`` too).  The last row must repeat the first (:data:`PERIODIC_TOL`).

    Args:
        t: strictly increasing sample times (N,) [s], N ≥ 2.
        q, dq, ddq: the states (N, n) [rad, rad/s, rad/s²].
        source: the file the table came from, for the messages.

    Attributes:
        period: T [s]; q0: the first row's positions (n,) [rad].

    Raises:
        LogError: a malformed table (the message names ``source``).
    """

    def __init__(self, t: object, q: object, dq: object, ddq: object, source: str | Path | None = None):
        self.source = None if source is None else str(source)
        try:
            self.t = np.asarray(t, dtype=np.float64)
            self.q, self.dq, self.ddq = (np.asarray(x, dtype=np.float64) for x in (q, dq, ddq))
        except (TypeError, ValueError) as exc:
            raise LogError(f"expected numbers: {exc}", self.source) from exc
        N = self.t.size
        if self.t.ndim != 1 or N < 2:
            raise LogError(f"expected at least 2 rows of samples, got {N}", self.source)
        if self.q.ndim != 2 or self.q.shape[0] != N or self.q.shape[1] < 1 or \
                self.dq.shape != self.q.shape or self.ddq.shape != self.q.shape:  # fmt: skip
            raise LogError(f"expected q, dq, ddq of shape ({N}, n), got {self.q.shape}, {self.dq.shape}, "
                           f"{self.ddq.shape}", self.source)  # fmt: skip
        for name, x in (("t", self.t), ("q", self.q), ("dq", self.dq), ("ddq", self.ddq)):
            bad = np.flatnonzero(~np.all(np.isfinite(x.reshape(N, -1)), axis=1))
            if bad.size:
                raise LogError(f"non-finite value in data row {int(bad[0]) + 1}", self.source, name)
        h = np.diff(self.t)
        if np.any(h <= 0.0):
            k = int(np.flatnonzero(h <= 0.0)[0])
            raise LogError(f"times must increase strictly: data row {k + 2} has t = {self.t[k + 1]!r} s "
                           f"after {self.t[k]!r} s", self.source, "t")  # fmt: skip
        for name, x in (("q", self.q), ("dq", self.dq), ("ddq", self.ddq)):
            gap = np.abs(x[-1] - x[0])
            scale = max(1.0, float(np.abs(x).max()))
            if np.any(gap > PERIODIC_TOL * scale):
                j = int(np.argmax(gap))
                raise LogError(f"not one period: the last row must repeat the first, but joint {j + 1} "
                               f"differs by {gap[j]:.3g} (tolerance {PERIODIC_TOL * scale:.3g})", self.source,
                               name)  # fmt: skip
        self.period = float(self.t[-1] - self.t[0])
        self.q0 = self.q[0].copy()
        self._h = h

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.q.shape[1]

    def _eval(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t0 = self.t[0]
        tau = t0 + np.mod(times - t0, self.period)
        k = np.clip(np.searchsorted(self.t, tau, side="right") - 1, 0, self.t.size - 2)
        h = self._h[k][:, None]
        s = ((tau - self.t[k]) / self._h[k])[:, None]
        s2, s3 = s * s, s * s * s
        h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, 3 * s2 - 2 * s3, s3 - s2

        def hermite(y: np.ndarray, m: np.ndarray) -> np.ndarray:
            return h00 * y[k] + h10 * h * m[k] + h01 * y[k + 1] + h11 * h * m[k + 1]

        ddq = (1.0 - s) * self.ddq[k] + s * self.ddq[k + 1]
        return hermite(self.q, self.dq), hermite(self.dq, self.ddq), ddq

    def sample(self, t: float) -> JointSample:
        """The interpolated joint state at ``t`` [s] (periodic beyond the table)."""
        q, dq, ddq = self._eval(np.array([as_time(t)]))
        return JointSample(q[0], dq[0], ddq[0])

    def sample_many(self, times: object) -> JointSample:
        """:meth:`sample` at many times (N,) [s]: fields (N, n)."""
        return JointSample(*self._eval(as_times(times)))


def trajectory_header(n: int) -> list[str]:
    """The CSV columns of an ``n``-joint table: ``t, q1..qn, dq1..dqn, ddq1..ddqn``."""
    return ["t", *(f"{p}{i}" for p in ("q", "dq", "ddq") for i in range(1, n + 1))]


def write_trajectory(path: str | Path, times: object, sample: JointSample) -> Path:
    """Write the table ``t, q1..qn, dq1..dqn, ddq1..ddqn`` (header row, SI) atomically.

    The numbers are written with 17 significant digits, so reading them back gives the same
    doubles (a sample inside a limit stays inside).

    Args:
        path: the CSV file (its folder is created).
        times: (N,) [s]; sample: the states at ``times``, fields (N, n).
    """
    ts = as_times(times)
    q, dq, ddq = (np.asarray(x, dtype=np.float64) for x in sample)
    if q.ndim != 2 or q.shape[0] != ts.size or dq.shape != q.shape or ddq.shape != q.shape:
        raise ShapeError(f"sample: expected fields of shape ({ts.size}, n), got {q.shape}, {dq.shape}, "
                         f"{ddq.shape}")  # fmt: skip
    buf = io.StringIO()
    buf.write(",".join(trajectory_header(q.shape[1])) + "\n")
    np.savetxt(buf, np.column_stack([ts, q, dq, ddq]), fmt="%.17g", delimiter=",")
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(buf.getvalue())
    return path


def load_trajectory(path: str | Path) -> TabulatedTrajectory:
    """Read a table written by :func:`write_trajectory` (or by hand: the same header and columns).

    Raises:
        LogError: the file is missing or unreadable, has another header, a row of another length
            or a value that is not a finite number, times that do not increase, or a last row that
            does not repeat the first (the message names the file and the row or column).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise LogError(f"cannot read the trajectory: {exc.strerror if isinstance(exc, OSError) else exc}",
                       path) from exc  # fmt: skip
    rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
    if not rows:
        raise LogError("empty file: expected a header row t, q1..qn, dq1..dqn, ddq1..ddqn", path)
    header = [c.strip() for c in rows[0]]
    n = (len(header) - 1) // 3
    if n < 1 or header != trajectory_header(n):
        raise LogError(f"expected the header t, q1..qn, dq1..dqn, ddq1..ddqn, got "
                       f"{','.join(header)[:120]!r}", path)  # fmt: skip
    data = np.empty((len(rows) - 1, 1 + 3 * n))
    for k, row in enumerate(rows[1:]):
        if len(row) != 1 + 3 * n:
            raise LogError(f"data row {k + 1} has {len(row)} values, expected {1 + 3 * n}", path)
        try:
            data[k] = [float(c) for c in row]
        except ValueError as exc:
            raise LogError(f"data row {k + 1}: {exc}", path) from exc
    if data.shape[0] < 2:
        raise LogError(f"expected at least 2 data rows, got {data.shape[0]}", path)
    q, dq, ddq = data[:, 1 : 1 + n], data[:, 1 + n : 1 + 2 * n], data[:, 1 + 2 * n :]
    return TabulatedTrajectory(data[:, 0], q, dq, ddq, source=path)

