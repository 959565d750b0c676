"""Identification of the arm's inertial and friction parameters from a logged excitation run.

From a log of joint positions, velocities and torques (our ``log.npz``, a CSV or a ROS bag recorded
from a real arm, see :func:`load_recording`) this package estimates

1. the **base parameters** (the identifiable combinations of the 10 inertial parameters per
   body, :func:`youbot_model.dynamics.base_parameters`) and the **friction coefficients**
   (viscous ``d`` and Coulomb ``f`` per joint, thesis eq. 41) by weighted least squares, with
   their standard errors;
2. separately, a **physically consistent full parameter set**: every body parametrised by its
   10 log-Cholesky parameters (Rucker & Wensing 2022, ``pinocchio.LogCholeskyParameters``: any
   10 numbers are a body with a positive mass and a positive-definite inertia that satisfies the
   triangle inequality), fitted to the same torques by ``scipy.optimize.least_squares`` from the
   nominal model, with ``d ≥ 0``, ``f ≥ 0``.

The model (thesis eq. 24 with the friction of eq. 41; the rigid-body terms are eqs. 34–40)::

    τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + d ⊙ q̇ + f ⊙ tanh(q̇ / w)
      = Y(q, q̇, q̈) π + Y_F(q̇) [d; f]                 (Pinocchio's joint torque regressor)
      = Y_b(q, q̇, q̈) π_b + Y_F(q̇) [d; f]             (base regressor, π_b = K π)

``π`` holds 10 parameters per moving body in Pinocchio's order ``[m, m c_x, m c_y, m c_z, I_xx,
I_xy, I_yy, I_xz, I_yz, I_zz]`` [kg, kg·m, kg·m²], in the body's joint frame, the rotational
inertia about the joint frame's origin (:func:`youbot_model.dynamics.parameter_vector`).  For the
fixed-base arm (``youbot_model.load("fixed")``) body i is ``arm_link_i`` merged with the links
fixed to it: body 5 is ``arm_link_5`` + the gripper palm + the two (locked) fingers;
``arm_link_0`` is welded to the world and has no parameters.  The Coulomb sign is smoothed as
``tanh(q̇ / w)`` with ``w`` = :data:`COULOMB_WIDTH` = 1e-3 rad/s by default, the law of
:class:`control.sim.plants.PinocchioPlant` (below ``w`` the Coulomb torque is a steep viscous one).

One module per step (every public name is re-exported here: ``from youbot_model import
identify as idf; idf.identify(...)``):

* :mod:`~youbot_model.identify.recording`: the input, ``log.npz``, CSV, a ROS recording or a
  mapping (:class:`Recording`, :func:`load_recording`, :func:`read_joint_states`,
  :func:`save_csv`);
* :mod:`~youbot_model.identify.ros`: ``sensor_msgs/JointState`` from ROS 1 and ROS 2 bags and
  ``rostopic echo -p`` CSV files (:class:`JointStates`, :func:`read_bag`,
  :func:`read_rostopic_csv`);
* :mod:`~youbot_model.identify.checks`: the recording's plausibility (sample times, joint
  limits, the angle convention: :func:`time_problems`, :func:`limit_problems`,
  :func:`convert_convention`);
* :mod:`~youbot_model.identify.preprocessing`: resampling, the zero-phase filter, the derivatives,
  the trimming and the regressor rows (:class:`FilterSettings`, :func:`prepare`,
  :func:`regressors`);
* :mod:`~youbot_model.identify.friction`: the friction models (viscous + Coulomb, Stribeck,
  asymmetric Coulomb, each also stiction-aware) and the stick band of a recording
  (:class:`FrictionModel`, :func:`stick_band`, :func:`static_band`);
* :mod:`~youbot_model.identify.selection`: every friction model fitted and one selected on
  held-out data or by cross-validation (:func:`fit_candidate`, :func:`select_model`);
* :mod:`~youbot_model.identify.wls`: the weighted least squares and its standard errors;
* :mod:`~youbot_model.identify.physical`: the log-Cholesky parametrisation
  (:func:`log_cholesky`), the physically consistent fit and the χ² test of the WLS estimate;
* :mod:`~youbot_model.identify.result`: :class:`IdentificationResult`, its :class:`Evaluation`
  on other logs, :class:`Consistency`;
* :mod:`~youbot_model.identify.fit`: :func:`identify`, the whole pipeline;
* :mod:`~youbot_model.identify.params_io`: the write-back as a parameter file
  (:func:`write_params`) and the gripper's known share (:func:`gripper_parameters`);
* :mod:`~youbot_model.identify.synthetic`: the acceptance experiment's data
  (:func:`perturbed_robot`, :func:`synthetic_log`).
"""

