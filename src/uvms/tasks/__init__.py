"""Tasks: each a value, a target, an error and a Jacobian with 6+n columns (zeta's order)."""

from uvms.tasks.base import Task
from uvms.tasks.depth import Depth
from uvms.tasks.grasper_orientation import GrasperOrientation
from uvms.tasks.grasper_pose import GrasperPose
from uvms.tasks.grasper_position import GrasperPosition
from uvms.tasks.heading import Heading
from uvms.tasks.joint_configuration import JointConfiguration
from uvms.tasks.roll_pitch import RollPitch
from uvms.tasks.vehicle_attitude import VehicleAttitude
from uvms.tasks.vehicle_position import VehiclePosition

#: Task classes by the name used in mission files.
TASK_TYPES: dict[str, type[Task]] = {
    "heading": Heading,
    "grasper_position": GrasperPosition,
    "roll_pitch": RollPitch,
    "joint_configuration": JointConfiguration,
    "grasper_orientation": GrasperOrientation,
    "grasper_pose": GrasperPose,
    "vehicle_position": VehiclePosition,
    "vehicle_attitude": VehicleAttitude,
    "depth": Depth,
}

__all__ = [
    "TASK_TYPES",
    "Depth",
    "GrasperOrientation",
    "GrasperPose",
    "GrasperPosition",
    "Heading",
    "JointConfiguration",
    "RollPitch",
    "Task",
    "VehicleAttitude",
    "VehiclePosition",
]
