"""What every compiled priority method shares: its scratch views and the method codes.

A method solves the stacked levels of the *active* rows in weighted coordinates (the twin of
:mod:`uvms.control.methods`)::

    method(Jt, v, offs, supp, nlev, code, dp, rtol, cinv_t, diag_w, incs, zeta, w)

- ``Jt`` (m, n): the stacked weighted Jacobians ``J~_i = J_i C^{-T}``, highest priority first;
  ``v`` (m,): the stacked commanded velocities (already scaled by their activation);
- ``offs`` (nlev+1,) int: level i is rows ``offs[i]..offs[i+1]-1``; ``supp`` (2 nlev,) int:
  the entries of level i's rows outside columns ``supp[2i]..supp[2i+1]-1`` are exact zeros
  (with a diagonal W every product, SVD and projector update skips them: same floats);
- ``code``, ``dp``: the damping rule and its parameters (:func:`..linalg.inverse_gains`);
  ``rtol`` the rank tolerance of the exact projectors;
- ``cinv_t`` (n, n): ``C^{-T}``; ``diag_w``: whether it is diagonal;
- ``incs`` (>= nlev, n) output: level i's increment ``C^{-T} dzeta~_i`` (system units);
- ``zeta`` (n,) output: ``sum_i C^{-T} dzeta~_i`` (in order, as the reference);
- ``w``: scratch of at least :func:`work_size` floats.
"""

from __future__ import annotations

from uvms.backends.numba._jit import jit
from uvms.backends.numba.views import fview, fview2

__all__ = ["AUGMENTED", "CLASSICAL", "ICAT", "METHOD_CODES", "PAPER", "common_views", "work_size"]

PAPER = 0
AUGMENTED = 1
CLASSICAL = 2
ICAT = 3

#: Method codes by name (:data:`uvms.control.METHODS`; "hqp" has no compiled solve: its QP is
#: DAQP's, its task stack :mod:`uvms.backends.numba.hqp`).
METHOD_CODES: dict[str, int] = {
    "paper": PAPER,
    "augmented": AUGMENTED,
    "classical": CLASSICAL,
    "icat": ICAT,
}


@jit
def work_size(mt, n):  # type: ignore[no-untyped-def]
    """Floats of scratch a method needs for ``mt`` stacked rows and ``n`` columns."""
    return mt * mt + 3 * mt + 3 * mt * n + 5 * n + 3 * n * n + 2 * n


@jit
def common_views(w, mt, n):  # type: ignore[no-untyped-def]
    """The scratch views every method uses, carved in order from ``w``.

    Returns:
        ``(U (mt, mt), s (mt,), g (mt,), Vt (mt, n), B (mt, n), Q (n, n), y (n,), inc (n,),
        x (n,), o)`` with ``o`` the first float of ``w`` left for the method's own views.
    """
    o = 0
    U = fview2(w, o, mt, mt)
    o += mt * mt
    s = fview(w, o, mt)
    o += mt
    g = fview(w, o, mt)
    o += mt
    Vt = fview2(w, o, mt, n)
    o += mt * n
    B = fview2(w, o, mt, n)
    o += mt * n
    Q = fview2(w, o, n, n)
    o += n * n
    y = fview(w, o, n)
    o += n
    inc = fview(w, o, n)
    o += n
    x = fview(w, o, n)
    o += n
    for r in range(n):
        for c in range(n):
            Q[r, c] = 0.0
        Q[r, r] = 1.0
    return U, s, g, Vt, B, Q, y, inc, x, o
