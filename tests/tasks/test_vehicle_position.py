"""The vehicle's position task (uvms.tasks.vehicle_position): p, J = [R_B, 0, 0]."""

from __future__ import annotations

import numpy as np

from uvms import State
from uvms.tasks import VehiclePosition


def test_vehicle_position_value_is_the_position_part_of_q(grid):
    values = grid.analytic(VehiclePosition([0.0, 0.0, 0.0]).value)
    np.testing.assert_array_equal(values, grid.q[:, :3])


def test_vehicle_position_jacobian_matches_central_differences_along_body_motions(grid, fd):
    task = VehiclePosition([0.0, 0.0, 0.0])
    numeric = grid.central(task.value)
    fd.assert_close(grid.analytic(task.jacobian), numeric, 1e-8, "vehicle_position J vs FD")


def test_vehicle_position_jacobian_is_body_to_world_rotation_then_zeros(grid):
    task = VehiclePosition([0.0, 0.0, 0.0])
    for q, state in zip(grid.q, grid.states, strict=True):
        J = task.jacobian(state)
        roll, pitch, yaw = q[3:6]
        c, s = np.cos, np.sin
        Rz = np.array([[c(yaw), -s(yaw), 0], [s(yaw), c(yaw), 0], [0, 0, 1]])
        Ry = np.array([[c(pitch), 0, s(pitch)], [0, 1, 0], [-s(pitch), 0, c(pitch)]])
        Rx = np.array([[1, 0, 0], [0, c(roll), -s(roll)], [0, s(roll), c(roll)]])
        np.testing.assert_allclose(J[:, :3], Rz @ Ry @ Rx, rtol=0, atol=1e-14)
        np.testing.assert_array_equal(J[:, 3:], 0.0)


def test_vehicle_position_error_is_target_minus_position_not_wrapped(robcutt2):
    q = np.zeros(robcutt2.dof)
    q[:3] = [-4.0, 1.0, 0.5]
    task = VehiclePosition([4.0, -6.0, 10.0])
    e = task.error(State(robcutt2, q))
    np.testing.assert_array_equal(e, [8.0, -7.0, 9.5])


def test_vehicle_position_jacobian_does_not_alias_the_state(robcutt2):
    state = State(robcutt2, np.zeros(robcutt2.dof))
    J = VehiclePosition([0.0, 0.0, 0.0]).jacobian(state)
    J[:] = 5.0
    np.testing.assert_array_equal(state.R_world_body, np.eye(3))
