"""Mission files: loading, defaults and validation errors naming the file and key."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import uvms
from uvms.errors import ConfigError
from uvms.simulation.mission import mission_from_dict


def _paper_dict() -> dict:
    ref = resources.files("uvms") / "data" / "missions" / "paper-grasp.toml"
    return tomllib.loads(ref.read_text())


def test_bundled_missions_include_the_papers() -> None:
    assert "paper-grasp" in uvms.bundled_missions()


def test_load_mission_by_name_and_by_path_agree(tmp_path: Path) -> None:
    ref = resources.files("uvms") / "data" / "missions" / "paper-grasp.toml"
    path = tmp_path / "m.toml"
    path.write_text(ref.read_text())
    a = uvms.load_mission("paper-grasp")
    b = uvms.load_mission(path)
    np.testing.assert_array_equal(a.q0, b.q0)
    assert [s.task.name for s in a.tasks] == [s.task.name for s in b.tasks]
    assert b.source == str(path)


def test_paper_mission_values_are_in_si_units() -> None:
    m = uvms.load_mission("paper-grasp")
    joints = m.tasks[3].task.target
    np.testing.assert_allclose(joints, np.radians([0, 45, -60, 0]))
    assert m.dt == 0.01 and m.steps == 2500
    assert m.weights is not None and m.weights.shape == (10, 10)


@pytest.mark.parametrize(
    ("mutate", "key"),
    [
        (lambda d: d.pop("dt_s"), "dt_s"),
        (lambda d: d.update(dt_s=0.0), "dt_s"),
        (lambda d: d.update(dt_s=-0.01), "dt_s"),
        (lambda d: d.update(dt_s="fast"), "dt_s"),
        (lambda d: d.update(dt_s="0.01"), "dt_s"),
        (lambda d: d["tasks"][0].update(k2="2.0"), "tasks[0].k2"),
        (lambda d: d["object"].update(position_m=[3.0, True, 1.0]), "object.position_m"),
        (lambda d: d.update(colour="red"), "colour"),
        (lambda d: d["object"].update(position_m=[3.0, 2.0]), "object.position_m"),
        (lambda d: d["object"].update(position_m=[3.0, float("nan"), 1.0]), "object.position_m"),
        (lambda d: d["control"].update(method="fastest"), "control.method"),
        (lambda d: d["tasks"][0].update(type="swim"), "tasks[0]"),
        (lambda d: d["tasks"][1].update(k2=-1.0), "tasks[1]"),
        (lambda d: d["tasks"][3].update(target_deg=[0.0, 45.0]), "tasks[3].target_deg"),
        (lambda d: d["tasks"].append(dict(d["tasks"][2])), "tasks"),
        (lambda d: d["control"].update(weights=[1.0] * 9), "control.weights"),
        (lambda d: d["initial"].update(joints_deg=[0.0] * 5), "initial.joints_deg"),
        (lambda d: d["tasks"][1]["profile"].update(duration_s=0.0), "tasks[1]"),
    ],
)
def test_bad_mission_raises_config_error_naming_file_and_key(mutate, key: str) -> None:
    data = _paper_dict()
    mutate(data)
    with pytest.raises(ConfigError) as info:
        mission_from_dict(data, path="bad.toml")
    text = str(info.value)
    assert "bad.toml" in text
    assert key in text
    assert "\n" not in text


def test_unknown_mission_name_lists_the_bundled_ones() -> None:
    with pytest.raises(ConfigError, match="paper-grasp"):
        uvms.load_mission("no-such-mission")


def test_missing_mission_file_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "absent.toml"
    with pytest.raises(ConfigError, match=r"absent\.toml"):
        uvms.load_mission(path)


def test_duplicate_task_names_are_rejected_with_the_name() -> None:
    data = _paper_dict()
    data["tasks"].append(dict(data["tasks"][2]))
    with pytest.raises(ConfigError, match="roll_pitch"):
        mission_from_dict(data, path="dup.toml")


def test_face_object_heading_target_is_atan2_of_the_object_offset() -> None:
    data = _paper_dict()
    data["initial"]["position_m"] = [1.0, -1.0, 0.0]
    m = mission_from_dict(data)
    assert m.tasks[0].task.target[0] == pytest.approx(np.arctan2(3.0, 2.0))
