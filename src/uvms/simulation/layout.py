"""The log's layout: its columns and where each quantity sits, defined once.

Every writer (the NumPy loop, the compiled loop) and every reader (the summary, figures,
replays, campaigns) finds a quantity here by name; no column offset is written out anywhere
else. ``log.csv`` columns, in order:

- ``t`` (s);
- ``x, y, z, roll, pitch, yaw, theta_1..theta_n``: the true configuration q (m, rad);
- ``u, v, w, p, q, r, dtheta_1..dtheta_n``: the applied system velocity zeta (m/s, rad/s),
  after the velocity limits and joint-range clipping;
- ``grasper_x, grasper_y, grasper_z``: the grasper centre in the world frame (m);
- per task: an equality's ``err_<task>_<component>`` (target minus value: m, or rad; 0
  while unassigned) or an inequality's ``margin_<task>_<component>`` (the distance to the
  nearest bound, negative = violated, logged from the start); ``act_<task>_<component>``
  (each row's activation as the method used it, in [0, 1]); and ``active_<task>`` (1 once
  assigned);
- ``cmd_u .. cmd_dtheta_n``: zeta as the priority solve asked for it, before any limit;
- ``saturation``: the uniform scale the velocity limits applied to it (1 = none);
- ``object_x, object_y, object_z`` (only when the object moves): the object (m);
- ``current_x, current_y, current_z`` and ``current_est_x, current_est_y, current_est_z``
  (only with a current observer, :mod:`uvms.simulation.observer`): the true ocean current
  and its estimate ``c_hat``, world frame (m/s).
- under the dynamic model only (``[simulation] model = "dynamic"``): ``actual_u ..
  actual_dtheta_n``, the velocity the dynamic system has (``zeta`` is then its command, the
  low-level controllers' reference); ``thrust_1 .. thrust_<k>``, each thruster's thrust (N,
  > 0 along its forward direction) at the row's state under the row's command; and
  ``tracking_error``, ``|zeta - actual|`` (2-norm, m/s and rad/s together).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from uvms.model.robot import Robot
from uvms.tasks.base import Task

__all__ = ["LogLayout"]

#: The vehicle's part of q and of zeta, by column name.
Q_VEHICLE = ("x", "y", "z", "roll", "pitch", "yaw")
ZETA_VEHICLE = ("u", "v", "w", "p", "q", "r")


@dataclass(frozen=True, eq=False)
class LogLayout:
    """The columns of a run's log and the slices of each quantity (module docstring).

    Build it with :meth:`of`.

    Attributes:
        columns: The column names.
        n_joints: Joints of the robot.
        task_names: The tasks, in priority order.
        task_dims: Their dimensions.
        moving_object: Whether the object's position is logged.
        task_inequality: Per task, whether it is an inequality (margins, not errors).
        observer: Whether the current and its estimate are logged.
    """

    columns: tuple[str, ...]
    n_joints: int
    task_names: tuple[str, ...]
    task_dims: tuple[int, ...]
    moving_object: bool
    task_inequality: tuple[bool, ...] = ()
    n_thrusters: int = 0
    observer: bool = False
    _index: dict[str, int] = field(default_factory=dict, repr=False)

    @classmethod
    def of(
        cls,
        robot: Robot,
        tasks: Sequence[Task],
        moving_object: bool = False,
        n_thrusters: int = 0,
        observer: bool = False,
    ) -> LogLayout:
        """The layout of a run of ``tasks`` on ``robot`` (``n_thrusters`` > 0: a dynamic run,
        with the dynamic columns, last; ``observer``: with a current observer's columns)."""
        n = robot.n_joints
        cols = ["t", *Q_VEHICLE, *(f"theta_{i + 1}" for i in range(n))]
        zeta = [*ZETA_VEHICLE, *(f"dtheta_{i + 1}" for i in range(n))]
        cols += zeta
        cols += ["grasper_x", "grasper_y", "grasper_z"]
        for task in tasks:
            kind = "margin" if task.is_inequality else "err"
            cols += [f"{kind}_{task.name}_{c}" for c in task.components]
            cols += [f"act_{task.name}_{c}" for c in task.components]
            cols.append(f"active_{task.name}")
        cols += [f"cmd_{c}" for c in zeta]
        cols.append("saturation")
        if moving_object:
            cols += ["object_x", "object_y", "object_z"]
        if observer:
            cols += ["current_x", "current_y", "current_z"]
            cols += ["current_est_x", "current_est_y", "current_est_z"]
        if n_thrusters > 0:
            cols += [f"actual_{c}" for c in zeta]
            cols += [f"thrust_{k + 1}" for k in range(n_thrusters)]
            cols.append("tracking_error")
        layout = cls(
            columns=tuple(cols),
            n_joints=n,
            task_names=tuple(t.name for t in tasks),
            task_dims=tuple(t.dim for t in tasks),
            moving_object=moving_object,
            task_inequality=tuple(t.is_inequality for t in tasks),
            n_thrusters=n_thrusters,
            observer=observer,
        )
        layout._index.update({c: i for i, c in enumerate(cols)})
        return layout

    # -- columns --------------------------------------------------------------------------
    @property
    def width(self) -> int:
        """Number of columns."""
        return len(self.columns)

    def index(self, name: str) -> int:
        """The column of ``name``.

        Raises:
            KeyError: If there is no such column.
        """
        return self._index[name]

    @property
    def dof(self) -> int:
        """6 + n."""
        return 6 + self.n_joints

    @property
    def t(self) -> int:
        """Column of the time."""
        return 0

    @property
    def q(self) -> slice:
        """Columns of the configuration q."""
        return slice(1, 1 + self.dof)

    @property
    def zeta(self) -> slice:
        """Columns of the applied zeta."""
        return slice(1 + self.dof, 1 + 2 * self.dof)

    @property
    def grasper(self) -> slice:
        """Columns of the grasper position."""
        start = 1 + 2 * self.dof
        return slice(start, start + 3)

    def task_error(self, i: int) -> slice:
        """Columns of task ``i``'s error (an equality) or margins (an inequality)."""
        start = 4 + 2 * self.dof + sum(2 * d + 1 for d in self.task_dims[:i])
        return slice(start, start + self.task_dims[i])

    def task_activation(self, i: int) -> slice:
        """Columns of task ``i``'s row activations."""
        err = self.task_error(i)
        return slice(err.stop, err.stop + self.task_dims[i])

    def task_active(self, i: int) -> int:
        """Column of task ``i``'s assignment flag."""
        return self.task_activation(i).stop

    @property
    def command(self) -> slice:
        """Columns of zeta before the limits."""
        start = 4 + 2 * self.dof + sum(2 * d + 1 for d in self.task_dims)
        return slice(start, start + self.dof)

    @property
    def saturation(self) -> int:
        """Column of the saturation scale."""
        return self.command.stop

    @property
    def object(self) -> slice | None:
        """Columns of the moving object's position, or ``None``."""
        if not self.moving_object:
            return None
        return slice(self.saturation + 1, self.saturation + 4)

    @property
    def dynamic(self) -> bool:
        """Whether the log has the dynamic model's columns."""
        return self.n_thrusters > 0

    @property
    def actual(self) -> slice | None:
        """Columns of the dynamic system's actual zeta, or ``None`` (kinematic)."""
        if not self.dynamic:
            return None
        start = self.width - self.dof - self.n_thrusters - 1
        return slice(start, start + self.dof)

    @property
    def thrust(self) -> slice | None:
        """Columns of the thrusts, or ``None`` (kinematic)."""
        if not self.dynamic:
            return None
        start = self.width - self.n_thrusters - 1
        return slice(start, start + self.n_thrusters)

    @property
    def tracking_error(self) -> int | None:
        """Column of the velocity-tracking error, or ``None`` (kinematic)."""
        return self.width - 1 if self.dynamic else None

    @property
    def current(self) -> slice | None:
        """Columns of the true current (world frame, m/s), or ``None`` (no observer)."""
        if not self.observer:
            return None
        start = self.saturation + (4 if self.moving_object else 1)
        return slice(start, start + 3)

    @property
    def current_estimate(self) -> slice | None:
        """Columns of the observer's estimate ``c_hat`` (m/s), or ``None`` (no observer)."""
        cur = self.current
        return None if cur is None else slice(cur.stop, cur.stop + 3)

    def offsets(self) -> NDArray[np.int64]:
        """The layout as ints for compiled writers: ``[q, zeta, grasper, command, saturation,
        object (-1 if none), width, then task i's error start for each task, then the
        current's start (-1 if no observer)]``."""
        obj = self.object
        head = [
            self.q.start,
            self.zeta.start,
            self.grasper.start,
            self.command.start,
            self.saturation,
            -1 if obj is None else obj.start,
            self.width,
        ]
        tasks = [self.task_error(i).start for i in range(len(self.task_dims))]
        cur = self.current
        return np.asarray(head + tasks + [-1 if cur is None else cur.start], dtype=np.int64)
