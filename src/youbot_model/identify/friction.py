"""Joint friction models of the identification, and the stick band of a recording.

Friction laws
-------------
Per joint, with the smoothed sign :math:`\\sigma(\\dot q) = \\tanh(\\dot q / w)`:

.. math::

    F(\\dot q) = d\\,\\dot q
        + \\bigl[f + (f_s - f)\\, e^{-(\\dot q / v_s)^2}\\bigr]\\,\\sigma(\\dot q)
        + \\delta\\,\\lvert\\sigma(\\dot q)\\rvert

* ``coulomb``: viscous ``d`` and Coulomb ``f`` (thesis eq. 41), :math:`f_s = f,\\ \\delta = 0`;
* ``stribeck``: + the static level :math:`f_s` reached at rest, falling to ``f`` over the
  Stribeck velocity :math:`v_s` (Armstrong-Hélouvry, Dupont and Canudas de Wit 1994);
* ``asymmetric``: a Coulomb level :math:`f + \\delta` in the + direction and :math:`f - \\delta`
  in the − direction (what harmonic drives show);
* ``stribeck-asymmetric``: both.

For a fixed :math:`v_s` every law is linear in its coefficients: the columns per joint are
:math:`\\dot q,\\ \\sigma,\\ e^{-(\\dot q/v_s)^2}\\sigma,\\ \\lvert\\sigma\\rvert` (the last two when
the law has them), with the coefficients ``d``, ``f``, :math:`f_s - f`, :math:`\\delta`;
:math:`v_s` is chosen per joint by the fit: on a grid (:data:`STRIBECK_GRID`), then refined
between the grid neighbours of the choice.

The stick band
--------------
A joint that *sticks* (true stiction: MuJoCo's friction loss, a real gearbox) carries any
friction torque in :math:`[-f_s, f_s]` while it rests, set by the other torques, not by its
velocity: no law of :math:`\\dot q` predicts it.  A sample is **stuck** when the joint's measured
velocity stays below the stick velocity :math:`v_\\text{stick}` for at least
:data:`STICK_DWELL` (a reversal passes through the band in far less time; its friction is the
law's), with

.. math::

    v_\\text{stick} = \\max\\bigl(4\\,\\hat\\sigma_v,\\ 10^{-3}\\,\\lvert\\dot q\\rvert_{99\\%}\\bigr)

chosen from the data per joint: :math:`\\hat\\sigma_v` the velocity noise (1.4826 × the median
absolute difference between the measured and the low-passed velocity) and
:math:`\\lvert\\dot q\\rvert_{99\\%}` the 99th percentile of the joint's speed.  The stuck
samples are detected on the *measured* velocity (a low-pass filter smears the stick-slip kinks)
and widened by half the filter's time constant, ``1/(2 f_c)``, on both sides (the filtered
torques and states around a stick-slip transition are not those of the moving joint).  A
stiction-aware model (``+stick``) leaves the joint's stuck rows out of its fit; its *static
band* :math:`f_s` is estimated separately, as the 99th percentile of the stuck samples' friction
torque magnitude (the measured torque minus the fitted rigid-body and viscous torques), at least
``f``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.ndimage

from youbot_model.exceptions import UnknownNameError

__all__ = [
    "FRICTION_LAWS",
    "FRICTION_MODELS",
    "STICK_DWELL",
    "STRIBECK_GRID",
    "FrictionModel",
    "StickBand",
    "friction_columns",
    "friction_model",
    "friction_torque",
    "static_band",
    "stick_band",
    "stuck_samples",
    "velocity_noise",
]

#: The friction laws (module docstring), simplest first.
FRICTION_LAWS = ("coulomb", "stribeck", "asymmetric", "stribeck-asymmetric")
#: Every model: a law, and the law with the stiction-aware treatment (``"+stick"``).
FRICTION_MODELS = tuple(name + tail for name in FRICTION_LAWS for tail in ("", "+stick"))
#: Least time [s] the velocity stays in the stick band for its samples to count as stuck.
STICK_DWELL = 0.02
#: The Stribeck velocities v_s [rad/s] the fit chooses from, per joint.
STRIBECK_GRID = tuple(float(v) for v in np.geomspace(0.003, 0.3, 13))

_NOISE_FACTOR = 4.0  # v_stick >= 4 velocity-noise standard deviations
_RELATIVE_FLOOR = 1e-3  # v_stick >= 1e-3 of the joint's 99th-percentile speed
_ABSOLUTE_FLOOR = 1e-6  # [rad/s]: a joint that never moves still gets a positive band


class FrictionModel(NamedTuple):
    """One friction model: its law's terms and whether it is stiction-aware.

    Attributes:
        name: one of :data:`FRICTION_MODELS`.
        stribeck: the law has the Stribeck term (``f_s``, ``v_s``).
        asymmetric: the law has the asymmetry ``δ``.
        stick: the joint's stuck samples are left out of the fit, the static band estimated apart.
    """

    name: str
    stribeck: bool
    asymmetric: bool
    stick: bool

    @property
    def terms(self) -> int:
        """Coefficients per joint: ``d``, ``f`` and the optional ``f_s − f``, ``δ``."""
        return 2 + int(self.stribeck) + int(self.asymmetric)

    @property
    def coefficient_names(self) -> tuple[str, ...]:
        """The names of the coefficient blocks, in the order of the parameter vector: ``d``,
        ``f`` [N·m·s/rad, N·m], then ``fs-f`` [N·m] and ``delta`` [N·m] when present."""
        return ("d", "f") + (("fs-f",) if self.stribeck else ()) + (("delta",) if self.asymmetric else ())

    def nonnegative_map(self, n: int) -> np.ndarray:
        """``T`` ((terms n) × (terms n)): the coefficients ``φ = T u`` of coefficients ``u ≥ 0``
        that keep the law physical — ``d, f ≥ 0``, ``f_s ≥ f`` and both directions' Coulomb
        levels ``f ± δ ≥ 0`` (``u`` holds ``f⁺ = f + δ`` and ``f⁻ = f − δ`` in place of ``f`` and
        ``δ`` for an asymmetric law)."""
        k = self.terms
        T = np.eye(k * n)
        if self.asymmetric:
            fi, di = slice(n, 2 * n), slice((k - 1) * n, k * n)  # f, δ blocks; u = f⁺, f⁻ there
            T[fi, fi] = T[fi, di] = 0.5 * np.eye(n)
            T[di, fi], T[di, di] = 0.5 * np.eye(n), -0.5 * np.eye(n)
        return T


def friction_model(name: object) -> FrictionModel:
    """The :class:`FrictionModel` named ``name`` (one of :data:`FRICTION_MODELS`).

    Raises:
        UnknownNameError: another name.
    """
    if not isinstance(name, str) or name not in FRICTION_MODELS:
        raise UnknownNameError("friction model", name, FRICTION_MODELS)
    law = name.removesuffix("+stick")
    stick = name.endswith("+stick")
    return FrictionModel(name, law.startswith("stribeck"), law.endswith("asymmetric"), stick)


def friction_columns(model: FrictionModel, dq: np.ndarray, w: float, v_s: np.ndarray | None,
                     lowpass=None, every: int = 1, trimmed: int = 0) -> np.ndarray:  # fmt: skip
    """The friction regressor (N n, terms n) of velocities ``dq`` (N, n) [rad/s]: rows sample by
    sample, joint by joint; columns in the blocks of
    :attr:`FrictionModel.coefficient_names` (``diag(q̇)``, ``diag(σ)``, ``diag(e σ)``,
    ``diag(|σ|)``).

    Args:
        model: the friction model.
        dq: joint velocities (N, n) [rad/s].
        w: Coulomb width [rad/s] of ``σ = tanh(q̇/w)``.
        v_s: Stribeck velocities (n,) [rad/s] (a Stribeck law only).
        lowpass: a function applied to the sign-like columns (N, n) (the zero-phase filter of
            the torques, so that their smeared friction steps meet smeared columns), or None.
        every: the rows of every ``every``-th sample only (after the filter).
        trimmed: samples dropped at each end after the filter (``dq`` then holds them: the
            filter runs on the whole log, as for the torques).
    """
    n = dq.shape[1]
    sigma = np.tanh(dq / w)
    blocks = [dq, sigma]
    if model.stribeck:
        blocks.append(np.exp(-((dq / np.asarray(v_s, dtype=float)) ** 2)) * sigma)
    if model.asymmetric:
        blocks.append(np.abs(sigma))
    if lowpass is not None:
        blocks = [blocks[0], *(lowpass(b) for b in blocks[1:])]
    keep = slice(trimmed, dq.shape[0] - trimmed)
    blocks = [b[keep][::every] for b in blocks]
    N = blocks[0].shape[0]
    F = np.zeros((N, n, len(blocks) * n))
    j = np.arange(n)
    for b, X in enumerate(blocks):
        F[:, j, b * n + j] = X
    return F.reshape(-1, len(blocks) * n)


def friction_torque(model: FrictionModel, phi: np.ndarray, dq: np.ndarray, w: float,
                    v_s: np.ndarray | None) -> np.ndarray:  # fmt: skip
    """The law's friction torque (N, n) [N·m] at velocities ``dq`` (N, n) [rad/s] with
    coefficients ``phi`` (terms n,) (module docstring)."""
    N, n = dq.shape
    return (friction_columns(model, dq, w, v_s) @ phi).reshape(N, n)


def velocity_noise(dq_measured: np.ndarray, dq_filtered: np.ndarray) -> np.ndarray:
    """Per-joint velocity-noise standard deviation (n,) [rad/s]: 1.4826 × the median absolute
    difference of the measured and the low-passed velocities (N, n) (robust to the few kinks
    the filter cannot follow)."""
    return 1.4826 * np.median(np.abs(dq_measured - dq_filtered), axis=0)


class StickBand(NamedTuple):
    """The stick band of a recording (module docstring).

    Attributes:
        velocity: ``v_stick`` per joint (n,) [rad/s].
        stuck: the stuck samples (N, n), as detected (dwell ≥ :data:`STICK_DWELL`).
        excluded: the samples a stiction-aware fit leaves out (N, n): ``stuck`` widened by
            ``margin`` seconds on both sides.
        margin: the widening [s] (half the filter's time constant, 0 without a filter).
        noise: the velocity-noise estimate per joint (n,) [rad/s].
    """

    velocity: np.ndarray
    stuck: np.ndarray
    excluded: np.ndarray
    margin: float
    noise: np.ndarray

    @property
    def stuck_fraction(self) -> np.ndarray:
        """Fraction of the samples stuck, per joint (n,)."""
        return self.stuck.mean(axis=0)

    @property
    def moving_fraction(self) -> np.ndarray:
        """Fraction of the samples a stiction-aware fit uses, per joint (n,)."""
        return 1.0 - self.excluded.mean(axis=0)


def stuck_samples(dq: np.ndarray, velocity: np.ndarray, period: float) -> np.ndarray:
    """(N, n) True where the measured velocity ``dq`` (N, n) [rad/s] stays within
    ``±velocity`` (n,) [rad/s] for at least :data:`STICK_DWELL` (samples ``period`` [s] apart)."""
    low = np.abs(dq) < np.asarray(velocity, dtype=float)[None, :]
    dwell = max(1, math.ceil(STICK_DWELL / period - 1e-9))
    out = np.zeros_like(low)
    for j in range(low.shape[1]):
        edges = np.diff(np.concatenate([[0], low[:, j].astype(np.int8), [0]]))
        for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
            if b - a >= dwell:
                out[a:b, j] = True
    return out


def stick_band(dq_measured: np.ndarray, dq_filtered: np.ndarray, period: float, cutoff: float | None,
               velocity: object = None) -> StickBand:  # fmt: skip
    """The stick band of a recording's measured and filtered velocities (N, n) [rad/s].

    Args:
        dq_measured: the velocities as measured (or differentiated from the measured positions).
        dq_filtered: the same low-passed by the identification's filter.
        period: sampling period [s].
        cutoff: the filter's cut-off [Hz], or None (no widening).
        velocity: ``v_stick`` [rad/s], a scalar or (n,), instead of the data's choice.
    """
    n = dq_measured.shape[1]
    noise = velocity_noise(dq_measured, dq_filtered)
    if velocity is None:
        speed = np.percentile(np.abs(dq_measured), 99.0, axis=0)
        v = np.maximum(np.maximum(_NOISE_FACTOR * noise, _RELATIVE_FLOOR * speed), _ABSOLUTE_FLOOR)
    else:
        v = np.broadcast_to(np.asarray(velocity, dtype=float), (n,)).copy()
    stuck = stuck_samples(dq_measured, v, period)
    margin = 0.0 if cutoff is None else 0.5 / cutoff
    k = math.ceil(margin / period - 1e-9)
    excluded = stuck if k == 0 else scipy.ndimage.binary_dilation(stuck, np.ones((2 * k + 1, 1), bool))
    return StickBand(v, stuck, excluded, margin, noise)


_STATIC_QUANTILE = 99.0  # the static band: this percentile of the stuck friction torque magnitude
_STATIC_SAMPLES = 2000  # stuck samples evaluated at most per joint (evenly spread)


def static_band(model: FrictionModel, phi: np.ndarray, pi: np.ndarray, samples, band: StickBand,
                robot_model, w: float, v_s: np.ndarray | None) -> np.ndarray:  # fmt: skip
    """The static friction level ``f_s`` per joint (n,) [N·m] (module docstring).

    A Stribeck law's is its own ``f + (f_s − f)``; a stiction-aware model's is estimated on the
    stuck samples: the :data:`_STATIC_QUANTILE` percentile of ``|τ − Y(q, q̇, q̈) π − d q̇|``
    (filtered torques and states of :class:`~youbot_model.identify.preprocessing.Samples`,
    ``pi`` the physical parameters [kg, kg·m, kg·m²]), at least the Coulomb level ``f``;
    otherwise ``f``.
    """
    from youbot_model import dynamics

    n = band.stuck.shape[1]
    f = phi[n : 2 * n].copy()
    if model.stribeck:
        f_s = f + phi[2 * n : 3 * n]
    else:
        f_s = f.copy()
    if not model.stick:
        return f_s
    data = robot_model.createData()
    for j in range(n):
        idx = np.flatnonzero(band.stuck[:, j])
        if idx.size == 0:
            continue
        idx = idx[:: max(1, idx.size // _STATIC_SAMPLES)]
        tau_r = np.array([dynamics.joint_torque_regressor(robot_model, data, samples.q[k], samples.dq[k],
                                                          samples.ddq[k])[j] @ pi for k in idx])  # fmt: skip
        r = samples.tau[idx, j] - tau_r - phi[j] * samples.dq[idx, j]
        f_s[j] = max(f_s[j], float(np.percentile(np.abs(r), _STATIC_QUANTILE)))
    return f_s
