"""Benchmark of the control step and of the paper's mission on the default path, with mink/pink.

The default path is what a user gets without asking: ``uvms.Controller(...)`` and
``uvms.simulate(mission)`` with ``backend="auto"``, i.e. the compiled (numba) backend. Beside
it, in the same run: the compiled controller's flat call (``NumbaController.step``), its
parallel batch, the NumPy reference (``backend="numpy"``) and one mink / pink differential-IK
step (benchmarks/baselines.py; skipped with a note when not installed). Run::

    .venv/bin/python benchmarks/bench_step.py [--quick]

Writes benchmarks/results/bench_step.json (rendered into docs/benchmarks.md by
benchmarks/tables.py).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import (
    column,
    cpu_time,
    machine,
    machine_lines,
    measure,
    print_tables,
    stats_us,
    table,
    write_results,
)

import uvms
from uvms import Controller, load_mission, simulate
from uvms.backends.numba.controller import NumbaController
from uvms.backends.numba.warm import warm_up

#: The methods with a compiled step ("hqp" runs on the NumPy reference only).
COMPILED_METHODS = ("paper", "augmented", "classical", "icat")
BATCH = 2000
TARGET_MISSION_MS = 30.0


def benchmark_state() -> tuple[Any, np.ndarray, np.ndarray]:
    """``(mission, q, Q)``: the paper mission, a generic state and a batch around it."""
    mission = load_mission("paper-grasp")
    q = np.array(mission.q0, dtype=float)
    q[:3] = [0.5, 0.4, 0.2]
    q[6:] = np.radians([10.0, 30.0, -40.0, 5.0])
    rng = np.random.default_rng(0)
    Q = np.tile(q, (BATCH, 1)) + rng.normal(0.0, 0.2, (BATCH, len(q)))
    return mission, q, Q


def baselines(repeats: int) -> tuple[list[dict[str, Any]], dict[str, float], list[str]]:
    """mink and pink rows, their medians (us) by name, and notes (versions, skips)."""
    rows: list[dict[str, Any]] = []
    medians: dict[str, float] = {}
    notes: list[str] = []
    import baselines as bl

    for name, builder in (("mink", bl.mink_step), ("pink", bl.pink_step)):
        try:
            solve, update_solve, version = builder()
        except Exception as exc:  # an optional package missing or broken: say so, go on
            notes.append(f"{name} skipped: {type(exc).__name__}: {exc}")
            continue
        s = stats_us(measure(solve, repeats=repeats))
        medians[name] = s["median"]
        rows.append({"op": f"{name}.solve_ik (daqp), kinematics up to date", **s})
        s2 = stats_us(measure(update_solve, repeats=repeats))
        rows.append({"op": f"{name} update(q) + solve_ik", **s2})
        notes.append(version)
    return rows, medians, notes


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args(argv)
    repeats = 7 if args.quick else 21

    info = machine()
    print(f"uvms {uvms.__version__}: bench_step")
    for line in machine_lines(info):
        print("  " + line)
    warm_up(batch=True)
    mission, q, Q = benchmark_state()
    tasks = [s.task for s in mission.tasks]

    base_rows, base, notes = baselines(repeats)
    mink = base.get("mink")

    step_rows: list[dict[str, Any]] = []
    for method in COMPILED_METHODS:
        default = Controller(mission.robot, tasks, method, mission.damping, mission.weights)
        assert default.backend == "numba", default.backend_note  # the default path is compiled
        ref = Controller(
            mission.robot, tasks, method, mission.damping, mission.weights, backend="numpy"
        )
        flat = NumbaController.from_mission(mission, method)
        s_ref = stats_us(measure(lambda c=ref: c.solve(q), 0.05, max(5, repeats // 2)))
        cases = [
            ("uvms.Controller.solve (default backend)", lambda c=default: c.solve(q), 20000),
            ("NumbaController.step (flat arrays)", lambda c=flat: c.step(q), 20000),
        ]
        for op, fn, n in cases:
            s = stats_us(measure(fn, repeats=repeats))
            step_rows.append(
                {
                    "method": method,
                    "op": op,
                    **s,
                    "cpu": 1e6 * cpu_time(fn, n),
                    "vs_numpy": s_ref["median"] / s["median"],
                    "per_mink": None if mink is None else s["median"] / mink,
                }
            )
        s = stats_us(measure(lambda c=flat: c.step_batch(Q), repeats=repeats) / BATCH)
        step_rows.append(
            {
                "method": method,
                "op": f"NumbaController.step_batch, per state (B = {BATCH})",
                **s,
                "cpu": 1e6 * cpu_time(lambda c=flat: c.step_batch(Q), 5) / BATCH,
                "vs_numpy": s_ref["median"] / s["median"],
                "per_mink": None if mink is None else s["median"] / mink,
            }
        )
        step_rows.append(
            {
                "method": method,
                "op": "NumPy reference Controller.solve",
                **s_ref,
                "cpu": None,
                "vs_numpy": 1.0,
                "per_mink": None if mink is None else s_ref["median"] / mink,
            }
        )

    # The mission alone (no figures). The reference runs its first 250 steps, scaled to 2501.
    short = replace(mission, duration=250 * mission.dt)
    mission_rows: list[dict[str, Any]] = []
    for method in COMPILED_METHODS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t_ref = measure(lambda m=method: simulate(short, m, backend="numpy"), 0.0, 2)
        t_ref = t_ref * (mission.steps + 1) / (short.steps + 1)
        fn = lambda m=method: simulate(mission, m)  # noqa: E731 - the default backend
        assert simulate(mission, method).summary["backend"] == "numba"
        t = measure(fn, 0.0, repeats)
        s = {k: v / 1e3 for k, v in stats_us(t).items()}  # ms
        mission_rows.append(
            {
                "method": method,
                "op": f"uvms.simulate (default backend), {mission.steps} steps",
                **s,
                "cpu": 1e3 * cpu_time(fn, 3),
                "vs_numpy": float(np.median(t_ref)) / float(np.median(t)),
            }
        )
        mission_rows.append(
            {
                "method": method,
                "op": "NumPy reference (250 steps, scaled)",
                **{k: v / 1e3 for k, v in stats_us(t_ref).items()},
                "cpu": None,
                "vs_numpy": 1.0,
            }
        )

    targets: list[dict[str, Any]] = []
    labels = {"uvms.Controller": "default step", "NumbaController.step (": "flat step"}
    for row in step_rows:
        label = next((v for k, v in labels.items() if row["op"].startswith(k)), None)
        if label is not None and mink is not None:
            targets.append(
                {
                    "target": f"[{row['method']}] {label} <= mink solve_ik / 10",
                    "limit": mink / 10.0,
                    "measured": row["median"],
                    "unit": "us",
                    "met": "met" if row["median"] <= mink / 10.0 else "NOT met",
                }
            )
    for row in mission_rows:
        if row["op"].startswith("uvms.simulate"):
            targets.append(
                {
                    "target": f"[{row['method']}] default mission (2500 steps)",
                    "limit": TARGET_MISSION_MS,
                    "measured": row["median"],
                    "unit": "ms",
                    "met": "met" if row["median"] <= TARGET_MISSION_MS else "NOT met",
                }
            )

    stat_cols = [
        column("median", "median", ".2f"),
        column("p10", "p10", ".2f"),
        column("p90", "p90", ".2f"),
        column("cpu", "CPU per call", ".2f"),
    ]
    tables = {
        "baselines": table(
            [column("op", "baseline (us)"), *stat_cols[:3]],
            base_rows,
        ),
        "step": table(
            [
                column("method", "method"),
                column("op", "control step (us)"),
                *stat_cols,
                column("vs_numpy", "x faster than NumPy", ".0f"),
                column("per_mink", "/ mink", ".3f"),
            ],
            step_rows,
        ),
        "mission": table(
            [
                column("method", "method"),
                column("op", "paper mission (ms)"),
                *stat_cols,
                column("vs_numpy", "x faster than NumPy", ".0f"),
            ],
            mission_rows,
        ),
        "targets": table(
            [
                column("target", "target"),
                column("limit", "limit", ".2f"),
                column("measured", "measured (median)", ".2f"),
                column("unit", "unit"),
                column("met", "verdict"),
            ],
            targets,
        ),
    }
    print_tables(tables)
    write_results(
        "bench_step", sys.argv[1:] if argv is None else argv, info, tables, notes, args.quick
    )


if __name__ == "__main__":
    main()
