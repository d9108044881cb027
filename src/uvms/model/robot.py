"""The whole vehicle-manipulator system: vehicle pose, arm mount, arm, and their Jacobians.

The arm is a serial chain of revolute joints (:class:`uvms.model.chain.Chain`): a standard-DH
table (eqs. 1-2) or any chain of fixed transforms and joint rotations about arbitrary axes
(a URDF arm, :mod:`uvms.model.urdf`). A fixed tool (TCP) transform may follow the last joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from uvms._config import MAX_CONFIGURATION
from uvms._validation import FloatArray, as_matrix, as_vector, far_component, frozen
from uvms.errors import InputError
from uvms.model.chain import Chain, chain_frames, chain_from_dh, chain_jacobian, chain_with_tool
from uvms.model.dynamics_params import DynamicsParams
from uvms.model.rotations import (
    as_rigid_transform,
    euler_rate_matrix,
    homogeneous,
    rotation_from_euler,
)
from uvms.model.state import State

#: What the components of q are in (for messages).
Q_UNITS = "m for the position, rad for the angles"

__all__ = ["DEFAULT_VEHICLE_SIZE_M", "Robot"]

#: Vehicle box drawn when a robot gives none: length (body x), width (body y), height (body z),
#: m. RobCutt II-like.
DEFAULT_VEHICLE_SIZE_M = (0.8, 0.5, 0.3)


def _limits(value: ArrayLike | None, n: int, names: tuple[str, ...]) -> FloatArray:
    """(n, 2) joint position limits: numbers or +-inf (no limit), never NaN; lower <= upper."""
    if value is None:
        big = np.full(n, np.inf)
        return np.column_stack([-big, big])
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"joint_limits: expected a numeric (n, 2) array, got {value!r}") from exc
    if arr.shape != (n, 2):
        raise InputError(f"joint_limits: expected shape ({n}, 2), got {arr.shape}")
    side = ("lower", "upper")
    for i, j in zip(*np.nonzero(np.isnan(arr)), strict=True):
        raise InputError(
            f"joint_limits[{i}][{j}]: the {side[j]} limit of joint {i + 1} ({names[i]}) is NaN; "
            "expected a number in rad, or -inf/inf for no limit"
        )
    for i in range(n):
        lo, hi = arr[i]
        if lo > hi:
            raise InputError(
                f"joint_limits[{i}]: a lower limit exceeds its upper limit "
                f"(joint {i + 1} ({names[i]}): [{lo}, {hi}] rad)"
            )
        if lo == math.inf or hi == -math.inf:
            raise InputError(
                f"joint_limits[{i}]: joint {i + 1} ({names[i]}) has the empty range [{lo}, {hi}]"
            )
    return arr


def _positive(value: ArrayLike | None, name: str, size: int) -> FloatArray:
    """(size,) positive limits (inf allowed: no limit), never NaN."""
    if value is None:
        return np.full(size, np.inf)
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected {size} positive values, got {value!r}") from exc
    if arr.shape != (size,) or np.any(np.isnan(arr)) or np.any(arr <= 0):
        raise InputError(f"{name}: expected {size} positive values, got {arr.tolist()}")
    return arr


def _check_dynamics(params: DynamicsParams, n: int) -> None:
    """Refuse dynamics parameters that do not fit an n-joint arm (servos, arm-part frames)."""
    if not isinstance(params, DynamicsParams):
        raise InputError(f"dynamics: expected DynamicsParams, got {type(params).__name__}")
    got = 0 if params.servos is None else params.servos.n_joints
    if got != n:
        raise InputError(f"dynamics.servos: expected one servo per joint ({n}), got {got}")
    for i, link in enumerate(params.arm_links):
        if link.frame > n:
            raise InputError(
                f"dynamics.arm_links[{i}].frame: frame {link.frame} does not exist (the arm "
                f"has frames 0..{n})"
            )


@dataclass(frozen=True, eq=False)
class Robot:
    """A UVMS: a 6-DOF vehicle carrying an n-joint revolute arm.

    Configuration ``q = [x, y, z, roll, pitch, yaw, theta_1..theta_n]`` (m, rad), system
    velocity ``zeta = [u, v, w, p, q, r, dtheta_1..dtheta_n]`` (body-frame m/s and rad/s, then
    joint rad/s). Every Jacobian has ``dof = 6 + n`` columns in zeta's order.

    The arm is given either as a standard-DH table (``dh``) or as a general chain (``chain``),
    exactly one of the two. ``Robot.chain`` is always set: for a DH robot it is
    :func:`~uvms.model.chain.chain_from_dh` of the table. The tool transform is folded into the
    chain's last fixed transform (``chain.fixed[n] = X_n T_tool``), so the chain's last frame
    ``F_n`` is the grasper frame.

    Attributes:
        name: Model name.
        dh: (n, 4) read-only table ``[theta_offset (rad), d (m), a (m), alpha (rad)]``, or
            ``None`` for a robot built from a general chain (a URDF arm).
        chain: The arm's :class:`~uvms.model.chain.Chain`, the tool included.
        mount: (4, 4) read-only ``BT_0``, the arm base (frame 0) in the body frame.
        tool: (4, 4) read-only tool (TCP) transform in the last joint's frame (the frame the
            DH table or the URDF chain ends in); identity by default.
        joint_limits: (n, 2) read-only ``[lower, upper]`` joint positions, rad; ``-inf``/``inf``
            for no limit (a continuous joint).
        joint_velocity_limits: (n,) read-only joint rate limits, rad/s (``inf``: none).
        vehicle_velocity_limits: (6,) read-only limits of ``[u, v, w, p, q, r]``, m/s and rad/s.
        joint_names: Names of the joints.
        description: Free text (e.g. the assumptions behind the data).
        vehicle_size: (3,) read-only box drawn for the vehicle: length (body x), width (body y),
            height (body z), m. Drawing only; the kinematics never read it.
        dynamics: The physical parameters of the dynamic model (the robot file's
            ``[dynamics]`` section, :mod:`uvms.model.dynamics_params`), or ``None`` for a robot
            that only runs kinematically (``[simulation] model = "dynamic"`` refuses it).

    Raises:
        InputError: On a missing or doubled arm (``dh`` and ``chain``), wrong shapes, NaN, a
            mount or tool that is not a proper rigid transform, or inconsistent limits.
    """

    name: str
    dh: FloatArray | None = None
    mount: FloatArray = field(default_factory=lambda: np.eye(4))
    joint_limits: FloatArray | None = None
    joint_velocity_limits: FloatArray | None = None
    vehicle_velocity_limits: FloatArray | None = None
    joint_names: tuple[str, ...] = ()
    description: str = ""
    chain: Chain | None = None
    tool: FloatArray = field(default_factory=lambda: np.eye(4))
    vehicle_size: FloatArray = field(default_factory=lambda: np.array(DEFAULT_VEHICLE_SIZE_M))
    dynamics: DynamicsParams | None = None

    def __post_init__(self) -> None:
        if (self.dh is None) == (self.chain is None):
            raise InputError("robot: give exactly one of dh (a DH table) or chain (a Chain)")
        dh = None
        if self.dh is not None:
            dh = as_matrix(self.dh, "dh", (None, 4))
            if dh.shape[0] < 1:
                raise InputError("dh: expected at least one link row, got 0")
            base_chain = chain_from_dh(dh)
        else:
            if not isinstance(self.chain, Chain):
                raise InputError(
                    f"chain: expected a uvms.model.chain.Chain, got {type(self.chain).__name__}"
                )
            base_chain = self.chain
        n = base_chain.n_joints
        mount = as_rigid_transform(self.mount, "mount")
        tool = as_rigid_transform(self.tool, "tool")
        chain = chain_with_tool(base_chain, tool)
        names = tuple(self.joint_names) or tuple(f"theta_{i + 1}" for i in range(n))
        if len(names) != n:
            raise InputError(f"joint_names: expected {n} names, got {len(names)}")
        limits = _limits(self.joint_limits, n, names)
        jvl = _positive(self.joint_velocity_limits, "joint_velocity_limits", n)
        vvl = _positive(self.vehicle_velocity_limits, "vehicle_velocity_limits", 6)
        size = as_vector(self.vehicle_size, "vehicle_size", 3)
        if np.any(size <= 0):
            raise InputError(f"vehicle_size: expected 3 positive lengths (m), got {size.tolist()}")
        object.__setattr__(self, "dh", None if dh is None else frozen(dh))
        object.__setattr__(self, "chain", chain)
        object.__setattr__(self, "mount", frozen(mount))
        object.__setattr__(self, "tool", frozen(tool))
        object.__setattr__(self, "joint_limits", frozen(limits))
        object.__setattr__(self, "joint_velocity_limits", frozen(jvl))
        object.__setattr__(self, "vehicle_velocity_limits", frozen(vvl))
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "vehicle_size", frozen(size))
        if self.dynamics is not None:
            _check_dynamics(self.dynamics, n)

    # -- sizes ---------------------------------------------------------------------------
    @property
    def arm(self) -> Chain:
        """The arm's chain, the tool included (the same object as :attr:`chain`)."""
        assert self.chain is not None  # set by __post_init__
        return self.chain

    @property
    def n_joints(self) -> int:
        """Number of arm joints n."""
        return self.arm.n_joints

    @property
    def dof(self) -> int:
        """Number of system degrees of freedom, 6 + n."""
        return 6 + self.n_joints

    @property
    def continuous_joints(self) -> tuple[bool, ...]:
        """Per joint: True if it has no position limit (both limits infinite)."""
        assert self.joint_limits is not None  # set by __post_init__
        return tuple(bool(np.isinf(lo) and np.isinf(hi)) for lo, hi in self.joint_limits)

    @property
    def velocity_limits(self) -> FloatArray:
        """(dof,) limits of |zeta| (vehicle then joints), m/s and rad/s."""
        assert self.vehicle_velocity_limits is not None and self.joint_velocity_limits is not None
        return np.concatenate([self.vehicle_velocity_limits, self.joint_velocity_limits])

    # -- checks --------------------------------------------------------------------------
    def check_q(self, q: ArrayLike, name: str = "q") -> FloatArray:
        """Return ``q`` as a finite (dof,) array or raise :class:`InputError`.

        Each component must be finite, real and within ``+-MAX_CONFIGURATION`` (1e9 m or rad,
        ``uvms._config``): beyond it the kinematics overflows to inf.
        """
        qv = as_vector(q, name, self.dof)
        problem = far_component(qv, name, MAX_CONFIGURATION, Q_UNITS)
        if problem is not None:
            raise InputError(problem)
        return qv

    def check_joints(self, joints: ArrayLike, name: str = "joints") -> FloatArray:
        """Return ``joints`` as a finite (n,) array or raise :class:`InputError`."""
        return as_vector(joints, name, self.n_joints)

    # -- arm -----------------------------------------------------------------------------
    def outside_range(self, joints: ArrayLike, tol: float = 1e-12) -> str:
        """The joints of ``joints`` (n,), rad, outside :attr:`joint_limits`, in words.

        Returns:
            ``""`` if every joint is inside its range (within ``tol`` rad), else one phrase per
            joint, e.g. ``"joint 2 at 150 deg is outside [-120, 120] deg"``, joined by ``"; "``.
        """
        values = self.check_joints(joints)
        assert self.joint_limits is not None  # set by __post_init__
        parts = []
        for i, (value, (lo, hi)) in enumerate(zip(values, self.joint_limits, strict=True)):
            if not lo - tol <= value <= hi + tol:
                parts.append(
                    f"joint {i + 1} at {math.degrees(value):.6g} deg is outside "
                    f"[{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] deg"
                )
        return "; ".join(parts)

    def arm_frames(self, joints: ArrayLike) -> FloatArray:
        """(n+1, 4, 4) chain frames ``F_0..F_n`` in frame 0; joints in rad.

        ``F_i = F_{i-1} Rot(a_i, theta_i + o_i) X_i`` (:func:`uvms.model.chain.chain_frames`).
        For a DH robot ``F_i = 0T_i = A_1 ... A_i`` (eqs. 1-2), with the tool folded into
        ``F_n``.
        """
        return chain_frames(self.arm, self.check_joints(joints))

    def arm_transform(self, joints: ArrayLike) -> FloatArray:
        """(4, 4) ``0T_n``, the grasper frame in frame 0 (tool included); joints in rad."""
        return self.arm_frames(joints)[-1]

    def arm_jacobian(self, joints: ArrayLike) -> FloatArray:
        """(6, n) geometric Jacobian of the grasper in frame 0 (linear rows, angular rows)."""
        return chain_jacobian(self.arm, self.arm_frames(joints))

    # -- vehicle and whole system ----------------------------------------------------------
    def vehicle_transform(self, q: ArrayLike) -> FloatArray:
        """(4, 4) ``IT_B``: the body frame in the world frame (NED), ``R = Rz Ry Rx``."""
        qv = self.check_q(q)
        return homogeneous(rotation_from_euler(qv[3:6]), qv[:3])

    def grasper_pose(self, q: ArrayLike) -> FloatArray:
        """(4, 4) ``IT_n = IT_B BT_0 0T_n``, eq. (3): the grasper frame in the world frame."""
        return State(self, q).grasper_pose

    def grasper_position(self, q: ArrayLike) -> FloatArray:
        """(3,) grasper centre in the world frame, m."""
        return self.grasper_pose(q)[:3, 3]

    def frames_in_world(self, q: ArrayLike) -> FloatArray:
        """(n+2, 3) points for drawing, in the world frame, m.

        The body origin, then the origins of the chain frames ``F_0..F_n`` (``F_0`` is frame 0,
        the mount, for a DH arm; the first joint's frame for a URDF arm); the last is the
        grasper centre.
        """
        qv = self.check_q(q)
        T_wb = self.vehicle_transform(qv)
        T_w0 = T_wb @ self.mount
        frames = chain_frames(self.arm, qv[6:])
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
