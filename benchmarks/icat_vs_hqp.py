"""How far iCAT and the pseudo-inverse methods are from the strict hierarchical QP.

Random problems (seeded, printed as Markdown tables for docs/control.md), four families:

A. consistent equality stacks, fully active, away from singularities;
B. conflicting stacks (more rows than DOF), unit-norm rows (so DAQP's row-normalised cost is
   the plain least squares of the pseudo-inverse methods);
C. stacks with a projected singular value in the damping zone (below epsilon = 0.05);
D. a joint-limit inequality row (level 1) against an equality task that drives the joint
   out (level 2): iCAT with the activation and back-inside reference of
   :mod:`uvms.control.activation`, the switching methods with :func:`row_switch`, the HQP
   with the velocity inequality ``J zeta <= k (upper - sigma)``;
E. D in closed loop (``sigma += dt zeta``, dt = 0.01 s, 20 s): how close the joint gets to
   its limit, where it settles, how often the switch flips, and the largest change of the
   joint rate from one step to the next (a jump).

For A-C: the relative distance ``||zeta - zeta_hqp|| / ||zeta_hqp||`` (median, 90th
percentile, max); how often the task errors ``||J_k zeta - v_k||`` are lexicographically worse
(or better) than the HQP's, i.e. at the first level where they differ by more than
``LEX_TOL (1 + ||v_k||)``; and the median of ``||zeta|| / ||zeta_hqp||``. Run::

    .venv/bin/python benchmarks/icat_vs_hqp.py
"""

from __future__ import annotations

import numpy as np

from uvms.control import BellDamping, task_priority
from uvms.control.activation import (
    inequality_activation,
    inequality_reference,
    row_switch,
)
from uvms.control.methods.hqp import HqpLevel, hqp_solve
from uvms.control.methods.icat import icat_increments

N_CASES = 500
#: Task errors closer than LEX_TOL (1 + ||v_k||) count as equal (DAQP's regularisation is 1e-8).
LEX_TOL = 1e-5
EPS = BellDamping().epsilon
METHODS = ("icat", "classical", "augmented", "paper")


def solve(method: str, Js: list, vs: list) -> np.ndarray:
    if method == "icat":
        return sum(icat_increments(Js, vs, [np.ones(J.shape[0]) for J in Js]))
    return task_priority(list(zip(Js, vs, strict=True)), method)


def projected_min_sv(Js: list) -> float:
    n = Js[0].shape[1]
    N = np.eye(n)
    worst = np.inf
    for k, J in enumerate(Js):
        worst = min(worst, float(np.linalg.svd(J @ N, compute_uv=False).min()))
        _, s, Vt = np.linalg.svd(np.vstack(Js[: k + 1]))
        r = int(np.count_nonzero(s > 1e-10))
        N = np.eye(n) - Vt[:r].T @ Vt[:r]
    return worst


def family(rng: np.random.Generator, kind: str) -> tuple[list, list]:
    n = 10
    while True:
        if kind == "B":
            sizes = [int(rng.integers(2, 6)) for _ in range(4)]
            if sum(sizes) <= n:
                continue
        else:
            sizes = [int(rng.integers(1, 4)) for _ in range(4)]
            if sum(sizes) > n:
                continue
        Js = [rng.normal(size=(m, n)) for m in sizes]
        if kind == "B":
            Js = [J / np.linalg.norm(J, axis=1, keepdims=True) for J in Js]
        if kind == "C":
            # make level 2 nearly dependent on level 1: a projected singular value ~1e-3..0.04
            Js[1][0] = Js[0][0] + rng.uniform(1e-3, 0.04) * rng.normal(size=n) / np.sqrt(n)
        vs = [rng.normal(size=J.shape[0]) for J in Js]
        smin = projected_min_sv(Js)
        if kind == "A" and smin < 2 * EPS:
            continue
        if kind == "C" and smin >= EPS:
            continue
        return Js, vs


def lexicographic(err: list[float], ref: list[float], vs: list) -> int:
    """+1 if the errors are lexicographically worse than the HQP's, -1 better, 0 equal."""
    for e, r, v in zip(err, ref, vs, strict=True):
        if abs(e - r) > LEX_TOL * (1.0 + float(np.linalg.norm(v))):
            return 1 if e > r else -1
    return 0


