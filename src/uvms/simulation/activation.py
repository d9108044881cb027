"""When a task is assigned during a mission, and how it fades in (and out).

A task is assigned once its condition holds -- from the start, after a time, or when the
grasper is near the object -- and stays assigned (latching) until an optional release time.
Its activation ``alpha(t)`` in [0, 1] multiplies its rows' activations (docs/control.md):
a step (``transition_s = 0``, the paper's Fig. 5d jump) or a raised-cosine ramp over
``transition_s`` after assignment, and back down after release.

This module is the schema; the condition and the level are written once, compiled, in
:mod:`uvms.backends.numba.control_phase` (``condition_met``, ``activation_level``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from uvms.errors import InputError

__all__ = ["Activation"]


@dataclass(frozen=True)
class Activation:
    """A latching condition and the task's transition (module docstring).

    Args:
        when: ``"start"``, ``"after"`` (time ``after_s`` reached) or ``"near"`` (grasper within
            ``within_m`` of the object).
        after_s: Seconds from the start, for ``"after"``.
        within_m: Distance in metres, for ``"near"``.
        transition_s: Fade-in (and fade-out) time, s; 0 is a step.
        release_after_s: Time from the start at which the task is released (fades out over
            ``transition_s``), s, or ``None`` (never).
    """

    when: Literal["start", "after", "near"] = "start"
    after_s: float = 0.0
    within_m: float = 0.0
    transition_s: float = 0.0
    release_after_s: float | None = None

    def __post_init__(self) -> None:
        if self.when not in ("start", "after", "near"):
            raise InputError(f"activation: unknown condition {self.when!r}")
        if self.when == "after" and not (math.isfinite(self.after_s) and self.after_s >= 0):
            raise InputError(f"activation.after_s: expected >= 0 s, got {self.after_s}")
        if self.when == "near" and not (math.isfinite(self.within_m) and self.within_m > 0):
            raise InputError(f"activation.within_m: expected > 0 m, got {self.within_m}")
        if not (math.isfinite(self.transition_s) and self.transition_s >= 0):
            raise InputError(
                f"activation.transition_s: expected a time >= 0 s, got {self.transition_s}"
            )
        r = self.release_after_s
        if r is not None and not (math.isfinite(r) and r >= 0):
            raise InputError(f"activation.release_after_s: expected >= 0 s, got {r}")
