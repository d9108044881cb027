"""A/B: the default path now against the old fast path (``uvms.fast`` at commit 75dda81).

A is this tree: ``uvms.Controller(...).solve(q)`` and ``uvms.simulate(mission)`` with their
default backend (compiled), and the compiled controller's flat call
``NumbaController.step(q)``. B is the fast path before the one-engine redesign (commit
``75dda81``, the last one with ``uvms.fast`` as the only compiled code): ``FastController.step(q)``
and ``simulate_fast(mission)``. B runs from a ``git worktree`` of that commit, made in a
temporary folder by this script (and removed at the end).

Each side runs in one long-lived subprocess with its own numba cache folder, which times a
batch of calls when asked and otherwise waits on its stdin. The pairs are interleaved finely:
for every round and case, one batch of A and one of B of the same number of calls (about
20 ms of control steps, 60 ms of missions), the order alternating, so the two batches of a
pair are a fraction of a second apart. On a shared machine whose speed changes from one
second to the next, that is what lets the per-pair ratio A / B cancel the change; the table
gives the median of the batch times and the median of the per-pair ratios, with its 95 %
confidence interval (distribution-free, from order statistics), of wall time and of process
CPU time.

Also the first-call times of each side: the cold compile (an empty ``NUMBA_CACHE_DIR``) and
the cache load (a fresh process on the filled cache), and, for A, where the cold compile goes
(numba's compile events per kernel, exclusive of the kernels it calls). Run::

    .venv/bin/python benchmarks/bench_ab.py [--quick] [--rounds N] [--old COMMIT]

Writes benchmarks/results/bench_ab.json (rendered into docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import RESULTS, ROOT, column, machine, machine_lines, table, write_results

OLD_COMMIT = "75dda81"
METHODS = ("paper", "augmented", "classical")
#: Tolerance of the issue's "no slowdown" (within 10 %).
SLOWDOWN_TOLERANCE = 1.10

#: The timing worker, one per side for the whole run: ``python -c WORKER side`` with the side's
#: src first on the path. It prints ``{"ready": [cases]}``, then answers each line it reads:
#: ``"calibrate CASE"`` with the seconds of one call (over about 50 ms of calls), ``"run CASE
#: N"`` with the wall and process-CPU seconds per call of N calls in a row, ``"quit"`` ends it.
#: Between requests it blocks on its stdin: the side that is not timing uses no CPU.
WORKER = r"""
import json, sys, time
import numpy as np
side = sys.argv[1]
from uvms import load_mission

mission = load_mission("paper-grasp")
q = np.array(mission.q0, dtype=float)
q[:3] = [0.5, 0.4, 0.2]
q[6:] = np.radians([10.0, 30.0, -40.0, 5.0])
tasks = [s.task for s in mission.tasks]
cases = {}
for method in %(methods)r:
    if side == "A":
        import uvms
        from uvms.backends.numba.controller import NumbaController
        ctrl = uvms.Controller(mission.robot, tasks, method, mission.damping, mission.weights)
        assert ctrl.backend == "numba"
        flat = NumbaController.from_mission(mission, method)
        cases[f"step_default/{method}"] = lambda c=ctrl: c.solve(q)
        cases[f"step_flat/{method}"] = lambda c=flat: c.step(q)
        cases[f"mission/{method}"] = lambda m=method: uvms.simulate(mission, m)
    else:
        from uvms.fast import FastController, simulate_fast
        fast = FastController.from_mission(mission, method)
        cases[f"step_default/{method}"] = lambda c=fast: c.step(q)
        cases[f"step_flat/{method}"] = lambda c=fast: c.step(q)
        cases[f"mission/{method}"] = lambda m=method: simulate_fast(mission, method=m)
for fn in cases.values():
    fn()
print(json.dumps({"ready": list(cases)}), flush=True)
for line in sys.stdin:
    words = line.split()
    if not words or words[0] == "quit":
        break
    fn = cases[words[1]]
    if words[0] == "calibrate":
        calls, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < 0.05:
            fn()
            calls += 1
        print(json.dumps({"call_s": (time.perf_counter() - t0) / calls}), flush=True)
    else:
        n = int(words[2])
        c0, t0 = time.process_time(), time.perf_counter()
        for _ in range(n):
            fn()
        t1, c1 = time.perf_counter(), time.process_time()
        print(json.dumps({"wall": (t1 - t0) / n, "cpu": (c1 - c0) / n}), flush=True)
