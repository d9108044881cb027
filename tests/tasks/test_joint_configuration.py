"""Task 4, the arm configuration (uvms.tasks.joint_configuration): J = [0_{nx6}, I_n]."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms import State
from uvms.errors import InputError
from uvms.tasks import JointConfiguration


def test_joint_configuration_value_is_the_joint_part_of_q(grid):
    n = grid.robot.n_joints
    values = grid.analytic(JointConfiguration(np.zeros(n)).value)
    np.testing.assert_array_equal(values, grid.q[:, 6:])


def test_joint_configuration_jacobian_matches_central_differences_along_body_motions(grid, fd):
    task = JointConfiguration(np.zeros(grid.robot.n_joints))
    numeric = grid.central(task.value)
    fd.assert_close(grid.analytic(task.jacobian), numeric, 1e-9, "joint_configuration J vs FD")


def test_joint_configuration_jacobian_is_zeros_then_identity(robot):
    n = robot.n_joints
    J = JointConfiguration(np.zeros(n)).jacobian(State(robot, np.ones(robot.dof)))
    np.testing.assert_array_equal(J, np.hstack([np.zeros((n, 6)), np.eye(n)]))


def test_joint_configuration_dimension_comes_from_the_target(robot):
    n = robot.n_joints
    task = JointConfiguration(np.linspace(0, 1, n))
    assert task.dim == n
    assert JointConfiguration([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]).dim == 7


def test_joint_configuration_error_is_not_wrapped(robcutt2):
    """Documented choice: joints have limits, so the error is the plain difference."""
    q = np.zeros(robcutt2.dof)
    q[6:] = [-3.0, 3.0, 0.1, -math.pi]
    target = [3.0, -3.0, 0.1 + 2 * math.pi, math.pi]
    e = JointConfiguration(target).error(State(robcutt2, q))
    np.testing.assert_allclose(e, [6.0, -6.0, 2 * math.pi, 2 * math.pi], rtol=0, atol=1e-15)
    assert np.all(np.abs(e[[0, 1, 3]]) > math.pi)


def test_joint_configuration_error_is_target_minus_joints(grid):
    n = grid.robot.n_joints
    target = np.linspace(-0.5, 0.7, n)
    task = JointConfiguration(target)
    for q, state in zip(grid.q, grid.states, strict=True):
        np.testing.assert_array_equal(task.error(state), target - q[6:])


def test_joint_configuration_paper_target_in_degrees(robcutt2):
    task = JointConfiguration(np.radians([0.0, 45.0, -60.0, 0.0]))
    e = task.error(State(robcutt2, np.zeros(robcutt2.dof)))
    np.testing.assert_allclose(np.degrees(e), [0.0, 45.0, -60.0, 0.0], rtol=0, atol=1e-12)


def test_joint_configuration_n_joints_checks_the_target_length():
    task = JointConfiguration([0.1, 0.2, 0.3, 0.4], n_joints=4)
    assert task.dim == 4
    with pytest.raises(InputError, match="arm_pose"):
        JointConfiguration([0.1, 0.2, 0.3], n_joints=4, name="arm_pose")
    with pytest.raises(InputError, match="joint_configuration"):
        task.set_target([0.1, 0.2, 0.3, 0.4, 0.5])


def test_joint_configuration_empty_target_raises_input_error():
    with pytest.raises(InputError, match="joint_configuration"):
        JointConfiguration([])


@pytest.mark.parametrize("n_target", [1, 3, 5])
def test_joint_configuration_on_a_robot_with_another_joint_count_raises_input_error(
    robcutt2, n_target
):
    """A 1-joint target must not broadcast silently over a 4-joint arm."""
    task = JointConfiguration(np.zeros(n_target), name="arm_pose")
    state = State(robcutt2, np.zeros(robcutt2.dof))
    for method in (task.value, task.error, task.jacobian, task.command):
        with pytest.raises(InputError, match="arm_pose"):
            method(state)
