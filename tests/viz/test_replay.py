"""Replays: the animated GIF and the snapshots of the 3-D scene."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from PIL import Image

import uvms.simulation as sim
from uvms.errors import InputError
from uvms.simulation import Result
from uvms.viz import save_replay, save_snapshot, scene_figure
from uvms.viz.replay import frame_indices


@pytest.fixture(scope="module")
def result() -> Result:
    mission = sim.load_mission("paper-grasp")
    return sim.simulate(dataclasses.replace(mission, duration=2.0))


def test_replay_gif_has_frames(result: Result, tmp_path: Path) -> None:
    path = save_replay(result, tmp_path / "replay.gif", fps=10, stride=20)
    assert path == tmp_path / "replay.gif"
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames > 1
        assert im.size == (640, 480)
    assert 10_000 < path.stat().st_size < 3_000_000
    assert [p.name for p in tmp_path.iterdir()] == ["replay.gif"]


def test_replay_default_stride(result: Result, tmp_path: Path) -> None:
    path = save_replay(result, tmp_path / "r.gif", hold_s=0.0)
    with Image.open(path) as im:
        # 201 rows, at most MAX_FRAMES frames (identical neighbours may be merged by Pillow).
        assert 2 < im.n_frames <= 150


def test_frame_indices() -> None:
    assert frame_indices(2501, None)[-1] == 2500
    assert len(frame_indices(2501, None)) <= 150
    assert frame_indices(10, 4) == [0, 4, 8, 9]
    assert frame_indices(9, 4) == [0, 4, 8]
    with pytest.raises(InputError):
        frame_indices(10, 0)


@pytest.mark.parametrize("kwargs", [{"fps": 0}, {"fps": 2.5}, {"hold_s": -1.0}, {"stride": 0}])
def test_replay_rejects_bad_arguments(
    result: Result, tmp_path: Path, kwargs: dict[str, float]
) -> None:
    with pytest.raises(InputError):
        save_replay(result, tmp_path / "r.gif", **kwargs)  # type: ignore[arg-type]
    assert list(tmp_path.iterdir()) == []


def test_snapshot_png(result: Result, tmp_path: Path) -> None:
    path = save_snapshot(result, tmp_path / "snap.png", t=1.0)
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert im.size[0] > 600 and im.size[1] > 400
    assert [p.name for p in tmp_path.iterdir()] == ["snap.png"]


def test_snapshot_scene_labels(result: Result) -> None:
    fig = scene_figure(result, 0.5)
    (ax,) = fig.axes
    assert ax.get_xlabel() == "x (m, north)"
    assert ax.get_ylabel() == "y (m, east)"
    assert ax.get_zlabel() == "z (m, down)"
    assert any("t =   0.50 s" in t.get_text() for t in fig.texts)


@pytest.mark.parametrize("t", [-0.5, 2.5, float("nan")])
def test_snapshot_rejects_time_outside_run(result: Result, tmp_path: Path, t: float) -> None:
    with pytest.raises(InputError):
        save_snapshot(result, tmp_path / "s.png", t=t)
    assert list(tmp_path.iterdir()) == []
