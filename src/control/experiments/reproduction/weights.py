"""The thesis' Fig. 4-6 quantity: each subnet's weights condensed to one number per joint.

"This summary condenses each matrix into six values representing the six joints" — the sum of
the weights of each subnet (friction, gravity, inertia, Coriolis) per joint.  The regressor law
(``adaptive``, ``structure="shared"``) has one physical parameter vector π̂ of 10 numbers per
body (Pinocchio's order: m, m c (3), the inertia (6)) shared by the inertia, Coriolis and
gravity subnets, then the friction weights (viscous per joint, then Coulomb per joint); per
body its gravity weights are m and m c, its inertia weights the inertia entries, which also
serve the Coriolis subnet.  The thesis' functional-link network (``thesis-fln``) keeps one
weight matrix ``Ŵ_s`` (n_basis × n) per subnet, concatenated in the order inertia, Coriolis,
gravity, friction (:func:`subnet_layout` reads the sizes from the controller); each is summed
over its basis rows, as the thesis did.
"""

from __future__ import annotations

import numpy as np

import youbot_model as ym
from control.experiments.controllers import make_controller

__all__ = ["SUBNETS", "subnet_layout", "weight_groups"]

#: The four subnets of the thesis' Fig. 4-6, in its panel order.
SUBNETS = ("friction", "gravity", "inertia", "coriolis")


def subnet_layout(controller: str, base: str, params: str) -> dict[str, int] | None:
    """The weights per subnet of ``controller`` on the youBot variant (``n_weights`` of a
    controller that has it, e.g. ``thesis-fln``; None for the regressor law and the others)."""
    if controller.startswith("adaptive"):
        return None
    model = ym.load(base, params).model
    n = getattr(make_controller(controller, model, model, 1e-3, True), "n_weights", None)
    return dict(n) if isinstance(n, dict) else None


def weight_groups(
    weights: np.ndarray, nv: int, layout: dict[str, int] | None = None
) -> dict[str, np.ndarray] | None:
    """The per-joint sums of each subnet's weights over a run (Fig. 4-6).

    Args:
        weights: the logged ``weights`` (T, n_w): the regressor law's (``n_w = 12 nv``: 10 per
            body, then 2 friction weights per joint), or, with ``layout``, one (n_basis × nv)
            matrix per subnet, concatenated in the layout's order.
        nv: the number of joints.
        layout: subnet name → its number of weights (:func:`subnet_layout`).

    Returns:
        subnet name (:data:`SUBNETS`) → (T, nv) sums [the weights' own units summed], the
        ``"coriolis"`` entry being the inertia weights (shared); None when the layout is not
        the regressor law's.
    """
    w = np.asarray(weights, dtype=float)
    if layout is not None:
        if w.ndim != 2 or w.shape[1] != sum(layout.values()) or set(layout) != set(SUBNETS):
            return None
        out, start = {}, 0
        for name, size in layout.items():
            out[name] = w[:, start : start + size].reshape(w.shape[0], size // nv, nv).sum(axis=1)
            start += size
        return out
    if w.ndim != 2 or w.shape[0] == 0 or w.shape[1] != 12 * nv:
        return None
    body = w[:, : 10 * nv].reshape(w.shape[0], nv, 10)
    inertia = body[:, :, 4:].sum(axis=2)
    return {
        "friction": w[:, 10 * nv : 11 * nv] + w[:, 11 * nv :],
        "gravity": body[:, :, :4].sum(axis=2),
        "inertia": inertia,
        "coriolis": inertia,
    }
