"""render(): the committed docs/robustness.md is the render of the committed records (and of
the 1-hour run's file), the records are a full run, and the render reads only its input."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from tools.robustness.records import load_records
from tools.robustness.render import render, tried_and_held_of
from tools.robustness.report import FIG_DIR
from tools.robustness.scenarios import DISTURBANCE_CASES, TARGET_CASES
from tools.robustness.singularity import CASES, RULES
from uvms.control.bounds import BOUNDED_METHODS as METHODS

DOCS = Path(__file__).resolve().parents[2] / "docs"


@pytest.fixture(scope="module")
def records() -> dict[str, Any]:
    return load_records(DOCS / FIG_DIR / "records.json")


@pytest.fixture(scope="module")
def long_run() -> dict[str, Any]:
    return load_records(DOCS / FIG_DIR / "long_run.json")


def test_the_committed_report_is_the_render_of_the_committed_records(
    records: dict[str, Any], long_run: dict[str, Any]
) -> None:
    committed = (DOCS / "robustness.md").read_text()
    assert render(records, long_run, tried_and_held_of(committed)) == committed


def test_the_committed_records_are_a_full_run_of_every_case(records: dict[str, Any]) -> None:
    assert records["meta"]["quick"] is False
    assert len(records["singularity"]) == len(CASES) * len(METHODS) * len(RULES)
    assert [c["name"] for c in records["cases"]] == [c.name for c in CASES]
    assert len(records["targets"]) == len(TARGET_CASES) * len(METHODS)
    assert len(records["disturbances"]) == len(DISTURBANCE_CASES) * len(METHODS)
    assert all(r["rows"] > 0 for r in records["singularity"])
    json.dumps(records, allow_nan=False)  # strict JSON: no NaN or Infinity literals


def test_the_text_follows_the_records(records: dict[str, Any], long_run: dict[str, Any]) -> None:
    changed = copy.deepcopy(records)
    target = next(r for r in changed["targets"] if r["name"] == "moving-slow")
    target["success"] = False
    target["failure_class"] = "not-reached"
    target["failure_reason"] = "grasper did not stay within 0.01 m of the object (made up)"
    text = render(changed, long_run)
    assert "20 / 21 outcomes were the expected ones (the table says which are not)." in text
    assert "A slowly moving object is tracked" not in text
    assert "(made up)" in text


def test_a_quick_run_says_so_and_states_no_findings(
    records: dict[str, Any], long_run: dict[str, Any]
) -> None:
    quick = copy.deepcopy(records)
    quick["meta"]["quick"] = True
    text = render(quick, long_run)
    assert "**Quick run (shortened missions): not the committed report.**" in text
    assert "The paper's claim holds" not in text


def test_without_the_long_run_the_report_says_it_was_not_recorded(
    records: dict[str, Any],
) -> None:
    assert "has not been recorded in long_run.json" in render(records, None)
