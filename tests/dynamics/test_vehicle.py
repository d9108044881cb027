"""The vehicle model: M, C, D, g against independent forms, and the power balance."""

from __future__ import annotations

import numpy as np
import pytest

from uvms.dynamics.vehicle import (
    added_mass_matrix,
    body_acceleration,
    coriolis_forces,
    coriolis_matrix,
    current_in_body,
    damping_forces,
    damping_inverse,
    damping_matrix,
    kinetic_energy,
    restoring_forces,
    rigid_body_mass_matrix,
)
from uvms.model.dynamics_params import DynamicsParams
from uvms.model.rotations import rotation_from_euler, so3_exp

RNG = np.random.default_rng(20221205)


def _random_spd(n: int, rng: np.random.Generator) -> np.ndarray:
    A = rng.normal(size=(n, n))
    return A @ A.T + n * np.eye(n)


def _random_rigid_body(rng: np.random.Generator) -> tuple[float, np.ndarray, np.ndarray]:
    """(m, I_g, r_g) of a cloud of point masses, from first principles."""
    masses = rng.uniform(0.1, 2.0, 12)
    points = rng.normal(scale=0.3, size=(12, 3)) + rng.normal(scale=0.1, size=3)
    m = float(masses.sum())
    r_g = masses @ points / m
    d = points - r_g
    I_g = sum(
        mk * (dk @ dk * np.eye(3) - np.outer(dk, dk)) for mk, dk in zip(masses, d, strict=True)
    )
    return m, np.asarray(I_g), r_g


def test_rigid_body_kinetic_energy_equals_that_of_its_point_masses() -> None:
    # M_RB (with the parallel-axis inertia about the origin) against 1/2 sum m_k |v + w x r_k|^2.
    for _ in range(50):
        masses = RNG.uniform(0.1, 2.0, 9)
        points = RNG.normal(scale=0.3, size=(9, 3)) + RNG.normal(scale=0.2, size=3)
        m = float(masses.sum())
        r_g = masses @ points / m
        d = points - r_g
        I_g = sum(
            mk * (dk @ dk * np.eye(3) - np.outer(dk, dk)) for mk, dk in zip(masses, d, strict=True)
        )
        M = rigid_body_mass_matrix(m, np.asarray(I_g), r_g)
        nu = RNG.normal(size=6)
        v_points = nu[:3] + np.cross(nu[3:], points)
        expected = 0.5 * float(np.sum(masses * np.sum(v_points**2, axis=1)))
        assert kinetic_energy(M, nu) == pytest.approx(expected, rel=1e-12)
        np.testing.assert_allclose(M, M.T, atol=1e-14)
        assert np.min(np.linalg.eigvalsh(M)) > 0.0


def test_rigid_body_coriolis_equals_the_newton_euler_equations() -> None:
    # C_RB(nu) nu = [m (w x v + w x (w x r_g)); w x (I_o w) + m r_g x (w x v)].
    for _ in range(200):
        m, I_g, r_g = _random_rigid_body(RNG)
        M = rigid_body_mass_matrix(m, I_g, r_g)
        I_o = M[3:, 3:]
        nu = RNG.normal(size=6)
        v, w = nu[:3], nu[3:]
        expected = np.concatenate(
            [
                m * (np.cross(w, v) + np.cross(w, np.cross(w, r_g))),
                np.cross(w, I_o @ w) + m * np.cross(r_g, np.cross(w, v)),
            ]
        )
        np.testing.assert_allclose(coriolis_forces(M, nu), expected, rtol=1e-12, atol=1e-12)


def test_coriolis_matrix_is_skew_symmetric_and_gives_the_coriolis_forces() -> None:
    for _ in range(200):
        M = _random_spd(6, RNG)
        nu = RNG.normal(size=6)
        C = coriolis_matrix(M, nu)
        np.testing.assert_allclose(C + C.T, 0.0, atol=1e-12)
        np.testing.assert_allclose(C @ nu, coriolis_forces(M, nu), rtol=1e-12, atol=1e-12)
        assert abs(nu @ C @ nu) < 1e-11 * (1.0 + np.abs(C).max())


