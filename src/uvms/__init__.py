"""uvms: robust multi-task (task-priority) kinematic control of underwater vehicle-manipulator
systems, after Tang, Wang, Wang and Tan, "Robust Iterative Multi-Task Control of the Underwater
Biomimetic Vehicle-Manipulator System".

Layout: ``uvms.model`` (kinematics), ``uvms.tasks``, ``uvms.control`` (pseudo-inverses and
priority schemes), ``uvms.simulation`` (missions), ``uvms.viz`` (figures), ``uvms.cli``.
"""

from pathlib import Path
from typing import Any

from uvms import tasks

# registers the compiled controller and the mission loop's runners (uvms.control.engines,
# uvms.simulation.engine): numba is a dependency
from uvms.backends.numba.plant import Plant
from uvms.backends.numba.stepper import Command, MissionStepper, TaskCommand
from uvms.control.controller import Controller
from uvms.control.damping import (
    BellDamping,
    ChiaveriniDamping,
    ConstantDamping,
    DampingRule,
    NakamuraDamping,
    NoDamping,
)
from uvms.control.diagnostics import priority_diagnostics
from uvms.control.pinv import null_space_projector, pinv
from uvms.control.priority import METHODS, task_priority, task_priority_contributions
from uvms.errors import (
    BackendNotice,
    ClusterError,
    ConfigError,
    ControlError,
    InputError,
    OutputError,
    SingularityError,
    UnsupportedError,
    UvmsError,
)
from uvms.io.stream import simulate_to_csv
from uvms.model import Robot, State, bundled_robots, load_robot
from uvms.simulation import (
    CampaignResult,
    Mission,
    Result,
    bundled_missions,
    load_mission,
    mission_from_dict,
    run_campaign,
    simulate,
)
from uvms.simulation.result import register_writer as _register_writer


def _save_run(result: Result, directory: Path, **options: Any) -> Path:
    """:meth:`Result.save`: the viz layer writes the outputs (imported on first use)."""
    from uvms.viz.save import save_result

    return save_result(result, directory, **options)


def _save_campaign(result: CampaignResult, directory: Path) -> Path:
    """:meth:`CampaignResult.save`: the viz layer writes the outputs (imported on first use)."""
    from uvms.viz.save import save_campaign

    return save_campaign(result, directory)


_register_writer("run", _save_run)
_register_writer("campaign", _save_campaign)

__version__ = "0.1.0"

__all__ = [
    "METHODS",
    "BackendNotice",
    "BellDamping",
    "ChiaveriniDamping",
    "ClusterError",
    "Command",
    "ConfigError",
    "ConstantDamping",
    "ControlError",
    "Controller",
    "DampingRule",
    "InputError",
    "Mission",
    "MissionStepper",
    "NakamuraDamping",
    "NoDamping",
    "OutputError",
    "Plant",
    "Result",
    "Robot",
    "SingularityError",
    "State",
    "TaskCommand",
    "UnsupportedError",
    "UvmsError",
    "__version__",
    "bundled_missions",
    "bundled_robots",
    "load_mission",
    "load_robot",
    "mission_from_dict",
    "null_space_projector",
    "pinv",
    "priority_diagnostics",
    "run_campaign",
    "simulate",
    "simulate_to_csv",
    "task_priority",
    "task_priority_contributions",
    "tasks",
]
