"""A strict hierarchical least-squares QP with inequalities (DAQP's hierarchical mode).

Each level ``k`` is a set of rows ``lower_k <= J_k zeta <= upper_k`` (an equality row has
``lower = upper = v``). The hierarchy is solved level by level (Kanoun et al. 2011, Escande
et al. 2014), each level keeping the optimal slacks of the levels above::

    w_k* = argmin_{zeta, w} ||D_k w||^2
           s.t. lower_k <= J_k zeta - w <= upper_k
                lower_i + w_i*^- <= J_i zeta <= upper_i + w_i*^+   (i < k, slacks fixed)
                bounds_lower <= zeta <= bounds_upper                 (hard, never relaxed)

and the solution is the one of least ``||zeta||_W`` among the optimal points of all levels.
``D_k = diag(1 / ||J~_kj||)`` with ``J~ = J C^{-T}`` (``W = C C^T``): DAQP normalises every
row, so a level's cost is the sum of the squared ``W``-distances from ``zeta`` to its rows'
sets. This is the plain least squares of the pseudo-inverse schemes when the level can be
met (cost 0) or its rows have one norm; otherwise the rows are weighted by their norms.

DAQP (Arnström, Bemporad, Axehill 2022, MIT licence) solves the hierarchy with soft
constraints whose slack is penalised by ``1 / rho_soft`` against ``zeta^T W zeta``: each
level is a damped least squares with damping ``sqrt(rho_soft)``, so results carry an error of
order ``rho_soft`` (relative) against the exact hierarchy; ``regularization`` sets it.

The rows are DAQP's own form: :func:`solve_rows` takes them stacked (the hard bounds first,
then each level's rows, with break points) and runs DAQP with the retry. :func:`hqp_solve`
builds them from :class:`HqpLevel` objects; the compiled backend builds them in one kernel
(:mod:`uvms.backends.numba.hqp`) and calls :func:`solve_rows` with them: the QP is DAQP's C
code on both backends.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import daqp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uvms._validation import FloatArray, as_vector, frozen
from uvms.control.pinv import Metric, check_jacobian, make_metric
from uvms.errors import ControlError, InputError

__all__ = [
    "DEFAULT_REGULARIZATION",
    "HqpLevel",
    "HqpSolution",
    "hqp_solve",
    "hqp_solve_info",
    "solve_rows",
    "weight_matrix",
]

#: Default ``rho_soft`` of DAQP: the slack-versus-``||zeta||_W^2`` weight of every level.
#: Errors against the exact hierarchy scale with it (1e-8 gives ~1e-8 relative); much smaller
#: values make DAQP's hierarchical solve fail more often (measured: docs/control.md).
DEFAULT_REGULARIZATION = 1e-8
#: When DAQP fails (exit flag not 1 or 2, or a point outside the hard bounds), it is tried
#: once more with ``regularization * RETRY_FACTOR``.
RETRY_FACTOR = 100.0
#: A row whose weighted norm squared ``||J~_j||^2`` is below this is dropped: DAQP ignores such
#: rows (its ``zero_tol``) and would call the problem infeasible. Its violation is constant.
ZERO_ROW_TOL = 1e-11
#: DAQP's representation of an infinite bound.
DAQP_INF = 1e30
#: Hard bounds are checked after the solve to ``BOUND_TOL * max(1, |bound|)``.
BOUND_TOL = 1e-6

_EXIT_MEANING = {
    -1: "infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "non-convex",
    -6: "overdetermined initial active set",
    -7: "time limit",
    -8: "unsupported problem",
    3: "a level failed to solve (DAQP kept the previous level's point)",
}


def _bound_vector(value: ArrayLike | None, name: str, m: int, fill: float) -> FloatArray:
    """Return a bound vector of length ``m`` (``None``: all ``fill``); NaN rejected."""
    if value is None:
        return np.full(m, fill)
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a numeric vector, got {value!r}") from exc
    if arr.ndim == 0:
        arr = np.full(m, float(arr))
    if arr.shape != (m,):
        raise InputError(f"{name}: expected shape ({m},), got {arr.shape}")
    if np.any(np.isnan(arr)):
        raise InputError(f"{name}: contains NaN: {arr.tolist()}")
    return arr


@dataclass(frozen=True, eq=False)
class HqpLevel:
    """One priority level of :func:`hqp_solve`: rows ``lower <= J zeta <= upper``.

    A row with ``lower == upper`` is an equality (``J_j zeta = v_j``, least squares with a
    slack); ``-inf`` / ``+inf`` leave a side open. Velocity-level inequalities come from
    position bounds, e.g. ``sigma <= sigma_max`` as ``J zeta <= k (sigma_max - sigma)``.

    Attributes:
        J: (m, n) task Jacobian (columns in the order of ``zeta``), read-only copy.
        lower: (m,) lower bounds of ``J zeta`` (task-velocity units; ``-inf`` allowed).
        upper: (m,) upper bounds (``+inf`` allowed), ``lower <= upper``.
    """

    J: FloatArray
    lower: FloatArray
    upper: FloatArray
    m: int = field(init=False)
    n: int = field(init=False)

    def __post_init__(self) -> None:
        J = check_jacobian(self.J, "HqpLevel.J")
        m = J.shape[0]
        lo = _bound_vector(self.lower, "HqpLevel.lower", m, -np.inf)
        up = _bound_vector(self.upper, "HqpLevel.upper", m, np.inf)
        if np.any(lo == np.inf) or np.any(up == -np.inf) or np.any(lo > up):
            raise InputError(
                "HqpLevel: expected lower <= upper with lower < +inf and upper > -inf, got "
                f"lower={lo.tolist()}, upper={up.tolist()}"
            )
        object.__setattr__(self, "J", frozen(J))
        object.__setattr__(self, "lower", frozen(lo))
        object.__setattr__(self, "upper", frozen(up))
        object.__setattr__(self, "m", m)
        object.__setattr__(self, "n", J.shape[1])

    @classmethod
    def equality(cls, J: ArrayLike, v: ArrayLike) -> HqpLevel:
        """Return the level ``J zeta = v`` (least squares when it cannot be met)."""
        Jm = check_jacobian(J, "HqpLevel.J")
        vv = as_vector(v, "HqpLevel v", Jm.shape[0])
        return cls(Jm, vv, vv.copy())

    @classmethod
    def inequality(
        cls, J: ArrayLike, lower: ArrayLike | None = None, upper: ArrayLike | None = None
    ) -> HqpLevel:
        """Return the level ``lower <= J zeta <= upper`` (``None``: that side open)."""
        Jm = check_jacobian(J, "HqpLevel.J")
        m = Jm.shape[0]
        return cls(
            Jm,
            _bound_vector(lower, "HqpLevel.lower", m, -np.inf),
            _bound_vector(upper, "HqpLevel.upper", m, np.inf),
        )

    def violation(self, zeta: ArrayLike) -> FloatArray:
        """Return each row's violation ``max(0, lower - J zeta, J zeta - upper)`` (m,)."""
        y = self.J @ np.asarray(zeta, dtype=np.float64)
        return np.maximum(0.0, np.maximum(self.lower - y, y - self.upper))


