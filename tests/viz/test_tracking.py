"""Tests of uvms.viz.tracking: the commanded-against-actual velocity figure of a dynamic run."""

from __future__ import annotations

from pathlib import Path

import pytest

import uvms
from uvms.viz.tracking import tracking_figure

pytest.importorskip("matplotlib")


def _short(model: str) -> uvms.Result:
    mission = uvms.load_mission("bluerov-grasp")
    from dataclasses import replace

    return uvms.simulate(replace(mission, duration=0.2).with_model(model), backend="numpy")


def test_tracking_figure_writes_a_png_of_a_dynamic_run_with_a_kinematic_overlay(
    tmp_path: Path,
) -> None:
    path = tracking_figure(_short("dynamic"), tmp_path / "t.png", _short("kinematic"))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000


def test_tracking_figure_refuses_a_kinematic_run(tmp_path: Path) -> None:
    with pytest.raises(uvms.InputError, match="actual_"):
        tracking_figure(_short("kinematic"), tmp_path / "t.png")
    assert not (tmp_path / "t.png").exists()
