"""``uvms run`` and ``uvms compare`` write their outputs; bad input exits 2 in one line."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")


def _short_mission(tmp_path: Path, duration: float = 1.0) -> Path:
    text = (resources.files("uvms") / "data" / "missions" / "paper-grasp.toml").read_text()
    data = tomllib.loads(text)
    path = tmp_path / "short.toml"
    path.write_text(text.replace("duration_s = 25.0", f"duration_s = {duration}"))
    assert tomllib.loads(path.read_text())["duration_s"] == duration != data["duration_s"]
    return path


def _uvms(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "uvms.cli.main", *args],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
    )


def test_run_writes_log_summary_and_the_four_figures(tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _uvms("run", str(_short_mission(tmp_path)), "--out", str(out), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "fig3_path.png",
        "fig4_grasper.png",
        "fig5_task_errors.png",
        "fig6_configuration.png",
        "log.csv",
        "summary.json",
    ]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"] == "paper" and summary["steps"] == 100


def test_run_method_option_overrides_the_file(tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _uvms(
        "run",
        str(_short_mission(tmp_path)),
        "--out",
        str(out),
        "--method",
        "classical",
        "--no-figures",
        "--no-progress",
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "summary.json").read_text())["method"] == "classical"


def test_run_bad_mission_exits_2_with_file_and_key_and_writes_nothing(tmp_path: Path) -> None:
    path = _short_mission(tmp_path)
    path.write_text(path.read_text().replace("dt_s = 0.01", "dt_s = -0.01"))
    out = tmp_path / "out"
    proc = _uvms("run", str(path), "--out", str(out), "--no-progress")
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1
    assert str(path) in proc.stderr and "dt_s" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()


def test_compare_writes_table_csv_and_figure_for_every_method(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    proc = _uvms("compare", str(_short_mission(tmp_path)), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["compare.csv", "compare.md", "compare.png"]
    table = (out / "compare.md").read_text()
    for method in ("paper", "augmented", "classical"):
        assert f"| {method} |" in table


def test_run_stream_writes_the_same_log_as_an_in_memory_run(tmp_path: Path) -> None:
    mission = _short_mission(tmp_path)
    streamed, memory = tmp_path / "streamed", tmp_path / "memory"
    for out, extra in ((streamed, ["--stream"]), (memory, ["--no-figures"])):
        proc = _uvms("run", str(mission), "--out", str(out), "--no-progress", *extra)
        assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in streamed.iterdir()) == ["log.csv", "summary.json"]
    assert (streamed / "log.csv").read_bytes() == (memory / "log.csv").read_bytes()
    a = json.loads((streamed / "summary.json").read_text())
    b = json.loads((memory / "summary.json").read_text())
    a.pop("wall_time_s")
    b.pop("wall_time_s")
    assert a == b
