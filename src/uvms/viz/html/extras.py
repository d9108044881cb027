"""Scene extras of an HTML replay: the seabed plane, obstacle spheres and the camera's cone.

The replay takes them as one explicit, typed argument (:class:`SceneExtras`) and draws what it
is given; :func:`scene_extras_from_mission` reads them from a mission (its ``[seabed]``, its
``[[obstacles]]`` and its first ``camera_view`` task), as ``uvms run --html`` and
``uvms compare --html`` do. Frames and units follow CONVENTIONS.md:
world positions in NED, m; camera pose in the body frame (FRD), m; angles in rad.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from uvms._validation import FloatArray, as_vector, frozen
from uvms.errors import InputError, UvmsWarning
from uvms.tasks import CameraView

if TYPE_CHECKING:
    from uvms.simulation.mission import Mission

__all__ = ["CameraCone", "Obstacle", "SceneExtras", "scene_extras_from_mission"]

#: How far off vertical a seabed normal may be and still be drawn as flat (rad).
FLAT_SEABED_TOL = 1e-9


def _positive(value: float, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0.0):
        raise InputError(f"{name}: expected a finite value > 0, got {value!r}")
    return number


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A spherical obstacle.

    Args:
        centre_m: (3,) centre in the world frame (NED), m.
        radius_m: Radius, m (> 0).

    Raises:
        InputError: If the centre is not 3 finite numbers or the radius is not > 0.
    """

    centre_m: FloatArray
    radius_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre_m", frozen(as_vector(self.centre_m, "centre_m", 3)))
        object.__setattr__(self, "radius_m", _positive(self.radius_m, "radius_m"))


@dataclass(frozen=True, eq=False)
class CameraCone:
    """The vehicle camera's field of view, drawn as a cone fixed to the body.

    The cone's apex is the camera centre; it opens along ``axis_in_body`` with the half-angle
    ``half_angle_rad`` and is drawn ``range_m`` long.

    Args:
        position_in_body_m: (3,) camera centre in the body frame (x forward, y starboard,
            z down), m.
        axis_in_body: (3,) viewing direction in the body frame (any non-zero length; stored
            normalised).
        half_angle_rad: Half of the cone's opening angle, rad, in (0, pi/2).
        range_m: Drawn length of the cone along its axis, m (> 0).

    Raises:
        InputError: On a wrong shape, a zero axis or an angle outside (0, pi/2).
    """

    position_in_body_m: FloatArray
    axis_in_body: FloatArray
    half_angle_rad: float
    range_m: float = 1.5

    def __post_init__(self) -> None:
        position = as_vector(self.position_in_body_m, "position_in_body_m", 3)
        axis = as_vector(self.axis_in_body, "axis_in_body", 3)
        norm = float(np.linalg.norm(axis))
        if norm < 1e-12:
            raise InputError(f"axis_in_body: expected a non-zero direction, got {axis.tolist()}")
        half = float(self.half_angle_rad)
        if not (math.isfinite(half) and 0.0 < half < math.pi / 2.0):
            raise InputError(
                f"half_angle_rad: expected an angle in (0, pi/2) rad, got {self.half_angle_rad!r}"
            )
        object.__setattr__(self, "position_in_body_m", frozen(position))
        object.__setattr__(self, "axis_in_body", frozen(axis / norm))
        object.__setattr__(self, "half_angle_rad", half)
        object.__setattr__(self, "range_m", _positive(self.range_m, "range_m"))


def _obstacle(item: Any, index: int) -> Obstacle:
    if isinstance(item, Obstacle):
        return item
    try:
        centre, radius = item
    except (TypeError, ValueError):
        raise InputError(
            f"obstacles[{index}]: expected an Obstacle or a (centre (3,), radius) pair, "
            f"got {item!r}"
        ) from None
    return Obstacle(centre, radius)


def _camera(item: Any) -> CameraCone | None:
    if item is None or isinstance(item, CameraCone):
        return item
    try:
        position, axis, half_angle = item
    except (TypeError, ValueError):
        raise InputError(
            "camera: expected a CameraCone or a (position_in_body (3,), axis_in_body (3,), "
            f"half_angle_rad) triple, got {item!r}"
        ) from None
    return CameraCone(position, axis, half_angle)


