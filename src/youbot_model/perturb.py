"""Models with deliberately wrong inertial parameters (what an adaptive controller starts from).

Per body, three seeded factors drawn uniformly from [1 − p, 1 + p] scale the mass, the centre
of mass lever (the vector) and the rotational inertia about the centre of mass (the whole
tensor).  Scaling the tensor as a whole keeps it positive definite and inside the triangle
inequality, so the perturbed model stays physically consistent (its mass matrix stays positive
definite, which inertia-shaped gains need).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from youbot_model.exceptions import OptionError
from youbot_model.validation import as_seed

__all__ = ["perturbed_model"]


def perturbed_model(model: pin.Model, fraction: float, seed: int = 0) -> pin.Model:
    """A copy of ``model`` whose bodies' mass, lever and inertia are each scaled by a seeded
    factor in [1 − fraction, 1 + fraction].

    Args:
        model: the true model.
        fraction: p in [0, 0.9] (0.5 = every parameter off by up to ±50 %).
        seed: seed of ``numpy.random.default_rng``, an integer >= 0.

    Raises:
        OptionError: ``fraction`` not a number in [0, 0.9]; ``seed`` not an integer >= 0.
    """
    try:
        p = float(fraction)
    except (TypeError, ValueError):
        raise OptionError(f"perturb: expected a fraction in [0, 0.9], got {fraction!r}") from None
    if not (0.0 <= p <= 0.9):
        raise OptionError(f"perturb: expected a fraction in [0, 0.9], got {fraction!r}")
    rng = np.random.default_rng(as_seed(seed))
    out = model.copy()
    for jid in range(1, model.njoints):
        I = model.inertias[jid]
        f_m, f_c, f_i = rng.uniform(1.0 - p, 1.0 + p, 3)
        out.inertias[jid] = pin.Inertia(I.mass * f_m, I.lever * f_c, I.inertia * f_i)
    return out
