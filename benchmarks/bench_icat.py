"""Benchmark of iCAT (NumPy and compiled), the strict HQP (DAQP) and the saturation.

The problem is the paper's mission at one state of RobCutt II (10 DOF: 6 vehicle + 4 joints),
with its four tasks as four levels (heading 1 row, grasper position 3, roll-pitch 2, joint
configuration 4; 10 rows), the mission's weights W, and activations that are not all 1
(the joint level fading in: ``a = [1, 0.6, 0.3, 1]``). Everything is measured in one run,
side by side; the baseline is the NumPy ``task_priority(method="classical")`` on the same
stack. Times are medians (and 10th/90th percentiles) of per-call wall times over many
timeit batches, and the process CPU time per call (what a call costs when it does not wait
for a core on a shared machine). Run::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python benchmarks/bench_icat.py

Options: ``--quick`` (fewer repeats).

Second part, the speed targets of issue 11 (table ``vs_mink``): the whole control step with
inequality tasks, the joint limits as the highest-priority task and the velocity limits kept
(``saturate=True``), on the paper mission's tasks (10 DOF), against ``mink.solve_ik`` with its
``ConfigurationLimit`` and ``VelocityLimit`` on the 10-DOF problem of benchmarks/baselines.py
(the same joint ranges and rate limits), in the same run. Targets: the compiled "icat" step at
most 1/10 of mink's step, "hqp" no slower than mink's.

Writes benchmarks/results/bench_icat.json (rendered into docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from importlib.metadata import version
from pathlib import Path
from typing import Any

import daqp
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
from uvms import Controller, load_mission
from uvms.backends.numba.controller import NumbaController
from uvms.backends.numba.icat import icat_damping_code, icat_solve, icat_work_size, pack_levels
from uvms.backends.numba.saturation import saturate_levels as saturate_compiled
from uvms.control import task_priority
from uvms.control.methods.hqp import HqpLevel, hqp_solve
from uvms.control.methods.icat import DEFAULT_ETA, icat_increments
from uvms.control.pinv import make_metric
from uvms.control.saturation import saturate_levels
from uvms.tasks.joint_limits import JointLimits


def problem() -> tuple[list, list, list, object, object, np.ndarray]:
    """The benchmark stack: ``(J, v, a, metric, damping, velocity limits)``."""
    mission = load_mission("paper-grasp")
    q = np.array(mission.q0, dtype=float)
    q[:3] = [0.5, 0.4, 0.2]
    q[6:] = np.radians([10.0, 30.0, -40.0, 5.0])
    tasks = [spec.task for spec in mission.tasks]
    ctrl = Controller(mission.robot, tasks, weights=mission.weights)
    stack = ctrl.stack(mission.robot.state(q))
    Js = [J for J, _, _ in stack]
    vs = [v for _, v, _ in stack]
    acts = [np.ones(J.shape[0]) for J in Js]
    acts[-1] = np.array([1.0, 0.6, 0.3, 1.0])
    metric = make_metric(mission.weights, mission.robot.dof)
    limits = np.full(mission.robot.dof, 0.5)
    return Js, vs, acts, metric, mission.damping, limits


def versus_mink(repeats: int) -> tuple[list[dict[str, Any]], list[str]]:
    """The control step with inequality tasks (joint limits first, velocity limits kept)
    against mink's step with its configuration and velocity limits, in one run."""
    mission = load_mission("paper-grasp")
    robot = mission.robot
    q = np.array(mission.q0, dtype=float)
    q[:3] = [0.5, 0.4, 0.2]
    q[6:] = np.radians([10.0, 30.0, -40.0, 5.0])
    tasks = [JointLimits.from_robot(robot), *(spec.task for spec in mission.tasks)]
    rows: list[dict[str, Any]] = []
    notes: list[str] = []
    cases: list[tuple[str, Callable[[], Any]]] = []
    upper = np.asarray(robot.velocity_limits, dtype=float)
    lower = -upper
    zsat = np.empty(robot.dof)
    scales = np.empty(len(tasks))
    for method in ("icat", "paper", "hqp"):
        ctrl = Controller(robot, tasks, method, mission.damping, mission.weights, saturate=True)
        cases.append(
            (
                f"uvms.Controller.solve, {method}, saturate=True ({ctrl.backend})",
                lambda c=ctrl: c.solve(q),
            )
        )
        if method != "hqp":
            flat = NumbaController(robot, tasks, method, mission.damping, mission.weights)
            cases.append(
                (f"NumbaController.step, {method}, no saturation (numba)", lambda c=flat: c.step(q))
            )
            sat = NumbaController(
                robot, tasks, method, mission.damping, mission.weights, saturate=True
            )
            cases.append(
                (
                    f"NumbaController.step, {method}, saturate=True (one compiled call)",
                    lambda c=sat: c.step(q),
                )
            )

            def compiled_saturated(c: NumbaController = flat) -> None:
                incs = np.array(c.contributions(q))
                saturate_compiled(incs, len(incs), lower, upper, zsat, scales)

            cases.append(
                (
                    f"NumbaController.contributions + compiled saturate_levels, {method}",
                    compiled_saturated,
                )
            )
    mink_median = None
    try:
        import baselines as bl

        solve, _, note = bl.mink_step(robot.joint_limits, robot.joint_velocity_limits)
        plain, _, _ = bl.mink_step()
        notes.append(note + ": ConfigurationLimit + VelocityLimit on the 4 hinges")
        cases.insert(0, ("mink.solve_ik (daqp), no limits", plain))
        cases.insert(0, ("mink.solve_ik (daqp), ConfigurationLimit + VelocityLimit", solve))
    except Exception as exc:  # mink is optional: say why it is missing
        notes.append(f"mink skipped: {type(exc).__name__}: {exc}")
    for name, fn in cases:
        s = stats_us(measure(fn, repeats=repeats))
        number = max(1, int(0.2 / (1e-6 * s["median"])))
        if name.startswith("mink.solve_ik (daqp), Conf"):
            mink_median = s["median"]
        rows.append({"case": name, **s, "cpu": 1e6 * cpu_time(fn, number)})
    for row in rows:
        row["per_mink"] = None if mink_median is None else row["median"] / mink_median
    return rows, notes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args()
    repeats = 9 if args.quick else 31

    info = machine()
    print(f"uvms {uvms.__version__}, daqp {version('daqp')}: iCAT / HQP")
    for line in machine_lines(info):
        print("  " + line)
    Js, vs, acts, metric, damping, limits = problem()
    dof = Js[0].shape[1]
    Jt = [metric.to_tilde_jacobian(J) for J in Js]
    W = None if metric.c_t is None else metric.c_t.T @ metric.c_t
    print(f"  problem: {len(Js)} levels, rows {[J.shape[0] for J in Js]}, n = {dof}, {damping}")

    # compiled iCAT: packed once (the caller's job), then the solve alone
    J, v, a, offs = pack_levels(Jt, vs, acts)
    code, dp = icat_damping_code(damping)
    w = np.empty(icat_work_size(J.shape[0], dof))
    incs = np.empty((len(Js), dof))
    zt = np.empty(dof)

    def icat_fast() -> None:
        icat_solve(J, v, a, offs, len(Js), code, dp, DEFAULT_ETA, 1e-10, incs, zt, w, 0)

    lower, upper = -limits, limits
    zsat = np.empty(dof)
    scales = np.empty(len(Js))
    phys = np.array([metric.from_tilde(d) for d in icat_increments(Jt, vs, acts, damping)])

    def sat_fast() -> None:
        saturate_compiled(phys, len(Js), lower, upper, zsat, scales)

    eq_levels = [HqpLevel.equality(Jk, vk) for Jk, vk in zip(Js, vs, strict=True)]
    joint_rows = np.hstack([np.zeros((4, 6)), np.eye(4)])
    ineq_levels = [HqpLevel.inequality(joint_rows, -0.2 * np.ones(4), 0.2 * np.ones(4))]
    ineq_levels += eq_levels
    stack = list(zip(Js, vs, strict=True))
    H = np.eye(dof) if W is None else np.ascontiguousarray(W)
    A = np.ascontiguousarray(np.vstack(Js))
    rhs = np.concatenate(vs)
    bp = np.array([0, *np.cumsum([Jk.shape[0] for Jk in Js])], dtype=np.intc)
    sense = np.zeros(A.shape[0], dtype=np.intc)

    def daqp_raw() -> None:
        daqp.solve(H, np.zeros(dof), A, rhs, rhs, sense, break_points=bp, rho_soft=1e-8)

    cases = [
        ("classical, NumPy (baseline)", lambda: task_priority(stack, "classical", damping, W)),
        ("icat, NumPy reference", lambda: icat_increments(Jt, vs, acts, damping)),
        ("icat, compiled (icat_solve)", icat_fast),
        ("saturate_levels, NumPy", lambda: saturate_levels(list(phys), limits)),
        ("saturate_levels, compiled", sat_fast),
        ("hqp_solve, 4 equality levels", lambda: hqp_solve(eq_levels, None, metric)),
        ("hqp_solve, + velocity bounds", lambda: hqp_solve(eq_levels, (-limits, limits), metric)),
        ("hqp_solve, + joint inequality level", lambda: hqp_solve(ineq_levels, None, metric)),
        ("daqp.solve alone, 4 equality levels", daqp_raw),
    ]
    rows = []
    for name, fn in cases:
        st = stats_us(measure(fn, repeats=repeats))
        number = max(1, int(0.2 / (1e-6 * st["median"])))
        rows.append({"case": name, **st, "cpu": 1e6 * cpu_time(fn, number)})
    for row in rows:
        row["per_baseline"] = row["median"] / rows[0]["median"]
    vs_rows, notes = versus_mink(repeats)
    notes.insert(
        0,
        f"daqp {version('daqp')}; problem: {len(Js)} levels, rows "
        f"{[J.shape[0] for J in Js]}, n = {dof}",
    )
    targets = []
    mink_row = next(
        (r for r in vs_rows if r["case"].startswith("mink.solve_ik (daqp), Conf")), None
    )
    if mink_row is not None:
        mk = mink_row["median"]
        for label, prefix, limit in (
            (
                "compiled icat step (+ compiled saturation) <= mink / 10",
                "NumbaController.step, icat, saturate=True",
                mk / 10.0,
            ),
            ("uvms.Controller icat step <= mink / 10", "uvms.Controller.solve, icat", mk / 10.0),
            ("hqp step <= mink", "uvms.Controller.solve, hqp", mk),
        ):
            row = next(r for r in vs_rows if r["case"].startswith(prefix))
            targets.append(
                {
                    "target": label,
                    "limit": limit,
                    "measured": row["median"],
                    "verdict": "met" if row["median"] <= limit else "NOT met",
                }
            )
    stat_cols = [
        column("median", "median us", ".2f"),
        column("p10", "p10 us", ".2f"),
        column("p90", "p90 us", ".2f"),
        column("cpu", "CPU us per call", ".2f"),
    ]
    tables = {
        "solvers": table(
            [
                column("case", "case"),
                *stat_cols,
                column("per_baseline", "median / baseline", ".3f"),
            ],
            rows,
        ),
        "vs_mink": table(
            [
                column("case", "case (10 DOF, limits)"),
                *stat_cols,
                column("per_mink", "/ mink with limits", ".3f"),
            ],
            vs_rows,
        ),
        "targets": table(
            [
                column("target", "target"),
                column("limit", "limit us", ".2f"),
                column("measured", "measured us (median)", ".2f"),
                column("verdict", "verdict"),
            ],
            targets,
        ),
    }
    print_tables(tables)
    write_results("bench_icat", sys.argv[1:], info, tables, notes, args.quick)


if __name__ == "__main__":
    main()
