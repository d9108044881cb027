"""The grasper's full pose: position and orientation."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from uvms._validation import FloatArray, as_vector
from uvms.model.rotations import euler_from_rotation, rotation_from_euler, so3_exp, so3_log
from uvms.model.state import State
from uvms.tasks.base import Task
from uvms.tasks.grasper_orientation import orientation_error

__all__ = ["GrasperPose"]


class GrasperPose(Task):
    """Grasper pose ``[x, y, z, roll, pitch, yaw]`` (m, rad) in the world frame.

    Error: ``[p_d - p, log(R_d R^T)]``; Jacobian: the linear (eq. 28) and angular grasper
    Jacobians stacked, (6, dof).

    Args:
        target: ``[x, y, z, roll, pitch, yaw]``, m and rad.
    """

    dim = 6
    angular = (False, False, False, True, True, True)
    default_name = "grasper_pose"
    components = ("x", "y", "z", "rx", "ry", "rz")

    def value(self, state: State) -> FloatArray:
        pose = state.grasper_pose
        return np.concatenate([pose[:3, 3], euler_from_rotation(pose[:3, :3])])

    def error(self, state: State, sigma_d: ArrayLike | None = None) -> FloatArray:
        desired = (
            self.target if sigma_d is None else as_vector(sigma_d, f"{self.name}.sigma_d", self.dim)
        )
        pose = state.grasper_pose
        rot = orientation_error(rotation_from_euler(desired[3:]), pose[:3, :3])
        return np.concatenate([desired[:3] - pose[:3, 3], rot])

    def reference(self, start: ArrayLike, s: float, s_dot: float) -> tuple[FloatArray, FloatArray]:
        """Straight line for the position, SO(3) geodesic for the orientation."""
        sigma_0 = np.asarray(start, dtype=np.float64)
        dp = self.target[:3] - sigma_0[:3]
        R_0 = rotation_from_euler(sigma_0[3:])
        w = so3_log(R_0.T @ rotation_from_euler(self.target[3:]))
        rpy = euler_from_rotation(R_0 @ so3_exp(s * w))
        return (
            np.concatenate([sigma_0[:3] + s * dp, rpy]),
            np.concatenate([s_dot * dp, s_dot * (R_0 @ w)]),
        )

    def jacobian(self, state: State) -> FloatArray:
        J_lin, J_ang = state.grasper_jacobians
        return np.vstack([J_lin, J_ang])
