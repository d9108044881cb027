"""Damping rules for the (weighted) robust pseudo-inverse of eq. (19).

Every rule acts on the singular values ``s_i`` of the *weighted* Jacobian
``J~ = J C^{-T}`` (``W = C C^T`` its Cholesky factorisation, ``C`` lower triangular) and maps
them to *inverse gains* ``g_i``, so that the pseudo-inverse is::

    J^+ = C^{-T} V diag(g) U^T,        J~ = U diag(s) V^T (thin SVD),

with, for the damped rules, ``g_i = s_i / (s_i^2 + lambda_i^2)``. This is exactly
``J^+ = W^-1 J^T (J W^-1 J^T + P)^-1`` with ``P = U diag(lambda_i^2) U^T`` (eq. 19), because
``J W^-1 J^T = J~ J~^T = U diag(s_i^2) U^T``. The paper parameterises ``P`` by the singular
values ``s_i^2`` of ``J W^-1 J^T``; the rules here are written in terms of ``s_i`` (same
information, the square root).

Units: ``s_i`` has the units of the Jacobian (task velocity per unit of system velocity, e.g.
metres per radian or dimensionless for a body-velocity row); ``epsilon``, ``lambda`` and
``lambda_max`` carry the same units; ``g_i`` and :meth:`DampingRule.bound` carry the inverse
units. ``NakamuraDamping.w0`` is a manipulability, the product of the singular values, so its
units are the product of the row units.

Defaults: the Jacobians of the UVMS tasks have singular values of order 0.1 .. 3, so the
damping zone is placed an order of magnitude below: ``epsilon = 0.05`` and
``lambda_max = 0.05``. With these the bell rule's bound is ``~1.066 / epsilon ~ 21.3``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from uvms._validation import FloatArray
from uvms.errors import ControlError

__all__ = [
    "DAMPING_NAMES",
    "DEFAULT_EPSILON",
    "DEFAULT_LAMBDA_MAX",
    "DEFAULT_RTOL",
    "BellDamping",
    "ChiaveriniDamping",
    "ConstantDamping",
    "DampingRule",
    "NakamuraDamping",
    "NoDamping",
    "rank_threshold",
    "resolve_damping",
]

#: Default singular-value threshold of the variable damping rules (units of the Jacobian).
DEFAULT_EPSILON = 0.05
#: Default maximum damping factor of the variable damping rules (units of the Jacobian).
DEFAULT_LAMBDA_MAX = 0.05
#: Default rank tolerance: ``s`` counts as zero when ``s <= rtol * max(1, s_max)``.
DEFAULT_RTOL = 1e-10


def rank_threshold(s: FloatArray, rtol: float) -> float:
    """Return the threshold below which a singular value is treated as zero.

    The threshold is ``rtol * max(1, s_max)``: relative to the largest singular value for
    large Jacobians, with an absolute floor ``rtol`` (in the Jacobian's units) so that a
    matrix made only of round-off (e.g. a projected Jacobian ``J_i N`` at an exact
    algorithmic singularity, entries ~1e-16) has rank 0 instead of full rank.

    Args:
        s: Singular values (any order, non-negative).
        rtol: Rank tolerance (dimensionless when the Jacobian is O(1)).

    Returns:
        The threshold ``rtol * max(1, max(s))`` (``rtol`` for an empty ``s``).
    """
    smax = float(np.max(s)) if s.size else 0.0
    return rtol * max(1.0, smax)


def _check_positive(cls: str, field: str, value: float) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ControlError(f"{cls}.{field}: expected a finite number > 0, got {value!r}") from exc
    if not math.isfinite(x) or x <= 0.0:
        hint = " (use NoDamping() for no damping)" if field.startswith("lam") else ""
        raise ControlError(f"{cls}.{field}: expected a finite number > 0, got {value!r}{hint}")
    return x


def _damped_gains(s: FloatArray, lam2: FloatArray | float) -> FloatArray:
    """Return ``s / (s^2 + lam2)``: exactly ``1/s`` where ``lam2 = 0``, and 0 where ``s = 0``."""
    out = np.zeros_like(s)
    if isinstance(lam2, float):
        if lam2 > 0.0:
            return s / (s * s + lam2)
        np.divide(1.0, s, out=out, where=s > 0.0)
        return out
    undamped = lam2 == 0.0
    num = np.where(undamped, 1.0, s)
    den = np.where(undamped, s, s * s + lam2)
    np.divide(num, den, out=out, where=den > 0.0)
    return out


class DampingRule(ABC):
    """A map from the singular values of ``J~ = J C^{-T}`` to inverse gains.

    Subclasses are frozen dataclasses whose parameters are checked on construction.

    Attributes:
        name: Short name, accepted by :func:`resolve_damping`.
    """

    name: ClassVar[str]

    @abstractmethod
    def inverse_gains(self, s: FloatArray) -> FloatArray:
        """Return the inverse gains ``g_i`` for the singular values ``s_i``.

        Args:
            s: 1-D array of non-negative, finite singular values (as returned by an SVD; not
                re-checked, this runs in the control loop).

        Returns:
            Array of the same shape, ``g_i >= 0``, such that ``J~^+ = V diag(g) U^T``.
        """

    @abstractmethod
    def bound(self) -> float:
        """Return ``sup_{s >= 0} g(s)``, an upper bound on ``||J~^+||_2`` (may be ``inf``)."""


@dataclass(frozen=True)
class NoDamping(DampingRule):
    """The exact (Moore-Penrose) pseudo-inverse with a rank tolerance.

    ``g_i = 1 / s_i`` if ``s_i > rtol * max(1, s_max)`` else ``0`` (see
    :func:`rank_threshold`). Bound: ``inf`` (``1 / s_i`` grows without limit as ``s_i``
    approaches the tolerance).

    Attributes:
        rtol: Rank tolerance, ``0 < rtol < 1``.
    """

    rtol: float = DEFAULT_RTOL
    name: ClassVar[str] = "none"

    def __post_init__(self) -> None:
        x = _check_positive("NoDamping", "rtol", self.rtol)
        if x >= 1.0:
            raise ControlError(f"NoDamping.rtol: expected a value in (0, 1), got {self.rtol!r}")
        object.__setattr__(self, "rtol", x)

    def inverse_gains(self, s: FloatArray) -> FloatArray:
        """Return ``1/s_i`` above the rank threshold, ``0`` below it."""
        keep = s > rank_threshold(s, self.rtol)
        out = np.zeros_like(s)
        np.divide(1.0, s, out=out, where=keep)
        return out

    def bound(self) -> float:
        """Return ``inf``: the exact inverse is unbounded near a singularity."""
        return math.inf


@dataclass(frozen=True)
class ConstantDamping(DampingRule):
    """Damped least squares with a constant factor: ``g_i = s_i / (s_i^2 + lam^2)``.

    Always active, so it biases the solution even far from singularities (relative error
    ``lam^2 / s^2`` on each direction). Bound: ``max_s s / (s^2 + lam^2) = 1 / (2 lam)``,
    attained at ``s = lam``.

    Attributes:
        lam: Damping factor ``lambda > 0`` (units of the Jacobian).
    """

    lam: float = DEFAULT_LAMBDA_MAX
    name: ClassVar[str] = "constant"

    def __post_init__(self) -> None:
        object.__setattr__(self, "lam", _check_positive("ConstantDamping", "lam", self.lam))

    def inverse_gains(self, s: FloatArray) -> FloatArray:
        """Return ``s / (s^2 + lam^2)``."""
        return _damped_gains(s, self.lam * self.lam)

    def bound(self) -> float:
        """Return ``1 / (2 lam)``."""
        return 1.0 / (2.0 * self.lam)


@dataclass(frozen=True)
class BellDamping(DampingRule):
    """Per-singular-value, finitely supported bell damping (the reading of eq. 19, erratum 7).

    ``lambda_i^2 = lambda_max^2 (1 - (s_i/epsilon)^2)^2`` for ``s_i < epsilon``, else ``0``;
    ``g_i = s_i / (s_i^2 + lambda_i^2)``. ``lambda^2`` is C^1 in ``s`` (value and slope vanish
    at ``epsilon``), has its maximum ``lambda_max^2`` at ``s = 0`` and support ``[0, epsilon)``.
    When every ``s_i >= epsilon`` the result is the exact pseudo-inverse.

    Bound (analytic). With ``u = (s/epsilon)^2`` the stationarity condition of
    ``g(s) = s / (s^2 + lambda_max^2 (1-u)^2)`` on ``[0, epsilon]`` reduces to the quadratic
    ``3 lambda_max^2 u^2 - (2 lambda_max^2 - epsilon^2) u - lambda_max^2 = 0``, which has
    exactly one root ``u*`` in ``(0, 1)`` (the polynomial is ``-lambda_max^2 < 0`` at ``u = 0``
    and ``epsilon^2 > 0`` at ``u = 1``); ``g`` increases before it and decreases after it, so
    ``sup_{[0, epsilon]} g = g(epsilon sqrt(u*))``. On ``[epsilon, inf)``, ``g = 1/s <=
    1/epsilon = g(epsilon)``, which is below the interior maximum. Hence
    ``bound() = g(epsilon sqrt(u*))``; for ``lambda_max = epsilon`` it is ``~1.066 / epsilon``.

    Attributes:
        epsilon: Threshold below which a singular value is damped (> 0).
        lambda_max: Damping factor at ``s = 0`` (> 0).
    """

    epsilon: float = DEFAULT_EPSILON
    lambda_max: float = DEFAULT_LAMBDA_MAX
    name: ClassVar[str] = "bell"

    def __post_init__(self) -> None:
        object.__setattr__(self, "epsilon", _check_positive("BellDamping", "epsilon", self.epsilon))
        object.__setattr__(
            self, "lambda_max", _check_positive("BellDamping", "lambda_max", self.lambda_max)
        )

    def damping_squared(self, s: FloatArray) -> FloatArray:
        """Return ``lambda_i^2 = lambda_max^2 (1 - (s_i/epsilon)^2)^2`` on ``s_i < epsilon``."""
        u = (s / self.epsilon) ** 2
        return self.lambda_max**2 * np.square(np.maximum(1.0 - u, 0.0))

    def inverse_gains(self, s: FloatArray) -> FloatArray:
        """Return ``s_i / (s_i^2 + lambda_i^2)`` (exactly ``1/s_i`` for ``s_i >= epsilon``)."""
        return _damped_gains(s, self.damping_squared(s))

    def bound(self) -> float:
        """Return the analytic ``sup_{s >= 0} g(s)`` (see the class docstring)."""
        lam2 = self.lambda_max**2
        eps2 = self.epsilon**2
        b = 2.0 * lam2 - eps2
        u = (b + math.sqrt(b * b + 12.0 * lam2 * lam2)) / (6.0 * lam2)
        s = self.epsilon * math.sqrt(u)
        return s / (s * s + lam2 * (1.0 - u) ** 2)


@dataclass(frozen=True)
class NakamuraDamping(DampingRule):
    """Nakamura-Hanafusa (1986) uniform damping driven by the manipulability.

    ``w = prod_i s_i`` (product of the ``min(m, n)`` singular values; ``sqrt(det(J~ J~^T))``
    when ``m <= n``), ``lambda^2 = lambda0^2 (1 - w/w0)^2`` if ``w < w0`` else ``0``, the same
    for every direction: ``g_i = s_i / (s_i^2 + lambda^2)``.

    What it does not promise: ``w`` can exceed ``w0`` while one singular value is tiny (the
    others large), and then ``lambda = 0`` and ``g = 1/s_min`` is unbounded. So
    :meth:`bound` is ``inf``. A conditional bound holds when the singular values are bounded
    above, see :meth:`bound_for`.

    Attributes:
        w0: Manipulability threshold (> 0; units: product of the row units).
        lambda0: Damping factor at ``w = 0`` (> 0).
    """

    w0: float = 0.01
    lambda0: float = DEFAULT_LAMBDA_MAX
    name: ClassVar[str] = "nakamura"

    def __post_init__(self) -> None:
        object.__setattr__(self, "w0", _check_positive("NakamuraDamping", "w0", self.w0))
        object.__setattr__(
            self, "lambda0", _check_positive("NakamuraDamping", "lambda0", self.lambda0)
        )

    def damping_squared(self, s: FloatArray) -> float:
        """Return the uniform ``lambda^2`` for the singular values ``s``."""
        if s.size == 0:
            return 0.0
        w = float(np.prod(s))
        if w >= self.w0:
            return 0.0
        return self.lambda0**2 * (1.0 - w / self.w0) ** 2

    def inverse_gains(self, s: FloatArray) -> FloatArray:
        """Return ``s_i / (s_i^2 + lambda^2)`` with the uniform ``lambda`` of the rule."""
        return _damped_gains(s, self.damping_squared(s))

    def bound(self) -> float:
        """Return ``inf`` (no bound holds over all singular values, see the class docstring)."""
        return math.inf

    def bound_for(self, s_max: float, k: int) -> float:
        """Return a bound on ``g_i`` valid when ``k`` singular values all lie in ``[0, s_max]``.

        Derivation: if ``w >= w0`` then ``s_i >= w / s_max^(k-1) >= w0 / s_max^(k-1)`` and
        ``g_i = 1/s_i <= s_max^(k-1) / w0``. If ``w < w0``, ``g_i <= min(1/(2 lambda),
        1/s_i)`` with ``lambda = lambda0 (1 - w/w0)`` and ``s_i >= w / s_max^(k-1)``: for
        ``w <= w0/2`` the first term is ``<= 1/lambda0``, for ``w > w0/2`` the second is
        ``< 2 s_max^(k-1) / w0``. So ``g_i <= max(1/lambda0, 2 s_max^(k-1) / w0)``.

        Args:
            s_max: Upper bound on every singular value (>= 0).
            k: Number of singular values (>= 1).

        Returns:
            ``max(1/lambda0, 2 s_max^(k-1) / w0)``.
        """
        if k < 1 or not s_max >= 0.0:
            raise ControlError(f"bound_for: expected s_max >= 0 and k >= 1, got {s_max!r}, {k!r}")
        return max(1.0 / self.lambda0, 2.0 * s_max ** (k - 1) / self.w0)


@dataclass(frozen=True)
class ChiaveriniDamping(DampingRule):
    """Chiaverini (1997) variable damping driven by the smallest singular value.

    ``lambda^2 = lambda_max^2 (1 - (s_min/epsilon)^2)`` if ``s_min < epsilon`` else ``0``,
    uniform over directions, ``g_i = s_i / (s_i^2 + lambda^2)``. Continuous but not C^1 at
    ``s_min = epsilon``; exact when ``s_min >= epsilon``.

    Bound (analytic). Write ``t = s_min``, ``lambda(t)`` as above and
    ``t* = lambda_max epsilon / sqrt(epsilon^2 + lambda_max^2)`` (where ``lambda(t*) = t*``).
    For ``t <= t*`` the largest gain over ``s >= t`` is ``1/(2 lambda(t)) <= 1/(2 t*)``. For
    ``t in [t*, epsilon)`` it is at ``s = t``: ``f(t) = t / (a + b t^2)`` with
    ``a = lambda_max^2``, ``b = 1 - lambda_max^2/epsilon^2``, whose only interior maximiser is
    ``sqrt(a/b)`` (when ``b > 0``) with value ``1/(2 sqrt(a b))``; ``f(epsilon) = 1/epsilon``.
    For ``t >= epsilon``, ``g <= 1/epsilon``. ``bound()`` is the largest of these candidates.

    Attributes:
        epsilon: Threshold on the smallest singular value (> 0).
        lambda_max: Damping factor at ``s_min = 0`` (> 0).
    """

    epsilon: float = DEFAULT_EPSILON
    lambda_max: float = DEFAULT_LAMBDA_MAX
    name: ClassVar[str] = "chiaverini"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "epsilon", _check_positive("ChiaveriniDamping", "epsilon", self.epsilon)
        )
        object.__setattr__(
            self, "lambda_max", _check_positive("ChiaveriniDamping", "lambda_max", self.lambda_max)
        )

    def damping_squared(self, s: FloatArray) -> float:
        """Return the uniform ``lambda^2`` for the singular values ``s``."""
        if s.size == 0:
            return 0.0
        smin = float(np.min(s))
        if smin >= self.epsilon:
            return 0.0
        return self.lambda_max**2 * (1.0 - (smin / self.epsilon) ** 2)

    def inverse_gains(self, s: FloatArray) -> FloatArray:
        """Return ``s_i / (s_i^2 + lambda^2)`` with the uniform ``lambda`` of the rule."""
        return _damped_gains(s, self.damping_squared(s))

    def bound(self) -> float:
        """Return the analytic ``sup`` of the gains (see the class docstring)."""
        eps, lm = self.epsilon, self.lambda_max
        a = lm * lm
        b = 1.0 - a / (eps * eps)
        t_star = lm * eps / math.sqrt(eps * eps + a)
        candidates = [1.0 / eps, 1.0 / (2.0 * t_star)]
        if b > 0.0:
            t_c = math.sqrt(a / b)
            if t_star <= t_c <= eps:
                candidates.append(1.0 / (2.0 * math.sqrt(a * b)))
        return max(candidates)


_BY_NAME: dict[str, type[DampingRule]] = {
    "none": NoDamping,
    "exact": NoDamping,
    "dls": ConstantDamping,
    "constant": ConstantDamping,
    "bell": BellDamping,
    "nakamura": NakamuraDamping,
    "chiaverini": ChiaveriniDamping,
}

#: Names accepted by :func:`resolve_damping`.
DAMPING_NAMES: tuple[str, ...] = tuple(_BY_NAME)


def resolve_damping(damping: DampingRule | str | None) -> DampingRule:
    """Return a damping rule from a rule, a name, or ``None``.

    Args:
        damping: A :class:`DampingRule` (returned as is), one of :data:`DAMPING_NAMES`
            (case-insensitive; the rule with its default parameters), or ``None`` for the
            default :class:`BellDamping`.

    Raises:
        ControlError: For an unknown name or an object of another type.
    """
    if damping is None:
        return BellDamping()
    if isinstance(damping, DampingRule):
        return damping
    if isinstance(damping, str):
        cls = _BY_NAME.get(damping.strip().lower())
        if cls is None:
            raise ControlError(
                f"damping: unknown rule {damping!r}; expected one of {', '.join(DAMPING_NAMES)}"
            )
        return cls()
    raise ControlError(
        f"damping: expected a DampingRule, a name ({', '.join(DAMPING_NAMES)}) or None, "
        f"got {type(damping).__name__}"
    )
