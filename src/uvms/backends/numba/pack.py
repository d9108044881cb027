"""Packing a control problem into the two arrays the kernels read (:mod:`.layout`).

Everything that does not change from step to step -- the robot's chain and mount, ``C^{-T}``
of the weights, the damping rule, and every task as data (its row groups, targets, gains) --
is written once here. A task without a compiled description, a kernel the dispatch does not
know, a damping rule or a method without a code: each is an :class:`UnsupportedError` that
names it, raised here, before any kernel runs.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uvms._validation import FloatArray, as_matrix
from uvms.backends.numba import layout as L  # noqa: N812
from uvms.backends.numba.icat import icat_damping_code
from uvms.backends.numba.linalg import D_BELL, D_CHIAVERINI, D_CONSTANT, D_NAKAMURA, D_NONE
from uvms.backends.numba.priority import METHOD_CODES, priority_work_size
from uvms.control.damping import (
    BellDamping,
    ChiaveriniDamping,
    ConstantDamping,
    DampingRule,
    NakamuraDamping,
    NoDamping,
)
from uvms.control.methods.icat import DEFAULT_ETA
from uvms.control.pinv import make_metric
from uvms.errors import InputError, UnsupportedError
from uvms.model.chain import Chain
from uvms.model.robot import Robot
from uvms.tasks.base import Task
from uvms.tasks.compiled import KernelRows, LinearRows, RotationRows, RowGroup, Source
from uvms.tasks.joint_configuration import JointConfiguration

__all__ = [
    "NO_METHOD",
    "STACK_ONLY",
    "Packed",
    "damping_code",
    "pack_problem",
    "unsupported_method",
]

#: Methods whose solve is not compiled, packed for their task-stack kernel only
#: (``pack_problem(..., stack_only=True)``): "hqp" (its QP is DAQP's C code).
STACK_ONLY: tuple[str, ...] = ("hqp",)
#: The method code of a stack-only packing: no compiled priority solve.
NO_METHOD = -1

IntArray = NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class Packed:
    """A packed problem and what Python needs to talk to its kernels.

    Attributes:
        fp, ip: The packed arrays (:mod:`.layout`).
        work_size, iwork_size: Sizes of the step's scratch arrays.
        dof, n_tasks, m_total: Sizes.
        slices: Each task's rows in the flat per-row arrays, by task name.
        row_task: (m_total,) the task of each row.
        targets: (m_total,) the tasks' targets, concatenated.
    """

    fp: FloatArray
    ip: IntArray
    work_size: int
    iwork_size: int
    dof: int
    n_tasks: int
    m_total: int
    slices: dict[str, slice] = field(default_factory=dict)
    row_task: IntArray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    targets: FloatArray = field(default_factory=lambda: np.zeros(0))


def unsupported_method(method: str) -> UnsupportedError:
    """The error of a method without a compiled solve (``"hqp"``: what runs it instead)."""
    if method in STACK_ONLY:
        return UnsupportedError(
            f"method {method!r}: its QP is DAQP, called from Python: the mission loop "
            "solves it with the NumPy reference (backend='numpy'), the compiled "
            "controller runs its task stack (Controller(backend='numba'), NumbaController)"
        )
    return UnsupportedError(f"method {method!r}: the compiled backend has no twin of it")


def damping_code(rule: DampingRule) -> tuple[int, FloatArray]:
    """``(code, params)`` of a damping rule for :func:`.linalg.inverse_gains`.

    Raises:
        UnsupportedError: For a rule class without a compiled twin.
    """
    params = np.zeros(4)
    if type(rule) is NoDamping:
        params[0] = rule.rtol
        return D_NONE, params
    if type(rule) is ConstantDamping:
        params[0] = rule.lam
        return D_CONSTANT, params
    if type(rule) is BellDamping:
        params[:2] = rule.epsilon, rule.lambda_max
        return D_BELL, params
    if type(rule) is NakamuraDamping:
        params[:2] = rule.w0, rule.lambda0
        return D_NAKAMURA, params
    if type(rule) is ChiaveriniDamping:
        params[:2] = rule.epsilon, rule.lambda_max
        return D_CHIAVERINI, params
    raise UnsupportedError(f"damping: the compiled backend has no twin of {type(rule).__name__}")


def cinv_t_of(weights: ArrayLike | None, dof: int) -> FloatArray:
    """``C^{-T}`` of ``W = C C^T``, as :func:`uvms.control.pinv.make_metric` computes it.

    A positive diagonal ``W`` is factored directly: ``C = diag(sqrt(w))``, bit for bit what the
    reference's Cholesky gives, without LAPACK calls (milliseconds on a busy machine).
    """
    if weights is None:
        return np.eye(dof)
    W = as_matrix(weights, "weights", (dof, dof))
    d = np.diag(W).copy()
    if np.count_nonzero(W - np.diag(d)) == 0 and np.all(d > 0.0):
        return np.diag(1.0 / np.sqrt(d))
    metric = make_metric(W, dof)
    if metric.cinv_t is None:  # pragma: no cover - make_metric returns factors for a matrix
        return np.eye(dof)
    return np.array(metric.cinv_t)


def _support(group: RowGroup, dof: int) -> tuple[int, int]:
    """Columns ``lo..hi-1`` outside which the group's Jacobian rows are exact zeros."""
    if isinstance(group, RotationRows):
        return 3, dof
    if isinstance(group, KernelRows):
        return group.support if group.support is not None else (0, dof)
    lo, hi = dof, 0
    for row in group.terms:
        for t in row:
            if t.source == Source.GRASPER:
                a, b = 0, dof
            elif t.index < 3:
                a, b = 0, 3
            elif t.index < 6:
                a, b = 3, 6
            else:
                a, b = t.index, t.index + 1
            lo, hi = min(lo, a), max(hi, b)
    return (lo, hi) if lo < hi else (0, 0)


