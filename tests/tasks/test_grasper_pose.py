"""The grasper pose task (uvms.tasks.grasper_pose): position and orientation stacked."""

from __future__ import annotations

import numpy as np

from uvms.model import euler_from_rotation, so3_exp
from uvms.tasks import GrasperOrientation, GrasperPose, GrasperPosition


def _pose_target(state, dp, w):
    pose = state.grasper_pose
    return np.concatenate([pose[:3, 3] + dp, euler_from_rotation(so3_exp(w) @ pose[:3, :3])])


def _random_rotvec(rng, lo, hi):
    axis = rng.normal(size=3)
    return axis / np.linalg.norm(axis) * rng.uniform(lo, hi)


def test_grasper_pose_value_is_position_then_orientation(grid):
    pose = GrasperPose(np.zeros(6))
    position = GrasperPosition(np.zeros(3))
    orientation = GrasperOrientation(np.zeros(3))
    for state in grid.states:
        value = pose.value(state)
        assert value.shape == (6,)
        np.testing.assert_array_equal(value[:3], position.value(state))
        np.testing.assert_array_equal(value[3:], orientation.value(state))


def test_grasper_pose_jacobian_stacks_position_and_orientation_jacobians(grid):
    pose = GrasperPose(np.zeros(6))
    position = GrasperPosition(np.zeros(3))
    orientation = GrasperOrientation(np.zeros(3))
    for state in grid.states:
        J = pose.jacobian(state)
        assert J.shape == (6, grid.robot.dof)
        np.testing.assert_array_equal(J[:3], position.jacobian(state))
        np.testing.assert_array_equal(J[3:], orientation.jacobian(state))


def test_grasper_pose_jacobian_matches_central_differences_along_body_motions(grid, fd):
    """Linear rows: FD of the position; angular rows: log(R(+h) R(-h)^T) / 2h."""
    J = grid.analytic(GrasperPose(np.zeros(6)).jacobian)
    lin = grid.central(lambda s: s.grasper_pose[:3, 3])
    ang = grid.central(lambda s: s.grasper_pose[:3, :3], fd.rotation_diff)
    fd.assert_close(J, np.concatenate([lin, ang], axis=1), 1e-8, "grasper_pose J vs FD")


def test_grasper_pose_error_is_position_difference_and_log_map(grid):
    rng = np.random.default_rng(23)
    for state in grid.states:
        dp = rng.uniform(-3, 3, 3)
        w = _random_rotvec(rng, 0.0, 3.0)
        target = _pose_target(state, dp, w)
        task = GrasperPose(target)
        e = task.error(state)
        np.testing.assert_allclose(e[:3], dp, rtol=0, atol=1e-12)
        np.testing.assert_allclose(e[3:], w, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(e[:3], GrasperPosition(target[:3]).error(state))
        np.testing.assert_array_equal(e[3:], GrasperOrientation(target[3:]).error(state))


def test_grasper_pose_error_rate_is_minus_J_zeta_for_small_error(grid, fd):
    """Position rows exactly, rotation rows to O(|e|) with |e| = 1e-7 rad."""
    rng = np.random.default_rng(29)
    for i, state in enumerate(grid.states):
        dp = rng.uniform(-2, 2, 3)
        task = GrasperPose(_pose_target(state, dp, _random_rotvec(rng, 1e-7, 1e-7)))
        numeric = grid.central_at(i, task.error)
        fd.assert_close(numeric, -task.jacobian(state), 1e-7, f"config {i}")


def test_grasper_pose_error_rate_at_large_errors(grid, fd):
    """Position rows: exactly -J_lin zeta; rotation rows: -J_r(e)^-1 J_ang zeta."""
    rng = np.random.default_rng(31)
    for i, state in enumerate(grid.states):
        target = _pose_target(state, rng.uniform(-2, 2, 3), _random_rotvec(rng, 0.3, 2.8))
        task = GrasperPose(target)
        e = task.error(state)
        J = task.jacobian(state)
        numeric = grid.central_at(i, task.error)
        fd.assert_close(numeric[:3], -J[:3], 1e-8, f"linear rows, config {i}")
        expected = -np.linalg.solve(fd.right_jacobian(e[3:]), J[3:])
        fd.assert_close(numeric[3:], expected, 1e-7, f"angular rows, config {i}")
