"""Task 2, the grasper position (uvms.tasks.grasper_position): eq. (28) corrected."""

from __future__ import annotations

import numpy as np

from uvms import State
from uvms.tasks import GrasperPosition


def _S(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _R_B(rpy):
    roll, pitch, yaw = rpy
    c, s = np.cos, np.sin
    Rz = np.array([[c(yaw), -s(yaw), 0], [s(yaw), c(yaw), 0], [0, 0, 1]])
    Ry = np.array([[c(pitch), 0, s(pitch)], [0, 1, 0], [-s(pitch), 0, c(pitch)]])
    Rx = np.array([[1, 0, 0], [0, c(roll), -s(roll)], [0, s(roll), c(roll)]])
    return Rz @ Ry @ Rx


def _explicit(robot, q):
    """Grasper position and erratum-6 Jacobian built from the robot's public pieces."""
    R_B = _R_B(q[3:6])
    R_B0, r_B0 = robot.mount[:3, :3], robot.mount[:3, 3]
    R_0 = R_B @ R_B0
    r_0e = robot.arm_transform(q[6:])[:3, 3]
    J_pos_man = robot.arm_jacobian(q[6:])[:3]
    position = q[:3] + R_B @ r_B0 + R_0 @ r_0e
    J = np.hstack([R_B, -_S(R_B @ r_B0 + R_0 @ r_0e) @ R_B, R_0 @ J_pos_man])
    return position, J


def _printed(robot, q):
    """Eq. (28) exactly as printed: [R_B, -(S(R_B r_B0) + S(R_0 r_0e)), J_pos,man]."""
    R_B = _R_B(q[3:6])
    R_0 = R_B @ robot.mount[:3, :3]
    r_0e = robot.arm_transform(q[6:])[:3, 3]
    middle = -(_S(R_B @ robot.mount[:3, 3]) + _S(R_0 @ r_0e))
    return np.hstack([R_B, middle, robot.arm_jacobian(q[6:])[:3]])


def test_grasper_position_value_is_forward_kinematics_eq3(grid):
    task = GrasperPosition([0.0, 0.0, 0.0])
    for q, state in zip(grid.q, grid.states, strict=True):
        expected, _ = _explicit(grid.robot, q)
        np.testing.assert_allclose(task.value(state), expected, rtol=0, atol=1e-13)


def test_grasper_position_jacobian_matches_central_differences_along_body_motions(grid, fd):
    task = GrasperPosition([0.0, 0.0, 0.0])
    numeric = grid.central(task.value)
    fd.assert_close(grid.analytic(task.jacobian), numeric, 1e-8, "grasper_position J vs FD")


def test_grasper_position_jacobian_equals_erratum6_formula(grid):
    task = GrasperPosition([0.0, 0.0, 0.0])
    for q, state in zip(grid.q, grid.states, strict=True):
        _, expected = _explicit(grid.robot, q)
        np.testing.assert_allclose(task.jacobian(state), expected, rtol=0, atol=1e-13)


def test_grasper_position_printed_eq28_is_rejected_by_finite_differences(grid, fd):
    numeric = grid.central(GrasperPosition([0.0, 0.0, 0.0]).value)
    printed = np.array([_printed(grid.robot, q) for q in grid.q])
    assert np.max(np.abs(printed - numeric)) > 1e-2


def test_robcutt2_grasper_centre_does_not_move_with_elbow_and_wrist(robcutt2):
    """Table I as printed (erratum 3): theta_3, theta_4 turn the grasper, not its centre."""
    rng = np.random.default_rng(3)
    task = GrasperPosition([0.0, 0.0, 0.0])
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, robcutt2.dof)
        q[4] = rng.uniform(-1.0, 1.0)
        state = State(robcutt2, q)
        np.testing.assert_allclose(task.jacobian(state)[:, 8:], 0.0, rtol=0, atol=1e-14)
        moved = q.copy()
        moved[8:] += [0.7, -1.3]
        np.testing.assert_allclose(
            task.value(State(robcutt2, moved)), task.value(state), rtol=0, atol=1e-14
        )


def test_grasper_position_error_is_target_minus_position_not_wrapped(grid):
    target = np.array([30.0, -20.0, 10.0])
    task = GrasperPosition(target)
    for state in grid.states[:20]:
        np.testing.assert_array_equal(task.error(state), target - task.value(state))


def test_grasper_position_error_rate_is_minus_J_zeta_for_a_constant_target(grid, fd):
    task = GrasperPosition([3.0, 2.0, 1.0])
    numeric = grid.central(task.error)
    fd.assert_close(-grid.analytic(task.jacobian), numeric, 1e-8, "d/dt error vs -J")


def test_grasper_position_jacobian_does_not_alias_the_state_cache(robot):
    state = State(robot, np.full(robot.dof, 0.2))
    task = GrasperPosition([0.0, 0.0, 0.0])
    J = task.jacobian(state)
    before = J.copy()
    J[:] = 0.0
    np.testing.assert_array_equal(task.jacobian(state), before)
