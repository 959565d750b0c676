"""Smooth polynomial steps (:func:`smooth_step`): the profiles of the ramps, lines and fades.

:func:`cell_maxima` bounds a step and its derivatives cell by cell, exactly (the fade-in bounds
of :class:`~control.core.trajectories.excitation.Excitation`).
"""

from __future__ import annotations

import math

import numpy as np

from youbot_model.exceptions import UnknownNameError

__all__ = ["PROFILES", "as_profile", "cell_maxima", "smooth_step"]

#: Names of the smooth-step profiles (see :func:`smooth_step`).
PROFILES = ("quintic", "septic")


def as_profile(profile: object) -> str:
    """The name of a smooth-step profile (one of :data:`PROFILES`).

    Raises:
        UnknownNameError: any other value.
    """
    if profile not in PROFILES:
        raise UnknownNameError("profile", profile, PROFILES)
    return str(profile)


def smooth_step(x: float | np.ndarray, profile: str = "quintic") -> tuple:
    """A polynomial step from 0 at ``x ≤ 0`` to 1 at ``x ≥ 1``, with its integral and derivatives.

    ``"quintic"``: ``s = 10x³ − 15x⁴ + 6x⁵`` — the minimum-jerk profile (Flash and Hogan 1985),
    ``s', s''`` zero at both ends (the step is C² on the real line).  ``"septic"``:
    ``s = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷``, ``s', s'', s'''`` zero at both ends (C³).  Both satisfy
    ``s(x) + s(1 − x) = 1``, hence ``∫₀¹ s = 1/2``.

    Args:
        x: normalised time [1], scalar or array (clipped to [0, 1]).
        profile: ``"quintic"`` or ``"septic"``.

    Returns:
        ``(S, s, ds, dds)``: ``S(x) = ∫₀ˣ s`` (for ``x > 1`` the caller adds ``x − 1``), the step,
        and its first and second derivatives with respect to ``x``.
    """
    profile = as_profile(profile)
    x = np.clip(x, 0.0, 1.0) if isinstance(x, np.ndarray) else min(max(float(x), 0.0), 1.0)
    y = 1.0 - x
    if profile == "quintic":
        S = x**4 * (2.5 + x * (-3.0 + x))
        s = x**3 * (10.0 + x * (-15.0 + 6.0 * x))
        ds = 30.0 * (x * y) ** 2
        dds = 60.0 * x * y * (y - x)
    else:
        S = x**5 * (7.0 + x * (-14.0 + x * (10.0 - 2.5 * x)))
        s = x**4 * (35.0 + x * (-84.0 + x * (70.0 - 20.0 * x)))
        ds = 140.0 * (x * y) ** 3
        dds = 420.0 * (x * y) ** 2 * (y - x)
    return S, s, ds, dds


#: Where |s''| peaks on [0, 1/2] and on [1/2, 1] (s' peaks at 1/2; s'' vanishes at 0, 1/2, 1).
_DDS_MODES = {
    "quintic": ((3.0 - math.sqrt(3.0)) / 6.0, (3.0 + math.sqrt(3.0)) / 6.0),
    "septic": (0.5 - 1.0 / math.sqrt(20.0), 0.5 + 1.0 / math.sqrt(20.0)),
}


def cell_maxima(profile: str, cells: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Upper ends ``x`` of ``cells`` equal cells of [0, 1] and the maxima of s, |s'|, |s''| on each
    (``s`` the step of ``profile``, :func:`smooth_step`; derivatives with respect to ``x``, unitless).

    Exact: s is non-decreasing (max at the upper end), s' is unimodal with its peak at 1/2 and
    |s''| is unimodal on each half, so each maximum is the value at the point of the cell
    nearest the peak.
    """
    x = np.linspace(0.0, 1.0, cells + 1)
    lo, hi = x[:-1], x[1:]
    _, s, _, _ = smooth_step(hi, profile)
    _, _, ds, _ = smooth_step(np.clip(0.5, lo, hi), profile)
    m_lo, m_hi = _DDS_MODES[profile]
    mode = np.where(hi <= 0.5, m_lo, m_hi)
    _, _, _, dds = smooth_step(np.clip(mode, lo, hi), profile)
    return hi, s, ds, np.abs(dds)
