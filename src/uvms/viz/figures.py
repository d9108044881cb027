"""The paper's figures (Tang et al., section IV.B, Figs. 3-6) and method comparisons.

Everything here renders off-screen: figures are plain :class:`matplotlib.figure.Figure`
objects attached to an Agg canvas, never created through :mod:`matplotlib.pyplot`, so the
module imports and runs headless, leaves pyplot's global state alone and does not leak
figures. Every file is written atomically (rendered to a temporary file in the destination
folder, then moved into place: :func:`uvms.io.atomic.atomic_file`).

Units: the log holds metres, radians and seconds; plots show metres, degrees and seconds,
and every axis label says which.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from uvms._validation import FloatArray
from uvms.errors import InputError
from uvms.io.atomic import atomic_file as atomic_path
from uvms.model.rotations import rotation_from_euler
from uvms.tasks import (
    CameraView,
    GrasperPose,
    GrasperPosition,
    Heading,
    JointConfiguration,
    JointLimits,
    Manipulability,
    RollPitch,
    Task,
    Tilt,
    VehicleAttitude,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from uvms.simulation.result import Result

__all__ = [
    "DPI",
    "FIGURE_FILES",
    "MARGINS_FILE",
    "VEHICLE_SIZE_M",
    "compare_figure",
    "figure_margins",
    "mission_figures",
    "save_figure",
    "save_mission_figures",
    "vehicle_box_corners",
]

#: Resolution of saved PNGs, dots per inch.
DPI = 130
#: File names of the mission figures, by key of :func:`mission_figures`.
#: The margins figure, written with the others when the mission has inequality tasks.
MARGINS_FILE = "fig7_margins.png"
FIGURE_FILES: dict[str, str] = {
    "fig3_path": "fig3_path.png",
    "fig4_grasper": "fig4_grasper.png",
    "fig5_task_errors": "fig5_task_errors.png",
    "fig6_configuration": "fig6_configuration.png",
}
#: Drawn vehicle box: length (body x), width (body y), height (body z), m.
VEHICLE_SIZE_M = (0.8, 0.5, 0.3)

#: Colours of x, y, z (and of roll, pitch, yaw) components.
XYZ_COLORS = ("#1f77b4", "#d62728", "#2ca02c")
#: Colours of the joints, cycled.
JOINT_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")
#: Colours of the methods in :func:`compare_figure`, cycled.
METHOD_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b")
#: Line styles of the methods, cycled (overlapping curves stay visible).
METHOD_STYLES = ("-", "--", "-.", ":")
VEHICLE_COLOR = "#1f4e79"
GRASPER_COLOR = "#e07b00"
OBJECT_COLOR = "#c00000"
ASSIGN_COLOR = "#555555"

#: rcParams of the house style (typed loosely: matplotlib's stubs want literal keys).
_STYLE: Any = {
    "font.size": 9.5,
    "axes.titlesize": 10.5,
    "axes.titleweight": "bold",
    "axes.labelsize": 9.5,
    "axes.grid": True,
    "axes.axisbelow": True,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "grid.color": "#d9d9d9",
    "grid.linewidth": 0.6,
    "grid.linestyle": "-",
    "legend.fontsize": 8.5,
    "legend.framealpha": 0.9,
    "legend.edgecolor": "#cccccc",
    "lines.linewidth": 1.6,
    "figure.facecolor": "white",
    "savefig.facecolor": "white",
    "figure.titlesize": 12,
    "figure.titleweight": "bold",
    "axes.formatter.useoffset": False,
}

TIME_LABEL = "time t (s)"


# -- infrastructure --------------------------------------------------------------------------


@contextmanager
def style() -> Iterator[None]:
    """The house style of every uvms figure (a :func:`matplotlib.rc_context`)."""
    with mpl.rc_context(_STYLE):
        yield


def new_figure(width_in: float, height_in: float) -> Figure:
    """A figure of the given size (inches) on an off-screen Agg canvas, constrained layout."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | Path, dpi: int = DPI) -> Path:
    """Save ``fig`` as a PNG at ``path`` atomically.

    Args:
        fig: The figure.
        path: Destination file (``.png``).
        dpi: Resolution, dots per inch.

    Returns:
        The destination path.
    """
    final = Path(path)
    with atomic_path(final) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png", bbox_inches="tight", pad_inches=0.08)
    return final


# -- log helpers -----------------------------------------------------------------------------


def _is_angular(task: Task) -> list[bool]:
    """Which components of ``task``'s error are angles (joint angles count as angles)."""
    if isinstance(task, JointConfiguration):
        return [True] * len(task.components)
    flags = list(task.angular)
    if len(flags) != len(task.components):
        return [False] * len(task.components)
    return flags