def _uses_euler(group: RowGroup) -> bool:
    if isinstance(group, KernelRows):
        return group.uses_euler_rates
    if isinstance(group, LinearRows):
        return any(t.source == Source.Q and 3 <= t.index < 6 for row in group.terms for t in row)
    return False


def _check_group(task: Task, group: RowGroup, dof: int) -> None:
    if isinstance(group, LinearRows):
        for row in group.terms:
            for t in row:
                top = dof if t.source == Source.Q else 3
                if t.source not in (Source.Q, Source.GRASPER) or not 0 <= t.index < top:
                    raise UnsupportedError(
                        f"task {task.name!r}: a linear term reads {t.source!r}[{t.index}], "
                        "which the compiled backend does not provide"
                    )
    elif isinstance(group, RotationRows):
        return
    elif not isinstance(group, KernelRows):
        raise UnsupportedError(f"task {task.name!r}: unknown row group {type(group).__name__}")


def pack_problem(
    robot: Robot,
    tasks: Sequence[Task],
    method: str,
    damping: DampingRule,
    weights: ArrayLike | None,
    rtol: float,
    kernels: Sequence[Callable[..., Any]],
    eta: float = DEFAULT_ETA,
    *,
    stack_only: bool = False,
    opaque: bool = False,
) -> Packed:
    """Pack a control problem (:mod:`.layout`).

    Args:
        robot: The robot.
        tasks: The tasks, highest priority first (validated by the caller).
        method: A key of :data:`.priority.METHOD_CODES`.
        damping: The damping rule.
        weights: (dof, dof) W or ``None``.
        rtol: Rank tolerance of the exact projectors.
        kernels: The compiled dispatch's kernels, in id order.
        eta: iCAT's ``(I - Q)`` regularisation weight (:mod:`uvms.control.methods.icat`).
        stack_only: Also accept a method of :data:`STACK_ONLY` (``"hqp"``), whose solve is not
            compiled: the packed problem then serves its task-stack kernel
            (:mod:`.hqp`) only; its method code is :data:`NO_METHOD` (a priority solve of it
            is :data:`.layout.BAD_CODE`, never silent) and the damping rule is not used.
        opaque: Pack a task without a compiled description as one group of
            :data:`.layout.G_OPAQUE` rows (its values, references and errors are the caller's
            to write: the NumPy solve's mission runner), instead of refusing it.

    Raises:
        UnsupportedError: A task, kernel, damping rule or method the backend cannot run.
        InputError: A joint-configuration task whose size differs from the robot's joints.
    """
    stack = stack_only and method in STACK_ONLY
    if method not in METHOD_CODES and not stack:
        raise unsupported_method(method)
    n = robot.n_joints
    dof = robot.dof
    code = NO_METHOD if stack else METHOD_CODES[method]
    if stack:
        dcode, dparams = damping_code(BellDamping())  # not used: the solve is DAQP's
    elif method == "icat":
        dcode, dparams = icat_damping_code(damping)  # ControlError for a uniform rule
    else:
        dcode, dparams = damping_code(damping)
    cinv = cinv_t_of(weights, dof)
    diag_w = int(np.count_nonzero(cinv - np.diag(np.diag(cinv))) == 0)
    kernel_ids = {id(k): i for i, k in enumerate(kernels)}

    task_row, task_grp, task_euler, task_supp = [0], [0], [], []
    grp_kind, grp_row, grp_dim, grp_arg, grp_par, grp_npar = [], [], [], [], [], []
    row_term: list[int] = [0]
    term_src: list[int] = []
    term_idx: list[int] = []
    row_ang: list[int] = []
    coef: list[float] = []
    const: list[float] = []
    param: list[float] = []
    targets: list[float] = []
    lower: list[float] = []
    upper: list[float] = []
    buffer: list[float] = []
    task_ineq: list[int] = []
    k1: list[float] = []
    k2: list[float] = []
    row_task: list[int] = []
    slices: dict[str, slice] = {}
    row = 0
    for ti, task in enumerate(tasks):
        if isinstance(task, JointConfiguration) and task.dim != n:
            raise InputError(
                f"{task.name}: the target has {task.dim} joints but robot {robot.name!r} has {n}"
            )
        try:
            groups = task.compiled()
        except UnsupportedError:
            if not opaque:
                raise
            groups = ()
        if not groups and opaque:
            grp_row.append(row)
            grp_dim.append(task.dim)
            grp_kind.append(L.G_OPAQUE)
            grp_arg.append(0)
            grp_par.append(0)
            grp_npar.append(0)
            for r in range(task.dim):
                row_term.append(len(term_src))
                const.append(0.0)
                row_ang.append(int(task.angular[r]))
            row += task.dim
            groups = ()
        elif sum(g.dim for g in groups) != task.dim:
            raise UnsupportedError(
                f"task {task.name!r}: its compiled rows add up to "
                f"{sum(g.dim for g in groups)}, not its dimension {task.dim}"
            )
        lo, hi, euler = (0, dof, False) if not groups else (dof, 0, False)
        for group in groups:
            _check_group(task, group, dof)
            a, b = _support(group, dof)
            if a < b:
                lo, hi = min(lo, a), max(hi, b)
            euler = euler or _uses_euler(group)
            grp_row.append(row)
            grp_dim.append(group.dim)
            if isinstance(group, LinearRows):
                grp_kind.append(L.G_LINEAR)
                grp_arg.append(0)
                grp_par.append(0)
                grp_npar.append(0)
                for r in range(group.dim):
                    for t in group.terms[r]:
                        term_src.append(int(t.source))
                        term_idx.append(int(t.index))
                        coef.append(float(t.coef))
                    row_term.append(len(term_src))
                    const.append(float(group.constants[r]))
                    row_ang.append(int(group.angular[r]))
            elif isinstance(group, RotationRows):
                grp_kind.append(L.G_ROTATION)
                grp_arg.append(int(group.frame))
                grp_par.append(0)
                grp_npar.append(0)
                for _ in range(3):
                    row_term.append(len(term_src))
                    const.append(0.0)
                    row_ang.append(1)
            else:
                kid = kernel_ids.get(id(group.kernel))
                if kid is None:
                    raise UnsupportedError(
                        f"task {task.name!r}: its row kernel {group.kernel.__qualname__} is not "
                        f"in the compiled dispatch (list it in {type(task).__name__}."
                        "compiled_kernels and register the task type)"
                    )
                grp_kind.append(L.G_KERNEL)
                grp_arg.append(kid)
                grp_par.append(len(param))
                grp_npar.append(len(group.params))
                param.extend(float(p) for p in group.params)
                for r in range(group.dim):
                    row_term.append(len(term_src))
                    const.append(0.0)
                    row_ang.append(int(group.angular[r]))
            row += group.dim
        slices[task.name] = slice(task_row[-1], row)
        row_task.extend([ti] * task.dim)
        task_row.append(row)
        task_grp.append(len(grp_kind))
        task_euler.append(int(euler))
        task_supp.extend([lo, hi] if lo < hi else [0, 0])
        targets.extend(float(x) for x in task.target)
        bounds = task.bounds
        if bounds is None:
            lower.extend([-np.inf] * task.dim)
            upper.extend([np.inf] * task.dim)
            buffer.extend([1.0] * task.dim)
            task_ineq.append(0)
        else:
            lower.extend(map(float, bounds[0]))
            upper.extend(map(float, bounds[1]))
            buffer.extend(map(float, bounds[2]))
            task_ineq.append(1)
        k1.append(task.k1)
        k2.append(task.k2)
    mt = row
    nt = len(tasks)
    # DH or URDF, the tool folded into its last transform (set by Robot.__post_init__)
    chain = cast(Chain, robot.chain)
    fixed = np.ascontiguousarray(chain.fixed[:, :3, :])  # (n+1, 3, 4)
    mount = np.ascontiguousarray(robot.mount[:3, :])
    fsegs: list[ArrayLike] = [None] * len(L.F_NAMES)  # type: ignore[list-item]
    fsegs[L.F_CINV] = cinv.ravel()
    fsegs[L.F_DP] = dparams
    fsegs[L.F_RTOL] = [rtol]
    fsegs[L.F_K1] = k1
    fsegs[L.F_K2] = k2
    fsegs[L.F_TARGET] = targets
    fsegs[L.F_CONST] = const
    fsegs[L.F_COEF] = coef
    fsegs[L.F_PARAM] = param
    fsegs[L.F_FIXED] = fixed.ravel()
    fsegs[L.F_AXES] = np.asarray(chain.axes).ravel()
    fsegs[L.F_OFFSETS] = np.asarray(chain.offsets)
    fsegs[L.F_MOUNT] = mount.ravel()
    fsegs[L.F_ZERO] = np.zeros(mt)
    fsegs[L.F_ONES] = np.ones(mt)
    fsegs[L.F_LOWER] = lower
    fsegs[L.F_UPPER] = upper
    fsegs[L.F_BUFFER] = buffer
    fsegs[L.F_ETA] = [eta]
    isegs: list[ArrayLike] = [None] * len(L.I_NAMES)  # type: ignore[list-item]
    isegs[L.I_TASK_ROW] = task_row
    isegs[L.I_TASK_GRP] = task_grp
    isegs[L.I_TASK_EULER] = task_euler
    isegs[L.I_TASK_SUPP] = task_supp
    isegs[L.I_GRP_KIND] = grp_kind
    isegs[L.I_GRP_ROW] = grp_row
    isegs[L.I_GRP_DIM] = grp_dim
    isegs[L.I_GRP_ARG] = grp_arg
    isegs[L.I_GRP_PAR] = grp_par
    isegs[L.I_GRP_NPAR] = grp_npar
    isegs[L.I_ROW_TERM] = row_term
    isegs[L.I_TERM_SRC] = term_src
    isegs[L.I_TERM_IDX] = term_idx
    isegs[L.I_ROW_ANG] = row_ang
    isegs[L.I_TASK_INEQ] = task_ineq
    wsizes = [0] * len(L.W_NAMES)
    wsizes[L.W_Q] = dof
    wsizes[L.W_R] = wsizes[L.W_T] = wsizes[L.W_RG] = 9
    wsizes[L.W_GRASPER] = wsizes[L.W_OBJ] = 3
    wsizes[L.W_JLIN] = wsizes[L.W_JANG] = 3 * dof
    wsizes[L.W_AXW] = wsizes[L.W_ORW] = 3 * n
    wsizes[L.W_F] = 12 * (n + 1)
    wsizes[L.W_M] = 12
    wsizes[L.W_SIGMA] = wsizes[L.W_ERR] = wsizes[L.W_V] = mt
    wsizes[L.W_J] = wsizes[L.W_JT] = mt * dof
    wsizes[L.W_TMP] = dof
    wsizes[L.W_ROT] = 18
    wsizes[L.W_INCS] = nt * dof
    wsizes[L.W_A] = wsizes[L.W_ACTROW] = mt
    wsizes[L.W_PRIO] = 0 if stack else int(priority_work_size(code, mt, dof))
    iwsizes = [0] * len(L.IW_NAMES)
    iwsizes[L.IW_OFFS] = nt + 1
    iwsizes[L.IW_SUPP] = 2 * nt
    iwsizes[L.IW_LEVEL] = nt
    iwsizes[L.IW_SWITCH] = mt
    iwsizes[L.IW_NLEV] = 1

    header = np.zeros(L.HEADER, dtype=np.int64)
    header[L.H_N] = n
    header[L.H_NT] = nt
    header[L.H_MT] = mt
    header[L.H_METHOD] = code
    header[L.H_DAMP] = dcode
    header[L.H_DIAG] = diag_w
    header[L.H_NGRP] = len(grp_kind)
    header[L.H_NTERM] = len(term_src)
    header[L.H_NPAR] = len(param)
    header[L.H_GRADED] = int(method == "icat")
    fparts: list[FloatArray] = [np.asarray(x, dtype=np.float64).ravel() for x in fsegs]
    offset = 0
    for k, part in enumerate(fparts):
        header[L.FS + k] = offset
        offset += part.shape[0]
    iparts: list[IntArray] = [np.asarray(x, dtype=np.int64).ravel() for x in isegs]
    offset = L.HEADER
    for k, ipart in enumerate(iparts):
        header[L.IS + k] = offset
        offset += ipart.shape[0]
    offset = 0
    for k, size in enumerate(wsizes):
        header[L.WS + k] = offset
        offset += size
    header[L.WS + len(L.W_NAMES)] = offset
    work = offset
    offset = 0
    for k, size in enumerate(iwsizes):
        header[L.IWS + k] = offset
        offset += size
    header[L.IWS + len(L.IW_NAMES)] = offset
    iwork = offset
    fp = np.ascontiguousarray(np.concatenate(fparts))
    ip = np.ascontiguousarray(np.concatenate([header, *iparts]))
    return Packed(
        fp=fp,
        ip=ip,
        work_size=max(work, 1),
        iwork_size=max(iwork, 1),
        dof=dof,
        n_tasks=nt,
        m_total=mt,
        slices=slices,
        row_task=np.asarray(row_task, dtype=np.int64),
        targets=np.asarray(targets, dtype=np.float64),
    )
