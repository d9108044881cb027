"""Tests of uvms.model.robot: forward kinematics of the whole system and every Jacobian."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms.errors import InputError, SingularityError
from uvms.model import Robot, so3_log, wrap_angle
from uvms.model.chain import chain_frames, chain_from_dh, chain_jacobian
from uvms.model.dh import arm_frames
from uvms.model.rotations import rotx, roty, rotz

PI = math.pi
DEG = PI / 180.0

# Table I in SI: a1 = 0.067 m, a2 = 0.18995 m, d4 = 0.415 m.
A1, A2, D4 = 0.067, 0.18995, 0.415
# robcutt2's assumed mount BT_0: frame 0 at [0.35, 0, 0.10] m in the body, R_B0 = Rz(90 deg).
MOUNT_P = np.array([0.35, 0.0, 0.10])
MOUNT_R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])

#: Central-difference step and the bound on |finite difference - Jacobian| (m/s, rad/s per unit
#: of zeta). Truncation is O(h^2) ~ 1e-12 and rounding ~ eps |f| / h ~ 1e-9 here (measured: < 1e-9).
H = 1e-6
FD_TOL = 1e-8
N_CONFIGS = 100


def homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def q_of(robot: Robot, joints_deg, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.concatenate([xyz, rpy, np.radians(joints_deg)])


# -- robcutt2 forward kinematics worked by hand from Table I --------------------------------
#
# A_i = Rz(theta_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i); Rx(90) maps [x, y, z] -> [x, -z, y].
#   A1 = Rz(t1) Tx(a1) Rx(90)    A2 = Rz(t2) Tx(a2)    A3 = Rz(t3 + 90)    A4 = Rz(t4) Tz(d4)
#
# All joints zero:
#   in frame 2 the tip is Rz(90) [0, 0, d4] = [0, 0, d4] (a rotation about z leaves z alone);
#   in frame 1: [a2, 0, 0] + [0, 0, d4] = [a2, 0, d4];
#   in frame 0: [a1, 0, 0] + Rx(90) [a2, 0, d4] = [a1 + a2, -d4, 0] = [0.25695, -0.415, 0].
#   0R_4 = Rx(90) Rz(90) = [[0, -1, 0], [0, 0, -1], [1, 0, 0]].
# theta_2 = 90 deg:
#   in frame 1: Rz(90) [a2, 0, 0] + Rz(180) [0, 0, d4] = [0, a2, d4];
#   in frame 0: [a1, 0, 0] + Rx(90) [0, a2, d4] = [a1, -d4, a2] = [0.067, -0.415, 0.18995].
#   0R_4 = Rx(90) Rz(180) = [[-1, 0, 0], [0, 0, -1], [0, -1, 0]].
# theta_1 = 90 deg: everything above turned by Rz(90) about z_0:
#   tip Rz(90) [a1 + a2, -d4, 0] = [d4, a1 + a2, 0] = [0.415, 0.25695, 0];
#   0R_4 = Rz(90) Rx(90) Rz(90) = [[0, 0, 1], [0, -1, 0], [1, 0, 0]].
# theta_3 = -90 deg (A3 = I) and theta_4 = 40 deg: z_3 = z_2 = z_1, so the tip stays at
#   [a1 + a2, -d4, 0] (erratum 3); 0R_4 = Rx(90) Rz(40 deg).
ROBCUTT2_HAND = [
    ([0, 0, 0, 0], [A1 + A2, -D4, 0.0], [[0, -1, 0], [0, 0, -1], [1, 0, 0]]),
    ([0, 90, 0, 0], [A1, -D4, A2], [[-1, 0, 0], [0, 0, -1], [0, -1, 0]]),
    ([90, 0, 0, 0], [D4, A1 + A2, 0.0], [[0, 0, 1], [0, -1, 0], [1, 0, 0]]),
    ([0, 0, -90, 40], [A1 + A2, -D4, 0.0], (rotx(PI / 2) @ rotz(40 * DEG)).tolist()),
]


@pytest.mark.parametrize("joints_deg, position, rotation", ROBCUTT2_HAND)
def test_robcutt2_arm_transform_matches_table_i_worked_by_hand(
    robcutt2, joints_deg, position, rotation
) -> None:
    T = robcutt2.arm_transform(np.radians(joints_deg))
    np.testing.assert_allclose(T[:3, 3], position, rtol=0, atol=1e-15)
    np.testing.assert_allclose(T[:3, :3], rotation, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(T[3], [0.0, 0.0, 0.0, 1.0])


def test_robcutt2_arm_frames_origins_at_zero_worked_by_hand(robcutt2) -> None:
    # O_0 = 0; O_1 = [a1, 0, 0]; O_2 = O_1 + Rx(90) [a2, 0, 0] = [a1 + a2, 0, 0]; O_3 = O_2
    # (link 3 has no length); O_4 = O_3 + d4 z_3 with z_3 = Rx(90) e_z = -y_0.
    frames = robcutt2.arm_frames(np.zeros(4))
    origins = frames[:, :3, 3]
    expected = [[0, 0, 0], [A1, 0, 0], [A1 + A2, 0, 0], [A1 + A2, 0, 0], [A1 + A2, -D4, 0]]
    np.testing.assert_allclose(origins, expected, rtol=0, atol=1e-15)


def test_robcutt2_grasper_in_body_at_zero_points_forward_by_d4(robcutt2) -> None:
    # Body frame: MOUNT_P + Rz(90) [a1 + a2, -d4, 0] = [0.35 + d4, a1 + a2, 0.10]:
    # d4 points forward and links 1, 2 lie along the starboard axis (as in Fig. 2).
    T = robcutt2.grasper_pose(np.zeros(10))
    np.testing.assert_allclose(T[:3, 3], [0.35 + D4, A1 + A2, 0.10], rtol=0, atol=1e-15)


def test_robcutt2_grasper_world_position_with_vehicle_yawed_90_worked_by_hand(robcutt2) -> None:
    # Vehicle at [1, 2, 3] facing East (yaw 90): body [0.765, 0.25695, 0.1] -> world
    # [1 - 0.25695, 2 + 0.765, 3 + 0.1].
    q = q_of(robcutt2, [0, 0, 0, 0], xyz=(1.0, 2.0, 3.0), rpy=(0.0, 0.0, PI / 2))
    np.testing.assert_allclose(
        robcutt2.grasper_position(q), [1 - (A1 + A2), 2 + 0.35 + D4, 3.1], rtol=0, atol=1e-15
    )


def test_robcutt2_mount_matches_documented_assumption(robcutt2) -> None:
    np.testing.assert_allclose(robcutt2.mount, homogeneous(MOUNT_R, MOUNT_P), rtol=0, atol=1e-16)


def test_vehicle_transform_is_position_and_rz_ry_rx(any_robot) -> None:
    rng = np.random.default_rng(5)
    q = np.concatenate([[1.5, -0.5, 7.0], [0.3, -0.4, 2.5], rng.uniform(-1, 1, any_robot.n_joints)])
    expected = homogeneous(rotz(2.5) @ roty(-0.4) @ rotx(0.3), np.array([1.5, -0.5, 7.0]))
    np.testing.assert_allclose(any_robot.vehicle_transform(q), expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    "xyz, rpy",
    [((1.0, -2.0, 3.0), (0.2, -0.3, 1.1)), ((-4.0, 0.5, 10.0), (-2.9, 1.2, -3.0))],
)
def test_grasper_pose_is_world_body_times_mount_times_arm_eq_3(any_robot, xyz, rpy) -> None:
    rng = np.random.default_rng(7)
    joints = rng.uniform(-PI, PI, any_robot.n_joints)
    q = np.concatenate([xyz, rpy, joints])
    T_IB = homogeneous(rotz(rpy[2]) @ roty(rpy[1]) @ rotx(rpy[0]), np.array(xyz))
    expected = T_IB @ any_robot.mount @ any_robot.arm_transform(joints)
    np.testing.assert_allclose(any_robot.grasper_pose(q), expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(any_robot.grasper_position(q), expected[:3, 3], rtol=0, atol=1e-14)


def test_robcutt2_grasper_pose_for_moved_vehicle_with_hand_arm_pose(robcutt2) -> None:
    # theta_2 = 90 deg: 0T_4 from the hand derivation above, vehicle translated and rotated.
    xyz, rpy = np.array([0.5, -1.0, 2.0]), np.array([0.1, 0.2, -0.7])
    q = q_of(robcutt2, [0, 90, 0, 0], xyz=xyz, rpy=rpy)
    T_04 = homogeneous(np.array([[-1.0, 0, 0], [0, 0, -1], [0, -1, 0]]), np.array([A1, -D4, A2]))
    T_IB = homogeneous(rotz(rpy[2]) @ roty(rpy[1]) @ rotx(rpy[0]), xyz)
    expected = T_IB @ homogeneous(MOUNT_R, MOUNT_P) @ T_04
    np.testing.assert_allclose(robcutt2.grasper_pose(q), expected, rtol=0, atol=1e-15)


def test_arm6_arm_transform_at_zero_total_joint_angles_worked_by_hand(arm6) -> None:
    # joints = -offsets make every theta zero: A_i = Tz(d_i) Tx(a_i) Rx(alpha_i),
    # alpha = 90, 0, -90, 90, -90, 0 deg. In frame 1 (after Rx(90)): a2 along x -> [0.4318,
    # 0, 0]; A3 adds [0.0203, 0, 0.15005], then Rx(-90) so z_3 = +y_1; A4 adds d4 along y_1
    # -> [0.4521, 0.4318, 0.15005], then Rx(90) back; A5 = Rx(-90): z_5 = +y_1; A6 adds
    # 0.12 along y_1 -> [0.4521, 0.5518, 0.15005]. Frame 0: Rx(90) [x, y, z] = [x, -z, y]
    # = [0.4521, -0.15005, 0.5518]; rotation Rx(90) Rx(-90) Rx(90) Rx(-90) = I.
    T = arm6.arm_transform(-arm6.dh[:, 0])
    np.testing.assert_allclose(T[:3, 3], [0.4521, -0.15005, 0.5518], rtol=0, atol=1e-15)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), rtol=0, atol=1e-15)


def test_frames_in_world_starts_at_body_origin_and_ends_at_grasper(any_robot) -> None:
    rng = np.random.default_rng(9)
    q = np.concatenate([[1.0, 2.0, 3.0], [0.1, 0.2, 0.3], rng.uniform(-1, 1, any_robot.n_joints)])
    pts = any_robot.frames_in_world(q)
    assert pts.shape == (any_robot.n_joints + 2, 3)
    np.testing.assert_allclose(pts[0], [1.0, 2.0, 3.0], rtol=0, atol=0)
    # Then F_0..F_n: F_0 = X_0 is the identity for a DH arm (frame 0 is the mount), the first
    # joint's frame for a URDF arm.
    world_0 = any_robot.vehicle_transform(q) @ any_robot.mount @ any_robot.chain.fixed[0]
    np.testing.assert_allclose(pts[1], world_0[:3, 3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(pts[-1], any_robot.grasper_position(q), rtol=0, atol=1e-14)


# -- Jacobians against finite differences along body-frame motions ------------------------


def _fd_errors(robot: Robot, q: np.ndarray, body_motion) -> dict[str, float]:
    """Max |central difference - Jacobian column| over every zeta direction, per Jacobian."""
    J_pos = robot.grasper_position_jacobian(q)
    J_ang = robot.grasper_angular_jacobian(q)
    J_eul = robot.euler_rate_jacobian(q)
    J_jnt = robot.joint_rate_jacobian()
    J_veh = robot.vehicle_position_jacobian(q)
    err = dict.fromkeys(("position", "angular", "euler", "joints", "vehicle"), 0.0)
    for k in range(robot.dof):
        zeta = np.zeros(robot.dof)
        zeta[k] = 1.0
        qp, qm = body_motion(q, zeta, H), body_motion(q, zeta, -H)
        Tp, Tm = robot.grasper_pose(qp), robot.grasper_pose(qm)
        fd = {
            "position": (Tp[:3, 3] - Tm[:3, 3]) / (2 * H),
            "angular": so3_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * H),
            "euler": wrap_angle(qp[3:6] - qm[3:6]) / (2 * H),
            "joints": (qp[6:] - qm[6:]) / (2 * H),
            "vehicle": (qp[:3] - qm[:3]) / (2 * H),
        }
        cols = {
            "position": J_pos,
            "angular": J_ang,
            "euler": J_eul,
            "joints": J_jnt,
            "vehicle": J_veh,
        }
        for key, J in cols.items():
            err[key] = max(err[key], float(np.abs(fd[key] - J[:, k]).max()))
    return err


@pytest.mark.parametrize(
    "robot_name", ["robcutt2", "arm6", "arm6_tool", "skew_arm", "bluerov2_alpha5"]
)
def test_every_jacobian_matches_central_differences_along_body_frame_motions(
    request, robot_name, random_q, body_motion
) -> None:
    robot = request.getfixturevalue(robot_name)
    rng = np.random.default_rng(20260101 + robot.dof)
    worst = dict.fromkeys(("position", "angular", "euler", "joints", "vehicle"), 0.0)
    for q in random_q(robot, rng, N_CONFIGS):
        for key, e in _fd_errors(robot, q, body_motion).items():
            worst[key] = max(worst[key], e)
    assert all(e < FD_TOL for e in worst.values()), worst


@pytest.mark.parametrize("robot_name", ["robcutt2", "arm6", "skew_arm"])
def test_jacobian_shapes_have_dof_columns_in_zeta_order(request, robot_name) -> None:
    robot = request.getfixturevalue(robot_name)
    q = np.zeros(robot.dof)
    n = robot.n_joints
    assert robot.grasper_position_jacobian(q).shape == (3, 6 + n)
    assert robot.grasper_angular_jacobian(q).shape == (3, 6 + n)
    assert robot.euler_rate_jacobian(q).shape == (3, 6 + n)
    assert robot.vehicle_position_jacobian(q).shape == (3, 6 + n)
    np.testing.assert_array_equal(
        robot.joint_rate_jacobian(), np.hstack([np.zeros((n, 6)), np.eye(n)])
    )
    # Level vehicle: body velocity equals world velocity, body rates equal Euler rates.
    np.testing.assert_array_equal(robot.vehicle_position_jacobian(q)[:, :3], np.eye(3))
    np.testing.assert_array_equal(robot.euler_rate_jacobian(q)[:, 3:6], np.eye(3))


@pytest.mark.parametrize("robot_name", ["robcutt2", "arm6", "arm6_tool", "skew_arm"])
def test_arm_jacobian_matches_central_differences_of_arm_transform(request, robot_name) -> None:
    robot = request.getfixturevalue(robot_name)
    rng = np.random.default_rng(77)
    worst = 0.0
    for _ in range(N_CONFIGS):
        joints = rng.uniform(-PI, PI, robot.n_joints)
        J = robot.arm_jacobian(joints)
        assert J.shape == (6, robot.n_joints)
        for k in range(robot.n_joints):
            step = np.zeros(robot.n_joints)
            step[k] = H
            Tp, Tm = robot.arm_transform(joints + step), robot.arm_transform(joints - step)
            lin = (Tp[:3, 3] - Tm[:3, 3]) / (2 * H)
            ang = so3_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * H)
            worst = max(worst, np.abs(lin - J[:3, k]).max(), np.abs(ang - J[3:, k]).max())
    assert worst < 1e-8


def test_grasper_jacobians_returns_the_position_and_angular_jacobians(arm6) -> None:
    q = np.linspace(-1.0, 1.0, arm6.dof)
    J_lin, J_ang = arm6.grasper_jacobians(q)
    np.testing.assert_array_equal(J_lin, arm6.grasper_position_jacobian(q))
    np.testing.assert_array_equal(J_ang, arm6.grasper_angular_jacobian(q))


def test_euler_rate_jacobian_raises_singularity_error_at_pitch_90(any_robot) -> None:
    q = np.zeros(any_robot.dof)
    q[4] = PI / 2
    with pytest.raises(SingularityError):
        any_robot.euler_rate_jacobian(q)


# -- robcutt2's degeneracy (CONVENTIONS erratum 3) --------------------------------------------


def test_robcutt2_elbow_and_wrist_columns_of_grasper_position_jacobian_are_zero(
    robcutt2, random_q
) -> None:
    rng = np.random.default_rng(31)
    for q in random_q(robcutt2, rng, N_CONFIGS):
        J = robcutt2.grasper_position_jacobian(q)
        assert np.abs(J[:, 8:10]).max() < 1e-15
        # ...but they do turn the grasper.
        assert np.linalg.norm(robcutt2.grasper_angular_jacobian(q)[:, 8]) == pytest.approx(1.0)


def test_robcutt2_grasper_centre_does_not_move_with_theta_3_and_theta_4(robcutt2, random_q) -> None:
    rng = np.random.default_rng(32)
    for q in random_q(robcutt2, rng, 20):
        moved = q.copy()
        moved[8:10] += rng.uniform(-PI, PI, 2)
        np.testing.assert_allclose(
            robcutt2.grasper_position(moved), robcutt2.grasper_position(q), rtol=0, atol=1e-14
        )


def test_robcutt2_arm_part_of_grasper_position_jacobian_has_rank_2(robcutt2, random_q) -> None:
    rng = np.random.default_rng(33)
    for q in random_q(robcutt2, rng, N_CONFIGS):
        s = np.linalg.svd(robcutt2.grasper_position_jacobian(q)[:, 6:], compute_uv=False)
        assert s[1] > 1e-3 and s[2] < 1e-14, s
        assert np.linalg.matrix_rank(robcutt2.grasper_position_jacobian(q)[:, 6:]) == 2


def test_arm6_arm_part_of_grasper_position_jacobian_has_full_rank_3(arm6, random_q) -> None:
    rng = np.random.default_rng(34)
    ranks = [
        np.linalg.matrix_rank(arm6.grasper_position_jacobian(q)[:, 6:])
        for q in random_q(arm6, rng, 50)
    ]
    assert ranks == [3] * 50


# -- argument checks and stored arrays ----------------------------------------------------------


@pytest.mark.parametrize(
    "method",
    [
        "grasper_pose",
        "grasper_position",
        "vehicle_transform",
        "frames_in_world",
        "grasper_position_jacobian",
        "grasper_angular_jacobian",
        "euler_rate_jacobian",
        "vehicle_position_jacobian",
    ],
)
@pytest.mark.parametrize(
    "make_bad, pattern",
    [
        (lambda dof: np.zeros(dof - 1), r"q: expected shape \({dof},\), got \({short},\)"),
        (lambda dof: np.zeros(dof + 2), r"q: expected shape \({dof},\), got \({long},\)"),
        (lambda dof: np.zeros((1, dof)), r"q: expected shape \({dof},\), got \(1, {dof}\)"),
        (lambda dof: np.zeros((dof, 1)), r"q: expected shape \({dof},\), got \({dof}, 1\)"),
        (lambda dof: np.full(dof, np.nan), r"q: contains NaN or inf"),
        (lambda dof: np.r_[np.zeros(dof - 1), np.inf], r"q: contains NaN or inf"),
        (lambda dof: ["a"] * dof, r"q: expected a numeric vector"),
    ],
)
def test_bad_configuration_raises_input_error_naming_q_and_shapes(
    robcutt2, method, make_bad, pattern
) -> None:
    dof = robcutt2.dof
    with pytest.raises(InputError, match=pattern.format(dof=dof, short=dof - 1, long=dof + 2)):
        getattr(robcutt2, method)(make_bad(dof))


@pytest.mark.parametrize("method", ["arm_frames", "arm_transform", "arm_jacobian"])
def test_bad_joints_raise_input_error_naming_joints_and_shapes(arm6, method) -> None:
    with pytest.raises(InputError, match=r"joints: expected shape \(6,\), got \(4,\)"):
        getattr(arm6, method)(np.zeros(4))
    with pytest.raises(InputError, match=r"joints: expected shape \(6,\), got \(2, 3\)"):
        getattr(arm6, method)(np.zeros((2, 3)))
    with pytest.raises(InputError, match=r"joints: contains NaN or inf"):
        getattr(arm6, method)(np.r_[np.zeros(5), np.nan])


def test_stored_arrays_are_read_only(any_robot) -> None:
    names = ["mount", "tool", "joint_limits", "joint_velocity_limits", "vehicle_velocity_limits"]
    names += ["vehicle_size"] + (["dh"] if any_robot.dh is not None else [])
    for name in names:
        arr = getattr(any_robot, name)
        assert not arr.flags.writeable, name
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0


def test_robot_copies_the_arrays_it_is_given() -> None:
    dh = np.array([[0.0, 0.1, 0.2, 0.3]])
    mount = np.eye(4)
    robot = Robot(name="one", dh=dh, mount=mount)
    dh[0, 1] = 5.0
    mount[0, 3] = 5.0
    assert robot.dh[0, 1] == 0.1
    assert robot.mount[0, 3] == 0.0


def test_robot_defaults_are_unlimited_and_named_theta_i() -> None:
    robot = Robot(name="two", dh=np.zeros((2, 4)))
    assert robot.n_joints == 2 and robot.dof == 8
    assert robot.joint_names == ("theta_1", "theta_2")
    assert np.all(np.isinf(robot.velocity_limits)) and robot.velocity_limits.shape == (8,)
    np.testing.assert_array_equal(robot.joint_limits, [[-np.inf, np.inf]] * 2)
    np.testing.assert_array_equal(robot.mount, np.eye(4))


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"dh": np.zeros((2, 3))}, r"dh: expected shape \(n, 4\), got \(2, 3\)"),
        ({"dh": np.zeros(4)}, r"dh: expected shape \(n, 4\), got \(4,\)"),
        ({"dh": np.zeros((0, 4))}, r"dh: expected at least one link row"),
        ({"dh": [[0.0, np.nan, 0.0, 0.0]]}, r"dh: contains NaN or inf"),
        ({"mount": np.eye(3)}, r"mount: expected shape \(4, 4\), got \(3, 3\)"),
        ({"mount": np.diag([1.0, 1.0, -1.0, 1.0])}, r"mount: rotation part is not a proper"),
        ({"mount": 2 * np.eye(4)}, r"mount: rotation part is not a proper"),
        (
            {"joint_limits": [[-1.0, 1.0]] * 3},
            r"joint_limits: expected shape \(2, 2\), got \(3, 2\)",
        ),
        ({"joint_limits": [[1.0, -1.0]] * 2}, r"joint_limits\[0\]: a lower limit exceeds"),
        (
            {"joint_limits": [[-1.0, 1.0], [-1.0, np.nan]]},
            r"joint_limits\[1\]\[1\]: the upper limit of joint 2 \(theta_2\) is NaN",
        ),
        ({"joint_limits": [[np.inf, np.inf]] * 2}, r"joint_limits\[0\]: .* empty range"),
        ({"joint_limits": [[1.0, 2.0]] * 2, "dh": np.zeros((2, 3))}, r"dh: expected shape"),
        ({"chain": "not a chain"}, r"exactly one of dh"),
        ({"dh": None}, r"exactly one of dh"),
        ({"dh": None, "chain": "x"}, r"chain: expected a uvms.model.chain.Chain"),
        ({"tool": np.diag([1.0, 1.0, -1.0, 1.0])}, r"tool: rotation part is not a proper"),
        ({"tool": np.eye(3)}, r"tool: expected shape \(4, 4\), got \(3, 3\)"),
        ({"vehicle_size": [0.5, 0.0, 0.2]}, r"vehicle_size: expected 3 positive lengths"),
        ({"vehicle_size": [0.5, 0.2]}, r"vehicle_size: expected shape \(3,\)"),
        ({"joint_velocity_limits": [1.0, 0.0]}, r"joint_velocity_limits: expected 2 positive"),
        ({"joint_velocity_limits": [1.0]}, r"joint_velocity_limits: expected 2 positive"),
        ({"vehicle_velocity_limits": [1.0] * 5}, r"vehicle_velocity_limits: expected 6 positive"),
        ({"joint_names": ("a",)}, r"joint_names: expected 2 names, got 1"),
    ],
)
def test_robot_rejects_bad_construction_arguments_with_input_error(kwargs, pattern) -> None:
    args = {"name": "bad", "dh": np.zeros((2, 4))} | kwargs
    with pytest.raises(InputError, match=pattern):
        Robot(**args)


# -- the general chain, the tool, limits -------------------------------------------------------


def test_dh_robot_chain_is_chain_from_dh_and_the_tool_is_folded_into_its_last_frame(
    arm6, arm6_tool
) -> None:
    plain = chain_from_dh(arm6.dh)
    np.testing.assert_array_equal(arm6.chain.fixed, plain.fixed)
    np.testing.assert_array_equal(arm6_tool.chain.fixed[:-1], plain.fixed[:-1])
    np.testing.assert_allclose(
        arm6_tool.chain.fixed[-1], plain.fixed[-1] @ arm6_tool.tool, rtol=0, atol=1e-16
    )
    np.testing.assert_array_equal(arm6_tool.dh, arm6.dh)
    rng = np.random.default_rng(21)
    for _ in range(20):
        q = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 3), rng.uniform(-PI, PI, 6)])
        T_wb = arm6.vehicle_transform(q)
        expected = T_wb @ arm6.mount @ arm_frames(arm6.dh, q[6:])[-1] @ arm6_tool.tool
        np.testing.assert_allclose(arm6_tool.grasper_pose(q), expected, rtol=0, atol=1e-14)


def test_robot_built_from_a_chain_has_no_dh_table_and_uses_the_chain(skew_arm) -> None:
    robot = Robot(name="c", chain=skew_arm.chain, mount=skew_arm.mount)
    assert robot.dh is None and robot.n_joints == 5 and robot.dof == 11
    joints = np.linspace(-1.0, 1.2, 5)
    np.testing.assert_array_equal(robot.arm_frames(joints), chain_frames(skew_arm.chain, joints))
    np.testing.assert_array_equal(
        robot.state(np.r_[np.zeros(6), joints]).arm_frames[-1], robot.arm_transform(joints)
    )


def test_state_arm_frames_are_the_chain_frames_and_jacobians_use_chain_jacobian(skew_arm) -> None:
    q = np.r_[[0.5, -1.0, 2.0, 0.1, -0.2, 0.3], np.linspace(-1.0, 1.0, 5)]
    state = skew_arm.state(q)
    np.testing.assert_array_equal(state.arm_frames, chain_frames(skew_arm.chain, q[6:]))
    J_arm = chain_jacobian(skew_arm.chain, state.arm_frames)
    R_w0 = state.R_world_body @ skew_arm.mount[:3, :3]
    np.testing.assert_allclose(state.grasper_jacobians[0][:, 6:], R_w0 @ J_arm[:3], atol=1e-15)
    np.testing.assert_allclose(state.grasper_jacobians[1][:, 6:], R_w0 @ J_arm[3:], atol=1e-15)


def test_infinite_joint_limits_mark_continuous_joints() -> None:
    robot = Robot(
        name="inf",
        dh=np.zeros((3, 4)),
        joint_limits=[[-1.0, 1.0], [-np.inf, np.inf], [-np.inf, 0.5]],
        joint_velocity_limits=[1.0, np.inf, 2.0],
    )
    assert robot.continuous_joints == (False, True, False)
    np.testing.assert_array_equal(robot.joint_limits[1], [-np.inf, np.inf])
    assert np.isinf(robot.velocity_limits[7])


def test_vehicle_size_defaults_to_robcutt_like_box_and_is_stored() -> None:
    np.testing.assert_array_equal(
        Robot(name="a", dh=np.zeros((1, 4))).vehicle_size, [0.8, 0.5, 0.3]
    )
    robot = Robot(name="b", dh=np.zeros((1, 4)), vehicle_size=[0.457, 0.575, 0.254])
    np.testing.assert_array_equal(robot.vehicle_size, [0.457, 0.575, 0.254])


@pytest.mark.tried("summaries")
@pytest.mark.parametrize("big", [1e308, -1e10])
def test_a_finite_but_huge_configuration_is_an_input_error_not_an_inf_result(big: float) -> None:
    from uvms import load_robot

    robot = load_robot("robcutt2")
    q = np.zeros(robot.dof)
    q[7] = big
    with pytest.raises(InputError, match=r"^q: q\[7\] = .* is beyond \+-1e\+09"):
        robot.check_q(q)


@pytest.mark.tried("summaries")
def test_a_complex_configuration_is_refused_not_truncated() -> None:
    from uvms import load_robot

    robot = load_robot("robcutt2")
    with pytest.raises(InputError, match="complex"):
        robot.grasper_position(np.zeros(robot.dof) + 0.1j)
