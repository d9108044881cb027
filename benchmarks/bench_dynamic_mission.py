"""Wall time of the bluerov-grasp mission (25 s, 2,500 control steps) under the dynamic model
at 1 kHz inner steps (25,000 RK4 steps) on the compiled backend, against the kinematic run.

A measurement, not a test: medians of the loop's wall time (``summary["wall_time_s"]``, the
runner's own clock: no loading, no summary) over repeated runs, after one warm-up run. A third
row times the dynamics alone in the same conditions (``NumbaDynamics.advance_into``, 2,500
control steps of 10 RK4 steps under a constant command), so that a loaded machine's slowdown
shows in every row alike.

Usage::

    python benchmarks/bench_dynamic_mission.py [--repeat 11]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import uvms
from uvms.backends.numba.dynamics import NumbaDynamics
from uvms.simulation.dynamic import DynamicPlant


def kernel_ms(repeat: int) -> list[float]:
    """Wall times (ms) of the dynamics alone over the mission's 2,500 control steps."""
    mission = uvms.load_mission("bluerov-grasp").with_model("dynamic")
    plant = DynamicPlant(mission)
    twin = NumbaDynamics(plant.model)
    u = np.zeros(6 + plant.model.n_joints)
    u[0] = 0.2
    c, w = np.zeros(3), np.zeros(6)
    diag = np.zeros(plant.model.n_thrusters + 13)
    a, b = plant.state.copy(), np.empty_like(plant.state)
    twin.advance_into(a, u, c, w, mission.dt, mission.n_inner, b, diag)
    out = []
    for _ in range(repeat):
        a[:] = plant.state
        start = time.perf_counter()
        for _ in range(mission.steps):
            twin.advance_into(a, u, c, w, mission.dt, mission.n_inner, b, diag)
            a, b = b, a
        out.append(1e3 * (time.perf_counter() - start))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=11)
    args = parser.parse_args()
    base = uvms.load_mission("bluerov-grasp")
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    print("| model | inner steps | median ms | min ms | max ms |")
    print("|---|---|---|---|---|")
    for model in ("kinematic", "dynamic"):
        mission = base.with_model(model)
        uvms.simulate(mission, backend="numba")  # compile or load the cache
        walls = [
            1e3 * uvms.simulate(mission, backend="numba").summary["wall_time_s"]
            for _ in range(args.repeat)
        ]
        inner = mission.steps * mission.n_inner if model == "dynamic" else 0
        print(
            f"| {model} | {inner:,} | {statistics.median(walls):.1f} | {min(walls):.1f} | "
            f"{max(walls):.1f} |"
        )
    walls = kernel_ms(args.repeat)
    print(
        f"| dynamics alone | 25,000 | {statistics.median(walls):.1f} | {min(walls):.1f} | "
        f"{max(walls):.1f} |"
    )


if __name__ == "__main__":
    main()
