"""Comparison baselines: one differential-IK step of mink and of pink on a 10-DOF UVMS-like robot.

Both problems mirror the paper's mission as far as a QP-based IK allows: a floating base
(free joint / free flyer, 6 DOF) carrying a 4-joint arm with RobCutt II's Table I geometry
(waist about the mount's z, shoulder, elbow and wrist about parallel axes; links 67 mm,
189.95 mm, a 415 mm grasper offset; mount 0.35 m ahead and 0.10 m below the centre), and three
weighted tasks: grasper position, base orientation, posture. Each is solved by the daqp QP
solver. These packages are benchmark-only (the ``bench`` extra), never library dependencies.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable
from typing import Any

import numpy as np

#: The MJCF model of the mink baseline (SI units; the hinge chain follows Table I roughly).
UVMS_MJCF = """
<mujoco model="uvms">
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="vehicle" pos="0 0 0">
      <freejoint name="base"/>
      <geom type="box" size="0.4 0.15 0.1" mass="20"/>
      <body name="link1" pos="0.35 0 0.10">
        <joint name="waist" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0 0.067 0" size="0.02" mass="0.5"/>
        <body name="link2" pos="0 0.067 0">
          <joint name="shoulder" type="hinge" axis="1 0 0"/>
          <geom type="capsule" fromto="0 0 0 0 0.18995 0" size="0.02" mass="0.5"/>
          <body name="link3" pos="0 0.18995 0">
            <joint name="elbow" type="hinge" axis="1 0 0"/>
            <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.3"/>
            <body name="link4" pos="0 0 0">
              <joint name="wrist" type="hinge" axis="1 0 0"/>
              <geom type="capsule" fromto="0.2 0 0 0.415 0 0" size="0.02" mass="0.2"/>
              <site name="grasper" pos="0.415 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

#: A generic configuration for the timing: base pose and joint angles (rad).
ARM_JOINTS = np.radians([10.0, 30.0, -40.0, 5.0])


def limited_mjcf(joint_limits: np.ndarray) -> str:
    """:data:`UVMS_MJCF` with each hinge limited to its row of ``joint_limits`` (4, 2), rad
    (written in degrees, MJCF's default angle unit)."""
    text = UVMS_MJCF
    for name, (lo, hi) in zip(("waist", "shoulder", "elbow", "wrist"), joint_limits, strict=True):
        text = text.replace(
            f'<joint name="{name}" type="hinge"',
            f'<joint name="{name}" type="hinge" limited="true" '
            f'range="{float(np.degrees(lo))!r} {float(np.degrees(hi))!r}"',  # MJCF: degrees
        )
    return text


def mink_step(
    joint_limits: np.ndarray | None = None, joint_rate_limits: np.ndarray | None = None
) -> tuple[Callable[[], Any], Callable[[], Any], str]:
    """Build the mink problem.

    Args:
        joint_limits: (4, 2) hinge ranges, rad: adds ``mink.ConfigurationLimit`` (the joint
            positions stay in range after the step).
        joint_rate_limits: (4,) hinge rate limits, rad/s: adds ``mink.VelocityLimit`` (mink
            has no velocity limit for the free joint: the vehicle's rates are free).

    Returns:
        ``(solve, update_and_solve, note)``: one ``mink.solve_ik`` call (kinematics already
        up to date), and ``Configuration.update(q)`` (forward kinematics) followed by it.
    """
    import mink
    import mujoco

    xml = UVMS_MJCF if joint_limits is None else limited_mjcf(np.asarray(joint_limits))
    model = mujoco.MjModel.from_xml_string(xml)
    configuration = mink.Configuration(model)
    q = np.zeros(model.nq)
    q[:3] = [0.1, 0.2, 0.3]
    q[3] = 1.0  # unit quaternion [w x y z]
    q[7:] = ARM_JOINTS
    configuration.update(q)
    ee = mink.FrameTask("grasper", "site", position_cost=1.0, orientation_cost=0.0)
    base = mink.FrameTask("vehicle", "body", position_cost=0.0, orientation_cost=1.0)
    posture = mink.PostureTask(model, cost=1e-2)
    ee.set_target(mink.SE3.from_translation(np.array([3.0, 2.0, 1.0])))
    base.set_target(mink.SE3.from_rotation(mink.SO3.from_rpy_radians(0.0, 0.0, 0.588)))
    posture.set_target(np.concatenate([q[:7], np.radians([0.0, 45.0, -60.0, 0.0])]))
    tasks = [ee, base, posture]
    dt = 0.01
    limits: list[Any] = []
    if joint_limits is not None:
        limits.append(mink.ConfigurationLimit(model))
    if joint_rate_limits is not None:
        names = ("waist", "shoulder", "elbow", "wrist")
        limits.append(
            mink.VelocityLimit(model, dict(zip(names, map(float, joint_rate_limits), strict=True)))
        )
    lim = limits or None

    def solve() -> Any:
        return mink.solve_ik(configuration, tasks, dt, solver="daqp", damping=1e-3, limits=lim)

    def update_and_solve() -> Any:
        configuration.update(q)
        return mink.solve_ik(configuration, tasks, dt, solver="daqp", damping=1e-3, limits=lim)

    return (
        solve,
        update_and_solve,
        f"mink {importlib.metadata.version('mink')}, mujoco {mujoco.__version__}",
    )


