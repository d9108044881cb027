"""docs/campaigns.md, "Integral action": its tables are what tools/integral/measure.py renders
from the committed tools/integral/results.json."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]


def test_the_committed_tables_are_the_ones_the_script_renders(run_tool: Callable[..., Any]) -> None:
    proc = run_tool("tools/integral/measure.py", "--check", timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_results_hold_every_campaign_of_1000_runs_and_the_three_controllers() -> None:
    results = json.loads((ROOT / "tools" / "integral" / "results.json").read_text())
    assert set(results["campaigns"]) == {"before", "after", "ki_0.5", "estimate"}
    for c in results["campaigns"].values():
        assert c["runs"] == 1000
        assert c["success"] + c["failed_steady_offset"] + c["failed_other"] == c["completed"]
    assert list(results["strong_current"]) == ["P", "P + I", "P + I + estimate"]
    assert (ROOT / "docs" / "figures" / "integral_settle_times.png").is_file()
