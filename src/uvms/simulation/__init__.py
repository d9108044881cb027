"""Missions and their closed-loop kinematic simulation (paper section IV)."""

from uvms.simulation.activation import Activation
from uvms.simulation.campaign import CampaignResult, run_campaign
from uvms.simulation.mission import (
    Mission,
    TaskSpec,
    bundled_missions,
    load_mission,
    mission_from_dict,
)
from uvms.simulation.profiles import PROFILE_SHAPES, Profile
from uvms.simulation.result import Log, Result, log_columns
from uvms.simulation.simulate import simulate

__all__ = [
    "PROFILE_SHAPES",
    "Activation",
    "CampaignResult",
    "Log",
    "Mission",
    "Profile",
    "Result",
    "TaskSpec",
    "bundled_missions",
    "load_mission",
    "log_columns",
    "mission_from_dict",
    "run_campaign",
    "simulate",
]
