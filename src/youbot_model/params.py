"""Parameter files: the numbers behind a youBot description, read and checked.

A parameter file (``urdf/params/kuka.yaml``, ``urdf/params/thesis.yaml`` or one of the same
layout, e.g. written by identification) holds, in SI units: the arm mount, the joints (origin
``xyz`` [m] / ``rpy`` [rad], ``axis``, ``lower``/``upper`` [rad], ``effort`` [N·m], ``velocity``
[rad/s], ``damping`` [N·m·s/rad], ``friction`` [N·m]), the links (``mass`` [kg], ``com`` [m] in the
link frame, ``inertia`` [kg·m²] about the centre of mass as ``[ixx, ixy, ixz, iyy, iyz, izz]``), the
gripper and the base.  :func:`load_params` refuses a file that is not physically valid.

Numbers are read as YAML 1.2 reads them: ``1e-3``, ``2E5`` or ``1.0e3`` (an exponent without a dot
or without a sign: a string to YAML 1.1 and to PyYAML's own loaders) is the number 0.001,
200000.0, 1000.0.

Bounds (physically plausible for a robot arm; a value outside is a
:class:`~youbot_model.exceptions.ParameterError` naming the item, the value and the bound):

* joint ``effort``: ``0 < effort <=`` :data:`MAX_EFFORT` (1e4 N·m; N for the prismatic fingers);
* joint ``velocity``: ``0 < velocity <=`` :data:`MAX_VELOCITY` (100 rad/s; m/s for the fingers);
* joint ``lower``, ``upper``: ``|x| <=`` :data:`MAX_POSITION` (100 rad, about 16 turns; m for the
  fingers) and ``lower < upper``;
* every ``mass`` (links, base, wheels, plate, palm, finger): ``0 < mass <=`` :data:`MAX_MASS`
  (1e4 kg);
* inertias: symmetric, positive definite, principal moments satisfying the triangle inequality
  (:func:`check_inertia`); every number finite.

Friction of an arm joint (``joints.arm_joint_i``), SI: ``damping`` d [N·m·s/rad] and ``friction``
f [N·m] (the Coulomb level; for an asymmetric joint the mean of its two directions), both
``>= 0``, and the optional keys of a richer law (:data:`FRICTION_KEYS`):
``friction_static`` f_s [N·m] ``>= 0`` and ``stribeck_velocity`` v_s [rad/s] ``> 0`` (both or
neither: the Stribeck breakaway), ``friction_asymmetry`` δ [N·m] with ``|δ| <= f`` (the level is
f + δ in the positive direction, f − δ in the negative one).  The law, with w the width of the
smoothed sign (:class:`FrictionParameters`):

.. math::

    F(\\dot q) = d\\,\\dot q + \\bigl[f + (f_s - f)\\,e^{-(\\dot q / v_s)^2}\\bigr]
                 \\tanh(\\dot q / w) + \\delta\\,|\\tanh(\\dot q / w)|

(thesis eq. 41 is the case f_s = f, δ = 0).  :func:`joint_friction` reads the five coefficients
of every arm joint; ``youbot_model.load`` attaches them to the robot it builds
(``robot.friction_parameters``).
"""

from __future__ import annotations

import math
import re
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple, SupportsFloat

import numpy as np
import yaml

from youbot_model.exceptions import DescriptionError, ParameterError, UnknownNameError

__all__ = [
    "ARM_JOINT_NAMES",
    "ARM_LINK_NAMES",
    "FINGER_JOINT_NAMES",
    "FRICTION_KEYS",
    "MAX_EFFORT",
    "MAX_MASS",
    "MAX_POSITION",
    "MAX_VELOCITY",
    "PARAM_SETS",
    "PLAIN_STRIBECK_VELOCITY",
    "FrictionParameters",
    "check_inertia",
    "inertia_matrix",
    "joint_friction",
    "load_params",
    "params_path",
    "plain_params_file",
    "urdf_dir",
    "validate_params",
]

