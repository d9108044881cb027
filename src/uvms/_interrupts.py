"""Stop signals as exceptions, and the stop that a C extension swallowed.

A signal handler that raises runs between two bytecodes of the main thread, wherever it is.
When that is inside Python code called back from C that reports exceptions as "unraisable"
(pydantic-core checking a value with ``isinstance``, a finaliser, a weakref callback), the
:class:`KeyboardInterrupt` is printed as "Exception ignored in: ..." and dropped: the program
goes on as if the signal never came. :mod:`uvms.io.signals` therefore records each signal it
raises for here (:func:`raise_recorded`), and long loops such as a campaign's call
:func:`raise_if_swallowed` between units of work, which raises it again.

This module sits below every layer (like :mod:`uvms.errors`), so the simulation layer can
check without importing :mod:`uvms.io`.
"""

from __future__ import annotations

import signal

__all__ = ["Terminated", "forget", "raise_for", "raise_if_swallowed", "raise_recorded"]


class Terminated(KeyboardInterrupt):
    """The process got SIGTERM or SIGHUP: unwinds the stack like Ctrl-C.

    A :class:`KeyboardInterrupt` (not a :class:`uvms.errors.UvmsError`: it reports no
    mistake), so every ``except KeyboardInterrupt`` clean-up also runs on SIGTERM.

    Attributes:
        signum: The signal number.
    """

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(f"terminated by {signal.Signals(signum).name}")


#: The signal last raised for by :func:`raise_recorded` and not yet forgotten.
_recorded: int | None = None


def raise_for(signum: int) -> None:
    """Raise :class:`KeyboardInterrupt` for SIGINT, :class:`Terminated` for any other signal."""
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(signum)


def raise_recorded(signum: int) -> None:
    """Record ``signum`` for :func:`raise_if_swallowed`, then raise for it (a signal handler)."""
    global _recorded
    _recorded = signum
    raise_for(signum)


def forget() -> None:
    """Drop the recorded signal: called where a loop that checks for one starts."""
    global _recorded
    _recorded = None


def raise_if_swallowed() -> None:
    """Raise again for a recorded signal (once), whose exception may have been dropped.

    A loop that called :func:`forget` when it started and is still running has not seen the
    exception of any signal recorded since: it was swallowed on the way, so raise it here.
    """
    global _recorded
    signum, _recorded = _recorded, None
    if signum is not None:
        raise_for(signum)
