"""The whole vehicle-manipulator system: vehicle pose, arm mount, arm, and their Jacobians."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from uvms._validation import FloatArray, as_matrix, as_vector, frozen
from uvms.errors import InputError
from uvms.model.dh import arm_frames, arm_jacobian
from uvms.model.rotations import euler_rate_matrix, rotation_from_euler
from uvms.model.state import State

__all__ = ["Robot"]


def _homogeneous(R: FloatArray, p: FloatArray) -> FloatArray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


@dataclass(frozen=True, eq=False)
class Robot:
    """A UVMS: a 6-DOF vehicle carrying an n-joint revolute arm.

    Configuration ``q = [x, y, z, roll, pitch, yaw, theta_1..theta_n]`` (m, rad), system
    velocity ``zeta = [u, v, w, p, q, r, dtheta_1..dtheta_n]`` (body-frame m/s and rad/s, then
    joint rad/s). Every Jacobian has ``dof = 6 + n`` columns in zeta's order.

    Attributes:
        name: Model name.
        dh: (n, 4) read-only table ``[theta_offset (rad), d (m), a (m), alpha (rad)]``.
        mount: (4, 4) read-only ``BT_0``, the arm base (frame 0) in the body frame.
        joint_limits: (n, 2) read-only ``[lower, upper]`` joint positions, rad.
        joint_velocity_limits: (n,) read-only joint rate limits, rad/s.
        vehicle_velocity_limits: (6,) read-only limits of ``[u, v, w, p, q, r]``, m/s and rad/s.
        joint_names: Names of the joints.
        description: Free text (e.g. the assumptions behind the data).
    """

    name: str
    dh: FloatArray
    mount: FloatArray = field(default_factory=lambda: np.eye(4))
    joint_limits: FloatArray | None = None
    joint_velocity_limits: FloatArray | None = None
    vehicle_velocity_limits: FloatArray | None = None
    joint_names: tuple[str, ...] = ()
    description: str = ""

    def __post_init__(self) -> None:
        dh = as_matrix(self.dh, "dh", (None, 4))
        n = dh.shape[0]
        if n < 1:
            raise InputError("dh: expected at least one link row, got 0")
        mount = as_matrix(self.mount, "mount", (4, 4))
        Rm = mount[:3, :3]
        if not np.allclose(Rm.T @ Rm, np.eye(3), atol=1e-9) or np.linalg.det(Rm) < 0:
            raise InputError("mount: rotation part is not a proper rotation matrix")
        if not np.allclose(mount[3], [0, 0, 0, 1]):
            raise InputError(f"mount: last row must be [0, 0, 0, 1], got {mount[3].tolist()}")
        big = np.full(n, np.inf)
        limits = (
            np.column_stack([-big, big])
            if self.joint_limits is None
            else as_matrix(self.joint_limits, "joint_limits", (n, 2))
            if np.all(np.isfinite(self.joint_limits))
            else np.array(self.joint_limits, dtype=float)
        )
        if limits.shape != (n, 2) or np.any(np.isnan(limits)):
            raise InputError(f"joint_limits: expected shape ({n}, 2), got {limits.shape}")
        if np.any(limits[:, 0] > limits[:, 1]):
            raise InputError("joint_limits: a lower limit exceeds its upper limit")
        jvl = big.copy() if self.joint_velocity_limits is None else self.joint_velocity_limits
        vvl = (
            np.full(6, np.inf)
            if self.vehicle_velocity_limits is None
            else self.vehicle_velocity_limits
        )
        jvl = np.array(jvl, dtype=float)
        vvl = np.array(vvl, dtype=float)
        for name, arr, size in (
            ("joint_velocity_limits", jvl, n),
            ("vehicle_velocity_limits", vvl, 6),
        ):
            if arr.shape != (size,) or np.any(np.isnan(arr)) or np.any(arr <= 0):
                raise InputError(f"{name}: expected {size} positive values, got {arr.tolist()}")
        names = tuple(self.joint_names) or tuple(f"theta_{i + 1}" for i in range(n))
        if len(names) != n:
            raise InputError(f"joint_names: expected {n} names, got {len(names)}")
        object.__setattr__(self, "dh", frozen(dh))
        object.__setattr__(self, "mount", frozen(mount))
        object.__setattr__(self, "joint_limits", frozen(limits))
        object.__setattr__(self, "joint_velocity_limits", frozen(jvl))
        object.__setattr__(self, "vehicle_velocity_limits", frozen(vvl))
        object.__setattr__(self, "joint_names", names)

    # -- sizes ---------------------------------------------------------------------------
    @property
    def n_joints(self) -> int:
        """Number of arm joints n."""
        return int(self.dh.shape[0])

    @property
    def dof(self) -> int:
        """Number of system degrees of freedom, 6 + n."""
        return 6 + self.n_joints

    @property
    def velocity_limits(self) -> FloatArray:
        """(dof,) limits of |zeta| (vehicle then joints), m/s and rad/s."""
        assert self.vehicle_velocity_limits is not None and self.joint_velocity_limits is not None
        return np.concatenate([self.vehicle_velocity_limits, self.joint_velocity_limits])

    # -- checks --------------------------------------------------------------------------
    def check_q(self, q: ArrayLike, name: str = "q") -> FloatArray:
        """Return ``q`` as a finite (dof,) array or raise :class:`InputError`."""
        return as_vector(q, name, self.dof)

    def check_joints(self, joints: ArrayLike, name: str = "joints") -> FloatArray:
        """Return ``joints`` as a finite (n,) array or raise :class:`InputError`."""
        return as_vector(joints, name, self.n_joints)

    # -- arm -----------------------------------------------------------------------------
    def arm_frames(self, joints: ArrayLike) -> FloatArray:
        """(n+1, 4, 4) link frames ``0T_i`` in frame 0, eqs. (1)-(2); joints in rad."""
        return arm_frames(self.dh, self.check_joints(joints))

    def arm_transform(self, joints: ArrayLike) -> FloatArray:
        """(4, 4) ``0T_n``, the grasper frame in frame 0, eqs. (1)-(2); joints in rad."""
        return self.arm_frames(joints)[-1]

    def arm_jacobian(self, joints: ArrayLike) -> FloatArray:
        """(6, n) geometric Jacobian of the grasper in frame 0 (linear rows, angular rows)."""
        return arm_jacobian(self.arm_frames(joints))

    # -- vehicle and whole system ----------------------------------------------------------
    def vehicle_transform(self, q: ArrayLike) -> FloatArray:
        """(4, 4) ``IT_B``: the body frame in the world frame (NED), ``R = Rz Ry Rx``."""
        qv = self.check_q(q)
        return _homogeneous(rotation_from_euler(qv[3:6]), qv[:3])

    def grasper_pose(self, q: ArrayLike) -> FloatArray:
        """(4, 4) ``IT_n = IT_B BT_0 0T_n``, eq. (3): the grasper frame in the world frame."""
        return State(self, q).grasper_pose

    def grasper_position(self, q: ArrayLike) -> FloatArray:
        """(3,) grasper centre in the world frame, m."""
        return self.grasper_pose(q)[:3, 3]

    def frames_in_world(self, q: ArrayLike) -> FloatArray:
        """(n+2, 3) points for drawing: body origin, arm frames 0..n origins, in world, m."""
        qv = self.check_q(q)
        T_wb = self.vehicle_transform(qv)
        T_w0 = T_wb @ self.mount
        frames = arm_frames(self.dh, qv[6:])
        pts = [T_wb[:3, 3]] + [(T_w0 @ F)[:3, 3] for F in frames]
        return np.array(pts)

    def state(self, q: ArrayLike) -> State:
        """The robot at ``q`` with its kinematics cached (see :class:`uvms.model.state.State`)."""
        return State(self, q)

    def grasper_jacobians(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Grasper linear and angular velocity Jacobians in the world frame.

        Linear, eq. (28) corrected (CONVENTIONS.md erratum 6)::

            J_pos = [R_B, -S(R_B r_B0 + R_0 r_0e) R_B, R_0 J_pos,man]

        Angular::

            J_ang = [0, R_B, R_0 J_ang,man]

        with ``R_0 = R_B R_B0`` and ``r_0e`` the grasper position in frame 0.

        Args:
            q: Configuration (dof,), m and rad.

        Returns:
            Two (3, dof) arrays: m/s and rad/s per unit of zeta.
        """
        return State(self, q).grasper_jacobians

    def grasper_position_jacobian(self, q: ArrayLike) -> FloatArray:
        """(3, dof) grasper linear velocity Jacobian in the world frame, eq. (28) corrected."""
        return self.grasper_jacobians(q)[0]

    def grasper_angular_jacobian(self, q: ArrayLike) -> FloatArray:
        """(3, dof) grasper angular velocity Jacobian in the world frame."""
        return self.grasper_jacobians(q)[1]

    def euler_rate_jacobian(self, q: ArrayLike) -> FloatArray:
        """(3, dof) map from zeta to ZYX Euler rates: ``[0, T(Theta), 0]`` (``J_ko^-1``, eq. 27).

        Raises:
            SingularityError: Near pitch = +-90 deg.
        """
        qv = self.check_q(q)
        J = np.zeros((3, self.dof))
        J[:, 3:6] = euler_rate_matrix(qv[3:6])
        return J

    def vehicle_position_jacobian(self, q: ArrayLike) -> FloatArray:
        """(3, dof) map from zeta to the world velocity of the body origin: ``[R_B, 0, 0]``."""
        qv = self.check_q(q)
        J = np.zeros((3, self.dof))
        J[:, :3] = rotation_from_euler(qv[3:6])
        return J

    def joint_rate_jacobian(self) -> FloatArray:
        """(n, dof) map from zeta to joint rates: ``[0, I]``."""
        J = np.zeros((self.n_joints, self.dof))
        J[:, 6:] = np.eye(self.n_joints)
        return J