#: The parameter sets shipped with the package.
PARAM_SETS: tuple[str, ...] = ("kuka", "thesis")

ARM_JOINT_NAMES = tuple(f"arm_joint_{i}" for i in range(1, 6))
ARM_LINK_NAMES = tuple(f"arm_link_{i}" for i in range(0, 6))
FINGER_JOINT_NAMES = ("gripper_finger_joint_l", "gripper_finger_joint_r")

_JOINT_KEYS = ("xyz", "rpy", "axis", "lower", "upper", "effort", "velocity")

#: The optional friction keys of an arm joint (module docstring): f_s [N·m], v_s [rad/s], δ [N·m].
FRICTION_KEYS = ("friction_static", "stribeck_velocity", "friction_asymmetry")
#: v_s [rad/s] of :class:`FrictionParameters` for a joint without a Stribeck term (f_s = f: any
#: positive value gives the same law).
PLAIN_STRIBECK_VELOCITY = 1.0

#: Largest joint effort limit a parameter file may give [N·m] (N for a prismatic joint).
MAX_EFFORT = 1e4
#: Largest joint velocity limit [rad/s] (m/s for a prismatic joint).
MAX_VELOCITY = 100.0
#: Largest |lower|, |upper| position limit [rad] (m for a prismatic joint): about 16 turns.
MAX_POSITION = 100.0
#: Largest mass of a body [kg].
MAX_MASS = 1e4


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader that also reads the YAML 1.2 floats ``1e-3``, ``-2E+5``, ``1.0e3`` as
    floats (YAML 1.1's float pattern requires a dot and a signed exponent: PyYAML's own loaders
    return the string ``'1e-3'``)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def urdf_dir() -> Path:
    """Directory of the xacro sources, parameter files and generated URDFs (installed copy)."""
    return Path(str(resources.files("youbot_model") / "urdf"))


def params_path(params: str | Path) -> Path:
    """Path of a parameter set: a shipped name (``"kuka"``, ``"thesis"``) or a file path.

    Raises:
        UnknownNameError: a name that is neither a shipped set nor an existing file.
    """
    if isinstance(params, str) and params in PARAM_SETS:
        return urdf_dir() / "params" / f"{params}.yaml"
    p = Path(params)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return p.resolve()
    raise UnknownNameError("params", params, [*PARAM_SETS, "<path to an existing .yaml file>"])


def load_params(params: str | Path) -> dict[str, Any]:
    """Read and validate a parameter set (see the module docstring for the layout).

    Raises:
        UnknownNameError: unknown set name / missing file.
        DescriptionError: the file is not valid YAML or lacks a required entry.
        ParameterError: a value is physically invalid (the message names the file and the item).
    """
    path = params_path(params)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise DescriptionError(path, f"cannot read the file: {exc}") from exc
    try:  # bytes: YAML decodes UTF-8/16 itself and reports a bad byte as a YAMLError
        data = yaml.load(raw, Loader=_Loader)  # a SafeLoader: no Python objects
    except yaml.YAMLError as exc:
        raise DescriptionError(path, f"not valid YAML: {exc}") from exc
    except (ValueError, RecursionError) as exc:  # e.g. an integer of > 4300 digits, nesting too deep
        raise DescriptionError(path, f"not valid YAML: {type(exc).__name__}: {exc}") from exc
    if not isinstance(data, dict):
        raise DescriptionError(path, f"expected a mapping at the top level, got {type(data).__name__}")
    validate_params(data, path)
    return data


@contextmanager
def plain_params_file(params: str | Path) -> Iterator[Path]:
    """The parameter set ``params`` read and validated (:func:`load_params`), as a temporary YAML
    file whose numbers every YAML reader reads as numbers (``1e-3`` written ``0.001``): for
    readers of YAML 1.1, such as xacro's ``load_yaml``.  The file is removed on leaving the
    ``with`` block.

    Raises:
        as :func:`load_params`.
    """
    data = load_params(params)
    with tempfile.TemporaryDirectory(prefix="youbot_params_") as tmp:
        path = Path(tmp) / params_path(params).name
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        yield path


