"""The dynamic model inside the reference loop (``[simulation] model = "dynamic"``).

Under the kinematic model the loop applies zeta exactly (:mod:`uvms.simulation.integrate`).
Under the dynamic model zeta is the *command* of the robot's closed-loop dynamics
(:class:`uvms.dynamics.DynamicsModel`: the low-level velocity controller, the thrusters, the
servos, the Fossen vehicle and the arm's weight and buoyancy), held over the control step and
integrated by ``n_inner`` RK4 steps of ``dt / n_inner``. The configuration q the next step
reads is the dynamic state's pose and joint angles (Euler angles read out of its quaternion).
The ocean current enters the dynamics through the relative velocity (a hydrodynamic effect),
not as the kinematic model's drift.

Each log row gets (:class:`uvms.simulation.layout.LogLayout`): the actual zeta of the state
at the row's time, each thruster's thrust there under the row's command (the allocation the
first RK4 stage of the coming step makes), and ``|zeta_cmd - zeta_actual|``.

:class:`DynamicPlant` is the reference of :mod:`uvms.backends.numba.dynloop`.
"""

from __future__ import annotations

import numpy as np

from uvms._validation import FloatArray
from uvms.dynamics.integrate import DynamicsModel
from uvms.dynamics.state import NU, POSITION, QUATERNION, rotation_of_quaternion
from uvms.errors import InputError
from uvms.simulation.layout import LogLayout
from uvms.simulation.mission import Mission
from uvms.simulation.observer import check_dynamic_observer

__all__ = ["DynamicPlant", "dynamics_model"]


def dynamics_model(mission: Mission) -> DynamicsModel:
    """The closed-loop dynamic model of a dynamic mission's robot (its arm and mount).

    Raises:
        InputError: If the mission is kinematic.
    """
    robot = mission.robot
    if mission.model != "dynamic" or robot.dynamics is None or mission.velocity_gains is None:
        raise InputError(f"mission {mission.name!r}: not a dynamic mission (simulation.model)")
    return DynamicsModel(robot.dynamics, mission.velocity_gains, chain=robot.arm, mount=robot.mount)


class DynamicPlant:
    """The dynamic state of a run and its step (module docstring).

    Args:
        mission: A dynamic mission.
    """

    def __init__(self, mission: Mission) -> None:
        self.model = dynamics_model(mission)
        self.state = self.model.initial_state(mission.q0)
        self.dt = mission.dt
        self.n_inner = mission.n_inner
        self._wrench = np.zeros(6)
        #: The wrench the thrusters apply at ``state`` (None before the first step), N, N m.
        self.tau: FloatArray | None = None
        self._nu_previous = np.zeros(6)
        if mission.observer_time_constant is not None:
            check_dynamic_observer(self.model.controller_vehicle)

    def drift_sample(self) -> FloatArray | None:
        """The raw current the dynamic observer takes at this state (world frame, m/s):
        ``R (nu1 - nu_r)`` (:mod:`uvms.simulation.observer`); None before the first step."""
        if self.tau is None:
            return None
        x = self.state
        nu_r = self.model.water_velocity(x, self.tau, self._nu_previous, self.dt)
        R = rotation_of_quaternion(x[QUATERNION : QUATERNION + 4])
        return np.asarray(R @ (x[NU : NU + 3] - nu_r), dtype=np.float64)

    def write_row(
        self,
        row: FloatArray,
        layout: LogLayout,
        zeta: FloatArray,
        current: FloatArray,
        current_estimate: FloatArray | None = None,
    ) -> None:
        """Write the dynamic columns of ``row``: actual zeta, thrusts, tracking error.

        Args:
            row: The log row (its dynamic columns are written).
            layout: The log layout (a dynamic one).
            zeta: (6+n,) the row's command, m/s and rad/s.
            current: (3,) the world current at the row's time, m/s.
            current_estimate: (3,) the observer's estimate fed to the low-level controller
                (None: no observer), m/s.
        """
        actual, thrust, err = layout.actual, layout.thrust, layout.tracking_error
        if actual is None or thrust is None or err is None:
            raise InputError("layout: not a dynamic log layout")
        _, info = self.model.derivative(self.state, zeta, current, self._wrench, current_estimate)
        zeta_actual = self.model.layout.zeta(self.state)
        row[actual] = zeta_actual
        row[thrust] = info.thrust
        diff = zeta - zeta_actual
        row[err] = float(np.sqrt(diff @ diff))

    def advance(
        self, zeta: FloatArray, current: FloatArray, current_estimate: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """One control step under the command ``zeta`` and the world ``current`` (m/s), with
        the observer's ``current_estimate`` (m/s, None: no observer) in the low-level
        controller.

        Returns:
            The new ``(p_world, R_world_body, joints)`` (m, rotation, rad).
        """
        self._nu_previous = self.state[NU : NU + 6].copy()
        self.state, diagnostics = self.model.advance(
            self.state, zeta, current, self.dt, self.n_inner, self._wrench, current_estimate
        )
        self.tau = diagnostics.tau
        n = self.model.n_joints
        joints = self.model.layout.joints
        x = self.state
        return (
            x[POSITION : POSITION + 3].copy(),
            rotation_of_quaternion(x[QUATERNION : QUATERNION + 4]),
            x[joints : joints + n].copy(),
        )
