"""Thrusters: the allocation matrix, allocation with saturation, and the thrust curve.

Thruster j at ``r_j`` (body frame) pushing along the unit ``d_j`` with signed thrust ``f_j``
gives the body wrench ``f_j [d_j; r_j x d_j]``; all of them together ``tau = T f`` with the
(6, n) allocation matrix ``T = [[d_1 .. d_n], [r_1 x d_1 .. r_n x d_n]]``.

Allocation (a choice of uvms, docs/dynamics.md): the minimum-norm thrusts
``f* = T^+ tau_cmd`` (Moore-Penrose pseudo-inverse: exact when T has rank 6, least squares
otherwise), then one scale for all of them so the worst thruster sits at its limit::

    s = min(1, min_j L_j / |f*_j|),   L_j = max_forward_j if f*_j > 0 else max_reverse_j
    f = s f*,   tau = T f = s T T^+ tau_cmd

Scaling the whole vector keeps the wrench's direction (the low-level controller's priorities
between axes are kept, as the mission loop's uniform saturation keeps those of zeta); it
is not optimal (a redistribution among the 8 thrusters could often reach more of the wrench)
and when ``s < 1`` the feed-forward of the restoring forces is scaled too.

Thrust curve (for logs): a command ``c`` in [-1, 1] gives ``f = max_forward c^2`` (c >= 0) or
``-max_reverse c^2`` (c < 0), the quadratic law of a propeller whose speed follows the command;
or a monotone table (linear in between) when the file gives one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uvms._validation import FloatArray
from uvms.errors import InputError
from uvms.model.dynamics_params import ThrusterParams

__all__ = [
    "allocate",
    "allocation_matrix",
    "allocation_pseudo_inverse",
    "command_from_thrust",
    "thrust_from_command",
]


def allocation_matrix(positions: FloatArray, directions: FloatArray) -> FloatArray:
    """(6, n) ``T``: column j is ``[d_j; r_j x d_j]``.

    Args:
        positions: (n, 3) thruster positions ``r_j``, body frame, m.
        directions: (n, 3) unit directions ``d_j`` of positive thrust, body frame.

    Returns:
        (6, n): rows 0-2 force per newton of thrust, rows 3-5 moment about the body origin
        (m, i.e. N m per N).
    """
    T = np.empty((6, positions.shape[0]))
    T[:3] = directions.T
    T[3:] = np.cross(positions, directions).T
    return T


def allocation_pseudo_inverse(T: FloatArray) -> tuple[FloatArray, int]:
    """``(T^+, rank)``: the (n, 6) Moore-Penrose pseudo-inverse of the allocation matrix.

    Raises:
        InputError: If the thrusters produce no wrench at all (rank 0).
    """
    rank = int(np.linalg.matrix_rank(T))
    if rank == 0:
        raise InputError("thrusters: the allocation matrix has rank 0")
    return np.asarray(np.linalg.pinv(T), dtype=np.float64), rank


def allocate(
    T_pinv: FloatArray, tau_cmd: FloatArray, max_forward: FloatArray, max_reverse: FloatArray
) -> tuple[FloatArray, float]:
    """Thrusts for the commanded wrench, scaled as a whole into the limits (module docstring).

    Args:
        T_pinv: (n, 6) pseudo-inverse of the allocation matrix.
        tau_cmd: (6,) commanded body wrench, N and N m.
        max_forward: (n,) forward limits, N.
        max_reverse: (n,) reverse limits (magnitudes), N.

    Returns:
        ``(f, s)``: (n,) thrusts, N, within ``[-max_reverse, max_forward]``, and the scale
        ``s`` in (0, 1] (1 = not saturated).
    """
    f = T_pinv @ tau_cmd
    scale = 1.0
    for j in range(f.shape[0]):
        limit = max_forward[j] if f[j] > 0.0 else max_reverse[j]
        if abs(f[j]) > limit:
            scale = min(scale, limit / abs(f[j]))
    return f * scale, scale


def thrust_from_command(thruster: ThrusterParams, command: float) -> float:
    """Thrust (N) at a command in [-1, 1] (module docstring; clipped to [-1, 1])."""
    c = min(1.0, max(-1.0, float(command)))
    if thruster.curve_command is not None and thruster.curve_thrust is not None:
        return float(np.interp(c, thruster.curve_command, thruster.curve_thrust))
    return thruster.max_forward * c * c if c >= 0.0 else -thruster.max_reverse * c * c


def command_from_thrust(thrusters: Sequence[ThrusterParams], thrust: FloatArray) -> FloatArray:
    """(n,) the commands in [-1, 1] that give ``thrust`` (N): the curve's inverse.

    Args:
        thrusters: The n thrusters.
        thrust: (n,) thrusts within their limits, N.

    Raises:
        InputError: On a length mismatch.
    """
    if len(thrusters) != np.shape(thrust)[0]:
        raise InputError(f"thrust: expected {len(thrusters)} values, got {np.shape(thrust)[0]}")
    f = np.asarray(thrust, dtype=np.float64)
    fwd = np.array([t.max_forward for t in thrusters])
    rev = np.array([t.max_reverse for t in thrusters])
    out = np.where(
        f >= 0.0,
        np.sqrt(np.minimum(1.0, np.maximum(f, 0.0) / fwd)),
        -np.sqrt(np.minimum(1.0, np.maximum(-f, 0.0) / rev)),
    )
    for j, t in enumerate(thrusters):
        if t.curve_command is not None and t.curve_thrust is not None:
            out[j] = float(np.interp(f[j], t.curve_thrust, t.curve_command))
    return np.asarray(out, dtype=np.float64)
