"""The physically consistent fit (log-Cholesky parametrisation) and the test of the WLS estimate.

Physically consistent fit
-------------------------
Every body is a known part plus an identified physical part, ``π_b = k_b + π(θ_b)``: the known
part ``k`` (``gripper``, default: the palm and the two locked fingers of the ``kuka`` parameter
set, :func:`~youbot_model.identify.params_io.gripper_parameters`) is body 5's gripper, taken as
known so that the fit identifies ``arm_link_5`` itself (and the write-back needs no guess how to
split body 5); ``k = 0`` for the other bodies.  With the economy QR factorisation
``Ã = Q_b R_b`` (``R_b`` square, full rank) the weighted data term is exactly
``‖W (A x − y)‖² = ‖R_b x − Q_bᵀ W y‖² + const`` for ``x = [K π; d; f]``, so the fit minimises
over the log-Cholesky parameters ``θ`` (10 per body) and ``ψ`` (2n)::

    ‖R_b [K (k + π(θ)); ψ²] − Q_bᵀ W y‖² + ε² ‖D (θ − θ_nom)‖²,     [d; f] = ψ² ≥ 0

``π(θ)`` and its Jacobian come from ``pinocchio.LogCholeskyParameters``; the inverse map (the
nominal start ``θ_nom``, of ``π_nom − k``) is the Cholesky factor of the pseudo-inertia
(:func:`log_cholesky`), written here because Pinocchio 4.1 has no Inertia → log-Cholesky
conversion.  The friction is kept ≥ 0 by squaring, so that the unconstrained Levenberg–Marquardt
solver of MINPACK (``method="lm"``) can be used instead of a bounded trust-region solver: it makes
no LAPACK calls.  The second term, weight ε = ``prior`` (default 3: changing the log-scale of a
body's mass or size by 1/3 costs as much as one noise-sized residual, against the thousands of
residuals of the data), is a weak prior towards the nominal body: it fixes the combinations the
data cannot see (the null space of ``K``) at the nominal values and bounds the parameters the data
barely see (the wrist's inertia), which otherwise make the fit creep for thousands of iterations;
``D`` divides the length-like entries (``s``, ``t``) by the nominal radius of gyration.  The
identifiable combinations are fitted to the data: with noise-free data the fit recovers the base
parameters to ~1e-10.  The fit stops after 400 evaluations at most: where the data leave a
direction nearly free the last steps creep along it, moving the base parameters by well under one
standard error (measured: < 0.7 standard errors after 5000 evaluations) and the held-out RMS by
< 0.1 %.

Physical consistency of the WLS estimate
----------------------------------------
The physical fit is the physically consistent model nearest to the WLS estimate in the metric of
its covariance (plus the prior), so ``d² = ‖R_b (x_phys − x̂)‖² / s²`` is the squared Mahalanobis
distance from the WLS estimate to the physical set.  When the true robot is physical, ``d²`` is at
most the estimate's own distance from the truth, a χ²(p) variable; the WLS estimate is declared
*not physically consistent* when ``d²`` exceeds the χ²(p) quantile at
:data:`~youbot_model.identify.result.CONSISTENCY_LEVEL` (99.9 %).  The body responsible is then
found by releasing one body at a time (its 10 parameters fitted as free numbers, the other bodies
kept physical): the body whose release brings ``d²`` lowest (below the threshold: it alone
explains the inconsistency) (:func:`consistency_test`).  ``identify(..., physical=True)`` raises
:class:`~youbot_model.exceptions.ParameterError` naming that body — the result is refused; with
``physical=False`` the verdict is in
:attr:`~youbot_model.identify.result.IdentificationResult.consistency`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import scipy.optimize
import scipy.stats

from youbot_model import dynamics
from youbot_model.exceptions import ParameterError
from youbot_model.identify.result import CONSISTENCY_LEVEL, Consistency, base_parameter_labels, body_labels
from youbot_model.identify.wls import WLSFit

__all__ = [
    "ReducedProblem",
    "consistency_test",
    "log_cholesky",
    "physical_fit",
    "pseudo_inertia",
    "reduce_problem",
]

_FIT = {"ftol": 1e-6, "xtol": 1e-10, "gtol": 1e-10, "max_nfev": 400}  # least_squares(method="lm")


def log_cholesky(pi: object, item: str = "body") -> np.ndarray:
    """The log-Cholesky parameters θ (10,) of a body: the inverse of
    ``pinocchio.LogCholeskyParameters(θ).toDynamicParameters()``.

    The pseudo-inertia ``J = [[Σ, h], [hᵀ, m]]`` (``pinocchio.PseudoInertia``, Σ = ∫ r rᵀ dm) is
    factored as ``J = U Uᵀ`` with ``U`` upper triangular (the Cholesky factor of the reversed
    matrix); ``U = e^α [[e^d1, s12, s13, t1], [0, e^d2, s23, t2], [0, 0, e^d3, t3], [0, 0, 0, 1]]``
    gives θ = (α, d1, d2, d3, s12, s23, s13, t1, t2, t3) in Pinocchio's order.

    Args:
        pi: 10 dynamic parameters [kg, kg·m, kg·m²] (order of
            :data:`~youbot_model.identify.result.PARAMETER_NAMES`).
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