@dataclass(frozen=True, eq=False)
class SceneExtras:
    """What the replay draws besides the robot, the object and the paths.

    Args:
        seabed_z_m: Depth of a flat seabed, NED z (down positive), m; ``None``: no seabed.
        obstacles: Spherical obstacles: :class:`Obstacle` items or ``(centre, radius)`` pairs.
        camera: The camera's cone: a :class:`CameraCone` or a
            ``(position_in_body, axis_in_body, half_angle_rad)`` triple; ``None``: no camera.

    Raises:
        InputError: If a value is malformed (the message names it).
    """

    seabed_z_m: float | None = None
    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)
    camera: CameraCone | None = None

    def __post_init__(self) -> None:
        if self.seabed_z_m is not None:
            try:
                z = float(self.seabed_z_m)
            except (TypeError, ValueError):
                raise InputError(
                    f"seabed_z_m: expected a depth in m or None, got {self.seabed_z_m!r}"
                ) from None
            if not math.isfinite(z):
                raise InputError(f"seabed_z_m: expected a finite depth, got {self.seabed_z_m!r}")
            object.__setattr__(self, "seabed_z_m", z)
        given: Any = self.obstacles
        if isinstance(given, Obstacle):
            given = (given,)
        try:
            items = list(given)
        except TypeError:
            raise InputError(
                f"obstacles: expected a sequence of (centre, radius) pairs, got {given!r}"
            ) from None
        object.__setattr__(self, "obstacles", tuple(_obstacle(o, i) for i, o in enumerate(items)))
        object.__setattr__(self, "camera", _camera(self.camera))

    def is_empty(self) -> bool:
        """Whether there is nothing to draw."""
        return self.seabed_z_m is None and not self.obstacles and self.camera is None


def _camera_of(task: CameraView) -> CameraCone | None:
    """The cone of a camera_view task: its upper bound as the half-angle, or ``None``."""
    bounds = task.bounds
    if bounds is None:
        return None  # an equality (a target angle) has no field of view to draw
    half = float(bounds[1][0])
    if not 0.0 < half < math.pi / 2.0:
        warnings.warn(
            UvmsWarning(
                f"replay: camera_view task {task.name!r} has no upper bound in (0, 90) deg "
                f"(got {math.degrees(half):g} deg); its cone is not drawn"
            ),
            stacklevel=3,
        )
        return None
    return CameraCone(task.camera_in_body, task.axis_in_body, half)


def scene_extras_from_mission(mission: Mission) -> SceneExtras:
    """What the replay draws of ``mission`` besides the robot: seabed, obstacles, camera.

    - the seabed: a flat ``[seabed]`` at its depth (NED z, m). The replay draws flat seabeds
      only: a tilted plane is left out with a :class:`~uvms.errors.UvmsWarning` naming it;
    - every ``[[obstacles]]`` sphere (centre in the world frame, m; radius, m);
    - the first ``camera_view`` task with an upper bound ``alpha`` in (0, pi/2): a cone at
      ``camera_in_body`` along ``axis_in_body`` (body frame) of half-angle ``alpha`` (rad).

    Args:
        mission: The mission of the run.

    Returns:
        The :class:`SceneExtras` (empty when the mission has none of these).
    """
    seabed_z: float | None = None
    if mission.seabed is not None:
        normal = np.asarray(mission.seabed.normal, dtype=float)
        if float(np.linalg.norm(normal[:2])) <= FLAT_SEABED_TOL:
            seabed_z = float(mission.seabed.point_m[2])
        else:
            warnings.warn(
                UvmsWarning(
                    f"replay: mission {mission.name!r} has a tilted seabed (normal "
                    f"{normal.round(6).tolist()}); the replay draws flat seabeds only, so it is "
                    "not drawn"
                ),
                stacklevel=2,
            )
    camera = None
    for spec in mission.tasks:
        if isinstance(spec.task, CameraView):
            camera = _camera_of(spec.task)
            if camera is not None:
                break
    return SceneExtras(
        seabed_z_m=seabed_z,
        obstacles=tuple(Obstacle(o.centre_m, o.radius_m) for o in mission.obstacles),
        camera=camera,
    )
