"""Fault injection: named faults as data, run on both plants behind the
:class:`~control.core.safety.SafeController`, each checked against a bound derived before the run.

::

    youbot faults --out out/faults                         # both matrices: every fault × plant
    rows = run_matrix(["nan", "drop"], plants=["pinocchio"], duration=7.0, matrix="primary")
    render_markdown(load_doc("out/faults/faults.json"))    # the tables, as a string

**Two matrices** (:data:`MATRICES`), the same faults (:data:`FAULTS`), the adaptive controller
with every body's mass, lever and inertia off by up to ±50 % (friction unknown) at the thesis
hardware's period T = 2.5 ms, wrapped in a ``SafeController`` with ``policy="hold"``
(``on_missed="clamp"``), 10 s per run (one period of the excitation):

* ``primary``: a tracking task with headroom, chosen by an a-priori criterion (:func:`a_priori`,
  computed before any run and printed in the tables): for every fault the predicted peak demand
  ≤ 80 % of every effort limit, the reference's peak |q̇| ≤ 50 % of every velocity limit, and a
  gain margin ≥ 2 of the one-period-delayed loop for every mode gain s (the eigenvalues of
  M⁻¹M̂, K_v = k M̂ scales the true loop's modes by them) — which sets ω
  (:func:`delay_bandwidth`), the same gains for every fault.  The reference is
  :func:`control.experiments.scenarios.moderate_reference`; the noise is one encoder tick of the
  youBot; the ``limit`` fault drives arm_joint_4 past its lower limit.  The linear bounds hold for
  this loop: the command's exit status is its verdict.
* ``stress``: ``frantic`` (the hardware demo's excitation) at ω = 150 rad/s, at the torque
  limits: the criterion is reported, not required; rows beyond it saturate and may fail their
  (linear) bounds — reported as failures, with the a-priori figure that predicted them.

The submodules, one concept each: :mod:`~control.experiments.faults.loop` (the linear sampled-loop
theory), :mod:`~control.experiments.faults.injections` (the sensor and actuator hooks),
:mod:`~control.experiments.faults.bounds` (each fault's bound and its reason),
:mod:`~control.experiments.faults.catalogue` (how each fault is applied: :data:`FAULTS`,
:data:`MATRICES`), :mod:`~control.experiments.faults.criterion` (the a-priori criterion),
:mod:`~control.experiments.faults.runner` (:func:`run_fault`, :func:`run_matrix`) and
:mod:`~control.experiments.faults.report` (the Markdown tables and the faults.json document).
"""

from control.experiments.faults.bounds import SIGMAS, Bound, Context
from control.experiments.faults.catalogue import (
    DURATION,
    ENCODER_TICK,
    FAULTS,
    MATRICES,
    PERIOD,
    PERTURB,
    PLANTS,
    Fault,
    Matrix,
    faults_of,
    get_matrix,
)
from control.experiments.faults.criterion import (
    DELAY_MARGIN,
    DEMAND_FRACTION,
    VELOCITY_FRACTION,
    a_priori,
    delay_bandwidth,
    delayed_margin,
    mode_gain_range,
)
from control.experiments.faults.injections import Corrupt, DelayOne, DropEvery, IntoLimit
from control.experiments.faults.loop import Loop, noise_propagation, sampled_loop
from control.experiments.faults.report import (
    faults_document,
    format_cell,
    load_doc,
    matrix_entry,
    render_markdown,
    render_summary,
    render_table,
)
from control.experiments.faults.runner import FaultRun, run_fault, run_matrix, simulate_fault

__all__ = [
    "DELAY_MARGIN",
    "DEMAND_FRACTION",
    "DURATION",
    "ENCODER_TICK",
    "FAULTS",
    "MATRICES",
    "PERIOD",
    "PERTURB",
    "PLANTS",
    "SIGMAS",
    "VELOCITY_FRACTION",
    "Bound",
    "Context",
    "Corrupt",
    "DelayOne",
    "DropEvery",
    "Fault",
    "FaultRun",
    "IntoLimit",
    "Loop",
    "Matrix",
    "a_priori",
    "delay_bandwidth",
    "delayed_margin",
    "faults_document",
    "faults_of",
    "format_cell",
    "get_matrix",
    "load_doc",
    "matrix_entry",
    "mode_gain_range",
    "noise_propagation",
    "render_markdown",
    "render_summary",
    "render_table",
    "run_fault",
    "run_matrix",
    "sampled_loop",
    "simulate_fault",
]
