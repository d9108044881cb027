"""Plant (uvms.backends.numba.plant): a mission's simulated vehicle and arm, a step at a time.

The kinematic plant's step is the exact exponential of the body twist (against scipy's expm),
keeps R orthonormal, drifts with the current, holds a stuck joint; the dynamic plant steps
the state as the NumPy DynamicsModel (the force terms' specification) does; bad commands move
nothing.
"""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from typing import Any

import numpy as np
import pytest
from scipy.linalg import expm

import uvms
from uvms.model.rotations import euler_from_rotation, rotation_from_euler, skew
from uvms.simulation.dynamic import dynamics_model
from uvms.simulation.mission import mission_from_dict


def _mission(name: str = "paper-grasp", **edits: Any) -> uvms.Mission:
    ref = resources.files("uvms") / "data" / "missions" / f"{name}.toml"
    data = tomllib.loads(ref.read_text())
    data["duration_s"] = 2.0
    data.update(copy.deepcopy(edits))
    return mission_from_dict(data)


def _twist_matrix(nu: np.ndarray) -> np.ndarray:
    X = np.zeros((4, 4))
    X[:3, :3] = skew(nu[3:])
    X[:3, 3] = nu[:3]
    return X


@pytest.mark.parametrize("scale", [1e-9, 1e-5, 0.1, 1.0, 3.0])
def test_a_kinematic_step_is_the_exponential_of_the_body_twist(scale: float) -> None:
    mission = _mission()
    rng = np.random.default_rng(7)
    dt = mission.dt
    for _ in range(10):
        plant = uvms.Plant(mission)
        zeta = np.zeros(mission.robot.dof)
        zeta[:6] = rng.normal(size=6) * scale / dt * 0.37
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = plant.R_world_body, plant.p_world
        plant.advance(zeta)
        T1 = T @ expm(_twist_matrix(zeta[:6]) * dt)
        np.testing.assert_allclose(plant.R_world_body, T1[:3, :3], atol=1e-13)
        np.testing.assert_allclose(plant.p_world, T1[:3, 3], atol=1e-13)
        np.testing.assert_allclose(plant.q[3:6], euler_from_rotation(T1[:3, :3]), atol=1e-12)
        np.testing.assert_array_equal(plant.nu, zeta[:6])


def test_the_attitude_stays_orthonormal_over_many_steps() -> None:
    plant = uvms.Plant(_mission())
    zeta = np.zeros(plant.mission.robot.dof)
    zeta[:6] = [0.3, 0.1, 0.0, 20.0, -40.0, 90.0]
    for _ in range(10000):
        plant.advance(zeta)
    R = plant.R_world_body
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)


def test_the_joints_move_by_their_rates_and_a_stuck_joint_holds_from_its_time() -> None:
    mission = _mission(disturbances={"stuck_joint": {"joint": 2, "from_s": 0.05}})
    plant = uvms.Plant(mission)
    zeta = np.zeros(mission.robot.dof)
    zeta[6:] = [0.1, 0.2, -0.3, 0.4]
    for _ in range(5):  # t = 0 .. 0.04 s: free
        plant.advance(zeta)
    np.testing.assert_allclose(plant.q[6:], np.asarray(mission.q0[6:]) + 5 * mission.dt * zeta[6:])
    held = plant.q[7]
    for _ in range(5):
        plant.advance(zeta)
    assert plant.q[7] == held and plant.joint_rates[1] == 0.0
    assert plant.joint_rates[0] == 0.1


def test_a_constant_current_drifts_the_vehicle_and_a_varying_one_follows_its_sine() -> None:
    c, a, period = np.array([0.1, -0.2, 0.05]), np.array([0.0, 0.1, 0.0]), 1.0
    plant = uvms.Plant(_mission(disturbances={"current_m_s": c.tolist()}))
    zero = np.zeros(plant.mission.robot.dof)
    for _ in range(100):
        plant.advance(zero)
    np.testing.assert_allclose(plant.p_world, c * 1.0, rtol=1e-12)
    varying = uvms.Plant(
        _mission(
            disturbances={
                "current_m_s": c.tolist(),
                "current_variation": {"amplitude_m_s": a.tolist(), "period_s": period},
            }
        )
    )
    dt = varying.mission.dt
    expected = np.zeros(3)
    for k in range(37):
        expected = expected + (c + a * np.sin(2 * np.pi * k * dt / period)) * dt
        varying.advance(zero)
    np.testing.assert_allclose(varying.p_world, expected, rtol=0, atol=1e-15)


def test_measure_adds_the_missions_noise_from_its_seed() -> None:
    noise = {"position_m": 0.01, "angle_deg": 0.5, "joint_deg": 0.2}
    mission = _mission(disturbances={"seed": 11, "noise_q": noise})
    a, b = uvms.Plant(mission), uvms.Plant(mission)
    draws = np.array([a.measure() - a.q for _ in range(4000)])
    np.testing.assert_array_equal(b.measure() - b.q, draws[0])
    sigma = np.array([0.01] * 3 + [np.radians(0.5)] * 3 + [np.radians(0.2)] * 4)
    np.testing.assert_allclose(draws.std(axis=0), sigma, rtol=0.06)
    quiet = uvms.Plant(_mission())
    np.testing.assert_array_equal(quiet.measure(), quiet.q)


@pytest.mark.parametrize("bad", ["nan", "short"])
def test_a_bad_command_is_an_input_error_and_moves_nothing(bad: str) -> None:
    plant = uvms.Plant(_mission())
    before = plant.q
    command = np.full(plant.mission.robot.dof, np.nan) if bad == "nan" else np.zeros(3)
    with pytest.raises(uvms.InputError, match="zeta_cmd"):
        plant.advance(command)
    np.testing.assert_array_equal(plant.q, before)
    assert plant.k == 0


def test_reset_returns_to_q0_at_rest() -> None:
    mission = _mission()
    plant = uvms.Plant(mission)
    plant.advance(np.full(mission.robot.dof, 0.1))
    plant.reset()
    np.testing.assert_array_equal(plant.q, mission.q0)
    assert plant.k == 0 and plant.t == 0.0 and not np.any(plant.nu)


def test_the_dynamic_plant_steps_as_the_numpy_dynamics_model() -> None:
    """20 control steps under a varying command and a current: the compiled plant's state
    (pose, velocities, joints and rates) against DynamicsModel.advance, to 1e-9."""
    mission = _mission(
        "bluerov-grasp",
        simulation={"model": "dynamic"},
        disturbances={"current_m_s": [0.1, -0.05, 0.02]},
    )
    plant = uvms.Plant(mission)
    model = dynamics_model(mission)
    x = model.initial_state(mission.q0)
    rng = np.random.default_rng(5)
    n = model.n_joints
    for _ in range(20):
        zeta = rng.uniform(-0.2, 0.2, 6 + n)
        plant.advance(zeta)
        x, _ = model.advance(x, zeta, np.array([0.1, -0.05, 0.02]), mission.dt, mission.n_inner)
        R = rotation_from_euler(plant.q[3:6])
        np.testing.assert_allclose(plant.p_world, x[:3], rtol=0, atol=1e-9)
        np.testing.assert_allclose(R, model.layout.rotation(x), rtol=0, atol=1e-9)
        np.testing.assert_allclose(plant.nu, x[7:13], rtol=0, atol=1e-9)
        np.testing.assert_allclose(plant.q[6:], x[13 : 13 + n], rtol=0, atol=1e-9)
        np.testing.assert_allclose(plant.joint_rates, x[13 + n : 13 + 2 * n], rtol=0, atol=1e-9)
