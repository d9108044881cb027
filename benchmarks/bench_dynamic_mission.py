"""Wall time of the bluerov-grasp mission (25 s, 2,500 control steps) under the dynamic model
at 1 kHz inner steps (25,000 RK4 steps) on the compiled backend, against the kinematic run.

A measurement, not a test: medians of the loop's wall time (``summary["wall_time_s"]``, the
runner's own clock: no loading, no summary) over repeated runs, after one warm-up run.

Usage::

    python benchmarks/bench_dynamic_mission.py [--repeat 11]
"""

from __future__ import annotations

import argparse
import os
import statistics

import uvms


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


if __name__ == "__main__":
    main()
