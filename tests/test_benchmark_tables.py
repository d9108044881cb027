"""benchmarks/tables.py: docs/benchmarks.md holds exactly the rendering of the committed JSON.

No benchmark runs here: the results files are the committed output of the scripts.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import pytest


@pytest.fixture(scope="module")
def tables(load_script: Callable[[str], ModuleType]) -> ModuleType:
    return load_script("benchmarks/tables.py")


def test_committed_benchmarks_doc_equals_the_rendering_of_the_committed_results(
    tables: ModuleType,
) -> None:
    results = tables.load_results()
    for doc in tables.DOCS:
        text = doc.read_text()
        assert tables.render_text(text, results) == text, (
            f"{doc.name} differs from benchmarks/results/*.json: run benchmarks/tables.py"
        )


def test_every_results_file_is_rendered_somewhere_in_the_docs(tables: ModuleType) -> None:
    text = "".join(doc.read_text() for doc in tables.DOCS)
    for name in tables.load_results():
        assert f"<!-- table:{name}." in text, f"benchmarks/results/{name}.json is not in the docs"


def test_every_results_file_records_its_command_machine_and_load(tables: ModuleType) -> None:
    for name, res in tables.load_results().items():
        assert res["command"].startswith(f".venv/bin/python benchmarks/{name}.py"), name
        for key in ("cpu", "nproc", "load_average_start", "load_average_end", "commit"):
            assert key in res["machine"], (name, key)
        assert res["tables"], name


def test_render_text_replaces_only_the_marked_block(tables: ModuleType, tmp_path: Path) -> None:
    res = {
        "x": {
            "command": "c",
            "date": "d",
            "machine": {},
            "tables": {
                "t": {
                    "columns": [
                        {"key": "a", "title": "A", "fmt": ""},
                        {"key": "b", "title": "B", "fmt": ".2f"},
                    ],
                    "rows": [{"a": "one", "b": 1.234}, {"a": "two|pipe", "b": None}],
                }
            },
        }
    }
    text = "before\n<!-- table:x.t -->\nstale\n<!-- /table:x.t -->\nafter\n"
    assert tables.render_text(text, res) == (
        "before\n<!-- table:x.t -->\n| A | B |\n|---|---:|\n| one | 1.23 |\n"
        "| two\\|pipe | - |\n<!-- /table:x.t -->\nafter\n"
    )


def test_a_marker_naming_a_missing_table_is_an_error_naming_it(tables: ModuleType) -> None:
    res = {"x": {"tables": {"t": {"columns": [], "rows": []}}}}
    with pytest.raises(tables.TableError, match=r"table:x.nope.*has no table 'nope'"):
        tables.render_text("<!-- table:x.nope -->\n<!-- /table:x.nope -->", res)
    with pytest.raises(tables.TableError, match=r"no benchmarks/results/y.json"):
        tables.render_text("<!-- table:y.t -->\n<!-- /table:y.t -->", res)


def test_check_mode_exits_1_on_drift(
    tables: ModuleType, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "x.json").write_text(
        json.dumps(
            {"tables": {"t": {"columns": [{"key": "a", "title": "A", "fmt": ""}], "rows": []}}}
        )
    )
    doc = tmp_path / "doc.md"
    doc.write_text("<!-- table:x.t -->\nstale\n<!-- /table:x.t -->\n")
    monkeypatch.setattr(tables, "RESULTS", folder)
    monkeypatch.setattr(tables, "DOCS", [doc])
    monkeypatch.setattr(tables, "ROOT", tmp_path)
    assert tables.main(["--check"]) == 1
    assert tables.main([]) == 0
    assert tables.main(["--check"]) == 0
    assert "| A |" in doc.read_text()
