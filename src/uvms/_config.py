"""Reading TOML files and validating them with pydantic, errors naming the file and the key."""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, Strict, ValidationError

from uvms._validation import name_problem
from uvms.errors import ConfigError

M = TypeVar("M", bound=BaseModel)

#: A number in a file: an int or a float, never a string or a boolean.
Num = Annotated[float, Strict()]

# Bounded numbers shared by the file schemas (missions and the task keys of
# uvms.tasks.file_keys): finite, and small enough that squares, products with dt and sums over
# a run stay far from overflow.

#: Largest absolute coordinate (positions, targets), m: about the Earth's radius.
MAX_POSITION_M = 1e7
#: Largest absolute angle in a file (attitudes, targets, the start), deg.
MAX_ANGLE_DEG = 360.0
#: Largest absolute joint angle in a file, deg (the robot's range is checked as well).
MAX_JOINT_DEG = 3600.0
#: Largest absolute component of a configuration q the kinematics evaluates (m for the
#: position, rad for the angles): 100 times the bound at which a run counts as diverged
#: (``uvms.simulation.loop.DIVERGENCE_BOUND``), so that sensor noise on q stays inside it.
MAX_CONFIGURATION = 1e9
#: Largest task gain k1 (dimensionless) or k2 (1/s).
MAX_GAIN = 1e6


def _safe_name(value: str) -> str:
    problem = name_problem(value)
    if problem is not None:
        raise ValueError(problem)
    return value


#: A name that is safe as a file or column name.
SafeName = Annotated[str, AfterValidator(_safe_name)]
#: A coordinate, m.
Coord = Annotated[Num, Field(ge=-MAX_POSITION_M, le=MAX_POSITION_M)]
#: A length >= 0, m.
Length = Annotated[Num, Field(ge=0.0, le=MAX_POSITION_M)]
#: An angle, deg.
AngleDeg = Annotated[Num, Field(ge=-MAX_ANGLE_DEG, le=MAX_ANGLE_DEG)]
#: A joint angle, deg.
JointDeg = Annotated[Num, Field(ge=-MAX_JOINT_DEG, le=MAX_JOINT_DEG)]
#: A task gain (k1 dimensionless, k2 1/s, ki 1/s^2).
Gain = Annotated[Num, Field(ge=0.0, le=MAX_GAIN)]
#: Largest bound of a task's error integral (task units times s: m s, rad s).
MAX_INTEGRAL = 1e7
#: The bound of a task's error integral, > 0 (m s or rad s).
IntegralLimit = Annotated[Num, Field(gt=0.0, le=MAX_INTEGRAL)]


class StrictModel(BaseModel):
    """Base of every file schema: unknown keys are errors, values are never coerced from text."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=False, allow_inf_nan=False)


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file into a dict.

    Raises:
        ConfigError: If the file does not exist, cannot be read or is not valid TOML.
    """
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError as exc:
        raise ConfigError("file not found", path=str(p)) from exc
    except IsADirectoryError as exc:
        raise ConfigError("is a directory, expected a TOML file", path=str(p)) from exc
    except OSError as exc:
        raise ConfigError(f"cannot read file: {exc.strerror}", path=str(p)) from exc
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"invalid TOML: {exc}", path=str(p)) from exc
    except UnicodeDecodeError as exc:
        raise ConfigError("invalid TOML: not UTF-8 text", path=str(p)) from exc


def _key_of(loc: tuple[int | str, ...]) -> str:
    parts: list[str] = []
    for item in loc:
        if isinstance(item, int):
            parts.append(f"[{item}]")
        elif "[" in item or item.startswith("function-"):
            continue  # pydantic's internal union/validator tags
        else:
            parts.append(("." if parts else "") + item)
    return "".join(parts)


def validate(model: type[M], data: Any, path: str | None) -> M:
    """Validate ``data`` against ``model``; the first problem becomes a :class:`ConfigError`.

    Args:
        model: The pydantic schema.
        data: The parsed file content.
        path: The file's path (for the message), or ``None``.

    Raises:
        ConfigError: Naming the file, the dotted key and what was expected.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        key = _key_of(tuple(err["loc"]))
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        elif err["type"] == "missing":
            # A missing position of a fixed-length array is a too-short array, not a key.
            loc = tuple(err["loc"])
            too_short = bool(loc) and isinstance(loc[-1], int)
            msg = "missing entry (array too short)" if too_short else "missing required key"
        elif "input" in err and err["type"] != "missing" and key:
            msg = f"{msg} (got {err['input']!r})"
        raise ConfigError(msg, path=path, key=key or None) from None


def check_finite(values: Any, what: str) -> None:
    """Raise ``ValueError`` (turned into a ConfigError by pydantic) if any number is not finite."""
    stack = [values]
    while stack:
        v = stack.pop()
        if isinstance(v, list | tuple):
            stack.extend(v)
        elif isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{what} must be finite, got {v}")


def bundled_names(kind: str) -> list[str]:
    """Names of the ``.toml`` files shipped in ``uvms/data/<kind>/`` (``robots``, ``missions``)."""
    folder = resources.files("uvms") / "data" / kind
    return sorted(
        p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")
    )


def read_named_toml(kind: str, name_or_path: str | Path) -> tuple[dict[str, Any], str]:
    """Read a bundled file by name, or any ``.toml`` file by path.

    Args:
        kind: The data folder, ``"robots"`` or ``"missions"``.
        name_or_path: A bundled name (``"robcutt2"``, ``"paper-grasp"``) or a file path.

    Returns:
        The parsed content and the path it was read from.

    Raises:
        ConfigError: If the name is not bundled and no such file exists, or the file is bad.
    """
    text = str(name_or_path)
    names = bundled_names(kind)
    if text in names:
        ref = resources.files("uvms") / "data" / kind / f"{text}.toml"
        with resources.as_file(ref) as p:
            return read_toml(p), str(p)
    p = Path(text)
    if p.suffix != ".toml" and not p.exists():
        singular = kind.removesuffix("s")
        raise ConfigError(
            f"unknown {singular} '{text}': not a bundled {singular} ({', '.join(names)}) "
            "nor a .toml file"
        )
    return read_toml(p), str(p)
