"""The compiled hot path of the control loop, its contract with the Python code, and when it is used.

:mod:`control.core.fastpath._ext` is a C++ extension built with the package (``setup.py``) against
the headers of the installed Pinocchio (the ``pin`` wheel, header-only use plus its
``libpinocchio_default`` instantiations) and pybind11.  It holds three kernels, each the same
arithmetic as the Python code it replaces, one call per control period instead of dozens of
Python and numpy calls:

* :class:`AdaptiveKernel`: :meth:`control.core.adaptive.AdaptiveController.torque` (thesis eqs.
  43, 49, 57, 61–64): K_v = k M̂(q), the Slotine–Li regressor (two or four joint-torque-regressor
  calls), the friction subnet, saturation and the weight update;
* :class:`GuidanceKernel`: :meth:`control.core.guidance.JacobianGuidance.update` with the ``"log"``
  orientation error and every model joint solved (thesis eqs. 10, 13, 18, 21, 22, 72):
  kinematics, J, J̇q̇, damped least squares, joint-limit clamping, the residual;
* :class:`PlantKernel`: :class:`control.sim.plants.PinocchioPlant`'s integrator (ABA, the friction
  law of :mod:`control.sim.plants.friction` linearly implicit, Newton at the kink of tanh)
  without external wrenches;

and ``cartesian_step``, the guidance and adaptive kernels back to back (:mod:`control.core.loop`).

The Python classes keep every option check, error and report; they call a kernel only in the
configurations it implements and fall back to their Python code otherwise (``fast=False``
forces the Python code; so does the environment variable ``YOUBOT_FASTPATH=0``).  An
installation whose kernels cannot run with the running Pinocchio (not built, not loadable, built
against another release) says so once, with a :class:`KernelsUnavailableWarning` that tells how
to build them.
``tests/test_fastpath.py`` compares each kernel with the Python path on random states.

The kernels receive their model as :func:`model_spec`: the joints (parent, type, axis,
placement), the inertias as Pinocchio's dynamic parameters, the armature, gravity and the one
frame they need, rebuilt into a ``pinocchio::Model`` on the C++ side.

The contract
------------
Every number the two sides must agree on is defined once, in the C++ source (its namespace
``contract``), and exported by the extension; this module re-exports it under the same names,
read from the extension when it is built (even when ``YOUBOT_FASTPATH=0`` disables its use) and
otherwise from :data:`FALLBACK_CONSTANTS`, the same values written out here so that the Python
code runs without the extension (``tests/test_fastpath.py`` checks each of them against the
extension's).  The names:

* model spec: ``PLACEMENT_SIZE`` (12: a placement ``[R row-major | t]``), ``INERTIA_SIZE`` (10:
  Pinocchio's dynamic parameters of a body), :data:`JOINT_TYPES` (Pinocchio joint short name →
  type code);
* the adaptive kernel's returned flags ``A_NONFINITE`` (a non-finite input or demand: nothing
  was updated) and ``A_SATURATED``; the rows of its output array (``nv`` columns each):
  ``ROW_E``, ``ROW_DE``, ``ROW_R``, ``ROW_TAU``, ``ROW_DEMAND``, ``ROW_SATURATED`` (1.0 where
  saturated), then the per-part torques ``ROW_INERTIA``, ``ROW_CORIOLIS``, ``ROW_GRAVITY``,
  ``ROW_FRICTION``, ``ROW_FEEDBACK``, ``ROW_NN``; the row counts ``ROWS_PLAIN`` (no per-part
  torques), ``ROWS_SUBNETS`` (recorded) and ``ROWS_SUBNETS_NN`` (with the learned subnet);
* the guidance kernel's returned flags: the :class:`~control.core.guidance.GuidanceStatus` bits
  ``G_NEAR_SINGULAR``, ``G_JOINT_LIMIT`` below ``G_STATUS_MASK``, and ``G_NONFINITE`` (the task
  error or rates, a joint target or the residual are not finite: ``X`` not written, so no NaN
  or infinity is ever returned as a target; the caller raises), ``G_REDIRECT``
  (``limits="redirect"`` and a joint predicted out: the Python code re-solves); the columns
  of its output ``X`` (``n`` rows):
  ``X_E`` (e_θ), ``X_DQ`` (q̇_d), ``X_DDQ`` (q̈_d), ``X_LIMITED`` (1.0 for a joint clamped at its
  limits), ``X_COLS`` of them; the entries of its ``info`` vector: ``INFO_SIGMA``,
  ``INFO_DAMPING``, ``INFO_MANIPULABILITY``, ``INFO_RESIDUAL``, ``INFO_SIZE`` of them; its
  constructor codes ``WEIGHTING_NONE`` / ``WEIGHTING_MATRIX`` / ``WEIGHTING_ERROR_ONLY`` and
  ``LIMITS_OFF`` / ``LIMITS_CLAMP`` / ``LIMITS_REDIRECT``;
* the plant kernel's returned flag ``P_NONFINITE`` (the state became non-finite; not written)
  and ``MAX_SUBSTEPS``, the most substeps one call integrates;
* ``cartesian_step`` returns the guidance flags (``STEP_GUIDANCE_MASK``) ``|`` the controller's
  flags ``<< STEP_CONTROLLER_SHIFT``.

There is no limit on the number of joints: which joints the guidance limited is a column of
``X``, not a bit of the returned flags.

What the kernels check
----------------------
The Python classes check their arguments and raise the toolkit's errors; the kernels check
again, as the last line, before they touch any memory, so that no call can crash the
interpreter: the model spec (at least one joint, every array's shape against the joint count,
each parent index below its joint's index, known joint type codes, the frame's parent joint in
range), every array against the sizes of the model (inputs: float64 of native byte order and
the expected shape, any strides; outputs, written in place: also writable, aligned and
C-contiguous), the mode codes, the scalars (periods, substep lengths and widths finite and > 0,
``0 <= n <= MAX_SUBSTEPS`` substeps) and that ``self`` is a constructed kernel.  A bad value or
shape raises ValueError, a bad index IndexError, a wrong type or dtype TypeError, each naming
the argument and what was expected.  ``tests/test_kernel_safety.py`` fuzzes every entry point
(in a subprocess: a crash fails the test) and runs the kernel tests under AddressSanitizer.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import warnings

import numpy as np
import pinocchio as pin  # loads libpinocchio_default, which the extension links against

from youbot_model import dynamics

#: The contract's values as the C++ source defines them (namespace ``contract`` of
#: ``_kernels.cpp``), used when the extension is not built; see the module docstring.
FALLBACK_CONSTANTS: dict[str, int] = {
    "PLACEMENT_SIZE": 12, "INERTIA_SIZE": 10,
    "A_NONFINITE": 1, "A_SATURATED": 2,
    "ROW_E": 0, "ROW_DE": 1, "ROW_R": 2, "ROW_TAU": 3, "ROW_DEMAND": 4, "ROW_SATURATED": 5,
    "ROW_INERTIA": 6, "ROW_CORIOLIS": 7, "ROW_GRAVITY": 8, "ROW_FRICTION": 9, "ROW_FEEDBACK": 10,
    "ROW_NN": 11, "ROWS_PLAIN": 6, "ROWS_SUBNETS": 11, "ROWS_SUBNETS_NN": 12,
    "G_NEAR_SINGULAR": 1, "G_JOINT_LIMIT": 2, "G_STATUS_MASK": 0xFF, "G_NONFINITE": 1 << 8,
    "G_REDIRECT": 1 << 9,
    "X_E": 0, "X_DQ": 1, "X_DDQ": 2, "X_LIMITED": 3, "X_COLS": 4,
    "INFO_SIGMA": 0, "INFO_DAMPING": 1, "INFO_MANIPULABILITY": 2, "INFO_RESIDUAL": 3, "INFO_SIZE": 4,
    "WEIGHTING_NONE": 0, "WEIGHTING_MATRIX": 1, "WEIGHTING_ERROR_ONLY": 2,
    "LIMITS_OFF": 0, "LIMITS_CLAMP": 1, "LIMITS_REDIRECT": 2,
    "P_NONFINITE": 1, "MAX_SUBSTEPS": 1_000_000,
    "STEP_CONTROLLER_SHIFT": 16, "STEP_GUIDANCE_MASK": (1 << 16) - 1,
}  # fmt: skip
#: The joint type codes of the C++ source (``contract::JOINT_TYPES``), used without the extension.
FALLBACK_JOINT_TYPES: dict[str, int] = {
    "JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2, "JointModelPX": 3, "JointModelPY": 4,
    "JointModelPZ": 5, "JointModelRevoluteUnaligned": 6, "JointModelPrismaticUnaligned": 7,
}  # fmt: skip


class KernelsUnavailableWarning(UserWarning):
    """The installation has no usable kernels: :data:`BUILD_PROBLEM` (not built, not loadable,
    built against another Pinocchio release).  Issued once per process, at the first
    :func:`available` call (the first controller, guidance or plant built); the controllers and
    plants then run their Python code (same results, slower).  The message says how to build
    the kernels for the running Pinocchio.  ``warnings.simplefilter("ignore",
    KernelsUnavailableWarning)`` silences it."""


try:
    import control.core.fastpath._ext as _built  # compiled: no stub, mypy takes it as Any
except ImportError as exc:  # built without the extension (YOUBOT_BUILD_EXTENSION=0), no compiler, or
    _built = None  # compiled against another Pinocchio whose libpinocchio_default it cannot link with
    if importlib.util.find_spec(f"{__name__}._ext") is None:
        REASON = "the compiled extension control.core.fastpath._ext is not built"
    else:
        REASON = (f"the compiled extension control.core.fastpath._ext does not load with Pinocchio "
                  f"{pin.__version__} ({exc})")  # fmt: skip
else:
    REASON = ""
    if not hasattr(_built, "CONSTANTS"):  # a build of the sources before the contract was exported
        REASON = "control.core.fastpath._ext is an old build without its contract: reinstall the package"
        _built = None


def compiled_constants() -> dict[str, object] | None:
    """The contract as the compiled extension exports it: every integer constant by name plus
    ``"JOINT_TYPES"``; None when the extension is not built.  Read even when the kernels are not
    used (``YOUBOT_FASTPATH=0``, another Pinocchio release), for the test of the contract."""
    if _built is None:
        return None
    out: dict[str, object] = {name: getattr(_built, name) for name in _built.CONSTANTS}
    out["JOINT_TYPES"] = dict(_built.JOINT_TYPES)
    return out


def _value(name: str) -> int:
    """The contract's constant ``name``: the extension's, else :data:`FALLBACK_CONSTANTS`' (also
    for a build of other sources that lacks it: its kernels are then not used, see :data:`ext`)."""
    return int(getattr(_built, name)) if hasattr(_built, name) else FALLBACK_CONSTANTS[name]


#: Pinocchio joint short name → the kernels' type code (the extension's, else the fallback).
JOINT_TYPES: dict[str, int] = dict(_built.JOINT_TYPES) if _built is not None else dict(FALLBACK_JOINT_TYPES)
PLACEMENT_SIZE: int = _value("PLACEMENT_SIZE")
INERTIA_SIZE: int = _value("INERTIA_SIZE")
A_NONFINITE: int = _value("A_NONFINITE")
A_SATURATED: int = _value("A_SATURATED")
ROW_E: int = _value("ROW_E")
ROW_DE: int = _value("ROW_DE")
ROW_R: int = _value("ROW_R")
ROW_TAU: int = _value("ROW_TAU")
ROW_DEMAND: int = _value("ROW_DEMAND")
ROW_SATURATED: int = _value("ROW_SATURATED")
ROW_INERTIA: int = _value("ROW_INERTIA")
ROW_CORIOLIS: int = _value("ROW_CORIOLIS")
ROW_GRAVITY: int = _value("ROW_GRAVITY")
ROW_FRICTION: int = _value("ROW_FRICTION")
ROW_FEEDBACK: int = _value("ROW_FEEDBACK")
ROW_NN: int = _value("ROW_NN")
ROWS_PLAIN: int = _value("ROWS_PLAIN")
ROWS_SUBNETS: int = _value("ROWS_SUBNETS")
ROWS_SUBNETS_NN: int = _value("ROWS_SUBNETS_NN")
G_NEAR_SINGULAR: int = _value("G_NEAR_SINGULAR")
G_JOINT_LIMIT: int = _value("G_JOINT_LIMIT")
G_STATUS_MASK: int = _value("G_STATUS_MASK")
G_NONFINITE: int = _value("G_NONFINITE")
G_REDIRECT: int = _value("G_REDIRECT")
X_E: int = _value("X_E")
X_DQ: int = _value("X_DQ")
X_DDQ: int = _value("X_DDQ")
X_LIMITED: int = _value("X_LIMITED")
X_COLS: int = _value("X_COLS")
INFO_SIGMA: int = _value("INFO_SIGMA")
INFO_DAMPING: int = _value("INFO_DAMPING")
INFO_MANIPULABILITY: int = _value("INFO_MANIPULABILITY")
INFO_RESIDUAL: int = _value("INFO_RESIDUAL")
INFO_SIZE: int = _value("INFO_SIZE")
WEIGHTING_NONE: int = _value("WEIGHTING_NONE")
WEIGHTING_MATRIX: int = _value("WEIGHTING_MATRIX")
WEIGHTING_ERROR_ONLY: int = _value("WEIGHTING_ERROR_ONLY")
LIMITS_OFF: int = _value("LIMITS_OFF")
LIMITS_CLAMP: int = _value("LIMITS_CLAMP")
LIMITS_REDIRECT: int = _value("LIMITS_REDIRECT")
P_NONFINITE: int = _value("P_NONFINITE")
MAX_SUBSTEPS: int = _value("MAX_SUBSTEPS")
STEP_CONTROLLER_SHIFT: int = _value("STEP_CONTROLLER_SHIFT")
STEP_GUIDANCE_MASK: int = _value("STEP_GUIDANCE_MASK")

#: The extension module when its kernels are used, else None (:data:`REASON` says why).
ext = _built
if ext is not None and set(ext.CONSTANTS) != set(FALLBACK_CONSTANTS):  # a build of other sources
    REASON = ("control.core.fastpath._ext was built from other sources (its contract differs from this "
              "module's): reinstall the package")  # fmt: skip
    ext = None
if ext is not None and ext.PINOCCHIO_VERSION != pin.__version__:
    REASON = (f"control.core.fastpath._ext was built against Pinocchio {ext.PINOCCHIO_VERSION}, this is "
              f"{pin.__version__}")  # fmt: skip
    ext = None
#: Why the installed kernels cannot run with this Pinocchio ("" when they can: YOUBOT_FASTPATH=0
#: alone is no problem); reported once by :class:`KernelsUnavailableWarning`.
BUILD_PROBLEM: str = REASON
if ext is not None and os.environ.get("YOUBOT_FASTPATH", "1") == "0":
    REASON = "disabled by YOUBOT_FASTPATH=0"
    ext = None

__all__ = [
    "A_NONFINITE",
    "A_SATURATED",
    "BUILD_PROBLEM",
    "FALLBACK_CONSTANTS",
    "FALLBACK_JOINT_TYPES",
    "G_JOINT_LIMIT",
    "G_NEAR_SINGULAR",
    "G_NONFINITE",
    "G_REDIRECT",
    "G_STATUS_MASK",
    "INERTIA_SIZE",
    "INFO_DAMPING",
    "INFO_MANIPULABILITY",
    "INFO_RESIDUAL",
    "INFO_SIGMA",
    "INFO_SIZE",
    "JOINT_TYPES",
    "LIMITS_CLAMP",
    "LIMITS_OFF",
    "LIMITS_REDIRECT",
    "MAX_SUBSTEPS",
    "PLACEMENT_SIZE",
    "P_NONFINITE",
    "REASON",
    "ROWS_PLAIN",
    "ROWS_SUBNETS",
    "ROWS_SUBNETS_NN",
    "ROW_CORIOLIS",
    "ROW_DE",
    "ROW_DEMAND",
    "ROW_E",
    "ROW_FEEDBACK",
    "ROW_FRICTION",
    "ROW_GRAVITY",
    "ROW_INERTIA",
    "ROW_NN",
    "ROW_R",
    "ROW_SATURATED",
    "ROW_TAU",
    "STEP_CONTROLLER_SHIFT",
    "STEP_GUIDANCE_MASK",
    "WEIGHTING_ERROR_ONLY",
    "WEIGHTING_MATRIX",
    "WEIGHTING_NONE",
    "X_COLS",
    "X_DDQ",
    "X_DQ",
    "X_E",
    "X_LIMITED",
    "KernelsUnavailableWarning",
    "available",
    "compiled_constants",
    "ext",
    "model_spec",
    "unsupported_joint",
]


_warned = False


def available() -> bool:
    """Whether the compiled kernels can be used (else :data:`REASON` says why not).

    The first call that finds an installation problem (:data:`BUILD_PROBLEM`) issues the one
    :class:`KernelsUnavailableWarning` of the process.
    """
    global _warned
    if BUILD_PROBLEM and not _warned:
        _warned = True
        warnings.warn(
            f"{BUILD_PROBLEM}; the controllers and plants run their Python code (same results, slower). "
            f"To build the kernels for Pinocchio {pin.__version__}, reinstall the package from its "
            f"checkout with this environment's pip, which compiles them against the installed pin "
            f"(a C++17 compiler needed): `{sys.executable} -m pip install --force-reinstall --no-deps .` "
            f"(add --no-build-isolation if setuptools, pybind11 and cmeel-eigen are installed here)",
            KernelsUnavailableWarning, stacklevel=2,
        )  # fmt: skip
    return ext is not None


def unsupported_joint(model: pin.Model) -> str | None:
    """The first joint type the kernels do not implement (None: all are supported)."""
    for j in model.joints[1:]:
        if j.shortname() not in JOINT_TYPES:
            return j.shortname()
    return None


def model_spec(model: pin.Model, frame_id: int = 0) -> tuple:
    """The description of ``model`` the kernels rebuild (see the module docstring).

    Args:
        model: a model with at least one joint, whose joints all have one degree of freedom of
            the types in :data:`JOINT_TYPES`.
        frame_id: the frame the kernel needs (the tool frame of the guidance; 0 otherwise), in
            ``[0, model.nframes)``.

    Raises:
        ValueError: the model has no joint or a joint type the kernels do not implement.
        IndexError: ``frame_id`` is not a frame of the model.
    """
    nj = model.njoints - 1
    if nj < 1:
        raise ValueError("model_spec: the kernels need a model with at least one joint, got none")
    bad = unsupported_joint(model)
    if bad is not None:
        raise ValueError(f"model_spec: joint type {bad} is not implemented by the kernels "
                         f"(expected one of {sorted(JOINT_TYPES)})")  # fmt: skip
    nf = model.nframes
    if isinstance(frame_id, bool) or not isinstance(frame_id, int | np.integer) or not 0 <= frame_id < nf:
        raise IndexError(f"model_spec: frame_id: expected a frame index in [0, {nf}), got {frame_id!r}")
    frame_id = int(frame_id)  # (Pinocchio's vectors take Python ints only)
    axes = np.zeros((nj, 3))
    placements = np.zeros((nj, PLACEMENT_SIZE))
    types = []
    for i, j in enumerate(model.joints[1:]):
        name = j.shortname()
        types.append(JOINT_TYPES[name])
        if name.endswith("Unaligned"):
            axes[i] = j.extract().axis
        M = model.jointPlacements[i + 1]
        placements[i, :9] = M.rotation.reshape(-1)
        placements[i, 9:] = M.translation
    f = model.frames[frame_id]
    fp = np.concatenate([f.placement.rotation.reshape(-1), f.placement.translation])[None, :]
    parents = [int(model.parents[i]) for i in range(1, nj + 1)]
    inertias = dynamics.parameter_vector(model).reshape(nj, INERTIA_SIZE)
    return (parents, types, axes, placements, inertias, np.asarray(model.armature, dtype=np.float64).copy(),
            np.asarray(model.gravity.linear, dtype=np.float64).copy(), int(f.parentJoint), fp)