def test_added_mass_coriolis_equals_fossens_diagonal_form() -> None:
    # Fossen's C_A(nu_r) of a diagonal added mass, written with his (negative) derivatives.
    for _ in range(50):
        mags = RNG.uniform(0.0, 20.0, 6)
        Xu, Yv, Zw, Kp, Mq, Nr = -mags
        u, v, w, p, q, r = RNG.normal(size=6)
        fossen = np.array(
            [
                [0, 0, 0, 0, -Zw * w, Yv * v],
                [0, 0, 0, Zw * w, 0, -Xu * u],
                [0, 0, 0, -Yv * v, Xu * u, 0],
                [0, -Zw * w, Yv * v, 0, -Nr * r, Mq * q],
                [Zw * w, 0, -Xu * u, Nr * r, 0, -Kp * p],
                [-Yv * v, Xu * u, 0, -Mq * q, Kp * p, 0],
            ]
        )
        C = coriolis_matrix(added_mass_matrix(mags), np.array([u, v, w, p, q, r]))
        np.testing.assert_allclose(C, fossen, atol=1e-13)


def test_restoring_forces_equal_fossens_euler_angle_expansion() -> None:
    for _ in range(200):
        phi, theta, psi = RNG.uniform(-np.pi, np.pi), RNG.uniform(-1.5, 1.5), RNG.uniform(-3, 3)
        W, B = RNG.uniform(50, 150, 2)
        xg, yg, zg = RNG.normal(scale=0.05, size=3)
        xb, yb, zb = RNG.normal(scale=0.05, size=3)
        sph, cph, sth, cth = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
        fossen = np.array(
            [
                (W - B) * sth,
                -(W - B) * cth * sph,
                -(W - B) * cth * cph,
                -(yg * W - yb * B) * cth * cph + (zg * W - zb * B) * cth * sph,
                (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cph,
                -(xg * W - xb * B) * cth * sph - (yg * W - yb * B) * sth,
            ]
        )
        R = rotation_from_euler([phi, theta, psi])
        g = restoring_forces(R, W, B, np.array([xg, yg, zg]), np.array([xb, yb, zb]))
        np.testing.assert_allclose(g, fossen, rtol=1e-12, atol=1e-12)


def test_a_level_vehicle_with_the_buoyancy_above_the_gravity_feels_a_righting_moment() -> None:
    # Signs: roll to starboard (phi > 0) must give a moment back to port (-g_4 < 0).
    R = rotation_from_euler([0.1, 0.0, 0.0])
    g = restoring_forces(R, 100.0, 100.0, np.zeros(3), np.array([0.0, 0.0, -0.01]))
    assert -g[3] < 0.0 and abs(g[4]) < 1e-15
    R = rotation_from_euler([0.0, 0.1, 0.0])  # bow up
    g = restoring_forces(R, 100.0, 100.0, np.zeros(3), np.array([0.0, 0.0, -0.01]))
    assert -g[4] < 0.0
    # A heavy vehicle (W > B) is pushed down (+z, NED) when level.
    g = restoring_forces(np.eye(3), 110.0, 100.0, np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(-g, [0, 0, 10.0, 0, 0, 0])


def test_damping_is_positive_and_its_matrix_gives_its_forces() -> None:
    for _ in range(100):
        lin, quad = RNG.uniform(0, 50, 6), RNG.uniform(0, 200, 6)
        nu = RNG.normal(size=6)
        D = damping_matrix(lin, quad, nu)
        np.testing.assert_allclose(D @ nu, damping_forces(lin, quad, nu), rtol=1e-14)
        assert nu @ damping_forces(lin, quad, nu) >= 0.0
        assert np.all(np.linalg.eigvalsh(0.5 * (D + D.T)) >= 0.0)


def test_damping_inverse_returns_the_velocity_whose_damping_is_the_force() -> None:
    # random magnitudes, with purely linear and purely quadratic axes among them
    for k in range(200):
        lin, quad = RNG.uniform(0, 50, 6), RNG.uniform(0, 200, 6)
        lin[k % 6] = 0.0 if k % 3 == 0 else lin[k % 6]
        quad[(k + 1) % 6] = 0.0 if k % 3 == 1 else quad[(k + 1) % 6]
        nu = RNG.normal(size=6) * RNG.choice([1e-6, 1.0, 10.0])
        np.testing.assert_allclose(
            damping_inverse(lin, quad, damping_forces(lin, quad, nu)), nu, rtol=1e-10, atol=1e-15
        )
    assert np.all(damping_inverse(np.zeros(3), np.ones(3), np.zeros(3)) == 0.0)  # no 0/0


def test_bluerov2_matrices_are_positive_and_the_damping_removes_energy(
    bluerov2: DynamicsParams,
) -> None:
    v = bluerov2.vehicle
    M = rigid_body_mass_matrix(v.mass, v.inertia_cg, v.centre_of_gravity) + added_mass_matrix(
        v.added_mass
    )
    np.testing.assert_allclose(np.diag(M), [19.86, 20.62, 32.18, 0.449, 0.365, 0.592])
    for _ in range(100):
        nu = RNG.normal(size=6)
        assert nu @ damping_forces(v.linear_damping, v.quadratic_damping, nu) > 0.0


def test_body_acceleration_solves_the_equations_of_relative_motion() -> None:
    # Residual of M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D nu_r + g = tau,
    # with nu_c_dot found by differencing nu_c(t) = R(t)^T v_c along R_dot = R S(w).
    for _ in range(50):
        m, I_g, r_g = _random_rigid_body(RNG)
        M_RB = rigid_body_mass_matrix(m, I_g, r_g)
        mags = RNG.uniform(0, 10, 6)
        M_A = added_mass_matrix(mags)
        M_inv = np.linalg.inv(M_RB + M_A)
        lin, quad = RNG.uniform(0, 30, 6), RNG.uniform(0, 100, 6)
        R = rotation_from_euler(RNG.uniform(-1, 1, 3))
        vc = RNG.normal(scale=0.5, size=3)
        nu = RNG.normal(size=6)
        tau, g = RNG.normal(scale=20, size=6), RNG.normal(scale=5, size=6)
        nu_c = current_in_body(R, vc)
        nu_dot = body_acceleration(M_RB, M_A, M_inv, lin, quad, nu, nu_c, tau, g)
        eps = 1e-6
        plus = current_in_body(R @ so3_exp(nu[3:] * eps), vc)
        minus = current_in_body(R @ so3_exp(-nu[3:] * eps), vc)
        nu_c_dot = (plus - minus) / (2 * eps)
        nu_r = nu - nu_c
        residual = (
            M_RB @ nu_dot
            + coriolis_matrix(M_RB, nu) @ nu
            + M_A @ (nu_dot - nu_c_dot)
            + coriolis_matrix(M_A, nu_r) @ nu_r
            + damping_matrix(lin, quad, nu_r) @ nu_r
            + g
            - tau
        )
        np.testing.assert_allclose(residual, 0.0, atol=1e-7)


def test_the_power_balance_without_current_and_restoring_forces() -> None:
    # d/dt (1/2 nu^T M nu) = nu^T (tau - D(nu) nu): the Coriolis terms do no work.
    for _ in range(100):
        m, I_g, r_g = _random_rigid_body(RNG)
        M_RB = rigid_body_mass_matrix(m, I_g, r_g)
        M_A = added_mass_matrix(RNG.uniform(0, 10, 6))
        M = M_RB + M_A
        lin, quad = RNG.uniform(0, 30, 6), RNG.uniform(0, 100, 6)
        nu, tau = RNG.normal(size=6), RNG.normal(scale=10, size=6)
        nu_dot = body_acceleration(
            M_RB, M_A, np.linalg.inv(M), lin, quad, nu, np.zeros(6), tau, np.zeros(6)
        )
        power = nu @ M @ nu_dot
        expected = nu @ tau - nu @ damping_forces(lin, quad, nu)
        assert power == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_a_body_drifting_with_the_current_without_turning_is_at_rest_in_the_water() -> None:
    m, I_g, r_g = _random_rigid_body(RNG)
    M_RB = rigid_body_mass_matrix(m, I_g, r_g)
    M_A = added_mass_matrix(RNG.uniform(0, 10, 6))
    R = rotation_from_euler([0.3, -0.2, 1.0])
    nu_c = current_in_body(R, np.array([0.5, -0.3, 0.1]))
    nu_dot = body_acceleration(
        M_RB, M_A, np.linalg.inv(M_RB + M_A), np.ones(6), np.ones(6), nu_c, nu_c,
        np.zeros(6), np.zeros(6),
    )  # fmt: skip
    np.testing.assert_allclose(nu_dot, 0.0, atol=1e-14)