def _find_task(result: Result, kinds: Sequence[type[Task]]) -> Task | None:
    """The first task of the plan that is an instance of one of ``kinds`` (by priority)."""
    for kind in kinds:
        for spec in result.mission.tasks:
            if isinstance(spec.task, kind):
                return spec.task
    return None


def _task_errors(result: Result, task: Task, components: Sequence[str]) -> FloatArray:
    """(steps+1, len(components)) error columns of ``task`` (log units: m, rad)."""
    return result.log[[f"err_{task.name}_{c}" for c in components]]


def _assigned_at(result: Result, task: Task) -> float | None:
    """When ``task`` was assigned, s (``None`` if never); from the summary, else the log."""
    at = result.summary.get("assigned_at_s", {})
    if isinstance(at, Mapping) and task.name in at:
        value = at[task.name]
        return None if value is None else float(value)
    column = f"active_{task.name}"
    if not result.log.has(column):
        return None
    on = np.flatnonzero(result.log[column] > 0.5)
    return float(result.log["t"][on[0]]) if on.size else None


def _component_label(name: str, robot_joint_names: Sequence[str] | None = None) -> str:
    """A legend label for an error component (``theta_2`` -> ``θ2 (shoulder)``)."""
    if name.startswith("theta_") and name[6:].isdigit():
        i = int(name[6:])
        label = f"θ{i}"
        if robot_joint_names and i <= len(robot_joint_names):
            joint = robot_joint_names[i - 1]
            if joint != name:
                label += f" ({joint})"
        return label
    return {"roll": "roll φ", "pitch": "pitch θ", "yaw": "yaw ψ"}.get(name, name)


def _not_in_mission(ax: Axes, what: str) -> None:
    ax.text(
        0.5,
        0.5,
        f"{what}:\nnot in this mission",
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=10,
        color="#777777",
        style="italic",
    )
    ax.set_yticks([])


def _mark_assignment(ax: Axes, t_assigned: float | None, label: str | None) -> None:
    if t_assigned is None or t_assigned <= 0.0:
        return
    ax.axvline(t_assigned, color=ASSIGN_COLOR, linestyle=":", linewidth=1.3, label=label)


def _time_axis(ax: Axes, t: FloatArray) -> None:
    ax.set_xlim(float(t[0]), float(t[-1]))
    ax.set_xlabel(TIME_LABEL)


def _mission_title(result: Result) -> str:
    m = result.mission
    return f"{m.name} — method '{m.method}', {m.robot.name}"


# -- the scene (Fig. 3, snapshots, replay) ---------------------------------------------------


def vehicle_box_corners(
    position: FloatArray, rpy: FloatArray, size: ArrayLike = VEHICLE_SIZE_M
) -> FloatArray:
    """(8, 3) corners of the drawn vehicle box in the world frame, m.

    The box is centred on the body origin and aligned with the body axes,
    ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (CONVENTIONS.md).

    Args:
        position: (3,) body origin in the world frame (NED), m.
        rpy: (3,) roll, pitch, yaw, rad.
        size: Length (body x), width (body y), height (body z), m.
    """
    half = np.asarray(size, dtype=float) / 2.0
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    R = rotation_from_euler(np.asarray(rpy, dtype=float))
    return np.asarray(position, dtype=float) + (signs * half) @ R.T


#: Faces of the box as corner indices (corners ordered as in :func:`vehicle_box_corners`).
_BOX_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))


def box_faces(corners: FloatArray) -> list[FloatArray]:
    """The six faces of a box given by :func:`vehicle_box_corners`, each (4, 3), m."""
    return [corners[list(face)] for face in _BOX_FACES]


def nose_segment(
    position: FloatArray, rpy: FloatArray, length: float, size: ArrayLike = VEHICLE_SIZE_M
) -> FloatArray:
    """(2, 3) segment from the box's front face forward along body x, m (shows heading);
    ``size`` is the box's (length, width, height), m."""
    R = rotation_from_euler(np.asarray(rpy, dtype=float))
    p = np.asarray(position, dtype=float)
    front = float(np.asarray(size, dtype=float)[0]) / 2.0
    return np.array([p + R[:, 0] * front, p + R[:, 0] * (front + length)])


def scene_limits(result: Result, margin: float = 0.45) -> tuple[FloatArray, FloatArray]:
    """Axis limits holding the whole run (vehicle, arm, object) with equal scales.

    Returns:
        ``(lower, upper)``, each (3,), m. Every axis spans at least 1.2 m.
    """
    log = result.log
    pts = [
        log[["x", "y", "z"]],
        log[["grasper_x", "grasper_y", "grasper_z"]],
        result.mission.object_position[None, :],
    ]
    allp = np.vstack(pts)
    lo = allp.min(axis=0) - margin
    hi = allp.max(axis=0) + margin
    span = np.maximum(hi - lo, 1.2)
    mid = (lo + hi) / 2.0
    return mid - span / 2.0, mid + span / 2.0


