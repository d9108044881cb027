"""An a-priori bound on ``||zeta||`` implied by a damping rule, for each priority scheme.

Work in the weighted coordinates ``zeta~ = C^T zeta`` (``W = C C^T``), where every inverse is
``J~^+ = V diag(g) U^T`` with ``g = rule.inverse_gains(s)``, so ``||J~^+||_2 <= b`` with
``b = rule.bound()`` (``sup_s g(s)``). Then, task by task (``v_i`` the commanded task
velocity):

* ``"paper"``: ``zeta~ = sum_i Q_{i-1} J~_i^+ v_i`` with ``Q_i = Q_{i-1} (I - J~_i^+ J~_i)``.
  ``J~^+ J~ = V diag(g s) V^T`` and ``0 <= g s = s^2 / (s^2 + lambda^2) <= 1``, so each factor
  has norm ``<= 1`` and ``||Q_i|| <= 1``: ``||zeta~|| <= sum_i b ||v_i||``.
* ``"augmented"``: the projectors are exact orthogonal projectors (norm ``<= 1``): the same
  bound.
* ``"classical"``: ``dzeta~_i = Q_{i-1} Jhat_i^+ (v_i - J~_i rho_{i-1})`` with ``Q_{i-1}`` an
  orthogonal projector, ``||Jhat_i^+|| <= b``, so with ``r_0 = 0``
  ``r_i = r_{i-1} + b (||v_i|| + ||J~_i||_2 r_{i-1})`` bounds ``||rho~_i||``.

Finally ``||zeta|| <= ||C^{-T}||_2 ||zeta~||``. For :class:`~uvms.control.NakamuraDamping`,
whose ``bound()`` is infinite, the conditional :meth:`~uvms.control.NakamuraDamping.bound_for`
with ``s_max = ||J~_i||_2`` is used (a state-dependent but finite bound; the singular values
of ``Jhat_i = J~_i Q`` are below ``||J~_i||_2`` too). :class:`~uvms.control.NoDamping` has no
bound (``inf``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from uvms._validation import FloatArray
from uvms.control.damping import DampingRule, NakamuraDamping, resolve_damping
from uvms.control.pinv import make_metric

__all__ = ["zeta_bound"]


def zeta_bound(
    stack: Sequence[tuple[FloatArray, FloatArray]],
    method: str,
    damping: DampingRule | str | None,
    weights: ArrayLike | None = None,
) -> float:
    """Return the bound on ``||zeta||_2`` that the damping rule guarantees for this stack.

    Args:
        stack: ``[(J_i, v_i)]``, highest priority first (as given to ``task_priority``).
        method: ``"paper"``, ``"augmented"`` or ``"classical"``.
        damping: The damping rule (or its name).
        weights: ``W`` (n, n) SPD, or ``None``.

    Returns:
        The bound, in the units of ``zeta`` (``inf`` for an undamped rule).
    """
    rule = resolve_damping(damping)
    if not stack:
        return 0.0
    n = int(np.shape(stack[0][0])[1])
    metric = make_metric(weights, n)
    scale = 1.0 if metric.cinv_t is None else float(np.linalg.norm(metric.cinv_t, 2))
    total = 0.0
    for J, v in stack:
        Jt = metric.to_tilde_jacobian(np.asarray(J, dtype=float))
        s_max = float(np.linalg.norm(Jt, 2)) if Jt.size else 0.0
        if isinstance(rule, NakamuraDamping):
            k = min(Jt.shape)
            b = rule.bound_for(s_max, k) if k >= 1 else 0.0
        else:
            b = rule.bound()
        vn = float(np.linalg.norm(v))
        if math.isinf(b):
            return math.inf
        if method == "classical":
            total = total + b * (vn + s_max * total)
        else:
            total = total + b * vn
    return scale * total