@dataclass(frozen=True, eq=False)
class HqpSolution:
    """The result of :func:`hqp_solve_info`.

    Attributes:
        zeta: (n,) system velocity.
        violations: Per level, the (m_k,) row violations at ``zeta`` (task-velocity units).
        costs: Per level, ``sum_j (violation_j / ||J~_kj||)^2``, the cost DAQP minimises
            (dropped zero rows excluded).
        exitflag: DAQP's exit flag (1 optimal, 2 optimal with active slacks).
        iterations: DAQP's active-set iterations.
        regularization: The ``rho_soft`` of the successful solve (after a retry, larger).
    """

    zeta: FloatArray
    violations: tuple[FloatArray, ...]
    costs: FloatArray
    exitflag: int
    iterations: int
    regularization: float


def _check_levels(levels: Sequence[HqpLevel], n: int | None) -> tuple[list[HqpLevel], int]:
    if isinstance(levels, (str, bytes)) or not isinstance(levels, Sequence):
        raise ControlError(f"levels: expected a list of HqpLevel, got {type(levels).__name__}")
    out: list[HqpLevel] = []
    for k, lev in enumerate(levels):
        if not isinstance(lev, HqpLevel):
            raise ControlError(f"levels[{k}]: expected an HqpLevel, got {type(lev).__name__}")
        if n is None:
            n = lev.n
        elif lev.n != n:
            raise InputError(f"levels[{k}]: J has {lev.n} columns, expected {n}")
        out.append(lev)
    if n is None:
        raise ControlError("levels: no level and no n; pass n= for an empty hierarchy")
    return out, n


