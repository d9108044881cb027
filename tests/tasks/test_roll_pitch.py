"""Task 3, roll and pitch (uvms.tasks.roll_pitch): eq. (29) with the corrected J_ko."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from uvms import State
from uvms.errors import SingularityError
from uvms.model import rotation_from_euler
from uvms.tasks import RollPitch


def _q(robot, roll=0.0, pitch=0.0, yaw=0.0):
    q = np.zeros(robot.dof)
    q[:3] = [0.5, 1.0, -1.5]
    q[3:6] = [roll, pitch, yaw]
    q[6:] = -0.2
    return q


def test_roll_pitch_value_is_roll_then_pitch_of_q(grid):
    values = grid.analytic(RollPitch([0.0, 0.0]).value)
    np.testing.assert_array_equal(values, grid.q[:, 3:5])


def test_roll_pitch_jacobian_matches_central_differences_along_body_motions(grid, fd):
    task = RollPitch([0.0, 0.0])
    numeric = grid.central(task.value, fd.angle_diff)
    fd.assert_close(grid.analytic(task.jacobian), numeric, 1e-7, "roll_pitch J vs FD")


def test_roll_pitch_jacobian_is_eq29_with_corrected_J_ko(grid, fd):
    task = RollPitch([0.0, 0.0])
    selector = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    for q, state in zip(grid.q, grid.states, strict=True):
        J = task.jacobian(state)
        assert J.shape == (2, grid.robot.dof)
        np.testing.assert_array_equal(J[:, :3], 0.0)
        np.testing.assert_array_equal(J[:, 6:], 0.0)
        Jko = fd.J_ko(q[3:6])
        np.testing.assert_allclose(J[:, 3:6] @ Jko, selector, rtol=0, atol=1e-12)
        np.testing.assert_allclose(J[:, 3:6], np.linalg.inv(Jko)[:2], rtol=0, atol=1e-12)
        phi, theta = q[3], q[4]
        sf, cf, tt = math.sin(phi), math.cos(phi), math.tan(theta)
        explicit = [[1.0, sf * tt, cf * tt], [0.0, cf, -sf]]
        np.testing.assert_allclose(J[:, 3:6], explicit, rtol=0, atol=1e-12)


def test_corrected_J_ko_maps_euler_rates_to_body_angular_velocity(grid, fd):
    """Erratum 5 itself: R^T dR/dt = S(J_ko Theta_dot) along a straight line in Euler angles."""
    rng = np.random.default_rng(29)
    h = 1e-6
    for q in grid.q[:50]:
        rates = rng.normal(size=3)
        Rp = rotation_from_euler(q[3:6] + h * rates)
        Rm = rotation_from_euler(q[3:6] - h * rates)
        R = rotation_from_euler(q[3:6])
        # R^T R(+h) R(-h)^T R = exp(2h S(nu2)) to O(h^3)
        nu2 = fd.rotvec(R.T @ Rp @ Rm.T @ R) / (2 * h)
        np.testing.assert_allclose(fd.J_ko(q[3:6]) @ rates, nu2, rtol=0, atol=1e-8)
        assert np.max(np.abs(fd.J_ko_as_printed(q[3:6]) @ rates - nu2)) > 1e-3 * abs(rates[0])


def test_roll_pitch_jacobian_from_printed_eq27_is_rejected_by_finite_differences(grid, fd):
    task = RollPitch([0.0, 0.0])
    numeric = grid.central(task.value, fd.angle_diff)[:, :, 3:6]
    printed = np.array([np.linalg.inv(fd.J_ko_as_printed(q[3:6]))[:2] for q in grid.q])
    assert np.max(np.abs(printed - numeric)) > 1e-2


@pytest.mark.parametrize(
    ("target_deg", "rp_deg", "expected_deg"),
    [
        ((179.0, 10.0), (-179.0, 20.0), (-2.0, -10.0)),
        ((-179.0, 0.0), (179.0, 0.0), (2.0, 0.0)),
        ((0.0, 0.0), (30.0, -45.0), (-30.0, 45.0)),
        ((180.0, 0.0), (0.0, 0.0), (180.0, 0.0)),
        ((0.0, 0.0), (180.0, 0.0), (180.0, 0.0)),
    ],
)
def test_roll_pitch_error_is_target_minus_value_wrapped(robcutt2, target_deg, rp_deg, expected_deg):
    task = RollPitch(np.radians(target_deg))
    roll, pitch = np.radians(rp_deg)
    e = task.error(State(robcutt2, _q(robcutt2, roll=roll, pitch=pitch)))
    np.testing.assert_allclose(e, np.radians(expected_deg), rtol=0, atol=1e-12)
    assert np.all((e > -np.pi) & (e <= np.pi))


@pytest.mark.parametrize("pitch_deg", [90.0, -90.0, 90.0 - 1e-4, -90.0 + 1e-3])
def test_roll_pitch_jacobian_raises_singularity_error_near_pitch_90(robot, pitch_deg):
    state = State(robot, _q(robot, roll=-0.4, pitch=math.radians(pitch_deg), yaw=2.0))
    task = RollPitch([0.0, 0.0])
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        with pytest.raises(SingularityError, match="pitch"):
            task.jacobian(state)
        with pytest.raises(SingularityError):
            task.command(state, sigma_dot_d=[0.0, 0.0])
        np.testing.assert_allclose(task.error(state), [0.4, -math.radians(pitch_deg)])


def test_roll_pitch_jacobian_is_finite_just_outside_the_singular_band(robcutt2, fd):
    q = _q(robcutt2, roll=0.3, pitch=math.radians(-89.9))
    J = RollPitch([0.0, 0.0]).jacobian(State(robcutt2, q))
    assert np.all(np.isfinite(J))
    np.testing.assert_allclose(J[:, 3:6] @ fd.J_ko(q[3:6]), np.eye(3)[:2], rtol=0, atol=1e-9)