from youbot_model.identify.checks import (
    CONVENTIONS,
    GAP_FACTOR,
    LIMIT_TOLERANCE,
    PERIOD_RANGE,
    convert_convention,
    enforce,
    increasing_order,
    limit_problems,
    time_problems,
)
from youbot_model.identify.fit import MIN_MOVING, MIN_RANGE, identify
from youbot_model.identify.friction import (
    FRICTION_LAWS,
    FRICTION_MODELS,
    STICK_DWELL,
    STRIBECK_GRID,
    FrictionModel,
    StickBand,
    friction_columns,
    friction_model,
    friction_torque,
    static_band,
    stick_band,
    stuck_samples,
    velocity_noise,
)
from youbot_model.identify.params_io import gripper_parameters, link_parameters, write_params
from youbot_model.identify.physical import log_cholesky, pseudo_inertia
from youbot_model.identify.preprocessing import (
    COULOMB_WIDTH,
    DEFAULT_CUTOFF,
    DEFAULT_ORDER,
    FilterSettings,
    Samples,
    filter_settings,
    make_lowpass,
    prepare,
    regressors,
    sample_period,
)
from youbot_model.identify.recording import (
    CSV_COLUMNS,
    CSV_TIME,
    Recording,
    load_recording,
    read_joint_states,
    save_csv,
)
from youbot_model.identify.result import (
    CONSISTENCY_LEVEL,
    PARAMETER_NAMES,
    PARAMETER_UNITS,
    Consistency,
    Evaluation,
    IdentificationResult,
    base_parameter_labels,
    body_labels,
)
from youbot_model.identify.ros import (
    JOINT_STATE_TYPES,
    JointStates,
    bag_path,
    is_rostopic_csv,
    read_bag,
    read_rostopic_csv,
)
from youbot_model.identify.selection import (
    SELECTION_TOLERANCE,
    Candidate,
    FitData,
    HeldOut,
    cross_validation,
    fit_candidate,
    select_model,
)
from youbot_model.identify.synthetic import (
    TRUTH_FIELDS,
    perturbed_robot,
    stored_truth,
    synthetic_log,
    truth_arrays,
)
from youbot_model.identify.wls import WLSFit, masked_rms, weighted_least_squares

__all__ = [
    "CONSISTENCY_LEVEL",
    "CONVENTIONS",
    "COULOMB_WIDTH",
    "CSV_COLUMNS",
    "CSV_TIME",
    "DEFAULT_CUTOFF",
    "DEFAULT_ORDER",
    "FRICTION_LAWS",
    "FRICTION_MODELS",
    "GAP_FACTOR",
    "JOINT_STATE_TYPES",
    "LIMIT_TOLERANCE",
    "MIN_MOVING",
    "MIN_RANGE",
    "PARAMETER_NAMES",
    "PARAMETER_UNITS",
    "PERIOD_RANGE",
    "SELECTION_TOLERANCE",
    "STICK_DWELL",
    "STRIBECK_GRID",
    "TRUTH_FIELDS",
    "Candidate",
    "Consistency",
    "Evaluation",
    "FilterSettings",
    "FitData",
    "FrictionModel",
    "HeldOut",
    "IdentificationResult",
    "JointStates",
    "Recording",
    "Samples",
    "StickBand",
    "WLSFit",
    "bag_path",
    "base_parameter_labels",
    "body_labels",
    "convert_convention",
    "cross_validation",
    "enforce",
    "filter_settings",
    "fit_candidate",
    "friction_columns",
    "friction_model",
    "friction_torque",
    "gripper_parameters",
    "identify",
    "increasing_order",
    "is_rostopic_csv",
    "limit_problems",
    "link_parameters",
    "load_recording",
    "log_cholesky",
    "make_lowpass",
    "masked_rms",
    "perturbed_robot",
    "prepare",
    "pseudo_inertia",
    "read_bag",
    "read_joint_states",
    "read_rostopic_csv",
    "regressors",
    "sample_period",
    "save_csv",
    "select_model",
    "static_band",
    "stick_band",
    "stored_truth",
    "stuck_samples",
    "synthetic_log",
    "time_problems",
    "truth_arrays",
    "velocity_noise",
    "weighted_least_squares",
    "write_params",
]