def setup_scene_axes(ax: Any, lower: FloatArray, upper: FloatArray, zoom: float = 1.0) -> None:
    """Label a 3-D axes in the world frame (NED, z drawn downward) with equal scales.

    Args:
        ax: A 3-D axes.
        lower: (3,) lower axis limits, m.
        upper: (3,) upper axis limits, m.
        zoom: Scale of the drawn box inside the axes (matplotlib ``set_box_aspect``).
    """
    ax.set_xlim(lower[0], upper[0])
    ax.set_ylim(lower[1], upper[1])
    ax.set_zlim(lower[2], upper[2])
    # NED is right-handed; matplotlib draws a right-handed triad with z up. Inverting z alone
    # would show a mirror image, so y is inverted too: (x, y, z) -> (x, -y, -z) is a rotation
    # by 180 deg about x, and the scene is the true world seen from another side.
    ax.invert_zaxis()
    ax.invert_yaxis()
    ax.set_box_aspect(tuple(upper - lower), zoom=zoom)
    ax.set_xlabel("x (m, north)", labelpad=4)
    ax.set_ylabel("y (m, east)", labelpad=4)
    ax.set_zlabel("z (m, down)", labelpad=2)
    ax.view_init(elev=24, azim=-128)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.pane.set_facecolor((0.97, 0.97, 0.98, 1.0))
        axis.pane.set_edgecolor("#cccccc")
        axis._axinfo["grid"]["color"] = "#dddddd"
        axis._axinfo["grid"]["linewidth"] = 0.6
    ax.tick_params(labelsize=8, pad=1)


def draw_robot(
    ax: Any, result: Result, index: int, color: str, alpha: float, label: str | None = None
) -> tuple[Any, Any, Any]:
    """Draw the vehicle box, its heading mark and the arm at log row ``index``.

    Returns:
        ``(box, nose, arm)``: the Poly3DCollection and the two Line3D artists.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    robot = result.mission.robot
    q = _q_at(result, index)
    corners = vehicle_box_corners(q[:3], q[3:6], robot.vehicle_size)
    box = Poly3DCollection(
        box_faces(corners), facecolor=color, edgecolor=color, linewidths=0.8, alpha=alpha
    )
    box.set_facecolor((*mpl.colors.to_rgb(color), alpha))
    box.set_edgecolor((*mpl.colors.to_rgb(color), min(1.0, alpha + 0.55)))
    ax.add_collection3d(box)
    nose = nose_segment(q[:3], q[3:6], 0.25, robot.vehicle_size)
    (nose_line,) = ax.plot(nose[:, 0], nose[:, 1], nose[:, 2], color=color, linewidth=2.2)
    pts = robot.frames_in_world(q)
    (arm,) = ax.plot(
        pts[:, 0],
        pts[:, 1],
        pts[:, 2],
        color="#333333",
        linewidth=2.2,
        marker="o",
        markersize=3.2,
        markerfacecolor=color,
        label=label,
    )
    return box, nose_line, arm


def draw_object(ax: Any, position: FloatArray, size: float, label: str) -> None:
    """Mark the object (a star) at ``position`` (world frame, m) on a 3-D axes."""
    ax.scatter(
        [position[0]],
        [position[1]],
        [position[2]],
        marker="*",
        s=size,
        color=OBJECT_COLOR,
        edgecolor="black",
        linewidths=0.6,
        depthshade=False,
        zorder=10,
        label=label,
    )


def _q_at(result: Result, index: int) -> FloatArray:
    robot = result.mission.robot
    cols = ["x", "y", "z", "roll", "pitch", "yaw"]
    cols += [f"theta_{i + 1}" for i in range(robot.n_joints)]
    return np.asarray(result.log[cols][index], dtype=float)


# -- the mission figures ---------------------------------------------------------------------


def figure_path(result: Result) -> Figure:
    """Fig. 3: the paths of the vehicle origin and the grasper, with the start and end states.

    The world frame is NED; the z axis is drawn increasing downward. The vehicle is drawn as
    a 0.8 x 0.5 x 0.3 m box aligned with its attitude, the arm as a polyline through its frame
    origins (:meth:`uvms.model.robot.Robot.frames_in_world`).
    """
    log = result.log
    fig = new_figure(7.6, 6.4)
    ax: Any = fig.add_subplot(projection="3d")
    lower, upper = scene_limits(result)
    setup_scene_axes(ax, lower, upper, zoom=1.08)
    veh = log[["x", "y", "z"]]
    gr = log[["grasper_x", "grasper_y", "grasper_z"]]
    ax.plot(
        veh[:, 0],
        veh[:, 1],
        veh[:, 2],
        color=VEHICLE_COLOR,
        linewidth=1.8,
        label="vehicle origin path",
    )
    ax.plot(gr[:, 0], gr[:, 1], gr[:, 2], color=GRASPER_COLOR, linewidth=1.8, label="grasper path")
    draw_robot(ax, result, 0, "#7f8c8d", 0.18, label="vehicle + arm at start (t = 0 s)")
    draw_robot(
        ax,
        result,
        -1,
        VEHICLE_COLOR,
        0.16,
        label=f"vehicle + arm at end (t = {float(log['t'][-1]):.1f} s)",
    )
    obj = result.mission.object_position
    draw_object(ax, obj, 220, f"object ({obj[0]:g}, {obj[1]:g}, {obj[2]:g}) m")
    # Drop lines to the "floor" of the plot make the depth of the two ends readable.
    floor = upper[2]
    for p, c in ((veh[0], "#7f8c8d"), (veh[-1], VEHICLE_COLOR), (obj, OBJECT_COLOR)):
        ax.plot([p[0], p[0]], [p[1], p[1]], [p[2], floor], color=c, linewidth=0.8, linestyle=":")
    ax.plot(
        veh[:, 0],
        veh[:, 1],
        np.full(len(veh), floor),
        color=VEHICLE_COLOR,
        linewidth=0.8,
        alpha=0.35,
    )
    ax.plot(
        gr[:, 0],
        gr[:, 1],
        np.full(len(gr), floor),
        color=GRASPER_COLOR,
        linewidth=0.8,
        alpha=0.35,
        label="paths projected on the floor",
    )
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, 1.0), fontsize=8)
    ax.set_title("Fig. 3 — Motion path and start/end states (world frame, NED)")
    fig.suptitle(_mission_title(result), fontsize=9, fontweight="normal", color="#555555")
    return fig


def figure_grasper(result: Result) -> Figure:
    """Fig. 4: the grasper position x, y, z vs time, the object's coordinates dashed."""
    log = result.log
    t = log["t"]
    gr = log[["grasper_x", "grasper_y", "grasper_z"]]
    obj = result.mission.object_position
    fig = new_figure(7.6, 4.4)
    ax = fig.add_subplot()
    for i, (axis, color) in enumerate(zip("xyz", XYZ_COLORS, strict=True)):
        ax.plot(t, gr[:, i], color=color, label=f"grasper {axis}")
        ax.axhline(
            obj[i],
            color=color,
            linestyle="--",
            linewidth=1.1,
            alpha=0.85,
            label=f"object {axis} = {obj[i]:g} m",
        )
    settle = result.summary.get("position_settle_time_s")
    if isinstance(settle, int | float):
        ax.axvline(
            settle,
            color=ASSIGN_COLOR,
            linestyle=":",
            linewidth=1.3,
            label=f"within {result.mission.success_tolerance_m * 100:g} cm from {settle:.2f} s",
        )
    _time_axis(ax, t)
    ax.set_ylabel("grasper position, world frame (m)")
    ax.set_title("Fig. 4 — End grasper position")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle(_mission_title(result), fontsize=9, fontweight="normal", color="#555555")
    return fig


