"""Compiling the backend's kernels ahead of use, and knowing whether that was done.

The first use of the compiled backend on a machine compiles its kernels (tens of seconds;
docs/benchmarks.md); numba then loads them from its on-disk cache (:mod:`._jit`) in a fraction
of a second. :func:`warm_up` compiles every kernel a mission run and a control step use, and
leaves a marker in the cache folder, named after the cache stamps of those kernels
(:func:`._jit.kernel_stamp`), so :func:`is_warm` can tell a caller (the CLI) that the next run
will not compile: an edit of a kernel changes the marker's name, an edit elsewhere does not.
"""

from __future__ import annotations

import hashlib
import time

import numpy as np

from uvms.backends.numba._jit import CACHE_DIR, kernel_stamp
from uvms.backends.numba.control_phase import control_post, control_pre
from uvms.backends.numba.controller import NumbaController
from uvms.backends.numba.loop import NumbaRunner, mission_post, mission_pre, run_chunk
from uvms.backends.numba.plant import Plant
from uvms.backends.numba.plant_phase import plant_step
from uvms.backends.numba.step import step_batch_kernel, step_default_kernel, step_kernel
from uvms.backends.numba.stepper import MissionStepper
from uvms.simulation.mission import load_mission

__all__ = ["COLD_COMPILE_S", "MARKER", "is_warm", "warm_up"]

#: The kernels :func:`warm_up` compiles, called from Python (their callees come with them).
WARM_KERNELS = (
    step_default_kernel,
    step_kernel,
    step_batch_kernel,
    run_chunk,
    mission_pre,
    mission_post,
    control_pre,
    control_post,
    plant_step,
)


def _marker_name() -> str:
    h = hashlib.sha256()
    for kernel in WARM_KERNELS:
        h.update(kernel_stamp(kernel).encode())
    return f"warm-{h.hexdigest()[:16]}"


#: The file whose presence says the kernels are compiled in :data:`CACHE_DIR`.
MARKER = CACHE_DIR / _marker_name()

#: The cold compile time of :func:`warm_up` measured on a quiet 2-core machine, s (130 s on
#: 2026-12-22: docs/benchmarks.md, ``benchmarks/bench_ab.py``): the CLI's estimate.
COLD_COMPILE_S = 130.0


def is_warm() -> bool:
    """Whether :func:`warm_up` completed with this install's cache folder."""
    return MARKER.exists()


def warm_up(batch: bool = False) -> float:
    """Compile (or load from the cache) the kernels of a run, of a control step, of a
    :class:`~.stepper.MissionStepper` and of a :class:`~.plant.Plant`.

    Args:
        batch: Also the parallel batch kernel (:meth:`NumbaController.step_batch`).

    Returns:
        Wall time taken, s.
    """
    t0 = time.perf_counter()
    mission = load_mission("paper-grasp")
    ctrl = NumbaController.from_mission(mission)
    q = np.asarray(mission.q0, dtype=np.float64)
    ctrl.step(q)
    ctrl.step(q, ctrl.targets, np.zeros(ctrl.m_total), np.ones(len(ctrl.tasks)))
    if batch:
        ctrl.step_batch(q[None, :])
    runner = NumbaRunner(mission)
    runner.advance(np.empty((2, runner.layout.width)))
    stepper, plant = MissionStepper(mission), Plant(mission)
    plant.advance(stepper.command(0.0, plant.q).zeta)
    MARKER.write_text(f"compiled in {time.perf_counter() - t0:.1f} s\n")
    return time.perf_counter() - t0


def main() -> None:
    """``python -m uvms.backends.numba.warm``: compile the kernels now (``make`` does it)."""
    print(f"uvms: compiled the fast path in {warm_up(batch=True):.1f} s (cache: {CACHE_DIR})")


if __name__ == "__main__":
    main()