def validate_params(data: dict[str, Any], path: object = "<params>") -> None:
    """Check the layout and the physics of a parameter mapping; raise on the first problem.

    Every entry the xacro source reads is checked (type, length, finiteness, sign), so an
    accepted mapping expands into a URDF of finite numbers with positive masses and valid
    inertias.

    Raises:
        DescriptionError: ``data`` is not a mapping, or a section or entry is missing or not a
            mapping.
        ParameterError: a value is malformed or physically invalid (names the item).
    """
    if not isinstance(data, dict):
        raise DescriptionError(path, f"expected a mapping at the top level, got {type(data).__name__}")
    for key in ("arm_mount", "joints", "links", "gripper", "base"):
        if not isinstance(data.get(key), dict):
            raise DescriptionError(path, f"missing or malformed section '{key}'")
    mount = data["arm_mount"]
    for key, unit in (("xyz", "m"), ("rpy", "rad")):
        _vec(_entry(mount, key, path, "arm_mount"), 3, f"{key} [{unit}]", path, "arm_mount")
    for name in ARM_JOINT_NAMES:
        _check_joint(data["joints"].get(name), name, path)
    for name in ARM_LINK_NAMES:
        _check_body(data["links"].get(name), name, path)
    b = data["base"]
    _check_body(b, "base_link", path)
    _vec(_entry(b, "box_size", path, "base"), 3, "box_size [m]", path, "base", positive=True)
    _vec(_entry(b, "caster_offsets", path, "base"), 3, "caster_offsets [m]", path, "base")
    for key in ("wheel_radius", "wheel_width"):
        _positive(_entry(b, key, path, "base"), f"{key} [m]", path, "base")
    _mass(_entry(b, "wheel_mass", path, "base"), path, "base", "wheel_mass [kg]")
    plate = _mapping(_entry(b, "plate", path, "base"), path, "base: plate")
    _mass(_entry(plate, "mass", path, "base plate"), path, "base plate")
    _vec(_entry(plate, "xyz", path, "base plate"), 3, "xyz [m]", path, "base plate")
    _vec(_entry(plate, "size", path, "base plate"), 3, "size [m]", path, "base plate", positive=True)
    g = data["gripper"]
    for key in ("palm", "finger", "finger_joints", "tip_xyz"):
        if key not in g:
            raise DescriptionError(path, f"gripper: missing entry '{key}'")
    finger_joints = _mapping(g["finger_joints"], path, "gripper: finger_joints")
    for name in FINGER_JOINT_NAMES:
        _check_joint(finger_joints.get(name), name, path, damping=False)
    for part in ("palm", "finger"):
        entry = _mapping(g[part], path, f"gripper: {part}")
        _mass(entry.get("mass"), path, f"gripper {part}")
        _vec(entry.get("size"), 3, "size [m]", path, f"gripper {part}", positive=True)
    palm = g["palm"]
    for key, unit in (("xyz", "m"), ("rpy", "rad"), ("com", "m")):
        _vec(_entry(palm, key, path, "gripper palm"), 3, f"{key} [{unit}]", path, "gripper palm")
    _vec(g["tip_xyz"], 3, "tip_xyz [m]", path, "gripper")


