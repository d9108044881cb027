"""The library's exceptions: every error uvms raises derives from :class:`UvmsError`."""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "ControlError",
    "InputError",
    "SingularityError",
    "UvmsError",
]


class UvmsError(Exception):
    """Root of every exception raised by uvms on bad input or an impossible state."""


class InputError(UvmsError, ValueError):
    """An argument has the wrong shape, type or value (NaN, inf, out of range)."""


class ConfigError(UvmsError, ValueError):
    """A robot or mission file is malformed.

    The message always names the file and the offending key (dotted path).

    Attributes:
        path: The file that was read, or ``None`` for in-memory data.
        key: Dotted key path of the offending entry, or ``None`` for the whole file.
    """

    def __init__(self, message: str, path: str | None = None, key: str | None = None) -> None:
        self.path = path
        self.key = key
        where = []
        if path is not None:
            where.append(str(path))
        if key:
            where.append(f"key '{key}'")
        prefix = ": ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class SingularityError(UvmsError, ArithmeticError):
    """A representation singularity was met (e.g. Euler angles at pitch = +-90 deg)."""


class ControlError(UvmsError, ValueError):
    """A controller or priority scheme was given inconsistent tasks, gains or options."""
