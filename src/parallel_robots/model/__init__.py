"""The robot model (the immutable "Model" of STYLE B3).

`ParallelRobot` describes a fully parallel robot by its limbs: base attachment points
``a_A`` in {A}, platform attachment points ``b_B`` in {B}, a limb type, limits and
actuator data.  Factories in `presets`, robot files in `io`.
"""

from .inertia import LegInertia, PlatformInertia
from .io import load_robot, robot_from_dict, robot_to_dict, robot_to_toml, save_robot
from .limbs import LIMB_TYPES, LimbType
from .presets import default_hexapod, from_points, symmetric_6_6, three_six
from .robot import Actuators, Limits, ParallelRobot

__all__ = [
    "ParallelRobot",
    "Limits",
    "Actuators",
    "PlatformInertia",
    "LegInertia",
    "LimbType",
    "LIMB_TYPES",
    "default_hexapod",
    "from_points",
    "symmetric_6_6",
    "three_six",
    "load_robot",
    "save_robot",
    "robot_from_dict",
    "robot_to_dict",
    "robot_to_toml",
]
