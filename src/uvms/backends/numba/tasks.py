"""Task rows (compiled): every row group of :mod:`uvms.tasks.compiled`, read as data.

Linear rows and rotation rows are evaluated here from the packed description; kernel rows call
the task's own function, compiled from its module. The dispatch over those functions is built
once from the task registry (:func:`build_kernel_dispatch`); a kernel id the dispatch does not
know returns False (the packer never writes one, and the caller reports it: no catch-all
branch computes another task's rows).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from uvms.backends.numba._jit import jit
from uvms.backends.numba.layout import (
    F_COEF,
    F_CONST,
    F_PARAM,
    FS,
    G_KERNEL,
    G_LINEAR,
    G_OPAQUE,
    G_ROTATION,
    H_N,
    H_NGRP,
    I_GRP_ARG,
    I_GRP_DIM,
    I_GRP_KIND,
    I_GRP_NPAR,
    I_GRP_PAR,
    I_GRP_ROW,
    I_ROW_ANG,
    I_ROW_TERM,
    I_TASK_GRP,
    I_TERM_IDX,
    I_TERM_SRC,
    IS,
)
from uvms.backends.numba.rotations import (
    euler_from_rotation,
    rotation_from_euler,
    so3_log,
    wrap_angle,
)
from uvms.backends.numba.views import fview, fview2
from uvms.tasks.compiled import Source

__all__ = ["build_kernel_dispatch", "make_evaluate_groups", "rotation_error", "task_error"]

_SRC_Q = int(Source.Q)
_SRC_GRASPER = int(Source.GRASPER)


def build_kernel_dispatch(kernels: Sequence[Callable[..., Any]]) -> Any:
    """A compiled ``dispatch(kid, *KERNEL_SIGNATURE args) -> bool`` over ``kernels``.

    ``kernels[kid]`` is called for ``0 <= kid < len(kernels)`` (True returned), any other id
    returns False. Built as a chain of small compiled functions, each holding one kernel, so
    that it is cached on disk like every other kernel (:mod:`uvms.backends.numba._jit`).
    """

    @jit
    def none(kid, q, R, T, g, Rg, Jl, Ja, axw, orw, obj, par, sigma, J):  # type: ignore[no-untyped-def]
        return False

    dispatch = none
    for fn in reversed(list(kernels)):
        dispatch = _link(jit(fn), dispatch)
    return dispatch


def _link(kernel: Any, rest: Any) -> Any:
    @jit
    def dispatch(kid, q, R, T, g, Rg, Jl, Ja, axw, orw, obj, par, sigma, J):  # type: ignore[no-untyped-def]
        if kid == 0:
            kernel(q, R, T, g, Rg, Jl, Ja, axw, orw, obj, par, sigma, J)
            return True
        return rest(kid - 1, q, R, T, g, Rg, Jl, Ja, axw, orw, obj, par, sigma, J)

    return dispatch


def make_evaluate_groups(dispatch: Any) -> Any:
    """The compiled :func:`evaluate_groups` bound to a kernel dispatch."""

    @jit
    def evaluate_groups(fp, ip, q, R, T, g, Rg, Jl, Ja, axw, orw, obj, sigma, J):  # type: ignore[no-untyped-def]
        """Every task's value ``sigma`` (mt,) and unweighted Jacobian rows ``J`` (mt, dof).

        Linear rows: ``sigma_r = sum_k c_k s_k + c0_r``, ``J_r = sum_k c_k ds_k/dzeta``;
        rotation rows: the grasper's ZYX angles and angular-velocity rows; kernel rows: the
        task's function. Returns False if a kernel id is unknown.
        """
        n = ip[H_N]
        dof = 6 + n
        ngrp = ip[H_NGRP]
        o_kind = ip[IS + I_GRP_KIND]
        o_row = ip[IS + I_GRP_ROW]
        o_dim = ip[IS + I_GRP_DIM]
        o_arg = ip[IS + I_GRP_ARG]
        o_par = ip[IS + I_GRP_PAR]
        o_npar = ip[IS + I_GRP_NPAR]
        o_rterm = ip[IS + I_ROW_TERM]
        o_src = ip[IS + I_TERM_SRC]
        o_idx = ip[IS + I_TERM_IDX]
        o_coef = ip[FS + F_COEF]
        o_const = ip[FS + F_CONST]
        o_param = ip[FS + F_PARAM]
        for gi in range(ngrp):
            kind = ip[o_kind + gi]
            r0 = ip[o_row + gi]
            dim = ip[o_dim + gi]
            if kind == G_LINEAR:
                for r in range(r0, r0 + dim):
                    val = 0.0
                    for c in range(dof):
                        J[r, c] = 0.0
                    for k in range(ip[o_rterm + r], ip[o_rterm + r + 1]):
                        src = ip[o_src + k]
                        idx = ip[o_idx + k]
                        coef = fp[o_coef + k]
                        if src == _SRC_Q:
                            val += coef * q[idx]
                            if idx < 3:
                                for c in range(3):
                                    J[r, c] += coef * R[idx, c]
                            elif idx < 6:
                                for c in range(3):
                                    J[r, 3 + c] += coef * T[idx - 3, c]
                            else:
                                J[r, idx] += coef
                        else:  # _SRC_GRASPER (the packer writes no other source)
                            val += coef * g[idx]
                            for c in range(dof):
                                J[r, c] += coef * Jl[idx, c]
                    sigma[r] = val + fp[o_const + r]
            elif kind == G_ROTATION:
                euler_from_rotation(Rg, fview(sigma, r0, 3))
                for r in range(3):
                    for c in range(dof):
                        J[r0 + r, c] = Ja[r, c]
            elif kind == G_KERNEL:
                par = fview(fp, o_param + ip[o_par + gi], ip[o_npar + gi])
                ok = dispatch(
                    ip[o_arg + gi],
                    q,
                    R,
                    T,
                    g,
                    Rg,
                    Jl,
                    Ja,
                    axw,
                    orw,
                    obj,
                    par,
                    fview(sigma, r0, dim),
                    fview2(J, r0 * dof, dim, dof),
                )
                if not ok:
                    return False
            elif kind != G_OPAQUE:  # opaque rows: the caller writes them
                return False
        return True

    return evaluate_groups


@jit
def rotation_error(sigma_d, a, Rg, scratch, out, o):  # type: ignore[no-untyped-def]
    """``out[o:o+3] = log(R_d R_g^T)`` with ``R_d`` from the ZYX angles ``sigma_d[a:a+3]``
    (:func:`uvms.tasks.grasper_orientation.orientation_error`). ``scratch`` 18 floats."""
    Rd = fview2(scratch, 0, 3, 3)
    E = fview2(scratch, 9, 3, 3)
    rotation_from_euler(sigma_d[a], sigma_d[a + 1], sigma_d[a + 2], Rd)
    for r in range(3):
        for c in range(3):
            E[r, c] = Rd[r, 0] * Rg[c, 0] + Rd[r, 1] * Rg[c, 1] + Rd[r, 2] * Rg[c, 2]
    so3_log(E, fview(out, o, 3))


@jit(inline="always")
def task_error(i, sigma_d, sigma, Rg, ip, scratch, out, shift):  # type: ignore[no-untyped-def]
    """Task ``i``'s error ``sigma_d - sigma`` row by row into ``out[r + shift]``: angles wrapped
    to (-pi, pi], a rotation group as :func:`rotation_error` (``Rg`` the grasper's rotation).
    The one definition the solve, the error integrals and the log rows share.

    Inlined into its callers (numba's ``inline="always"``): called for every task of every
    step, twice in a mission (the solve and the log row), the call itself cost about 3 % of a
    mission (docs/benchmarks.md, the A/B section)."""
    o_tgrp = ip[IS + I_TASK_GRP]
    o_grow = ip[IS + I_GRP_ROW]
    for gi in range(ip[o_tgrp + i], ip[o_tgrp + i + 1]):
        r0 = ip[o_grow + gi]
        if ip[ip[IS + I_GRP_KIND] + gi] == G_ROTATION:
            rotation_error(sigma_d, r0, Rg, scratch, out, r0 + shift)
        else:
            for r in range(r0, r0 + ip[ip[IS + I_GRP_DIM] + gi]):
                e = sigma_d[r] - sigma[r]
                if ip[ip[IS + I_ROW_ANG] + r] != 0:
                    e = wrap_angle(e)
                out[r + shift] = e
