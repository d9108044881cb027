"""Rerun every robustness campaign and rewrite ``docs/robustness.md`` and its figures.

Usage (from the repository root)::

    python -m tools.robustness.report [--docs DOCS] [--quick]
    python -m tools.robustness.report --render-only [--refresh-bad-input]

``--quick`` shortens every run (40 steps per singularity case, 3 s missions), for a smoke
test; the committed report is the full run (about 3 minutes on two cores).
``--render-only`` rewrites the text from the committed records (after a change of the text);
with ``--refresh-bad-input`` the bad-input messages are taken from the loaders again.

The report is made in two steps. :func:`write_report` runs the campaigns, draws the figures
(:mod:`tools.robustness.figures`) and writes every number the text needs to
``figures/robustness/records.json`` (:mod:`tools.robustness.records`); the text is then
:func:`tools.robustness.render.render` of that file and of ``long_run.json`` (the 1-hour
run, measured separately because it takes about as long as it simulates). So the committed
``docs/robustness.md`` is exactly the render of the committed records, which a fast test
checks, and the records are what the campaign code computes, which a test checks on a sample.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from tools.robustness.bad_input import MISSION_CASES, ROBOT_CASES, check_case
from tools.robustness.figures import plot_scenarios, plot_singularity
from tools.robustness.monitor import BOUND_RTOL
from tools.robustness.records import Data, load_records, save_records
from tools.robustness.render import render, tried_and_held_of
from tools.robustness.scenarios import (
    CAMPAIGN_DT,
    DISTURBANCE_CASES,
    TARGET_CASES,
    Scenario,
    ScenarioRecord,
    run_scenarios,
)
from tools.robustness.singularity import (
    BLOWUP_ZETA,
    CASES,
    RULES,
    CaseRecord,
    run_singularity_campaign,
)
from uvms.control.bounds import BOUNDED_METHODS as METHODS

__all__ = [
    "FIG_DIR",
    "TRACED",
    "bad_input_messages",
    "main",
    "rerender",
    "run_campaigns",
    "write_report",
]

FIG_DIR = Path("figures") / "robustness"

#: The case and method whose per-step ||zeta|| and bound are drawn, for every rule.
TRACED = ("stretched", "paper")


def _scenario_meta(cases: Sequence[Scenario]) -> list[Data]:
    return [
        {"name": c.name, "description": c.description, "expect_success": c.expect_success}
        for c in cases
    ]


def bad_input_messages() -> list[Data]:
    """Each bad-input case's error message, the temporary folder's path left out."""
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for robot, cases in ((False, MISSION_CASES), (True, ROBOT_CASES)):
            for name, text, key in cases:
                msg = check_case(folder, name, text, robot=robot)
                msg = msg.replace(str(folder) + "/", "")
                out.append(
                    {
                        "name": name,
                        "robot": robot,
                        "key": key,
                        "message": msg,
                        "names_key": key in msg,
                    }
                )
    return out


def run_campaigns(quick: bool = False) -> tuple[Data, list[CaseRecord], list[ScenarioRecord]]:
    """Run every campaign.

    Args:
        quick: Short runs (40 steps per singularity case, 3 s missions).

    Returns:
        The records as plain data (what ``records.json`` holds, without its wall time), the
        singularity records of :data:`TRACED` (with their traces), and the scenario records
        (with their traces), for the figures.
    """
    duration = 3.0 if quick else 25.0
    steps = 40 if quick else None
    sing = run_singularity_campaign(steps=steps, trace=TRACED)
    targets = run_scenarios(TARGET_CASES, duration_s=duration)
    dist = run_scenarios(DISTURBANCE_CASES, duration_s=duration)
    data: Data = {
        "meta": {
            "quick": quick,
            "singularity_steps": steps,
            "scenario_dt_s": CAMPAIGN_DT,
            "scenario_duration_s": duration,
            "methods": list(METHODS),
            "rules": list(RULES),
            "blowup_zeta": BLOWUP_ZETA,
            "bound_rtol": BOUND_RTOL,
        },
        "cases": [
            {
                "name": c.name,
                "kind": c.kind,
                "description": c.description,
                "steps": c.steps if steps is None else steps,
                "docked": c.docked,
            }
            for c in CASES
        ],
        "singularity": [r.as_dict() for r in sing],
        "target_cases": _scenario_meta(TARGET_CASES),
        "targets": [r.as_dict() for r in targets],
        "disturbance_cases": _scenario_meta(DISTURBANCE_CASES),
        "disturbances": [r.as_dict() for r in dist],
        "bad_input": bad_input_messages(),
    }
    traced = [r for r in sing if (r.case, r.method) == TRACED]
    return data, traced, targets + dist


def write_report(docs: Path, quick: bool = False) -> Path:
    """Run the campaigns and write ``docs/robustness.md``, its figures and its records.

    Args:
        docs: The docs folder.
        quick: Short runs (smoke test of the report itself).

    Returns:
        The path of the report.
    """
    figs = docs / FIG_DIR
    figs.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    data, traced, scenarios = run_campaigns(quick)
    title = f"{TRACED[0].capitalize()} arm, {TRACED[1]} method: output and damping bound"
    plot_singularity(data, traced, figs, title)
    for group, name, title in (
        ("target", "targets.png", "Unreachable and moving targets (paper method)"),
        (
            "disturbance",
            "disturbances.png",
            "Closed-loop errors under disturbances and faults (paper method)",
        ),
    ):
        paper = [r for r in scenarios if r.group == group and r.method == "paper"]
        plot_scenarios(paper, figs / name, title)
    data["meta"]["wall_s"] = time.perf_counter() - t0
    save_records(figs / "records.json", data)
    return rerender(docs)


def rerender(docs: Path, refresh_bad_input: bool = False) -> Path:
    """Write ``docs/robustness.md`` from the records in ``docs`` (also the last step of
    :func:`write_report`); alone, it rewrites the text without running the campaigns (after a
    change of the text only), optionally with the bad-input messages taken again from the
    loaders (seconds; the campaign records are kept as they are).

    Args:
        docs: The docs folder.
        refresh_bad_input: Recompute the bad-input section's messages into the records.

    Returns:
        The path of the report.
    """
    figs = docs / FIG_DIR
    records = figs / "records.json"
    if refresh_bad_input:
        data = load_records(records)
        data["bad_input"] = bad_input_messages()
        save_records(records, data)
    long_run = figs / "long_run.json"
    # the text is rendered from the file as written, so it is what a reader of it gets
    out = docs / "robustness.md"
    kept = tried_and_held_of(out.read_text()) if out.exists() else ""
    text = render(
        load_records(records), load_records(long_run) if long_run.exists() else None, kept
    )
    out.write_text(text)
    return out


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--docs", type=Path, default=None, help="docs folder (default: docs)")
    parser.add_argument("--quick", action="store_true", help="shortened runs (smoke test)")
    parser.add_argument(
        "--render-only",
        action="store_true",
        help="rewrite the text from the committed records, without running the campaigns",
    )
    parser.add_argument(
        "--refresh-bad-input",
        action="store_true",
        help="with --render-only: take the bad-input messages from the loaders again",
    )
    args = parser.parse_args(argv)
    if args.quick and args.docs is None:
        parser.error(
            "--quick writes a shortened report: give --docs FOLDER (not the committed docs)"
        )
    docs = Path("docs") if args.docs is None else args.docs
    if args.render_only:
        print(rerender(docs, refresh_bad_input=args.refresh_bad_input))
    else:
        print(write_report(docs, quick=args.quick))


if __name__ == "__main__":
    main()
