"""Compiled twins of :mod:`uvms.control.activation` (row activations, transitions, switches).

Same formulas, operation for operation, as the NumPy reference; the tests ask for 1e-10 and
get the same floats. Arguments are 1-D float64 arrays of one length ``m`` (the rows), bounds
may be ``+-inf``; results are written into ``out`` (no allocation). No argument checks: the
caller has validated the rows once (:mod:`uvms.control.activation` raises the errors).

``transition_activation`` is a scalar function; ``t_since_released = NaN`` means "not
released" (the reference's ``None``).
"""

from __future__ import annotations

import math

from uvms.backends.numba._jit import jit
from uvms.control.activation import SWITCH_OFF_FRACTION, SWITCH_ON_FRACTION

__all__ = [
    "buffer_activation",
    "inequality_activation",
    "inequality_reference",
    "margin",
    "raised_cosine",
    "row_switch",
    "transition_activation",
]

_ON = SWITCH_ON_FRACTION
_OFF = SWITCH_OFF_FRACTION


@jit(inline="always")
def raised_cosine(x):  # type: ignore[no-untyped-def]
    """``sin^2(pi clip(x, 0, 1) / 2)`` (:func:`uvms.control.activation.raised_cosine`)."""
    c = min(max(x, 0.0), 1.0)
    r = math.sin(0.5 * math.pi * c)
    return r * r


@jit(inline="always")
def buffer_activation(s, lower, upper, buffer):  # type: ignore[no-untyped-def]
    """A row's activation inside its buffer: the raised cosine towards the nearer bound,
    ``max(rc((s - (upper - b)) / b), rc(((lower + b) - s) / b))``
    (:func:`uvms.control.activation.inequality_activation`)."""
    a_up = raised_cosine((s - (upper - buffer)) / buffer)
    a_lo = raised_cosine(((lower + buffer) - s) / buffer)
    return max(a_up, a_lo)


@jit
def margin(sigma, lower, upper, out):  # type: ignore[no-untyped-def]
    """``out = min(sigma - lower, upper - sigma)`` per row."""
    for i in range(sigma.shape[0]):
        out[i] = min(sigma[i] - lower[i], upper[i] - sigma[i])


@jit
def inequality_activation(sigma, lower, upper, buffer, out):  # type: ignore[no-untyped-def]
    """``out = max(r((sigma - (upper - b)) / b), r(((lower + b) - sigma) / b))`` per row."""
    for i in range(sigma.shape[0]):
        out[i] = buffer_activation(sigma[i], lower[i], upper[i], buffer[i])


@jit
def inequality_reference(sigma, lower, upper, buffer, out):  # type: ignore[no-untyped-def]
    """``out = clip(sigma, lower + b, upper - b)``, the centre for a set narrower than 2 b."""
    for i in range(sigma.shape[0]):
        b = buffer[i]
        inner_lo = lower[i] + b
        inner_hi = upper[i] - b
        if inner_lo > inner_hi:
            out[i] = 0.5 * (lower[i] + upper[i])
        else:
            out[i] = min(max(sigma[i], inner_lo), inner_hi)


@jit
def transition_activation(t_since_assigned, transition_s, t_since_released):  # type: ignore[no-untyped-def]
    """Fade-in / fade-out activation of a task (NaN ``t_since_released``: not released)."""
    if math.isnan(t_since_released):
        if t_since_assigned < 0.0:
            return 0.0
        if transition_s == 0.0:
            return 1.0
        return raised_cosine(t_since_assigned / transition_s)
    if transition_s == 0.0:
        return 0.0
    held = t_since_assigned - t_since_released
    fade_out = 1.0 - raised_cosine(t_since_released / transition_s)
    return raised_cosine(held / transition_s) * fade_out


@jit
def row_switch(on_prev, sigma, lower, upper, buffer, out):  # type: ignore[no-untyped-def]
    """Hysteresis switch: on at margin <= b/2, off at margin >= 3b/4, else ``on_prev``.

    ``on_prev`` and ``out`` are boolean arrays (``out`` may be ``on_prev``).
    """
    for i in range(sigma.shape[0]):
        m = min(sigma[i] - lower[i], upper[i] - sigma[i])
        b = buffer[i]
        if m <= _ON * b:
            out[i] = True
        elif m >= _OFF * b:
            out[i] = False
        else:
            out[i] = on_prev[i]
