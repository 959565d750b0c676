"""Benchmark of the control loop: is the controller ready for a hard real-time 1 ms loop?

``youbot bench [--quick] [--json FILE] [--sim-duration S] [--profile N]`` (:mod:`control.apps.bench`)
prints, for the 5-joint arm (``base="fixed"``) and the 8-joint mobile model (``base="planar"``,
the guidance in ``base="freedoms"`` mode: every joint solved), the median and the 99th percentile
of the time per call of

* ``control_step``: one full adaptive control step, :meth:`control.core.loop.CartesianLoop.step`
  from a Cartesian sample: the guidance update (FK, J, J̇q̇, damped least squares) then the
  adaptive torque (regressor, torque, saturation, weight update), with ``record_subnets=False``
  (the loop's fast path); ``control_step_composed`` the same as two calls
  (:meth:`JacobianGuidance.update`, then :meth:`AdaptiveController.torque`);
  ``control_step_subnets`` with the per-subnet torques recorded; ``control_step_nn`` the loop
  step of ``adaptive-nn`` (the learned residual subnet, :data:`control.experiments.controllers.NN_OPTIONS`;
  headline ``nn_step_ratio`` = its median over ``control_step``'s, ``nn_torque_ratio`` the same
  for the torque alone); ``control_step_thesis_fln`` the composed step with the thesis'
  functional-link network (``thesis-fln``, :class:`~control.core.thesis_fln.ThesisFLNController`,
  numpy; headline ``thesis_fln_step_ratio`` = its median over ``control_step_composed``'s,
  ``thesis_fln_torque_ratio`` the same for ``torque_thesis_fln`` over ``torque``), timed in the
  same run right after the regressor law's (:func:`~control.experiments.bench.fast.time_controller_steps`);
  ``control_step_python``
  the composed step on the Python code (``fast=False``: no compiled kernel), the column
  "Python code" of the table, for the controller's, the guidance's and the plant's rows too;
* ``guidance`` and ``torque`` alone, the Slotine–Li ``regressor``
  (:func:`youbot_model.dynamics.slotine_li_regressor`, the public, checked call),
  ``kinematics`` (FK + world-aligned tool Jacobian + ``J̇q̇``), and one 1 ms ``plant_step`` of
  :class:`~control.sim.plants.PinocchioPlant` and of :class:`~control.sim.plants.MuJoCoPlant`;

and, side by side with the ratio, the same quantities computed with the project's numpy
implementation of the thesis' formulas (:mod:`youbot_model.poe`, :mod:`youbot_model.lagrange`):

* reference ``kinematics``: PoE FK, world Jacobian (thesis eqs. 7, 14-18) and ``J̇ q̇`` from one
  pass of the prefix products;
* reference ``regressor``: ``M q̈_r + C(q, q̇) q̇_r + g`` from the Lagrangian ``M``, Christoffel
  ``C`` and ``g`` (thesis eqs. 34-40), one pass over the chain;
* reference ``control_step``: the same step on those formulas: PoE kinematics, ``log3``
  orientation error, damped least squares with ``numpy.linalg`` (``eigvalsh``, ``solve``),
  ``τ = M̂ q̈_r + Ĉ q̇_r + ĝ + Y_F θ̂_F + k M̂ r``, saturation and the friction-weight update.
  The thesis' formulas give ``M, C, g`` but no regressor, so the inertial-weight update
  ``Ŵ += T Γ φ rᵀ`` has nothing to work on and is left out: the reference does *less* work
  than the fast step, the ratio is a lower bound.  Its torque is checked against the fast one
  (same weights, adaptation off) and the agreement printed;
* reference ``plant_step``: one substep of the Pinocchio plant's integrator (position
  midpoint, linearly-implicit friction) with the Lagrangian ``M, C, g`` and ``numpy.linalg.solve``
  (without the plant's Newton iterations at the kink of ``tanh``, which are rare).

Finally the closed loop: simulated seconds per wall-clock second of the ``frantic`` scenario at
1 ms on both plants (:func:`control.experiments.scenarios.run_scenario`, ``--sim-duration`` simulated
seconds, default 5 s instead of the scenario's 60 s; everything the loop does per period is
included: reference sampling, logging, metrics).

Timing: every quantity is called ``--repeat`` times (default 5000; 1000 for the slow
reference), each call timed alone with ``time.perf_counter``, after a warm-up, with the garbage
collector disabled; the states cycle through 1000 precomputed ones near the circles' start pose
(:data:`control.experiments.setups.CIRCLE_START_DEG`, away from singularities)
(consistent Cartesian samples: the tool's own pose moved by 20 µm, a tracking error of
~1e-4 rad, no torque saturates).  Medians and p99 are
printed per call in µs, with the spread; a timing is flagged *noisy* when ``p99 > 3 × median``
or the interquartile range exceeds half the median (a shared, loaded machine: see the load
average printed before and after).  ``--quick`` runs a few iterations and a 0.1 s simulation,
to prove that the benchmark works (the test suite), not to measure.

``--json FILE`` writes everything; the headline keys are ``control_step_us_median``,
``control_step_us_p99``, ``reference_step_us_median``, ``speedup_vs_reference``,
``regressor_us_median``, ``sim_realtime_factor`` (Pinocchio plant) and
``sim_realtime_factor_mujoco`` (5-joint arm), plus the ``mobile_*`` twins of the 8-joint model
and the per-model tables under ``models``.

The package, one part each: :mod:`~control.experiments.bench.timing` (the clock and the noise
flag), :mod:`~control.experiments.bench.cases` (the states and the timed objects),
:mod:`~control.experiments.bench.fast` (the toolkit's quantities),
:mod:`~control.experiments.bench.reference` (the thesis formulas),
:mod:`~control.experiments.bench.closed_loop` (``frantic`` and the profile),
:mod:`~control.experiments.bench.machine` (the machine),
:mod:`~control.experiments.bench.runner` (:func:`run` and :func:`report`) and
:mod:`~control.experiments.bench.scaling` (``--scaling``: the control step across arms of 5 to
10 joints against the bare Pinocchio calls it cannot avoid).
"""

from control.experiments.bench.fast import CONTROLLER_STEPS, time_controller_steps
from control.experiments.bench.machine import machine
from control.experiments.bench.runner import QUANTITIES, report, run
from control.experiments.bench.timing import NOISY_IQR, NOISY_P99, time_calls

__all__ = [
    "CONTROLLER_STEPS",
    "NOISY_IQR",
    "NOISY_P99",
    "QUANTITIES",
    "machine",
    "report",
    "run",
    "time_calls",
    "time_controller_steps",
]
