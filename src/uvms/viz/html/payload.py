"""The data of an HTML replay: display frames of the 3-D scene and the plots' full-rate series.

:func:`replay_payload` turns one or more runs into a JSON-ready dict that the page's script
reads. Two kinds of data, kept apart on purpose:

- **Display frames** (what the 3-D scene draws): the vehicle pose, the arm's points from the
  forward kinematics (:meth:`uvms.model.robot.Robot.frames_in_world`) and the grasper's
  attitude, at most ``max_frames`` log rows (every k-th row and the last, as the GIF does,
  :func:`uvms.viz.replay.frame_indices`). Stored as float32: positions to about 1e-7 of the
  scene size, far below a pixel.
- **Plot series** (what the plots draw and what their cursor read-outs print): every logged
  row, stored as float64, bit for bit the values of the log (angles converted to degrees, the
  only change). Only a run too long for a browser to open (more than :data:`MAX_PLOT_VALUES`
  log values in all) is thinned: its plots keep every k-th row and the last, the smallest k
  that fits, and the page says so (``thinning``; docs/replay.md).

Arrays travel as little-endian base64 (:func:`encode_array`): exact, and about 11 characters
per float64 where decimal text takes 12-20.

Units: positions in m (NED world frame), attitudes as unit quaternions ``(x, y, z, w)`` of
``R_world_body`` (``R = Rz(yaw) Ry(pitch) Rx(roll)``, CONVENTIONS.md), times in s, angle errors
in degrees (plots), activations and limit use dimensionless.
"""

from __future__ import annotations

import base64
import dataclasses
import math
import warnings
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uvms.errors import InputError, UvmsWarning
from uvms.model.rotations import rotation_from_euler
from uvms.simulation.result import Log
from uvms.viz.figures import (
    GRASPER_COLOR,
    JOINT_COLORS,
    METHOD_COLORS,
    OBJECT_COLOR,
    VEHICLE_COLOR,
    XYZ_COLORS,
    _component_label,
    _is_angular,
)
from uvms.viz.html.extras import SceneExtras
from uvms.viz.replay import frame_indices

if TYPE_CHECKING:
    from uvms.simulation.result import Result

__all__ = [
    "DEFAULT_MAX_FRAMES",
    "FORMAT",
    "SWITCH_THRESHOLD",
    "activation_columns",
    "encode_array",
    "quaternion_xyzw",
    "replay_payload",
    "switch_events",
]

#: Name and version of the payload layout (read by the page's script).
FORMAT = "uvms-replay/1"
#: Default cap on display frames per run (the plots always keep every logged row).
DEFAULT_MAX_FRAMES = 1500
#: Most log values (rows times columns, over every run) the plots of one page hold: about
#: 64 MB of base64. A longer run's plots keep every k-th row. Chromium opened a 249 MB replay
#: (1e6 rows of the paper's mission) and failed on 621 MB ("Unexpected end of JSON input").
MAX_PLOT_VALUES = 6_000_000
#: A task counts as switched on while its activation exceeds this value.
SWITCH_THRESHOLD = 0.5
#: Extra room around everything drawn, m, and the least span of each scene axis, m.
_MARGIN_M = 0.45
_MIN_SPAN_M = 1.2
#: Dash patterns (pixels) of the runs in a comparison, cycled.
_RUN_DASHES: tuple[tuple[int, ...], ...] = ((), (7, 4), (2, 3), (9, 3, 2, 3))

_DTYPES: dict[str, str] = {"f64": "<f8", "f32": "<f4", "u8": "u1"}


def encode_array(values: ArrayLike, dtype: str = "f64") -> dict[str, Any]:
    """An array as ``{"dtype", "shape", "b64"}``: its little-endian bytes in base64.

    Args:
        values: Any numeric array-like.
        dtype: ``"f64"`` (exact), ``"f32"`` (display only) or ``"u8"`` (small indices).

    Raises:
        InputError: On an unknown dtype.
    """
    if dtype not in _DTYPES:
        raise InputError(f"dtype: expected one of {', '.join(_DTYPES)}, got {dtype!r}")
    arr = np.ascontiguousarray(np.asarray(values), dtype=_DTYPES[dtype])
    return {
        "dtype": dtype,
        "shape": list(arr.shape),
        "b64": base64.b64encode(arr.tobytes()).decode("ascii"),
    }


