"""The whole closed-loop mission in one compiled call: :func:`simulate_fast`.

Same inputs and outputs as :func:`uvms.simulation.simulate` (the reference): the same
:class:`~uvms.simulation.result.Log` columns and the same summary (computed by
:func:`uvms.simulation.summary.summarize` from the log), to round-off.
"""

from __future__ import annotations

import math
import time

import numpy as np

from uvms.control.priority import METHODS
from uvms.errors import ControlError, InputError, SingularityError
from uvms.fast import kernels as kn
from uvms.fast.step import FastController
from uvms.simulation.mission import Mission
from uvms.simulation.result import Log, Result, log_columns
from uvms.simulation.summary import summarize

__all__ = ["simulate_fast"]

_ACT = {"start": kn.ACT_START, "after": kn.ACT_AFTER, "near": kn.ACT_NEAR}
_PROF = {"step": kn.PROF_STEP, "quintic": kn.PROF_QUINTIC, "trapezoidal": kn.PROF_TRAPEZOIDAL}


def simulate_fast(mission: Mission, method: str | None = None) -> Result:
    """Run a mission with the compiled kernels (:func:`uvms.fast.kernels.simulate_kernel`).

    Step for step what :func:`uvms.simulate` does (activation, reference profiles,
    priority resolution, uniform saturation, joint-limit clipping, SE(3) integration, log).

    Args:
        mission: The mission; its tasks must be of the types in
            :data:`uvms.fast.step.SUPPORTED_TASKS`.
        method: Overrides the mission's priority method.

    Returns:
        The :class:`~uvms.simulation.result.Result`; ``summary["wall_time_s"]`` is the time of
        the compiled loop alone, s.

    Raises:
        ControlError: A task type or damping rule the fast path does not support, or a
            mission with disturbances or a moving object (run :func:`uvms.simulate` instead).
        SingularityError: The vehicle reached pitch = +-90 deg with a task needing the
            Euler-rate map (as the reference).
    """
    if method is not None:
        if method not in METHODS:
            raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
        mission = mission.with_method(method)
    for extra in ("disturbances", "object_velocity"):
        if getattr(mission, extra, None) is not None:
            raise ControlError(
                f"mission {mission.name!r}: the fast path (uvms.fast) does not support "
                f"{extra.replace('_', ' ')}; use the NumPy reference (uvms.simulate) instead"
            )
    ctrl = FastController.from_mission(mission)
    robot = mission.robot
    specs = mission.tasks
    tasks = [s.task for s in specs]
    steps = mission.steps
    columns = log_columns(robot, tasks)
    data = np.empty((steps + 1, len(columns)))
    activated = np.empty(len(specs))
    saturation = np.ones(steps + 1)
    act_code = np.array([_ACT[s.activation.when] for s in specs], dtype=np.int64)
    act_param = np.array(
        [
            s.activation.after_s if s.activation.when == "after" else s.activation.within_m
            for s in specs
        ],
        dtype=np.float64,
    )
    prof_code = np.array([_PROF[s.profile.shape] for s in specs], dtype=np.int64)
    prof_param = np.array(
        [[s.profile.duration_s, s.profile.accel_fraction] for s in specs], dtype=np.float64
    ).reshape(len(specs), 2)
    limits = mission.velocity_limits
    joint_limits = robot.joint_limits
    if limits is None or joint_limits is None:  # pragma: no cover - set by the dataclasses
        raise ControlError("mission: velocity or joint limits missing")
    wall_start = time.perf_counter()
    status, at_step = kn.simulate_kernel(
        ctrl._fp,
        ctrl._ip,
        np.ascontiguousarray(mission.q0, dtype=np.float64),
        np.ascontiguousarray(mission.object_position, dtype=np.float64),
        float(mission.dt),
        int(steps),
        np.ascontiguousarray(limits, dtype=np.float64),
        np.ascontiguousarray(joint_limits, dtype=np.float64),
        bool(mission.enforce_joint_limits),
        act_code,
        act_param,
        prof_code,
        prof_param,
        data,
        activated,
        saturation,
    )
    wall = time.perf_counter() - wall_start
    if status != kn.OK:
        raise SingularityError(
            f"Euler-rate map T(Theta) is singular at step {at_step} "
            f"(t = {at_step * mission.dt:.4f} s): pitch reached +-90 deg"
        )
    activated_at: list[float | None] = [None if math.isnan(a) else float(a) for a in activated]
    log = Log(columns, data)
    summary = summarize(mission, log, activated_at, wall_time_s=wall)
    summary["max_saturation_scale"] = float(np.min(saturation))
    return Result(mission=mission, log=log, summary=summary)
