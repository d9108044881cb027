"""The weighted, singularity-robust pseudo-inverse (eqs. 7 and 19) and exact projectors.

With ``W = C C^T`` (Cholesky, ``C`` lower triangular) and ``J~ = J C^{-T} = U diag(s) V^T``::

    J^+ = W^-1 J^T (J W^-1 J^T + P)^-1 = C^{-T} V diag(g) U^T        (eqs. 7, 19)

where ``g = rule.inverse_gains(s)`` (see :mod:`uvms.control.damping`). Every quantity of the
priority schemes is a similarity transform of its unweighted counterpart in the coordinates
``zeta~ = C^T zeta``: ``J^+ = C^{-T} J~^+`` and ``I - J^+ J = C^{-T} (I - J~^+ J~) C^T``. The
unchecked core functions below work in those coordinates; the public wrappers validate once.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from uvms._validation import FloatArray, as_matrix
from uvms.control.damping import (
    DEFAULT_RTOL,
    DampingRule,
    rank_threshold,
    resolve_damping,
)
from uvms.errors import ControlError, InputError

__all__ = ["Metric", "make_metric", "null_space_projector", "pinv"]

#: Relative tolerance of the symmetry check of ``W``: ``max|W - W^T| <= tol * max(1, max|W|)``.
SYMMETRY_RTOL = 1e-12


class Metric(NamedTuple):
    """The factors of a weighting matrix ``W = C C^T`` (``None`` entries mean ``W = I``).

    Attributes:
        n: Dimension of the system velocity.
        cinv_t: ``C^{-T}`` (n, n), or ``None`` for the identity.
        c_t: ``C^T`` (n, n), or ``None`` for the identity.
    """

    n: int
    cinv_t: FloatArray | None
    c_t: FloatArray | None

    def to_tilde_jacobian(self, J: FloatArray) -> FloatArray:
        """Return ``J~ = J C^{-T}``."""
        return J if self.cinv_t is None else J @ self.cinv_t

    def from_tilde(self, x: FloatArray) -> FloatArray:
        """Return ``C^{-T} x`` (maps weighted coordinates back to system velocities)."""
        return x if self.cinv_t is None else self.cinv_t @ x

    def to_tilde(self, x: FloatArray) -> FloatArray:
        """Return ``C^T x`` (the weighted coordinates; ``||C^T x|| = ||x||_W``)."""
        return x if self.c_t is None else self.c_t @ x


def make_metric(weights: ArrayLike | None, n: int) -> Metric:
    """Check a weighting matrix and factor it.

    Args:
        weights: ``W`` (n, n), symmetric positive definite, or ``None`` for the identity.
        n: Number of columns of the Jacobians (dimension of ``zeta``).

    Returns:
        The :class:`Metric` of ``W``.

    Raises:
        InputError: If ``weights`` is not an (n, n) finite matrix.
        ControlError: If ``weights`` is not symmetric or not positive definite.
    """
    if weights is None:
        return Metric(n, None, None)
    W = as_matrix(weights, "weights", (n, n))
    asym = float(np.max(np.abs(W - W.T))) if n else 0.0
    scale = max(1.0, float(np.max(np.abs(W)))) if n else 1.0
    if asym > SYMMETRY_RTOL * scale:
        raise ControlError(
            f"weights: expected a symmetric matrix, got max |W - W^T| = {asym:.3g} "
            f"(tolerance {SYMMETRY_RTOL * scale:.3g})"
        )
    W = 0.5 * (W + W.T)
    try:
        C = np.linalg.cholesky(W)
    except np.linalg.LinAlgError as exc:
        eig = float(np.min(np.linalg.eigvalsh(W)))
        raise ControlError(
            f"weights: expected a positive definite matrix (Cholesky failed), "
            f"smallest eigenvalue {eig:.3g}"
        ) from exc
    if np.count_nonzero(W - np.diag(np.diag(W))) == 0:
        # Diagonal W (the usual case): C^-1 is the diagonal of 1 / c_ii, the same numbers a
        # triangular solve gives, without its cost.
        cinv = np.diag(1.0 / np.diag(C))
    else:
        cinv = scipy.linalg.solve_triangular(C, np.eye(n), lower=True)
    return Metric(n, np.ascontiguousarray(cinv.T), np.ascontiguousarray(C.T))


def check_jacobian(J: ArrayLike, name: str = "J", n: int | None = None) -> FloatArray:
    """Return ``J`` as a finite (m, n) float matrix (m may be 0).

    Args:
        J: The Jacobian.
        name: Argument name used in error messages.
        n: Expected number of columns, or ``None`` for any.

    Raises:
        InputError: If ``J`` is not a finite 2-D matrix, or not ``n`` columns.
        ControlError: If ``J`` has no column.
    """
    try:
        ndim = np.ndim(J)
    except ValueError:  # ragged nested sequences
        ndim = -1
    if ndim != 2:
        cols = "n" if n is None else str(n)
        shape = np.shape(J) if ndim >= 0 else "ragged"
        raise InputError(f"{name}: expected a 2-D matrix of shape (m, {cols}), got shape {shape}")
    arr = as_matrix(J, name, (None, n))
    if arr.shape[1] == 0:
        raise ControlError(f"{name}: expected at least one column, got shape {arr.shape}")
    return arr


# --------------------------------------------------------------------------------------------
# Unchecked core (weighted coordinates). Arguments are assumed valid and finite.
# --------------------------------------------------------------------------------------------


def _svd(A: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Thin SVD ``A = U diag(s) Vt`` that also accepts 0 rows."""
    m, n = A.shape
    if m == 0:
        return np.zeros((0, 0)), np.zeros(0), np.zeros((0, n))
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return U, s, Vt