def quaternion_xyzw(R: ArrayLike) -> NDArray[np.float64]:
    """The unit quaternion ``(x, y, z, w)``, ``w >= 0``, of a rotation matrix.

    Shepperd's method: the largest of ``w, x, y, z`` is found from the trace and the diagonal
    first, so the division is always by a number >= 1/2.

    Args:
        R: (3, 3) rotation matrix.
    """
    m = np.asarray(R, dtype=float)
    if m.shape != (3, 3):
        raise InputError(f"R: expected shape (3, 3), got {m.shape}")
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    candidates = (trace, m[0, 0], m[1, 1], m[2, 2])
    k = int(np.argmax(candidates))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s]
    out = np.array(q)
    out /= np.linalg.norm(out)
    return out if out[3] >= 0 else -out


def activation_columns(result: Result, task_name: str) -> list[str]:
    """The log columns holding ``task_name``'s activation.

    ``act_<task>_<component>`` (values in [0, 1], one per row of the task) when the log has
    them, otherwise ``active_<task>`` (0 or 1); empty if neither.
    """
    prefix = f"act_{task_name}_"
    acts = [c for c in result.log.columns if c.startswith(prefix)]
    if acts:
        return acts
    return [f"active_{task_name}"] if result.log.has(f"active_{task_name}") else []


def switch_events(t: ArrayLike, activation: ArrayLike) -> list[tuple[float, bool]]:
    """When an activation crosses :data:`SWITCH_THRESHOLD`: ``(time, switched_on)`` pairs.

    The state at the first row is not an event.

    Args:
        t: (N,) times, s.
        activation: (N,) activation values (the largest over a task's rows), dimensionless.
    """
    times = np.asarray(t, dtype=float)
    on = np.asarray(activation, dtype=float) > SWITCH_THRESHOLD
    changes = np.flatnonzero(on[1:] != on[:-1]) + 1
    return [(float(times[i]), bool(on[i])) for i in changes]


# -- pieces ------------------------------------------------------------------------------------


def _q_columns(n_joints: int) -> list[str]:
    return ["x", "y", "z", "roll", "pitch", "yaw"] + [f"theta_{i + 1}" for i in range(n_joints)]


def _display_frames(result: Result, max_frames: int) -> tuple[dict[str, Any], NDArray[np.float64]]:
    """Thinned display frames of one run (float32), and the arm's points (F, n+2, 3), m."""
    log = result.log
    robot = result.mission.robot
    rows = frame_indices(len(log["t"]), None, max_frames)
    qs = log[_q_columns(robot.n_joints)][rows]
    arm = np.empty((len(rows), robot.n_joints + 2, 3))
    vehicle_quat = np.empty((len(rows), 4))
    grasper_quat = np.empty((len(rows), 4))
    for k, q in enumerate(qs):
        arm[k] = robot.frames_in_world(q)
        vehicle_quat[k] = quaternion_xyzw(rotation_from_euler(q[3:6]))
        grasper_quat[k] = quaternion_xyzw(robot.grasper_pose(q)[:3, :3])
    moving = all(log.has(c) for c in ("object_x", "object_y", "object_z"))
    obj = (
        log[["object_x", "object_y", "object_z"]][rows]
        if moving
        else np.tile(result.mission.object_position, (len(rows), 1))
    )
    return {
        "rows": [int(r) for r in rows],
        "t": encode_array(log["t"][rows], "f64"),
        "vehicle_position": encode_array(qs[:, :3], "f32"),
        "vehicle_quaternion": encode_array(vehicle_quat, "f32"),
        "arm": encode_array(arm, "f32"),
        "grasper_quaternion": encode_array(grasper_quat, "f32"),
        "object_position": encode_array(obj, "f32"),
        "object_moves": moving,
    }, arm


