"""Backends of the mission loop: the NumPy reference and the ones that register here.

``backend="auto"`` (the default everywhere) takes the compiled backend whenever it is
registered and supports the mission; otherwise it runs the reference and says why
(:attr:`uvms.simulation.summary.RunInfo.backend_note`, ``summary.json``'s ``backend_note``,
and a :class:`BackendNotice` warning). ``backend="numba"`` on a mission it cannot run is an
:class:`~uvms.errors.UnsupportedError` naming the feature: never a silent fallback.

Backends above this layer (:mod:`uvms.backends.numba`) register a factory with
:func:`register_backend` when they are imported; ``import uvms`` imports them.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING

from uvms.control.engines import BACKENDS, check_backend
from uvms.errors import BackendNotice, InputError, UnsupportedError
from uvms.simulation.loop import ReferenceRunner, Runner

if TYPE_CHECKING:
    from uvms.simulation.mission import Mission

__all__ = [
    "BACKENDS",
    "available_backends",
    "open_runner",
    "register_backend",
]


#: A backend's factory: a mission in, a runner out, or UnsupportedError naming the feature.
RunnerFactory = Callable[["Mission"], Runner]

_FACTORIES: dict[str, RunnerFactory] = {"numpy": ReferenceRunner}

#: Why the compiled backend is not registered, when its import failed.
UNAVAILABLE_REASON = "the compiled backend is not available"


def register_backend(name: str, factory: RunnerFactory) -> None:
    """Register (or replace) the runner factory of a compiled backend."""
    if name not in BACKENDS or name in ("auto", "numpy"):
        raise InputError(f"backend: cannot register {name!r}; expected one of 'numba'")
    _FACTORIES[name] = factory


def available_backends() -> list[str]:
    """The backends registered in this process."""
    return sorted(_FACTORIES)


def _check_wired(mission: Mission) -> None:
    """Refuse what the mission loops do not run yet (named, never a silent static target).

    Raises:
        UnsupportedError: A task with a trajectory (``tasks[].trajectory``): its schema,
            interpolation and summary metrics are in place, its evaluation in the loop is not.
    """
    for i, spec in enumerate(mission.tasks):
        if getattr(spec, "trajectory", None) is not None:
            raise UnsupportedError(
                f"tasks[{i}].trajectory: the mission loop does not evaluate trajectories yet "
                "(uvms.simulation.trajectory); give a target instead"
            )


def open_runner(mission: Mission, backend: str = "auto") -> Runner:
    """The runner of ``mission`` on ``backend`` (module docstring).

    Raises:
        InputError: An unknown backend name.
        UnsupportedError: ``backend="numba"`` and the mission needs a feature it lacks, or it
            is not installed.
    """
    check_backend(backend)
    _check_wired(mission)
    if backend == "numpy":
        return ReferenceRunner(mission)
    factory = _FACTORIES.get("numba")
    if backend == "numba":
        if factory is None:
            raise UnsupportedError(f"backend 'numba': {UNAVAILABLE_REASON}")
        return factory(mission)
    if factory is None:
        note = UNAVAILABLE_REASON
    else:
        try:
            return factory(mission)
        except UnsupportedError as exc:
            note = str(exc)
    runner = ReferenceRunner(mission)
    runner.info.backend_note = f"ran the NumPy reference: {note}"
    warnings.warn(f"uvms: {runner.info.backend_note}", BackendNotice, stacklevel=3)
    return runner
