"""youbot_model: the KUKA youBot described for Pinocchio and MuJoCo, and the thesis' math.

Quick start::

    import youbot_model
    robot = youbot_model.load()                 # 5-joint arm, KUKA numbers, fingers locked
    q = youbot_model.pose("candle", robot.model)

See :func:`load` for the variants and :mod:`youbot_model.conventions` for the angle conventions;
:func:`load_robot` loads any other serial robot (``load_robot("ur5")``, a URDF path) and
:func:`tool_frame` names the tool frame of any model (:mod:`youbot_model.robots`);
:mod:`youbot_model.configuration` handles continuous joints (``nq != nv``: configuration
differences and tangent coordinates).
"""

from youbot_model import configuration, dynamics, lagrange, poe, screws
from youbot_model.compare import check_same_robot, kinematic_difference
from youbot_model.configuration import (
    JointCoordinates,
    angles,
    difference,
    integrate,
    is_euclidean,
    tangent_limits,
)
from youbot_model.conventions import (
    ARM_JOINTS,
    BASE_JOINTS,
    FINGER_JOINTS,
    POSES,
    THESIS_OFFSETS,
    THESIS_SIGNS,
    TOOL_FRAME,
    from_thesis,
    pose,
    to_thesis,
)
from youbot_model.description import (
    BASES,
    Variant,
    example_robots_dir,
    generate_urdf,
    load,
    load_example_robot,
    load_urdf,
    urdf_path,
)
from youbot_model.exceptions import (
    DescriptionError,
    LogError,
    NonFiniteError,
    OptionError,
    ParameterError,
    PortInUseError,
    RobotMismatchError,
    ShapeError,
    UnknownNameError,
    UnsupportedModelError,
    YoubotError,
)
from youbot_model.models import as_model
from youbot_model.params import PARAM_SETS, load_params
from youbot_model.perturb import perturbed_model
from youbot_model.robots import example_robots, load_robot, robot_names, tool_frame, with_planar_base

__all__ = [
    "ARM_JOINTS",
    "BASES",
    "BASE_JOINTS",
    "FINGER_JOINTS",
    "PARAM_SETS",
    "POSES",
    "THESIS_OFFSETS",
    "THESIS_SIGNS",
    "TOOL_FRAME",
    "DescriptionError",
    "JointCoordinates",
    "LogError",
    "NonFiniteError",
    "OptionError",
    "ParameterError",
    "PortInUseError",
    "RobotMismatchError",
    "ShapeError",
    "UnknownNameError",
    "UnsupportedModelError",
    "Variant",
    "YoubotError",
    "angles",
    "as_model",
    "check_same_robot",
    "configuration",
    "difference",
    "dynamics",
    "example_robots",
    "example_robots_dir",
    "from_thesis",
    "generate_urdf",
    "integrate",
    "is_euclidean",
    "kinematic_difference",
    "lagrange",
    "load",
    "load_example_robot",
    "load_params",
    "load_robot",
    "load_urdf",
    "perturbed_model",
    "poe",
    "pose",
    "robot_names",
    "screws",
    "tangent_limits",
    "to_thesis",
    "tool_frame",
    "urdf_path",
    "with_planar_base",
]

__version__ = "0.1.0"
