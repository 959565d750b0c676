"""Desired trajectories for the youBot: the thesis' circles, lines, excitation, object capture, filter.

Every Cartesian trajectory returns a :class:`CartesianSample` — the desired state the thesis'
Jacobian guidance starts from (thesis eq. (19): desired pose, its velocity and acceleration) —
and every joint trajectory a :class:`JointSample` (``q_d, q̇_d, q̈_d`` of thesis eqs. (21)–(23)).

* :class:`Circle` — the thesis ch. 4 circles (20 mm, 90 mm, then 100 mm "flat circle directly
  adjacent the device base"), orientation held constant ("three static dimensions of
  orientation"), with an optional smooth spin-up from rest.
* :class:`Line` — the ch. 4 line trace (≈ 300 mm along x), minimum-jerk profile.
* :class:`Excitation` — the "seemingly frantic motion" of the ch. 4 hardware demo that engages
  and refines the adaptive weights: a Swevers-style finite Fourier series per joint (Swevers,
  Ganseman, Tükel, De Schutter and Van Brussel 1997, "Optimal robot excitation and
  identification") whose position, velocity and
  acceleration stay inside given limits for *all* times, by analytic bounds.
* :class:`FourierExcitation` and :class:`TabulatedTrajectory` — periodic joint references that
  start at rest: a rest-to-rest Fourier series, and a table (:func:`load_trajectory` reads the
  CSV :func:`write_trajectory` writes, e.g. ``youbot identify design``'s) repeated periodically.
* :class:`ObjectCapture` — the ch. 4 object-capture mission: the base drives at a constant planar
  velocity while the effector, pointing down, matches a passing object.
* :class:`OperatorFilter` — the ch. 1 ("Kinematic Guidance", last paragraphs) operator-input
  filter: "the absence of input declares the current position as the desired state, otherwise
  the input heading is linearly filtered to determine desired position, velocity and
  acceleration states".

Conventions: SI units (m, rad, s); positions, velocities and angular velocities in the world
frame unless stated otherwise.  Angular velocities are *spatial* (world-frame) ones,
``Ṙ = ŵ R``; ``dw`` is the time derivative of that world-frame ``w``.  The samples are exact
(analytic derivatives, no finite differences).

Errors: arguments are checked at the constructors and at ``sample``/``update``.  A wrong shape
raises :class:`~youbot_model.exceptions.ShapeError`, NaN/inf in an array or in a time raises
:class:`~youbot_model.exceptions.NonFiniteError`, and an out-of-range option (a non-positive
period, radius or duration, a joint start outside its limits, a NaN period, ...) raises
:class:`~youbot_model.exceptions.OptionError` (as :func:`~youbot_model.validation.as_positive`
does); unknown profile or frame names raise :class:`~youbot_model.exceptions.UnknownNameError`.
Times may be any finite number, negative included (see each class for what happens before its
start).

One module per concept: :mod:`~control.core.trajectories.samples` (the two sample types),
:mod:`~control.core.trajectories.profiles` (the smooth steps), :mod:`~control.core.trajectories.cartesian`
(circle, line, object capture), :mod:`~control.core.trajectories.excitation`,
:mod:`~control.core.trajectories.operator_filter`, :mod:`~control.core.trajectories.periodic`
and :mod:`~control.core.trajectories.checks` (the argument checks); every public name of these is
re-exported here, and they import numpy only (no Pinocchio).  The optimal excitation design,
:mod:`~control.core.trajectories.design` (Pinocchio and SciPy), is imported from its module.
"""

from control.core.trajectories.cartesian import R_DOWN, Circle, Line, ObjectCapture
from control.core.trajectories.checks import ROTATION_TOL
from control.core.trajectories.excitation import Excitation
from control.core.trajectories.operator_filter import OperatorFilter
from control.core.trajectories.periodic import (
    PERIODIC_TOL,
    FourierExcitation,
    TabulatedTrajectory,
    load_trajectory,
    trajectory_header,
    write_trajectory,
)
from control.core.trajectories.profiles import PROFILES, cell_maxima, smooth_step
from control.core.trajectories.samples import CartesianSample, JointSample

__all__ = [
    "PERIODIC_TOL",
    "PROFILES",
    "ROTATION_TOL",
    "R_DOWN",
    "CartesianSample",
    "Circle",
    "Excitation",
    "FourierExcitation",
    "JointSample",
    "Line",
    "ObjectCapture",
    "OperatorFilter",
    "TabulatedTrajectory",
    "cell_maxima",
    "load_trajectory",
    "smooth_step",
    "trajectory_header",
    "write_trajectory",
]
