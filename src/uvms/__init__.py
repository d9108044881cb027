"""uvms: robust multi-task (task-priority) kinematic control of underwater vehicle-manipulator
systems, after Tang, Wang, Wang and Tan, "Robust Iterative Multi-Task Control of the Underwater
Biomimetic Vehicle-Manipulator System"."""

from uvms import tasks
from uvms.errors import ConfigError, ControlError, InputError, SingularityError, UvmsError
from uvms.model import Robot, State, bundled_robots, load_robot

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "ControlError",
    "InputError",
    "Robot",
    "SingularityError",
    "State",
    "UvmsError",
    "__version__",
    "bundled_robots",
    "load_robot",
    "tasks",
]