def pink_step() -> tuple[Callable[[], Any], Callable[[], Any], str]:
    """Build the pink problem (a pinocchio model made in code: free flyer + 4 revolute joints).

    Returns:
        ``(solve, update_and_solve, note)`` as :func:`mink_step`.
    """
    import pink
    import pinocchio as pin
    from pink.tasks import FrameTask, PostureTask

    model = pin.Model()
    inertia = pin.Inertia.FromBox(20.0, 0.8, 0.3, 0.2)
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(base, inertia, pin.SE3.Identity())
    model.addFrame(pin.Frame("vehicle", base, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    small = pin.Inertia.FromBox(0.5, 0.05, 0.2, 0.05)
    placements = [
        (pin.JointModelRZ(), np.array([0.35, 0.0, 0.10])),
        (pin.JointModelRX(), np.array([0.0, 0.067, 0.0])),
        (pin.JointModelRX(), np.array([0.0, 0.18995, 0.0])),
        (pin.JointModelRX(), np.array([0.0, 0.0, 0.0])),
    ]
    parent = base
    for i, (joint, pos) in enumerate(placements):
        placement = pin.SE3(np.eye(3), pos)
        parent = model.addJoint(parent, joint, placement, f"joint{i + 1}")
        model.appendBodyToJoint(parent, small, pin.SE3.Identity())
    model.addFrame(
        pin.Frame(
            "grasper",
            parent,
            0,
            pin.SE3(np.eye(3), np.array([0.415, 0.0, 0.0])),
            pin.FrameType.OP_FRAME,
        )
    )
    data = model.createData()
    q = pin.neutral(model)
    q[:3] = [0.1, 0.2, 0.3]
    q[7:] = ARM_JOINTS
    configuration = pink.Configuration(model, data, q)
    ee = FrameTask("grasper", position_cost=1.0, orientation_cost=0.0)
    base_task = FrameTask("vehicle", position_cost=0.0, orientation_cost=1.0)
    posture = PostureTask(cost=1e-2)
    ee.set_target(pin.SE3(np.eye(3), np.array([3.0, 2.0, 1.0])))
    base_task.set_target(pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.588), np.zeros(3)))
    target_q = q.copy()
    target_q[7:] = np.radians([0.0, 45.0, -60.0, 0.0])
    posture.set_target(target_q)
    tasks = [ee, base_task, posture]
    dt = 0.01

    def solve() -> Any:
        return pink.solve_ik(configuration, tasks, dt, solver="daqp", damping=1e-3)

    def update_and_solve() -> Any:
        configuration.update(q)
        return pink.solve_ik(configuration, tasks, dt, solver="daqp", damping=1e-3)

    return solve, update_and_solve, f"pink {pink.__version__}"
