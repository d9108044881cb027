"""Task 4 of the paper: the arm's joint configuration."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from uvms._validation import FloatArray
from uvms.model.state import State
from uvms.tasks.base import Task

__all__ = ["JointConfiguration"]


class JointConfiguration(Task):
    """Joint angles, ``sigma_4 = [theta_1..theta_n]`` (rad), trivial Jacobian ``[0_{nx6}, I_n]``.

    Joint errors are plain differences, not wrapped: a joint with limits is not a circle, and
    the short way round could cross a limit (a choice of uvms, docs/tasks.md).

    Args:
        target: (n,) joint angles, rad.
        n_joints: n; defaults to ``len(target)``.
    """

    angular = ()
    default_name = "joint_configuration"

    def __init__(
        self,
        target: ArrayLike,
        k1: float = 1.0,
        k2: float = 1.0,
        name: str | None = None,
    ) -> None:
        self.dim = int(np.size(target))
        self.components = tuple(f"theta_{i + 1}" for i in range(self.dim))
        super().__init__(target, k1=k1, k2=k2, name=name)

    def value(self, state: State) -> FloatArray:
        return state.joints.copy()

    def jacobian(self, state: State) -> FloatArray:
        n = state.robot.n_joints
        J = np.zeros((n, state.robot.dof))
        J[:, 6:] = np.eye(n)
        return J
