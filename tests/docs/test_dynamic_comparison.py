"""docs/dynamics.md: its kinematic-against-dynamic table is what tools/dynamic_comparison.py
prints (the bluerov-grasp mission under both models)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_committed_comparison_table_is_the_one_the_script_prints() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "dynamic_comparison.py"), "--check"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "MPLBACKEND": "Agg"},
        timeout=900,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
