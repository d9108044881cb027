"""``uvms model [NAME|FILE]``: a robot model's summary."""

from __future__ import annotations

import click
import numpy as np

from uvms.model.loader import load_robot
from uvms.model.robot import Robot


def model_summary(robot: Robot, tol: float = 1e-9) -> str:
    """A text summary: DH table, mount, grasper pose at q = 0, grasper position Jacobian rank.

    The joints whose column of the grasper position Jacobian is zero (within ``tol``) at the zero
    configuration and at a few random ones are reported as not moving the grasper centre.
    """
    n = robot.n_joints
    lines = [f"robot: {robot.name}  ({n} joints, {robot.dof} DOF)"]
    if robot.description.strip():
        lines += ["", *("  " + s for s in robot.description.strip().splitlines())]
    lines += ["", "DH table (standard DH, eq. 2):"]
    lines.append(
        f"  {'link':<12}{'joint':<14}{'theta_off_deg':>14}{'d_mm':>10}{'a_mm':>10}{'alpha_deg':>11}"
    )
    for i, (off, d, a, alpha) in enumerate(robot.dh):
        lines.append(
            f"  L{i + 1:<11}{robot.joint_names[i]:<14}{np.degrees(off):>14.2f}{d * 1e3:>10.2f}"
            f"{a * 1e3:>10.2f}{np.degrees(alpha):>11.2f}"
        )
    m = robot.mount
    lines += ["", "mount BT_0 (frame 0 in the body frame):"]
    lines += [f"  [{' '.join(f'{v:9.4f}' for v in row)} ]" for row in m]
    q0 = np.zeros(robot.dof)
    pose = robot.grasper_pose(q0)
    lines += ["", "grasper pose IT_n at q = 0 (world frame, m):"]
    lines += [f"  [{' '.join(f'{v:9.4f}' for v in row)} ]" for row in pose]
    rng = np.random.default_rng(0)
    samples = [q0] + [
        np.concatenate(
            [rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3), rng.uniform(-np.pi, np.pi, n)]
        )
        for _ in range(8)
    ]
    col_norms = np.zeros(n)
    ranks = []
    for q in samples:
        J_arm = robot.grasper_position_jacobian(q)[:, 6:]
        col_norms = np.maximum(col_norms, np.linalg.norm(J_arm, axis=0))
        ranks.append(int(np.linalg.matrix_rank(J_arm, tol=1e-9)))
    J0 = robot.grasper_position_jacobian(q0)
    lines += [
        "",
        f"grasper position Jacobian (3 x {robot.dof}, eq. 28) at q = 0: rank "
        f"{np.linalg.matrix_rank(J0, tol=tol)} of 3",
        f"  arm columns only: rank {ranks[0]} at q = 0, at most {max(ranks)} over 8 random "
        f"configurations",
    ]
    moving = [robot.joint_names[i] for i in range(n) if col_norms[i] > tol]
    still = [robot.joint_names[i] for i in range(n) if col_norms[i] <= tol]
    idx = {name: i + 1 for i, name in enumerate(robot.joint_names)}
    lines.append(
        "  joints that move the grasper centre: "
        + (", ".join(f"theta_{idx[j]} ({j})" for j in moving) or "none")
    )
    lines.append(
        "  joints that do NOT move the grasper centre: "
        + (", ".join(f"theta_{idx[j]} ({j})" for j in still) or "none")
    )
    if still:
        lines.append("  (they only turn the grasper about its centre: a degenerate table)")
    return "\n".join(lines)


@click.command()
@click.argument("name_or_file", default="robcutt2")
def model(name_or_file: str) -> None:
    """Print a robot model's summary (a bundled NAME such as robcutt2, or a .toml FILE)."""
    click.echo(model_summary(load_robot(name_or_file)))
