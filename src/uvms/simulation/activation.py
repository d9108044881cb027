"""When a task is assigned during a mission: from the start, after a time, or near the object."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from uvms.errors import InputError

__all__ = ["Activation"]


@dataclass(frozen=True)
class Activation:
    """A latching condition: once met, the task stays assigned for the rest of the mission.

    Args:
        when: ``"start"``, ``"after"`` (time ``after_s`` reached) or ``"near"`` (grasper within
            ``within_m`` of the object).
        after_s: Seconds from the start, for ``"after"``.
        within_m: Distance in metres, for ``"near"``.
    """

    when: Literal["start", "after", "near"] = "start"
    after_s: float = 0.0
    within_m: float = 0.0

    def __post_init__(self) -> None:
        if self.when not in ("start", "after", "near"):
            raise InputError(f"activation: unknown condition {self.when!r}")
        if self.when == "after" and not self.after_s >= 0:
            raise InputError(f"activation.after_s: expected >= 0 s, got {self.after_s}")
        if self.when == "near" and not self.within_m > 0:
            raise InputError(f"activation.within_m: expected > 0 m, got {self.within_m}")

    def is_met(self, t: float, grasper_distance_m: float) -> bool:
        """Whether the condition holds at ``t`` (s), the grasper this far (m) from the object."""
        if self.when == "start":
            return True
        if self.when == "after":
            return t >= self.after_s - 1e-12
        return grasper_distance_m <= self.within_m
