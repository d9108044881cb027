"""Shared argument checks: array-likes in, checked read-only float arrays out; safe names."""

from __future__ import annotations

import re

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uvms.errors import InputError

FloatArray = NDArray[np.float64]

#: A name that is safe as one path component and as part of a CSV column name: letters,
#: digits, ``_``, ``.`` and ``-``, not starting with ``.`` or ``-``, at most 64 characters.
NAME_PATTERN = r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}"
_NAME_RE = re.compile(NAME_PATTERN)


def name_problem(value: object) -> str | None:
    """Why ``value`` is not a safe name (:data:`NAME_PATTERN`), or ``None`` if it is one."""
    if isinstance(value, str) and _NAME_RE.fullmatch(value):
        return None
    return (
        "expected a name of letters, digits, '_', '.' and '-' (not starting with '.' or '-', "
        f"at most 64 characters; it names folders and log columns), got {value!r}"
    )


def check_name(value: object, what: str) -> str:
    """Return ``value`` if it is a safe name (:data:`NAME_PATTERN`).

    Mission names become output folders (``runs/<name>``) and task names log column names
    (``err_<name>_x``): ``".."``, ``"a/b"``, an absolute path, a comma, a newline or a NUL
    byte would escape the folder or corrupt the CSV header.

    Args:
        value: The name.
        what: What it names, for the message (``"name"``, ``"tasks[1].name"``).

    Raises:
        InputError: If it is not a string matching :data:`NAME_PATTERN`.
    """
    problem = name_problem(value)
    if problem is not None:
        raise InputError(f"{what}: {problem}")
    assert isinstance(value, str)
    return value


def refuse_complex(value: ArrayLike, name: str) -> None:
    """Raise :class:`InputError` if ``value`` holds complex numbers (numpy would drop the
    imaginary part silently)."""
    try:
        complex_valued = np.iscomplexobj(np.asarray(value))
    except (TypeError, ValueError):  # ragged or not numeric: the caller's conversion says so
        return
    if complex_valued:
        raise InputError(f"{name}: expected real numbers, got complex values (not truncated)")


def as_vector(value: ArrayLike, name: str, length: int | None = None) -> FloatArray:
    """Return ``value`` as a finite 1-D float64 array (a copy), checking its length.

    Args:
        value: Any array-like.
        name: Argument name used in error messages.
        length: Expected length, or ``None`` for any length.

    Raises:
        InputError: If the value is not numeric (or complex), not 1-D, of the wrong length, or
            not finite.
    """
    refuse_complex(value, name)
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a numeric vector, got {value!r}") from exc
    if arr.ndim != 1 or (length is not None and arr.shape[0] != length):
        expected = f"({length},)" if length is not None else "(n,)"
        raise InputError(f"{name}: expected shape {expected}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains NaN or inf: {arr.tolist()}")
    return arr


def as_matrix(value: ArrayLike, name: str, shape: tuple[int | None, int | None]) -> FloatArray:
    """Return ``value`` as a finite 2-D float64 array (a copy), checking its shape.

    Args:
        value: Any array-like.
        name: Argument name used in error messages.
        shape: Expected ``(rows, cols)``; ``None`` leaves a dimension free.

    Raises:
        InputError: If the value is not numeric (or complex), not 2-D, of the wrong shape, or
            not finite.
    """
    refuse_complex(value, name)
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a numeric matrix, got {value!r}") from exc
    ok = arr.ndim == 2 and all(s is None or s == a for s, a in zip(shape, arr.shape, strict=False))
    if not ok:
        expected = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise InputError(f"{name}: expected shape {expected}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains NaN or inf")
    return arr


def frozen(arr: FloatArray) -> FloatArray:
    """Mark ``arr`` read-only and return it (so stored targets cannot be changed by accident)."""
    arr.flags.writeable = False
    return arr


def far_component(arr: FloatArray, name: str, bound: float, units: str) -> str | None:
    """The problem with a finite ``arr`` that has a component beyond ``+-bound``, or ``None``.

    Args:
        arr: A finite 1-D array.
        name: Its name in the message.
        bound: The largest absolute value admitted.
        units: What the values are in, for the message.
    """
    far = np.flatnonzero(np.abs(arr) > bound)
    if not far.size:
        return None
    i = int(far[0])
    return f"{name}: {name}[{i}] = {arr[i]:g} is beyond +-{bound:g} ({units})"
