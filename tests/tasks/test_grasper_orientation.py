"""The grasper orientation task (uvms.tasks.grasper_orientation): world angular velocity rows,
error through the SO(3) log map."""

from __future__ import annotations

import numpy as np
import pytest

from uvms import State
from uvms.model import euler_from_rotation, rotation_from_euler, so3_exp
from uvms.tasks import GrasperOrientation
from uvms.tasks.grasper_orientation import orientation_error


def _grasper_R(state):
    return state.grasper_pose[:3, :3]


def _random_rotvec(rng, lo, hi):
    axis = rng.normal(size=3)
    return axis / np.linalg.norm(axis) * rng.uniform(lo, hi)


def test_grasper_orientation_value_is_zyx_euler_of_forward_kinematics(grid):
    task = GrasperOrientation([0.0, 0.0, 0.0])
    robot = grid.robot
    for q, state in zip(grid.q, grid.states, strict=True):
        R = rotation_from_euler(q[3:6]) @ robot.mount[:3, :3] @ robot.arm_transform(q[6:])[:3, :3]
        value = task.value(state)
        np.testing.assert_allclose(rotation_from_euler(value), R, rtol=0, atol=1e-12)
        assert -np.pi / 2 <= value[1] <= np.pi / 2
        assert np.all(np.abs(value[[0, 2]]) <= np.pi)


def test_grasper_orientation_jacobian_matches_log_map_of_central_rotations(grid, fd):
    """Rows are world angular velocity: log(R(+h) R(-h)^T) / 2h."""
    task = GrasperOrientation([0.0, 0.0, 0.0])
    numeric = grid.central(_grasper_R, fd.rotation_diff)
    fd.assert_close(grid.analytic(task.jacobian), numeric, 1e-8, "grasper_orientation J vs FD")


def test_grasper_orientation_jacobian_is_zero_R_B_and_R_0_J_ang_man(grid):
    task = GrasperOrientation([0.0, 0.0, 0.0])
    robot = grid.robot
    for q, state in zip(grid.q, grid.states, strict=True):
        R_B = rotation_from_euler(q[3:6])
        R_0 = R_B @ robot.mount[:3, :3]
        expected = np.hstack([np.zeros((3, 3)), R_B, R_0 @ robot.arm_jacobian(q[6:])[3:]])
        np.testing.assert_allclose(task.jacobian(state), expected, rtol=0, atol=1e-13)


def test_grasper_orientation_euler_rows_would_not_match(grid, fd):
    """The rows are not Euler rates: FD of the reported Euler angles differs from J."""
    task = GrasperOrientation([0.0, 0.0, 0.0])
    numeric = grid.central(task.value, fd.angle_diff)
    assert np.max(np.abs(grid.analytic(task.jacobian) - numeric)) > 1e-2


def test_grasper_orientation_error_is_zero_at_the_target(grid):
    for state in grid.states:
        task = GrasperOrientation(euler_from_rotation(_grasper_R(state)))
        np.testing.assert_allclose(task.error(state), 0.0, rtol=0, atol=1e-12)


def test_grasper_orientation_error_is_world_rotation_vector_from_grasper_to_target(grid):
    """R_d = exp(S(w)) R gives error w, for any |w| < pi."""
    rng = np.random.default_rng(41)
    for state in grid.states:
        R = _grasper_R(state)
        w = _random_rotvec(rng, 0.0, np.pi - 1e-3)
        task = GrasperOrientation(euler_from_rotation(so3_exp(w) @ R))
        np.testing.assert_allclose(task.error(state), w, rtol=0, atol=1e-9)
        np.testing.assert_allclose(orientation_error(so3_exp(w) @ R, R), w, rtol=0, atol=1e-9)


def test_grasper_orientation_error_never_exceeds_pi(grid):
    rng = np.random.default_rng(5)
    for state in grid.states:
        task = GrasperOrientation(rng.uniform(-np.pi, np.pi, 3))
        assert np.linalg.norm(task.error(state)) <= np.pi + 1e-12


def test_grasper_orientation_error_rate_is_minus_omega_when_error_is_small(grid, fd):
    """Constant target 1e-7 rad from the grasper: d/dt log(R_d R^T) = -J zeta to O(|e|)."""
    rng = np.random.default_rng(17)
    for i, state in enumerate(grid.states):
        w = _random_rotvec(rng, 1e-7, 1e-7)
        task = GrasperOrientation(euler_from_rotation(so3_exp(w) @ _grasper_R(state)))
        assert np.linalg.norm(task.error(state)) < 2e-7
        numeric = grid.central_at(i, task.error)
        fd.assert_close(-task.jacobian(state), numeric, 1e-7, f"config {i}")


def test_grasper_orientation_error_rate_is_minus_Jr_inverse_J_zeta_for_large_errors(grid, fd):
    """Exact rate of the log map: J_r(e) d/dt e = -omega, so the small-error rule is its
    first-order form and the sign of the error is checked at large errors too."""
    rng = np.random.default_rng(19)
    for i, state in enumerate(grid.states):
        w = _random_rotvec(rng, 0.3, 2.8)
        task = GrasperOrientation(euler_from_rotation(so3_exp(w) @ _grasper_R(state)))
        e = task.error(state)
        expected = -np.linalg.solve(fd.right_jacobian(e), task.jacobian(state))
        numeric = grid.central_at(i, task.error)
        fd.assert_close(numeric, expected, 1e-7, f"config {i}")
        assert np.max(np.abs(numeric + task.jacobian(state))) > 1e-3


@pytest.mark.parametrize("k1, k2", [(1.0, 1.0), (0.3, 2.5)])
def test_grasper_orientation_command_uses_the_log_map_error(robot, k1, k2):
    state = State(robot, np.full(robot.dof, 0.4))
    w = np.array([0.2, -0.1, 0.3])
    task = GrasperOrientation(euler_from_rotation(so3_exp(w) @ _grasper_R(state)), k1=k1, k2=k2)
    omega_d = np.array([0.01, 0.02, -0.03])
    _, v = task.command(state, sigma_dot_d=omega_d)
    np.testing.assert_allclose(v, k1 * omega_d + k2 * w, rtol=0, atol=1e-12)
