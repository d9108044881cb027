"""The priority stack behind each logged row of a run, rebuilt from the log.

:func:`uvms.simulate` logs, per step ``k``, the true configuration ``q``, the flags of the
assigned tasks and the command ``zeta`` as the priority solve returned it
(``LogLayout.command``, before any limit), but not the stack ``[(J_i, v_i)]`` it solved.
:class:`StackReplay` rebuilds that stack from the row, with the library's own pieces, the
same way the loop builds it (:mod:`uvms.simulation.loop`, steps 1-3):

* the measured configuration: the logged ``q``, plus, with sensor noise, the ``k``-th draw of
  the mission's seeded generator (``default_rng(seed)``, one ``standard_normal(6+n)`` per step,
  scaled by ``Disturbances.noise_sigma``; both backends draw it so);
* the assigned tasks: the row's ``active_<task>`` flags; a task's ``sigma_0`` is its value at
  the measured configuration of the row where it was first assigned;
* the reference: ``Task.reference(sigma_0, s, s_dot)`` with ``(s, s_dot)`` from the task's
  profile, and for a task following a moving object its logged position and velocity;
* the stack: :meth:`uvms.control.Controller.stack` (the NumPy reference of the controller).

:meth:`StackReplay.solve` solves it again with :func:`uvms.control.task_priority`; a caller
compares the result with the logged command (:mod:`tools.robustness.monitor` does, every
row), so a replay that drifted from the loop would show instead of silently giving bounds of
another stack. Rows must be fed in order, from the first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvms._validation import FloatArray
from uvms.backends.numba.profiles import PROFILE_CODES, profile_timing
from uvms.control.controller import Controller, Reference
from uvms.control.pinv import Metric, make_metric
from uvms.control.priority import task_priority
from uvms.errors import InputError
from uvms.model.state import State
from uvms.simulation.layout import LogLayout
from uvms.simulation.loop import layout_of
from uvms.simulation.mission import Mission

__all__ = ["ReplayedStep", "StackReplay"]


@dataclass(frozen=True, eq=False)
class ReplayedStep:
    """One logged row and the stack the controller solved at that step.

    Attributes:
        k: Step index (0 = the start).
        t: Time, s.
        q: The true configuration (logged), m and rad.
        command: The logged command zeta (before the limits), m/s and rad/s.
        state: The configuration the controller measured.
        active: Which tasks were assigned.
        stack: ``[(J_i, v_i, a_i)]`` of the assigned tasks, highest priority first.
    """

    k: int
    t: float
    q: FloatArray
    command: FloatArray
    state: State
    active: tuple[bool, ...]
    stack: list[tuple[FloatArray, FloatArray, FloatArray]]


class StackReplay:
    """Rebuilds the stack of every row of a run of ``mission`` (module docstring).

    Args:
        mission: The mission that ran (with the method that ran: ``Result.mission``, or the
            mission given to :func:`uvms.simulate` with its ``method`` applied).
    """

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.layout: LogLayout = layout_of(mission)
        self.controller = Controller(
            mission.robot,
            [s.task for s in mission.tasks],
            mission.method,
            mission.damping,
            mission.weights,
            backend="numpy",
        )
        #: The factors of ``W``, shared with callers that bound or diagnose the stack.
        self.metric: Metric = make_metric(mission.weights, mission.robot.dof)
        dist = mission.disturbances
        self._noisy = dist is not None and dist.has_noise
        self._rng = np.random.default_rng(dist.seed) if dist is not None else None
        self._sigma_q = dist.noise_sigma(mission.robot.n_joints) if dist is not None else None
        # per task: (sigma_0, time of assignment), once assigned
        self._assigned: list[tuple[FloatArray, float] | None] = [None] * len(mission.tasks)
        self._k = 0

    def step(self, row: FloatArray) -> ReplayedStep:
        """The next row's step (rows in order, from the first).

        Raises:
            InputError: If the row does not have the layout's width.
        """
        lay = self.layout
        if row.shape != (lay.width,):
            raise InputError(f"row: expected shape ({lay.width},), got {row.shape}")
        m = self.mission
        k = self._k
        self._k += 1
        t = float(row[lay.t])
        q = np.array(row[lay.q])
        measured = q
        if self._noisy and self._rng is not None and self._sigma_q is not None:
            measured = q + self._rng.standard_normal(q.shape[0]) * self._sigma_q
        state = State(m.robot, measured)
        obj_v = m.object_velocity
        obj = None if lay.object is None else row[lay.object]
        active = tuple(bool(row[lay.task_active(i)] > 0.5) for i in range(len(m.tasks)))
        refs: dict[str, Reference] = {}
        for i, spec in enumerate(m.tasks):
            if not active[i]:
                continue
            task = spec.task
            assigned = self._assigned[i]
            if assigned is None:
                assigned = self._assigned[i] = (task.value(state), t)
            start, t_act = assigned
            prof = spec.profile
            s, s_dot = profile_timing(
                PROFILE_CODES[prof.shape], prof.duration_s, prof.accel_fraction, t - t_act
            )
            if spec.follows_object and obj is not None and obj_v is not None:
                target = np.array(task.target)
                target[:3] = obj
                rate = np.zeros(task.dim)
                rate[:3] = obj_v
                refs[task.name] = task.reference(start, s, s_dot, target, rate)
            else:
                refs[task.name] = task.reference(start, s, s_dot)
        stack = self.controller.stack(state, refs, list(active))
        return ReplayedStep(k, t, q, np.array(row[lay.command]), state, active, stack)

    def solve(self, step: ReplayedStep) -> FloatArray:
        """``task_priority`` of the step's stack, as the loop's NumPy controller solves it."""
        m = self.mission
        return task_priority(
            step.stack,
            method=m.method,
            damping=m.damping,
            weights=self.metric,
            rtol=self.controller.rtol,
            n=m.robot.dof,
        )
