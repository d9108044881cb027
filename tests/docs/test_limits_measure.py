"""docs/control.md's limit tables are what tools/limits/measure.py renders from
docs/data/limits.json, and that JSON covers what the doc claims (every method, >= 500 runs)."""

from __future__ import annotations

import copy
import importlib.util
import json
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "tools" / "limits" / "measure.py"


def _module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("limits_measure", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_committed_tables_are_the_rendering_of_the_committed_json(
    run_tool: Callable[..., Any],
) -> None:
    proc = run_tool("tools/limits/measure.py", "--check", timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_json_covers_every_method_mission_and_at_least_500_campaign_runs() -> None:
    measure = _module()
    data = json.loads(measure.DATA.read_text())
    assert tuple(data["missions"]) == measure.MISSIONS
    for methods in (*data["missions"].values(), data["smoothness"].get("seabed-approach")):
        assert tuple(methods) == measure.METHODS
    campaign = data["campaign"]
    assert campaign["runs"] >= 500
    for method, agg in campaign["methods"].items():
        expected = campaign["hqp_runs"] if method == "hqp" else campaign["runs"]
        assert agg["runs"] == expected, method
    assert data["command"].startswith("nice -n 10 python tools/limits/measure.py")


def test_rendering_changes_with_the_numbers() -> None:
    measure = _module()
    data = json.loads(measure.DATA.read_text())
    changed = copy.deepcopy(data)
    changed["campaign"]["methods"]["icat"]["joint_violated"] = 12345
    assert "12345" in measure.render(changed) and "12345" not in measure.render(data)
