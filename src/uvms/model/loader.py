"""Robot model files (TOML): schema, validation and loading.

A robot file holds the arm's DH table, the mount ``BT_0``, joint limits and velocity limits.
Degrees and millimetres appear only in keys whose name says so (``dh_deg_mm``, ``rpy_deg``);
every other key is SI (m, rad, s). See ``docs/robot-files.md``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, field_validator, model_validator

from uvms._config import Num, StrictModel, bundled_names, read_named_toml, validate
from uvms.errors import ConfigError, InputError
from uvms.model.robot import Robot
from uvms.model.rotations import rotation_from_euler

__all__ = ["bundled_robots", "load_robot", "robot_from_dict"]

# Numbers are strict: an int or a float, never a string ("67") or a boolean coerced to one.
Row4 = tuple[Num, Num, Num, Num]
Pair = tuple[Num, Num]
Triple = tuple[Num, Num, Num]


class _MountSchema(StrictModel):
    position_m: Triple = (0.0, 0.0, 0.0)
    rpy_deg: Triple | None = None
    rpy_rad: Triple | None = None

    @model_validator(mode="after")
    def _one_rpy(self) -> _MountSchema:
        if self.rpy_deg is not None and self.rpy_rad is not None:
            raise ValueError("give rpy_deg or rpy_rad, not both")
        return self


class _ArmSchema(StrictModel):
    dh_deg_mm: list[Row4] | None = Field(
        default=None, description="rows [theta_offset_deg, d_mm, a_mm, alpha_deg]"
    )
    dh: list[Row4] | None = Field(
        default=None, description="rows [theta_offset_rad, d_m, a_m, alpha_rad]"
    )
    joint_names: list[str] | None = None
    position_limits_deg: list[Pair] | None = None
    position_limits_rad: list[Pair] | None = None
    velocity_limits_deg_s: list[Num] | None = None
    velocity_limits_rad_s: list[Num] | None = None

    @field_validator("dh_deg_mm", "dh", mode="before")
    @classmethod
    def _rows_are_lists(cls, v: Any) -> Any:
        if isinstance(v, list):
            for i, row in enumerate(v):
                if isinstance(row, list) and len(row) != 4:
                    raise ValueError(
                        f"row {i} has {len(row)} entries, expected 4 (theta_offset, d, a, alpha)"
                    )
        return v

    @model_validator(mode="after")
    def _exactly_one(self) -> _ArmSchema:
        if (self.dh_deg_mm is None) == (self.dh is None):
            raise ValueError("give exactly one of 'dh_deg_mm' (deg, mm) or 'dh' (rad, m)")
        for a, b in (
            ("position_limits_deg", "position_limits_rad"),
            ("velocity_limits_deg_s", "velocity_limits_rad_s"),
        ):
            if getattr(self, a) is not None and getattr(self, b) is not None:
                raise ValueError(f"give '{a}' or '{b}', not both")
        return self


class _VehicleSchema(StrictModel):
    linear_velocity_limits_m_s: Triple | None = None
    angular_velocity_limits_deg_s: Triple | None = None


class _RobotSchema(StrictModel):
    name: str
    description: str = ""
    arm: _ArmSchema
    mount: _MountSchema = _MountSchema()
    vehicle: _VehicleSchema = _VehicleSchema()


def _build(s: _RobotSchema) -> Robot:
    arm = s.arm
    if arm.dh_deg_mm is not None:
        rows = np.array(arm.dh_deg_mm, dtype=float).reshape(-1, 4)
        dh = np.column_stack(
            [
                np.radians(rows[:, 0]),
                rows[:, 1] / 1000.0,
                rows[:, 2] / 1000.0,
                np.radians(rows[:, 3]),
            ]
        )
    else:
        dh = np.array(arm.dh, dtype=float).reshape(-1, 4)
    n = dh.shape[0]
    if n == 0:
        raise ValueError("arm: the DH table has no rows")

    def _sized(value: Any, key: str, shape: tuple[int, ...], scale: float) -> Any:
        if value is None:
            return None
        arr = np.array(value, dtype=float) * scale
        if arr.shape != shape:
            raise ValueError(
                f"arm.{key}: expected {shape[0]} entries (one per joint), got {len(value)}"
            )
        return arr

    deg = math.pi / 180.0
    limits = _sized(arm.position_limits_deg, "position_limits_deg", (n, 2), deg)
    if limits is None:
        limits = _sized(arm.position_limits_rad, "position_limits_rad", (n, 2), 1.0)
    jvl = _sized(arm.velocity_limits_deg_s, "velocity_limits_deg_s", (n,), deg)
    if jvl is None:
        jvl = _sized(arm.velocity_limits_rad_s, "velocity_limits_rad_s", (n,), 1.0)
    lin = s.vehicle.linear_velocity_limits_m_s
    ang = s.vehicle.angular_velocity_limits_deg_s
    vvl = None
    if lin is not None or ang is not None:
        vvl = np.concatenate(
            [
                np.full(3, np.inf) if lin is None else np.array(lin),
                np.full(3, np.inf) if ang is None else np.radians(ang),
            ]
        )
    rpy = (
        np.radians(s.mount.rpy_deg)
        if s.mount.rpy_deg is not None
        else np.array(s.mount.rpy_rad or (0.0, 0.0, 0.0))
    )
    mount = np.eye(4)
    mount[:3, :3] = rotation_from_euler(rpy)
    mount[:3, 3] = s.mount.position_m
    if arm.joint_names is not None and len(arm.joint_names) != n:
        raise ValueError(f"arm.joint_names: expected {n} names, got {len(arm.joint_names)}")
    return Robot(
        name=s.name,
        dh=dh,
        mount=mount,
        joint_limits=limits,
        joint_velocity_limits=jvl,
        vehicle_velocity_limits=vvl,
        joint_names=tuple(arm.joint_names or ()),
        description=s.description,
    )


def robot_from_dict(data: dict[str, Any], path: str | None = None) -> Robot:
    """Build a :class:`Robot` from the content of a robot file.

    Args:
        data: Parsed TOML content.
        path: Where it came from, for error messages.

    Raises:
        ConfigError: Naming the file and the key that is wrong.
    """
    schema = validate(_RobotSchema, data, path)
    try:
        return _build(schema)
    except (ValueError, InputError) as exc:
        text = str(exc)
        key, _, msg = text.partition(": ")
        if not msg:
            key, msg = "arm", text
        key = _file_key(schema, key)
        raise ConfigError(msg, path=path, key=key) from None


def _file_key(s: _RobotSchema, key: str) -> str:
    """The file key behind a :class:`Robot` argument named in an InputError."""
    arm = s.arm
    if key == "joint_limits":
        deg = arm.position_limits_deg is not None
        return "arm.position_limits_deg" if deg else "arm.position_limits_rad"
    if key == "joint_velocity_limits":
        deg = arm.velocity_limits_deg_s is not None
        return "arm.velocity_limits_deg_s" if deg else "arm.velocity_limits_rad_s"
    if key == "vehicle_velocity_limits":
        return "vehicle"
    if key == "dh":
        return "arm.dh_deg_mm" if arm.dh_deg_mm is not None else "arm.dh"
    if key == "joint_names":
        return "arm.joint_names"
    return key


def bundled_robots() -> list[str]:
    """Names of the robot models shipped with uvms."""
    return bundled_names("robots")


def load_robot(name_or_path: str | Path) -> Robot:
    """Load a robot model: a bundled name (``"robcutt2"``) or the path of a ``.toml`` file.

    Raises:
        ConfigError: If the name is unknown, the file is missing or malformed.
    """
    data, path = read_named_toml("robots", name_or_path)
    return robot_from_dict(data, path=path)