@dataclass(frozen=True)
class _Panel:
    title: str
    what: str
    kinds: tuple[tuple[type[Task], tuple[str, ...] | None], ...]
    angular: bool


_FIG5_PANELS = (
    _Panel(
        "(a) Error of yaw", "heading task", ((Heading, None), (VehicleAttitude, ("yaw",))), True
    ),
    _Panel(
        "(b) Errors of end grasper position",
        "grasper position task",
        ((GrasperPosition, None), (GrasperPose, ("x", "y", "z"))),
        False,
    ),
    _Panel(
        "(c) Errors of roll and pitch",
        "roll-pitch task",
        ((RollPitch, None), (VehicleAttitude, ("roll", "pitch"))),
        True,
    ),
    _Panel(
        "(d) Errors of joint angles",
        "joint configuration task",
        ((JointConfiguration, None),),
        True,
    ),
)


def _panel_task(result: Result, panel: _Panel) -> tuple[Task, list[str]] | None:
    for kind, comps in panel.kinds:
        task = _find_task(result, [kind])
        if task is None:
            continue
        components = list(task.components if comps is None else comps)
        if all(result.log.has(f"err_{task.name}_{c}") for c in components):
            return task, components
    return None


#: The task types of the paper's plan: a mission of exactly these gets the paper's layout.
_PAPER_PLAN = {Heading, GrasperPosition, RollPitch, JointConfiguration}


def _has_paper_plan(result: Result) -> bool:
    """Whether the mission's plan is the paper's four equality tasks, one of each type."""
    tasks = [spec.task for spec in result.mission.tasks]
    return (
        len(tasks) == len(_PAPER_PLAN)
        and {type(task) for task in tasks} == _PAPER_PLAN
        and all(task.bounds is None for task in tasks)
    )