def _check_bounds(
    bounds: tuple[ArrayLike, ArrayLike] | None, n: int
) -> tuple[FloatArray, FloatArray] | None:
    if bounds is None:
        return None
    if not isinstance(bounds, (tuple, list)) or len(bounds) != 2:
        raise ControlError(f"bounds: expected a pair (lower (n,), upper (n,)), got {bounds!r}")
    lo = _bound_vector(bounds[0], "bounds lower", n, -np.inf)
    up = _bound_vector(bounds[1], "bounds upper", n, np.inf)
    if np.any(lo > up) or np.any(lo == np.inf) or np.any(up == -np.inf):
        raise InputError(
            f"bounds: expected lower <= upper (finite or open), got lower={lo.tolist()}, "
            f"upper={up.tolist()}"
        )
    return lo, up


def _failure(
    zeta: FloatArray, exitflag: int, box: tuple[FloatArray, FloatArray] | None
) -> str | None:
    """Return why a DAQP result is not usable (``None`` if it is)."""
    if exitflag not in (1, 2):
        return f"exit flag {exitflag} ({_EXIT_MEANING.get(exitflag, 'unknown')})"
    if not np.all(np.isfinite(zeta)):
        return "a non-finite solution"
    if box is not None:
        lo, up = box
        scale = np.maximum(
            np.abs(np.where(np.isfinite(lo), lo, 0.0)), np.abs(np.where(np.isfinite(up), up, 0.0))
        )
        tol = BOUND_TOL * np.maximum(1.0, scale)
        worst = float(np.max(np.maximum(lo - zeta, zeta - up) - tol))
        if worst > 0.0:
            return f"a solution outside the hard bounds (by {worst:.3g} beyond the tolerance)"
    return None


def _check_regularization(value: float) -> float:
    try:
        rho = float(value)
    except (TypeError, ValueError) as exc:
        raise ControlError(f"regularization: expected a number > 0, got {value!r}") from exc
    if not (math.isfinite(rho) and rho > 0.0):
        raise ControlError(f"regularization: expected a finite number > 0, got {value!r}")
    return rho


def weight_matrix(weights: ArrayLike | Metric | None, n: int) -> FloatArray:
    """The (n, n) cost matrix ``W`` DAQP gets (the identity for ``None``), as
    :func:`hqp_solve` forms it.

    Raises:
        ControlError: Bad weights (as :func:`uvms.control.pinv.make_metric`).
    """
    return _weights(weights, n)[0]


def _weights(weights: ArrayLike | Metric | None, n: int) -> tuple[FloatArray, Metric]:
    metric = weights if isinstance(weights, Metric) else make_metric(weights, n)
    if metric.n != n:
        raise ControlError(f"weights: a metric of dimension {metric.n}, expected {n}")
    if metric.c_t is None:
        return np.eye(n), metric
    return np.ascontiguousarray(metric.c_t.T @ metric.c_t), metric


def _run_daqp(
    H: FloatArray,
    A: FloatArray,
    bu: FloatArray,
    bl: FloatArray,
    sense: NDArray[np.intc],
    bp: NDArray[np.intc],
    rho: float,
    iter_limit: int,
) -> tuple[FloatArray, int, int]:
    x, _fval, exitflag, info = daqp.solve(
        H,
        np.zeros(H.shape[0]),
        A,
        bu,
        bl,
        sense,
        break_points=bp,
        rho_soft=rho,
        iter_limit=iter_limit,
    )
    return np.asarray(x, dtype=np.float64), int(exitflag), int(info["iterations"])


