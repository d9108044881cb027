"""Denavit-Hartenberg kinematics of a serial arm of revolute joints (paper eqs. 1-2)."""

from __future__ import annotations

import math

import numpy as np

from uvms._validation import FloatArray

__all__ = ["arm_frames", "arm_jacobian", "dh_transform"]


def dh_transform(theta: float, d: float, a: float, alpha: float) -> FloatArray:
    """Standard DH link transform ``A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)``, eq. (2) corrected.

    The first row is ``[c_theta, -s_theta c_alpha, s_theta s_alpha, a c_theta]``
    (the print drops the minus; CONVENTIONS.md erratum 2).

    Args:
        theta: Joint angle including its offset, rad.
        d: Link offset along the previous z axis, m.
        a: Link length along the new x axis, m.
        alpha: Link twist about the new x axis, rad.

    Returns:
        The (4, 4) homogeneous transform from frame i to frame i-1.
    """
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def arm_frames(dh: FloatArray, joints: FloatArray) -> FloatArray:
    """Every link frame of the arm in frame 0: ``0T_i = A_1 ... A_i`` for i = 0..n, eq. (1).

    Eq. (1) is a product, not a sum (CONVENTIONS.md erratum 1).

    Args:
        dh: (n, 4) table of ``[theta_offset (rad), d (m), a (m), alpha (rad)]``.
        joints: (n,) joint angles, rad.

    Returns:
        (n+1, 4, 4) array; entry 0 is the identity, entry n is ``0T_n``.
    """
    n = dh.shape[0]
    frames = np.empty((n + 1, 4, 4))
    frames[0] = np.eye(4)
    for i in range(n):
        off, d, a, alpha = dh[i]
        frames[i + 1] = frames[i] @ dh_transform(joints[i] + off, d, a, alpha)
    return frames


def arm_jacobian(frames: FloatArray) -> FloatArray:
    """Geometric Jacobian of the arm tip (frame n origin) in frame 0, all joints revolute.

    Column i is ``[z_{i-1} x (p_n - p_{i-1}); z_{i-1}]``.

    Args:
        frames: (n+1, 4, 4) output of :func:`arm_frames`.

    Returns:
        (6, n) Jacobian: rows 0-2 linear velocity of the tip (m/s per rad/s), rows 3-5
        angular velocity of frame n (rad/s per rad/s), both in frame 0.
    """
    n = frames.shape[0] - 1
    z = frames[:n, :3, 2]
    p = frames[:n, :3, 3]
    tip = frames[n, :3, 3]
    J = np.empty((6, n))
    J[:3] = np.cross(z, tip - p).T
    J[3:] = z.T
    return J
