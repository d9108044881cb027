"""The summary of a mission run (``summary.json``)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from uvms._validation import FloatArray
from uvms.model.rotations import wrap_angle
from uvms.tasks import Heading, JointConfiguration

if TYPE_CHECKING:
    from uvms.simulation.mission import Mission
    from uvms.simulation.result import Log

__all__ = ["failure_reason", "settle_time", "summarize"]

YAW_TOLERANCE_DEG = 1.0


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


def summarize(
    mission: Mission, log: Log, activated_at: list[float | None], wall_time_s: float
) -> dict[str, Any]:
    """Compute ``summary.json`` from a run's log.

    Keys: ``mission``, ``method``, ``damping``, ``dt_s``, ``duration_s``, ``steps``,
    ``final_grasper_error_m``, ``yaw_settle_time_s`` (|yaw - heading target| < 1 deg from then on),
    ``position_settle_time_s`` (grasper within ``success_tolerance_m`` of the object from then
    on), ``max_abs_roll_deg``, ``max_abs_pitch_deg``, ``final_joint_error_deg``,
    ``task4_assigned_at_s`` (assignment time of the fourth task of the plan),
    ``assigned_at_s`` (every task), ``max_zeta_norm``, ``success``, ``failure_reason``,
    ``wall_time_s``. Values that do not apply (no heading task, never settled) are ``null``.
    """
    t = log["t"]
    grasper = log[["grasper_x", "grasper_y", "grasper_z"]]
    dist = np.linalg.norm(grasper - mission.object_position, axis=1)
    n = mission.robot.n_joints
    zeta = log.data[:, 7 + n : 13 + 2 * n]
    summary: dict[str, Any] = {
        "mission": mission.name,
        "method": mission.method,
        "damping": mission.damping.name,
        "dt_s": mission.dt,
        "duration_s": mission.duration,
        "steps": mission.steps,
        "final_grasper_error_m": float(dist[-1]),
    }
    heading = [s.task for s in mission.tasks if isinstance(s.task, Heading)]
    if heading:
        yaw_err = np.abs(wrap_angle(log["yaw"] - heading[0].target[0]))
        summary["yaw_settle_time_s"] = settle_time(t, np.degrees(yaw_err) < YAW_TOLERANCE_DEG)
    else:
        summary["yaw_settle_time_s"] = None
    pos_settle = settle_time(t, dist < mission.success_tolerance_m)
    summary["position_settle_time_s"] = pos_settle
    summary["max_abs_roll_deg"] = float(np.degrees(np.max(np.abs(log["roll"]))))
    summary["max_abs_pitch_deg"] = float(np.degrees(np.max(np.abs(log["pitch"]))))
    joint_tasks = [s.task for s in mission.tasks if isinstance(s.task, JointConfiguration)]
    if joint_tasks:
        final = log.data[-1, 7 : 7 + n]
        summary["final_joint_error_deg"] = np.degrees(joint_tasks[0].target - final).tolist()
    else:
        summary["final_joint_error_deg"] = None
    summary["task4_assigned_at_s"] = activated_at[3] if len(activated_at) > 3 else None
    summary["assigned_at_s"] = {
        spec.task.name: at for spec, at in zip(mission.tasks, activated_at, strict=True)
    }
    norms = np.linalg.norm(zeta, axis=1)
    summary["max_zeta_norm"] = float(np.max(norms))
    finite = bool(np.all(np.isfinite(log.data)))
    reason = failure_reason(
        finite, pos_settle, mission.success_tolerance_m, float(dist[-1]), float(np.min(dist))
    )
    summary["success"] = reason is None
    summary["failure_reason"] = reason
    summary["wall_time_s"] = float(wall_time_s) if math.isfinite(wall_time_s) else None
    return summary
