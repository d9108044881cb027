"""The vehicle's position in the world frame."""

from __future__ import annotations

import numpy as np

from uvms._validation import FloatArray
from uvms.model.state import State
from uvms.tasks.base import Task

__all__ = ["VehiclePosition"]


class VehiclePosition(Task):
    """Body origin in the world (NED) frame, ``sigma = [x, y, z]`` (m).

    ``p_dot = R_world_body nu1``, so ``J = [R_world_body, 0_{3x3}, 0_{3xn}]``.

    Args:
        target: ``[x, y, z]`` in m.
    """

    dim = 3
    angular = (False, False, False)
    default_name = "vehicle_position"
    components = ("x", "y", "z")

    def value(self, state: State) -> FloatArray:
        return state.position.copy()

    def jacobian(self, state: State) -> FloatArray:
        J = np.zeros((3, state.robot.dof))
        J[:, :3] = state.R_world_body
        return J
