"""Reference profiles: the paper's "task plan", giving sigma_d(t) and sigma_dot_d(t).

A profile is a timing law ``s(tau)``, rising from 0 to 1 over ``duration_s`` after the task is
assigned; the reference moves from the task's value at assignment, ``sigma_0``, to its target:
``sigma_d = sigma_0 + s * delta`` and ``sigma_dot_d = s_dot * delta`` with
``delta = target - sigma_0`` (wrapped for angles; see :meth:`uvms.tasks.Task.reference`).

This module is the profiles' schema and specification; the timing law itself is written once,
compiled, in :func:`uvms.backends.numba.profiles.profile_timing` (the mission loop's).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from uvms.errors import InputError

__all__ = ["PROFILE_SHAPES", "Profile"]

PROFILE_SHAPES = ("step", "quintic", "trapezoidal")
Shape = Literal["step", "quintic", "trapezoidal"]


@dataclass(frozen=True)
class Profile:
    """A timing law ``s(tau)`` with ``s(0) = 0`` and ``s(duration) = 1``.

    Shapes:
        - ``step``: ``s = 1`` at once (the target is the reference; ``s_dot = 0``).
        - ``quintic``: minimum jerk, ``s = 10 x^3 - 15 x^4 + 6 x^5`` with ``x = tau / T``; zero
          velocity and acceleration at both ends.
        - ``trapezoidal``: constant acceleration for ``accel_fraction * T``, cruise, then constant
          deceleration; peak rate ``1 / (T (1 - accel_fraction))``.

    Args:
        shape: One of :data:`PROFILE_SHAPES`.
        duration_s: ``T``, seconds (> 0 unless ``step``).
        accel_fraction: Trapezoid's acceleration share of ``T``, in (0, 0.5].
    """

    shape: Shape = "step"
    duration_s: float = 0.0
    accel_fraction: float = 0.25

    def __post_init__(self) -> None:
        if self.shape not in PROFILE_SHAPES:
            raise InputError(f"profile.shape: expected one of {PROFILE_SHAPES}, got {self.shape!r}")
        if self.shape != "step" and not self.duration_s > 0:
            raise InputError(f"profile.duration_s: expected > 0 s, got {self.duration_s}")
        if not 0 < self.accel_fraction <= 0.5:
            raise InputError(
                f"profile.accel_fraction: expected a value in (0, 0.5], got {self.accel_fraction}"
            )
