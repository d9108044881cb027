"""A cache of packed control problems, keyed by the value of everything packing reads.

:func:`.pack.pack_problem` walks every task's row groups in Python; a mission run packs the
same problem again each time it is run (a campaign, a benchmark, a parameter sweep that
changes only the disturbances). :func:`pack_problem_cached` returns the same packed arrays
for the same inputs without walking them again.

The key is a fingerprint of the *values* :func:`.pack.pack_problem` reads, never an object's
identity alone: the robot's chain and mount (their bytes), each task's type, name, size,
compiled row groups (by value, as their frozen dataclasses compare; a kernel by identity),
target, bounds and gains (their bytes or exact ``repr``), the method, the damping rule (only
the library's own frozen rule classes, whose ``repr`` holds every parameter), the weights'
bytes, ``rtol``, ``eta`` and the kernels. A task changed in place (``set_target``,
``set_bounds``, a new gain) gives a new fingerprint, so it is packed again. Each hit returns
fresh copies of the arrays, so no caller can change what the cache holds. Inputs it cannot
fingerprint exactly (an unknown damping class, weights that are not an array, a row group
holding a negative zero or a NaN, which ``==`` does not tell apart) are packed without the
cache.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uvms.backends.numba.pack import Packed, pack_problem
from uvms.control.damping import (
    BellDamping,
    ChiaveriniDamping,
    ConstantDamping,
    DampingRule,
    NakamuraDamping,
    NoDamping,
)
from uvms.control.methods.icat import DEFAULT_ETA
from uvms.model.robot import Robot
from uvms.tasks.base import Task
from uvms.tasks.compiled import KernelRows, LinearRows, RotationRows, RowGroup

__all__ = ["CACHE_SIZE", "clear_pack_cache", "pack_fingerprint", "pack_problem_cached"]

#: How many packed problems the cache keeps (the oldest dropped first).
CACHE_SIZE = 32

#: The damping rules whose ``repr`` is their whole state (frozen dataclasses).
_RULES = (NoDamping, ConstantDamping, BellDamping, NakamuraDamping, ChiaveriniDamping)

_CACHE: dict[Hashable, Packed] = {}


def _array_key(x: ArrayLike) -> tuple[str, tuple[int, ...], bytes]:
    a = np.asarray(x)
    return (a.dtype.str, a.shape, a.tobytes())


def _exact_floats(groups: Sequence[RowGroup]) -> bool:
    """Whether every float of the groups is told apart from any other by ``==`` (not a
    negative zero, which equals 0.0, nor a NaN); unknown group types are not."""
    for g in groups:
        if isinstance(g, LinearRows):
            floats = [t.coef for row in g.terms for t in row]
            floats.extend(g.constants)
        elif isinstance(g, KernelRows):
            floats = list(g.params)
        elif isinstance(g, RotationRows):
            continue
        else:
            return False
        for x in floats:
            if x != x or (x == 0.0 and math.copysign(1.0, x) < 0.0):
                return False
    return True


def pack_fingerprint(
    robot: Robot,
    tasks: Sequence[Task],
    method: str,
    damping: DampingRule,
    weights: ArrayLike | None,
    rtol: float,
    kernels: Sequence[Callable[..., Any]],
    eta: float = DEFAULT_ETA,
) -> Hashable | None:
    """The cache key of a :func:`.pack.pack_problem` call (module docstring), or ``None``
    when an input cannot be fingerprinted by value."""
    if type(damping) not in _RULES:
        return None
    chain = robot.chain
    if chain is None:
        return None
    try:
        w = None if weights is None else _array_key(np.asarray(weights, dtype=np.float64))
    except (TypeError, ValueError):
        return None
    parts: list[Hashable] = [
        method,
        type(damping),
        repr(damping),
        w,
        repr(float(rtol)),
        repr(float(eta)),
        tuple(id(k) for k in kernels),
        robot.name,
        robot.n_joints,
        _array_key(chain.fixed),
        _array_key(chain.axes),
        _array_key(chain.offsets),
        _array_key(robot.mount),
    ]
    for task in tasks:
        groups = tuple(task.compiled())
        if not _exact_floats(groups):
            return None
        bounds = task.bounds
        parts.append(
            (
                type(task),
                task.name,
                task.dim,
                groups,
                _array_key(task.target),
                None if bounds is None else tuple(_array_key(b) for b in bounds),
                repr(float(task.k1)),
                repr(float(task.k2)),
            )
        )
    return tuple(parts)


def _copy(p: Packed) -> Packed:
    return Packed(
        fp=p.fp.copy(),
        ip=p.ip.copy(),
        work_size=p.work_size,
        iwork_size=p.iwork_size,
        dof=p.dof,
        n_tasks=p.n_tasks,
        m_total=p.m_total,
        slices=dict(p.slices),
        row_task=p.row_task.copy(),
        targets=p.targets.copy(),
    )


def pack_problem_cached(
    robot: Robot,
    tasks: Sequence[Task],
    method: str,
    damping: DampingRule,
    weights: ArrayLike | None,
    rtol: float,
    kernels: Sequence[Callable[..., Any]],
    eta: float = DEFAULT_ETA,
) -> Packed:
    """:func:`.pack.pack_problem`, from the cache when the same values were packed before.

    Same arguments, result and errors as :func:`.pack.pack_problem` (a call that raises is
    never cached); the arrays returned are the caller's own.
    """
    key = pack_fingerprint(robot, tasks, method, damping, weights, rtol, kernels, eta)
    try:
        hit = None if key is None else _CACHE.get(key)
    except TypeError:  # a row group with a field that is not hashable: no cache
        key = None
        hit = None
    if hit is None:
        hit = pack_problem(robot, tasks, method, damping, weights, rtol, kernels, eta)
        if key is None:
            return hit
        _CACHE[key] = hit
        while len(_CACHE) > CACHE_SIZE:  # the oldest entry first
            del _CACHE[next(iter(_CACHE))]
    return _copy(hit)


def clear_pack_cache() -> None:
    """Empty the cache."""
    _CACHE.clear()
