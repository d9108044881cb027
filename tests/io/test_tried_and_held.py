"""docs/robustness.md, section 7: its table is what tools/count_tried_and_held.py prints."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_committed_table_is_the_one_the_tests_give() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "count_tried_and_held.py"), "--check"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "MPLBACKEND": "Agg"},
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_every_kind_has_cases() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "count_tried_and_held.py")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "MPLBACKEND": "Agg"},
        timeout=300,
    )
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
    }
    assert all(n > 0 for n in counts.values()), counts