"""

#: The length of one timed batch (each side times the same number of calls in a pair).
BATCH_S = {"step_default": 0.02, "step_flat": 0.02, "mission": 0.06}

#: First call: the warm-up of each side, timed in a fresh process (with the import), and for
#: side A numba's compile events. Prints one JSON line.
FIRST_CALL = r"""
import json, sys, time
t0 = time.perf_counter()
side = sys.argv[1]
from numba.core import event
with event.install_recorder("numba:compile") as rec:
    t1 = time.perf_counter()
    if side == "A":
        from uvms.backends.numba.warm import warm_up
        t2 = time.perf_counter()
        warm_up(batch=True)
    else:
        from uvms.fast import warm_up
        t2 = time.perf_counter()
        warm_up()
    t3 = time.perf_counter()
stack, incl, excl = [], {}, {}
for ts, ev in rec.buffer:
    fn = ev.data["dispatcher"].py_func
    name = fn.__module__ + "." + fn.__qualname__
    if ev.status == event.EventStatus.START:
        stack.append([name, ts, 0.0])
    else:
        name, start, child = stack.pop()
        dur = ts - start
        incl[name] = incl.get(name, 0.0) + dur
        excl[name] = excl.get(name, 0.0) + dur - child
        if stack:
            stack[-1][2] += dur
print(json.dumps({"import_s": t2 - t1 + (t1 - t0), "warm_s": t3 - t2, "total_s": t3 - t0,
                  "compiles": len(incl), "exclusive_s": excl}))
