"""Optimal periodic excitation for identification, in the manner of Swevers et al. (1997).

:func:`design_excitation` chooses the coefficients of a rest-to-rest finite Fourier series
(:class:`~control.core.trajectories.periodic.FourierExcitation`: L harmonics of ``ω_f = 2π/T``
per joint plus an offset ``q0``, ``q̇(0) = q̈(0) = 0``) that make the identification best
conditioned.  Objective: the condition number of the stacked base-parameter regressor with the
friction columns, the matrix ``youbot identify`` solves (:mod:`youbot_model.identify.wls`),

.. math::

    A = \\begin{bmatrix} Y_b(q_1, \\dot q_1, \\ddot q_1) & Y_F(\\dot q_1) \\\\ \\vdots & \\vdots \\\\
        Y_b(q_N, \\dot q_N, \\ddot q_N) & Y_F(\\dot q_N) \\end{bmatrix}, \\quad
    Y_F(\\dot q) = [\\operatorname{diag} \\dot q, \\operatorname{diag} \\tanh(\\dot q / w)], \\quad
    κ = \\operatorname{cond}(A\\, D^{-1}), \\; D = \\operatorname{diag} \\lVert A_{:,c} \\rVert

(columns scaled to unit norm, ``w`` = :data:`COULOMB_WIDTH`, samples over one period), under
the constraints, at every sample ``t_k`` and joint ``i``,

.. math::

    \\underline q_i \\le q_i(t_k) \\le \\overline q_i, \\quad |\\dot q_i| \\le \\dot q_{\\max,i},
    \\quad |\\ddot q_i| \\le \\ddot q_{\\max,i}, \\quad
    |τ_{0,i} + d_i \\dot q_i| + f_i \\le τ_{\\max,i}, \\quad
    τ_0 = M(q) \\ddot q + C(q, \\dot q) \\dot q + g(q)

(:class:`~control.core.trajectories.excitation_limits.DesignLimits`: the URDF's position limits
less a margin, velocity and acceleration bounds, a fraction of the effort limits; the nominal
model's inverse dynamics plus its viscous friction and its Coulomb friction at its worst sign,
which also covers a stiction break-away at a reversal).  The optimiser is SciPy's SLSQP on
``log κ`` with the constraints at a coarse grid of the period, from the best few of the random
excitations below, for a bounded number of iterations.  Then the limits are made to hold
*exactly* on every sample of the output grid (``rate`` samples per second over one period, both
ends included): the motion about ``q0`` is shrunk by the largest factor ``k ≤ 1`` at which every
sample is inside every limit
(:func:`~control.core.trajectories.excitation_limits.fit_into_limits`; the kinematic limits
scale linearly, the effort by bisection), and the result is checked again
(:meth:`ExcitationDesign.check`).  Between the output samples nothing is guaranteed (at 1 kHz
the overshoot is of the order of 1e-7 of a limit).

The comparison (:func:`random_excitation`): series of the same period and harmonics with
standard normal coefficients, at rest at t = 0 around the same centre, scaled as large as the
same limits allow (effort included); :attr:`ExcitationDesign.random_condition` is the median of
their condition numbers.

Units: SI (rad, rad/s, rad/s², N·m, s).  The model must have one coordinate per joint
(``nq == nv``: revolute and prismatic joints; an infinite position limit is taken π from the
neutral position).  Imports Pinocchio and SciPy (not re-exported by
:mod:`control.core.trajectories`).
"""

from __future__ import annotations

import json
import math
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import scipy.optimize

from control.core.trajectories.excitation_limits import (
    DesignLimits,
    LimitMargins,
    design_limits,
    fit_into_limits,
    limit_margins,
)
from control.core.trajectories.periodic import FourierExcitation, write_trajectory
from control.core.trajectories.samples import JointSample
from youbot_model import dynamics
from youbot_model.exceptions import OptionError
from youbot_model.files import atomic_write_text
from youbot_model.validation import as_positive, as_seed, as_vector, is_integer

