"""Compiled fast path of the control step and of the mission loop (numba, cached on disk).

The NumPy code (:class:`uvms.Controller`, :func:`uvms.simulate`) is the reference; this
package reproduces it to round-off (tests/fast) and is 2-3 orders of magnitude faster
(docs/benchmarks.md). Entry points:

- :class:`FastController`: ``step(q, sigma_d, sigma_dot_d, active) -> zeta`` and
  ``step_batch(Q) -> Z`` (parallel over states);
- :func:`simulate_fast`: the whole mission, same :class:`~uvms.simulation.Result`;
- :func:`warm_up`: compile (or load from the cache) every kernel; returns the time taken.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from uvms.fast.mission import simulate_fast
from uvms.fast.step import SUPPORTED_TASKS, FastController

__all__ = ["SUPPORTED_TASKS", "FastController", "simulate_fast", "warm_up"]


def warm_up() -> float:
    """Compile or load from numba's cache every kernel, on the bundled paper mission.

    Returns:
        Wall time taken, s (the "first-call" time of the fast path).
    """
    from uvms.simulation.mission import load_mission

    t0 = time.perf_counter()
    mission = load_mission("paper-grasp")
    ctrl = FastController.from_mission(mission)
    q = np.asarray(mission.q0, dtype=np.float64)
    ctrl.step(q)
    ctrl.step(q, ctrl.targets, np.zeros(ctrl.m_total), np.ones(len(ctrl.tasks), dtype=bool))
    ctrl.step_batch(q[None, :])
    short = replace(mission, duration=mission.dt)
    simulate_fast(short)
    return time.perf_counter() - t0
