"""The mission runner: closed-loop kinematic simulation of a task plan (paper section IV.B)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from uvms._validation import FloatArray
from uvms.control.controller import Controller
from uvms.control.priority import METHODS
from uvms.errors import InputError, SingularityError
from uvms.model.rotations import euler_from_rotation, rotation_from_euler
from uvms.model.state import State
from uvms.simulation.integrate import clamp_joint_rates, drift, saturate, se3_step
from uvms.simulation.logsink import DEFAULT_CHUNK_ROWS, CsvLogSink, MemorySink, StreamingSummary
from uvms.simulation.mission import Mission
from uvms.simulation.result import Log, Result, log_columns
from uvms.simulation.summary import summarize

__all__ = ["StreamedResult", "simulate", "simulate_to_csv"]

ProgressCallback = Callable[[int, int], None]

#: Extra log columns of a mission whose object moves (its position, world frame, m).
OBJECT_COLUMNS = ["object_x", "object_y", "object_z"]


class _Sink(Protocol):
    def next_row(self) -> FloatArray: ...

    def push(self) -> None: ...


@dataclass
class _RunInfo:
    """What the loop reports besides the rows."""

    activated_at: list[float | None]
    min_saturation: float = 1.0
    aborted_at: float | None = None
    abort_reason: str | None = None
    wall: float = math.nan
    rows: int = 0


@dataclass(frozen=True, eq=False)
class StreamedResult:
    """What :func:`simulate_to_csv` returns: the summary, and where the log was written.

    Attributes:
        mission: The mission that ran (with the method actually used).
        log_path: The complete ``log.csv`` (same bytes as ``Result.log.write_csv``).
        summary: The summary dict (same keys and values as :attr:`Result.summary`).
    """

    mission: Mission
    log_path: Path
    summary: dict[str, Any] = field(default_factory=dict)


def simulate(
    mission: Mission,
    method: str | None = None,
    progress: ProgressCallback | None = None,
) -> Result:
    """Run a mission: at each step, read q, assign tasks, solve the priority stack, integrate.

    Each step ``k`` (``t = k dt``, ``k = 0..steps``):

    1. read ``q`` from the integrated state (Euler angles out of ``R``); with sensor noise
       (``[disturbances] noise_q``) the controller sees ``q`` plus Gaussian noise, the log
       the true ``q``;
    2. assign every task whose activation condition now holds (latching), remembering its
       value ``sigma_0`` and the time, the start of its reference profile;
    3. build the stack of active tasks with ``v_i = k1 sigma_dot_d + k2 (sigma_d - sigma)``
       and solve it with the mission's priority method (a task whose target is a moving
       object has ``sigma_d = sigma_0 + s (p_obj(t) - sigma_0)`` and its exact rate
       ``s_dot (p_obj - sigma_0) + s v_obj``);
    4. scale zeta uniformly into the velocity limits and clip joint rates at the position
       limits; a stuck joint's rate is set to zero;
    5. log, then integrate one step on SE(3) x R^n (exact exponential map), plus the drift of
       the ocean current if any.

    A representation singularity met on the way (pitch at +-90 deg, where the Euler-rate map
    is undefined) or a non-finite velocity ends the run early: the log stops there and the
    summary says why (``failure_reason``, ``aborted_at_s``).

    Runs are deterministic: the same mission gives the same log bit for bit; without
    disturbances and with a fixed object, the loop is exactly the undisturbed one.

    Args:
        mission: The mission.
        method: Overrides the mission's priority method.
        progress: Called as ``progress(step, steps)`` every 1 % of the run.

    Returns:
        The :class:`Result` (log, summary).

    Raises:
        InputError: Unknown method.
        SingularityError: If the initial configuration is already singular.
    """
    mission = _with_method(mission, method)
    columns = _columns(mission)
    sink = MemorySink(mission.steps + 1, columns)
    info = _run(mission, sink, progress)
    log = Log(columns, sink.rows().copy() if info.rows < mission.steps + 1 else sink.data)
    if mission.object_velocity is None:
        summary = summarize(mission, log, info.activated_at, wall_time_s=info.wall)
    else:
        acc = StreamingSummary(mission, columns)
        acc.update(log.data)
        summary = acc.summary(info.activated_at, info.wall)
    _finish_summary(mission, summary, info)
    return Result(mission=mission, log=log, summary=summary)


def simulate_to_csv(
    mission: Mission,
    path: str | Path,
    method: str | None = None,
    progress: ProgressCallback | None = None,
    chunk_rows: int = DEFAULT_CHUNK_ROWS,
) -> StreamedResult:
    """Run a mission with its log streamed to a CSV file: memory does not grow with steps.

    Rows are buffered ``chunk_rows`` at a time and appended to a temporary file beside
    ``path``, renamed to ``path`` when the run completes (an error or Ctrl-C leaves nothing
    at ``path``). The file's bytes and the summary equal those of :func:`simulate` followed
    by ``Result.log.write_csv`` (same loop, same reductions).

    Args:
        mission: The mission.
        path: Where to write ``log.csv``.
        method: Overrides the mission's priority method.
        progress: Called as ``progress(step, steps)`` every 1 % of the run.
        chunk_rows: Rows per write.

    Returns:
        The :class:`StreamedResult`.

    Raises:
        OutputError: If the file cannot be written.
    """
    mission = _with_method(mission, method)
    columns = _columns(mission)
    acc = StreamingSummary(mission, columns)
    with CsvLogSink(path, columns, chunk_rows=chunk_rows, on_chunk=acc.update) as sink:
        info = _run(mission, sink, progress)
    summary = acc.summary(info.activated_at, info.wall)
    _finish_summary(mission, summary, info)
    return StreamedResult(mission=mission, log_path=sink.path, summary=summary)


def _with_method(mission: Mission, method: str | None) -> Mission:
    if method is None:
        return mission
    if method not in METHODS:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    return mission.with_method(method)


def _columns(mission: Mission) -> list[str]:
    columns = log_columns(mission.robot, [s.task for s in mission.tasks])
    if mission.object_velocity is not None:
        columns = columns + OBJECT_COLUMNS
    return columns


def _finish_summary(mission: Mission, summary: dict[str, Any], info: _RunInfo) -> None:
    """Add the runner's own keys; give the specific reason of an early stop."""
    summary["max_saturation_scale"] = float(info.min_saturation)
    if info.aborted_at is not None:
        summary["aborted_at_s"] = info.aborted_at
        summary["success"] = False
        summary["failure_reason"] = info.abort_reason
    d = mission.disturbances
    if d is not None:
        summary["disturbances"] = {
            "current_m_s": d.current.tolist(),
            "current_variation_amplitude_m_s": d.variation_amplitude.tolist(),
            "current_variation_period_s": (
                None if math.isinf(d.variation_period) else d.variation_period
            ),
            "noise_q_sigma": {
                "position_m": d.noise_position,
                "angle_deg": math.degrees(d.noise_angle),
                "joint_deg": math.degrees(d.noise_joint),
            },
            "stuck_joint": None if d.stuck_joint is None else d.stuck_joint + 1,
            "stuck_from_s": d.stuck_from if d.stuck_joint is not None else None,
            "seed": d.seed,
        }
    if mission.object_velocity is not None:
        summary["object_velocity_m_s"] = mission.object_velocity.tolist()


