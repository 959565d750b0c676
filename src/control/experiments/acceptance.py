"""The closed-loop acceptance matrix of the adaptive controller: named runs of the scenarios.

Each entry of :data:`RUNS` is one :func:`control.experiments.scenarios.run_scenario` call (the
same as ``youbot simulate``): a scenario on a plant under a controller at a control period and
jitter for a duration.  :func:`run_acceptance` runs one (``quick``: ten-fold shorter, for a
smoke test); ``youbot acceptance`` prints the whole matrix as a table.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from control.experiments.scenarios import run_scenario

__all__ = ["COLUMNS", "EXTRA_METRICS", "RUNS", "AcceptanceRun", "extra_metrics", "labels", "run_acceptance"]


class AcceptanceRun(NamedTuple):
    """One run of the acceptance matrix.

    Attributes:
        label: the run's label (several runs share one: the same motion on other plants or
            under other controllers).
        scenario: name of the scenario (:data:`control.experiments.scenarios.SCENARIOS`).
        plant: ``"pinocchio"`` or ``"mujoco"``.
        controller: name of the controller (:data:`control.experiments.scenarios.CONTROLLERS`).
        period: control period [s].
        jitter: half-width of the period jitter [s].
        duration: simulated time [s].
    """

    label: str
    scenario: str
    plant: str
    controller: str
    period: float
    jitter: float
    duration: float


#: The acceptance matrix, in the order of the table.
RUNS: tuple[AcceptanceRun, ...] = tuple(AcceptanceRun(*r) for r in (
    ("frantic-1ms", "frantic", "pinocchio", "adaptive", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "pinocchio", "adaptive-frozen", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "pinocchio", "pd-gravity", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "pinocchio", "computed-torque", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "mujoco", "adaptive", 1e-3, 0.0, 60.0),
    ("frantic-1ms", "frantic", "mujoco", "adaptive-frozen", 1e-3, 0.0, 60.0),
    ("frantic-2.5ms", "frantic", "pinocchio", "adaptive", 2.5e-3, 5e-4, 60.0),
    ("frantic-2.5ms", "frantic", "mujoco", "adaptive", 2.5e-3, 5e-4, 60.0),
    ("circle20", "circle20", "pinocchio", "adaptive", 1e-3, 0.0, 15.0),
    ("circle20", "circle20", "mujoco", "adaptive", 1e-3, 0.0, 15.0),
    ("circle90", "circle90", "pinocchio", "adaptive", 1e-3, 0.0, 15.0),
    ("circle90", "circle90", "mujoco", "adaptive", 1e-3, 0.0, 15.0),
    ("line300", "line300", "pinocchio", "adaptive", 1e-3, 0.0, 5.0),
    ("line300", "line300", "mujoco", "adaptive", 1e-3, 0.0, 5.0),
    ("flatcircle", "flatcircle", "pinocchio", "adaptive", 1e-3, 0.0, 13.0),
    ("flatcircle", "flatcircle", "mujoco", "adaptive", 1e-3, 0.0, 13.0),
    ("hold", "hold", "pinocchio", "gravity", 1e-3, 0.0, 5.0),
    ("hold", "hold", "mujoco", "gravity", 1e-3, 0.0, 5.0),
    ("frantic-10min", "frantic", "pinocchio", "adaptive", 1e-3, 0.0, 600.0),
))  # fmt: skip

#: The metrics of the table's columns (of :func:`run_acceptance`'s result).
COLUMNS = ("final_joint_error_rad", "final_position_error_m", "max_torque_ratio", "wall_time_s")
#: Metrics shown in the table's "extra" column when a run has them.
EXTRA_METRICS = ("drift_after_release_m_per_s", "weight_norm_change_last_half")


def labels() -> list[str]:
    """The label of every run of :data:`RUNS`, in order (repeated where runs share one)."""
    return [run.label for run in RUNS]


def run_acceptance(run: AcceptanceRun, quick: bool = False) -> dict[str, Any]:
    """The metrics of one run (:func:`control.experiments.scenarios.run_scenario`); ``quick``
    divides its duration by 10."""
    return run_scenario(run.scenario, plant=run.plant, controller=run.controller, period=run.period,
                        jitter=run.jitter, duration=run.duration / 10 if quick else run.duration,
                        progress=False).metrics  # fmt: skip


def extra_metrics(metrics: dict[str, Any]) -> dict[str, Any]:
    """The :data:`EXTRA_METRICS` a run has (not None)."""
    return {k: metrics[k] for k in EXTRA_METRICS if k in metrics and metrics[k] is not None}
