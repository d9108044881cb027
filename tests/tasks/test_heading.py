"""Task 1, the heading (uvms.tasks.heading): yaw, eq. (26) with the corrected J_ko."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from uvms import State
from uvms.errors import SingularityError
from uvms.tasks import Heading


def _q(robot, roll=0.0, pitch=0.0, yaw=0.0):
    q = np.zeros(robot.dof)
    q[:3] = [1.0, -2.0, 3.0]
    q[3:6] = [roll, pitch, yaw]
    q[6:] = 0.3
    return q


def test_heading_value_is_the_yaw_of_q(grid):
    task = Heading([0.0])
    values = grid.analytic(task.value)
    np.testing.assert_array_equal(values[:, 0], grid.q[:, 5])


def test_heading_jacobian_matches_central_differences_of_yaw_along_body_motions(grid, fd):
    task = Heading([0.0])
    numeric = grid.central(task.value, fd.angle_diff)
    fd.assert_close(grid.analytic(task.jacobian), numeric, 1e-7, "heading J vs FD")


def test_heading_jacobian_is_eq26_with_corrected_J_ko(grid, fd):
    task = Heading([0.0])
    dof = grid.robot.dof
    for q, state in zip(grid.q, grid.states, strict=True):
        J = task.jacobian(state)
        assert J.shape == (1, dof)
        np.testing.assert_array_equal(J[0, :3], 0.0)
        np.testing.assert_array_equal(J[0, 6:], 0.0)
        Jko = fd.J_ko(q[3:6])
        # [0 0 1] J_ko^-1 J_ko = [0 0 1]: the row is the third row of T(Theta) = J_ko^-1.
        np.testing.assert_allclose(J[0, 3:6] @ Jko, [0.0, 0.0, 1.0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(J[0, 3:6], np.linalg.inv(Jko)[2], rtol=0, atol=1e-12)
        phi, theta = q[3], q[4]
        explicit = [0.0, math.sin(phi) / math.cos(theta), math.cos(phi) / math.cos(theta)]
        np.testing.assert_allclose(J[0, 3:6], explicit, rtol=0, atol=1e-12)


def test_heading_jacobian_from_printed_eq27_is_rejected_by_finite_differences(grid, fd):
    """The FD check discriminates: eq. (26) with J_ko as printed does not match the motion."""
    task = Heading([0.0])
    numeric = grid.central(task.value, fd.angle_diff)[:, 0, 3:6]
    printed = np.array([np.linalg.inv(fd.J_ko_as_printed(q[3:6]))[2] for q in grid.q])
    assert np.max(np.abs(printed - numeric)) > 1e-2


@pytest.mark.parametrize(
    ("target_deg", "yaw_deg", "expected_deg"),
    [
        (179.0, -179.0, -2.0),
        (-179.0, 179.0, 2.0),
        (10.0, 30.0, -20.0),
        (170.0, -100.0, -90.0),
        (0.0, 540.0 - 1.0, -179.0),
        (-90.0, 100.0, 170.0),
    ],
)
def test_heading_error_is_target_minus_yaw_wrapped(robcutt2, target_deg, yaw_deg, expected_deg):
    task = Heading([math.radians(target_deg)])
    state = State(robcutt2, _q(robcutt2, yaw=math.radians(yaw_deg)))
    e = task.error(state)
    assert e.shape == (1,)
    assert e[0] == pytest.approx(math.radians(expected_deg), abs=1e-12)


@pytest.mark.parametrize(("target", "yaw"), [(math.pi, 0.0), (0.0, math.pi), (-math.pi, 0.0)])
def test_heading_error_of_half_a_turn_is_plus_pi(robcutt2, target, yaw):
    e = Heading([target]).error(State(robcutt2, _q(robcutt2, yaw=yaw)))
    assert e[0] == pytest.approx(math.pi, abs=1e-12)
    assert e[0] > 0


def test_heading_error_stays_in_half_open_interval(grid):
    rng = np.random.default_rng(11)
    for state, target in zip(grid.states, rng.uniform(-10, 10, len(grid.states)), strict=True):
        e = Heading([target]).error(state)[0]
        assert -math.pi < e <= math.pi
        # congruent to target - yaw modulo 2 pi
        k = (target - state.q[5] - e) / (2 * math.pi)
        assert k == pytest.approx(round(k), abs=1e-9)


@pytest.mark.parametrize("pitch_deg", [90.0, -90.0, 90.0 - 1e-4, -90.0 + 1e-3, 90.0 + 1e-3])
def test_heading_jacobian_raises_singularity_error_near_pitch_90(robot, pitch_deg):
    state = State(robot, _q(robot, roll=0.2, pitch=math.radians(pitch_deg), yaw=0.4))
    task = Heading([0.0])
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        with pytest.raises(SingularityError, match="pitch"):
            task.jacobian(state)
        with pytest.raises(SingularityError):
            task.command(state)
        # the value and the error do not need T(Theta)
        assert task.value(state)[0] == pytest.approx(0.4)
        assert task.error(state)[0] == pytest.approx(-0.4)


def test_heading_jacobian_is_finite_just_outside_the_singular_band(robcutt2, fd):
    pitch = math.radians(89.9)
    q = _q(robcutt2, roll=0.3, pitch=pitch)
    J = Heading([0.0]).jacobian(State(robcutt2, q))
    assert np.all(np.isfinite(J))
    np.testing.assert_allclose(J[0, 3:6] @ fd.J_ko(q[3:6]), [0, 0, 1], rtol=0, atol=1e-9)