def _points_of(result: Result, frames_arm: NDArray[np.float64]) -> NDArray[np.float64]:
    log = result.log
    pts = [log[["x", "y", "z"]], log[["grasper_x", "grasper_y", "grasper_z"]]]
    pts.append(frames_arm.reshape(-1, 3))
    pts.append(result.mission.object_position[None, :])
    if all(log.has(c) for c in ("object_x", "object_y", "object_z")):
        pts.append(log[["object_x", "object_y", "object_z"]])
    return np.vstack(pts)


def _scene_bounds(points: NDArray[np.float64], extras: SceneExtras) -> tuple[list[float], ...]:
    """``(lower, upper)`` corners of the view, m (NED): everything drawn, with a margin.

    Each axis spans at least 1.2 m. The bottom of the view (largest z, where the grid is
    drawn) is the seabed when there is one, unless something drawn goes deeper.
    """
    lo = points.min(axis=0)
    hi = points.max(axis=0)
    for ob in extras.obstacles:
        lo = np.minimum(lo, ob.centre_m - ob.radius_m)
        hi = np.maximum(hi, ob.centre_m + ob.radius_m)
    deepest = float(hi[2])
    lo = lo - _MARGIN_M
    hi = hi + _MARGIN_M
    seabed = extras.seabed_z_m
    if seabed is not None:
        hi[2] = seabed if seabed >= deepest else hi[2]
        lo[2] = min(lo[2], seabed - _MARGIN_M)
    span = np.maximum(hi - lo, _MIN_SPAN_M)
    mid = (lo + hi) / 2.0
    lower, upper = mid - span / 2.0, mid + span / 2.0
    if seabed is not None:  # keep the floor where it is; grow the view upward
        lower[2], upper[2] = min(lo[2], hi[2] - _MIN_SPAN_M), hi[2]
    return [float(v) for v in lower], [float(v) for v in upper]


def _ordinal(k: int) -> str:
    suffix = "th" if 11 <= k % 100 <= 13 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def plot_thinning(results: Sequence[Result]) -> int:
    """The k of "every k-th row" that keeps the plots within :data:`MAX_PLOT_VALUES` (1: all)."""
    values = sum(len(r.log["t"]) * len(r.log.columns) for r in results)
    return max(1, math.ceil(values / MAX_PLOT_VALUES))


def _thinned(result: Result, every: int) -> Result:
    """``result`` with its log cut to every ``every``-th row and the last (the plots' rows)."""
    n = len(result.log["t"])
    rows = np.arange(0, n, every)
    if rows[-1] != n - 1:
        rows = np.append(rows, n - 1)
    return dataclasses.replace(result, log=Log(result.log.columns, result.log.data[rows]))


def _plotted(results: Sequence[Result]) -> tuple[list[Result], dict[str, Any] | None]:
    """The runs the plots draw (thinned when too long, with a warning) and the page's note."""
    every = plot_thinning(results)
    if every == 1:
        return list(results), None
    plotted = [_thinned(r, every) for r in results]
    logged = [len(r.log["t"]) for r in results]
    warnings.warn(
        UvmsWarning(
            f"replay: the plots show every {_ordinal(every)} of "
            f"{', '.join(f'{n:,}' for n in logged)} logged rows (a page holds at most "
            f"{MAX_PLOT_VALUES:,} log values; docs/replay.md); log.csv holds them all"
        ),
        stacklevel=4,
    )
    shown = [len(r.log["t"]) for r in plotted]
    return plotted, {"every": every, "logged_rows": logged, "shown_rows": shown}


