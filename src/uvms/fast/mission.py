"""The whole closed-loop mission in one compiled call: :func:`simulate_fast`.

Same inputs and outputs as :func:`uvms.simulation.simulate` (the reference): the same
:class:`~uvms.simulation.result.Log` columns and the same summary (computed by
:func:`uvms.simulation.summary.summarize` from the log), to round-off.
"""

from __future__ import annotations

import math
import time

import numpy as np

from uvms._validation import FloatArray
from uvms.control.priority import METHODS
from uvms.errors import ControlError, InputError, SingularityError
from uvms.fast import kernels as kn
from uvms.fast.step import FastController
from uvms.simulation.disturbances import Disturbances
from uvms.simulation.mission import Mission
from uvms.simulation.result import Log, Result, log_columns
from uvms.simulation.simulate import _finish_summary, _RunInfo
from uvms.simulation.summary import summarize

__all__ = ["simulate_fast"]

_ACT = {"start": kn.ACT_START, "after": kn.ACT_AFTER, "near": kn.ACT_NEAR}
_PROF = {"step": kn.PROF_STEP, "quintic": kn.PROF_QUINTIC, "trapezoidal": kn.PROF_TRAPEZOIDAL}


def simulate_fast(mission: Mission, method: str | None = None) -> Result:
    """Run a mission with the compiled kernels (:func:`uvms.fast.kernels.simulate_kernel`).

    Step for step what :func:`uvms.simulate` does (activation, reference profiles,
    priority resolution, uniform saturation, joint-limit clipping, SE(3) integration, log),
    including the ocean current of ``[disturbances]`` (``current_m_s`` and
    ``current_variation``: ``p += c(t) dt`` after each SE(3) step, ``c`` evaluated at the
    step's time, as :func:`uvms.simulation.integrate.drift` in the reference).

    Args:
        mission: The mission; its tasks must be of the types in
            :data:`uvms.fast.step.SUPPORTED_TASKS`.
        method: Overrides the mission's priority method.

    Returns:
        The :class:`~uvms.simulation.result.Result`; ``summary["wall_time_s"]`` is the time of
        the compiled loop alone, s.

    Raises:
        ControlError: A task type or damping rule the fast path does not support, or a
            mission with sensor noise, a stuck joint or a moving object (run
            :func:`uvms.simulate` instead); the message names the feature.
        SingularityError: The vehicle reached pitch = +-90 deg with a task needing the
            Euler-rate map (as the reference).
    """
    if method is not None:
        if method not in METHODS:
            raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
        mission = mission.with_method(method)
    _check_supported(mission)
    drift_code, current, amplitude, period = _drift(mission.disturbances)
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
        drift_code,
        current,
        amplitude,
        period,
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
    info = _RunInfo(activated_at=activated_at, min_saturation=float(np.min(saturation)), wall=wall)
    _finish_summary(mission, summary, info)  # max_saturation_scale, the disturbances table
    return Result(mission=mission, log=log, summary=summary)


def _check_supported(mission: Mission) -> None:
    """Raise :class:`ControlError` naming the first feature the compiled loop lacks."""
    unsupported = None
    dist = mission.disturbances
    if getattr(mission, "object_velocity", None) is not None:
        unsupported = "a moving object (object_velocity)"
    elif dist is not None and dist.has_noise:
        unsupported = "sensor noise (disturbances.noise_q)"
    elif dist is not None and dist.stuck_joint is not None:
        unsupported = "a stuck joint (disturbances.stuck_joint)"
    if unsupported is not None:
        raise ControlError(
            f"mission {mission.name!r}: the fast path (uvms.fast) does not support "
            f"{unsupported}; use the NumPy reference (uvms.simulate) instead"
        )


def _drift(dist: Disturbances | None) -> tuple[int, FloatArray, FloatArray, float]:
    """``(code, c0, a, T)`` of the ocean current for :func:`kernels.simulate_kernel`.

    The same case split as the reference (:meth:`Disturbances.has_current` and
    :meth:`Disturbances.current_at`): no current at all, a constant one (no variation, or a
    zero amplitude, or an infinite period), or ``c(t) = c0 + a sin(2 pi t / T)``.
    """
    zeros = np.zeros(3)
    if dist is None or not dist.has_current:
        return kn.DRIFT_NONE, zeros, zeros, math.inf
    c0 = np.ascontiguousarray(dist.current, dtype=np.float64)
    a = np.ascontiguousarray(dist.variation_amplitude, dtype=np.float64)
    period = float(dist.variation_period)
    if math.isinf(period) or not np.any(a):
        return kn.DRIFT_CONSTANT, c0, zeros, math.inf
    return kn.DRIFT_VARYING, c0, a, period