class FrictionParameters(NamedTuple):
    """The friction coefficients of some joints (module docstring), one array entry per joint,
    every entry finite (a joint without a Stribeck term has ``static = coulomb`` and ``stribeck_velocity``
    :data:`PLAIN_STRIBECK_VELOCITY`, one without asymmetry ``asymmetry = 0``).

    Attributes:
        damping: d [N·m·s/rad] >= 0.
        coulomb: f [N·m] >= 0, the Coulomb level (the mean of the two directions).
        static: f_s [N·m] >= 0, the level at rest of the Stribeck law.
        stribeck_velocity: v_s [rad/s] > 0.
        asymmetry: δ [N·m], |δ| <= f.
        joints: the joint names, in the order of the arrays.
    """

    damping: np.ndarray
    coulomb: np.ndarray
    static: np.ndarray
    stribeck_velocity: np.ndarray
    asymmetry: np.ndarray
    joints: tuple[str, ...] = ARM_JOINT_NAMES

    @property
    def plain(self) -> bool:
        """Whether the law is viscous + Coulomb only (no Stribeck term, no asymmetry: thesis eq. 41)."""
        return bool(np.array_equal(self.static, self.coulomb) and not np.any(self.asymmetry))

    def torque(self, dq: object, width: float) -> np.ndarray:
        """The friction torque F(q̇) [N·m] of the module docstring at velocities ``dq`` [rad/s]
        (an array whose last axis runs over the joints), ``width`` w [rad/s] of the sign."""
        v = np.asarray(dq, dtype=np.float64)
        t = np.tanh(v / float(width))
        level = self.coulomb + (self.static - self.coulomb) * np.exp(-((v / self.stribeck_velocity) ** 2))
        return self.damping * v + level * t + self.asymmetry * np.abs(t)


def joint_friction(params: str | Path | dict[str, Any], joints: tuple[str, ...] = ARM_JOINT_NAMES
                   ) -> FrictionParameters:  # fmt: skip
    """The friction coefficients of the arm joints of a parameter set (module docstring).

    Args:
        params: a shipped name (``"kuka"``), a parameter file or an already loaded mapping
            (validated here).
        joints: the joints to read (default the five arm joints).

    Raises:
        as :func:`load_params` (a mapping: as :func:`validate_params`).
    """
    if isinstance(params, dict):
        validate_params(params)
        return _friction_of(params, tuple(joints))
    path = params_path(params)
    try:
        st = path.stat()
    except OSError:  # gone since: load_params reports it
        return _friction_of(load_params(path), tuple(joints))
    key = (str(path), st.st_mtime_ns, st.st_size, tuple(joints))
    if key not in _FRICTION_CACHE:  # a file read once per version (youbot_model.load calls this)
        if len(_FRICTION_CACHE) >= 64:
            _FRICTION_CACHE.clear()
        _FRICTION_CACHE[key] = _friction_of(load_params(path), tuple(joints))
    return _FRICTION_CACHE[key]


_FRICTION_CACHE: dict[tuple[str, int, int, tuple[str, ...]], FrictionParameters] = {}


def _friction_of(data: dict[str, Any], joints: tuple[str, ...]) -> FrictionParameters:
    rows = []
    for name in joints:
        j = data["joints"][name]
        d, f = float(j["damping"]), float(j["friction"])
        fs = float(j.get("friction_static", f))
        vs = float(j.get("stribeck_velocity", PLAIN_STRIBECK_VELOCITY))
        rows.append((d, f, fs, vs, float(j.get("friction_asymmetry", 0.0))))
    cols = [np.array([r[k] for r in rows], dtype=np.float64) for k in range(5)]
    for c in cols:
        c.setflags(write=False)  # shared by the cache: read-only
    return FrictionParameters(cols[0], cols[1], cols[2], cols[3], cols[4], joints)


