"""A stop signal whose exception C code dropped is raised again, once, where a loop checks."""

from __future__ import annotations

import signal
from collections.abc import Iterator

import pytest

from uvms import _interrupts
from uvms.io.signals import Terminated, install_handlers

signals = pytest.mark.tried("signals")


@pytest.fixture
def handlers() -> Iterator[None]:
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    restore = install_handlers()
    _interrupts.forget()
    yield
    restore()
    _interrupts.forget()
    for sig, handler in saved.items():
        signal.signal(sig, handler)


def _swallow(sig: signal.Signals) -> BaseException:
    try:
        signal.raise_signal(sig)  # the handler runs before raise_signal returns
    except KeyboardInterrupt as exc:  # what PyErr_WriteUnraisable does with it
        return exc
    raise AssertionError("the handler did not raise")


@signals
@pytest.mark.parametrize(
    ("sig", "kind"),
    [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)],
    ids=["SIGINT", "SIGTERM"],
)
def test_a_swallowed_signal_is_raised_again_once_at_the_next_check(
    handlers: None, sig: signal.Signals, kind: type[BaseException]
) -> None:
    _swallow(sig)
    with pytest.raises(kind) as info:
        _interrupts.raise_if_swallowed()
    assert isinstance(info.value, Terminated) == (sig != signal.SIGINT)
    _interrupts.raise_if_swallowed()  # raised once: the second check finds nothing


@signals
def test_a_check_without_a_signal_does_nothing(handlers: None) -> None:
    _interrupts.raise_if_swallowed()


@signals
def test_forget_drops_a_signal_recorded_before_the_loop_started(handlers: None) -> None:
    _swallow(signal.SIGTERM)
    _interrupts.forget()
    _interrupts.raise_if_swallowed()


def test_uvms_io_exports_the_terminated_that_the_handler_raises() -> None:
    # Terminated moved below the layers; uvms.io.signals (and uvms.io) still name it
    assert _interrupts.Terminated is Terminated
