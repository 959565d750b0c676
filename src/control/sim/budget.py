"""The memory of a :func:`~control.sim.simulation.simulate` log, estimated from the run's options
before the run and held to the memory budget (:mod:`youbot_model.budget`).

The log is preallocated for every period of the run (its arrays of :class:`SimResult` keys, one
row per logged period), and it keeps the controller's weight vector (``weights_vector``) with its
time every ``weight_log_every`` periods (:class:`~control.sim.simulation.SimConfig`), so its size
is known from the duration, the period, the arm's joints and the controller's weights before
anything runs: 86400 s at 1 kHz on the 5-joint youBot with the adaptive controller is about
60 GB, refused against the 2 GB budget at once instead of ending in a ``MemoryError`` or the swap;
the thesis' FLN controller (5275 weights) adds 42 kB per logged weight vector.
"""

from __future__ import annotations

from youbot_model.budget import check_memory, format_count

__all__ = ["LOG_BYTES_FIXED", "LOG_BYTES_PER_JOINT", "LOG_BYTES_PER_WEIGHT", "check_log_memory", "log_bytes"]

#: The log's bytes per logged period that do not depend on the joints: ``t``, ``status`` and the
#: tool poses (``tool_pos``, ``tool_rot`` and their desired ones): 26 float64 [bytes].
LOG_BYTES_FIXED = 208
#: The log's bytes per logged period and joint: ``q``, ``dq``, ``q_d``, ``dq_d``, ``ddq_d``,
#: ``tau``, ``e`` and the 5 subnet torques, 12 float64 [bytes].
LOG_BYTES_PER_JOINT = 96
#: The log's bytes per logged weight vector and weight (``weights``, float64), and for its time
#: (``t_w``) [bytes]; with :data:`LOG_BYTES_FIXED` and :data:`LOG_BYTES_PER_JOINT` it gives the
#: sizes of real logs (``hold``, ``frantic``; adaptive and thesis' FLN controllers, youBot and
#: Panda) to within the effort limits' few bytes.
LOG_BYTES_PER_WEIGHT = 8


def log_bytes(periods: float, nv: int, weights: int = 0, weight_periods: float = 0) -> float:
    """The estimated size [bytes] of a log of ``periods`` logged periods on an arm of ``nv``
    joints, whose controller has ``weights`` weights logged ``weight_periods`` times:
    ``periods × (LOG_BYTES_FIXED + nv × LOG_BYTES_PER_JOINT) + weight_periods × (weights + 1) ×
    LOG_BYTES_PER_WEIGHT`` (the ``+ 1``: the time of each weight vector)."""
    rows = float(periods) * (LOG_BYTES_FIXED + nv * LOG_BYTES_PER_JOINT)
    return rows + float(weight_periods) * (int(weights) + 1) * LOG_BYTES_PER_WEIGHT if weights else rows


def check_log_memory(periods: float, nv: int, duration: float, period: float, budget: float,
                     weights: int = 0, weight_periods: float = 0) -> None:  # fmt: skip
    """Raise :class:`~youbot_model.exceptions.OptionError` when the log of ``periods`` logged
    periods on ``nv`` joints, with ``weights`` weights logged ``weight_periods`` times
    (:func:`log_bytes`; a run of ``duration`` s at ``period`` s, for the message), would exceed
    ``budget`` [bytes] (``math.inf``: no bound); the message gives the estimate (per logged
    period, the weights' share included) and the budget."""
    what = f"duration {duration:g} s at period {period:g} s: the log of {nv} joints"
    if weights:
        what += f" and {format_count(weights)} weights ({format_count(weight_periods)} weight vectors)"
    each = log_bytes(periods, nv, weights, weight_periods) / periods if periods else 0.0
    check_memory(periods, each, what + ", logged periods", budget)
