"""Exact trigonometric polynomials of the joint coordinates, in Fourier form.

The dynamics of a serial chain of revolute and prismatic joints is, entry by entry, a finite sum

.. math::

    f(\\theta) = \\sum_b c_b \\, \\mathrm{trig}_b(k_b \\cdot \\theta) \\prod_{p} \\theta_p^{n_{b,p}},
    \\qquad \\mathrm{trig}_b \\in \\{\\cos, \\sin\\}, \\ k_b \\in \\mathbb{Z}^n,

with integer frequency vectors ``k`` over the revolute coordinates [rad] and integer powers ``n``
of the prismatic ones [m].  The *modes* ``cos(k·θ)``, ``sin(k·θ)`` (``k`` in a canonical sign:
its last non-zero entry positive) times the monomials are linearly independent functions, so
this form is canonical: two expressions are equal iff their coefficient tables are, and the
number of modes is the number of independent functions of thesis ch. 2 (the "sum of
independent functions" behind Figure 2-2).  Products use

.. math::

    \\cos a \\cos b = \\tfrac12[\\cos(a-b) + \\cos(a+b)], \\quad
    \\sin a \\sin b = \\tfrac12[\\cos(a-b) - \\cos(a+b)], \\quad
    \\sin a \\cos b = \\tfrac12[\\sin(a+b) + \\sin(a-b)],

so sums of angles of parallel joints stay one mode (``sin(θ₃ + θ₄ + θ₅)`` of thesis eq. (65)).

A polynomial is a ``dict`` from a mode key to a float coefficient.  A key is ``(K, s, P)``:
``K`` the frequency vector packed into one integer in balanced base :data:`BASE` (digit ``i`` is
``k_i``; the integer's sign is the sign of its most significant non-zero digit, so the
canonical sign is ``K >= 0``), ``s`` 0 for cos and 1 for sin, ``P`` the prismatic powers packed
in base :data:`BASE` (non-negative digits).  Packing makes ``k_a ± k_b`` one integer addition.
Coefficients with ``|c| <=`` :data:`TOL` are dropped (the round-off of exact cancellations of
the float kinematics).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = ["BASE", "ONE", "TOL", "Poly", "add", "axpy", "cos_var", "derivative", "digits", "evaluate",
           "key_of", "mul", "pow_var", "prune", "scale", "sin_var"]  # fmt: skip

#: Base of the packed frequency and power vectors: digits in (−BASE/2, BASE/2).  Entries of the
#: dynamics stay at frequency ≤ 2 per joint and power ≤ 2 (products of two Jacobian entries).
BASE = 16
#: Coefficients at or below this magnitude are round-off (kinematics in m, rad; inertias apart).
TOL = 1e-13

#: A key: (packed frequencies K, 0 cos | 1 sin, packed prismatic powers P).
Key = tuple[int, int, int]
#: A polynomial: mode key -> coefficient.
Poly = dict

#: The constant 1 (cos(0·θ), no prismatic power).
ONE: Key = (0, 0, 0)


def key_of(freqs: Iterable[int], kind: str = "cos", powers: Iterable[int] = ()) -> tuple[Key, float]:
    """(canonical key, sign) of ``trig(k·θ) Π θ_p^{n_p}`` for a frequency vector ``freqs`` and
    prismatic ``powers`` (one entry per joint, index 0 = joint 1).  The sign is −1 when the
    canonical sine is ``sin(−k·θ) = −sin(k·θ)``; a sine of frequency 0 is ``(None, 0.0)``."""
    K = sum(int(f) * BASE**i for i, f in enumerate(freqs))
    P = sum(int(p) * BASE**i for i, p in enumerate(powers))
    s = 1 if kind == "sin" else 0
    if K < 0:
        return (-K, s, P), (-1.0 if s else 1.0)
    if K == 0 and s:
        return None, 0.0  # type: ignore[return-value]
    return (K, s, P), 1.0


def digits(packed: int, n: int, signed: bool = True) -> tuple[int, ...]:
    """The ``n`` digits of a packed integer (balanced digits when ``signed``), joint 1 first."""
    out = []
    x = packed
    for _ in range(n):
        d = x % BASE
        if signed and d >= BASE // 2:
            d -= BASE
        out.append(d)
        x = (x - d) // BASE
    return tuple(out)


def cos_var(i: int) -> Poly:
    """``cos θ_i`` (joint index ``i`` from 0)."""
    return {(BASE**i, 0, 0): 1.0}


def sin_var(i: int) -> Poly:
    """``sin θ_i`` (joint index ``i`` from 0)."""
    return {(BASE**i, 1, 0): 1.0}


def pow_var(i: int, n: int = 1) -> Poly:
    """``θ_i^n`` of a prismatic joint ``i`` (from 0) [m^n]."""
    return {(0, 0, n * BASE**i): 1.0}


def _put(out: Poly, K: int, s: int, P: int, c: float) -> None:
    if K < 0:
        K = -K
        if s:
            c = -c
    elif K == 0 and s:
        return
    k = (K, s, P)
    out[k] = out.get(k, 0.0) + c


def mul(a: Poly, b: Poly) -> Poly:
    """The product ``a · b`` (the product-to-sum identities of the module docstring)."""
    out: Poly = {}
    put = _put
    for (Ka, sa, Pa), ca in a.items():
        for (Kb, sb, Pb), cb in b.items():
            c = 0.5 * ca * cb
            P = Pa + Pb
            Ks, Kd = Ka + Kb, Ka - Kb
            if sa == 0 and sb == 0:
                put(out, Kd, 0, P, c)
                put(out, Ks, 0, P, c)
            elif sa == 1 and sb == 1:
                put(out, Kd, 0, P, c)
                put(out, Ks, 0, P, -c)
            elif sa == 1:  # sin a cos b
                put(out, Ks, 1, P, c)
                put(out, Kd, 1, P, c)
            else:  # cos a sin b
                put(out, Ks, 1, P, c)
                put(out, Kd, 1, P, -c)
    return prune(out)


def prune(p: Poly, tol: float = TOL) -> Poly:
    """``p`` without the coefficients of magnitude ``<= tol``."""
    return {k: c for k, c in p.items() if abs(c) > tol}


def add(*polys: Poly) -> Poly:
    """The sum of the polynomials."""
    out: Poly = {}
    for p in polys:
        for k, c in p.items():
            out[k] = out.get(k, 0.0) + c
    return prune(out)


def axpy(out: Poly, a: float, p: Poly) -> None:
    """``out += a · p`` in place (no pruning: call :func:`prune` at the end)."""
    if a == 0.0:
        return
    for k, c in p.items():
        out[k] = out.get(k, 0.0) + a * c


def scale(p: Poly, a: float) -> Poly:
    """``a · p``."""
    return {} if a == 0.0 else prune({k: a * c for k, c in p.items()})


def derivative(p: Poly, i: int, prismatic: bool) -> Poly:
    """``∂p/∂θ_i`` (joint ``i`` from 0; a revolute coordinate [rad] or a prismatic one [m]).

    Revolute: ``d cos(k·θ)/dθ_i = −k_i sin(k·θ)``, ``d sin(k·θ)/dθ_i = k_i cos(k·θ)``.
    Prismatic: ``d θ_i^n/dθ_i = n θ_i^{n−1}``."""
    out: Poly = {}
    unit = BASE**i
    for (K, s, P), c in p.items():
        if prismatic:
            n = _digit(P, i, signed=False)
            if n:
                k = (K, s, P - unit)
                out[k] = out.get(k, 0.0) + n * c
            continue
        f = _digit(K, i, signed=True)
        if f == 0:
            continue
        k = (K, 1 - s, P)
        out[k] = out.get(k, 0.0) + (-f * c if s == 0 else f * c)
    return prune(out)


def _digit(packed: int, i: int, signed: bool) -> int:
    return digits(packed, i + 1, signed)[i]


def evaluate(p: Poly, theta: Iterable[float], prismatic: Iterable[bool]) -> float:
    """``p(θ)`` at one configuration (a slow reference for tests)."""
    th = list(theta)
    pr = list(prismatic)
    n = len(th)
    total = 0.0
    for (K, s, P), c in p.items():
        k = digits(K, n, True)
        pw = digits(P, n, False)
        a = sum(ki * t for ki, t, is_p in zip(k, th, pr, strict=True) if not is_p)
        m = math.prod(t**e for t, e, is_p in zip(th, pw, pr, strict=True) if is_p)
        total += c * (math.sin(a) if s else math.cos(a)) * m
    return total