def _run(mission: Mission, sink: _Sink, progress: ProgressCallback | None) -> _RunInfo:
    """The control loop; writes one row per step into ``sink``."""
    robot = mission.robot
    specs = mission.tasks
    tasks = [s.task for s in specs]
    controller = Controller(robot, tasks, mission.method, mission.damping, mission.weights)
    steps = mission.steps
    dt = mission.dt
    n = robot.n_joints
    limits = mission.velocity_limits
    assert limits is not None
    joint_limits = robot.joint_limits
    assert joint_limits is not None

    dist = mission.disturbances
    noisy = dist is not None and dist.has_noise
    current = dist is not None and dist.has_current
    stuck = dist.stuck_joint if dist is not None else None
    rng = np.random.default_rng(dist.seed) if dist is not None else None
    sigma_q = dist.noise_sigma(n) if dist is not None else None
    obj_v = mission.object_velocity
    moving = obj_v is not None
    obj0 = mission.object_position

    p = mission.q0[:3].copy()
    R = rotation_from_euler(mission.q0[3:6])
    joints = mission.q0[6:].copy()
    active = [False] * len(specs)
    start_values: list[FloatArray | None] = [None] * len(specs)
    info = _RunInfo(activated_at=[None] * len(specs))
    activated_at = info.activated_at
    report_every = max(1, steps // 100)
    wall_start = time.perf_counter()
    for k in range(steps + 1):
        t = k * dt
        q = np.concatenate([p, euler_from_rotation(R), joints])
        state = State(robot, q)
        true_state = state
        if noisy:
            assert rng is not None and sigma_q is not None
            state = State(robot, q + rng.standard_normal(q.shape[0]) * sigma_q)
        grasper = true_state.grasper_in_world
        obj = obj0 if obj_v is None else obj0 + obj_v * t
        distance = float(np.linalg.norm(state.grasper_in_world - obj))
        refs = {}
        moving_targets: dict[int, FloatArray] = {}
        for i, spec in enumerate(specs):
            if not active[i] and spec.activation.is_met(t, distance):
                active[i] = True
                start_values[i] = spec.task.value(state)
                activated_at[i] = t
            if moving and spec.follows_object:
                target = np.array(spec.task.target)
                target[:3] = obj
                moving_targets[i] = target
            if active[i]:
                start = start_values[i]
                t_act = activated_at[i]
                assert start is not None and t_act is not None
                s, s_dot = spec.profile.timing(t - t_act)
                if i in moving_targets:
                    assert obj_v is not None
                    refs[spec.task.name] = _moving_reference(
                        spec.task.difference(moving_targets[i], start), start, s, s_dot, obj_v
                    )
                else:
                    refs[spec.task.name] = spec.task.reference(start, s, s_dot)
        try:
            zeta = controller.solve(state, refs, active)
        except SingularityError as exc:
            if k == 0:
                raise
            info.aborted_at = t
            info.abort_reason = f"representation singularity at t = {t:.4g} s: {exc}"
            break
        zeta, scale = saturate(zeta, limits)
        info.min_saturation = min(info.min_saturation, scale)
        if mission.enforce_joint_limits:
            zeta[6:] = clamp_joint_rates(zeta[6:], joints, joint_limits, dt)
        if stuck is not None and dist is not None and dist.is_stuck(t):
            zeta[6 + stuck] = 0.0
        row = sink.next_row()
        row[0] = t
        row[1 : 7 + n] = q
        row[7 + n : 13 + 2 * n] = zeta
        row[13 + 2 * n : 16 + 2 * n] = grasper
        col = 16 + 2 * n
        for i, task in enumerate(tasks):
            if active[i]:
                if i in moving_targets:
                    row[col : col + task.dim] = task.error(true_state, moving_targets[i])
                else:
                    row[col : col + task.dim] = task.error(true_state)
                row[col + task.dim] = 1.0
            else:
                row[col : col + task.dim + 1] = 0.0
            col += task.dim + 1
        if moving:
            row[col : col + 3] = obj
        sink.push()
        info.rows += 1
        if not np.all(np.isfinite(zeta)):
            info.aborted_at = t
            info.abort_reason = f"non-finite velocity zeta at t = {t:.4g} s"
            break
        if k < steps:
            p, R = se3_step(p, R, zeta[:6], dt)
            if current:
                assert dist is not None
                p = drift(p, dist.current_at(t), dt)
            joints = joints + zeta[6:] * dt
        if progress is not None and (k % report_every == 0 or k == steps):
            progress(k, steps)
    info.wall = time.perf_counter() - wall_start
    return info


def _moving_reference(
    delta: FloatArray, start: FloatArray, s: float, s_dot: float, obj_v: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``(sigma_d, sigma_dot_d)`` of a task whose target follows the object.

    ``sigma_d(t) = sigma_0 + s(t) (target(t) - sigma_0)``; its exact derivative is
    ``s_dot delta + s v`` with ``v`` the target's rate (the object's velocity on the
    position components, zero on the others).
    """
    rate = np.zeros_like(delta)
    rate[:3] = obj_v
    return start + s * delta, s_dot * delta + s * rate
