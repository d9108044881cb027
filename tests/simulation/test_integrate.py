"""SE(3) integration and the velocity and joint limits."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from uvms.model.rotations import rotation_from_euler, skew
from uvms.simulation.integrate import clamp_joint_rates, saturate, se3_step


def _twist_matrix(nu: np.ndarray) -> np.ndarray:
    X = np.zeros((4, 4))
    X[:3, :3] = skew(nu[3:])
    X[:3, 3] = nu[:3]
    return X


@pytest.mark.parametrize("scale", [1e-9, 1e-5, 0.1, 1.0, 3.0])
def test_se3_step_equals_the_matrix_exponential_of_the_body_twist(scale: float) -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        p = rng.normal(size=3)
        R = rotation_from_euler(rng.uniform(-1, 1, 3))
        nu = rng.normal(size=6) * scale
        dt = 0.37
        p1, R1 = se3_step(p, R, nu, dt)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        T1 = T @ expm(_twist_matrix(nu) * dt)
        np.testing.assert_allclose(R1, T1[:3, :3], atol=1e-13)
        np.testing.assert_allclose(p1, T1[:3, 3], atol=1e-13)


def test_se3_step_keeps_the_rotation_orthonormal_over_many_steps() -> None:
    p, R = np.zeros(3), np.eye(3)
    nu = np.array([0.3, 0.1, 0.0, 0.2, -0.4, 0.9])
    for _ in range(10000):
        p, R = se3_step(p, R, nu, 0.01)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)


def test_saturate_scales_uniformly_into_the_limits() -> None:
    zeta = np.array([2.0, -1.0, 0.5])
    limits = np.array([1.0, 1.0, 1.0])
    out, factor = saturate(zeta, limits)
    assert factor == pytest.approx(0.5)
    np.testing.assert_allclose(out, zeta * 0.5)
    assert np.all(np.abs(out) <= limits + 1e-15)


def test_saturate_leaves_velocities_within_limits_unchanged() -> None:
    zeta = np.array([0.2, -0.3])
    out, factor = saturate(zeta, np.array([1.0, 1.0]))
    assert factor == 1.0
    np.testing.assert_array_equal(out, zeta)


def test_clamp_joint_rates_stops_a_joint_at_its_limit() -> None:
    limits = np.array([[-1.0, 1.0], [-1.0, 1.0]])
    joints = np.array([0.995, 0.0])
    rates = clamp_joint_rates(np.array([1.0, 1.0]), joints, limits, 0.01)
    assert joints[0] + rates[0] * 0.01 <= 1.0 + 1e-15
    assert rates[1] == 1.0
    away = clamp_joint_rates(np.array([-1.0, 0.0]), np.array([1.0, 0.0]), limits, 0.01)
    assert away[0] == -1.0
