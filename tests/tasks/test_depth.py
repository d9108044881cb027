"""The depth task (uvms.tasks.depth): z (positive down), the third row of vehicle position."""

from __future__ import annotations

import numpy as np

from uvms import State
from uvms.tasks import Depth, VehiclePosition


def test_depth_value_is_z_of_q(grid):
    values = grid.analytic(Depth([0.0]).value)
    np.testing.assert_array_equal(values[:, 0], grid.q[:, 2])


def test_depth_jacobian_matches_central_differences_along_body_motions(grid, fd):
    task = Depth([0.0])
    numeric = grid.central(task.value)
    fd.assert_close(grid.analytic(task.jacobian), numeric, 1e-8, "depth J vs FD")


def test_depth_is_the_third_row_of_vehicle_position(grid):
    depth = Depth([2.0])
    position = VehiclePosition([0.0, 0.0, 2.0])
    for state in grid.states:
        np.testing.assert_array_equal(depth.jacobian(state), position.jacobian(state)[2:3])
        np.testing.assert_array_equal(depth.value(state), position.value(state)[2:3])
        np.testing.assert_array_equal(depth.error(state), position.error(state)[2:3])


def test_depth_error_is_target_minus_depth_not_wrapped(robcutt2):
    q = np.zeros(robcutt2.dof)
    q[2] = -3.0
    e = Depth([5.0]).error(State(robcutt2, q))
    assert e.shape == (1,)
    assert e[0] == 8.0


def test_depth_rate_is_vertical_component_of_world_velocity(robcutt2):
    """Nose up 90 deg (singular for the Euler tasks, not for depth): surge reduces depth."""
    q = np.zeros(robcutt2.dof)
    q[4] = np.pi / 2
    J = Depth([0.0]).jacobian(State(robcutt2, q))
    np.testing.assert_allclose(J[0, :3], [-1.0, 0.0, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(J[0, 3:], 0.0)
