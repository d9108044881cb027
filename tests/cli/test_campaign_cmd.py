"""``uvms campaign``: the command, its outputs, its one-line errors."""

from __future__ import annotations

import json
import re
from importlib import resources
from pathlib import Path

import pytest
from click.testing import CliRunner

from uvms.cli import main as cli_main
from uvms.cli.campaign_cmd import campaign

CAMPAIGN = """
[campaign]
initial_position_m = [[-0.2, 0.2], [-0.2, 0.2], [0.0, 0.0]]
gain_scale = [0.8, 1.2]
"""


def _small_mission(folder: Path, campaign_text: str = CAMPAIGN) -> Path:
    ref = resources.files("uvms") / "data" / "missions" / "paper-grasp.toml"
    text = re.sub(r"(?m)^duration_s = .*$", "duration_s = 1.0", ref.read_text())
    path = folder / "small.toml"
    path.write_text(text + campaign_text)
    return path


@pytest.fixture
def uvms_main(monkeypatch: pytest.MonkeyPatch) -> object:
    monkeypatch.setitem(cli_main.COMMANDS, "campaign", "uvms.cli.campaign_cmd:campaign")
    return cli_main.main


def test_campaign_writes_the_outputs_and_prints_the_aggregate(tmp_path: Path) -> None:
    mission = _small_mission(tmp_path)
    out = tmp_path / "out"
    result = CliRunner().invoke(
        campaign,
        [str(mission), "--runs", "3", "--seed", "2", "--workers", "1", "--out", str(out)],
    )
    assert result.exit_code == 0, result.output
    assert "campaign paper-grasp: 3 runs, seed 2, local-processes (1 local process)" in (
        result.output
    )
    assert "success: " in result.output and "position settle time (s)" in result.output
    assert f"wrote {out}/" in result.output
    assert sorted(p.name for p in out.iterdir()) == [
        "aggregate.json",
        "histogram.png",
        "runs.csv",
        "runs.jsonl",
    ]
    agg = json.loads((out / "aggregate.json").read_text())
    assert agg["runs"] == 3 and agg["seed"] == 2 and agg["workers"] == 1


def test_the_default_output_folder_is_named_after_the_mission(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    mission = _small_mission(tmp_path)
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(campaign, [str(mission), "-n", "1", "--workers", "1"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "runs" / "paper-grasp-campaign" / "runs.csv").is_file()


def test_method_override_reaches_every_run(tmp_path: Path) -> None:
    mission = _small_mission(tmp_path)
    out = tmp_path / "out"
    args = [str(mission), "-n", "2", "--workers", "1", "--method", "classical", "--out", str(out)]
    result = CliRunner().invoke(campaign, args)
    assert result.exit_code == 0, result.output
    lines = (out / "runs.jsonl").read_text().splitlines()
    assert all(json.loads(line)["summary"]["method"] == "classical" for line in lines)


def test_a_bad_campaign_table_is_one_line_and_exit_2(
    tmp_path: Path, uvms_main: object, capsys: pytest.CaptureFixture[str]
) -> None:
    mission = _small_mission(tmp_path, "\n[campaign]\ngain_scal = [0.8, 1.2]\n")
    with pytest.raises(SystemExit) as info:
        cli_main.main(["campaign", str(mission), "--runs", "2"])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("uvms: error: ") and "small.toml" in err
    assert "key 'campaign.gain_scal': unknown key" in err


@pytest.mark.parametrize(
    "args",
    [
        ["--runs", "0"],
        ["--runs", "-1"],
        [],
        ["--runs", "2", "--seed", "-1"],
        ["--runs", "2", "--workers", "0"],
        ["--runs", "2", "--method", "nope"],
        ["--runs", "2", "--workers", "2", "--scheduler", "tcp://127.0.0.1:9"],
    ],
)
def test_bad_options_exit_2(
    tmp_path: Path, uvms_main: object, args: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    mission = _small_mission(tmp_path)
    with pytest.raises(SystemExit) as info:
        cli_main.main(["campaign", str(mission), *args])
    assert info.value.code == 2
    assert not (tmp_path / "runs").exists()


def test_an_unreachable_scheduler_is_one_line_and_exit_2(
    tmp_path: Path,
    uvms_main: object,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    pytest.importorskip("distributed")
    from uvms.simulation import campaign as campaign_module

    monkeypatch.setattr(campaign_module, "CONNECT_TIMEOUT_S", 2.0)
    mission = _small_mission(tmp_path)
    with pytest.raises(SystemExit) as info:
        cli_main.main(["campaign", str(mission), "--runs", "1", "--scheduler", "tcp://127.0.0.1:9"])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "cannot connect to the Dask scheduler at 'tcp://127.0.0.1:9'" in err