def check_inertia(I: np.ndarray, item: str, path: object = None) -> None:
    """Check a 3x3 rotational inertia [kg·m²]: symmetric, positive definite, triangle inequality.

    Raises:
        ParameterError: naming ``item`` and ``path``, with the principal moments found.
    """
    I = np.asarray(I, dtype=float)
    if I.shape != (3, 3) or not np.all(np.isfinite(I)):
        raise ParameterError(f"inertia must be a finite 3x3 matrix, got {I.tolist()}", path, item)
    # The checks are scale invariant: run them on I / max|I| so that no sum overflows (1e308 entries)
    scale = float(np.abs(I).max())
    if scale == 0.0:
        raise ParameterError("inertia is not positive definite: it is zero", path, item)
    J = I / scale
    if float(np.abs(J - J.T).max()) > 1e-12 * max(1.0, scale) / scale:  # = np.allclose(rtol=0)
        raise ParameterError(f"inertia is not symmetric: {I.tolist()}", path, item)
    ev = [float(e) for e in np.linalg.eigvalsh(J)]
    if ev[0] <= 0.0:
        moments = [e * scale for e in ev]  # Python floats: no overflow warning
        raise ParameterError(
            f"inertia is not positive definite: principal moments {moments} kg*m^2", path, item
        )
    tol = 1e-12 * ev[2]
    if ev[0] + ev[1] < ev[2] - tol:
        e0, e1, e2 = (e * scale for e in ev)
        raise ParameterError(
            "inertia violates the triangle inequality of principal moments "
            f"({e0:.6g} + {e1:.6g} < {e2:.6g} kg*m^2)",
            path,
            item,
        )


def inertia_matrix(six: Iterable[SupportsFloat]) -> np.ndarray:
    """``[ixx, ixy, ixz, iyy, iyz, izz]`` [kg·m²] -> symmetric 3x3 matrix."""
    ixx, ixy, ixz, iyy, iyz, izz = (float(v) for v in six)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def _check_joint(j: object, name: str, path: object, damping: bool = True) -> None:
    if not isinstance(j, dict):
        raise DescriptionError(path, f"joint '{name}' is missing or not a mapping")
    for key in _JOINT_KEYS + (("damping", "friction") if damping else ()):
        if key not in j:
            raise DescriptionError(path, f"joint '{name}': missing entry '{key}'")
    _vec(j["xyz"], 3, "xyz [m]", path, name)
    _vec(j["rpy"], 3, "rpy [rad]", path, name)
    axis = _vec(j["axis"], 3, "axis", path, name)
    if not math.isclose(math.hypot(*axis.tolist()), 1.0, rel_tol=1e-9):  # hypot: no overflow
        raise ParameterError(f"axis must be a unit vector, got {axis.tolist()}", path, name)
    # the arm's joints are revolute, the fingers (no damping entry) prismatic
    rad, effort, speed = ("rad", "N*m", "rad/s") if damping else ("m", "N", "m/s")
    lo, hi = _num(j["lower"], "lower", path, name), _num(j["upper"], "upper", path, name)
    for key, x in (("lower", lo), ("upper", hi)):
        if abs(x) > MAX_POSITION:
            raise ParameterError(f"{key} limit {x:g} {rad} is not plausible: expected |{key}| <= "
                                 f"{MAX_POSITION:g} {rad}", path, name)  # fmt: skip
    if not lo < hi:
        raise ParameterError(f"lower limit {lo} must be below upper limit {hi}", path, name)
    _bounded(j["effort"], f"effort [{effort}]", MAX_EFFORT, path, name)
    _bounded(j["velocity"], f"velocity [{speed}]", MAX_VELOCITY, path, name)
    if damping:
        for key in ("damping", "friction"):
            if _num(j[key], key, path, name) < 0.0:
                raise ParameterError(f"{key} must be >= 0, got {j[key]}", path, name)
        _check_friction_keys(j, name, path)


