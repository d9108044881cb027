"""docs/robustness.md, section 7: its table is what tools/count_tried_and_held.py prints."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def test_the_committed_table_is_the_one_the_tests_give(run_tool: Callable[..., Any]) -> None:
    proc = run_tool("tools/count_tried_and_held.py", "--check", timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_every_kind_has_cases(run_tool: Callable[..., Any]) -> None:
    proc = run_tool("tools/count_tried_and_held.py", timeout=300)
    assert proc.returncode == 0, proc.stderr
    rows = [
        line for line in proc.stdout.splitlines() if line.startswith("| ") and "---" not in line
    ]
    counts = {row.split("|")[1].strip(): int(row.split("|")[2]) for row in rows[1:]}
    assert set(counts) == {
        "output folders",
        "names",
        "signals",
        "cluster addresses",
        "numeric extremes",
        "summaries",
        "special files",
        "URDF files",
        "key errors",
        "backend agreement",
        "angle bounds",
        "HTML replay",
    }
    assert all(n > 0 for n in counts.values()), counts