__all__ = [
    "COULOMB_WIDTH",
    "DesignLimits",
    "ExcitationDesign",
    "LimitMargins",
    "design_excitation",
    "design_limits",
    "fit_into_limits",
    "limit_margins",
    "random_excitation",
    "regressor_condition",
    "write_design",
]

#: Width ``w`` [rad/s] of the Coulomb column ``tanh(q̇/w)``: ``youbot identify``'s default.
COULOMB_WIDTH = 1e-3
_FD_STEP = 1e-6


def _stack(model: pin.Model, data: pin.Data, cols: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
           width: float) -> np.ndarray:  # fmt: skip
    """``[Y_b, Y_F]`` stacked sample by sample, joint by joint (N n, rank + 2n)."""
    N, n = q.shape
    reg = pin.computeJointTorqueRegressor
    Y = np.empty((N, n, cols.size))
    for k in range(N):
        Y[k] = reg(model, data, q[k], dq[k], ddq[k])[:, cols]
    F = np.zeros((N, n, 2 * n))
    j = np.arange(n)
    F[:, j, j] = dq
    F[:, j, n + j] = np.tanh(dq / width)
    return np.concatenate([Y, F], axis=2).reshape(N * n, -1)


def _gram(A: np.ndarray) -> np.ndarray:
    """``AᵀA`` by ``numpy.einsum``'s own loops: on a small matrix a multi-threaded BLAS spends more
    time waking its threads than multiplying, and on a loaded machine much more (and its sums
    then depend on the thread count; these do not)."""
    return np.einsum("ki,kj->ij", A, A)


def regressor_condition(model: pin.Model, sample: JointSample, base: dynamics.BaseParameters | None = None,
                        coulomb_width: float = COULOMB_WIDTH) -> float:  # fmt: skip
    """κ of the module docstring: the condition number of ``[Y_b, Y_F]`` stacked over the samples
    (fields (N, n) [rad, rad/s, rad/s²]), columns scaled to unit norm (inf if a column is zero).

    Args:
        base: the model's :func:`youbot_model.dynamics.base_parameters` (computed if None).
        coulomb_width: ``w`` [rad/s] of the Coulomb columns.
    """
    bp = dynamics.base_parameters(model) if base is None else base
    q, dq, ddq = (np.ascontiguousarray(x, dtype=float) for x in sample)
    A = _stack(model, model.createData(), bp.independent, q, dq, ddq, coulomb_width)
    col = np.linalg.norm(A, axis=0)
    if np.any(col == 0.0):
        return math.inf
    As = A / col
    lam = np.linalg.eigvalsh(_gram(As))  # the squared singular values (cheap for N n >> columns)
    if lam[0] > 1e-12 * lam[-1]:
        return float(math.sqrt(lam[-1] / lam[0]))
    s = np.linalg.svd(As, compute_uv=False)  # ill-conditioned: the Gram matrix squares the rounding
    return float(s[0] / s[-1]) if s[-1] > 0.0 else math.inf


def random_excitation(n: int, period: float, harmonics: int, seed: int,
                      center: np.ndarray) -> FourierExcitation:  # fmt: skip
    """A rest-to-rest series around ``center`` (n,) [rad] whose free coefficients (``l ≥ 2``) are
    standard normal (``numpy.random.default_rng(seed)``) [rad/s]: unscaled (:func:`fit_into_limits`
    scales it)."""
    rng = np.random.default_rng(as_seed(seed))
    a, b = rng.standard_normal((2, n, harmonics - 1))
    return FourierExcitation.rest_to_rest(center, a, b, period)


