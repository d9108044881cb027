"""Kinematic integration of zeta on SE(3) x R^n, and the velocity and joint limits."""

from __future__ import annotations

import math

import numpy as np

from uvms._validation import FloatArray
from uvms.model.rotations import skew

__all__ = ["clamp_joint_rates", "drift", "saturate", "se3_step"]


def se3_step(
    p_world: FloatArray, R_world_body: FloatArray, nu: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray]:
    """Move the body by the body-frame twist ``nu = [u, v, w, p, q, r]`` held for ``dt`` seconds.

    Exact exponential map of SE(3): ``R+ = R exp(S(omega dt))``,
    ``p+ = p + R V(omega dt) v dt`` with
    ``V(phi) = I + (1 - cos|phi|)/|phi|^2 S(phi) + (|phi| - sin|phi|)/|phi|^3 S(phi)^2``.
    (``p_dot = R nu1``, ``R_dot = R S(nu2)``, CONVENTIONS.md.)

    Args:
        p_world: (3,) body origin in the world frame, m.
        R_world_body: (3, 3) attitude.
        nu: (6,) body twist, m/s and rad/s.
        dt: Step, s.

    Returns:
        The new ``(p_world, R_world_body)``.
    """
    phi = nu[3:6] * dt
    theta = math.sqrt(float(phi @ phi))
    K = skew(phi)
    K2 = K @ K
    if theta < 1e-6:
        # Series to O(theta^3): exact to double precision for the steps used here.
        A, B, C = 1.0 - theta**2 / 6.0, 0.5 - theta**2 / 24.0, 1.0 / 6.0 - theta**2 / 120.0
    else:
        A = math.sin(theta) / theta
        B = (1.0 - math.cos(theta)) / theta**2
        C = (theta - math.sin(theta)) / theta**3
    expK = np.eye(3) + A * K + B * K2
    V = np.eye(3) + B * K + C * K2
    return p_world + R_world_body @ (V @ (nu[:3] * dt)), R_world_body @ expK


def saturate(zeta: FloatArray, limits: FloatArray) -> tuple[FloatArray, float]:
    """Scale ``zeta`` uniformly so that ``|zeta_i| <= limits_i`` for every DOF.

    Uniform scaling keeps the direction of zeta, hence the priority structure of the solution
    (every task's velocity is scaled by the same factor). A choice of uvms (docs/missions.md).

    Returns:
        The scaled ``zeta`` and the factor in (0, 1].
    """
    ratio = np.abs(zeta) / limits
    worst = float(np.max(ratio)) if ratio.size else 0.0
    if worst <= 1.0:
        return zeta, 1.0
    return zeta / worst, 1.0 / worst


def clamp_joint_rates(
    rates: FloatArray, joints: FloatArray, limits: FloatArray, dt: float
) -> FloatArray:
    """Clip joint rates so that one step of ``dt`` keeps every joint inside ``limits``.

    Args:
        rates: (n,) joint rates, rad/s.
        joints: (n,) joint angles, rad.
        limits: (n, 2) ``[lower, upper]``, rad.
        dt: Step, s.
    """
    lo = (limits[:, 0] - joints) / dt
    hi = (limits[:, 1] - joints) / dt
    return np.clip(rates, np.minimum(lo, 0.0), np.maximum(hi, 0.0))


def drift(p_world: FloatArray, current_world: FloatArray, dt: float) -> FloatArray:
    """Move the body origin with a world-frame current held for ``dt`` seconds.

    The kinematic model has no hydrodynamics: an ocean current acts as a drift added to the
    vehicle's world velocity, ``p_dot = R nu1 + c`` (docs/robustness.md). The attitude and
    the joints are not affected.

    Args:
        p_world: (3,) body origin in the world frame, m.
        current_world: (3,) current in the world frame, m/s.
        dt: Step, s.

    Returns:
        The drifted ``p_world + c dt``.
    """
    return p_world + current_world * dt