def pseudo_inertia(pi10: np.ndarray) -> np.ndarray:
    """The 4×4 pseudo-inertia ``J = [[Σ, h], [hᵀ, m]]`` [kg·m², kg·m, kg] of a body's 10 dynamic
    parameters [kg, kg·m, kg·m²] (``pinocchio.PseudoInertia``); positive definite for a physical
    body."""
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


class ReducedProblem(NamedTuple):
    """The weighted data term reduced by QR: ``‖W (A x − y)‖² = ‖R_K π + R_f φ − c‖² + const``.

    Attributes:
        RK: ``R_b[:, :rank] @ K`` (p, 10 nb) [1/(N·m) × torque per parameter].
        Rf: ``R_b[:, rank:]`` (p, 2n), the friction columns.
        c: ``Q_bᵀ W y`` (p,) [1].
    """

    RK: np.ndarray
    Rf: np.ndarray
    c: np.ndarray


def reduce_problem(A: np.ndarray, y: np.ndarray, wls: WLSFit, bp: dynamics.BaseParameters) -> ReducedProblem:
    """The QR reduction of the weighted data term (module docstring) of the regressor ``A``
    (N n, p), the torques ``y`` (N n,) [N·m] and the weights of ``wls``."""
    Q, R = np.linalg.qr(A * wls.weights[:, None], mode="reduced")
    return ReducedProblem(R[:, : bp.rank] @ bp.regroup, R[:, bp.rank :], Q.T @ (y * wls.weights))


