"""Backends of the mission loop: the runners that register here.

The loop is compiled (:mod:`uvms.backends.numba.loop`, above this layer); its two runners
register with :func:`register_backend` when that package is imported (``import uvms`` does
it): ``"numba"``, the compiled solve, and ``"numpy"``, the NumPy reference controller's solve
inside the same loop. ``backend="auto"`` (the default everywhere) takes ``"numba"`` whenever
it supports the mission; otherwise it runs ``"numpy"`` and says why
(:attr:`uvms.simulation.summary.RunInfo.backend_note`, ``summary.json``'s ``backend_note``,
and a :class:`BackendNotice` warning). ``backend="numba"`` on a mission it cannot run is an
:class:`~uvms.errors.UnsupportedError` naming the feature: never a silent fallback.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING

from uvms.control.engines import BACKENDS, check_backend
from uvms.errors import BackendNotice, InputError, UnsupportedError
from uvms.simulation.loop import Runner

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

_FACTORIES: dict[str, RunnerFactory] = {}

#: Why the compiled backend is not registered, when its import failed.
UNAVAILABLE_REASON = "the compiled backend is not available"


def register_backend(name: str, factory: RunnerFactory) -> None:
    """Register (or replace) the runner factory of a backend (``"numba"`` or ``"numpy"``)."""
    if name not in BACKENDS or name == "auto":
        raise InputError(f"backend: cannot register {name!r}; expected 'numba' or 'numpy'")
    _FACTORIES[name] = factory


def _factory(name: str) -> RunnerFactory:
    factory = _FACTORIES.get(name)
    if factory is None:
        raise UnsupportedError(f"backend {name!r}: {UNAVAILABLE_REASON}")
    return factory


def available_backends() -> list[str]:
    """The backends registered in this process."""
    return sorted(_FACTORIES)


def open_runner(mission: Mission, backend: str = "auto") -> Runner:
    """The runner of ``mission`` on ``backend`` (module docstring).

    Raises:
        InputError: An unknown backend name.
        UnsupportedError: ``backend="numba"`` and the mission needs a feature it lacks, or it
            is not installed.
    """
    check_backend(backend)
    if backend != "auto":
        return _factory(backend)(mission)
    try:
        return _factory("numba")(mission)
    except UnsupportedError as exc:
        note = str(exc)
    runner = _factory("numpy")(mission)
    runner.info.backend_note = f"ran the NumPy reference: {note}"
    warnings.warn(f"uvms: {runner.info.backend_note}", BackendNotice, stacklevel=3)
    return runner