def table_abc() -> None:
    rng = np.random.default_rng(2024)
    print(
        "| family | method | distance median | p90 | max | lexicographically worse "
        "| better | norm ratio median |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for kind in ("A", "B", "C"):
        dist: dict[str, list[float]] = {m: [] for m in METHODS}
        order: dict[str, list[int]] = {m: [] for m in METHODS}
        norm: dict[str, list[float]] = {m: [] for m in METHODS}
        for _ in range(N_CASES):
            Js, vs = family(rng, kind)
            ref = hqp_solve([HqpLevel.equality(J, v) for J, v in zip(Js, vs, strict=True)])
            ref_err = [float(np.linalg.norm(J @ ref - v)) for J, v in zip(Js, vs, strict=True)]
            for m in METHODS:
                z = solve(m, Js, vs)
                dist[m].append(float(np.linalg.norm(z - ref) / max(np.linalg.norm(ref), 1e-12)))
                err = [float(np.linalg.norm(J @ z - v)) for J, v in zip(Js, vs, strict=True)]
                order[m].append(lexicographic(err, ref_err, vs))
                norm[m].append(float(np.linalg.norm(z) / max(np.linalg.norm(ref), 1e-12)))
        for m in METHODS:
            d = np.array(dist[m])
            o = np.array(order[m])
            print(
                f"| {kind} | {m} | {np.median(d):.1e} | {np.percentile(d, 90):.1e} | "
                f"{d.max():.1e} | {np.mean(o > 0):.0%} | {np.mean(o < 0):.0%} | "
                f"{np.median(norm[m]):.2f} |"
            )


def table_d() -> None:
    """A joint limit (level 1) against a task that needs the joint to move out (level 2)."""
    n, k_gain, upper, buffer = 10, 1.0, 1.0, 0.2
    lower = -np.inf
    print()
    print(
        "| margin / buffer | method | joint rate (row velocity) | HQP bound k (upper - sigma) "
        "| task error |"
    )
    print("|---:|---|---:|---:|---:|")
    J_row = np.zeros((1, n))
    J_row[0, 6] = 1.0
    J_task = J_row.copy()  # the task asks for joint rate 0.5 rad/s, towards the limit
    v_task = np.array([0.5])
    for frac in (1.5, 1.0, 0.75, 0.6, 0.5, 0.25, 0.1, 0.0, -0.1):
        sigma = upper - frac * buffer
        bound = k_gain * (upper - sigma)
        hqp = hqp_solve(
            [HqpLevel.inequality(J_row, upper=[bound]), HqpLevel.equality(J_task, v_task)]
        )
        a = inequality_activation([sigma], lower, upper, buffer)
        v_row = k_gain * (inequality_reference([sigma], lower, upper, buffer) - sigma)
        icat = sum(icat_increments([J_row, J_task], [v_row, v_task], [a, np.ones(1)]))
        rows = []
        for prev in (False, True):
            on = bool(row_switch(np.array([prev]), [sigma], lower, upper, buffer)[0])
            stack = ([(J_row, v_row)] if on else []) + [(J_task, v_task)]
            rows.append((f"classical, switch was {'on' if prev else 'off'}", stack))
        cases = [("hqp", hqp), (f"icat (a = {float(a[0]):.2f})", icat)]
        cases += [(name, task_priority(stack, "classical")) for name, stack in rows]
        for name, z in cases:
            print(
                f"| {frac:.2f} | {name} | {float((J_row @ z)[0]):+.3f} | {bound:+.3f} | "
                f"{float(np.linalg.norm(J_task @ z - v_task)):.3f} |"
            )


def closed_loop(method: str, steps: int = 2000, dt: float = 0.01) -> dict[str, float]:
    """The case of table D in closed loop: ``sigma += dt * zeta_joint`` from margin 2 b."""
    n, k_gain, upper, buffer = 10, 1.0, 1.0, 0.2
    lower = -np.inf
    J_row = np.zeros((1, n))
    J_row[0, 6] = 1.0
    v_task = np.array([0.5])
    sigma = upper - 2 * buffer
    on = np.array([False])
    prev = None
    out = {"min margin": np.inf, "switches": 0.0, "max step change": 0.0}
    for _ in range(steps):
        if method == "hqp":
            z = hqp_solve(
                [
                    HqpLevel.inequality(J_row, upper=[k_gain * (upper - sigma)]),
                    HqpLevel.equality(J_row, v_task),
                ]
            )
        elif method == "icat":
            a = inequality_activation([sigma], lower, upper, buffer)
            v_row = k_gain * (inequality_reference([sigma], lower, upper, buffer) - sigma)
            z = sum(icat_increments([J_row, J_row], [v_row, v_task], [a, np.ones(1)]))
        else:
            new = row_switch(on, [sigma], lower, upper, buffer)
            out["switches"] += float(new[0] != on[0])
            on = new
            v_row = k_gain * (inequality_reference([sigma], lower, upper, buffer) - sigma)
            stack = ([(J_row, v_row)] if on[0] else []) + [(J_row, v_task)]
            z = task_priority(stack, "classical")
        if prev is not None:
            out["max step change"] = max(out["max step change"], float(abs(z[6] - prev)))
        prev = float(z[6])
        sigma = sigma + dt * float(z[6])
        out["min margin"] = min(out["min margin"], upper - sigma)
    out["final margin"] = upper - sigma
    out["final joint rate"] = prev
    return out


def table_e() -> None:
    print()
    print(
        "| method | min margin / b | final margin / b | final joint rate | switches "
        "| largest change of the joint rate in one step |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    b = 0.2
    for method in ("hqp", "icat", "classical + row_switch"):
        r = closed_loop(method.split()[0])
        print(
            f"| {method} | {r['min margin'] / b:.3f} | {r['final margin'] / b:.3f} | "
            f"{r['final joint rate']:+.4f} | {int(r['switches'])} | {r['max step change']:.4f} |"
        )


if __name__ == "__main__":
    table_abc()
    table_d()
    table_e()
