"""Compare the three priority methods at one state of the paper's mission.

Runs the bundled ``paper-grasp`` mission, takes the state at t = 12 s (all four tasks assigned),
and prints, for each method: how far each task's achieved velocity is from the one it asked
for (||J_i zeta - v_i||), the largest interference of a lower task on a higher one
(max_{j<i} ||J_j dzeta_i||), and ||zeta||. Each task aims at its final target (step references).

Run: ``python examples/compare_methods_at_a_state.py``
"""

from __future__ import annotations

import numpy as np

import uvms

T_STATE_S = 12.0


def main() -> None:
    mission = uvms.load_mission("paper-grasp")
    result = uvms.simulate(mission)
    k = int(np.argmin(np.abs(result.log["t"] - T_STATE_S)))
    q = result.log.data[k, 1 : 1 + mission.robot.dof]
    tasks = [spec.task for spec in mission.tasks]
    controller = uvms.Controller(mission.robot, tasks, weights=mission.weights)
    stack = controller.stack(mission.robot.state(q))
    names = [t.name for t in tasks]
    print(f"state at t = {result.log['t'][k]:.2f} s of {mission.name}, W = mission weights\n")
    header = "| method | " + " | ".join(f"{n} error" for n in names)
    print(header + " | max interference on a higher task | norm of zeta |")
    print("|---" * (len(names) + 3) + "|")
    for method in uvms.METHODS:
        diag = uvms.priority_diagnostics(
            stack, method=method, damping=mission.damping, weights=mission.weights
        )
        errs = " | ".join(f"{t.error:.2e}" for t in diag.tasks)
        print(f"| {method} | {errs} | {diag.max_upper_interference():.2e} | {diag.zeta_norm:.3f} |")
    print()
    diag = uvms.priority_diagnostics(stack, method="paper", weights=mission.weights)
    print(diag.format_table(names))


if __name__ == "__main__":
    main()