def _check_friction_keys(j: dict, name: str, path: object) -> None:
    """The optional keys of :data:`FRICTION_KEYS` (module docstring): f_s >= 0 and v_s > 0 both or
    neither, |δ| <= f."""
    static, vs = "friction_static" in j, "stribeck_velocity" in j
    if static != vs:
        given, missing = ("friction_static", "stribeck_velocity")[:: 1 if static else -1]
        raise ParameterError(f"{given} needs {missing} (the Stribeck law takes both or neither)", path, name)
    if static:
        if _num(j["friction_static"], "friction_static [N*m]", path, name) < 0.0:
            raise ParameterError(f"friction_static [N*m] must be >= 0, got {_show(j['friction_static'])}",
                                 path, name)  # fmt: skip
        _bounded(j["stribeck_velocity"], "stribeck_velocity [rad/s]", MAX_VELOCITY, path, name)
    if "friction_asymmetry" in j:
        delta = _num(j["friction_asymmetry"], "friction_asymmetry [N*m]", path, name)
        f = float(j["friction"])
        if abs(delta) > f:
            raise ParameterError(f"friction_asymmetry [N*m] must satisfy |friction_asymmetry| <= "
                                 f"friction = {f:g} N*m, got {_show(j['friction_asymmetry'])}",
                                 path, name)  # fmt: skip


def _check_body(b: object, name: str, path: object) -> None:
    if not isinstance(b, dict):
        raise DescriptionError(path, f"link '{name}' is missing or not a mapping")
    for key in ("mass", "com", "inertia"):
        if key not in b:
            raise DescriptionError(path, f"link '{name}': missing entry '{key}'")
    _mass(b["mass"], path, name)
    _vec(b["com"], 3, "com [m]", path, name)
    six = _vec(b["inertia"], 6, "inertia [ixx, ixy, ixz, iyy, iyz, izz] [kg*m^2]", path, name)
    check_inertia(inertia_matrix(six), name, path)


def _num(v: object, what: str, path: object, item: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParameterError(f"{what} must be a finite number, got {_show(v)}", path, item)
    try:
        x = float(v)
    except OverflowError:  # an int beyond the float range
        x = math.inf
    if not math.isfinite(x):
        raise ParameterError(f"{what} must be a finite number, got {_show(v)}", path, item)
    return x


def _show(v: object) -> str:
    """``repr(v)``, shortened (a YAML integer may have thousands of digits: Python refuses to print
    one of more than 4300)."""
    if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 64:
        return f"an integer of {len(str(v)) if v.bit_length() < 10_000 else 'thousands of'} digits"
    try:
        r = repr(v)
    except ValueError:  # a container holding such an integer
        return f"a {type(v).__name__} holding an integer too long to print"
    return r if len(r) <= 200 else r[:200] + "..."


def _mapping(v: object, path: object, what: str) -> dict:
    if not isinstance(v, dict):
        raise DescriptionError(path, f"{what}: expected a mapping, got {type(v).__name__}")
    return v


def _entry(d: dict, key: str, path: object, item: str) -> object:
    if key not in d:
        raise DescriptionError(path, f"{item}: missing entry '{key}'")
    return d[key]


def _positive(v: object, what: str, path: object, item: str) -> float:
    x = _num(v, what, path, item)
    if x <= 0.0:
        raise ParameterError(f"{what} must be positive, got {_show(v)}", path, item)
    return x


def _bounded(v: object, what: str, bound: float, path: object, item: str) -> float:
    """A number in ``(0, bound]`` (``what`` names it with its unit)."""
    x = _positive(v, what, path, item)
    if x > bound:
        raise ParameterError(f"{what} must be at most {bound:g} (a physically plausible bound), got "
                             f"{_show(v)}", path, item)  # fmt: skip
    return x


def _mass(v: object, path: object, item: str, what: str = "mass [kg]") -> float:
    return _bounded(v, what, MAX_MASS, path, item)


def _vec(v: object, n: int, what: str, path: object, item: str, positive: bool = False) -> np.ndarray:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ParameterError(f"{what} must be a list of {n} numbers, got {_show(v)}", path, item)
    a = np.array([_num(x, what, path, item) for x in v])
    if positive and np.any(a <= 0):
        raise ParameterError(f"{what} must be positive, got {_show(v)}", path, item)
    return a
