"""The mission runner: closed-loop kinematic simulation of a task plan (paper section IV.B)."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from uvms._validation import FloatArray
from uvms.control.controller import Controller
from uvms.control.priority import METHODS
from uvms.errors import InputError
from uvms.model.rotations import euler_from_rotation, rotation_from_euler
from uvms.model.state import State
from uvms.simulation.integrate import clamp_joint_rates, saturate, se3_step
from uvms.simulation.mission import Mission
from uvms.simulation.result import Log, Result, log_columns
from uvms.simulation.summary import summarize

__all__ = ["simulate"]

ProgressCallback = Callable[[int, int], None]


def simulate(
    mission: Mission,
    method: str | None = None,
    progress: ProgressCallback | None = None,
) -> Result:
    """Run a mission: at each step, read q, assign tasks, solve the priority stack, integrate.

    Each step ``k`` (``t = k dt``, ``k = 0..steps``):

    1. read ``q`` from the integrated state (Euler angles out of ``R``);
    2. assign every task whose activation condition now holds (latching), remembering its
       value ``sigma_0`` and the time, the start of its reference profile;
    3. build the stack of active tasks with ``v_i = k1 sigma_dot_d + k2 (sigma_d - sigma)``
       and solve it with the mission's priority method;
    4. scale zeta uniformly into the velocity limits and clip joint rates at the position
       limits;
    5. log, then integrate one step on SE(3) x R^n (exact exponential map).

    Runs are deterministic: the same mission gives the same log bit for bit.

    Args:
        mission: The mission.
        method: Overrides the mission's priority method.
        progress: Called as ``progress(step, steps)`` every 1 % of the run.

    Returns:
        The :class:`Result` (log, summary).
    """
    if method is not None:
        if method not in METHODS:
            raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
        mission = mission.with_method(method)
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
    columns = log_columns(robot, tasks)
    data = np.empty((steps + 1, len(columns)))

    p = mission.q0[:3].copy()
    R = rotation_from_euler(mission.q0[3:6])
    joints = mission.q0[6:].copy()
    active = [False] * len(specs)
    start_values: list[FloatArray | None] = [None] * len(specs)
    activated_at: list[float | None] = [None] * len(specs)
    saturation = np.ones(steps + 1)
    report_every = max(1, steps // 100)
    wall_start = time.perf_counter()
    for k in range(steps + 1):
        t = k * dt
        q = np.concatenate([p, euler_from_rotation(R), joints])
        state = State(robot, q)
        grasper = state.grasper_in_world
        distance = float(np.linalg.norm(grasper - mission.object_position))
        refs = {}
        for i, spec in enumerate(specs):
            if not active[i] and spec.activation.is_met(t, distance):
                active[i] = True
                start_values[i] = spec.task.value(state)
                activated_at[i] = t
            if active[i]:
                start = start_values[i]
                t_act = activated_at[i]
                assert start is not None and t_act is not None
                s, s_dot = spec.profile.timing(t - t_act)
                refs[spec.task.name] = spec.task.reference(start, s, s_dot)
        zeta = controller.solve(state, refs, active)
        zeta, saturation[k] = saturate(zeta, limits)
        if mission.enforce_joint_limits:
            zeta[6:] = clamp_joint_rates(zeta[6:], joints, joint_limits, dt)
        row = data[k]
        row[0] = t
        row[1 : 7 + n] = q
        row[7 + n : 13 + 2 * n] = zeta
        row[13 + 2 * n : 16 + 2 * n] = grasper
        col = 16 + 2 * n
        for i, task in enumerate(tasks):
            if active[i]:
                row[col : col + task.dim] = task.error(state)
                row[col + task.dim] = 1.0
            else:
                row[col : col + task.dim + 1] = 0.0
            col += task.dim + 1
        if k < steps:
            p, R = se3_step(p, R, zeta[:6], dt)
            joints = joints + zeta[6:] * dt
        if progress is not None and (k % report_every == 0 or k == steps):
            progress(k, steps)
    wall = time.perf_counter() - wall_start
    log = Log(columns, data)
    summary = summarize(mission, log, activated_at, wall_time_s=wall)
    summary["max_saturation_scale"] = float(np.min(saturation))
    return Result(mission=mission, log=log, summary=summary)
