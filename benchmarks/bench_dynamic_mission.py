"""Wall time of the bluerov-grasp mission (25 s, 2,500 control steps) under the dynamic model
at 1 kHz inner steps (25,000 RK4 steps) on the compiled backend, against the kinematic run.

A measurement, not a test: medians of the loop's wall time (``summary["wall_time_s"]``, the
runner's own clock: no loading, no summary) over repeated runs, after one warm-up run. A third
row times the dynamics alone in the same conditions (``NumbaDynamics.advance_into``, 2,500
control steps of 10 RK4 steps under a constant command), so that a loaded machine's slowdown
shows in every row alike.

Usage::

    python benchmarks/bench_dynamic_mission.py [--repeat 11] [--quick]

Results: benchmarks/results/bench_dynamic_mission.json (rendered into docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import uvms
from uvms.backends.numba.dynamics import NumbaDynamics
from uvms.simulation.dynamic import dynamics_model

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import column, machine, machine_lines, table, write_results

#: Issue 13's target for the 25 s dynamic mission, ms.
TARGET_MS = 100.0


def kernel_ms(repeat: int) -> list[float]:
    """Wall times (ms) of the dynamics alone over the mission's 2,500 control steps."""
    mission = uvms.load_mission("bluerov-grasp").with_model("dynamic")
    model = dynamics_model(mission)
    x0 = model.initial_state(mission.q0)
    twin = NumbaDynamics(model)
    u = np.zeros(6 + model.n_joints)
    u[0] = 0.2
    c, w = np.zeros(3), np.zeros(6)
    diag = np.zeros(model.n_thrusters + 13)
    a, b = x0.copy(), np.empty_like(x0)
    twin.advance_into(a, u, c, w, mission.dt, mission.n_inner, b, diag)
    out = []
    for _ in range(repeat):
        a[:] = x0
        start = time.perf_counter()
        for _ in range(mission.steps):
            twin.advance_into(a, u, c, w, mission.dt, mission.n_inner, b, diag)
            a, b = b, a
        out.append(1e3 * (time.perf_counter() - start))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=11)
    parser.add_argument("--quick", action="store_true", help="5 repeats")
    args = parser.parse_args()
    repeat = 5 if args.quick else args.repeat
    info = machine()
    print("\n".join(machine_lines(info)))
    base = uvms.load_mission("bluerov-grasp")
    rows = []
    for model in ("kinematic", "dynamic"):
        mission = base.with_model(model)
        uvms.simulate(mission, backend="numba")  # compile or load the cache
        walls = [
            1e3 * uvms.simulate(mission, backend="numba").summary["wall_time_s"]
            for _ in range(repeat)
        ]
        inner = mission.steps * mission.n_inner if model == "dynamic" else 0
        rows.append({"case": model, "inner": f"{inner:,}", "walls": walls})
    rows.append({"case": "dynamics alone", "inner": "25,000", "walls": kernel_ms(repeat)})
    for row in rows:
        walls = row.pop("walls")
        row.update(median=statistics.median(walls), min=min(walls), max=max(walls))
        print(f"  {row['case']}: median {row['median']:.1f} ms (min {row['min']:.1f})")
    dynamic = rows[1]["median"]
    notes = [
        f"target: the 25 s dynamic mission (25,000 RK4 steps) in at most {TARGET_MS:.0f} ms "
        f"compiled: {'met' if dynamic <= TARGET_MS else 'NOT met'} ({dynamic:.1f} ms median)"
    ]
    tables = {
        "mission": table(
            [
                column("case", "bluerov-grasp, 25 s, compiled"),
                column("inner", "RK4 steps"),
                column("median", "median ms", ".1f"),
                column("min", "min ms", ".1f"),
                column("max", "max ms", ".1f"),
            ],
            rows,
        )
    }
    write_results("bench_dynamic_mission", sys.argv[1:], info, tables, notes, args.quick)


if __name__ == "__main__":
    main()
