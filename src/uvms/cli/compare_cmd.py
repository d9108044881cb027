"""``uvms compare [MISSION]``: run one mission under every priority method, side by side."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import click
import numpy as np

from uvms.cli.compile_notice import ensure_compiled
from uvms.cli.main import default_folder
from uvms.cli.run_cmd import check_log_memory
from uvms.control.engines import BACKENDS
from uvms.control.priority import METHODS
from uvms.io.atomic import OutputFolder
from uvms.simulation.mission import LONG_MISSION_STEPS, load_mission
from uvms.simulation.result import Result
from uvms.simulation.simulate import simulate

COLUMNS: tuple[tuple[str, str], ...] = (
    ("method", "method"),
    ("outcome", "outcome"),
    ("yaw_settle_time_s", "yaw settle (s)"),
    ("position_settle_time_s", "grasper settle (s)"),
    ("final_grasper_error_m", "final grasper error (m)"),
    ("max_abs_roll_deg", "max abs roll (deg)"),
    ("max_abs_pitch_deg", "max abs pitch (deg)"),
    ("max_final_joint_error_deg", "max final joint error (deg)"),
    ("max_zeta_norm", "max norm of zeta"),
    ("wall_time_s", "wall time (s)"),
)


def outcome(summary: dict[str, Any]) -> str:
    """A run's outcome in words: ``"success"``, ``"stopped at t = ... s: <reason>"`` for a run
    that ended early, or ``"failed: <reason>"``."""
    reason = summary.get("failure_reason")
    stopped = summary.get("aborted_at_s")
    if stopped is not None:
        return f"stopped at t = {stopped:.4g} s: {reason}"
    if summary.get("success"):
        return "success"
    return f"failed: {reason}"


def comparison_rows(results: dict[str, Result]) -> list[dict[str, Any]]:
    """One row of comparison numbers per method."""
    rows = []
    for method, result in results.items():
        s = result.summary
        joint = s.get("final_joint_error_deg")
        row = {k: s.get(k) for k, _ in COLUMNS}
        row["method"] = method
        row["outcome"] = outcome(s)
        row["max_final_joint_error_deg"] = None if joint is None else float(np.max(np.abs(joint)))
        rows.append(row)
    return rows


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value).replace("|", "\\|")  # a reason may not end the markdown cell


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The comparison as a markdown table."""
    head = "| " + " | ".join(title for _, title in COLUMNS) + " |"
    rule = "|" + "|".join("---" for _ in COLUMNS) + "|"
    body = ["| " + " | ".join(_fmt(r[k]) for k, _ in COLUMNS) + " |" for r in rows]
    return "\n".join([head, rule, *body]) + "\n"


@click.command()
@click.argument("mission", default="paper-grasp")
@click.option(
    "--out",
    "out",
    type=click.Path(path_type=Path),
    default=None,
    help="Output folder (default: runs/<mission name>-compare/); replaced as a whole.",
)
@click.option(
    "--allow-long",
    is_flag=True,
    default=False,
    help=f"Run a mission of more than {LONG_MISSION_STEPS:,} steps.",
)
@click.option(
    "--backend",
    type=click.Choice(BACKENDS),
    default="auto",
    show_default=True,
    help="auto: the compiled backend where it supports the method; numpy: the reference.",
)
@click.option(
    "--html",
    "html",
    is_flag=True,
    default=False,
    help="Also write compare.html: the methods side by side in one interactive 3-D replay.",
)
def compare(mission: str, out: Path | None, allow_long: bool, backend: str, html: bool) -> None:
    """Run MISSION under each priority method; write compare.md, compare.csv, compare.png.

    With --html, also compare.html (one offline file: the runs ghosted on one timeline). The
    output folder is checked before the first run and replaced as a whole at the end.
    """
    m = load_mission(mission, allow_long=allow_long)
    check_log_memory(m, copies=len(METHODS), hint="use uvms run --stream per method")
    folder = out if out is not None else default_folder(m.name, "-compare")
    with OutputFolder(folder, "compare") as tmp:  # checked before the runs
        ensure_compiled(backend)
        results = {method: simulate(m, method=method, backend=backend) for method in METHODS}
        rows = comparison_rows(results)
        table = markdown_table(rows)
        (tmp / "compare.md").write_text(f"# {m.name}: priority methods compared\n\n{table}")
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=[k for k, _ in COLUMNS])
        writer.writeheader()
        writer.writerows(rows)
        (tmp / "compare.csv").write_text(buf.getvalue())
        from uvms.viz.figures import compare_figure

        compare_figure(results, tmp / "compare.png")
        if html:
            from uvms.viz.html import save_html_comparison

            save_html_comparison(results, tmp / "compare.html")
    click.echo(table)
    click.echo(f"outputs: {folder}/")
