"""docs/dynamics.md: its kinematic-against-dynamic table is what tools/dynamic_comparison.py
prints (the bluerov-grasp mission under both models)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def test_the_committed_comparison_table_is_the_one_the_script_prints(
    run_tool: Callable[..., Any],
) -> None:
    proc = run_tool("tools/dynamic_comparison.py", "--check", timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
