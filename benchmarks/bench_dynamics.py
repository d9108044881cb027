"""Benchmark of the dynamic model: 25 s at 1 kHz (25,000 RK4 steps), compiled and reference.

The BlueROV2 Heavy with the Alpha 5 (tests/data/bluerov2_dynamics.toml, the test mount),
the low-level controller on, a current, a command that saturates the thrusters at first.
Everything is measured in one run, side by side; times are medians over many runs (with the
min and the interquartile range), ratios are against the NumPy reference measured in the
same run. The target of issue 13 is 100 ms for the 25,000 inner steps, compiled. The
dynamics are not wired into missions yet (no ``[dynamics]`` run in ``uvms.simulate``): this
times the compiled model's ``advance`` directly, as the mission loop would call it (2,500
control steps of 10 inner steps), and the kernel alone.

Run::

    .venv/bin/python benchmarks/bench_dynamics.py [--quick] [--cold]

``--quick``: fewer repeats. ``--cold``: also time the first call with an empty numba cache
(in a subprocess). ``--consistency``: instead, print the tracking error of the low-level
controller against the kinematic command as its bandwidth grows (docs/dynamics.md), the
scenario of ``tests/dynamics/test_integrate.py::tracking_errors`` run for 8 s with the
compiled twin.

Writes benchmarks/results/bench_dynamics.json (rendered into docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import column, machine, machine_lines, table, write_results

from uvms._config import read_toml, validate
from uvms.backends.numba.dynamics import NumbaDynamics
from uvms.dynamics import DynamicsModel, VelocityGains
from uvms.model.chain import Chain
from uvms.model.dynamics_params import DynamicsParams, DynamicsSchema, dynamics_from_schema
from uvms.model.rotations import roty, rotz

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "bluerov2_dynamics.toml"
TARGET_MS = 100.0
INNER = 25_000
DT = 0.01
N_INNER = 10


def _T(p: tuple[float, float, float], R: np.ndarray | None = None) -> np.ndarray:
    X = np.eye(4)
    if R is not None:
        X[:3, :3] = R
    X[:3, 3] = p
    return X


def build(with_arm: bool = True) -> DynamicsModel:
    """The benchmarked model (the chain and mount of tests/dynamics/conftest.py)."""
    data = read_toml(DATA)["dynamics"]
    params: DynamicsParams = dynamics_from_schema(validate(DynamicsSchema, data, str(DATA)))
    gains = VelocityGains.uniform(3.0)
    if not with_arm:
        return DynamicsModel(replace(params, arm_links=(), servos=None), gains)
    fixed = np.array(
        [
            _T((0.0, 0.0, 0.014)),
            _T((-0.02, 0.0, 0.033)),
            _T((-0.04, 0.0, -0.1453), rotz(np.pi)),
            _T((0.02, 0.0, 0.033), rotz(2.09439)),
            _T((0.0, 0.0, 0.09975)),
        ]
    )
    axes = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
    chain = Chain(fixed=fixed, axes=axes, offsets=np.zeros(4))
    return DynamicsModel(params, gains, chain=chain, mount=_T((0.25, 0.0, 0.15), roty(np.pi / 2)))


def measure(fn: Callable[[], object], repeats: int) -> np.ndarray:
    """Wall times (s) of ``repeats`` calls of ``fn`` after one warm-up call."""
    return measure_wall_cpu(fn, repeats)[0]


def measure_wall_cpu(fn: Callable[[], object], repeats: int) -> tuple[np.ndarray, np.ndarray]:
    """Wall and process CPU times (s) of ``repeats`` calls of ``fn`` after a warm-up call."""
    fn()
    wall = np.empty(repeats)
    cpu = np.empty(repeats)
    for i in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall[i] = time.perf_counter() - t0
        cpu[i] = time.process_time() - c0
    return wall, cpu


def cold_start() -> float:
    """Seconds of the first call in a fresh interpreter with an empty numba cache."""
    here = str(Path(__file__).resolve().parent)
    code = (
        f"import sys, time; sys.path.insert(0, {here!r}); t0 = time.perf_counter();"
        "import bench_dynamics as b; from uvms.backends.numba.dynamics import NumbaDynamics;"
        "import numpy as np; m = b.build(); nb = NumbaDynamics(m);"
        "x = m.initial_state(np.zeros(10)); nb.advance(x, np.zeros(10), np.zeros(3), 0.01, 10);"
        "print(time.perf_counter() - t0)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
    return float(out.stdout.strip().splitlines()[-1])


def _tracking(
    model: DynamicsModel, amplitude: float, seconds: float, bandwidth: float
) -> tuple[float, float]:
    """RMS of nu - nu_cmd at the control times, and the smallest allocation scale."""
    from uvms.dynamics import inner_steps

    twin = NumbaDynamics(model)
    x = model.initial_state(np.zeros(10))
    nxt = np.empty_like(x)
    diag = np.empty(model.n_thrusters + 13)
    current = np.array([0.15, -0.1, 0.05])
    n_inner = max(2, inner_steps(DT, min(0.005, 0.2 / bandwidth)))
    sq = []
    scale = 1.0
    shape = np.array([0.3, 0.1, -0.1, 0.0, 0.0, 0.2]) * amplitude
    for k in range(round(seconds / DT)):
        t = k * DT
        nu_cmd = shape * np.sin(2 * np.pi * t / 4.0)
        joints_cmd = np.array([0.3, -0.3, 0.2, 0.4]) * np.cos(2 * np.pi * t / 3.0)
        cmd = np.concatenate([nu_cmd, joints_cmd])
        twin.advance_into(x, cmd, current, np.zeros(6), DT, n_inner, nxt, diag)
        x, nxt = nxt, x
        sq.append(np.sum((x[7:13] - nu_cmd) ** 2))
        scale = min(scale, diag[model.n_thrusters])
    return float(np.sqrt(np.mean(sq))), scale


def consistency(seconds: float = 8.0) -> None:
    """RMS of nu - nu_cmd at the control times against the bandwidth (docs/dynamics.md).

    A sinusoidal body-velocity command (0.3 m/s surge amplitude, period 4 s; and joint-rate
    commands) held over each 10 ms control step, an unknown current of (0.15, -0.1, 0.05)
    m/s, the Alpha 5 moving: with unlimited thrust, with the T200 limits of the file, and
    with the T200 limits for a command three times larger.
    """
    base = build()
    big = tuple(replace(t, max_forward=1e6, max_reverse=1e6) for t in base.params.thrusters)
    unlimited = replace(base.params, thrusters=big)
    print(
        "| w (rad/s): K_p = 2w, K_i = w^2 | unlimited thrust | T200 limits | T200, command x3 "
        "(smallest scale) |"
    )
    print("|---|---|---|---|")
    for w in [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0]:
        gains = VelocityGains.uniform(w, 1.0)
        cells = []
        for params, amplitude in ((unlimited, 1.0), (base.params, 1.0), (base.params, 3.0)):
            model = DynamicsModel(params, gains, chain=base.chain, mount=base.mount)
            cells.append(_tracking(model, amplitude, seconds, w))
        print(
            f"| {w:g} | {cells[0][0]:.2e} | {cells[1][0]:.2e} | {cells[2][0]:.2e} "
            f"({cells[2][1]:.2f}) |"
        )


def main() -> None:
    """Run the benchmark and print a Markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--cold", action="store_true", help="time the cold first call")
    parser.add_argument("--consistency", action="store_true", help="tracking error table")
    args = parser.parse_args()
    if args.consistency:
        consistency()
        return
    repeats = 7 if args.quick else 31
    info = machine()
    print("bench_dynamics: 25 s at 1 kHz of the BlueROV2 Heavy + Alpha 5")
    for line in machine_lines(info):
        print("  " + line)

    model = build()
    twin = NumbaDynamics(model)
    x0 = model.initial_state(np.zeros(10))
    u = np.array([0.5, 0.2, -0.1, 0.0, 0.0, 0.3, 0.2, -0.2, 0.3, 0.1])
    c = np.array([0.2, -0.1, 0.05])
    w = np.zeros(6)
    out = np.empty_like(x0)
    diag = np.empty(model.n_thrusters + 13)

    def kernel_once() -> None:  # 25,000 inner steps in one call
        twin.advance_into(x0, u, c, w, INNER * 0.001, INNER, out, diag)

    def control_loop_unchecked() -> None:  # 2,500 control steps of 10 inner steps
        x = x0.copy()
        nxt = np.empty_like(x)
        for _ in range(INNER // N_INNER):
            twin.advance_into(x, u, c, w, DT, N_INNER, nxt, diag)
            x, nxt = nxt, x

    def control_loop_checked() -> None:  # the same through advance() (checks, Diagnostics)
        x = x0
        for _ in range(INNER // N_INNER):
            x, _ = twin.advance(x, u, c, DT, N_INNER)

    ref_steps = 250  # control steps of the reference: 2,500 inner steps, scaled by 10

    def reference() -> None:
        x = x0
        for _ in range(ref_steps):
            x, _ = model.advance(x, u, c, DT, N_INNER)

    vehicle = build(with_arm=False)
    vtwin = NumbaDynamics(vehicle)
    xv = vehicle.initial_state(np.zeros(6))
    outv = np.empty_like(xv)
    diagv = np.empty(vehicle.n_thrusters + 13)

    def kernel_vehicle_only() -> None:
        vtwin.advance_into(xv, u[:6], c, w, INNER * 0.001, INNER, outv, diagv)

    rows = []
    cpus: list[float] = []
    for name, fn, reps, scale in [
        ("compiled kernel, one call of 25,000 inner steps", kernel_once, repeats, 1.0),
        ("compiled, 2,500 control steps via advance_into", control_loop_unchecked, repeats, 1.0),
        ("compiled, 2,500 control steps via advance (checked)", control_loop_checked, 11, 1.0),
        ("compiled kernel, vehicle without arm", kernel_vehicle_only, repeats, 1.0),
        ("NumPy reference (2,500 inner steps x 10)", reference, 3 if args.quick else 5, 10.0),
    ]:
        wall, cpu = measure_wall_cpu(fn, reps)
        rows.append((name, wall * scale))
        cpus.append(float(np.median(cpu)) * scale)
    ref_median = float(np.median(rows[-1][1]))

    out_rows = []
    for name, t in rows:
        q1, q3 = np.percentile(t, [25, 75])
        out_rows.append(
            {
                "case": name,
                "median": 1e3 * float(np.median(t)),
                "min": 1e3 * float(t.min()),
                "iqr": 1e3 * float(q3 - q1),
                "cpu": 1e3 * cpus[len(out_rows)],
                "speedup": ref_median / float(np.median(t)),
            }
        )
        print(f"  {name}: median {out_rows[-1]['median']:.1f} ms")
    kernel_median = out_rows[0]["median"]
    kernel_cpu = out_rows[0]["cpu"]
    notes = [
        f"repeats: {repeats} (the reference: 250 control steps, times x10)",
        f"target: 25,000 inner steps in at most {TARGET_MS:.0f} ms compiled: wall "
        + ("met" if kernel_median <= TARGET_MS else "NOT met")
        + f" ({kernel_median:.1f} ms median, {kernel_median / INNER * 1e3:.2f} us per RK4 step),"
        " CPU "
        + ("met" if kernel_cpu <= TARGET_MS else "NOT met")
        + f" ({kernel_cpu:.1f} ms median: the time without waiting for a core)",
    ]
    if args.cold:
        notes.append(
            f"cold first call (empty numba cache, fresh interpreter): {cold_start():.1f} s"
        )
    tables = {
        "dynamics": table(
            [
                column("case", "25 s at 1 kHz (25,000 inner steps)"),
                column("median", "median ms", ".1f"),
                column("min", "min ms", ".1f"),
                column("iqr", "IQR ms", ".1f"),
                column("cpu", "CPU ms (median)", ".1f"),
                column("speedup", "x faster than reference", ".0f"),
            ],
            out_rows,
        )
    }
    write_results("bench_dynamics", sys.argv[1:], info, tables, notes, args.quick)


if __name__ == "__main__":
    main()