"""


def verdict(wall_ratio: float, cpu_ratio: float) -> str:
    """The issue's criterion on both ratios A / B: ``"no slowdown"`` when both are at most
    :data:`SLOWDOWN_TOLERANCE`, ``"SLOWER"`` when both exceed it, else ``"unresolved"`` (the
    wall and CPU medians disagree: the machine's load is larger than the effect)."""
    ok = [r <= SLOWDOWN_TOLERANCE for r in (wall_ratio, cpu_ratio)]
    return "no slowdown" if all(ok) else "SLOWER" if not any(ok) else "unresolved"


def median_interval(samples: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Distribution-free confidence interval of the median of ``samples``.

    The order statistics ``[x_(l), x_(n+1-l)]`` (1-based, sorted) hold the true median with
    probability ``P(l <= B <= n - l)``, ``B ~ Binomial(n, 1/2)``, whatever the distribution;
    ``l`` is the largest index whose coverage is at least ``level``. With five samples or
    fewer no ``l`` reaches 0.95 and the whole range is returned.

    Args:
        samples: The per-pair ratios, shape ``(n,)``, ``n >= 1``.
        level: The coverage wanted, in (0, 1).

    Returns:
        ``(low, high)``.
    """
    x = np.sort(np.asarray(samples, dtype=float))
    n = x.size
    pmf = [math.comb(n, k) / 2.0**n for k in range(n + 1)]
    best = 1
    for low in range(1, n // 2 + 1):
        if sum(pmf[low : n - low + 1]) >= level:
            best = low
    return float(x[best - 1]), float(x[n - best])


def side_env(src: Path, cache: Path) -> dict[str, str]:
    """The environment of a side's subprocess: ``src`` first on the path, its own numba cache
    folder, no display."""
    return {
        **os.environ,
        "PYTHONPATH": str(src),
        "NUMBA_CACHE_DIR": str(cache),
        "MPLBACKEND": "Agg",
    }


def run_py(code: str, src: Path, cache: Path, *args: str) -> dict[str, Any]:
    """Run ``code`` in a fresh interpreter with :func:`side_env`; return the JSON of its last
    output line."""
    proc = subprocess.run(
        [sys.executable, "-c", code, *args],
        env=side_env(src, cache),
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"worker failed ({src}):\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


class Side:
    """One side's timing worker (:data:`WORKER`), alive for the whole A/B."""

    def __init__(self, side: str, src: Path, cache: Path, log: Path) -> None:
        self.name = side
        self._err = log.open("w")
        self._proc = subprocess.Popen(
            [sys.executable, "-c", WORKER % {"methods": METHODS}, side],
            env=side_env(src, cache),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._err,
            text=True,
        )
        self._log = log
        self.cases: list[str] = self._read()["ready"]

    def _read(self) -> dict[str, Any]:
        assert self._proc.stdout is not None
        line = self._proc.stdout.readline()
        if not line:
            self._err.flush()
            tail = self._log.read_text()[-3000:]
            raise RuntimeError(f"worker {self.name} ended:\n{tail}")
        out: dict[str, Any] = json.loads(line)
        return out

    def ask(self, request: str) -> dict[str, Any]:
        """Send one request line; return the worker's answer."""
        assert self._proc.stdin is not None
        self._proc.stdin.write(request + "\n")
        self._proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        if self._proc.poll() is None and self._proc.stdin is not None:
            try:
                self._proc.stdin.write("quit\n")
                self._proc.stdin.close()
                self._proc.wait(timeout=30)
            except (OSError, subprocess.TimeoutExpired):
                self._proc.kill()
        self._err.close()


def interleaved(sides: dict[str, Side], rounds: int) -> dict[str, dict[str, list[float]]]:
    """Time every case in ``rounds`` pairs of batches, A then B or B then A in turn.

    Returns:
        ``{side: {case: [seconds per call, one per round]}}`` and ``"cpu:" + case`` for the
        process CPU time.
    """
    cases = sides["A"].cases
    calls = {}
    for case in cases:  # the same calls for both: the slower side's per-call time decides
        call_s = max(side.ask(f"calibrate {case}")["call_s"] for side in sides.values())
        calls[case] = max(1, round(BATCH_S[case.split("/")[0]] / call_s))
    out: dict[str, dict[str, list[float]]] = {"A": {}, "B": {}}
    for r in range(rounds):
        for c, case in enumerate(cases):
            for name in ("A", "B") if (r + c) % 2 == 0 else ("B", "A"):
                res = sides[name].ask(f"run {case} {calls[case]}")
                out[name].setdefault(case, []).append(res["wall"])
                out[name].setdefault("cpu:" + case, []).append(res["cpu"])
        if (r + 1) % 10 == 0 or r + 1 == rounds:
            print(f"  round {r + 1}/{rounds} done")
    return out


def old_worktree(commit: str, folder: Path) -> Path:
    """``git worktree add --detach folder commit``; returns its ``src``."""
    subprocess.run(
        ["git", "worktree", "add", "--detach", "--quiet", str(folder), commit],
        cwd=ROOT,
        check=True,
    )
    return folder / "src"


def remove_worktree(folder: Path) -> None:
    subprocess.run(["git", "worktree", "remove", "--force", str(folder)], cwd=ROOT, check=False)
    subprocess.run(["git", "worktree", "prune"], cwd=ROOT, check=False)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="11 rounds")
    parser.add_argument(
        "--rounds", type=int, default=None, help="A/B pairs of batches per case (default 61)"
    )
    parser.add_argument("--old", default=OLD_COMMIT, help="the old commit (default 75dda81)")
    parser.add_argument(
        "--no-cold",
        action="store_true",
        help="do not re-time the cold compile (the caches are still filled, untimed); keep the "
        "cold numbers of the last results file",
    )
    args = parser.parse_args(argv)
    rounds = args.rounds or (11 if args.quick else 61)

    info = machine()
    print("bench_ab: default path now (A) against uvms.fast at", args.old, "(B)")
    for line in machine_lines(info):
        print("  " + line)
    # SIGTERM (timeout, kill) exits through the finally below: the worktree is removed.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    tmp = Path(tempfile.mkdtemp(prefix="uvms-ab-"))
    old_tree = tmp / "old"
    notes: list[str] = []
    try:
        srcs = {"A": ROOT / "src", "B": old_worktree(args.old, old_tree)}
        caches = {side: tmp / f"cache-{side}" for side in srcs}
        first: dict[str, dict[str, Any]] = {}
        previous = RESULTS / "bench_ab.json"
        if args.no_cold and previous.exists():  # keep the last cold measurement, and say so
            old_res = json.loads(previous.read_text())
            for side, kept in old_res.get("first_call_raw", {}).items():
                if "cold" in kept:
                    first[side] = {"cold": kept["cold"]}
            if first:
                notes.append(
                    f"cold compile and compile times kept from the run of {old_res['date']} "
                    f"(load average {old_res['machine']['load_average_start']}; --no-cold)"
                )
        for side in ("A", "B"):
            if args.no_cold:  # the fresh cache still has to be filled: untimed
                run_py(FIRST_CALL, srcs[side], caches[side], side)
            else:
                cold = run_py(FIRST_CALL, srcs[side], caches[side], side)
                first[side] = {"cold": cold}
                print(f"  {side}: cold first call {cold['total_s']:.1f} s")
            load = run_py(FIRST_CALL, srcs[side], caches[side], side)
            first.setdefault(side, {})["load"] = load
            print(f"  {side}: cache load {load['total_s']:.2f} s")
        sides: dict[str, Side] = {}
        try:
            for side in ("A", "B"):
                sides[side] = Side(side, srcs[side], caches[side], tmp / f"worker-{side}.log")
            per_round = interleaved(sides, rounds)
        finally:
            for worker in sides.values():
                worker.close()
    finally:
        remove_worktree(old_tree)
        shutil.rmtree(tmp, ignore_errors=True)

    rows: list[dict[str, Any]] = []
    labels = {
        "step_default": ("control step", "uvms.Controller.solve", "FastController.step", 1e6, "us"),
        "step_flat": (
            "control step, flat call",
            "NumbaController.step",
            "FastController.step",
            1e6,
            "us",
        ),
        "mission": ("paper mission, 2500 steps", "uvms.simulate", "simulate_fast", 1e3, "ms"),
    }
    for case in per_round["A"]:
        if case.startswith("cpu:"):
            continue
        kind, method = case.split("/")
        what, a_name, b_name, scale, unit = labels[kind]
        a = np.array(per_round["A"][case]) * scale
        b = np.array(per_round["B"][case]) * scale
        ratio = float(np.median(a / b))
        low, high = median_interval(a / b)
        cpu_ratio = float(
            np.median(
                np.array(per_round["A"]["cpu:" + case]) / np.array(per_round["B"]["cpu:" + case])
            )
        )
        rows.append(
            {
                "case": f"{what} [{method}]",
                "unit": unit,
                "a": a_name,
                "a_median": float(np.median(a)),
                "b": b_name,
                "b_median": float(np.median(b)),
                "ratio": ratio,
                "ratio_low": low,
                "ratio_high": high,
                "cpu_ratio": cpu_ratio,
                "verdict": verdict(ratio, cpu_ratio),
            }
        )
    first_rows = []
    for side, label in (("A", "default path now"), ("B", f"uvms.fast at {args.old}")):
        f = first[side]
        first_rows.append(
            {
                "side": label,
                "cold": f["cold"]["total_s"] if "cold" in f else None,
                "compiles": f["cold"]["compiles"] if "cold" in f else None,
                "load": f["load"]["total_s"],
                "load_import": f["load"]["import_s"],
            }
        )
    kernel_rows = []
    if "cold" in first.get("A", {}):
        excl = first["A"]["cold"]["exclusive_s"]
        total = sum(excl.values())
        for name, s in sorted(excl.items(), key=lambda kv: -kv[1])[:12]:
            kernel_rows.append(
                {
                    "kernel": name.removeprefix("uvms.backends.numba."),
                    "s": s,
                    "share": 100.0 * s / total,
                }
            )
        notes.append(
            f"cold compile of A: {len(excl)} compiled functions, {total:.1f} s inside numba's "
            "compile events (exclusive times sum to it)"
        )
    tables = {
        "ab": table(
            [
                column("case", "case"),
                column("unit", "unit"),
                column("a", "A: now"),
                column("a_median", "A median", ".2f"),
                column("b", f"B: {args.old}"),
                column("b_median", "B median", ".2f"),
                column("ratio", "A / B (median of pairs)", ".3f"),
                column("ratio_low", "95 % interval of it, from", ".3f"),
                column("ratio_high", "to", ".3f"),
                column("cpu_ratio", "A / B, CPU time", ".3f"),
                column("verdict", "within 10 % (wall and CPU)"),
            ],
            rows,
        ),
        "first_call": table(
            [
                column("side", "side"),
                column("cold", "cold compile (s)", ".1f"),
                column("compiles", "functions compiled", ""),
                column("load", "cache load, fresh process (s)", ".2f"),
                column("load_import", "of which imports (s)", ".2f"),
            ],
            first_rows,
        ),
        "compile_kernels": table(
            [
                column("kernel", "function (A, cold)"),
                column("s", "compile s (exclusive)", ".2f"),
                column("share", "share %", ".1f"),
            ],
            kernel_rows,
        ),
    }
    notes.append(
        f"{rounds} pairs of batches per case, A B and B A in turn, interleaved case by case "
        f"(batches of about {BATCH_S['step_flat'] * 1e3:.0f} ms of steps, "
        f"{BATCH_S['mission'] * 1e3:.0f} ms of missions)"
    )
    for row in rows:
        print(
            f"  {row['case']}: A {row['a_median']:.2f} {row['unit']}, "
            f"B {row['b_median']:.2f} {row['unit']}, A/B {row['ratio']:.3f}"
        )
    write_results(
        "bench_ab",
        sys.argv[1:] if argv is None else argv,
        info,
        tables,
        notes,
        args.quick,
        extra={"first_call_raw": first},
    )


if __name__ == "__main__":
    main()
