"""The summary of a mission run (``summary.json``): one streaming implementation.

:class:`StreamingSummary` is fed the log's rows chunk by chunk, in bounded memory, whatever
the chunking; an in-memory run feeds it its whole log as one chunk. Every reduction is a
maximum, a minimum, a last value or a settle index, computed row-wise the same way, so the
result does not depend on the chunking; the one sum (a dynamic run's ``velocity_tracking_rms``)
adds each chunk's exactly rounded sum, so a different chunking changes it by round-off only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from uvms._validation import FloatArray
from uvms.errors import InputError
from uvms.model.rotations import wrap_angle
from uvms.simulation.layout import LogLayout
from uvms.tasks import Heading, JointConfiguration

if TYPE_CHECKING:
    from uvms.simulation.mission import Mission

__all__ = ["YAW_TOLERANCE_DEG", "RunInfo", "StreamingSummary", "failure_reason", "settle_time"]

YAW_TOLERANCE_DEG = 1.0


@dataclass
class RunInfo:
    """What a run reports besides its rows.

    Attributes:
        backend: The backend that ran it (``"numpy"`` or ``"numba"``).
        activated_at: Per task, the time it was assigned, s (``None``: never).
        aborted_at: Time the run stopped early, s, or ``None``.
        abort_reason: Why, or ``None``.
        wall: Wall time of the loop, s.
        rows: Rows written.
        backend_note: Why ``backend="auto"`` did not take the compiled backend, or ``None``.
    """

    backend: str
    activated_at: list[float | None]
    aborted_at: float | None = None
    abort_reason: str | None = None
    wall: float = math.nan
    rows: int = 0
    backend_note: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def settle_time(t: FloatArray, ok: NDArray[np.bool_]) -> float | None:
    """First time after which ``ok`` holds for the rest of the run (``None`` if it ends false)."""
    if ok.size == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(t[0]) if bad.size == 0 else float(t[bad[-1] + 1])


def failure_reason(
    finite: bool,
    position_settle_time_s: float | None,
    tolerance_m: float,
    final_distance_m: float,
    closest_distance_m: float,
) -> str | None:
    """Why a mission failed, or ``None`` if it succeeded (finite, and the grasper settled)."""
    if not finite:
        return "non-finite state or velocity"
    if position_settle_time_s is None:
        return (
            f"grasper did not stay within {tolerance_m} m of the object "
            f"(final distance {final_distance_m:.4f} m, closest {closest_distance_m:.4f} m)"
        )
    return None


class _SettleTracker:
    """The first time after which a condition holds for the rest of the rows, chunk by chunk."""

    def __init__(self) -> None:
        self.ok_last = False
        self.pending_after_bad = False  # the row after the last bad row is not seen yet
        self.settle_t: float | None = None
        self.any_bad = False

    def update(self, t: FloatArray, ok: NDArray[np.bool_]) -> None:
        if self.pending_after_bad and t.size:
            self.settle_t = float(t[0])
            self.pending_after_bad = False
        bad = np.flatnonzero(~ok)
        if bad.size:
            self.any_bad = True
            last = int(bad[-1])
            if last + 1 < t.size:
                self.settle_t = float(t[last + 1])
            else:
                self.pending_after_bad = True
        self.ok_last = bool(ok[-1]) if ok.size else self.ok_last

    def settle(self, first_t: float) -> float | None:
        if not self.ok_last:
            return None
        return first_t if not self.any_bad else self.settle_t


class _MarginTracker:
    """The smallest margin to each inequality task's bounds over the rows, chunk by chunk.

    An inequality task logs ``margin_<task>_<component>`` (the signed distance to the nearest
    bound, in the task's SI units: m, rad or m^3; negative = violated); the tracker keeps, per
    task, the minimum over its components and over every row fed.
    """

    def __init__(self, layout: LogLayout) -> None:
        flags = layout.task_inequality or (False,) * len(layout.task_names)
        self._slices = {
            name: layout.task_error(i)
            for i, (name, inequality) in enumerate(zip(layout.task_names, flags, strict=True))
            if inequality
        }
        self._min = dict.fromkeys(self._slices, math.inf)

    def update(self, chunk: FloatArray) -> None:
        for name, cols in self._slices.items():
            low = float(np.min(chunk[:, cols]))
            if math.isnan(low) or low < self._min[name]:  # a NaN stays: the result is None
                self._min[name] = low

    def result(self) -> dict[str, float | None]:
        """``{task name: minimum margin}``; ``None`` where a margin was not finite."""
        return {k: (v if math.isfinite(v) else None) for k, v in self._min.items()}


class StreamingSummary:
    """The reductions behind ``summary.json``, fed one chunk of log rows at a time.

    Args:
        mission: The mission that runs.
        layout: The log's layout.
    """

    def __init__(self, mission: Mission, layout: LogLayout) -> None:
        self.mission = mission
        self.layout = layout
        heading = [s.task for s in mission.tasks if isinstance(s.task, Heading)]
        self._heading_target = float(heading[0].target[0]) if heading else None
        self.rows = 0
        self._first_t = math.nan
        self._last: FloatArray | None = None
        self._last_dist = math.nan
        self._min_dist = math.inf
        self._pos = _SettleTracker()
        self._yaw = _SettleTracker()
        self._max_roll = -math.inf
        self._max_pitch = -math.inf
        self._max_zeta = -math.inf
        self._max_cmd = -math.inf
        self._min_scale = math.inf
        self._finite = True
        self._margins = _MarginTracker(layout)
        # The dynamic model's reductions (a dynamic layout only).
        self._max_thrust_fraction = 0.0
        self._tracking_sq = 0.0
        dyn = mission.robot.dynamics
        self._thrust_limits: tuple[FloatArray, FloatArray] | None = None
        if layout.dynamic and dyn is not None:
            self._thrust_limits = (
                np.array([t.max_forward for t in dyn.thrusters]),
                np.array([t.max_reverse for t in dyn.thrusters]),
            )

    def update(self, chunk: FloatArray) -> None:
        """Account for the next rows (``chunk``, (k, columns))."""
        if chunk.shape[0] == 0:
            return
        lay = self.layout
        t = chunk[:, lay.t]
        grasper = chunk[:, lay.grasper]
        obj = lay.object
        target = self.mission.object_position if obj is None else chunk[:, obj]
        dist = np.linalg.norm(grasper - target, axis=1)
        if self.rows == 0:
            self._first_t = float(t[0])
        self._pos.update(t, dist < self.mission.success_tolerance_m)
        q = lay.q.start
        if self._heading_target is not None:
            yaw_err = np.abs(wrap_angle(chunk[:, q + 5] - self._heading_target))
            self._yaw.update(t, np.degrees(yaw_err) < YAW_TOLERANCE_DEG)
        self._max_roll = max(self._max_roll, float(np.max(np.abs(chunk[:, q + 3]))))
        self._max_pitch = max(self._max_pitch, float(np.max(np.abs(chunk[:, q + 4]))))
        zeta_norm = float(np.max(np.linalg.norm(chunk[:, lay.zeta], axis=1)))
        cmd_norm = float(np.max(np.linalg.norm(chunk[:, lay.command], axis=1)))
        self._max_zeta = max(self._max_zeta, zeta_norm)
        self._max_cmd = max(self._max_cmd, cmd_norm)
        self._min_scale = min(self._min_scale, float(np.min(chunk[:, lay.saturation])))
        self._finite = self._finite and bool(np.all(np.isfinite(chunk)))
        self._min_dist = min(self._min_dist, float(np.min(dist)))
        self._last_dist = float(dist[-1])
        self._last = chunk[-1].copy()
        self._margins.update(chunk)
        self.rows += chunk.shape[0]
        thrust, err = lay.thrust, lay.tracking_error
        if self._thrust_limits is not None and thrust is not None and err is not None:
            f = chunk[:, thrust]
            fraction = np.abs(f) / np.where(f > 0.0, *self._thrust_limits)
            self._max_thrust_fraction = max(self._max_thrust_fraction, float(np.max(fraction)))
            self._tracking_sq += math.fsum(chunk[:, err] ** 2)

    def summary(self, info: RunInfo) -> dict[str, Any]:
        """The summary dict (docs/missions.md lists its keys).

        Raises:
            InputError: If no row was fed.
        """
        m = self.mission
        if self._last is None:
            raise InputError("summary: the run wrote no row")
        out: dict[str, Any] = {
            "mission": m.name,
            "method": m.method,
            "backend": info.backend,
            "damping": m.damping.name,
            "dt_s": m.dt,
            "duration_s": m.duration,
            "steps": m.steps,
            "final_grasper_error_m": self._last_dist,
        }
        out["yaw_settle_time_s"] = (
            self._yaw.settle(self._first_t) if self._heading_target is not None else None
        )
        pos_settle = self._pos.settle(self._first_t)
        out["position_settle_time_s"] = pos_settle
        out["max_abs_roll_deg"] = float(np.degrees(self._max_roll))
        out["max_abs_pitch_deg"] = float(np.degrees(self._max_pitch))
        joint_tasks = [s.task for s in m.tasks if isinstance(s.task, JointConfiguration)]
        if joint_tasks:
            final = self._last[self.layout.q][6:]
            out["final_joint_error_deg"] = np.degrees(joint_tasks[0].target - final).tolist()
        else:
            out["final_joint_error_deg"] = None
        out["assigned_at_s"] = {
            spec.task.name: at for spec, at in zip(m.tasks, info.activated_at, strict=True)
        }
        out["max_zeta_norm"] = self._max_zeta
        out["max_command_norm"] = self._max_cmd
        out["min_saturation_scale"] = self._min_scale
        out["min_margin"] = self._margins.result()
        if self.layout.dynamic:
            out["model"] = "dynamic"
            out["max_thrust_fraction"] = self._max_thrust_fraction
            out["velocity_tracking_rms"] = math.sqrt(self._tracking_sq / self.rows)
        reason = failure_reason(
            self._finite, pos_settle, m.success_tolerance_m, self._last_dist, self._min_dist
        )
        if info.aborted_at is not None:
            out["aborted_at_s"] = info.aborted_at
            reason = info.abort_reason
        out["success"] = reason is None
        out["failure_reason"] = reason
        out["wall_time_s"] = float(info.wall) if math.isfinite(info.wall) else None
        if info.backend_note is not None:
            out["backend_note"] = info.backend_note
        out.update(info.extra)
        return out
