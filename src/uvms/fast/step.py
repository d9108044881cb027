"""A compiled control step: :class:`FastController`, the fast twin of :class:`uvms.Controller`.

Everything that does not change from step to step (DH table, mount, ``C^{-T}`` of the weights,
damping parameters, task type codes, targets, gains) is packed once into two arrays; a step
is then one call of a numba kernel (:func:`uvms.fast.kernels.step_kernel`) with seven array
arguments. The NumPy implementation (:class:`uvms.Controller`) stays the reference; the tests
check that both agree to 1e-10.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uvms._validation import FloatArray, as_matrix
from uvms.control.controller import check_method_and_tasks
from uvms.control.damping import (
    DEFAULT_RTOL,
    BellDamping,
    ChiaveriniDamping,
    ConstantDamping,
    DampingRule,
    NakamuraDamping,
    NoDamping,
    resolve_damping,
)
from uvms.control.pinv import check_rtol, make_metric
from uvms.errors import ControlError, InputError, SingularityError
from uvms.fast import kernels as kn
from uvms.model.robot import Robot
from uvms.tasks import (
    Depth,
    GrasperPosition,
    Heading,
    JointConfiguration,
    RollPitch,
    Task,
    VehicleAttitude,
    VehiclePosition,
)

if TYPE_CHECKING:
    from uvms.simulation.mission import Mission

__all__ = ["SUPPORTED_TASKS", "FastController", "damping_code", "task_code"]

#: Task classes the compiled path supports, with their kernel codes.
SUPPORTED_TASKS: dict[type[Task], int] = {
    Heading: kn.HEADING,
    GrasperPosition: kn.GRASPER_POSITION,
    RollPitch: kn.ROLL_PITCH,
    JointConfiguration: kn.JOINT_CONFIGURATION,
    VehiclePosition: kn.VEHICLE_POSITION,
    Depth: kn.DEPTH,
    VehicleAttitude: kn.VEHICLE_ATTITUDE,
}

_step_default = kn.step_default_kernel

_METHOD_CODES = {"paper": kn.PAPER, "augmented": kn.AUGMENTED, "classical": kn.CLASSICAL}


def task_code(task: Task) -> int:
    """Return the kernel code of a task.

    Raises:
        ControlError: If the fast path does not support the task's type (the caller should use
            the NumPy reference, :class:`uvms.Controller` / :func:`uvms.simulate`).
    """
    code = SUPPORTED_TASKS.get(type(task))
    if code is None:
        names = ", ".join(sorted(c.__name__ for c in SUPPORTED_TASKS))
        raise ControlError(
            f"task {task.name!r}: the fast path (uvms.fast) does not support "
            f"{type(task).__name__} tasks (supported: {names}); use the NumPy reference "
            "(uvms.Controller, uvms.simulate) instead"
        )
    return code


def damping_code(rule: DampingRule) -> tuple[int, FloatArray]:
    """Return ``(code, params)`` of a damping rule for :func:`uvms.fast.kernels.inverse_gains`.

    Raises:
        ControlError: For a rule class the kernels do not encode.
    """
    params = np.zeros(4)
    if type(rule) is NoDamping:
        params[0] = rule.rtol
        return kn.D_NONE, params
    if type(rule) is ConstantDamping:
        params[0] = rule.lam
        return kn.D_CONSTANT, params
    if type(rule) is BellDamping:
        params[:2] = rule.epsilon, rule.lambda_max
        return kn.D_BELL, params
    if type(rule) is NakamuraDamping:
        params[:2] = rule.w0, rule.lambda0
        return kn.D_NAKAMURA, params
    if type(rule) is ChiaveriniDamping:
        params[:2] = rule.epsilon, rule.lambda_max
        return kn.D_CHIAVERINI, params
    raise ControlError(
        f"damping: the fast path does not support {type(rule).__name__}; use the NumPy reference"
    )


def _cinv_t(weights: ArrayLike | None, dof: int) -> FloatArray:
    """``C^{-T}`` of ``W = C C^T``, as :func:`uvms.control.pinv.make_metric` computes it.

    A positive diagonal ``W`` (the paper mission's) is factored directly: the Cholesky factor
    is ``diag(sqrt(w))`` and its inverse ``diag(1 / sqrt(w))``, bit for bit what the
    reference's Cholesky and triangular solve give, without their LAPACK calls (which cost
    milliseconds on a busy machine, more than the whole compiled mission).
    """
    if weights is None:
        return np.eye(dof)
    W = as_matrix(weights, "weights", (dof, dof))
    d = np.diag(W).copy()
    if np.count_nonzero(W - np.diag(d)) == 0 and np.all(d > 0.0):
        return np.diag(1.0 / np.sqrt(d))
    metric = make_metric(W, dof)
    assert metric.cinv_t is not None
    return np.array(metric.cinv_t)


class FastController:
    """Compiled control step of a task stack: kinematics, Jacobians, priority resolution.

    Same arguments and the same result (to round-off) as :class:`uvms.Controller`; the tasks'
    references are passed as flat arrays, the tasks' components concatenated in priority
    order (:attr:`slices` tells which entries belong to which task).

    Args:
        robot: The robot model.
        tasks: Tasks, highest priority first (types in :data:`SUPPORTED_TASKS`).
        method: One of :data:`uvms.control.METHODS`.
        damping: Damping rule (or its name) of the robust pseudo-inverse; default bell.
        weights: (dof, dof) SPD weight matrix W, or ``None`` for the identity.
        rtol: Rank tolerance of the exact projectors (as :func:`uvms.control.task_priority`).

    Raises:
        ControlError: Unknown method, unsupported task type or damping rule, bad weights.
        InputError: A joint-configuration task whose size differs from the robot's joints.
    """

    def __init__(
        self,
        robot: Robot,
        tasks: Sequence[Task],
        method: str = "paper",
        damping: DampingRule | str | None = None,
        weights: ArrayLike | None = None,
        *,
        rtol: float = DEFAULT_RTOL,
    ) -> None:
        check_method_and_tasks(method, tasks)
        self.robot = robot
        self.tasks = tuple(tasks)
        self.method = method
        self.damping = resolve_damping(damping)
        self.rtol = check_rtol(rtol)
        codes = [task_code(t) for t in self.tasks]
        for t in self.tasks:
            if isinstance(t, JointConfiguration) and t.dim != robot.n_joints:
                raise InputError(
                    f"{t.name}: the target has {t.dim} joints but robot {robot.name!r} "
                    f"has {robot.n_joints}"
                )
        n = robot.n_joints
        dof = robot.dof
        dims = [t.dim for t in self.tasks]
        offs = np.concatenate([[0], np.cumsum(dims)]).astype(np.int64)
        m_total = int(offs[-1])
        cinv_t = _cinv_t(weights, dof)
        diag_w = bool(np.count_nonzero(cinv_t - np.diag(np.diag(cinv_t))) == 0)
        dcode, dparams = damping_code(self.damping)
        ip = np.concatenate(
            [
                [n, len(self.tasks), _METHOD_CODES[method], dcode, m_total, int(diag_w)],
                codes,
                dims,
                offs,
                np.ones(len(self.tasks)),  # the default activity flags: all active
            ]
        ).astype(np.int64)
        target = np.concatenate([t.target for t in self.tasks]) if self.tasks else np.zeros(0)
        angular = np.concatenate(
            [np.asarray(t.angular or (False,) * t.dim, dtype=float) for t in self.tasks]
            or [np.zeros(0)]
        )
        fp = np.concatenate(
            [
                np.asarray(robot.dh, dtype=float).ravel(),
                np.asarray(robot.mount, dtype=float).ravel(),
                cinv_t.ravel(),
                dparams,
                [self.rtol],
                target,
                [t.k1 for t in self.tasks],
                [t.k2 for t in self.tasks],
                angular,
                np.zeros(m_total),  # the default reference rates
            ]
        ).astype(np.float64)
        self._ip: NDArray[np.int64] = ip
        self._fp: FloatArray = fp
        self._dof = dof
        self._shape = (dof,)
        self._m = m_total
        self._target = np.ascontiguousarray(target, dtype=np.float64)
        self._zero_rate = np.zeros(m_total)
        self._all_active = np.ones(len(self.tasks), dtype=np.int64)
        self._work = np.empty(int(kn.work_size(ip)))
        self.weights = None if weights is None else np.array(weights, dtype=float)
        #: Slice of each task's components in the flat reference arrays, by task name.
        self.slices: dict[str, slice] = {
            t.name: slice(int(offs[i]), int(offs[i + 1])) for i, t in enumerate(self.tasks)
        }

    @classmethod
    def from_mission(cls, mission: Mission, method: str | None = None) -> FastController:
        """The controller of a mission (its robot, tasks, method, damping and weights)."""
        return cls(
            mission.robot,
            [s.task for s in mission.tasks],
            mission.method if method is None else method,
            mission.damping,
            mission.weights,
        )

    # -- sizes and packing -------------------------------------------------------------------
    @property
    def dof(self) -> int:
        """Length of ``q`` and ``zeta``, 6 + n."""
        return self._dof

    @property
    def m_total(self) -> int:
        """Total task dimension: length of the flat reference arrays."""
        return self._m

    @property
    def targets(self) -> FloatArray:
        """(m_total,) the tasks' targets, concatenated (a copy)."""
        return self._target.copy()

    def pack_references(
        self, references: Mapping[str, tuple[ArrayLike, ArrayLike]]
    ) -> tuple[FloatArray, FloatArray]:
        """Flat ``(sigma_d, sigma_dot_d)`` from ``{task name: (sigma_d, sigma_dot_d)}``.

        A task not listed keeps its target and a zero rate (as :meth:`uvms.Controller.stack`).
        """
        sigma_d = self._target.copy()
        rate = np.zeros(self._m)
        for name, (sd, sdd) in references.items():
            sl = self.slices.get(name)
            if sl is None:
                raise ControlError(f"references: unknown task {name!r}")
            sigma_d[sl] = np.asarray(sd, dtype=float)
            rate[sl] = np.asarray(sdd, dtype=float)
        return sigma_d, rate

    def _vec(self, x: ArrayLike, size: int, name: str) -> FloatArray:
        if type(x) is not np.ndarray or x.dtype != np.float64 or not x.flags.c_contiguous:
            x = np.ascontiguousarray(x, dtype=np.float64)
        if x.shape != (size,):
            raise InputError(f"{name}: expected shape ({size},), got {x.shape}")
        return x

    # -- steps -------------------------------------------------------------------------------
    def step(
        self,
        q: ArrayLike,
        sigma_d: ArrayLike | None = None,
        sigma_dot_d: ArrayLike | None = None,
        active: ArrayLike | None = None,
    ) -> FloatArray:
        """System velocity ``zeta`` (dof,) = ``[u, v, w, p, q, r, dtheta]`` (m/s, rad/s).

        Args:
            q: (dof,) configuration, m and rad (not checked for NaN: this is the hot path).
            sigma_d: (m_total,) desired task values; default the targets.
            sigma_dot_d: (m_total,) desired task rates; default zero.
            active: (n_tasks,) flags; inactive tasks are left out. Default all active.

        Raises:
            SingularityError: A task needing ``T(Theta)`` is active at pitch near +-90 deg.
            InputError: Wrong shapes.
        """
        qv = q
        if (
            type(qv) is not np.ndarray
            or qv.dtype != np.float64
            or qv.shape != self._shape
            or not qv.flags.c_contiguous
        ):
            qv = self._vec(q, self._dof, "q")
        zeta = np.empty(self._dof)
        if sigma_d is None and sigma_dot_d is None and active is None:
            status = _step_default(qv, self._fp, self._ip, zeta, self._work)
        else:
            sd = self._target if sigma_d is None else self._vec(sigma_d, self._m, "sigma_d")
            sr = (
                self._zero_rate
                if sigma_dot_d is None
                else self._vec(sigma_dot_d, self._m, "sigma_dot_d")
            )
            act = self._all_active if active is None else self._flags(active)
            status = kn.step_kernel(qv, sd, sr, act, self._fp, self._ip, zeta, self._work)
        if status:
            raise SingularityError(
                f"Euler-rate map T(Theta) is singular at pitch = {np.degrees(qv[4]):.4f} deg"
            )
        return zeta

    def _flags(self, active: ArrayLike) -> NDArray[np.int64]:
        act = np.ascontiguousarray(np.asarray(active, dtype=np.bool_), dtype=np.int64)
        if act.shape != (len(self.tasks),):
            raise InputError(f"active: expected {len(self.tasks)} flags, got shape {act.shape}")
        return act

    def step_batch(
        self,
        Q: ArrayLike,
        sigma_d: ArrayLike | None = None,
        sigma_dot_d: ArrayLike | None = None,
        active: ArrayLike | None = None,
    ) -> FloatArray:
        """:meth:`step` for every row of ``Q`` (B, dof), in parallel over the machine's cores.

        Args:
            Q: (B, dof) configurations.
            sigma_d: (B, m_total) or (m_total,) desired values; default the targets.
            sigma_dot_d: (B, m_total) or (m_total,) desired rates; default zero.
            active: (n_tasks,) flags shared by every state.

        Returns:
            (B, dof) system velocities; row b is exactly ``step(Q[b], ...)``.

        Raises:
            SingularityError: If any state is singular (the first one is named).
        """
        Qa = np.ascontiguousarray(Q, dtype=np.float64)
        if Qa.ndim != 2 or Qa.shape[1] != self._dof:
            raise InputError(f"Q: expected shape (B, {self._dof}), got {Qa.shape}")
        B = Qa.shape[0]

        def per_state(x: ArrayLike | None, default: FloatArray, name: str) -> FloatArray:
            arr = default if x is None else np.asarray(x, dtype=np.float64)
            arr = np.ascontiguousarray(np.broadcast_to(arr, (B, self._m)))
            if arr.shape != (B, self._m):
                raise InputError(f"{name}: expected shape ({B}, {self._m})")
            return arr

        sd = per_state(sigma_d, self._target, "sigma_d")
        sr = per_state(sigma_dot_d, self._zero_rate, "sigma_dot_d")
        act = self._all_active if active is None else self._flags(active)
        Z = np.empty((B, self._dof))
        status = np.zeros(B, dtype=np.int64)
        chunks = max(1, min(B, 4 * numba.get_num_threads(), max(1, B // 16)))
        kn.step_batch_kernel(Qa, sd, sr, act, self._fp, self._ip, Z, status, chunks)
        bad = np.flatnonzero(status)
        if bad.size:
            raise SingularityError(
                f"Euler-rate map T(Theta) is singular at state {int(bad[0])} "
                f"(pitch = {np.degrees(Qa[bad[0], 4]):.4f} deg)"
            )
        return Z
