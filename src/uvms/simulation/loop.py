"""The closed loop, NumPy reference: one control step after another, written as rows.

:class:`ReferenceRunner` is the ``"numpy"`` backend of :func:`uvms.simulation.simulate`; the
compiled backend implements the same runner protocol (:class:`Runner`) step for step. Each step
``k`` (``t = k dt``, ``k = 0..steps``):

1. read ``q`` from the integrated state (Euler angles out of ``R``); with sensor noise
   (``[disturbances] noise_q``) the controller sees ``q`` plus Gaussian noise, the log the
   true ``q``;
2. assign every task whose activation condition now holds (latching), remembering its value
   ``sigma_0`` and the time, the start of its reference profile;
3. build the stack of active tasks with ``v_i = k1 sigma_dot_d + k2 (sigma_d - sigma)``
   (``+ ki I_i`` with integral action, :mod:`uvms.simulation.observer`) and solve it
   with the mission's priority method (a task whose target is a moving object has
   ``sigma_d = sigma_0 + s (p_obj(t) - sigma_0)`` and its exact rate
   ``s_dot (p_obj - sigma_0) + s v_obj``);
4. scale zeta uniformly into the velocity limits and clip joint rates at the position limits
   (the command before both is logged too); a stuck joint's rate is set to zero; with a
   current observer, add its feed-forward ``-R^T c_hat`` to the vehicle's linear velocity
   (under the dynamic model the estimate goes to the low-level controller instead);
   then advance each task's error integral (frozen while inactive or saturated);
5. log, then integrate one step on SE(3) x R^n (exact exponential map), plus the drift of the
   ocean current if any; under the dynamic model (``[simulation] model = "dynamic"``) zeta
   is instead the command of the robot's dynamics, one control step of them
   (:mod:`uvms.simulation.dynamic`), the current acting hydrodynamically.

A representation singularity met on the way (pitch at +-90 deg) or a diverging run ends the run
early: the log stops there and the summary says why. A run has diverged at the first step
whose configuration q is not finite or beyond :data:`DIVERGENCE_BOUND` (:func:`state_divergence`;
the log ends at the step before), or whose velocity, command or grasper position is not finite
(:func:`divergence`; that row is the log's last); the reason reads
``"diverged at t = ... s: ..."``. Floating-point warnings of
the diverging arithmetic are not printed: the reason says what happened.
"""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np

from uvms._config import MAX_POSITION_M
from uvms._validation import FloatArray
from uvms.control.activation import margin
from uvms.control.controller import Controller
from uvms.control.saturation import saturate_levels
from uvms.errors import SingularityError
from uvms.model.rotations import euler_from_rotation, rotation_from_euler
from uvms.model.state import State
from uvms.simulation.dynamic import DynamicPlant
from uvms.simulation.integrate import clamp_joint_rates, drift, saturate, se3_step
from uvms.simulation.layout import LogLayout
from uvms.simulation.mission import Mission
from uvms.simulation.observer import CurrentObserver, integrate_error
from uvms.simulation.summary import RunInfo

__all__ = [
    "DIVERGENCE_BOUND",
    "ReferenceRunner",
    "Runner",
    "divergence",
    "layout_of",
    "state_divergence",
]

#: A configuration component (m or rad) beyond this ends the run as diverged: the bound on
#: positions a mission file may give (``uvms._config.MAX_POSITION_M``).
DIVERGENCE_BOUND = MAX_POSITION_M


def layout_of(mission: Mission) -> LogLayout:
    """The log layout of a mission's run."""
    dyn = mission.robot.dynamics
    return LogLayout.of(
        mission.robot,
        [s.task for s in mission.tasks],
        mission.object_velocity is not None,
        len(dyn.thrusters) if mission.model == "dynamic" and dyn is not None else 0,
        mission.observer_time_constant is not None,
    )


def state_divergence(q: FloatArray, t: float) -> str | None:
    """Why the run has diverged at the start of the step at ``t``, or ``None`` if it has not.

    Args:
        q: (dof,) configuration the step starts from, m and rad.
        t: The step's time, s.

    Returns:
        ``"diverged at t = <t> s: ..."`` if a component of ``q`` is not finite or
        ``|q_i| > DIVERGENCE_BOUND``; ``None`` otherwise.
    """
    if np.all(np.isfinite(q)) and np.all(np.abs(q) <= DIVERGENCE_BOUND):
        return None
    return (
        f"diverged at t = {t:.4g} s: the configuration q is not finite or beyond "
        f"+-{DIVERGENCE_BOUND:g} (m, rad)"
    )


def divergence(row: FloatArray, layout: LogLayout, t: float) -> str | None:
    """Why the run has diverged at this log row, or ``None`` if it has not.

    Args:
        row: One log row (layout.width,).
        layout: The log's layout.
        t: The row's time, s.

    Returns:
        ``"diverged at t = <t> s: non-finite <what>"`` for a non-finite velocity zeta, command
        or grasper position; ``None`` otherwise.
    """
    for name, cols in (
        ("velocity zeta", layout.zeta),
        ("command", layout.command),
        ("grasper position", layout.grasper),
    ):
        if not np.all(np.isfinite(row[cols])):
            return f"diverged at t = {t:.4g} s: non-finite {name}"
    return None


