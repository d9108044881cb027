"""Task-priority redundancy resolution: the paper's Algorithm 1 and two reference schemes.

A *stack* is an ordered sequence (highest priority first) of pairs ``(J_i, v_i)`` with
``J_i`` (m_i, n) the task Jacobian and ``v_i = k_i1 sigma_dot_d,i + k_i2 sigma_tilde_i``
(m_i,) the commanded task velocity, already combined by the caller. The result is the system
velocity ``zeta`` (n,), in the units of the Jacobians' columns (body velocity and joint rates).

Methods (see ``docs/control.md``); ``J^+`` is the damped weighted inverse of eq. (19),
``P^#`` marks an exact (rank-tolerance) inverse used only to build projectors:

``"paper"`` -- Algorithm 1 as printed (eqs. 20-25)::

    rho_0 = 0, Q_0 = I
    rho_i = rho_{i-1} + Q_{i-1} J_i^+ v_i
    Q_i   = Q_{i-1} (I - J_i^+ J_i)

``"augmented"`` -- augmented-Jacobian null space (Chiaverini 1997, Antonelli 2009)::

    rho_i = rho_{i-1} + N_{i-1} J_i^+ v_i,   N_{i-1} = I - J_A^# J_A,  J_A = [J_1; ..; J_{i-1}]

``"classical"`` -- Siciliano-Slotine / Nakamura recursion (eqs. 13-18, with eq. 18 read
``Q_i = Q_{i-1} (I - Jhat_i^# Jhat_i)``)::

    Jhat_i = J_i Q_{i-1}
    rho_i  = rho_{i-1} + Q_{i-1} Jhat_i^+ (v_i - J_i rho_{i-1})
    Q_i    = Q_{i-1} (I - Jhat_i^# Jhat_i)

All three run in the weighted coordinates ``zeta~ = C^T zeta`` (``W = C C^T``), where every
inverse and projector is the unweighted one of ``J~_i = J_i C^{-T}``; ``zeta = C^{-T} zeta~``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from uvms._validation import FloatArray, as_vector
from uvms.control.damping import DEFAULT_RTOL, DampingRule, resolve_damping
from uvms.control.pinv import (
    Metric,
    _null_projector_core,
    _row_basis,
    _svd,
    check_jacobian,
    check_rtol,
    make_metric,
)
from uvms.errors import ControlError

__all__ = ["METHODS", "Stack", "task_priority", "task_priority_contributions"]

#: The priority schemes accepted by :func:`task_priority`.
METHODS: tuple[str, ...] = ("paper", "augmented", "classical")

#: An ordered task stack: ``[(J_1, v_1), (J_2, v_2), ...]``, highest priority first.
Stack = Sequence[tuple[ArrayLike, ArrayLike]]


class _Problem(NamedTuple):
    """A validated stack, ready for the unchecked core."""

    jacobians: list[FloatArray]  # J_i (m_i, n)
    tilde: list[FloatArray]  # J~_i = J_i C^{-T}
    velocities: list[FloatArray]  # v_i (m_i,)
    metric: Metric
    rule: DampingRule
    method: str
    rtol: float

    @property
    def n(self) -> int:
        return self.metric.n


def _prepare(
    stack: Stack,
    method: str,
    damping: DampingRule | str | None,
    weights: ArrayLike | Metric | None,
    rtol: float,
    n: int | None,
) -> _Problem:
    """Validate every argument once and return the problem in weighted coordinates."""
    if not isinstance(method, str) or method not in METHODS:
        raise ControlError(f"method: unknown method {method!r}; expected one of {METHODS}")
    rule = resolve_damping(damping)
    rtol = check_rtol(rtol)
    if isinstance(stack, (str, bytes)) or not isinstance(stack, Sequence):
        raise ControlError(
            f"stack: expected a sequence of (J, v) pairs, got {type(stack).__name__}"
        )
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise ControlError(f"n: expected a positive integer, got {n!r}")
    jacobians: list[FloatArray] = []
    velocities: list[FloatArray] = []
    for i, entry in enumerate(stack):
        if not isinstance(entry, (tuple, list)) or len(entry) != 2:
            raise ControlError(f"stack[{i}]: expected a pair (J, v), got {entry!r}")
        J = check_jacobian(entry[0], f"stack[{i}] J", n)
        if n is None:
            n = J.shape[1]
        v = as_vector(entry[1], f"stack[{i}] v")
        if v.shape[0] != J.shape[0]:
            raise ControlError(
                f"stack[{i}]: v has {v.shape[0]} entries but J has {J.shape[0]} rows "
                f"(expected v of shape ({J.shape[0]},), got {v.shape})"
            )
        jacobians.append(J)
        velocities.append(v)
    if n is None:
        raise ControlError("stack: empty task stack; pass n= to get a zero velocity of length n")
    if isinstance(weights, Metric):
        if weights.n != n:
            raise ControlError(f"weights: a metric of dimension {weights.n}, expected {n}")
        metric = weights
    else:
        metric = make_metric(weights, n)
    tilde = [metric.to_tilde_jacobian(J) for J in jacobians]
    return _Problem(jacobians, tilde, velocities, metric, rule, method, rtol)


def _increments_tilde(problem: _Problem) -> list[FloatArray]:
    """Return the per-task increments ``rho_i - rho_{i-1}`` in weighted coordinates."""
    n = problem.n
    rule, rtol = problem.rule, problem.rtol
    last = len(problem.tilde) - 1
    incs: list[FloatArray] = []
    if problem.method == "paper":
        Q = np.eye(n)
        for i, (Jt, v) in enumerate(zip(problem.tilde, problem.velocities, strict=True)):
            U, s, Vt = _svd(Jt)
            g = rule.inverse_gains(s)
            incs.append(Q @ (Vt.T @ (g * (U.T @ v))))  # Q_{i-1} J_i^+ v_i
            if i < last:  # Q_i = Q_{i-1} (I - J_i^+ J_i),  J~^+ J~ = V diag(g s) V^T
                Q = Q - ((Q @ Vt.T) * (g * s)) @ Vt
    elif problem.method == "augmented":
        N = np.eye(n)
        for i, (Jt, v) in enumerate(zip(problem.tilde, problem.velocities, strict=True)):
            U, s, Vt = _svd(Jt)
            g = rule.inverse_gains(s)
            incs.append(N @ (Vt.T @ (g * (U.T @ v))))  # N_{i-1} J_i^+ v_i
            if i < last:  # exact projector onto null([J~_1; ...; J~_i])
                N = _null_projector_core(np.vstack(problem.tilde[: i + 1]), rtol)
    else:  # classical
        Q = np.eye(n)
        rho = np.zeros(n)
        for i, (Jt, v) in enumerate(zip(problem.tilde, problem.velocities, strict=True)):
            U, s, Vt = _svd(Jt @ Q)  # Jhat_i = J_i Q_{i-1}
            g = rule.inverse_gains(s)
            inc = Q @ (Vt.T @ (g * (U.T @ (v - Jt @ rho))))
            incs.append(inc)
            rho = rho + inc
            if i < last:  # Q_i = Q_{i-1} (I - Jhat^# Jhat), Jhat^# Jhat = V_r V_r^T
                Vr = _row_basis(Vt, s, rtol)
                Q = Q - (Q @ Vr) @ Vr.T
    return incs


def _solve(problem: _Problem) -> tuple[FloatArray, list[FloatArray]]:
    """Return ``(zeta, increments)``; ``zeta`` is the in-order sum of the increments."""
    incs = [problem.metric.from_tilde(d) for d in _increments_tilde(problem)]
    zeta = np.zeros(problem.n)
    for d in incs:
        zeta = zeta + d
    return zeta, incs


def task_priority(
    stack: Stack,
    method: str = "paper",
    damping: DampingRule | str | None = None,
    weights: ArrayLike | Metric | None = None,
    *,
    rtol: float = DEFAULT_RTOL,
    n: int | None = None,
) -> FloatArray:
    """Return the system velocity ``zeta`` of a prioritised task stack.

    Args:
        stack: ``[(J_1, v_1), ..., (J_k, v_k)]``, highest priority first; ``J_i`` (m_i, n)
            (``m_i = 0`` allowed), ``v_i`` (m_i,) in task-velocity units.
        method: One of :data:`METHODS` (module docstring; ``docs/control.md``).
        damping: Damping rule (or its name) of every robust inverse; ``None`` =
            ``BellDamping()``.
        weights: ``W`` (n, n) SPD weighting of the system velocity, ``None`` = identity, or
            its factors from :func:`uvms.control.pinv.make_metric` (checked once, reused).
        rtol: Rank tolerance of the exact projectors (``"augmented"``, ``"classical"``).
        n: Dimension of ``zeta``; required only for an empty stack (which returns zeros),
            otherwise checked against the Jacobians' columns.

    Returns:
        ``zeta`` (n,).

    Raises:
        ControlError: Unknown method or damping name, inconsistent shapes, empty stack
            without ``n``, non-SPD ``weights``.
        InputError: Non-finite or non-numeric Jacobians or velocities.
    """
    return _solve(_prepare(stack, method, damping, weights, rtol, n))[0]


def task_priority_contributions(
    stack: Stack,
    method: str = "paper",
    damping: DampingRule | str | None = None,
    weights: ArrayLike | Metric | None = None,
    *,
    rtol: float = DEFAULT_RTOL,
    n: int | None = None,
) -> list[FloatArray]:
    """Return the per-task increments ``dzeta_i = rho_i - rho_{i-1}`` (each (n,)).

    Their in-order sum is exactly the ``zeta`` of :func:`task_priority` with the same
    arguments (same code path). Arguments and errors as in :func:`task_priority`.
    """
    return _solve(_prepare(stack, method, damping, weights, rtol, n))[1]
