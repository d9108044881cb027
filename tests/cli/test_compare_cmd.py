"""``uvms compare``'s table (uvms.cli.compare_cmd): an outcome column says success, the
failure reason, or where a run stopped early."""

from __future__ import annotations

import pytest

import uvms
from tools.robustness.singularity import CASES, case_mission
from uvms.cli.compare_cmd import comparison_rows, markdown_table, outcome

pytestmark = pytest.mark.tried("summaries")


def test_outcome_says_success_failed_or_stopped_at() -> None:
    assert outcome({"success": True, "failure_reason": None}) == "success"
    assert outcome({"success": False, "failure_reason": "task not met: depth"}) == (
        "failed: task not met: depth"
    )
    assert outcome(
        {"success": False, "failure_reason": "diverged at t = 0.38 s: x", "aborted_at_s": 0.38}
    ) == ("stopped at t = 0.38 s: diverged at t = 0.38 s: x")


def test_a_run_that_stopped_early_shows_it_in_the_table() -> None:
    pitch = case_mission(next(c for c in CASES if c.name == "pitch-to-minus-90"))
    paper = uvms.load_mission("paper-grasp")
    results = {
        "stops": uvms.simulate(pitch, method="classical"),
        "full": uvms.simulate(paper),
    }
    rows = comparison_rows(results)
    assert rows[0]["outcome"].startswith("stopped at t = 5.24 s: representation singularity")
    assert rows[1]["outcome"] == "success"
    table = markdown_table(rows)
    assert "| outcome |" in table.splitlines()[0]
    assert "| stops | stopped at t = 5.24 s: " in table
    assert "| full | success |" in table