def figure_task_errors(result: Result) -> Figure:
    """Fig. 5: the errors ``sigma_d - sigma`` of the mission's tasks.

    A mission whose plan is the paper's (one heading, grasper position, roll-pitch and joint
    configuration task, all equalities) gets the paper's four panels: (a) yaw, (b) grasper
    position, (c) roll and pitch, (d) joint angles, and a dotted vertical line where the joint
    configuration task (and any other task assigned after the start) was assigned. Any other
    plan gets one panel per task, by priority (:func:`figure_task_errors_per_task`). Degrees
    for angles, metres for positions.
    """
    if not _has_paper_plan(result):
        return figure_task_errors_per_task(result)
    log = result.log
    t = log["t"]
    robot = result.mission.robot
    fig = new_figure(10.0, 6.8)
    axes = fig.subplots(2, 2, sharex=True)
    joint = _find_task(result, [JointConfiguration])
    t_joint = _assigned_at(result, joint) if joint is not None else None
    for ax, panel in zip(axes.flat, _FIG5_PANELS, strict=True):
        unit = "deg" if panel.angular else "m"
        found = _panel_task(result, panel)
        ax.set_title(panel.title, loc="left")
        ax.set_ylabel(f"error ({unit})")
        _time_axis(ax, t)
        if found is None:
            _not_in_mission(ax, panel.what)
            ax.set_xlabel(TIME_LABEL)
            continue
        task, components = found
        err = _task_errors(result, task, components)
        if panel.angular:
            err = np.degrees(err)
        colors: tuple[str, ...] = (
            JOINT_COLORS if isinstance(task, JointConfiguration) else XYZ_COLORS
        )
        if panel.title.startswith("(c)"):
            colors = XYZ_COLORS[:2]
        for i, comp in enumerate(components):
            ax.plot(
                t,
                err[:, i],
                color=colors[i % len(colors)],
                label=_component_label(comp, robot.joint_names),
            )
        ax.axhline(0.0, color="black", linewidth=0.6, alpha=0.5)
        own = _assigned_at(result, task)
        if own is not None and own > 0 and task is not joint:
            _mark_assignment(ax, own, f"{task.name} assigned ({own:.2f} s)")
        if joint is not None and t_joint is not None:
            _mark_assignment(ax, t_joint, f"joint task assigned ({t_joint:.2f} s)")
        ax.legend(loc="best")
    for ax in axes[0]:
        ax.set_xlabel("")
    fig.suptitle("Fig. 5 — Errors of tasks  (σ_d − σ)")
    return fig


def figure_task_errors_per_task(result: Result) -> Figure:
    """Fig. 5 for any plan: one panel per task, by priority (a task mixing metres and degrees,
    ``grasper_pose``, gets one panel per unit), each component's error ``sigma_d - sigma`` in
    the file's units (m, deg, m^3) against time, or for an inequality task its margins
    (positive inside the bounds); a dotted line marks a task assigned after the start."""
    from uvms.simulation.summary import row_units

    log = result.log
    t = log["t"]
    robot = result.mission.robot
    panels: list[tuple[int, Task, str, list[int]]] = []
    for priority, spec in enumerate(result.mission.tasks, start=1):
        units = row_units(spec.task)
        for unit in dict.fromkeys(units):  # in order of first appearance
            rows = [r for r, u in enumerate(units) if u == unit]
            panels.append((priority, spec.task, unit, rows))
    ncols = 1 if len(panels) == 1 else 2
    nrows = math.ceil(len(panels) / ncols)
    fig = new_figure(10.0, 3.1 * nrows + 0.6)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, squeeze=False)).ravel()
    for k, (ax, (priority, task, unit, rows)) in enumerate(zip(axes, panels, strict=False)):
        inequality = task.bounds is not None
        prefix = "margin" if inequality else "err"
        comps = [task.components[r] for r in rows]
        values = log[[f"{prefix}_{task.name}_{c}" for c in comps]]
        if unit == "deg":
            values = np.degrees(values)
        colors = JOINT_COLORS if isinstance(task, JointConfiguration) else XYZ_COLORS
        for i, comp in enumerate(comps):
            ax.plot(
                t,
                values[:, i],
                color=colors[i % len(colors)],
                label=_component_label(comp, robot.joint_names),
            )
        ax.axhline(0.0, color="black", linewidth=0.6, alpha=0.5)
        own = _assigned_at(result, task)
        if own is not None and own > 0:
            _mark_assignment(ax, own, f"assigned ({own:.2f} s)")
        split = len(set(row_units(task))) > 1
        what = f"{task.name} ({unit})" if split else task.name
        kind = "margins" if inequality else "errors"
        ax.set_title(f"({chr(ord('a') + k)}) {priority}. {kind} of {what}", loc="left")
        shown = "m³" if unit == "m3" else unit
        ax.set_ylabel(f"{'margin' if inequality else 'error'} ({shown})")
        _time_axis(ax, t)
        if k + ncols < len(panels):
            ax.set_xlabel("")
        ax.legend(loc="best")
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    fig.suptitle("Fig. 5 — Errors of tasks  (σ_d − σ)")
    return fig


