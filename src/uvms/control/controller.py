"""A controller: a robot, an ordered task list, a priority method and its options."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from uvms._validation import FloatArray
from uvms.control.damping import DampingRule, resolve_damping
from uvms.control.pinv import make_metric
from uvms.control.priority import METHODS, task_priority
from uvms.errors import ControlError
from uvms.model.robot import Robot
from uvms.model.state import State
from uvms.tasks.base import Task

__all__ = ["Controller", "Reference"]

#: A task's reference at one instant: ``(sigma_d, sigma_dot_d)``.
Reference = tuple[ArrayLike, ArrayLike]


def check_method_and_tasks(method: str, tasks: Sequence[Task]) -> None:
    """Raise :class:`ControlError` for an unknown method or duplicate task names."""
    if method not in METHODS:
        raise ControlError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    names = [t.name for t in tasks]
    if len(set(names)) != len(names):
        raise ControlError(f"tasks: names must be distinct, got {names}")


class Controller:
    """Maps a configuration (and the task references) to the system velocity zeta.

    Args:
        robot: The robot model.
        tasks: Tasks, highest priority first (distinct names).
        method: Priority scheme, one of :data:`uvms.control.priority.METHODS`.
        damping: Damping rule of the robust pseudo-inverse (or its name); default bell (eq. 19).
        weights: (dof, dof) SPD weight matrix W, or ``None`` for the identity.

    Raises:
        ControlError: Unknown method, duplicate task names, bad weights.
    """

    def __init__(
        self,
        robot: Robot,
        tasks: Sequence[Task],
        method: str = "paper",
        damping: DampingRule | str | None = None,
        weights: ArrayLike | None = None,
    ) -> None:
        check_method_and_tasks(method, tasks)
        self.robot = robot
        self.tasks = tuple(tasks)
        self.method = method
        self.damping = resolve_damping(damping)
        self._metric = make_metric(weights, robot.dof)  # W checked and factored once
        self.weights = None if weights is None else np.array(weights, dtype=float)

    def stack(
        self,
        state: State,
        references: Mapping[str, Reference] | None = None,
        active: Sequence[bool] | None = None,
    ) -> list[tuple[FloatArray, FloatArray]]:
        """The priority stack ``[(J_i, v_i)]`` of the active tasks at ``state``.

        Args:
            state: The robot's state.
            references: ``{task name: (sigma_d, sigma_dot_d)}``; a task not listed uses its
                target and a zero planned rate.
            active: One flag per task; inactive tasks are left out. Default: all active.
        """
        refs = references or {}
        out = []
        for i, task in enumerate(self.tasks):
            if active is not None and not active[i]:
                continue
            sigma_d, sigma_dot_d = refs.get(task.name, (None, None))
            out.append(task.command(state, sigma_d, sigma_dot_d))
        return out

    def solve(
        self,
        q: ArrayLike | State,
        references: Mapping[str, Reference] | None = None,
        active: Sequence[bool] | None = None,
    ) -> FloatArray:
        """System velocity ``zeta`` (dof,) = ``[u, v, w, p, q, r, dtheta]`` (m/s, rad/s)."""
        state = q if isinstance(q, State) else State(self.robot, q)
        return task_priority(
            self.stack(state, references, active),
            method=self.method,
            damping=self.damping,
            weights=self._metric,
            n=self.robot.dof,
        )

    def __call__(self, q: ArrayLike, t: float = 0.0) -> FloatArray:
        """``zeta`` at ``q`` with every task aiming at its target (``t`` is unused here; the
        mission runner supplies time-varying references through :meth:`solve`)."""
        del t
        return self.solve(q)