_NO_BREAKS = np.zeros(0, dtype=np.intc)


def solve_rows(
    H: FloatArray,
    A: FloatArray,
    bl: FloatArray,
    bu: FloatArray,
    breaks: NDArray[np.intc],
    box: tuple[FloatArray, FloatArray] | None,
    regularization: float = DEFAULT_REGULARIZATION,
    iter_limit: int = 10_000,
    *,
    sense: NDArray[np.intc] | None = None,
    where: str = "",
) -> tuple[FloatArray, int, int, float]:
    """Solve the hierarchy in DAQP's stacked form, with the retry of :func:`hqp_solve`.

    No argument checks (the callers built the rows).

    Args:
        H: (n, n) SPD cost matrix ``W`` (:func:`weight_matrix`).
        A: (m, n) C-contiguous general rows, the levels' rows stacked in priority order (rows
            of weighted norm squared at most :data:`ZERO_ROW_TOL` left out).
        bl, bu: (ms + m,) lower and upper bounds, the ``ms`` simple bounds of ``zeta`` (the
            hard box, ``ms = n``; ``ms = 0`` without one) first, then the rows' bounds, each
            within ``+-DAQP_INF``.
        breaks: int32 ``[ms, end of level 1, ...]`` (each a row count of ``bl``, levels
            without rows left out).
        box: The hard bounds ``(lower (n,), upper (n,))`` or ``None`` (then ``ms = 0``).
        regularization: DAQP's ``rho_soft`` of the first try.
        iter_limit: DAQP's iteration limit.
        sense: int32 (ms + m,) zeros (DAQP's constraint types; a reused array saves an
            allocation), or ``None``.
        where: Text added to the failure message (the problem's size).

    Returns:
        ``(zeta (n,), exitflag, iterations, regularization)``: inside ``box`` exactly.

    Raises:
        ControlError: DAQP fails twice (:func:`hqp_solve`).
    """
    n = H.shape[0]
    total = bu.shape[0]
    if total == 0:  # nothing at all: the least-norm velocity
        return np.zeros(n), 1, 0, regularization
    if sense is None:
        sense = np.zeros(total, dtype=np.intc)
    bp = breaks if breaks.shape[0] > 1 else _NO_BREAKS
    rho = regularization
    attempts: list[str] = []
    for attempt in range(2):  # the second with RETRY_FACTOR times the regularisation
        zeta, exitflag, iterations = _run_daqp(H, A, bu, bl, sense, bp, rho, iter_limit)
        problem = _failure(zeta, exitflag, box)
        if problem is None:
            break
        attempts.append(f"{problem} at regularization {rho:.3g}")
        if attempt == 0:
            rho = rho * RETRY_FACTOR
    else:
        raise ControlError("hqp: DAQP failed: " + "; then ".join(attempts) + where)
    if box is not None:
        zeta = np.minimum(np.maximum(zeta, box[0]), box[1])  # remove the solver's tolerance
    return zeta, exitflag, iterations, rho