def figure_configuration(result: Result) -> Figure:
    """Fig. 6: (a) vehicle position, m; (b) vehicle orientation, deg; (c) joints, deg, with
    the joint targets dashed (and the heading target dashed in (b))."""
    log = result.log
    t = log["t"]
    robot = result.mission.robot
    fig = new_figure(8.4, 8.6)
    axes = fig.subplots(3, 1, sharex=True)
    ax = axes[0]
    pos = log[["x", "y", "z"]]
    for i, (axis, color) in enumerate(zip("xyz", XYZ_COLORS, strict=True)):
        ax.plot(t, pos[:, i], color=color, label=axis)
    ax.set_ylabel("position (m)")
    ax.set_title("(a) Vehicle position, world frame (NED)", loc="left")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))

    ax = axes[1]
    rpy = np.degrees(log[["roll", "pitch", "yaw"]])
    for i, (name, color) in enumerate(zip(("roll", "pitch", "yaw"), XYZ_COLORS, strict=True)):
        ax.plot(t, rpy[:, i], color=color, label=_component_label(name))
    heading = _find_task(result, [Heading])
    if heading is not None:
        target = math.degrees(float(heading.target[0]))
        ax.axhline(
            target,
            color=XYZ_COLORS[2],
            linestyle="--",
            linewidth=1.1,
            label=f"yaw target {target:.1f}°",
        )
    ax.set_ylabel("orientation (deg)")
    ax.set_title("(b) Vehicle orientation (ZYX Euler angles)", loc="left")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))

    ax = axes[2]
    n = robot.n_joints
    joints = np.degrees(log[[f"theta_{i + 1}" for i in range(n)]])
    jtask = _find_task(result, [JointConfiguration])
    for i in range(n):
        color = JOINT_COLORS[i % len(JOINT_COLORS)]
        ax.plot(
            t,
            joints[:, i],
            color=color,
            label=_component_label(f"theta_{i + 1}", robot.joint_names),
        )
    if jtask is not None and jtask.dim == n:
        targets = np.degrees(jtask.target)
        for i in range(n):
            color = JOINT_COLORS[i % len(JOINT_COLORS)]
            ax.axhline(
                targets[i],
                color=color,
                linestyle="--",
                linewidth=1.1,
                alpha=0.85,
                label="targets" if i == 0 else None,
            )
        t_joint = _assigned_at(result, jtask)
        _mark_assignment(
            ax, t_joint, None if t_joint is None else f"joint task assigned ({t_joint:.2f} s)"
        )
    ax.set_ylabel("joint angle (deg)")
    ax.set_title("(c) Joint positions", loc="left")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))
    _time_axis(axes[2], t)
    for a in axes[:2]:
        a.set_xlabel("")
    fig.suptitle("Fig. 6 — System configuration")
    return fig


def _margin_angular(task: Task) -> list[bool]:
    """Which margins of an inequality task are angles (shown in deg).

    ``Task.angular`` marks the wrapped angles; joint angles, the tilt and the camera's angle
    are angles too, not wrapped.
    """
    if isinstance(task, JointLimits | Tilt | CameraView):
        return [True] * len(task.components)
    return _is_angular(task)


