"""Tests of uvms.model.rotations: Euler angles, rotation matrices, quaternions, SO(3) maps."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import example, given, settings
from hypothesis import strategies as st

from uvms.errors import InputError, SingularityError
from uvms.model.rotations import (
    PITCH_SINGULARITY_TOL,
    euler_from_rotation,
    euler_rate_matrix,
    euler_to_body_rate_matrix,
    quaternion_from_rotation,
    rotation_from_euler,
    rotation_from_quaternion,
    rotx,
    roty,
    rotz,
    skew,
    so3_exp,
    so3_log,
    wrap_angle,
)

PI = math.pi
#: Pitch kept this far from +-90 deg in round trips (asin loses digits as 1/cos(pitch)).
PITCH_MARGIN = 1e-2

angles = st.floats(-PI, PI, allow_nan=False)
pitches = st.floats(-PI / 2 + PITCH_MARGIN, PI / 2 - PITCH_MARGIN)
vectors3 = st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3).map(np.array)


def unit_vectors() -> st.SearchStrategy[np.ndarray]:
    return (
        st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)
        .map(np.array)
        .filter(lambda v: np.linalg.norm(v) > 0.1)
        .map(lambda v: v / np.linalg.norm(v))
    )


def assert_rotation(R: np.ndarray) -> None:
    np.testing.assert_allclose(R.T @ R, np.eye(3), rtol=0, atol=1e-14)
    assert abs(np.linalg.det(R) - 1.0) < 1e-14


def angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(wrap_angle(np.asarray(a) - np.asarray(b)))


# -- elementary rotations and skew -----------------------------------------------------------


def test_elementary_rotations_turn_axes_by_a_quarter_turn_counterclockwise() -> None:
    ex, ey, ez = np.eye(3)
    np.testing.assert_allclose(rotz(PI / 2) @ ex, ey, atol=1e-16)
    np.testing.assert_allclose(rotx(PI / 2) @ ey, ez, atol=1e-16)
    np.testing.assert_allclose(roty(PI / 2) @ ez, ex, atol=1e-16)


@settings(max_examples=40)
@given(angles)
def test_elementary_rotations_equal_exponential_of_skew_axis(t: float) -> None:
    for R, axis in ((rotx(t), [1, 0, 0]), (roty(t), [0, 1, 0]), (rotz(t), [0, 0, 1])):
        np.testing.assert_allclose(R, scipy.linalg.expm(t * skew(axis)), rtol=0, atol=1e-14)


@given(vectors3, vectors3)
def test_skew_times_vector_equals_cross_product_and_is_antisymmetric(v, w) -> None:
    S = skew(v)
    np.testing.assert_allclose(S @ w, np.cross(v, w), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(S, -S.T)


# -- Euler angles ------------------------------------------------------------------------------


def test_rotation_from_euler_yaw_90_maps_body_forward_to_world_east() -> None:
    R = rotation_from_euler([0.0, 0.0, PI / 2])
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-16)


def test_rotation_from_euler_positive_pitch_raises_the_nose_in_ned() -> None:
    # NED: z down; nose up means the body x axis gets a negative world z component.
    R = rotation_from_euler([0.0, 0.3, 0.0])
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [math.cos(0.3), 0.0, -math.sin(0.3)])


@given(angles, st.floats(-PI / 2, PI / 2), angles)
def test_rotation_from_euler_equals_rz_ry_rx_product_and_is_proper(roll, pitch, yaw) -> None:
    R = rotation_from_euler([roll, pitch, yaw])
    np.testing.assert_allclose(R, rotz(yaw) @ roty(pitch) @ rotx(roll), rtol=0, atol=1e-15)
    assert_rotation(R)


@settings(max_examples=300)
@given(angles, pitches, angles)
@example(PI, 0.3, PI)
@example(-PI, 0.3, -PI)
@example(PI - 1e-12, -0.2, -PI + 1e-12)
@example(-PI + 1e-12, 0.2, PI - 1e-12)
@example(np.nextafter(PI, 0.0), 0.0, np.nextafter(-PI, 0.0))
@example(0.0, PI / 2 - PITCH_MARGIN, 0.0)
def test_euler_from_rotation_round_trips_up_to_wrap_near_plus_minus_pi(roll, pitch, yaw) -> None:
    rpy = euler_from_rotation(rotation_from_euler([roll, pitch, yaw]))
    assert np.all(angle_diff(rpy, [roll, pitch, yaw]) < 1e-12)
    assert -PI < rpy[0] <= PI
    assert -PI / 2 <= rpy[1] <= PI / 2
    assert -PI < rpy[2] <= PI


@pytest.mark.parametrize("rpy", [[0.0, 0.0, -PI], [-PI, 0.0, 0.0], [-PI, 0.5, -PI]])
def test_euler_from_rotation_returns_plus_pi_never_minus_pi(rpy) -> None:
    out = euler_from_rotation(rotation_from_euler(rpy))
    np.testing.assert_allclose(out, np.abs(rpy), rtol=0, atol=1e-15)
    assert out[0] != -PI and out[2] != -PI


@pytest.mark.parametrize("pitch", [PI / 2, -PI / 2])
@given(st.floats(-3.0, 3.0))
def test_euler_from_rotation_at_gimbal_lock_sets_roll_zero_and_keeps_the_rotation(pitch, yaw):
    R = rotation_from_euler([0.0, pitch, yaw])
    rpy = euler_from_rotation(R)
    assert rpy[0] == 0.0
    assert abs(rpy[1] - pitch) < 1e-7  # asin at |sin| = 1: only sqrt(eps) accurate
    np.testing.assert_allclose(rotation_from_euler(rpy), R, rtol=0, atol=1e-7)


def test_euler_from_rotation_rejects_a_4x4_matrix_naming_argument_and_shapes() -> None:
    with pytest.raises(InputError, match=r"R: expected shape \(3, 3\), got \(4, 4\)"):
        euler_from_rotation(np.eye(4))


@pytest.mark.parametrize(
    "value, pattern",
    [
        ([0.0, 0.0], r"rpy: expected shape \(3,\), got \(2,\)"),
        ([[0.0, 0.0, 0.0]], r"rpy: expected shape \(3,\), got \(1, 3\)"),
        ([0.0, np.nan, 0.0], r"rpy: contains NaN or inf"),
        ([0.0, 0.0, np.inf], r"rpy: contains NaN or inf"),
    ],
)
def test_rotation_from_euler_rejects_bad_rpy_with_input_error(value, pattern) -> None:
    with pytest.raises(InputError, match=pattern):
        rotation_from_euler(value)


# -- Euler rates ----------------------------------------------------------------------------


@settings(max_examples=200)
@given(angles, st.floats(-PI / 2 + 0.05, PI / 2 - 0.05), angles)
def test_euler_to_body_rate_matrix_times_euler_rate_matrix_is_identity(roll, pitch, yaw):
    rpy = [roll, pitch, yaw]
    P = euler_to_body_rate_matrix(rpy) @ euler_rate_matrix(rpy)
    np.testing.assert_allclose(P, np.eye(3), rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        euler_rate_matrix(rpy) @ euler_to_body_rate_matrix(rpy), np.eye(3), rtol=0, atol=1e-12
    )


def test_euler_to_body_rate_matrix_matches_finite_difference_body_angular_velocity() -> None:
    # nu2 = vee(R^T dR/dt) for Theta(t) = Theta + t Theta_dot, by central differences.
    rng = np.random.default_rng(11)
    h = 1e-6
    for _ in range(50):
        rpy = rng.uniform([-PI, -1.4, -PI], [PI, 1.4, PI])
        rates = rng.normal(size=3)
        R = rotation_from_euler(rpy)
        dR = (rotation_from_euler(rpy + h * rates) - rotation_from_euler(rpy - h * rates)) / (2 * h)
        W = R.T @ dR
        nu2 = np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(euler_to_body_rate_matrix(rpy) @ rates, nu2, atol=1e-8)


def test_euler_to_body_rate_matrix_second_row_is_zero_cphi_cthetasphi_erratum_5() -> None:
    roll, pitch = 0.4, -0.7
    row = euler_to_body_rate_matrix([roll, pitch, 1.0])[1]
    np.testing.assert_allclose(row, [0.0, math.cos(roll), math.cos(pitch) * math.sin(roll)])


@pytest.mark.parametrize(
    "pitch",
    [
        PI / 2,
        -PI / 2,
        np.nextafter(PI / 2, 0.0),
        PI / 2 - 0.5 * PITCH_SINGULARITY_TOL,  # |cos| = 5e-4 < tol: inside the tolerance
        -PI / 2 + 0.9 * PITCH_SINGULARITY_TOL,
        3 * PI / 2,
    ],
)
def test_euler_rate_matrix_raises_singularity_error_at_and_near_pitch_90(pitch) -> None:
    with np.errstate(all="raise"), pytest.raises(SingularityError, match="singular"):
        euler_rate_matrix([0.3, pitch, 0.1])


def test_euler_rate_matrix_is_finite_just_outside_the_singularity_tolerance() -> None:
    with np.errstate(all="raise"):
        T = euler_rate_matrix([0.3, PI / 2 - 2 * PITCH_SINGULARITY_TOL, 0.1])
    assert np.all(np.isfinite(T))
    np.testing.assert_allclose(
        euler_to_body_rate_matrix([0.3, PI / 2 - 2 * PITCH_SINGULARITY_TOL, 0.1]) @ T,
        np.eye(3),
        rtol=0,
        atol=1e-9,
    )


def test_singularity_error_is_an_arithmetic_error_not_a_zero_division() -> None:
    with pytest.raises(SingularityError) as info:
        euler_rate_matrix([0.0, PI / 2, 0.0])
    assert isinstance(info.value, ArithmeticError)
    assert not isinstance(info.value, ZeroDivisionError)


# -- quaternions ---------------------------------------------------------------------------


def test_quaternion_of_rotation_about_z_is_cos_half_and_sin_half_axis() -> None:
    t = 1.2
    np.testing.assert_allclose(
        quaternion_from_rotation(rotz(t)),
        [math.cos(t / 2), 0.0, 0.0, math.sin(t / 2)],
        rtol=0,
        atol=1e-15,
    )
    np.testing.assert_allclose(
        rotation_from_quaternion([math.cos(t / 2), 0.0, 0.0, math.sin(t / 2)]), rotz(t), atol=1e-15
    )


quaternions = (
    st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
)


@settings(max_examples=300)
@given(quaternions)
@example(np.array([0.0, 1.0, 0.0, 0.0]))
@example(np.array([0.0, 0.0, 0.0, -1.0]))
@example(np.array([1e-9, 0.6, -0.8, 0.0]))
@example(np.array([-1e-9, 0.6, -0.8, 0.0]))
@example(np.array([-1.0, 0.0, 0.0, 0.0]))
def test_quaternion_round_trip_is_unit_with_w_nonnegative_and_equal_up_to_sign(quat) -> None:
    R = rotation_from_quaternion(quat)
    assert_rotation(R)
    out = quaternion_from_rotation(R)
    assert out[0] >= 0.0
    assert abs(np.linalg.norm(out) - 1.0) < 1e-15
    unit = quat / np.linalg.norm(quat)
    assert min(np.abs(out - unit).max(), np.abs(out + unit).max()) < 1e-13
    if unit[0] > 1e-6:
        np.testing.assert_allclose(out, unit, rtol=0, atol=1e-13)
    np.testing.assert_allclose(rotation_from_quaternion(out), R, rtol=0, atol=1e-14)


@settings(max_examples=200)
@given(angles, pitches, angles)
@example(PI, 0.0, 0.0)
@example(0.0, 0.0, PI)
@example(PI, 0.0, PI)
@example(-PI + 1e-12, 1.0, PI - 1e-12)
def test_euler_quaternion_euler_round_trip_keeps_angles(roll, pitch, yaw) -> None:
    quat = quaternion_from_rotation(rotation_from_euler([roll, pitch, yaw]))
    assert quat[0] >= 0.0
    rpy = euler_from_rotation(rotation_from_quaternion(quat))
    assert np.all(angle_diff(rpy, [roll, pitch, yaw]) < 1e-12)


def test_rotation_from_quaternion_normalises_and_rejects_zero_norm() -> None:
    np.testing.assert_allclose(
        rotation_from_quaternion([2.0, 0.0, 0.0, 2.0]), rotz(PI / 2), rtol=0, atol=1e-15
    )
    with pytest.raises(SingularityError, match="zero-norm"):
        rotation_from_quaternion([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match=r"quat: expected shape \(4,\), got \(3,\)"):
        rotation_from_quaternion([1.0, 0.0, 0.0])


# -- SO(3) exponential and logarithm --------------------------------------------------------


@settings(max_examples=200)
@given(st.lists(st.floats(-4.0, 4.0), min_size=3, max_size=3).map(np.array))
@example(np.array([1e-9, -2e-9, 5e-10]))
@example(np.array([0.0, 0.0, 0.0]))
@example(np.array([0.0, 0.0, PI]))
def test_so3_exp_equals_matrix_exponential_of_skew(omega) -> None:
    np.testing.assert_allclose(so3_exp(omega), scipy.linalg.expm(skew(omega)), rtol=0, atol=1e-13)


def test_so3_exp_about_z_equals_rotz() -> None:
    np.testing.assert_allclose(so3_exp([0.0, 0.0, 0.7]), rotz(0.7), rtol=0, atol=1e-16)


ANGLES_NEAR_0_AND_PI = [
    0.0,
    1e-14,
    1e-10,
    1e-8,
    1e-7,
    9.9e-7,
    1.01e-6,
    1e-5,
    1e-3,
    0.5,
    2.0,
    2.69,
    2.7,
    PI - 1e-2,
    PI - 1e-3,
    PI - 1.01e-4,
    PI - 5e-5,
    PI - 1e-5,
    PI - 1e-7,
    PI - 1e-10,
]


@pytest.mark.parametrize("angle", ANGLES_NEAR_0_AND_PI)
def test_so3_log_inverts_so3_exp_to_1e_minus_14_near_zero_and_near_pi(angle) -> None:
    rng = np.random.default_rng(int(angle * 1e6) % 2**32)
    for _ in range(50):
        axis = rng.normal(size=3)
        omega = angle * axis / np.linalg.norm(axis)
        back = so3_log(so3_exp(omega))
        np.testing.assert_allclose(back, omega, rtol=0, atol=1e-14)


@given(unit_vectors())
@example(np.array([1.0, 0.0, 0.0]))
@example(np.array([0.0, -1.0, 0.0]))
def test_so3_log_at_exactly_pi_returns_angle_pi_and_an_equivalent_rotation(axis) -> None:
    R = so3_exp(PI * axis)
    omega = so3_log(R)
    assert abs(np.linalg.norm(omega) - PI) < 1e-14
    assert min(np.abs(omega - PI * axis).max(), np.abs(omega + PI * axis).max()) < 1e-7
    np.testing.assert_allclose(so3_exp(omega), R, rtol=0, atol=1e-14)


@settings(max_examples=300)
@given(
    st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
)
def test_so3_exp_of_so3_log_gives_back_any_rotation_with_angle_at_most_pi(quat) -> None:
    R = rotation_from_quaternion(quat)
    omega = so3_log(R)
    assert np.linalg.norm(omega) <= PI + 1e-15
    np.testing.assert_allclose(so3_exp(omega), R, rtol=0, atol=1e-14)


def test_so3_log_of_identity_is_exactly_zero() -> None:
    np.testing.assert_array_equal(so3_log(np.eye(3)), np.zeros(3))


# -- wrap_angle ------------------------------------------------------------------------------


def _odd_multiples_of_pi_and_neighbours() -> list[float]:
    out = []
    for k in range(-7, 8):
        x = (2 * k + 1) * PI
        out += [x, np.nextafter(x, np.inf), np.nextafter(x, -np.inf)]
    return out


@settings(max_examples=500)
@given(st.floats(-1e4, 1e4))
@example(PI)
@example(-PI)
@example(np.nextafter(PI, 4.0))
@example(np.nextafter(-PI, -4.0))
@example(3 * PI)
@example(-3 * PI)
@example(0.0)
@example(-0.0)
def test_wrap_angle_lands_in_half_open_interval_and_is_congruent(angle) -> None:
    w = float(wrap_angle(angle))
    assert -PI < w <= PI
    # Congruent modulo 2 pi (up to the rounding of the input's own magnitude).
    tol = 4e-16 * max(1.0, abs(angle))
    assert abs(math.sin(w) - math.sin(angle)) <= tol
    assert abs(math.cos(w) - math.cos(angle)) <= tol


@pytest.mark.parametrize("angle", _odd_multiples_of_pi_and_neighbours())
def test_wrap_angle_never_returns_minus_pi_at_odd_multiples_of_pi(angle) -> None:
    w = float(wrap_angle(angle))
    assert -PI < w <= PI
    assert abs(abs(w) - PI) < 1e-14 * max(1.0, abs(angle))


def test_wrap_angle_maps_pi_and_minus_pi_to_pi_and_keeps_interior_angles() -> None:
    assert float(wrap_angle(PI)) == PI
    assert float(wrap_angle(-PI)) == PI
    inner = np.array([-3.0, -1.0, 0.0, 0.5, 3.1])
    np.testing.assert_allclose(wrap_angle(inner), inner, rtol=0, atol=1e-15)


def test_wrap_angle_keeps_the_shape_of_array_input() -> None:
    a = np.array([[4.0, -4.0], [7.0, 0.0]])
    w = wrap_angle(a)
    assert w.shape == (2, 2)
    np.testing.assert_allclose(w, [[4.0 - 2 * PI, -4.0 + 2 * PI], [7.0 - 2 * PI, 0.0]], atol=1e-15)