class _Problem:
    """``log κ`` and the normalised constraint slacks at the coarse grid, with a forward-difference
    Jacobian, each computed once per point (SLSQP asks for them separately)."""

    def __init__(self, model: pin.Model, limits: DesignLimits, bp: dynamics.BaseParameters, period: float,
                 harmonics: int, samples: int):  # fmt: skip
        self.model, self.data, self.limits, self.bp = model, model.createData(), limits, bp
        self.period, self.L, self.n = period, harmonics, model.nv
        self.times = np.arange(samples) * (period / samples)
        self.pi_b = bp.regroup @ dynamics.parameter_vector(model)
        self.d, self.f = np.array(model.damping, dtype=float), np.array(model.friction, dtype=float)
        self.mid, self.half = 0.5 * (limits.lower + limits.upper), 0.5 * (limits.upper - limits.lower)
        self.bounded = np.isfinite(limits.effort)
        self.evaluations = 0
        self._at: tuple[bytes, tuple[float, np.ndarray]] | None = None
        self._grad_at: tuple[bytes, tuple[np.ndarray, np.ndarray]] | None = None

    def series(self, x: np.ndarray) -> FourierExcitation:
        n, m = self.n, self.L - 1
        X = x.reshape(n, 1 + 2 * m)
        return FourierExcitation.rest_to_rest(X[:, 0], X[:, 1 : 1 + m], X[:, 1 + m :], self.period)

    def free(self, ex: FourierExcitation) -> np.ndarray:
        return np.hstack([ex.q0[:, None], ex.a[:, 1:], ex.b[:, 1:]]).ravel()

    def _evaluate(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        self.evaluations += 1
        q, dq, ddq = self.series(x).sample_many(self.times)
        A = _stack(self.model, self.data, self.bp.independent, q, dq, ddq, COULOMB_WIDTH)
        tau = np.einsum("ij,j->i", A[:, : self.bp.rank], self.pi_b).reshape(q.shape)
        col = np.linalg.norm(A, axis=0)
        As = A / np.maximum(col, 1e-300)
        lam = np.linalg.eigvalsh(_gram(As))
        top = max(float(lam[-1]), 1e-300)
        obj = 0.5 * (math.log(top) - math.log(max(float(lam[0]), top * 1e-30)))
        lim = self.limits
        e = np.abs(tau + self.d * dq) + self.f
        cons = [1.0 - np.abs(q - self.mid) / self.half, 1.0 - np.abs(dq) / lim.velocity,
                1.0 - np.abs(ddq) / lim.acceleration, (1.0 - e / lim.effort)[:, self.bounded]]  # fmt: skip
        return obj, np.concatenate([c.ravel() for c in cons])

    def at(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        key = x.tobytes()
        if self._at is None or self._at[0] != key:
            self._at = (key, self._evaluate(x))
        return self._at[1]

    def gradient(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = x.tobytes()
        if self._grad_at is None or self._grad_at[0] != key:
            f0, c0 = self.at(x)
            g, J = np.empty(x.size), np.empty((c0.size, x.size))
            for j in range(x.size):
                h = _FD_STEP * max(1.0, abs(x[j]))
                xh = x.copy()
                xh[j] += h
                fj, cj = self._evaluate(xh)
                g[j], J[:, j] = (fj - f0) / h, (cj - c0) / h
            self._grad_at = (key, (g, J))
        return self._grad_at[1]

    def solve(self, x0: np.ndarray, iterations: int) -> tuple[np.ndarray, str]:
        n, m = self.n, self.L - 1
        bounds = []
        for i in range(n):
            bounds += [(float(self.limits.lower[i]), float(self.limits.upper[i]))] + [(None, None)] * (2 * m)
        slack = {"type": "ineq", "fun": lambda x: self.at(x)[1], "jac": lambda x: self.gradient(x)[1]}
        res = scipy.optimize.minimize(
            lambda x: self.at(x)[0], x0, jac=lambda x: self.gradient(x)[0], method="SLSQP", bounds=bounds,
            constraints=[slack], options={"maxiter": iterations, "ftol": 1e-7},
        )  # fmt: skip
        return np.asarray(res.x, dtype=float), str(res.message)


@dataclass(frozen=True)
class ExcitationDesign:
    """An optimal excitation (module docstring), its comparison and what it reached.

    Attributes:
        excitation: the rest-to-rest series (coefficients ``q0``, ``a``, ``b``, ``period``).
        limits: the :class:`DesignLimits`.
        times: the output grid, one period at ``rate``, both ends included (N + 1,) [s].
        condition: κ over ``times`` [1].
        random_conditions, random_seeds: κ of the random excitations (each scaled as large as the
            limits allow on ``times``) and their seeds.
        margins: the :class:`LimitMargins` on ``times`` (all ≥ 0).
        shrink: the factor the optimiser's motion was shrunk by to fit the grid [1] (≤ 1).
        start_condition: κ of the random start the design came from.
        messages: SLSQP's message per start; evaluations: objective evaluations in all.
        model: the model designed for.
    """

    excitation: FourierExcitation
    limits: DesignLimits
    times: np.ndarray
    condition: float
    random_conditions: tuple[float, ...]
    random_seeds: tuple[int, ...]
    margins: LimitMargins
    shrink: float
    start_condition: float
    messages: tuple[str, ...]
    evaluations: int
    model: pin.Model = field(repr=False)

    @property
    def random_condition(self) -> float:
        """The median κ of the random excitations."""
        return float(statistics.median(self.random_conditions))

    @property
    def period(self) -> float:
        """T [s]."""
        return self.excitation.period

    @property
    def harmonics(self) -> int:
        """L."""
        return self.excitation.harmonics

    def sample(self, t: float) -> JointSample:
        """The designed state at ``t`` [s] (periodic)."""
        return self.excitation.sample(t)

    def sample_many(self, times: object) -> JointSample:
        """:meth:`sample` at many times (N,) [s]."""
        return self.excitation.sample_many(times)

    def check(self) -> LimitMargins:
        """The margins recomputed on :attr:`times` from the coefficients (``.inside()`` must hold)."""
        return limit_margins(self.model, self.excitation.sample_many(self.times), self.limits)

    def to_dict(self) -> dict[str, Any]:
        """The JSON sidecar's content (without the caller's extra keys)."""
        ex = self.excitation
        return {
            "series": "q_i(t) = q0_i + sum_l (a_il/w_l) sin(w_l t) - (b_il/w_l) cos(w_l t), "
                      "w_l = 2 pi l / period",
            "period_s": ex.period, "harmonics": ex.harmonics,
            "rate_hz": (self.times.size - 1) / ex.period, "samples": int(self.times.size),
            "q0": ex.q0.tolist(), "a": ex.a.tolist(), "b": ex.b.tolist(),
            "condition": {"designed": self.condition, "random_median": self.random_condition,
                          "random": list(self.random_conditions), "random_seeds": list(self.random_seeds),
                          "start": self.start_condition},
            "limits": self.limits.to_dict(), "margins": self.margins.to_dict(), "shrink": self.shrink,
            "coulomb_width": COULOMB_WIDTH, "optimiser": {"messages": list(self.messages),
                                                          "evaluations": self.evaluations},
        }  # fmt: skip


def design_excitation(model: pin.Model, period: float = 10.0, harmonics: int = 5, *,
                      limits: DesignLimits | None = None, center: object = None, seed: int = 0,
                      iterations: int = 30, starts: int = 2, randoms: int = 5, rate: float = 1000.0,
                      samples: int | None = None) -> ExcitationDesign:  # fmt: skip
    """Design the optimal excitation of ``model`` (module docstring).

    Args:
        model: a ``pinocchio.Model`` with ``nq == nv`` (its inertias and friction are the nominal
            model of the effort limits).
        period: T > 0 [s]; harmonics: L ≥ 2.
        limits: default :func:`design_limits` ``(model)``.
        center: the random excitations' offset (n,) [rad] (default the middle of the limits).
        seed: the random excitations use seeds ``seed .. seed + randoms − 1``.
        iterations: SLSQP iterations per start (the budget; more: better, slower; 0: the best
            random excitation).  A start is kept when its optimised point, fitted into the
            grid, conditions worse than it.
        starts: how many of the best random excitations the optimiser starts from.
        randoms: how many random excitations to compare with (≥ 1).
        rate: samples per second of the output grid [Hz] (the grid step is ``T / round(T rate)``).
        samples: samples of the coarse grid the optimiser sees (default ``max(60, 24 L)``).

    Raises:
        OptionError: an option out of range, a model :func:`design_limits` refuses, a centre
            outside the limits or one where holding still breaks an effort limit.
    """
    period = as_positive(period, "period", "s")
    rate = as_positive(rate, "rate", "Hz")
    for name, v, low in (("harmonics", harmonics, 2), ("iterations", iterations, 0), ("starts", starts, 1),
                         ("randoms", randoms, 1)):  # fmt: skip
        if not is_integer(v) or v < low:
            raise OptionError(f"{name}: expected an integer >= {low}, got {v!r}")
    seed = as_seed(seed)
    lim = design_limits(model) if limits is None else limits
    n = model.nv
    centre = 0.5 * (lim.lower + lim.upper) if center is None else as_vector(center, n, "center", "rad")
    m = samples if samples is not None else max(60, 24 * harmonics)
    if not is_integer(m) or m < 2 * harmonics + 1:
        raise OptionError(f"samples: expected an integer >= {2 * harmonics + 1}, got {samples!r}")
    steps = max(1, round(period * rate))
    times = np.linspace(0.0, period, steps + 1)
    bp = dynamics.base_parameters(model)
    problem = _Problem(model, lim, bp, period, harmonics, m)

    seeds = tuple(range(seed, seed + randoms))
    candidates = []
    for s in seeds:
        ex, _ = fit_into_limits(model, random_excitation(n, period, harmonics, s, centre), times, lim,
                                largest=math.inf)  # fmt: skip
        candidates.append((regressor_condition(model, ex.sample_many(times), bp), ex))
    conds = tuple(c for c, _ in candidates)
    best: tuple[float, FourierExcitation, float, float] | None = None
    messages = []
    for c0, start in sorted(candidates, key=lambda p: p[0])[:starts]:
        ex, k, c = start, 1.0, c0
        if iterations > 0:
            x, message = problem.solve(problem.free(start), iterations)
            messages.append(message)
            try:
                fitted, k_fit = fit_into_limits(model, problem.series(x), times, lim)
            except OptionError as exc:  # the optimiser's offset cannot even hold still: keep the start
                messages.append(f"kept the start: {exc}")
            else:
                c_fit = regressor_condition(model, fitted.sample_many(times), bp)
                if c_fit <= c0:  # else the optimiser's point, fitted into the grid, is worse than its start
                    ex, k, c = fitted, k_fit, c_fit
        if best is None or c < best[0]:
            best = (c, ex, k, c0)
    assert best is not None  # starts >= 1
    c, ex, k, c0 = best
    margins = limit_margins(model, ex.sample_many(times), lim)
    return ExcitationDesign(ex, lim, times, c, conds, seeds, margins, k, c0, tuple(messages),
                            problem.evaluations, model)  # fmt: skip


def write_design(design: ExcitationDesign, path: str | Path,
                 extra: dict[str, Any] | None = None) -> tuple[Path, Path]:  # fmt: skip
    """Write the design's output grid as the CSV ``path``
    (:func:`~control.core.trajectories.periodic.write_trajectory`) and its JSON sidecar
    (``path`` with the suffix ``.json``: :meth:`ExcitationDesign.to_dict` updated by ``extra``, a
    dict value merged into the dict of the same key), each atomically; returns both paths.

    Raises:
        OptionError: ``path`` ends in ``.json`` (the sidecar would overwrite it).
    """
    path = Path(path)
    if path.suffix.lower() == ".json":
        raise OptionError(f"{path}: the trajectory is a CSV file; its JSON sidecar takes the name "
                          f"{path.stem}.json")  # fmt: skip
    side = path.with_suffix(".json")
    write_trajectory(path, design.times, design.excitation.sample_many(design.times))
    doc = design.to_dict()
    for key, value in (extra or {}).items():  # one level deep: extra["condition"] adds to doc["condition"]
        if isinstance(value, dict) and isinstance(doc.get(key), dict):
            doc[key].update(value)
        else:
            doc[key] = value
    atomic_write_text(side, json.dumps(_strict(doc), indent=1, allow_nan=False) + "\n")
    return path, side


def _strict(x: Any) -> Any:
    """``x`` with every non-finite float replaced by None (strict JSON has no NaN or Infinity)."""
    if isinstance(x, dict):
        return {k: _strict(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_strict(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x
