"""The mission runner: one loop, :func:`simulate`, on any backend, into memory or a stream.

:func:`simulate` opens a backend's runner (:mod:`uvms.simulation.engine`), advances it a chunk
of rows at a time, and feeds each chunk to the sink (memory, or a CSV file for
:func:`simulate_to_csv`), to the one streaming summary and to any observer. The loop itself is
written once, compiled (:mod:`uvms.backends.numba.loop`); the backends differ in its solve.
Streaming the log to a file is :func:`uvms.io.stream.simulate_to_csv`, the same loop with a
file sink; campaigns call :func:`simulate`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uvms._validation import FloatArray
from uvms.errors import InputError
from uvms.simulation.engine import open_runner
from uvms.simulation.loop import Runner
from uvms.simulation.mission import Mission
from uvms.simulation.result import Log, Result
from uvms.simulation.summary import StreamingSummary

__all__ = ["Observer", "drive", "mission_extras", "prepare_mission", "simulate"]

ProgressCallback = Callable[[int, int], None]
#: Called with every chunk of rows as it is written (k, columns), for tools that watch a run.
Observer = Callable[[FloatArray], None]


def prepare_mission(mission: Mission, method: str | None) -> Mission:
    if not isinstance(mission, Mission):
        hint = " (load it with uvms.load_mission(name))" if isinstance(mission, str | Path) else ""
        raise InputError(f"mission: expected a Mission{hint}, got {type(mission).__name__}")
    if method is None or method == mission.method:
        return mission  # a Mission is frozen: the same mission, not a re-validated copy
    return mission.with_method(method)  # checks the method (ControlError)


def mission_extras(mission: Mission) -> dict[str, Any]:
    """Summary entries that describe the mission's disturbances, its disturbance rejection
    (integral gains and the current observer, when it has them) and its moving object."""
    out: dict[str, Any] = {}
    integral = {
        s.task.name: {
            "ki": s.task.ki,
            "integral_limit": None if math.isinf(s.task.integral_limit) else s.task.integral_limit,
        }
        for s in mission.tasks
        if s.task.ki != 0.0
    }
    if integral or mission.observer_time_constant is not None:
        out["disturbance_rejection"] = {
            "integral": integral,
            "current_observer_time_constant_s": mission.observer_time_constant,
        }
    d = mission.disturbances
    if d is not None:
        out["disturbances"] = {
            "current_m_s": d.current.tolist(),
            "current_variation_amplitude_m_s": d.variation_amplitude.tolist(),
            "current_variation_period_s": (
                None if math.isinf(d.variation_period) else d.variation_period
            ),
            "noise_q_sigma": {
                "position_m": d.noise_position,
                "angle_deg": math.degrees(d.noise_angle),
                "joint_deg": math.degrees(d.noise_joint),
            },
            "stuck_joint": None if d.stuck_joint is None else d.stuck_joint + 1,
            "stuck_from_s": d.stuck_from if d.stuck_joint is not None else None,
            "seed": d.seed,
        }
    if mission.object_velocity is not None:
        out["object_velocity_m_s"] = mission.object_velocity.tolist()
    return out


def drive(
    runner: Runner,
    buffer: Callable[[int], FloatArray],
    chunk_rows: int,
    consume: Sequence[Callable[[FloatArray], None]],
    progress: ProgressCallback | None,
    steps: int,
) -> None:
    """Advance ``runner`` to the end, ``chunk_rows`` at a time, into ``buffer(written)``."""
    written = 0
    while not runner.done:
        out = buffer(written)[:chunk_rows]
        k = runner.advance(out)
        if k == 0:
            break
        chunk = out[:k]
        for fn in consume:
            fn(chunk)
        written += k
        if progress is not None:
            progress(min(written - 1, steps), steps)


def simulate(
    mission: Mission,
    method: str | None = None,
    progress: ProgressCallback | None = None,
    *,
    backend: str = "auto",
    observers: Sequence[Observer] = (),
) -> Result:
    """Run a mission (the loop: :mod:`uvms.simulation.loop`) and keep its log in memory.

    Runs are deterministic: the same mission gives the same log bit for bit on a backend, and
    the backends agree to round-off (the parity tests ask 1e-9 on whole logs).

    Args:
        mission: The mission.
        method: Overrides the mission's priority method.
        progress: Called as ``progress(step, steps)`` every 1 % of the run.
        backend: ``"auto"`` (the compiled backend when it supports the mission), ``"numba"``
            or ``"numpy"`` (the reference); the summary's ``backend`` says which ran.
        observers: Called with every chunk of log rows as it is written.

    Returns:
        The :class:`Result` (log, summary).

    Raises:
        InputError: Not a mission, an unknown method or backend.
        UnsupportedError: ``backend="numba"`` on a feature it lacks.
        SingularityError: If the initial configuration is already singular.
    """
    mission = prepare_mission(mission, method)
    runner = open_runner(mission, backend)
    layout = runner.layout
    rows = mission.steps + 1
    data = np.empty((rows, layout.width))
    acc = StreamingSummary(mission, layout)
    chunk = rows if progress is None else max(1, rows // 100)
    drive(runner, lambda w: data[w:], chunk, [acc.update, *observers], progress, mission.steps)
    info = runner.info
    info.extra.update(mission_extras(mission))
    log = Log(list(layout.columns), data if info.rows == rows else data[: info.rows].copy())
    return Result(mission=mission, log=log, summary=acc.summary(info))
