"""The vehicle's attitude task (uvms.tasks.vehicle_attitude): ZYX Euler angles, J = [0, T, 0]."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms import State
from uvms.errors import SingularityError
from uvms.tasks import Heading, RollPitch, VehicleAttitude


def test_vehicle_attitude_value_is_roll_pitch_yaw_of_q(grid):
    values = grid.analytic(VehicleAttitude([0.0, 0.0, 0.0]).value)
    np.testing.assert_array_equal(values, grid.q[:, 3:6])


def test_vehicle_attitude_jacobian_matches_central_differences_along_body_motions(grid, fd):
    task = VehicleAttitude([0.0, 0.0, 0.0])
    numeric = grid.central(task.value, fd.angle_diff)
    fd.assert_close(grid.analytic(task.jacobian), numeric, 1e-7, "vehicle_attitude J vs FD")


def test_vehicle_attitude_rows_are_roll_pitch_then_heading(grid):
    att = VehicleAttitude([0.1, 0.2, 0.3])
    rp = RollPitch([0.1, 0.2])
    hd = Heading([0.3])
    for state in grid.states:
        J = att.jacobian(state)
        np.testing.assert_array_equal(J[:2], rp.jacobian(state))
        np.testing.assert_array_equal(J[2:], hd.jacobian(state))
        np.testing.assert_array_equal(att.value(state)[:2], rp.value(state))
        np.testing.assert_array_equal(att.value(state)[2:], hd.value(state))
        np.testing.assert_array_equal(att.error(state)[:2], rp.error(state))
        np.testing.assert_array_equal(att.error(state)[2:], hd.error(state))


def test_vehicle_attitude_jacobian_inverts_corrected_J_ko(grid, fd):
    task = VehicleAttitude([0.0, 0.0, 0.0])
    for q, state in zip(grid.q, grid.states, strict=True):
        J = task.jacobian(state)
        np.testing.assert_array_equal(J[:, :3], 0.0)
        np.testing.assert_array_equal(J[:, 6:], 0.0)
        Jko = fd.J_ko(q[3:6])
        np.testing.assert_allclose(J[:, 3:6] @ Jko, np.eye(3), rtol=0, atol=1e-12)
        np.testing.assert_allclose(Jko @ J[:, 3:6], np.eye(3), rtol=0, atol=1e-12)


def test_vehicle_attitude_error_wraps_every_angle(robcutt2):
    task = VehicleAttitude(np.radians([179.0, -30.0, -179.0]))
    q = np.zeros(robcutt2.dof)
    q[3:6] = np.radians([-179.0, 30.0, 179.0])
    e = task.error(State(robcutt2, q))
    np.testing.assert_allclose(e, np.radians([-2.0, -60.0, 2.0]), rtol=0, atol=1e-12)


@pytest.mark.parametrize("pitch_deg", [90.0, -90.0, 89.99995])
def test_vehicle_attitude_jacobian_raises_singularity_error_near_pitch_90(robot, pitch_deg):
    q = np.zeros(robot.dof)
    q[3:6] = [0.1, math.radians(pitch_deg), 0.2]
    with np.errstate(all="raise"), pytest.raises(SingularityError):
        VehicleAttitude([0.0, 0.0, 0.0]).jacobian(State(robot, q))
