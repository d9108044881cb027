"""Benchmark of the control step and of the paper's mission: NumPy reference, uvms.fast, mink, pink.

Everything is measured in one run, side by side. Run (see docs/benchmarks.md)::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python benchmarks/bench_step.py

Options: ``--quick`` (fewer repeats), ``--no-cold`` (skip the cold-compile measurement, which
compiles every kernel from scratch in a subprocess with an empty numba cache).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
import timeit
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import uvms
from uvms import Controller, load_mission, simulate
from uvms.control import METHODS
from uvms.fast import FastController, simulate_fast, warm_up

Row = dict[str, Any]
BATCH = 2000
TARGET_BATCH_US = 3.0
TARGET_MISSION_MS = 30.0


def machine() -> list[str]:
    """Lines describing the machine and the numerical libraries."""
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    lines = [
        f"cpu: {cpu}; nproc: {os.cpu_count()}; load average: {os.getloadavg()}",
        f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
        f"numba threads {numba.get_num_threads()} ({numba.threading_layer() if False else ''})",
        "OPENBLAS_CORETYPE="
        f"{os.environ.get('OPENBLAS_CORETYPE', '<unset>')}, "
        f"OPENBLAS_L2_SIZE={os.environ.get('OPENBLAS_L2_SIZE', '<unset>')}",
    ]
    try:
        from threadpoolctl import threadpool_info

        for info in threadpool_info():
            lines.append(
                f"threadpoolctl: {info.get('internal_api')} {info.get('version')} "
                f"core={info.get('architecture')} threads={info.get('num_threads')}"
            )
    except ImportError:
        lines.append("threadpoolctl: not installed (pip install threadpoolctl to see the kernel)")
    return lines


def measure(fn: Callable[[], Any], target_s: float = 0.02, repeats: int = 15) -> np.ndarray:
    """Per-call times (s) of ``fn``: ``repeats`` timeit batches of about ``target_s`` each."""
    fn()  # warm-up
    t1 = timeit.timeit(fn, number=1)
    number = max(1, int(target_s / max(t1, 1e-7)))
    return np.array(timeit.repeat(fn, number=number, repeat=repeats)) / number


def cpu_time(fn: Callable[[], Any], number: int) -> float:
    """Process CPU time (s, all threads) per call of ``fn``: what the call costs when it does
    not wait for a core (this machine is shared; the wall-clock medians include the waits)."""
    fn()
    t0 = time.process_time()
    for _ in range(number):
        fn()
    return (time.process_time() - t0) / number


def first_call_times(cold: bool) -> tuple[float | None, float]:
    """``(cold compile, cache load)`` time of :func:`uvms.fast.warm_up`, in fresh processes."""
    code = "from uvms.fast import warm_up; print(warm_up())"
    cold_s = None
    if cold:
        with tempfile.TemporaryDirectory() as tmp:
            env = {**os.environ, "NUMBA_CACHE_DIR": tmp}
            out = subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
            )
            cold_s = float(out.stdout.strip().splitlines()[-1])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return cold_s, float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--no-cold", action="store_true", help="skip the cold-compile timing")
    args = parser.parse_args()
    repeats = 7 if args.quick else 15

    print(f"uvms {uvms.__version__} benchmark")
    for line in machine():
        print("  " + line)
    cold_s, load_s = first_call_times(not args.no_cold)
    print(
        "  first call (uvms.fast.warm_up): "
        + (f"cold compile {cold_s:.1f} s, " if cold_s is not None else "")
        + f"cache load {load_s:.2f} s"
    )
    warm_up()

    mission = load_mission("paper-grasp")
    q = np.array(mission.q0, dtype=float)
    q[:3] = [0.5, 0.4, 0.2]
    q[6:] = np.radians([10.0, 30.0, -40.0, 5.0])
    rng = np.random.default_rng(0)
    Q = np.tile(q, (BATCH, 1)) + rng.normal(0.0, 0.2, (BATCH, len(q)))

    rows: list[Row] = []
    baselines: dict[str, float] = {}
    notes: list[str] = []
    for name, builder_name in (("mink", "mink_step"), ("pink", "pink_step")):
        try:
            import baselines as bl

            solve, update_solve, version = getattr(bl, builder_name)()
            t = measure(solve, repeats=repeats)
            baselines[name] = float(np.median(t))
            rows.append({"op": f"{name}.solve_ik (daqp), kinematics up to date", "t": t})
            rows.append(
                {"op": f"{name} update(q) + solve_ik", "t": measure(update_solve, repeats=repeats)}
            )
            notes.append(version)
        except Exception as exc:
            notes.append(f"{name} skipped: {type(exc).__name__}: {exc}")

    step_ratio: dict[str, float] = {}
    for method in METHODS:
        tasks = [s.task for s in mission.tasks]
        ref = Controller(mission.robot, tasks, method, mission.damping, mission.weights)
        fast = FastController.from_mission(mission, method)
        t_ref = measure(lambda ref=ref: ref.solve(q), target_s=0.05, repeats=max(5, repeats // 2))
        t_fast = measure(lambda fast=fast: fast.step(q), repeats=repeats)
        t_batch = measure(lambda fast=fast: fast.step_batch(Q), repeats=repeats) / BATCH
        ref_med = float(np.median(t_ref))
        rows.append({"op": f"[{method}] NumPy reference Controller.solve", "t": t_ref})
        cpu_step = cpu_time(lambda fast=fast: fast.step(q), 20000)
        cpu_batch = cpu_time(lambda fast=fast: fast.step_batch(Q), 10) / BATCH
        rows.append(
            {"op": f"[{method}] FastController.step", "t": t_fast, "ref": ref_med, "cpu": cpu_step}
        )
        rows.append(
            {
                "op": f"[{method}] step_batch, per state (B={BATCH})",
                "t": t_batch,
                "ref": ref_med,
                "cpu": cpu_batch,
            }
        )
        step_ratio[method] = float(np.median(t_fast))
        step_ratio[method + "_batch"] = float(np.median(t_batch))

    # The mission: simulation alone, no figures. The reference is timed on its first 250 steps
    # and scaled to 2500 (it takes tens of seconds for the whole run).
    short = replace(mission, duration=250 * mission.dt)
    mission_ms: dict[str, float] = {}
    for method in METHODS:
        t_ref = measure(lambda m=method: simulate(short, method=m), target_s=0.0, repeats=2)
        t_ref = t_ref * (mission.steps + 1) / (short.steps + 1)
        t_fast = measure(lambda m=method: simulate_fast(mission, method=m), 0.0, repeats)
        rows.append({"op": f"[{method}] mission, NumPy simulate (x10 of 250 steps)", "t": t_ref})
        rows.append(
            {
                "op": f"[{method}] mission, simulate_fast (2500 steps)",
                "t": t_fast,
                "ref": float(np.median(t_ref)),
            }
        )
        rows[-1]["cpu"] = cpu_time(lambda m=method: simulate_fast(mission, method=m), 5)
        mission_ms[method] = float(np.median(t_fast)) * 1e3

    def fmt(t: float) -> str:
        if t >= 1e-3:
            return f"{t * 1e3:9.2f} ms"
        return f"{t * 1e6:9.2f} us"

    header = (
        f"{'operation':58s} {'median':>12s} {'p10 - p90':>25s} {'vs NumPy':>10s} "
        f"{'/mink':>8s} {'/pink':>8s} {'CPU':>12s}"
    )
    print()
    print(header)
    print("-" * len(header))
    for row in rows:
        t = row["t"]
        med = float(np.median(t))
        p10, p90 = np.percentile(t, [10, 90])
        vs_ref = f"{row['ref'] / med:9.0f}x" if "ref" in row else f"{'':10s}"
        is_step = "step" in row["op"] or ("solve" in row["op"] and "NumPy" in row["op"])
        vs_mink = f"{med / baselines['mink']:8.3f}" if "mink" in baselines and is_step else ""
        vs_pink = f"{med / baselines['pink']:8.3f}" if "pink" in baselines and is_step else ""
        cpu = fmt(row["cpu"]) if "cpu" in row else ""
        print(
            f"{row['op']:58s} {fmt(med):>12s} {fmt(p10) + ' - ' + fmt(p90):>25s} {vs_ref} "
            f"{vs_mink:>8s} {vs_pink:>8s} {cpu:>12s}"
        )
    print()
    for note in notes:
        print("  " + note)
    print(
        "  CPU: process time per call, all threads (batch: per state, sum over both threads);"
        " wall-clock columns include waiting for a core on this shared machine."
    )
    print("\nTargets (wall-clock medians):")
    if "mink" in baselines:
        limit = baselines["mink"] / 10.0
        for method in METHODS:
            t = step_ratio[method]
            verdict = "met" if t <= limit else f"NOT met ({t / limit:.2f}x the limit)"
            print(
                f"  step [{method}] {t * 1e6:.2f} us <= mink/10 = {limit * 1e6:.2f} us: {verdict}"
            )
    else:
        print("  step vs mink/10: mink not available")
    for method in METHODS:
        t = step_ratio[method + "_batch"] * 1e6
        verdict = "met" if t <= TARGET_BATCH_US else f"NOT met ({t / TARGET_BATCH_US:.2f}x)"
        print(f"  batch [{method}] {t:.2f} us/state <= {TARGET_BATCH_US} us: {verdict}")
    for method in METHODS:
        t = mission_ms[method]
        verdict = "met" if t <= TARGET_MISSION_MS else f"NOT met ({t / TARGET_MISSION_MS:.2f}x)"
        print(f"  mission [{method}] {t:.2f} ms <= {TARGET_MISSION_MS} ms: {verdict}")


if __name__ == "__main__":
    main()
