"""Tests of uvms.model.dh: the DH link transform, the chain of frames and the arm Jacobian."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uvms.model.dh import arm_frames, arm_jacobian, dh_transform
from uvms.model.rotations import rotx, rotz, so3_log

PI = math.pi


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def rot4(R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    return T


# -- dh_transform on simple parameter sets -----------------------------------------------------


def test_dh_transform_of_all_zero_parameters_is_identity() -> None:
    np.testing.assert_array_equal(dh_transform(0.0, 0.0, 0.0, 0.0), np.eye(4))


def test_dh_transform_with_only_theta_is_rotation_about_z() -> None:
    np.testing.assert_allclose(dh_transform(0.8, 0.0, 0.0, 0.0), rot4(rotz(0.8)), atol=1e-15)


def test_dh_transform_with_only_d_is_translation_along_z() -> None:
    np.testing.assert_array_equal(dh_transform(0.0, 0.25, 0.0, 0.0), trans(z=0.25))


def test_dh_transform_with_only_a_is_translation_along_x() -> None:
    np.testing.assert_array_equal(dh_transform(0.0, 0.0, 0.3, 0.0), trans(x=0.3))


def test_dh_transform_with_only_alpha_is_rotation_about_x() -> None:
    np.testing.assert_allclose(dh_transform(0.0, 0.0, 0.0, -0.6), rot4(rotx(-0.6)), atol=1e-15)


def test_dh_transform_theta_90_alpha_90_worked_by_hand() -> None:
    # Rz(90) Tz(0.1) Tx(0.2) Rx(90): origin Rz(90) [0.2, 0, 0.1] = [0, 0.2, 0.1];
    # rotation Rz(90) Rx(90): x1 = y0, y1 = z0, z1 = x0.
    expected = np.array(
        [
            [0.0, 0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0, 0.2],
            [0.0, 1.0, 0.0, 0.1],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    np.testing.assert_allclose(dh_transform(PI / 2, 0.1, 0.2, PI / 2), expected, atol=1e-15)


def test_dh_transform_first_row_has_minus_sin_theta_cos_alpha_erratum_2() -> None:
    # theta = 90 deg, alpha = 0: x_i = y_{i-1}, y_i = -x_{i-1}; the print's +s c gives +1.
    A = dh_transform(PI / 2, 0.0, 0.0, 0.0)
    assert A[0, 1] == pytest.approx(-1.0, abs=1e-16)


finite = st.floats(-PI, PI)
lengths = st.floats(-1.0, 1.0)


@settings(max_examples=200)
@given(finite, lengths, lengths, finite)
def test_dh_transform_equals_rz_tz_tx_rx_composition(theta, d, a, alpha) -> None:
    expected = rot4(rotz(theta)) @ trans(z=d) @ trans(x=a) @ rot4(rotx(alpha))
    np.testing.assert_allclose(dh_transform(theta, d, a, alpha), expected, rtol=0, atol=1e-15)


# -- arm_frames ------------------------------------------------------------------------------


def random_dh(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack(
        [
            rng.uniform(-PI, PI, n),
            rng.uniform(-0.5, 0.5, n),
            rng.uniform(-0.5, 0.5, n),
            rng.uniform(-PI, PI, n),
        ]
    )


def test_arm_frames_is_the_running_product_of_link_transforms_with_offsets_erratum_1() -> None:
    rng = np.random.default_rng(3)
    dh = random_dh(rng, 5)
    joints = rng.uniform(-PI, PI, 5)
    frames = arm_frames(dh, joints)
    assert frames.shape == (6, 4, 4)
    np.testing.assert_array_equal(frames[0], np.eye(4))
    T = np.eye(4)
    for i in range(5):
        off, d, a, alpha = dh[i]
        T = T @ dh_transform(joints[i] + off, d, a, alpha)
        np.testing.assert_allclose(frames[i + 1], T, rtol=0, atol=1e-15)
    # A sum of the link matrices (the print of eq. 1) would not even be a rigid transform.
    np.testing.assert_allclose(frames[-1][3], [0.0, 0.0, 0.0, 1.0], atol=0)


def test_arm_frames_planar_two_link_arm_worked_by_hand() -> None:
    # a1 = 0.3, a2 = 0.2, alpha = 0: tip = [0.3 c1 + 0.2 c12, 0.3 s1 + 0.2 s12, 0].
    dh = np.array([[0.0, 0.0, 0.3, 0.0], [0.0, 0.0, 0.2, 0.0]])
    t1, t2 = 0.4, -1.1
    tip = arm_frames(dh, np.array([t1, t2]))[-1]
    expected = [
        0.3 * math.cos(t1) + 0.2 * math.cos(t1 + t2),
        0.3 * math.sin(t1) + 0.2 * math.sin(t1 + t2),
        0,
    ]
    np.testing.assert_allclose(tip[:3, 3], expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(tip[:3, :3], rotz(t1 + t2), rtol=0, atol=1e-15)


def test_arm_frames_theta_offset_adds_to_the_joint_variable() -> None:
    with_offset = np.array([[0.5, 0.1, 0.2, 0.3]])
    without = np.array([[0.0, 0.1, 0.2, 0.3]])
    np.testing.assert_allclose(
        arm_frames(with_offset, np.array([0.25]))[-1],
        arm_frames(without, np.array([0.75]))[-1],
        rtol=0,
        atol=1e-16,
    )


# -- arm_jacobian ----------------------------------------------------------------------------


def test_arm_jacobian_planar_two_link_arm_worked_by_hand() -> None:
    # J_lin = [[-0.3 s1 - 0.2 s12, -0.2 s12], [0.3 c1 + 0.2 c12, 0.2 c12], [0, 0]], J_ang z.
    dh = np.array([[0.0, 0.0, 0.3, 0.0], [0.0, 0.0, 0.2, 0.0]])
    t1, t2 = 0.4, -1.1
    s1, c1, s12, c12 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2)
    expected = np.array(
        [
            [-0.3 * s1 - 0.2 * s12, -0.2 * s12],
            [0.3 * c1 + 0.2 * c12, 0.2 * c12],
            [0.0, 0.0],
            [0.0, 0.0],
            [0.0, 0.0],
            [1.0, 1.0],
        ]
    )
    J = arm_jacobian(arm_frames(dh, np.array([t1, t2])))
    np.testing.assert_allclose(J, expected, rtol=0, atol=1e-15)


def test_arm_jacobian_matches_central_differences_of_arm_frames_on_random_arms() -> None:
    rng = np.random.default_rng(20240601)
    h = 1e-6
    worst = 0.0
    for trial in range(100):
        n = 1 + trial % 7
        dh = random_dh(rng, n)
        joints = rng.uniform(-PI, PI, n)
        J = arm_jacobian(arm_frames(dh, joints))
        assert J.shape == (6, n)
        for k in range(n):
            step = np.zeros(n)
            step[k] = h
            Tp = arm_frames(dh, joints + step)[-1]
            Tm = arm_frames(dh, joints - step)[-1]
            lin = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            ang = so3_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
            worst = max(worst, np.abs(lin - J[:3, k]).max(), np.abs(ang - J[3:, k]).max())
    assert worst < 1e-8