def hqp_solve_info(
    levels: Sequence[HqpLevel],
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
    weights: ArrayLike | Metric | None = None,
    *,
    n: int | None = None,
    regularization: float = DEFAULT_REGULARIZATION,
    iter_limit: int = 10_000,
) -> HqpSolution:
    """Solve the strict hierarchy and return ``zeta`` with each level's violations.

    Arguments and errors as :func:`hqp_solve`.
    """
    levs, n = _check_levels(levels, n)
    box = _check_bounds(bounds, n)
    H, metric = _weights(weights, n)
    rho = _check_regularization(regularization)
    if isinstance(iter_limit, bool) or not isinstance(iter_limit, int) or iter_limit < 1:
        raise ControlError(f"iter_limit: expected a positive integer, got {iter_limit!r}")

    # Rows of the hierarchy (zero rows dropped), with their weighted norms.
    sizes = [lev.m for lev in levs]
    offs = np.concatenate(([0], np.cumsum(sizes))).astype(int)
    J_all = np.vstack([lev.J for lev in levs] + [np.zeros((0, n))])
    lo_all = np.concatenate([lev.lower for lev in levs] + [np.zeros(0)])
    up_all = np.concatenate([lev.upper for lev in levs] + [np.zeros(0)])
    norm_all = np.sqrt(np.einsum("ij,ij->i", *(2 * [metric.to_tilde_jacobian(J_all)])))
    keep_all = norm_all * norm_all > ZERO_ROW_TOL
    ms = 0 if box is None else n
    breaks = [ms]
    for k in range(len(levs)):
        count = int(np.count_nonzero(keep_all[offs[k] : offs[k + 1]]))
        if count:
            breaks.append(breaks[-1] + count)
    A = np.ascontiguousarray(J_all[keep_all])
    bl = np.maximum(lo_all[keep_all], -DAQP_INF)
    bu = np.minimum(up_all[keep_all], DAQP_INF)
    if box is not None:
        bl = np.concatenate([np.maximum(box[0], -DAQP_INF), bl])
        bu = np.concatenate([np.minimum(box[1], DAQP_INF), bu])

    zeta, exitflag, iterations, rho = solve_rows(
        H,
        A,
        bl,
        bu,
        np.array(breaks, dtype=np.intc),
        box,
        rho,
        iter_limit,
        where=f" ({len(levs)} levels, {A.shape[0]} rows, n = {n})",
    )
    y = J_all @ zeta
    viol_all = np.maximum(0.0, np.maximum(lo_all - y, y - up_all))
    scaled = np.where(keep_all, viol_all / np.where(keep_all, norm_all, 1.0), 0.0) ** 2
    costs = np.add.reduceat(scaled, offs[:-1]) if len(levs) else np.zeros(0)
    costs[np.asarray(sizes) == 0] = 0.0  # reduceat gives the next entry for an empty level
    violations = tuple(viol_all[offs[k] : offs[k + 1]].copy() for k in range(len(levs)))
    return HqpSolution(
        zeta=frozen(zeta),
        violations=tuple(frozen(v) for v in violations),
        costs=frozen(costs),
        exitflag=exitflag,
        iterations=iterations,
        regularization=rho,
    )


def hqp_solve(
    levels: Sequence[HqpLevel],
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
    weights: ArrayLike | Metric | None = None,
    *,
    n: int | None = None,
    regularization: float = DEFAULT_REGULARIZATION,
    iter_limit: int = 10_000,
) -> FloatArray:
    """Return ``zeta`` (n,) of the strict hierarchical QP (module docstring).

    Args:
        levels: Priority levels, highest first (:class:`HqpLevel`; equality rows
            ``J zeta = v``, inequality rows ``lower <= J zeta <= upper``, task-velocity units).
        bounds: Hard bounds ``(lower (n,), upper (n,))`` of ``zeta`` (m/s, rad/s; e.g. the
            vehicle and joint velocity limits ``(-L, L)``), never relaxed; ``None`` for none.
        weights: ``W`` (n, n) SPD (the least-norm metric and the row normalisation), a
            :class:`~uvms.control.pinv.Metric`, or ``None`` for the identity.
        n: Dimension of ``zeta``; required only without levels.
        regularization: DAQP's ``rho_soft`` (> 0), see :data:`DEFAULT_REGULARIZATION`.
        iter_limit: DAQP's iteration limit.

    Returns:
        ``zeta`` (n,), inside ``bounds`` exactly.

    Raises:
        ControlError: DAQP fails twice (an exit flag other than 1 or 2, or a point outside
            the hard bounds; the second try at ``RETRY_FACTOR`` times the regularisation);
            bad options.
        InputError: Mis-shaped or non-finite Jacobians, NaN bounds, ``lower > upper``.
    """
    return hqp_solve_info(
        levels, bounds, weights, n=n, regularization=regularization, iter_limit=iter_limit
    ).zeta
