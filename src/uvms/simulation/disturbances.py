"""Disturbances and faults of a simulated mission: ocean current, sensor noise, a stuck joint.

Every item is optional (a mission's ``[disturbances]`` table, docs/robustness.md); a mission
without the table runs exactly the undisturbed loop, bit for bit.

* ``current_m_s = [cx, cy, cz]``: a constant ocean current in the world frame (NED), m/s. The
  kinematic model has no dynamics, so the current acts as a drift of the vehicle: it is added
  to the vehicle's world-frame velocity at integration, ``p_dot = R nu1 + c(t)``.
* ``current_variation = {amplitude_m_s = [ax, ay, az], period_s = T}``: a slowly varying part,
  ``c(t) = c0 + a sin(2 pi t / T)``.
* ``noise_q = {position_m = s_p, angle_deg = s_a, joint_deg = s_j}``: zero-mean Gaussian noise
  (standard deviations) on the configuration the controller *measures*; the true state
  integrates without noise and is what the log records.
* ``stuck_joint = {joint = j, from_s = t0}``: from ``t0`` on, joint ``j`` (1-based) no longer
  responds; its commanded rate is ignored and it holds its position.
* ``seed = S``: the seed of the noise generator (runs are deterministic).

Velocity saturation is not here: it is the mission's ``[limits]`` table
(:mod:`uvms.backends.numba.control_phase`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import model_validator

from uvms._config import Num, StrictModel
from uvms._validation import FloatArray, as_vector, frozen
from uvms.errors import InputError

__all__ = ["Disturbances", "DisturbancesSchema", "disturbances_from_schema"]

Vec3 = tuple[Num, Num, Num]


class _VariationSchema(StrictModel):
    amplitude_m_s: Vec3
    period_s: Num

    @model_validator(mode="after")
    def _period(self) -> _VariationSchema:
        if not self.period_s > 0:
            raise ValueError(f"period_s must be > 0, got {self.period_s}")
        return self


class _NoiseSchema(StrictModel):
    position_m: Num = 0.0
    angle_deg: Num = 0.0
    joint_deg: Num = 0.0

    @model_validator(mode="after")
    def _non_negative(self) -> _NoiseSchema:
        for key in ("position_m", "angle_deg", "joint_deg"):
            if not getattr(self, key) >= 0:
                raise ValueError(f"{key} must be >= 0, got {getattr(self, key)}")
        return self


class _StuckSchema(StrictModel):
    joint: int
    from_s: Num = 0.0

    @model_validator(mode="after")
    def _valid(self) -> _StuckSchema:
        if self.joint < 1:
            raise ValueError(f"joint is 1-based, expected >= 1, got {self.joint}")
        if not self.from_s >= 0:
            raise ValueError(f"from_s must be >= 0, got {self.from_s}")
        return self


class DisturbancesSchema(StrictModel):
    """The ``[disturbances]`` table of a mission file (every key optional)."""

    seed: int = 0
    current_m_s: Vec3 | None = None
    current_variation: _VariationSchema | None = None
    noise_q: _NoiseSchema | None = None
    stuck_joint: _StuckSchema | None = None

    @model_validator(mode="after")
    def _seed(self) -> DisturbancesSchema:
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")
        return self


@dataclass(frozen=True, eq=False)
class Disturbances:
    """What perturbs a simulated mission (all optional; see the module docstring).

    Attributes:
        current: (3,) constant world-frame current, m/s (read-only).
        variation_amplitude: (3,) amplitude of the sinusoidal part of the current, m/s.
        variation_period: Its period, s (``inf``: no variation).
        noise_position: Standard deviation of the noise on ``x, y, z``, m.
        noise_angle: Standard deviation of the noise on roll, pitch, yaw, rad.
        noise_joint: Standard deviation of the noise on the joint angles, rad.
        stuck_joint: 0-based index of the joint that stops responding, or ``None``.
        stuck_from: Time from which it is stuck, s.
        seed: Seed of the noise generator.
    """

    current: FloatArray
    variation_amplitude: FloatArray
    variation_period: float = math.inf
    noise_position: float = 0.0
    noise_angle: float = 0.0
    noise_joint: float = 0.0
    stuck_joint: int | None = None
    stuck_from: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "current", frozen(as_vector(self.current, "current", 3)))
        object.__setattr__(
            self,
            "variation_amplitude",
            frozen(as_vector(self.variation_amplitude, "variation_amplitude", 3)),
        )
        if not self.variation_period > 0:
            raise InputError(f"variation_period: expected > 0 s, got {self.variation_period}")
        for name in ("noise_position", "noise_angle", "noise_joint", "stuck_from"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name}: expected a finite value >= 0, got {value}")
        if self.stuck_joint is not None and self.stuck_joint < 0:
            raise InputError(f"stuck_joint: expected a 0-based index >= 0, got {self.stuck_joint}")

    @classmethod
    def none(cls) -> Disturbances:
        """No disturbance at all."""
        return cls(current=np.zeros(3), variation_amplitude=np.zeros(3))

    @property
    def has_current(self) -> bool:
        """Whether any current (constant or varying) acts."""
        return bool(np.any(self.current != 0.0) or np.any(self.variation_amplitude != 0.0))

    @property
    def has_noise(self) -> bool:
        """Whether the measured configuration is noisy."""
        return self.noise_position > 0 or self.noise_angle > 0 or self.noise_joint > 0

    def current_at(self, t: float) -> FloatArray:
        """World-frame current ``c(t) = c0 + a sin(2 pi t / T)`` (3,), m/s.

        Args:
            t: Time, s.
        """
        if math.isinf(self.variation_period) or not np.any(self.variation_amplitude):
            return np.array(self.current)
        return self.current + self.variation_amplitude * math.sin(
            2.0 * math.pi * t / self.variation_period
        )

    def noise_sigma(self, n_joints: int) -> FloatArray:
        """Per-coordinate standard deviations of the noise on ``q`` (6+n,), m and rad."""
        return np.concatenate(
            [
                np.full(3, self.noise_position),
                np.full(3, self.noise_angle),
                np.full(n_joints, self.noise_joint),
            ]
        )

    def is_stuck(self, t: float) -> bool:
        """Whether the stuck joint (if any) is stuck at time ``t`` (s)."""
        return self.stuck_joint is not None and t >= self.stuck_from - 1e-12


def disturbances_from_schema(schema: DisturbancesSchema, n_joints: int) -> Disturbances:
    """Build :class:`Disturbances` from the validated table (angles converted to radians).

    Raises:
        InputError: If the stuck joint does not exist on the robot (message names the key).
    """
    stuck = schema.stuck_joint
    if stuck is not None and stuck.joint > n_joints:
        raise InputError(
            f"disturbances.stuck_joint.joint: the robot has {n_joints} joints, got {stuck.joint}"
        )
    var = schema.current_variation
    noise = schema.noise_q
    return Disturbances(
        current=np.array(schema.current_m_s if schema.current_m_s is not None else (0, 0, 0)),
        variation_amplitude=np.array(var.amplitude_m_s if var is not None else (0, 0, 0)),
        variation_period=var.period_s if var is not None else math.inf,
        noise_position=noise.position_m if noise is not None else 0.0,
        noise_angle=math.radians(noise.angle_deg) if noise is not None else 0.0,
        noise_joint=math.radians(noise.joint_deg) if noise is not None else 0.0,
        stuck_joint=stuck.joint - 1 if stuck is not None else None,
        stuck_from=stuck.from_s if stuck is not None else 0.0,
        seed=schema.seed,
    )
