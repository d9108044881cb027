"""Diagnostics of a task-priority solution: singularities and task interference.

For every task ``i`` of a stack this reports the rank and the smallest singular value of
``J~_i = J_i C^{-T}`` and of the projected Jacobian ``J~_i N~_{i-1}`` (``N_{i-1}`` the exact
null-space projector of the stacked higher-priority tasks ``J_1 .. J_{i-1}``), so that

* a *kinematic* singularity (``J_i`` itself loses row rank) is told from
* an *algorithmic* one (``J_i`` has full row rank but ``J_i N_{i-1}`` does not: the task
  conflicts with higher ones),

and the interference matrix ``I[j, i] = ||J_j dzeta_i||``: how much task ``i``'s increment
moves task ``j``'s velocity. For ``j < i`` it measures how a lower task disturbs a higher one
(zero for the ``"augmented"`` and ``"classical"`` schemes, generally not for ``"paper"`` with
three or more tasks, erratum 8); the paper's discussion point 3, "the more tasks, the more
they interfere", is the growth of the upper triangle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uvms._validation import FloatArray, frozen
from uvms.control.damping import DEFAULT_RTOL, DampingRule, rank_threshold
from uvms.control.pinv import _null_projector_core, _svd
from uvms.control.priority import Stack, _prepare, _solve
from uvms.errors import ControlError

__all__ = ["PriorityDiagnostics", "TaskDiagnostics", "priority_diagnostics"]


def _rank_and_min(A: FloatArray, rtol: float) -> tuple[int, float]:
    """Return ``(rank, s_min)``: ``s_min`` is the smallest of the m row singular values.

    The singular values are padded with zeros up to ``m`` rows, so ``s_min`` is 0 unless the
    matrix has full row rank (also when ``m > n``); ``s_min`` is ``inf`` for ``m = 0``.
    """
    m = A.shape[0]
    if m == 0:
        return 0, float("inf")
    _, s, _ = _svd(A)
    rank = int(np.count_nonzero(s > rank_threshold(s, rtol)))
    smin = float(s[-1]) if s.shape[0] == m else 0.0
    return rank, smin


@dataclass(frozen=True)
class TaskDiagnostics:
    """Per-task figures of a priority solution.

    Attributes:
        index: Position in the stack (0 = highest priority).
        rows: ``m_i``, number of task rows.
        rank: Rank of ``J~_i`` (tolerance ``rtol * max(1, s_max)``).
        sigma_min: Smallest of the ``m_i`` singular values of ``J~_i`` (0 if ``m_i > n``).
        projected_rank: Rank of ``J~_i N~_{i-1}``.
        projected_sigma_min: Smallest of its ``m_i`` singular values.
        error: ``||J_i zeta - v_i||_2`` (task-velocity units).
        contribution: ``||dzeta_i||_2``, the norm of this task's increment.
    """

    index: int
    rows: int
    rank: int
    sigma_min: float
    projected_rank: int
    projected_sigma_min: float
    error: float
    contribution: float

    @property
    def kinematic_singular(self) -> bool:
        """``True`` if ``J_i`` has lost row rank."""
        return self.rank < self.rows

    @property
    def algorithmic_singular(self) -> bool:
        """``True`` if ``J_i`` has full row rank but ``J_i N_{i-1}`` has not."""
        return self.rank == self.rows and self.projected_rank < self.rows


@dataclass(frozen=True, eq=False)
class PriorityDiagnostics:
    """Diagnostics of one :func:`~uvms.control.priority.task_priority` solution.

    Attributes:
        method: The priority scheme used.
        damping: Name of the damping rule used.
        tasks: One :class:`TaskDiagnostics` per task, in priority order.
        interference: ``I`` (k, k), ``I[j, i] = ||J_j dzeta_i||_2`` (read-only).
        zeta: The solution (n,) (read-only).
        zeta_norm: ``||zeta||_2``.
    """

    method: str
    damping: str
    tasks: tuple[TaskDiagnostics, ...]
    interference: FloatArray
    zeta: FloatArray
    zeta_norm: float

    def interference_on_higher(self) -> FloatArray:
        """Return, per task ``j``, ``sum_{i > j} I[j, i]``: how much lower tasks move it."""
        return np.triu(self.interference, k=1).sum(axis=1)

    def max_upper_interference(self) -> float:
        """Return ``max_{j < i} I[j, i]`` (0 for fewer than two tasks)."""
        up = np.triu(self.interference, k=1)
        return float(up.max()) if up.size else 0.0

    def format_table(self, names: Sequence[str] | None = None) -> str:
        """Return a readable text table of the diagnostics.

        Args:
            names: One label per task (default ``task1``, ``task2``, ...).

        Raises:
            ControlError: If ``names`` does not have one entry per task.
        """
        k = len(self.tasks)
        if names is None:
            labels = [f"task{i + 1}" for i in range(k)]
        else:
            labels = [str(x) for x in names]
            if len(labels) != k:
                raise ControlError(f"names: expected {k} names, got {len(labels)}")
        w = max([4, *(len(x) for x in labels)])
        lines = [
            f"method={self.method}  damping={self.damping}  |zeta|={self.zeta_norm:.6g}",
            f"{'task':<{w}}  rows  rank  sigma_min  proj_rank  proj_sigma_min"
            "  |dzeta_i|  |J_i zeta - v_i|  singular",
        ]
        for t, label in zip(self.tasks, labels, strict=True):
            flag = "kinematic" if t.kinematic_singular else ""
            flag = "algorithmic" if t.algorithmic_singular else flag
            lines.append(
                f"{label:<{w}}  {t.rows:>4}  {t.rank:>4}  {t.sigma_min:>9.3e}  "
                f"{t.projected_rank:>9}  {t.projected_sigma_min:>14.3e}  "
                f"{t.contribution:>9.3e}  {t.error:>16.3e}  {flag or '-'}"
            )
        lines.append("interference I[j, i] = |J_j dzeta_i| (row j moved by column i):")
        lines.append(" " * w + "".join(f"  {x:>10}" for x in labels))
        for j, label in enumerate(labels):
            row = "".join(f"  {self.interference[j, i]:>10.3e}" for i in range(k))
            lines.append(f"{label:<{w}}{row}")
        lines.append(
            "lower-on-higher interference, sum_{i>j} I[j,i]: "
            + ", ".join(
                f"{label}={x:.3e}"
                for label, x in zip(labels, self.interference_on_higher(), strict=True)
            )
        )
        return "\n".join(lines)


def priority_diagnostics(
    stack: Stack,
    method: str = "paper",
    damping: DampingRule | str | None = None,
    weights: ArrayLike | None = None,
    *,
    rtol: float = DEFAULT_RTOL,
) -> PriorityDiagnostics:
    """Solve a stack and return its :class:`PriorityDiagnostics`.

    Singular values are those of the weighted Jacobians ``J~ = J C^{-T}`` (what the damping
    rules see; equal to those of ``J`` when ``weights`` is ``None``). The projected Jacobian of
    task ``i`` always uses the exact projector of the stacked higher tasks, whatever
    ``method``, so that it characterises the stack, not the scheme.

    Args:
        stack: ``[(J_i, v_i), ...]``, highest priority first (non-empty).
        method: One of :data:`~uvms.control.priority.METHODS`.
        damping: Damping rule or name (``None`` = ``BellDamping()``).
        weights: ``W`` (n, n) SPD, or ``None``.
        rtol: Rank tolerance for ranks and projectors.

    Raises:
        ControlError, InputError: As :func:`~uvms.control.priority.task_priority`.
    """
    problem = _prepare(stack, method, damping, weights, rtol, None)
    zeta, incs = _solve(problem)
    k = len(incs)
    interference = np.zeros((k, k))
    for j, J in enumerate(problem.jacobians):
        for i, d in enumerate(incs):
            interference[j, i] = float(np.linalg.norm(J @ d))
    tasks = []
    N = np.eye(problem.n)
    for i, (J, Jt, v) in enumerate(
        zip(problem.jacobians, problem.tilde, problem.velocities, strict=True)
    ):
        if i > 0:
            N = _null_projector_core(np.vstack(problem.tilde[:i]), problem.rtol)
        rank, smin = _rank_and_min(Jt, problem.rtol)
        prank, psmin = _rank_and_min(Jt @ N, problem.rtol)
        tasks.append(
            TaskDiagnostics(
                index=i,
                rows=J.shape[0],
                rank=rank,
                sigma_min=smin,
                projected_rank=prank,
                projected_sigma_min=psmin,
                error=float(np.linalg.norm(J @ zeta - v)),
                contribution=float(np.linalg.norm(incs[i])),
            )
        )
    return PriorityDiagnostics(
        method=problem.method,
        damping=problem.rule.name,
        tasks=tuple(tasks),
        interference=frozen(interference),
        zeta=frozen(zeta.copy()),
        zeta_norm=float(np.linalg.norm(zeta)),
    )