class Runner(Protocol):
    """A backend's run of one mission, advanced a chunk of rows at a time."""

    layout: LogLayout
    info: RunInfo

    @property
    def done(self) -> bool:
        """Whether every row has been written (or the run stopped early)."""
        ...

    def advance(self, out: FloatArray) -> int:
        """Write the next rows into ``out`` (rows, width), at most ``len(out)``; return how many.

        Raises:
            SingularityError: If the initial configuration is already singular.
        """
        ...


class ReferenceRunner:
    """The NumPy reference loop of a mission (module docstring).

    Args:
        mission: The mission.
    """

    backend = "numpy"

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.layout = layout_of(mission)
        robot = mission.robot
        self._controller = Controller(
            robot,
            [s.task for s in mission.tasks],
            mission.method,
            mission.damping,
            mission.weights,
            backend="numpy",
        )
        self._steps = mission.steps
        dist = mission.disturbances
        self._noisy = dist is not None and dist.has_noise
        self._rng = np.random.default_rng(dist.seed) if dist is not None else None
        self._sigma_q = dist.noise_sigma(robot.n_joints) if dist is not None else None
        self._p = mission.q0[:3].copy()
        self._R = rotation_from_euler(mission.q0[3:6])
        self._joints = mission.q0[6:].copy()
        self._active = [False] * len(mission.tasks)
        self._start: list[FloatArray | None] = [None] * len(mission.tasks)
        #: Per task, the integral of its error (None: no integral action).
        self._integral: list[FloatArray | None] = [
            np.zeros(s.task.dim) if s.task.ki != 0.0 else None for s in mission.tasks
        ]
        tau = mission.observer_time_constant
        self._observer = (
            None
            if tau is None
            else CurrentObserver(mission.dt, tau, np.asarray(mission.velocity_limits)[:3])
        )
        self._k = 0
        self._stopped = False
        self.info = RunInfo(backend=self.backend, activated_at=[None] * len(mission.tasks))
        self.info.wall = 0.0
        self._plant = DynamicPlant(mission) if mission.model == "dynamic" else None

    @property
    def done(self) -> bool:
        return self._stopped or self._k > self._steps

    def advance(self, out: FloatArray) -> int:
        wall = time.perf_counter()
        written = 0
        # a diverging run overflows on the way; divergence() reports it, numpy need not
        with np.errstate(over="ignore", invalid="ignore"):
            while written < out.shape[0] and not self.done:
                if self._step(out[written]):
                    written += 1
        self.info.rows += written
        self.info.wall += time.perf_counter() - wall
        return written

    def _step(self, row: FloatArray) -> bool:
        """One step into ``row``; False if the run stopped before writing it."""
        m = self.mission
        robot = m.robot
        lay = self.layout
        dist = m.disturbances
        k = self._k
        t = k * m.dt
        specs = m.tasks
        q = np.concatenate([self._p, euler_from_rotation(self._R), self._joints])
        diverged = state_divergence(q, t)
        if diverged is not None:
            self._stop(t, diverged)
            return False
        obj_v = m.object_velocity
        obj = m.object_position if obj_v is None else m.object_position + obj_v * t
        true_state = State(robot, q, obj)
        state = true_state
        if self._noisy and self._rng is not None and self._sigma_q is not None:
            state = State(robot, q + self._rng.standard_normal(q.shape[0]) * self._sigma_q, obj)
        distance = float(np.linalg.norm(state.grasper_in_world - obj))
        refs = {}
        targets: dict[int, FloatArray] = {}
        for i, spec in enumerate(specs):
            task = spec.task
            if not self._active[i] and spec.activation.is_met(t, distance):
                self._active[i] = True
                self._start[i] = task.value(state)
                self.info.activated_at[i] = t
                integral = self._integral[i]
                if integral is not None:
                    integral[:] = 0.0
            if obj_v is not None and spec.follows_object:
                target = np.array(task.target)
                target[:3] = obj
                targets[i] = target
            start, t_act = self._start[i], self.info.activated_at[i]
            if self._active[i] and start is not None and t_act is not None:
                s, s_dot = spec.profile.timing(t - t_act)
                if i in targets and obj_v is not None:
                    rate = np.zeros(task.dim)
                    rate[:3] = obj_v
                    refs[task.name] = task.reference(start, s, s_dot, targets[i], rate)
                else:
                    refs[task.name] = task.reference(start, s, s_dot)
        alpha = [
            spec.activation.level(t, self.info.activated_at[i]) if self._active[i] else 0.0
            for i, spec in enumerate(specs)
        ]
        box = self._box()
        integrals = {
            spec.task.name: integral
            for spec, integral in zip(specs, self._integral, strict=True)
            if integral is not None
        }
        if self._observer is not None and self._plant is None:
            self._observer.update(state.position)
        elif self._observer is not None and self._plant is not None:
            sample = self._plant.drift_sample()
            if sample is not None:
                self._observer.blend(sample)
        try:
            parts = self._controller.contributions(state, refs, alpha, box=box, integrals=integrals)
        except SingularityError as exc:
            if k == 0:
                raise
            self._stop(t, f"representation singularity at t = {t:.4g} s: {exc}")
            return False
        command = np.zeros(robot.dof)
        for d in parts:
            command = command + d
        if m.saturation == "levels":
            zeta, scales = saturate_levels(parts, box)
            scale = float(np.min(scales)) if scales.size else 1.0
            task_scales = [float(x) for x in scales]
        else:  # uvms 0.1: one scale for the whole zeta, then the joint-range clip
            zeta, scale = saturate(command.copy(), np.asarray(m.velocity_limits, dtype=np.float64))
            task_scales = [scale] * len(specs)
            if m.enforce_joint_limits:
                limits = np.asarray(robot.joint_limits, dtype=np.float64)
                zeta[6:] = clamp_joint_rates(zeta[6:], self._joints, limits, m.dt)
        if dist is not None and dist.stuck_joint is not None and dist.is_stuck(t):
            zeta[6 + dist.stuck_joint] = 0.0
        if self._observer is not None and self._plant is None:
            self._observer.feed_forward(zeta, state.R_world_body)
        estimate = None if self._observer is None else self._observer.estimate
        self._advance_integrals(state, refs, alpha, task_scales)
        row[lay.t] = t
        row[lay.q] = q
        row[lay.zeta] = zeta
        row[lay.grasper] = true_state.grasper_in_world
        for i, spec in enumerate(specs):
            task = spec.task
            err = lay.task_error(i)
            bounds = task.bounds
            if bounds is not None:
                row[err] = margin(task.bounded_value(true_state), bounds[0], bounds[1])
            elif self._active[i]:
                row[err] = task.error(true_state, targets.get(i))
            else:
                row[err] = 0.0
            row[lay.task_activation(i)] = self._controller.last_activations[i]
            row[lay.task_active(i)] = 1.0 if self._active[i] else 0.0
        row[lay.command] = command
        row[lay.saturation] = scale
        if lay.object is not None:
            row[lay.object] = obj
        if lay.current is not None and lay.current_estimate is not None:
            row[lay.current] = dist.current_at(t) if dist is not None else 0.0
            row[lay.current_estimate] = self._observer.estimate if self._observer else 0.0
        if self._plant is not None:
            current = dist.current_at(t) if dist is not None else np.zeros(3)
            self._plant.write_row(row, lay, zeta, current, estimate)
        self._k += 1
        diverged = divergence(row, lay, t)
        if diverged is not None:
            self._stop(t, diverged)
            return True
        if k < self._steps and self._plant is not None:
            current = dist.current_at(t) if dist is not None else np.zeros(3)
            self._p, self._R, self._joints = self._plant.advance(zeta, current, estimate)
        elif k < self._steps:
            self._p, self._R = se3_step(self._p, self._R, zeta[:6], m.dt)
            if dist is not None and dist.has_current:
                self._p = drift(self._p, dist.current_at(t), m.dt)
            self._joints = self._joints + zeta[6:] * m.dt
        return True

    def _advance_integrals(
        self,
        state: State,
        refs: dict[str, tuple[FloatArray, FloatArray]],
        alpha: list[float],
        task_scales: list[float],
    ) -> None:
        """One step of every task's error integral (anti-windup: frozen while the task's
        activation is 0 or its contribution was saturated, its scale < 1: its level's scale
        with ``"levels"`` saturation, the one scale of zeta with ``"uniform"``)."""
        for i, spec in enumerate(self.mission.tasks):
            integral = self._integral[i]
            if integral is None or alpha[i] == 0.0 or task_scales[i] < 1.0:
                continue
            task = spec.task
            sigma_d = refs[task.name][0] if task.name in refs else None
            integral[:] = integrate_error(
                integral, task.error(state, sigma_d), self.mission.dt, task.integral_limit
            )

    def _box(self) -> tuple[FloatArray, FloatArray]:
        """The velocity box of this step: the limits, and the joint rates that keep the joints
        inside their ranges over the step (when enforced; 0 always admitted)."""
        m = self.mission
        limits = np.asarray(m.velocity_limits, dtype=np.float64)
        lower, upper = -limits, limits.copy()
        if m.enforce_joint_limits:
            jl = np.asarray(m.robot.joint_limits, dtype=np.float64)
            lo = np.minimum((jl[:, 0] - self._joints) / m.dt, 0.0)
            hi = np.maximum((jl[:, 1] - self._joints) / m.dt, 0.0)
            lower[6:] = np.maximum(lower[6:], lo)
            upper[6:] = np.minimum(upper[6:], hi)
        return lower, upper

    def _stop(self, t: float, reason: str) -> None:
        self._stopped = True
        self.info.aborted_at = t
        self.info.abort_reason = reason
