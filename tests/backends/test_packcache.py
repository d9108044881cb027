"""The cache of packed problems (uvms.backends.numba.packcache) never returns stale data."""

from __future__ import annotations

import numpy as np
import pytest

import uvms
from uvms.backends.numba.loop import DEFAULT_RTOL, KERNELS
from uvms.backends.numba.pack import Packed, pack_problem
from uvms.backends.numba.packcache import clear_pack_cache, pack_problem_cached
from uvms.control.damping import ConstantDamping
from uvms.simulation.mission import Mission


def _mission() -> Mission:
    # a fresh mission (fresh task objects) so mutating its tasks touches no other test
    return uvms.load_mission("paper-grasp")


def _args(m: Mission) -> tuple:
    return (m.robot, [s.task for s in m.tasks], m.method, m.damping, m.weights, DEFAULT_RTOL)


def _same(a: Packed, b: Packed) -> bool:
    return (
        np.array_equal(a.fp, b.fp)
        and np.array_equal(a.ip, b.ip)
        and a.slices == b.slices
        and np.array_equal(a.targets, b.targets)
        and (a.work_size, a.iwork_size, a.m_total) == (b.work_size, b.iwork_size, b.m_total)
    )


def test_hit_equals_a_fresh_pack_and_is_the_callers_copy() -> None:
    clear_pack_cache()
    m = _mission()
    first = pack_problem_cached(*_args(m), KERNELS)
    first.fp[:] = np.nan  # a caller scribbling on its arrays must not reach the cache
    first.ip[:] = -1
    second = pack_problem_cached(*_args(m), KERNELS)
    assert _same(second, pack_problem(*_args(m), KERNELS))
    assert second.fp is not first.fp


@pytest.mark.parametrize(
    "mutate",
    [
        lambda task: task.set_target(np.asarray(task.target) + 0.25),
        lambda task: task.set_bounds(
            np.asarray(task.target) - 1.0, np.asarray(task.target) + 1.0, [0.1] * task.dim
        ),
        lambda task: setattr(task, "k2", task.k2 * 2.0),
        lambda task: setattr(task, "k1", task.k1 + 0.5),
    ],
    ids=["set_target", "set_bounds", "k2", "k1"],
)
def test_a_task_changed_in_place_is_packed_again(mutate) -> None:  # type: ignore[no-untyped-def]
    clear_pack_cache()
    m = _mission()
    before = pack_problem_cached(*_args(m), KERNELS)
    mutate(m.tasks[1].task)
    after = pack_problem_cached(*_args(m), KERNELS)
    fresh = pack_problem(*_args(m), KERNELS)
    assert _same(after, fresh)
    assert not _same(after, before)


def test_other_method_damping_or_weights_are_other_entries() -> None:
    clear_pack_cache()
    m = _mission()
    robot, tasks, method, damping, weights, rtol = _args(m)
    base = pack_problem_cached(robot, tasks, method, damping, weights, rtol, KERNELS)
    cases = [
        (robot, tasks, "classical", damping, weights, rtol),
        (robot, tasks, method, ConstantDamping(0.05), weights, rtol),
        (robot, tasks, method, damping, np.diag(np.linspace(1.0, 2.0, robot.dof)), rtol),
        (robot, tasks, method, damping, weights, rtol * 10.0),
        (robot, tasks[:2], method, damping, weights, rtol),
    ]
    for case in cases:
        got = pack_problem_cached(*case, KERNELS)
        assert _same(got, pack_problem(*case, KERNELS))
        assert not _same(got, base)


def test_a_mission_run_sees_a_task_changed_between_runs() -> None:
    clear_pack_cache()
    m = _mission()
    first = uvms.simulate(m, backend="numba")
    task = m.tasks[3].task  # the arm configuration
    task.set_target(np.asarray(task.target) + np.radians(5.0))
    second = uvms.simulate(m, backend="numba")
    clear_pack_cache()
    uncached = uvms.simulate(m, backend="numba")
    assert np.array_equal(second.log.data, uncached.log.data)
    assert not np.array_equal(first.log.data, second.log.data)


def test_groups_that_equality_cannot_tell_apart_are_not_cached() -> None:
    # 0.0 == -0.0 (and NaN != NaN): such groups would share or miss a key, so no key at all
    from uvms.backends.numba.packcache import _exact_floats
    from uvms.tasks.compiled import LinearRows, Source, Term

    def rows(coef: float, const: float) -> tuple[LinearRows]:
        return (
            LinearRows(terms=((Term(Source.Q, 0, coef),),), constants=(const,), angular=(False,)),
        )

    assert _exact_floats(rows(1.0, 0.0))
    assert not _exact_floats(rows(-0.0, 0.0))
    assert not _exact_floats(rows(1.0, -0.0))
    assert not _exact_floats(rows(float("nan"), 0.0))
