"""Backends of the control step: the NumPy reference and the ones that register here.

A compiled backend (:mod:`uvms.backends.numba`, above this layer) registers a factory with
:func:`register_step_backend` when it is imported (``import uvms`` does it);
:class:`uvms.control.controller.Controller` then uses it (``backend="auto"`` or ``"numba"``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

from numpy.typing import ArrayLike

from uvms._validation import FloatArray
from uvms.errors import InputError

__all__ = ["BACKENDS", "CompiledStep", "register_step_backend", "step_backend"]

#: The names a ``backend=`` argument accepts.
BACKENDS: tuple[str, ...] = ("auto", "numba", "numpy")


class CompiledStep(Protocol):
    """What a compiled backend's controller offers :class:`~uvms.control.controller.Controller`."""

    def solve(
        self,
        q: ArrayLike,
        references: Mapping[str, tuple[ArrayLike, ArrayLike]] | None = None,
        active: Sequence[bool] | None = None,
        object_in_world: ArrayLike | None = None,
    ) -> FloatArray:
        """``zeta`` (dof,) at ``q``, as the reference's ``solve``."""
        ...

    def step(self, q: ArrayLike) -> FloatArray:
        """``solve(q)``: every task active and aiming at its target, the object at the origin
        (the call :meth:`~uvms.control.controller.Controller.solve` makes without flags)."""
        ...


#: ``factory(robot, tasks, method, damping, weights, rtol=..., saturate=...) -> CompiledStep``
#: (``saturate``: its ``solve`` keeps zeta within the robot's velocity limits); raises
#: :class:`~uvms.errors.UnsupportedError` for what it cannot run.
StepFactory = Callable[..., Any]

_FACTORIES: dict[str, StepFactory] = {}


def register_step_backend(name: str, factory: StepFactory) -> None:
    """Register (or replace) the controller factory of a compiled backend."""
    if name != "numba":
        raise InputError(f"backend: cannot register {name!r}; expected 'numba'")
    _FACTORIES[name] = factory


def check_backend(backend: object) -> str:
    """Return ``backend`` if it is a known name, else raise :class:`InputError`."""
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise InputError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    return backend


def step_backend(name: str) -> StepFactory | None:
    """The registered factory of ``name``, or ``None``."""
    return _FACTORIES.get(name)