def figure_margins(result: Result) -> Figure:
    """The margin of every inequality task to its bounds over time (one panel per task).

    A margin is the signed distance to the nearest bound (``margin_<task>_<component>``):
    positive inside the set, 0 on a bound, negative = violated. Each panel shades the violated
    side and draws the buffer ``b`` (dashed), inside which a row acts. Angles in deg, lengths
    in m, the manipulability in m^3.

    Args:
        result: A run whose mission has at least one inequality task.

    Raises:
        InputError: If the mission has no inequality task.
    """
    tasks = [s.task for s in result.mission.tasks if s.task.is_inequality]
    if not tasks:
        raise InputError(f"figure_margins: mission {result.mission.name!r} has no inequality task")
    t = result.log["t"]
    joint_names = result.mission.robot.joint_names
    fig = new_figure(8.4, 1.7 * len(tasks) + 0.9)
    axes = fig.subplots(len(tasks), 1, sharex=True, squeeze=False)[:, 0]
    for ax, task in zip(axes, tasks, strict=True):
        flags = _margin_angular(task)
        bounds = task.bounds
        assert bounds is not None  # an inequality
        lower, upper, buffer = bounds
        unit = "deg" if all(flags) else ("m³" if isinstance(task, Manipulability) else "m")
        shown = 0
        for k, (comp, angular) in enumerate(zip(task.components, flags, strict=True)):
            if not (np.isfinite(lower[k]) or np.isfinite(upper[k])):
                continue
            scale = math.degrees(1.0) if angular else 1.0
            margin = result.log[f"margin_{task.name}_{comp}"] * scale
            colour = JOINT_COLORS[k % len(JOINT_COLORS)]
            ax.plot(
                t, margin, color=colour, linewidth=1.4, label=_component_label(comp, joint_names)
            )
            ax.axhline(buffer[k] * scale, color=colour, linestyle="--", linewidth=0.8)
            shown += 1
        ax.axhline(0.0, color="#000000", linewidth=0.9)
        bottom, top = ax.get_ylim()
        ax.set_ylim(min(bottom, -0.05 * max(abs(top), 1e-9)), top)
        ax.axhspan(ax.get_ylim()[0], 0.0, color="#c00000", alpha=0.08, linewidth=0)
        ax.set_ylabel(f"margin ({unit})")
        low = float(result.summary.get("min_margin", {}).get(task.name, np.nan) or np.nan)
        title = (
            f"{task.name}: min margin {low * (math.degrees(1.0) if all(flags) else 1.0):.3g} {unit}"
        )
        ax.set_title(title, fontsize=9, loc="left")
        if shown:
            ax.legend(loc="upper right", fontsize=7, ncol=min(shown, 4))
        _time_axis(ax, t)
    for ax in axes[:-1]:
        ax.set_xlabel("")
    fig.suptitle("Margins to the limits (dashed: buffer; below 0: violated)")
    return fig


_FIGURES: dict[str, Callable[[Result], Figure]] = {
    "fig3_path": figure_path,
    "fig4_grasper": figure_grasper,
    "fig5_task_errors": figure_task_errors,
    "fig6_configuration": figure_configuration,
}


def mission_figures(result: Result) -> dict[str, Figure]:
    """Build the paper's Figs. 3-6 for a run, without saving them.

    Args:
        result: A run of :func:`uvms.simulate`.

    Returns:
        Figures keyed as :data:`FIGURE_FILES` (``fig3_path``, ``fig4_grasper``,
        ``fig5_task_errors``, ``fig6_configuration``).
    """
    with style():
        return {key: build(result) for key, build in _FIGURES.items()}


def save_mission_figures(result: Result, folder: str | Path) -> list[Path]:
    """Write the paper's Figs. 3-6 for a run as PNGs into ``folder`` (created if needed).

    Files: ``fig3_path.png`` (3-D paths, start and end states), ``fig4_grasper.png``
    (grasper position vs time), ``fig5_task_errors.png`` (the four tasks' errors) and
    ``fig6_configuration.png`` (vehicle position, orientation, joints); and, when the mission
    has inequality tasks, ``fig7_margins.png`` (:func:`figure_margins`). Each is written
    atomically.

    Args:
        result: A run of :func:`uvms.simulate`.
        folder: Output folder.

    Returns:
        The paths written, in the order above.
    """
    out = Path(folder)
    paths = []
    with style():
        for key, build in _FIGURES.items():
            fig = build(result)
            paths.append(save_figure(fig, out / FIGURE_FILES[key]))
        if any(s.task.is_inequality for s in result.mission.tasks):
            paths.append(save_figure(figure_margins(result), out / MARGINS_FILE))
    return paths


# -- comparison of methods -------------------------------------------------------------------


def _error_groups(task: Task) -> list[tuple[str, list[str], bool]]:
    """Split a task's components by unit: ``[(label, components, angular)]``."""
    flags = _is_angular(task)
    comps = list(task.components)
    lin = [c for c, a in zip(comps, flags, strict=True) if not a]
    ang = [c for c, a in zip(comps, flags, strict=True) if a]
    if lin and ang:
        return [(f"{task.name} (position)", lin, False), (f"{task.name} (orientation)", ang, True)]
    return [(task.name, comps, bool(ang))]


def _mark_stop(ax: Any, res: Result, shown: FloatArray, color: str, run_label: str) -> None:
    """Mark where a run that stopped early ends: a cross at its last value and a dotted line
    at its stop time, in the run's colour (gid ``"stopped:<label>"``)."""
    stopped = res.summary.get("aborted_at_s")
    if stopped is None:
        return
    ax.axvline(stopped, color=color, linestyle=":", linewidth=1.2, gid=f"stopped:{run_label}")
    finite = np.flatnonzero(np.isfinite(shown))
    if finite.size:
        last = int(finite[-1])
        ax.plot(
            res.log["t"][last],
            shown[last],
            marker="x",
            markersize=9,
            markeredgewidth=2,
            color=color,
            linestyle="none",
            gid=f"stopped:{run_label}",
        )


