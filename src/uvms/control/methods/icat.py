"""Simetti and Casalino's iCAT task-priority inverse (inequality constraints, task transitions).

E. Simetti, G. Casalino, "A novel practical technique to integrate inequality control
objectives and task transitions in priority based control", J. Intell. Robot. Syst. 84
(2016), doi 10.1007/s10846-016-0368-6. Notation and reading: docs/control.md.

A *level* is ``(J~_k, v_k, a_k)``: the weighted Jacobian ``J~_k = J_k C^{-T}`` (m_k, n)
(``W = C C^T``, see :mod:`uvms.control.pinv`), the commanded task velocity ``v_k`` (m_k,)
and the activation ``a_k`` (m_k,) of each row in [0, 1] (``A_k = diag(a_k)``). Everything here
is in the weighted coordinates ``zeta~ = C^T zeta``; the caller maps each increment back with
``Metric.from_tilde``.

The regularised pseudo-inverse (the paper's ``X^{#,A,Q}``)::

    X^{#,A,Q} = (X^T A X + eta (I - Q)^T (I - Q) + V^T P V)^# X^T A A

with ``U S V^T`` the SVD of ``X^T A X + eta (I - Q)^T (I - Q)`` and ``P`` the damping of its
small singular values. It is computed from one thin SVD of the stacked matrix
``B = [A^{1/2} X; sqrt(eta) (I - Q)] = U_B diag(s) V_B^T`` (``B^T B`` is the matrix above,
so its singular values are ``s^2``)::

    X^{#,A,Q} = V_B diag(g(s)) U_B[:m]^T A^{3/2},     g(s) = s / (s^2 + lambda(s)^2)

where ``g`` is the damping rule's :meth:`~uvms.control.damping.DampingRule.inverse_gains`
(so ``P = diag(lambda(s)^2)``: the bell rule makes it the paper's bell-shaped, finitely
supported regularisation, zero for ``s >= epsilon``). For ``A = I`` and ``Q = I`` it is the
library's damped pseudo-inverse ``J~^+`` of eq. (19), exactly.

The algorithm (the paper's TPIK recursion, without its in-loop saturation, which
:mod:`uvms.control.saturation` provides)::

    rho_0 = 0,  Q_0 = I
    X_k     = J~_k Q_{k-1}
    W_k     = X_k X_k^{#,A_k,Q_{k-1}}
    d_k     = Q_{k-1} X_k^{#,A_k,I} W_k (v_k - J~_k rho_{k-1})       (the increment)
    rho_k   = rho_{k-1} + d_k
    Q_k     = Q_{k-1} (I - X_k^{#,A_k,I} X_k)

``zeta~ = rho_K = sum_k d_k``. The compiled twin is :func:`uvms.backends.numba.icat.icat_solve`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from uvms._validation import FloatArray, as_matrix, as_vector
from uvms.control.damping import (
    DEFAULT_RTOL,
    BellDamping,
    ConstantDamping,
    DampingRule,
    NoDamping,
    resolve_damping,
)
from uvms.control.pinv import _svd, check_jacobian, check_rtol
from uvms.errors import ControlError, InputError

__all__ = [
    "DEFAULT_ETA",
    "ICAT_RULES",
    "check_icat_rule",
    "icat_increments",
    "regularized_pinv",
]

#: Default weight of the ``(I - Q)^T (I - Q)`` regularisation (units of ``J~^2``, the square
#: of the weighted Jacobian's singular values; these are of order 0.1 .. 3 for the UVMS tasks).
DEFAULT_ETA = 1.0

#: Damping rules iCAT accepts: the per-singular-value rules. The uniform rules (Nakamura,
#: Chiaverini) would see the many zero singular values of ``B`` and damp every direction.
ICAT_RULES: tuple[type[DampingRule], ...] = (NoDamping, ConstantDamping, BellDamping)


def check_icat_rule(rule: DampingRule | str | None) -> DampingRule:
    """Return the damping rule for iCAT, rejecting the uniform rules.

    Args:
        rule: A rule, its name, or ``None`` (``BellDamping()``).

    Raises:
        ControlError: An unknown rule, or one that damps every direction alike
            (``NakamuraDamping``, ``ChiaveriniDamping``): on the regularised matrix
            ``[A^{1/2} X; sqrt(eta)(I - Q)]``, whose smallest singular values are usually 0,
            they would damp all the time.
    """
    resolved = resolve_damping(rule)
    if not isinstance(resolved, ICAT_RULES):
        names = ", ".join(c.name for c in ICAT_RULES)
        raise ControlError(
            f"damping: iCAT needs a per-singular-value rule ({names}), got "
            f"{type(resolved).__name__}: a uniform rule would see the zero singular values of "
            "[A^1/2 X; sqrt(eta)(I - Q)] and damp every direction"
        )
    return resolved


def _check_eta(eta: float) -> float:
    try:
        x = float(eta)
    except (TypeError, ValueError) as exc:
        raise ControlError(f"eta: expected a finite number >= 0, got {eta!r}") from exc
    if not math.isfinite(x) or x < 0.0:
        raise ControlError(f"eta: expected a finite number >= 0, got {eta!r}")
    return x


def _check_activation(a: ArrayLike, name: str, m: int) -> FloatArray:
    arr = as_vector(a, name, m)
    if np.any(arr < 0.0) or np.any(arr > 1.0):
        raise InputError(f"{name}: expected activations in [0, 1], got {arr.tolist()}")
    return arr


# --------------------------------------------------------------------------------------------
# Unchecked core (weighted coordinates).
# --------------------------------------------------------------------------------------------


def _reg_pinv(B: FloatArray, m: int, a15: FloatArray, rule: DampingRule) -> FloatArray:
    """Return ``V_B diag(g(s)) U_B[:m]^T diag(a^{3/2})`` (n, m) for the stacked ``B``."""
    U, s, Vt = _svd(B)
    g = rule.inverse_gains(s)
    return (Vt.T * g) @ (U[:m].T * a15)


def _level(
    Jt: FloatArray,
    v: FloatArray,
    a: FloatArray,
    Q: FloatArray,
    rho: FloatArray,
    rule: DampingRule,
    eta: float,
    rtol: float,
) -> tuple[FloatArray, FloatArray]:
    """One iCAT level: return ``(d_k, Q_k)``."""
    n = Q.shape[0]
    m = Jt.shape[0]
    if m == 0 or not np.any(a > 0.0):
        return np.zeros(n), Q  # A_k = 0: X^# = 0, nothing moves, Q unchanged
    X = Jt @ Q
    sa = np.sqrt(a)
    a15 = a * sa
    B = sa[:, None] * X
    XpI = _reg_pinv(B, m, a15, rule)  # X^{#,A,I}
    IQ = np.eye(n) - Q
    if eta > 0.0 and float(np.max(np.abs(IQ))) > rtol:
        XpQ = _reg_pinv(np.vstack([B, math.sqrt(eta) * IQ]), m, a15, rule)  # X^{#,A,Q}
    else:  # Q = I to rtol: the eta term vanishes
        XpQ = XpI
    W = X @ XpQ
    e = v - Jt @ rho
    d = Q @ (XpI @ (W @ e))
    Q_next = Q - (Q @ XpI) @ X
    return d, Q_next


def _icat_core(
    Jt: Sequence[FloatArray],
    v: Sequence[FloatArray],
    a: Sequence[FloatArray],
    n: int,
    rule: DampingRule,
    eta: float,
    rtol: float,
) -> list[FloatArray]:
    Q = np.eye(n)
    rho = np.zeros(n)
    incs: list[FloatArray] = []
    for Jk, vk, ak in zip(Jt, v, a, strict=True):
        d, Q = _level(Jk, vk, ak, Q, rho, rule, eta, rtol)
        rho = rho + d
        incs.append(d)
    return incs


# --------------------------------------------------------------------------------------------
# Public, validated functions.
# --------------------------------------------------------------------------------------------


def regularized_pinv(
    X: ArrayLike,
    a: ArrayLike,
    Q: ArrayLike | None = None,
    rule: DampingRule | str | None = None,
    *,
    eta: float = DEFAULT_ETA,
) -> FloatArray:
    """Return the paper's regularised pseudo-inverse ``X^{#,A,Q}`` (n, m).

    ``X^{#,A,Q} = (X^T A X + eta (I-Q)^T (I-Q) + V^T P V)^# X^T A A`` with ``A = diag(a)``,
    computed as ``V_B diag(g(s)) U_B[:m]^T A^{3/2}`` from the SVD of
    ``B = [A^{1/2} X; sqrt(eta) (I - Q)]`` (module docstring).

    Args:
        X: (m, n) matrix (a weighted, projected task Jacobian ``J~ Q``).
        a: (m,) row activations in [0, 1].
        Q: (n, n) projector-like matrix of the levels above; ``None`` for ``I``.
        rule: Damping rule (or name) for the regularisation ``P``; ``None`` = ``BellDamping()``.
        eta: Weight ``>= 0`` of the ``(I - Q)`` regularisation (units of ``X^2``).

    Returns:
        ``X^{#,A,Q}`` (n, m).

    Raises:
        InputError: Non-finite or mis-shaped arrays, activations outside [0, 1].
        ControlError: A uniform damping rule, a negative ``eta``.
    """
    Xm = check_jacobian(X, "X")
    m, n = Xm.shape
    av = _check_activation(a, "a", m)
    r = check_icat_rule(rule)
    e = _check_eta(eta)
    sa = np.sqrt(av)
    B = sa[:, None] * Xm
    if Q is not None:
        Qm = as_matrix(Q, "Q", (n, n))
        B = np.vstack([B, math.sqrt(e) * (np.eye(n) - Qm)])
    return _reg_pinv(B, m, av * sa, r)


def icat_increments(
    Jt: Sequence[ArrayLike],
    v: Sequence[ArrayLike],
    a: Sequence[ArrayLike],
    rule: DampingRule | str | None = None,
    *,
    eta: float = DEFAULT_ETA,
    rtol: float = DEFAULT_RTOL,
) -> list[FloatArray]:
    """Return the iCAT increments ``d_k`` (each (n,), weighted coordinates), highest level first.

    Their in-order sum is ``zeta~``; the system velocity is ``zeta = C^{-T} zeta~``
    (``Metric.from_tilde`` of each increment, then the sum). The recursion is in the module
    docstring; what it promises and what it does not is in docs/control.md:

    * the result is continuous (C^1 with the bell rule) in the activations, so a task that
      fades in or out, or an inequality row whose activation ramps, changes ``zeta``
      without a jump;
    * with every ``a = 1`` and no singular value of ``[A^1/2 X_k; sqrt(eta)(I - Q)]`` in the
      damping zone, it is the classical (Siciliano-Slotine) recursion;
    * a level with ``a_k = 1`` whose ``X_k`` is of full row rank and undamped is not moved
      by the levels below it (``J~_k Q_k = 0``).

    Args:
        Jt: Weighted Jacobians ``J~_k = J_k C^{-T}``, each (m_k, n) (``m_k = 0`` allowed).
        v: Commanded task velocities ``v_k`` (m_k,), task-velocity units (m/s, rad/s).
        a: Row activations ``a_k`` (m_k,) in [0, 1] (1 for an active equality row).
        rule: Damping rule of the regularisation ``P`` (per singular value: ``BellDamping``
            (default), ``ConstantDamping`` or ``NoDamping``), or its name. Its ``epsilon``
            and ``lambda`` are in the units of ``J~``.
        eta: Weight ``>= 0`` of the ``eta (I - Q)^T (I - Q)`` regularisation, units of
            ``J~^2``: how strongly a lower level is kept out of the directions a partly
            active higher level uses (0 drops the term and ``W_k = X_k X_k^{#,A,I}``).
        rtol: ``Q_{k-1}`` counts as the identity (the ``eta`` term is skipped, an exact
            simplification up to ``eta rtol^2``) when ``max |I - Q_{k-1}| <= rtol``.

    Returns:
        The increments ``[d_1, ..., d_K]``, each (n,); ``[]`` for an empty stack.

    Raises:
        InputError: Non-finite or mis-shaped arrays (Jacobians with different column
            counts, ``v_k`` or ``a_k`` not of length m_k); activations outside [0, 1].
        ControlError: Lists of different lengths, a uniform damping rule, ``eta < 0``,
            ``rtol`` outside (0, 1).
    """
    for name, seq in (("Jt", Jt), ("v", v), ("a", a)):
        if isinstance(seq, (str, bytes)) or not isinstance(seq, Sequence):
            raise ControlError(f"{name}: expected a list (one entry per level), got {seq!r}")
    if not len(Jt) == len(v) == len(a):
        raise ControlError(
            f"Jt, v, a: expected one entry per level in each, got {len(Jt)}, {len(v)}, {len(a)}"
        )
    r = check_icat_rule(rule)
    e = _check_eta(eta)
    tol = check_rtol(rtol)
    if len(Jt) == 0:
        return []
    jacs: list[FloatArray] = []
    vels: list[FloatArray] = []
    acts: list[FloatArray] = []
    n = check_jacobian(Jt[0], "Jt[0]").shape[1]
    for k, (Jk, vk, ak) in enumerate(zip(Jt, v, a, strict=True)):
        J = check_jacobian(Jk, f"Jt[{k}]", n)
        m = J.shape[0]
        vels.append(as_vector(vk, f"v[{k}]", m))
        acts.append(_check_activation(ak, f"a[{k}]", m))
        jacs.append(J)
    return _icat_core(jacs, vels, acts, n, r, e, tol)