def _pinv_core(Jt: FloatArray, rule: DampingRule) -> FloatArray:
    """Return ``J~^+ = V diag(g) U^T`` (n, m) for ``J~`` (m, n), unchecked."""
    U, s, Vt = _svd(Jt)
    g = rule.inverse_gains(s)
    return (Vt.T * g) @ U.T


def _row_basis(Vt: FloatArray, s: FloatArray, rtol: float) -> FloatArray:
    """Return ``V_r`` (n, r): right singular vectors with ``s > rank_threshold(s, rtol)``."""
    r = int(np.count_nonzero(s > rank_threshold(s, rtol)))
    return Vt[:r].T


def _null_projector_core(Jt: FloatArray, rtol: float) -> FloatArray:
    """Return ``I - V_r V_r^T``, the exact orthogonal projector onto ``null(J~)``, unchecked."""
    _, s, Vt = _svd(Jt)
    Vr = _row_basis(Vt, s, rtol)
    return np.eye(Jt.shape[1]) - Vr @ Vr.T


# --------------------------------------------------------------------------------------------
# Public, validated wrappers.
# --------------------------------------------------------------------------------------------


def pinv(
    J: ArrayLike,
    damping: DampingRule | str | None = None,
    weights: ArrayLike | None = None,
) -> FloatArray:
    """Return the weighted, singularity-robust pseudo-inverse of ``J`` (eqs. 7 and 19).

    ``J^+ = W^-1 J^T (J W^-1 J^T + P)^-1``, computed as ``C^{-T} V diag(g) U^T`` from one
    SVD of ``J~ = J C^{-T}`` (``W = C C^T``). For full row rank ``J`` and no damping
    (``NoDamping``, or ``BellDamping`` with every singular value ``>= epsilon``) it equals
    ``W^-1 J^T (J W^-1 J^T)^-1`` (eq. 7); with ``NoDamping`` it is the exact weighted
    Moore-Penrose inverse for any rank, also for ``m > n`` (least squares in the task space,
    minimum ``W``-norm in the system velocity). ``||C^T J^+||_2 <= rule.bound()``.

    Args:
        J: Jacobian (m, n); ``m = 0`` gives an (n, 0) result. Units: task velocity per unit of
            system velocity.
        damping: A :class:`~uvms.control.damping.DampingRule`, a name accepted by
            :func:`~uvms.control.damping.resolve_damping`, or ``None`` (``BellDamping()``).
        weights: ``W`` (n, n), symmetric positive definite, or ``None`` for the identity.

    Returns:
        ``J^+`` (n, m), in the inverse units of ``J``.

    Raises:
        InputError: Non-finite or non-2-D ``J``, or ``weights`` of the wrong shape.
        ControlError: Non-SPD ``weights`` or an unknown damping name.
    """
    Jc = check_jacobian(J, "J")
    rule = resolve_damping(damping)
    metric = make_metric(weights, Jc.shape[1])
    return metric.from_tilde(_pinv_core(metric.to_tilde_jacobian(Jc), rule))


def null_space_projector(
    J: ArrayLike, weights: ArrayLike | None = None, rtol: float = DEFAULT_RTOL
) -> FloatArray:
    """Return the exact null-space projector ``N = I - J^+ J`` (exact weighted inverse).

    ``N = C^{-T} (I - V_r V_r^T) C^T`` with ``V_r`` the right singular vectors of ``J~`` whose
    singular values exceed ``rtol * max(1, s_max)``. ``N`` is idempotent, ``W N`` is
    symmetric (a ``W``-orthogonal projector), and ``J N = 0`` up to the discarded singular
    values (``||J N||_2 <= rtol * max(1, s_max) * ||C^T||``).

    Args:
        J: Jacobian (m, n); ``m = 0`` gives the identity.
        weights: ``W`` (n, n), symmetric positive definite, or ``None`` for the identity.
        rtol: Rank tolerance, ``0 < rtol < 1``.

    Returns:
        ``N`` (n, n), dimensionless.

    Raises:
        InputError: Non-finite or non-2-D ``J``.
        ControlError: Non-SPD ``weights`` or ``rtol`` outside ``(0, 1)``.
    """
    Jc = check_jacobian(J, "J")
    rtol = check_rtol(rtol)
    metric = make_metric(weights, Jc.shape[1])
    Nt = _null_projector_core(metric.to_tilde_jacobian(Jc), rtol)
    if metric.cinv_t is None or metric.c_t is None:
        return Nt
    return metric.cinv_t @ Nt @ metric.c_t


def check_rtol(rtol: float) -> float:
    """Return ``rtol`` as a float in ``(0, 1)``, else raise :class:`ControlError`."""
    try:
        x = float(rtol)
    except (TypeError, ValueError) as exc:
        raise ControlError(f"rtol: expected a number in (0, 1), got {rtol!r}") from exc
    if not 0.0 < x < 1.0:
        raise ControlError(f"rtol: expected a number in (0, 1), got {rtol!r}")
    return x
