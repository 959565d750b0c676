"""The compiled hot path of the control loop (issue 7), and when it is used.

:mod:`control.core.fastpath._ext` is a C++ extension built with the package (``setup.py``) against the
headers of the installed Pinocchio (the ``pin`` wheel, header-only use plus its
``libpinocchio_default`` instantiations) and pybind11.  It holds three kernels, each the same
arithmetic as the Python code it replaces, one call per control period instead of dozens of
Python and numpy calls (the profile of issue 7: 40 % of a Python step was numpy's per-call
overhead, 36 % the interpreter, 8 % Pinocchio itself):

* :class:`AdaptiveKernel`: :meth:`control.core.adaptive.AdaptiveController.torque` (thesis eqs.
  43, 49, 57, 61–64): K_v = k M̂(q), the Slotine–Li regressor (two or four joint-torque-regressor
  calls), the friction subnet, saturation and the weight update;
* :class:`GuidanceKernel`: :meth:`control.core.guidance.JacobianGuidance.update` with the ``"log"``
  orientation error and every model joint solved (thesis eqs. 10, 13, 18, 21, 22, 72):
  kinematics, J, J̇q̇, damped least squares, joint-limit clamping, the residual;
* :class:`PlantKernel`: :class:`control.sim.plants.PinocchioPlant`'s integrator (ABA, implicit
  friction, Newton at the kink of tanh) without external wrenches.

The Python classes keep every option check, error and report; they call a kernel only in the
configurations it implements and fall back to their Python code otherwise (``fast=False``
forces the Python code; so does the environment variable ``YOUBOT_FASTPATH=0``).
``tests/test_fastpath.py`` compares each kernel with the Python path on random states.

The kernels receive their model as :func:`model_spec`: the joints (parent, type, axis,
placement), the inertias as Pinocchio's dynamic parameters, the armature, gravity and the one
frame they need, rebuilt into a ``pinocchio::Model`` on the C++ side.
"""

from __future__ import annotations

import os

import numpy as np
import pinocchio as pin  # loads libpinocchio_default, which the extension links against

from youbot_model import dynamics

__all__ = ["REASON", "available", "model_spec", "unsupported_joint"]

_TYPES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2, "JointModelPX": 3, "JointModelPY": 4,
          "JointModelPZ": 5, "JointModelRevoluteUnaligned": 6, "JointModelPrismaticUnaligned": 7}  # fmt: skip

try:
    from control.core.fastpath import _ext as ext
except ImportError as exc:  # built without the extension (YOUBOT_BUILD_EXTENSION=0) or no compiler
    ext = None
    REASON = f"the compiled extension control.core.fastpath._ext is not available ({exc})"
else:
    if ext.PINOCCHIO_VERSION != pin.__version__:
        REASON = (f"control.core.fastpath._ext was built against Pinocchio {ext.PINOCCHIO_VERSION}, this is "
                  f"{pin.__version__}: reinstall the package")  # fmt: skip
        ext = None
    else:
        REASON = ""
if ext is not None and os.environ.get("YOUBOT_FASTPATH", "1") == "0":
    REASON = "disabled by YOUBOT_FASTPATH=0"
    ext = None


def available() -> bool:
    """Whether the compiled kernels can be used (else :data:`REASON` says why not)."""
    return ext is not None


def unsupported_joint(model: pin.Model) -> str | None:
    """The first joint type the kernels do not implement (None: all are supported)."""
    for j in model.joints[1:]:
        if j.shortname() not in _TYPES:
            return j.shortname()
    return None


def model_spec(model: pin.Model, frame_id: int = 0) -> tuple:
    """The description of ``model`` the kernels rebuild (see the module docstring).

    Args:
        model: a model whose joints all have one degree of freedom of the types in ``_TYPES``.
        frame_id: the frame the kernel needs (the tool frame of the guidance; 0 otherwise).
    """
    nj = model.njoints - 1
    axes = np.zeros((nj, 3))
    placements = np.zeros((nj, 12))
    types = []
    for i, j in enumerate(model.joints[1:]):
        name = j.shortname()
        types.append(_TYPES[name])
        if name.endswith("Unaligned"):
            axes[i] = j.extract().axis
        M = model.jointPlacements[i + 1]
        placements[i, :9] = M.rotation.reshape(-1)
        placements[i, 9:] = M.translation
    f = model.frames[frame_id]
    fp = np.concatenate([f.placement.rotation.reshape(-1), f.placement.translation])[None, :]
    parents = [int(model.parents[i]) for i in range(1, nj + 1)]
    inertias = dynamics.parameter_vector(model).reshape(nj, 10)
    return (parents, types, axes, placements, inertias, np.asarray(model.armature, dtype=np.float64).copy(),
            np.asarray(model.gravity.linear, dtype=np.float64).copy(), int(f.parentJoint), fp)