def _json_safe(value: Any) -> Any:
    """Summary values as strict JSON: non-finite floats become ``None``."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(float(value)) else None
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_json_safe(v) for v in value]
    return str(value)


def _series(
    run: int, label: str, color: str, values: ArrayLike, dash: Sequence[int] = ()
) -> dict[str, Any]:
    return {
        "run": run,
        "label": label,
        "color": color,
        "dash": list(dash),
        "values": encode_array(values, "f64"),
    }


def _error_panels(results: Sequence[Result], labels: Sequence[str]) -> list[dict[str, Any]]:
    """Panels of task errors, in priority order: the components (one run) or the norm per run.

    A task whose error holds lengths and angles (a pose) gets two panels, one per unit: its
    position part in m (id ``task-<p>-position``) and its angle part in degrees
    (``task-<p>-angle``); any other task one panel (``task-<p>``). In a comparison the runs'
    curves differ in colour and dash, so overlapping curves stay visible.
    """
    first = results[0]
    panels = []
    what = "components σ_d − σ" if len(results) == 1 else "‖σ_d − σ‖ by method"
    for priority, spec in enumerate(first.mission.tasks, start=1):
        task = spec.task
        angular = np.array(_is_angular(task), dtype=bool)
        comps = list(task.components)
        groups = [("m", ~angular, "position"), ("deg", angular, "angle")]
        groups = [g for g in groups if g[1].any()]
        for unit, mask, part in groups:
            series = []
            idx = np.flatnonzero(mask)
            for r, result in enumerate(results):
                cols = [f"err_{task.name}_{comps[j]}" for j in idx]
                if not all(result.log.has(c) for c in cols):
                    continue
                errs = np.array(result.log[cols], dtype=float)
                if unit == "deg":
                    errs = np.degrees(errs)
                if len(results) == 1:
                    palette = XYZ_COLORS if len(idx) <= 3 else JOINT_COLORS
                    joint_names = result.mission.robot.joint_names
                    for k, j in enumerate(idx):
                        name = _component_label(comps[j], joint_names)
                        series.append(_series(r, name, palette[k % len(palette)], errs[:, k]))
                else:
                    color = METHOD_COLORS[r % len(METHOD_COLORS)]
                    dash = _RUN_DASHES[r % len(_RUN_DASHES)]
                    norm = np.linalg.norm(errs, axis=1)
                    series.append(_series(r, labels[r], color, norm, dash))
            split = len(groups) > 1
            name = f"{task.name} ({part})" if split else task.name
            panels.append(
                {
                    "id": f"task-{priority}" + (f"-{part}" if split else ""),
                    "kind": "error",
                    "task": task.name,
                    "title": f"{priority}. {name}: error {what}",
                    "unit": unit,
                    "series": series,
                }
            )
    return panels


def _activation_panel(results: Sequence[Result], labels: Sequence[str]) -> dict[str, Any]:
    series = []
    for r, result in enumerate(results):
        dash = _RUN_DASHES[r % len(_RUN_DASHES)]
        for i, spec in enumerate(result.mission.tasks):
            color = METHOD_COLORS[i % len(METHOD_COLORS)]
            for col in activation_columns(result, spec.task.name):
                name = f"{i + 1}. {spec.task.name}"
                if col.startswith("act_"):
                    name += f" [{col[len('act_' + spec.task.name) + 1 :]}]"
                if len(results) > 1:
                    name += f" ({labels[r]})"
                series.append(_series(r, name, color, result.log[col], dash))
    any_continuous = any(c.startswith("act_") for res in results for c in res.log.columns)
    return {
        "id": "activation",
        "kind": "activation",
        "title": "activation a of each task"
        + (" (act_* columns)" if any_continuous else " (active_*: 0 or 1)"),
        "unit": "",
        "series": series,
    }


def _limit_use(result: Result) -> list[tuple[str, NDArray[np.float64], list[str]]]:
    """Use of the joint position limits and of the velocity limits, per row (1 = at it)."""
    log = result.log
    robot = result.mission.robot
    n = robot.n_joints
    out: list[tuple[str, NDArray[np.float64], list[str]]] = []
    limits = np.asarray(robot.joint_limits, dtype=float)
    finite = np.all(np.isfinite(limits), axis=1) & (limits[:, 1] > limits[:, 0])
    if np.any(finite):
        idx = np.flatnonzero(finite)
        theta = log[[f"theta_{i + 1}" for i in idx]]
        mid = limits[idx].mean(axis=1)
        half = (limits[idx, 1] - limits[idx, 0]) / 2.0
        use = np.abs(theta - mid) / half
        names = [f"{robot.joint_names[i]} position" for i in idx]
        out.append(("joint position limits", use, names))
    vel = np.asarray(result.mission.velocity_limits, dtype=float)
    cols = ["u", "v", "w", "p", "q", "r"] + [f"dtheta_{i + 1}" for i in range(n)]
    ok = np.isfinite(vel) & (vel > 0)
    if np.any(ok):
        idx = np.flatnonzero(ok)
        zeta = log[[cols[i] for i in idx]]
        use = np.abs(zeta) / vel[idx]
        names = [f"{cols[i]} rate" if i < 6 else f"{robot.joint_names[i - 6]} rate" for i in idx]
        out.append(("velocity limits", use, names))
    return out


def _limits_panel(results: Sequence[Result], labels: Sequence[str]) -> dict[str, Any]:
    series = []
    for r, result in enumerate(results):
        for k, (what, use, names) in enumerate(_limit_use(result)):
            which = np.argmax(use, axis=1)
            color = (
                (VEHICLE_COLOR, GRASPER_COLOR)[k % 2]
                if len(results) == 1
                else METHOD_COLORS[r % len(METHOD_COLORS)]
            )
            dash = () if k == 0 else (7, 4)
            name = what if len(results) == 1 else f"{what} ({labels[r]})"
            item = _series(r, f"closest of the {name}", color, use.max(axis=1), dash)
            item["which"] = encode_array(which, "u8")
            item["names"] = names
            series.append(item)
    return {
        "id": "limits",
        "kind": "limits",
        "title": "how close the limits came: |θ − mid|/half-range and |ζ_i|/limit_i (1 = at it)",
        "unit": "",
        "series": series,
    }


def _events(results: Sequence[Result], labels: Sequence[str]) -> list[dict[str, Any]]:
    """Tasks switching on or off; one event for the runs in which it happens at one time."""
    found: dict[tuple[float, int, bool], list[int]] = {}
    for r, result in enumerate(results):
        t = result.log["t"]
        for i, spec in enumerate(result.mission.tasks):
            cols = activation_columns(result, spec.task.name)
            if not cols:
                continue
            level = np.max(np.atleast_2d(result.log[cols].T), axis=0)
            for time, on in switch_events(t, level):
                found.setdefault((time, i, on), []).append(r)
    names = [spec.task.name for spec in results[0].mission.tasks]
    events = []
    for (time, i, on), in_runs in sorted(found.items()):
        label = f"{i + 1}. {names[i]} switched {'on' if on else 'off'}"
        if len(results) > 1:
            label += (
                " ("
                + (
                    "all methods"
                    if len(in_runs) == len(results)
                    else ", ".join(labels[r] for r in in_runs)
                )
                + ")"
            )
        events.append({"runs": in_runs, "t": time, "label": label, "on": on})
    return events


# -- the payload -------------------------------------------------------------------------------


def replay_payload(
    results: Mapping[str, Result],
    *,
    extras: SceneExtras | None = None,
    vehicle_size_m: Sequence[float] | None = None,
    max_frames: int = DEFAULT_MAX_FRAMES,
) -> dict[str, Any]:
    """The JSON-ready data of a replay of one run or of several runs side by side.

    Args:
        results: Runs by label (a method name in a comparison). One run: its plots show each
            error component. Several: the runs share one timeline, their robots are drawn
            ghosted side by side, and the plots show each task's error norm per run. All runs
            must use robots with the same number of joints and the same task names.
        extras: Seabed, obstacles and camera cone to draw (:class:`SceneExtras`).
        vehicle_size_m: Drawn vehicle box: length (body x), width (body y), height (body z), m;
            default the robot file's ``[vehicle] size_m``.
        max_frames: Cap on display frames per run (>= 2); the plots keep every row.

    Returns:
        A dict of plain JSON values (arrays encoded by :func:`encode_array`).

    Raises:
        InputError: On no runs, an empty log, mismatched runs or a bad size or frame cap.
    """
    if not results:
        raise InputError("results: expected at least one run, got none")
    extras = SceneExtras() if extras is None else extras
    if not isinstance(extras, SceneExtras):
        raise InputError(f"extras: expected a SceneExtras or None, got {type(extras).__name__}")
    size = np.asarray(
        next(iter(results.values())).mission.robot.vehicle_size
        if vehicle_size_m is None
        else vehicle_size_m,
        dtype=float,
    )
    if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
        raise InputError(f"vehicle_size_m: expected 3 lengths > 0 m (x, y, z), got {size.tolist()}")
    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or max_frames < 2:
        raise InputError(f"max_frames: expected an integer >= 2, got {max_frames!r}")
    labels = [str(k) for k in results]
    runs = list(results.values())
    first = runs[0]
    names = [s.task.name for s in first.mission.tasks]
    for label, result in zip(labels, runs, strict=True):
        if len(result.log["t"]) < 1:
            raise InputError(f"results[{label!r}]: the log is empty")
        if [s.task.name for s in result.mission.tasks] != names:
            raise InputError(
                f"results[{label!r}]: tasks {[s.task.name for s in result.mission.tasks]} "
                f"differ from {names}; a comparison needs one task plan"
            )
        if result.mission.robot.n_joints != first.mission.robot.n_joints:
            raise InputError(f"results[{label!r}]: the robot has another number of joints")
    compare = len(runs) > 1
    plotted, thinning = _plotted(runs)
    run_items = []
    points = []
    for r, (label, result) in enumerate(zip(labels, runs, strict=True)):
        frames, arm = _display_frames(result, max_frames)
        points.append(_points_of(result, arm))
        run_items.append(
            {
                "label": label,
                "method": result.mission.method,
                "color": METHOD_COLORS[r % len(METHOD_COLORS)] if compare else VEHICLE_COLOR,
                "t": encode_array(plotted[r].log["t"], "f64"),
                "frames": frames,
                "summary": _json_safe(result.summary),
            }
        )
    lower, upper = _scene_bounds(np.vstack(points), extras)
    longest = max(range(len(runs)), key=lambda k: len(runs[k].log["t"]))
    m = first.mission
    compared = "simulation models" if len({r.mission.model for r in runs}) > 1 else "methods"
    title = (
        f"{m.name} — method '{m.method}', {m.robot.name}"
        if not compare
        else f"{m.name} — {compared} side by side: {', '.join(labels)} ({m.robot.name})"
    )
    return {
        "format": FORMAT,
        "title": title,
        "mission": m.name,
        "robot": m.robot.name,
        "description": m.description,
        "dt_s": float(m.dt),
        "steps": len(runs[longest].log["t"]) - 1,
        "thinning": thinning,
        "compare": compare,
        "master_run": longest,
        "scene": {
            "lower": lower,
            "upper": upper,
            "vehicle_size_m": [float(v) for v in size],
            "n_joints": int(m.robot.n_joints),
            "colors": {
                "vehicle": VEHICLE_COLOR,
                "grasper": GRASPER_COLOR,
                "object": OBJECT_COLOR,
                "axes": list(XYZ_COLORS),
            },
            "extras": {
                "seabed_z_m": extras.seabed_z_m,
                "obstacles": [
                    {"centre_m": [float(v) for v in o.centre_m], "radius_m": o.radius_m}
                    for o in extras.obstacles
                ],
                "camera": None
                if extras.camera is None
                else {
                    "position_in_body_m": [float(v) for v in extras.camera.position_in_body_m],
                    "axis_in_body": [float(v) for v in extras.camera.axis_in_body],
                    "half_angle_rad": extras.camera.half_angle_rad,
                    "range_m": extras.camera.range_m,
                },
            },
        },
        "runs": run_items,
        "plots": [
            *_error_panels(plotted, labels),
            _activation_panel(plotted, labels),
            _limits_panel(plotted, labels),
        ],
        "events": _events(runs, labels),
    }