def compare_figure(results: Mapping[str, Result], path: str | Path) -> Path:
    """Overlay the task-error norms of several runs of one mission (e.g. one per method).

    One panel per task (a task mixing metres and radians gets one panel per unit): the
    Euclidean norm of the task's error, in m or deg, vs time, while the task is assigned. A
    run that stopped early (``aborted_at_s`` in its summary) is marked where it stopped: a
    dotted line at that time and a cross at its last value, and "(stopped at t s)" after its
    label in the legend.
    The y axis is logarithmic when the errors span more than two decades. Written atomically.

    Args:
        results: Runs keyed by the label to show (usually the method name).
        path: Destination PNG.

    Returns:
        ``path``.

    Raises:
        InputError: If ``results`` is empty.
    """
    from uvms.errors import InputError

    if not results:
        raise InputError("compare_figure: expected at least one result, got none")
    # Panels: the tasks of every run, in the order of the first plan they appear in.
    panels: list[tuple[str, str, str, list[str], bool]] = []
    seen: set[str] = set()
    for res in results.values():
        for priority, spec in enumerate(res.mission.tasks, start=1):
            for label, comps, angular in _error_groups(spec.task):
                if label not in seen:
                    seen.add(label)
                    what = ", ".join(comps) if len(comps) <= 3 else f"{len(comps)} components"
                    title = f"{priority}. {label} [{what}]"
                    panels.append((label, title, spec.task.name, comps, angular))
    ncols = 1 if len(panels) == 1 else 2
    nrows = math.ceil(len(panels) / ncols)
    with style():
        fig = new_figure(5.2 * ncols + 0.6, 2.9 * nrows + 0.9)
        axes = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, squeeze=False)).ravel()
        handles: dict[str, Any] = {}
        t_end = max(float(r.log["t"][-1]) for r in results.values())
        t_start = min(float(r.log["t"][0]) for r in results.values())
        for ax, (_label, title, task_name, comps, angular) in zip(axes, panels, strict=False):
            unit = "deg" if angular else "m"
            peaks: list[float] = []
            floors: list[float] = []
            zero_runs: list[str] = []
            for k, (run_label, res) in enumerate(results.items()):
                color = METHOD_COLORS[k % len(METHOD_COLORS)]
                cols = [f"err_{task_name}_{c}" for c in comps]
                if not all(res.log.has(c) for c in cols):
                    continue
                err = res.log[cols]
                norm = np.linalg.norm(np.degrees(err) if angular else err, axis=1)
                active = (
                    res.log[f"active_{task_name}"] > 0.5
                    if res.log.has(f"active_{task_name}")
                    else np.ones(norm.shape, dtype=bool)
                )
                shown = np.where(active, norm, np.nan)
                (line,) = ax.plot(
                    res.log["t"],
                    shown,
                    color=color,
                    linewidth=1.6,
                    linestyle=METHOD_STYLES[k % len(METHOD_STYLES)],
                    alpha=0.9,
                    label=run_label,
                )
                stopped = res.summary.get("aborted_at_s")
                legend = (
                    run_label if stopped is None else f"{run_label} (stopped at {stopped:.4g} s)"
                )
                handles.setdefault(legend, line)
                _mark_stop(ax, res, shown, color, run_label)
                pos = shown[np.isfinite(shown) & (shown > 0)]
                if pos.size:
                    peaks.append(float(pos.max()))
                    floors.append(float(np.percentile(pos, 2)))
                elif np.any(np.isfinite(shown)):
                    zero_runs.append(run_label)
            if peaks and floors and max(peaks) / max(min(floors), 1e-300) > 100.0:
                top = max(peaks)
                ax.set_yscale("log")
                ax.set_ylim(max(min(floors) / 3.0, top * 1e-9), top * 3.0)
                if zero_runs:
                    ax.text(
                        0.98,
                        0.04,
                        f"exactly 0 throughout (not drawn on a log scale): {', '.join(zero_runs)}",
                        transform=ax.transAxes,
                        ha="right",
                        va="bottom",
                        fontsize=8,
                        color="#555555",
                        style="italic",
                    )
            ax.set_title(title, loc="left")
            ax.set_ylabel(f"error norm ({unit})")
            ax.set_xlim(t_start, t_end)
            ax.set_xlabel(TIME_LABEL)
        for i, ax in enumerate(axes):
            if i >= len(panels):
                ax.set_visible(False)
            elif i + ncols < len(panels):
                ax.set_xlabel("")
                ax.tick_params(labelbottom=False)
        names = sorted({r.mission.name for r in results.values()})
        fig.suptitle(f"Task error norms ‖σ_d − σ‖ by method — {', '.join(names)}")
        fig.legend(
            list(handles.values()),
            list(handles.keys()),
            loc="outside lower center",
            ncol=min(len(handles), 6),
            title="method",
        )
        return save_figure(fig, path)