def physical_fit(model: pin.Model, red: ReducedProblem, phi_wls: np.ndarray, eps: float, known: np.ndarray,
                 free: int | None = None, max_nfev: int | None = None,
                 T: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, str]:  # fmt: skip
    """The log-Cholesky fit (module docstring); returns (π (10 nb,) [kg, kg·m, kg·m²], the friction
    coefficients φ (m,) (``[d; f]`` [N·m·s/rad, N·m] and the friction model's further terms,
    :mod:`~youbot_model.identify.friction`), the optimiser's status).

    ``phi_wls`` is the WLS friction (the start), ``eps`` the prior's weight ε, ``known`` the known
    parts (10 nb,) and ``max_nfev`` the evaluations at most (default 400).  The friction is
    ``φ = T u`` with ``u = ψ² ≥ 0`` (``T``: the model's
    :meth:`~youbot_model.identify.friction.FrictionModel.nonnegative_map`; default the identity,
    ``d, f ≥ 0``).

    Body b is ``known_b + π(θ_b)``.  ``free``: a body whose 10 parameters are fitted whole as plain
    (unconstrained, possibly non-physical) numbers instead, with the prior
    ``ε (π_b − π_b,nom) / scale`` (used to find which body makes an estimate inconsistent)."""  # fmt: skip
    nb = model.njoints - 1
    P = 10 * nb
    m = red.Rf.shape[1]
    T = np.eye(m) if T is None else np.asarray(T, dtype=float)
    RfT = red.Rf @ T
    pi_nom = dynamics.parameter_vector(model)
    known = known.copy()
    labels = body_labels(model)
    theta0 = np.concatenate([log_cholesky((pi_nom - known)[10 * b : 10 * b + 10], labels[b])
                             for b in range(nb)])  # fmt: skip
    D = eps * _prior_scale(pi_nom - known)
    if free is not None:
        fb = slice(10 * free, 10 * free + 10)
        theta0[fb], known[fb] = pi_nom[fb], 0.0
        D[fb] = eps / _parameter_scale(pi_nom[fb])
    prior_jac = np.hstack([np.diag(D), np.zeros((P, m))])

    def params(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pi, jac = _from_log_cholesky(x[:P], nb, free)
        return pi + known, jac

    def residual(x: np.ndarray) -> np.ndarray:
        pi, _ = params(x)
        return np.concatenate([red.RK @ pi + RfT @ (x[P:] ** 2) - red.c, D * (x[:P] - theta0)])

    def jacobian(x: np.ndarray) -> np.ndarray:
        _, jac = params(x)
        return np.vstack([np.hstack([red.RK @ jac, RfT * (2.0 * x[P:])[None, :]]), prior_jac])

    u0 = np.linalg.solve(T, phi_wls)
    psi0 = np.sqrt(np.maximum(u0, 1e-3 * max(float(np.abs(u0).max()), 1e-6)))
    options = dict(_FIT, max_nfev=max_nfev or _FIT["max_nfev"])
    sol = scipy.optimize.least_squares(residual, np.concatenate([theta0, psi0]), jac=jacobian, method="lm",
                                       x_scale="jac", **options)  # fmt: skip
    pi, _ = params(sol.x)
    return pi, T @ (sol.x[P:] ** 2), f"{sol.message} ({sol.nfev} evaluations)"


def _distance2(red: ReducedProblem, wls: WLSFit, pi: np.ndarray, phi: np.ndarray) -> float:
    """``d²`` of the module docstring: ``‖R_b (x − x̂)‖² / s²`` (R_b x̂ = c, R_b square)."""
    v = red.RK @ pi + red.Rf @ phi - red.c
    return float(v @ v) / wls.s2


def consistency_test(model: pin.Model, bp: dynamics.BaseParameters, red: ReducedProblem, wls: WLSFit,
                     pi: np.ndarray, phi: np.ndarray, eps: float, known: np.ndarray,
                     T: np.ndarray | None = None,
                     names: tuple[str, ...] = ("d", "f")) -> Consistency:  # fmt: skip
    """The χ² test of the module docstring; when it fails, the body whose release (its
    parameters unconstrained, the others kept physical) brings ``d²`` lowest.

    ``pi`` (10 nb,) [kg, kg·m, kg·m²] and ``phi`` (m,) (``[d; f]`` [N·m·s/rad, N·m], then the
    blocks ``names`` beyond) are the physical fit; ``eps``, ``known`` and ``T`` as for
    :func:`physical_fit`."""
    d2 = _distance2(red, wls, pi, phi)
    p = bp.rank + phi.size
    threshold = float(scipy.stats.chi2.ppf(CONSISTENCY_LEVEL, p))
    z = (np.concatenate([bp.regroup @ pi, phi]) - wls.theta) / wls.stderr
    k = int(np.argmax(np.abs(z)))
    joints = list(model.names)[1:]
    if k < bp.rank:
        worst = base_parameter_labels(model, bp)[k]
    else:
        j = k - bp.rank
        worst = f"{joints[j % model.nv]}.{names[j // model.nv]}"
    body, body_d2 = None, None
    if d2 > threshold:
        released = []
        for b in range(model.njoints - 1):
            pi_b, phi_b, _ = physical_fit(model, red, wls.theta[bp.rank :], eps, known, free=b, max_nfev=200,
                                          T=T)  # fmt: skip
            released.append(_distance2(red, wls, pi_b, phi_b))
        b = int(np.argmin(released))
        body, body_d2 = body_labels(model)[b], released[b]
    return Consistency(d2, threshold, p, worst, float(z[k]), body, body_d2)
