"""Termination signals: SIGTERM and SIGHUP unwind like Ctrl-C, and commits are not cut in two.

``timeout``, ``kill``, ``docker stop`` and SLURM stop a job with SIGTERM, a closed terminal
sends SIGHUP. Python's default for both is to die on the spot, which skips every ``finally``
block: a half-written temporary folder stays on disk. :func:`install_handlers` turns them into
a :class:`Terminated` exception (a :class:`KeyboardInterrupt`), so the same clean-up runs as
for Ctrl-C. :func:`deferred_signals` holds SIGINT, SIGTERM and SIGHUP back for the few
renames that swap an output folder into place, and delivers them right after.

The handler also records each signal it raises for (:mod:`uvms._interrupts`): when the
exception is dropped by C code that calls Python back (it prints "Exception ignored in"), a
long loop such as a campaign's raises it again between two units of work.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

from uvms._interrupts import Terminated, raise_for, raise_recorded

__all__ = ["Terminated", "deferred_signals", "exit_status", "install_handlers"]

#: The signals that stop a run: interrupt (Ctrl-C), terminate, hang-up.
HANDLED: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


_depth = 0
_pending: int | None = None


def _handler(signum: int, frame: FrameType | None) -> None:
    global _pending
    if _depth > 0:
        _pending = signum
        return
    raise_recorded(signum)  # recorded too: C code may swallow the exception (uvms._interrupts)


def _is_default(current: Any, sig: signal.Signals) -> bool:
    if current is _handler:
        return True
    if sig == signal.SIGINT:
        return current is signal.default_int_handler
    return current == signal.SIG_DFL


def install_handlers() -> Callable[[], None]:
    """Make SIGINT, SIGTERM and SIGHUP raise (:class:`KeyboardInterrupt`, :class:`Terminated`).

    Only signals left at their default are taken over: a signal ignored on purpose (``nohup``
    ignores SIGHUP) or handled by the host program stays as it is. Does nothing outside the
    main thread (Python delivers signals there only).

    Returns:
        A function that puts the previous handlers back.
    """
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous: dict[signal.Signals, Any] = {}
    for sig in HANDLED:
        current = signal.getsignal(sig)
        if _is_default(current, sig):
            previous[sig] = current
            signal.signal(sig, _handler)

    def restore() -> None:
        for sig, handler in previous.items():
            signal.signal(sig, handler)

    return restore


@contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP back inside the block; deliver them at its end.

    Used around the renames that swap an output folder into place, so that an interrupt can
    never leave half of the old and half of the new folder. In the main thread the handlers are
    installed for the duration of the block if they were at their default (so a plain
    ``python script.py`` gets the same guarantee). In another thread it does nothing: signal
    handlers run in the main thread only.
    """
    global _depth, _pending
    if threading.current_thread() is not threading.main_thread():
        yield  # Python runs signal handlers in the main thread only: nothing to hold back here
        return
    restore = install_handlers()
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        pending = _pending if _depth == 0 else None
        if _depth == 0:
            _pending = None
        restore()
        if pending is not None:
            raise_for(pending)


def exit_status(exc: BaseException) -> int:
    """The shell's exit status for an interrupt: ``128 + signal number`` (130 for Ctrl-C)."""
    signum = exc.signum if isinstance(exc, Terminated) else int(signal.SIGINT)
    return 128 + signum
