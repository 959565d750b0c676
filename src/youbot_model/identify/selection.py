"""Fitting every friction model and choosing one on held-out data (or by cross-validation).

:func:`fit_candidate` solves the weighted least squares of the base parameters and one friction
model (:mod:`~youbot_model.identify.friction`); a Stribeck law's velocities ``v_s`` are chosen
per joint on :data:`~youbot_model.identify.friction.STRIBECK_GRID` by coordinate descent on the
weighted residual (two sweeps).  :func:`select_model` ranks the candidates:

* **with a held-out recording**, by its torque prediction: every candidate predicts the held-out
  torques (unfiltered) on the same samples: each joint's samples outside its stick band (the
  held-out recording's, at the training log's stick velocities; a stuck joint's torque is
  predicted by no law of the velocity, and friction is per joint, so another joint's stick does
  not enter it).
  The score is the mean over joints of ``RMS_j / min_models RMS_j``;
* **without one**, by two-fold cross-validation in time (:func:`cross_validation`): fitted on
  alternate 2 s blocks of the training log, the candidate predicts the others; the score is the same
  mean over joints of ``RMS_j / min_models RMS_j``, on each joint's predicted samples outside
  its stick band.

The selected model is the simplest (fewest coefficients, then without the stick treatment)
whose score is within :data:`SELECTION_TOLERANCE` of the best (a richer law must earn its
terms).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
import scipy.optimize

from youbot_model.exceptions import OptionError
from youbot_model.identify.friction import (
    STRIBECK_GRID,
    FrictionModel,
    StickBand,
    friction_columns,
)
from youbot_model.identify.wls import WLSFit, masked_rms, weighted_least_squares

__all__ = ["CV_BLOCK", "SELECTION_TOLERANCE", "Candidate", "FitData", "HeldOut", "cross_validation",
           "fit_candidate", "select_model"]

#: Relative score margin within which the simplest candidate is preferred.
SELECTION_TOLERANCE = 0.01


class HeldOut(NamedTuple):
    """The held-out recording, ready for the candidates' predictions.

    Attributes:
        Yb: base regressor rows (N n, rank) at the filtered states of every sample.
        dq: filtered velocities (N, n) [rad/s] (the friction laws' argument).
        tau: measured torques (N, n) [N·m], unfiltered.
        band: its stick band; the score uses each joint's samples outside its (widened) band.
    """

    Yb: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    band: StickBand

    @property
    def moving(self) -> np.ndarray:
        """(N, n) each joint's samples outside its widened stick band (its friction torque is the
        law's there; another joint's stick does not enter its torque: friction is per joint)."""
        return ~self.band.excluded


class Candidate(NamedTuple):
    """One friction model fitted to the training log.

    Attributes:
        model: the friction model.
        wls: its weighted least-squares fit (``theta`` = base parameters, then the friction
            blocks of ``model.coefficient_names``).
        v_s: the Stribeck velocities (n,) [rad/s] (a Stribeck law), else None.
        mask: the rows (N n,) the fit used.
        train_rss: per-joint residual sum of squares (n,) [N²·m²] and ``train_count`` the rows
            (n,), on each joint's training rows outside its stick band.
        holdout_rms: per-joint held-out RMS (n,) [N·m] on :attr:`HeldOut.moving`, or None.
        holdout_rms_all: per-joint held-out RMS over every sample (n,) [N·m], or None.
        score: the selection score (lower is better; module docstring).
    """

    model: FrictionModel
    wls: WLSFit
    v_s: np.ndarray | None
    mask: np.ndarray
    train_rss: np.ndarray
    train_count: np.ndarray
    holdout_rms: np.ndarray | None = None
    holdout_rms_all: np.ndarray | None = None
    score: float = float("nan")

    @property
    def parameters(self) -> int:
        """Number of coefficients fitted."""
        return int(self.wls.theta.size)

    def friction(self, rank: int) -> np.ndarray:
        """The friction coefficients (terms n,) of the fit (after the ``rank`` base parameters)."""
        return self.wls.theta[rank:]


class FitData(NamedTuple):
    """The training log, ready for the candidates' fits.

    Attributes:
        Yb: base regressor rows (N' n, rank) of the fit's samples (every ``every``-th of the
            trimmed log).
        y: filtered torques of those samples (N' n,) [N·m].
        dq: filtered velocities of the whole log, before the trimming (N + 2 k, n) [rad/s].
        trimmed: k, samples trimmed at each end.
        every: the decimation of the fit.
        w: Coulomb width [rad/s].
        band: the stick band of the trimmed log at full rate (N, n).
        lowpass: the zero-phase filter applied to the sign-like columns at the full rate, or None.
        iterations: re-weightings of the WLS.
        where: the log's source, for messages.
        period: the log's sampling period [s] (the fit's samples are ``every`` periods apart).
    """

    Yb: np.ndarray
    y: np.ndarray
    dq: np.ndarray
    trimmed: int
    every: int
    w: float
    band: StickBand
    lowpass: Any
    iterations: int
    where: str
    period: float = 1e-3

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.dq.shape[1])

    def friction(self, fm: FrictionModel, v_s: np.ndarray | None) -> np.ndarray:
        """The friction columns (N' n, terms n) of the fit's samples."""
        return friction_columns(fm, self.dq, self.w, v_s, self.lowpass, self.every, self.trimmed)

    def design(self, fm: FrictionModel, v_s: np.ndarray | None) -> np.ndarray:
        """The regressor ``[Y_b, Y_F]`` (N' n, rank + terms n)."""
        return np.hstack([self.Yb, self.friction(fm, v_s)])

    def stuck_rows(self) -> np.ndarray:
        """(N', n) the fit's samples in the widened stick band."""
        return self.band.excluded[:: self.every]


def fit_candidate(fm: FrictionModel, data: FitData, rows: np.ndarray | None = None,
                  v_s: np.ndarray | None = None) -> Candidate:  # fmt: skip
    """Fit one friction model (module docstring) to ``data``; ``rows``: the fit's samples (N',)
    to use (None: all; the cross-validation's folds); ``v_s``: the Stribeck velocities (n,)
    [rad/s] to use instead of searching them."""
    n, y = data.n, data.y
    stuck_rows = data.stuck_rows()
    common = ~stuck_rows.reshape(-1)
    mask = ~stuck_rows.reshape(-1) if fm.stick else np.ones(y.size, bool)
    if rows is not None:
        mask = mask & np.repeat(rows, n)
        common = common & np.repeat(rows, n)

    def solve(v: np.ndarray | None) -> WLSFit:
        return weighted_least_squares(data.design(fm, v), y, n, data.iterations, data.where, mask)

    search = fm.stribeck and v_s is None
    if not fm.stribeck:
        v_s = None
    elif v_s is None:
        v_s = np.full(n, STRIBECK_GRID[len(STRIBECK_GRID) // 2])
    fit = solve(v_s)
    if search and v_s is not None:
        v_s = _stribeck_search(fm, data, v_s, fit.weights)
        fit = solve(v_s)
    R = (y - data.design(fm, v_s) @ fit.theta).reshape(-1, n)
    C = common.reshape(-1, n)
    return Candidate(fm, fit, v_s, mask, np.sum(np.where(C, R * R, 0.0), axis=0), C.sum(axis=0))


def _stribeck_search(fm: FrictionModel, data: FitData, v_s: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The Stribeck velocities (n,) [rad/s] that minimise the weighted residual (``weights`` per
    row, those of a first fit): coordinate descent on :data:`STRIBECK_GRID` (two sweeps), then
    each joint's velocity refined between its choice's grid neighbours (bounded Brent search on
    ``ln v_s``)."""
    n = data.n
    A = data.design(fm, v_s) * weights[:, None]
    yw = data.y * weights
    col0 = data.Yb.shape[1] + 2 * n  # the first Stribeck column
    probe = fm._replace(asymmetric=False)
    grid = [data.friction(probe, np.full(n, v))[:, 2 * n :] for v in STRIBECK_GRID]  # (N' n, n) each

    yy = float(yw @ yw)

    def rss(M: np.ndarray) -> float:  # by the normal equations of the column-scaled regressor
        scale = np.maximum(np.linalg.norm(M, axis=0), 1e-300)
        Ms = M / scale
        G, b = Ms.T @ Ms, Ms.T @ yw
        try:
            z = np.linalg.solve(G, b)
        except np.linalg.LinAlgError:
            return math.inf
        return max(yy - float(b @ z), 0.0)

    best = rss(A)
    for _ in range(2):
        for j in range(n):
            for g, v in enumerate(STRIBECK_GRID):
                trial = A.copy()
                trial[:, col0 + j] = grid[g][:, j] * weights
                c = rss(trial)
                if c < best * (1.0 - 1e-9):
                    best, A, v_s = c, trial, v_s.copy()
                    v_s[j] = v
    step = math.log(STRIBECK_GRID[1] / STRIBECK_GRID[0])
    for j in range(n):  # between the grid's neighbours of each joint's choice

        def joint_column(v: float, j: int = j) -> np.ndarray:
            one = data._replace(dq=data.dq[:, [j]]).friction(probe, np.array([v]))[:, 2]
            col = np.zeros((one.size, n))
            col[:, j] = one
            return col.reshape(-1) * weights

        def cost(x: float, j: int = j) -> float:
            trial = A.copy()
            trial[:, col0 + j] = joint_column(math.exp(x))
            return rss(trial)

        x0 = math.log(v_s[j])
        sol = scipy.optimize.minimize_scalar(cost, bounds=(x0 - step, x0 + step), method="bounded",
                                             options={"xatol": 0.01})  # fmt: skip
        if sol.fun < best:
            best, v_s = float(sol.fun), v_s.copy()
            v_s[j] = math.exp(sol.x)
            A[:, col0 + j] = joint_column(v_s[j])
    return v_s


#: Length [s] of the interleaved blocks of the cross-validation's two folds (at most an eighth
#: of the log).
CV_BLOCK = 2.0


def cross_validation(fm: FrictionModel, data: FitData, v_s: np.ndarray | None = None) -> np.ndarray:
    """Two-fold cross-validation in time of one friction model: the training samples are cut
    into blocks of :data:`CV_BLOCK` seconds, alternately in one fold or the other; fitted on each
    fold, the model predicts the other fold's (filtered) torques.  The blocks are at most an
    eighth of the log, so that each fold spans the whole run.  ``v_s``: a Stribeck law's
    velocities (n,) [rad/s], kept in both folds (those of the fit on the whole log).  Returns the
    per-joint RMS (n,) [N·m] over each joint's predicted samples outside its stick band.

    Raises:
        LogError: a fold does not excite every parameter."""
    n = data.n
    N = data.y.size // n
    block = max(1, min(round(CV_BLOCK / (data.period * data.every)), N // 8))
    first = (np.arange(N) // block) % 2 == 0
    moving = ~data.stuck_rows()
    sq, count = np.zeros(n), np.zeros(n)
    for rows in (first, ~first):
        c = fit_candidate(fm, data, rows, v_s)
        R = (data.y - data.design(fm, c.v_s) @ c.wls.theta).reshape(-1, n)
        test = ~rows[:, None] & moving
        sq += np.sum(np.where(test, R * R, 0.0), axis=0)
        count += test.sum(axis=0)
    return np.sqrt(sq / np.maximum(count, 1))


def _holdout_rms(c: Candidate, rank: int, w: float, held: HeldOut) -> tuple[np.ndarray, np.ndarray]:
    n = held.dq.shape[1]
    pred = (held.Yb @ c.wls.theta[:rank]).reshape(-1, n)
    pred += (friction_columns(c.model, held.dq, w, c.v_s) @ c.friction(rank)).reshape(-1, n)
    err = held.tau - pred
    return masked_rms(err, held.moving), np.sqrt(np.mean(err**2, axis=0))


def select_model(cands: list[Candidate], rank: int, w: float, held: HeldOut | None,
                 cv: list[np.ndarray | None] | None = None) -> tuple[list[Candidate], int]:  # fmt: skip
    """Score every candidate and pick one (module docstring); ``cv``: each candidate's
    :func:`cross_validation` RMS (n,) [N·m], used without a held-out log (None for a candidate
    that could not be cross-validated: its score is infinite).

    Raises:
        OptionError: neither a held-out log nor cross-validation RMS to score on.

    Returns:
        (the candidates with their scores and held-out RMS filled in, the index of the chosen).
    """
    out = []
    if len(cands) == 1 and held is None:
        return list(cands), 0
    if held is not None and np.all(np.any(held.moving, axis=0)):
        rms = [_holdout_rms(c, rank, w, held) for c in cands]
        ref = np.maximum(np.min([r[0] for r in rms], axis=0), 1e-300)
        for c, (r, r_all) in zip(cands, rms, strict=True):
            out.append(c._replace(holdout_rms=r, holdout_rms_all=r_all, score=float(np.mean(r / ref))))
    else:
        if cv is None or all(v is None for v in cv):
            raise OptionError("select_model: without a held-out log (or with one whose joints all stick), "
                              "the candidates' cross-validation RMS is needed")  # fmt: skip
        scored = np.maximum(np.min([v for v in cv if v is not None], axis=0), 1e-300)
        for c, v in zip(cands, cv, strict=True):
            out.append(c._replace(score=math.inf if v is None else float(np.mean(v / scored))))
    tol = SELECTION_TOLERANCE
    best = min(c.score for c in out)
    ok = [i for i, c in enumerate(out) if c.score <= best * (1.0 + tol)]
    chosen = min(ok, key=lambda i: (out[i].model.terms, out[i].model.stick, out[i].score))
    return out, chosen
