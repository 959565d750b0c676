"""Identified parameters and parameter files: the gripper's known share, and the write-back.

:func:`write_params` turns the identified robot into a parameter file that
``youbot_model.load("fixed", params=PATH)`` loads with exactly the identified inertias;
:func:`gripper_parameters` is the gripper's share of the fixed arm's bodies (the known part of the
physical fit) and :func:`link_parameters` the dynamic parameters of a parameter-file link entry.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import scipy.linalg
import yaml

from youbot_model import dynamics
from youbot_model.exceptions import OptionError, ParameterError
from youbot_model.identify.physical import pseudo_inertia
from youbot_model.identify.result import IdentificationResult
from youbot_model.params import ARM_LINK_NAMES, check_inertia, inertia_matrix, load_params, params_path

__all__ = ["gripper_parameters", "link_parameters", "write_params"]


def gripper_parameters(base_params: str | Path = "kuka") -> np.ndarray:
    """The gripper's share of the fixed arm's bodies (10 nb,) [kg, kg·m, kg·m²], joint frames.

    Body 5 of ``youbot_model.load("fixed", params=base_params)`` is ``arm_link_5`` merged with the
    palm and the two locked fingers; their share is body 5 minus the file's ``arm_link_5`` entry
    (Pinocchio's own merge, so it is exact); the other bodies have no gripper part (zeros).
    """
    from youbot_model.description import load

    model = load("fixed", params=base_params).model
    out = np.zeros(dynamics.n_parameters(model))
    link = load_params(base_params)["links"]["arm_link_5"]
    out[-10:] = dynamics.parameter_vector(model)[-10:] - link_parameters(link)
    return out


def _inertial(pi10: np.ndarray) -> dict[str, Any]:
    """A parameter-file link entry {mass [kg], com [m], inertia about the COM [kg·m²]}."""
    I = pin.Inertia.FromDynamicParameters(np.asarray(pi10, dtype=float))
    c, Ic = I.lever, I.inertia
    return {"mass": float(I.mass), "com": [float(v) for v in c],
            "inertia": [float(Ic[0, 0]), float(Ic[0, 1]), float(Ic[0, 2]), float(Ic[1, 1]), float(Ic[1, 2]),
                        float(Ic[2, 2])]}  # fmt: skip


def link_parameters(entry: Mapping[str, Any]) -> np.ndarray:
    """Dynamic parameters (10,) [kg, kg·m, kg·m²] of a parameter-file link entry (``mass`` [kg],
    ``com`` [m], ``inertia`` about the COM [kg·m²]), in the link frame, about its origin."""
    com = np.asarray(entry["com"], dtype=float)
    return pin.Inertia(float(entry["mass"]), com, inertia_matrix(entry["inertia"])).toDynamicParameters()


def _physical_with_margin(pi10: np.ndarray) -> bool:
    J = pseudo_inertia(pi10)
    ev = np.linalg.eigvalsh(J)
    if not (pi10[0] > 0 and ev[0] > 1e-9 * ev[-1]):
        return False
    try:
        check_inertia(pin.Inertia.FromDynamicParameters(pi10).inertia, "body")
    except ParameterError:
        return False
    return True


def _write_friction(joints: dict[str, Any], result: IdentificationResult) -> None:
    """The identified friction law per joint (keys of :func:`write_params`), old keys replaced."""
    n, fm = result.n, result.friction_model
    phi = result.physical_friction
    delta = result.asymmetry
    for i, jname in enumerate(result.model.names[1:]):
        entry = joints[jname]
        for key in _FRICTION_KEYS:
            entry.pop(key, None)
        entry["damping"] = float(phi[i])
        entry["friction"] = float(phi[n + i])
        f_s = None if result.static_friction is None else float(result.static_friction[i])
        if fm.stribeck and result.stribeck_velocity is not None:
            entry["friction_static"], entry["stribeck_velocity"] = f_s, float(result.stribeck_velocity[i])
        elif fm.stick and result.stick is not None and f_s is not None and f_s > phi[n + i]:
            entry["friction_static"], entry["stribeck_velocity"] = f_s, float(result.stick.velocity[i])
        if fm.asymmetric:
            entry["friction_asymmetry"] = float(np.clip(delta[i], -phi[n + i], phi[n + i]))


#: The optional friction keys of a parameter file's joint entry (beyond damping and friction).
_FRICTION_KEYS = ("friction_static", "stribeck_velocity", "friction_asymmetry")


def write_params(result: IdentificationResult, path: str | Path, base_params: str | Path = "kuka") -> Path:
    """Write the identified physical robot as a parameter file (layout of ``urdf/params/kuka.yaml``).

    Everything is copied from ``base_params`` (kinematics, limits, gripper, base) except:

    * ``links.arm_link_i`` (i = 1..4): mass, centre of mass [m] and inertia about it [kg·m²] of
      the identified body i (body i is arm_link_i alone);
    * ``links.arm_link_5``: the identified body 5 (arm_link_5 + palm + locked fingers) minus the
      base file's gripper share.  When the gripper was the known part of the fit (``identify``'s
      default ``gripper="kuka"`` with ``base_params="kuka"``), that is the identified
      ``arm_link_5`` itself, a physical link by construction, and the gripper is the base file's.
      Otherwise (body 5 identified whole) the remainder may not be a physical link: the gripper
      keeps its geometry but its palm and finger masses are scaled by a factor ``s`` (its
      inertias, boxes of fixed size, scale with them): ``s = 1`` when the remainder is physical,
      else half the largest factor that leaves a physical remainder (``scipy.linalg.eigh`` of the
      pseudo-inertias); ``identification.gripper_mass_scale`` records ``s``;
    * ``joints.arm_joint_i``: ``damping`` = d_i, ``friction`` = f_i of the physical fit, and the
      identified friction law's further terms (:mod:`~youbot_model.identify.friction`): a
      Stribeck law's ``friction_static`` f_s [N·m] and ``stribeck_velocity`` v_s [rad/s]; a
      stiction-aware model's static band as ``friction_static`` with its stick velocity as
      ``stribeck_velocity`` (when the band lies above the Coulomb level); an asymmetric law's
      ``friction_asymmetry`` δ [N·m] (the + direction's level is f + δ, the − direction's f − δ);
    * ``name``, ``about`` and an ``identification`` section (source, settings, RMS, the friction
      model, how it was selected and the stick velocities).

    ``arm_link_0`` and the base are not identifiable on the fixed arm and are kept.  So
    ``youbot_model.load("fixed", params=path).model`` has exactly the identified inertias
    (:func:`youbot_model.dynamics.parameter_vector` equal to ``result.physical``) and friction.

    Args:
        result: from :func:`~youbot_model.identify.fit.identify` on the fixed-base arm (5 joints,
            gripper mounted).
        path: the ``.yaml`` file to write.
        base_params: the parameter set to copy (``"kuka"``, ``"thesis"`` or a path); its
            kinematics must be those of ``result.model``.

    Returns:
        The path written.

    Raises:
        OptionError: ``path`` is not a ``.yaml`` file name, or ``base_params`` describes another
            arm (different joint placements) than the one identified.
        ParameterError: an identified body cannot be written as a physical link.
    """
    from youbot_model.description import load

    path = Path(path)
    if path.suffix not in (".yaml", ".yml"):
        raise OptionError(f"path: expected a .yaml file name (what load(params=...) accepts), "
                          f"got {str(path)!r}")
    model = result.model
    nominal = load("fixed", params=base_params).model
    if nominal.njoints != model.njoints or any(
        not nominal.jointPlacements[j].isApprox(model.jointPlacements[j], 1e-12)
        for j in range(1, model.njoints)
    ):
        raise OptionError(f"base_params {base_params!r} describes another arm than the identified model "
                          "(joint placements differ)")  # fmt: skip
    data = copy.deepcopy(load_params(base_params))
    nb = model.njoints - 1
    links = [f"arm_link_{i}" for i in range(1, nb + 1)]
    if nb != len(ARM_LINK_NAMES) - 1:
        raise OptionError(f"write_params: expected the 5-joint arm, got {nb} bodies")
    pi = result.physical
    for b, link in enumerate(links[:-1]):
        data["links"][link] = _inertial(pi[10 * b : 10 * b + 10])
    # body 5 = arm_link_5 + gripper share (palm + fingers, fixed to it in the locked model)
    last = 10 * (nb - 1)
    gripper = dynamics.parameter_vector(nominal)[last:] - link_parameters(data["links"][links[-1]])
    body = pi[last:]
    scale = 1.0
    known_gripper = np.allclose(result.known[last:], gripper, rtol=1e-12, atol=1e-15)
    if not known_gripper and not _physical_with_margin(body - gripper):
        if np.allclose(gripper, 0.0):
            raise ParameterError("identified body is not a physical link", item=links[-1])
        lam = scipy.linalg.eigh(pseudo_inertia(gripper), pseudo_inertia(body), eigvals_only=True)
        scale = 0.5 / float(lam.max()) if lam.max() > 0 else 1.0
        scale = min(scale, 1.0)
    rest = body - scale * gripper
    if not known_gripper and not _physical_with_margin(rest):
        raise ParameterError("identified body minus the gripper is not a physical link", item=links[-1])
    data["links"][links[-1]] = _inertial(rest)
    if scale != 1.0:
        data["gripper"]["palm"]["mass"] = float(data["gripper"]["palm"]["mass"]) * scale
        data["gripper"]["finger"]["mass"] = float(data["gripper"]["finger"]["mass"]) * scale
    _write_friction(data["joints"], result)
    data["name"] = path.stem
    data["about"] = f"identified from {result.source} (everything else from {params_path(base_params).name})"
    data["identification"] = {
        "source": result.source,
        "base_params": str(base_params),
        "settings": {k: v for k, v in result.settings._asdict().items()},
        "gripper_mass_scale": scale,
        "physical_residual_rms_Nm": [float(v) for v in result.physical_residual_rms],
        "friction_model": result.friction_model.name,
        "friction_selected_on": result.selected_on,
        "stick_velocity": None if result.stick is None else [float(v) for v in result.stick.velocity],
    }
    header = ("# youBot parameters identified by youbot_model.identify (tools/identify.py).  SI units: m,\n"
              "# rad, kg, kg*m^2, N*m, N*m*s/rad.  Links arm_link_1..5 and the joints' damping and friction\n"
              "# are identified; everything else is copied from the base parameter set.\n")  # fmt: skip
    text = header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110)
    from youbot_model.files import atomic_path

    with atomic_path(path) as tmp:  # an interrupted or refused write leaves the previous file
        tmp.write_text(text)
        load_params(tmp)
    return path
