"""Hypothesis fuzzing of the file loaders: any dict gives a Mission/Robot or a UvmsError."""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uvms.errors import UvmsError
from uvms.model.loader import robot_from_dict
from uvms.model.robot import Robot
from uvms.simulation.mission import Mission, mission_from_dict


def _bundled(kind: str, name: str) -> dict[str, Any]:
    ref = resources.files("uvms") / "data" / kind / f"{name}.toml"
    return tomllib.loads(ref.read_text())


MISSION = _bundled("missions", "paper-grasp")
MISSION["disturbances"] = {
    "seed": 1,
    "current_m_s": [0.1, 0.0, 0.0],
    "current_variation": {"amplitude_m_s": [0.01, 0.0, 0.0], "period_s": 10.0},
    "noise_q": {"position_m": 0.01, "angle_deg": 0.1, "joint_deg": 0.1},
    "stuck_joint": {"joint": 2, "from_s": 1.0},
}
MISSION["object"]["velocity_m_s"] = [0.1, 0.0, 0.0]
ROBOT = _bundled("robots", "robcutt2")

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1, 0.0, -0.01, 1e308, math.nan, math.inf, "", "x", "bell"]),
    st.text(max_size=8),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=6), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _mutate(base: dict[str, Any], data: st.DataObject) -> dict[str, Any]:
    doc = copy.deepcopy(base)
    paths = _paths(doc)
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(paths))
        parent: Any = doc
        try:
            for p in path[:-1]:
                parent = parent[p]
            action = data.draw(st.sampled_from(["replace", "delete", "add"]))
            if action == "delete" and isinstance(parent, dict):
                parent.pop(path[-1], None)
            elif action == "add" and isinstance(parent, dict):
                parent[data.draw(st.text(max_size=6))] = data.draw(values)
            else:
                parent[path[-1]] = data.draw(values)
        except (KeyError, IndexError, TypeError):
            continue
    return doc


def _check(load: Any, expected: type, doc: Any) -> None:
    try:
        out = load(doc, path="fuzz.toml")
    except UvmsError as exc:
        text = str(exc)
        assert "\n" not in text.strip() or text.count("\n") < 3
        return
    assert isinstance(out, expected)


FUZZ = settings(
    max_examples=100, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)


@pytest.mark.parametrize("load, base, expected", [(mission_from_dict, MISSION, Mission)])
@FUZZ
@given(data=st.data())
def test_mutated_missions_load_or_raise_a_uvms_error(load, base, expected, data) -> None:
    _check(load, expected, _mutate(base, data))


@FUZZ
@given(data=st.data())
def test_mutated_robots_load_or_raise_a_uvms_error(data) -> None:
    _check(robot_from_dict, Robot, _mutate(ROBOT, data))


@FUZZ
@given(doc=st.one_of(values, st.dictionaries(st.text(max_size=10), values, max_size=6)))
def test_arbitrary_values_load_or_raise_a_uvms_error(doc) -> None:
    _check(mission_from_dict, Mission, doc)
    _check(robot_from_dict, Robot, doc)


def test_the_fuzzing_bases_are_valid() -> None:
    assert isinstance(mission_from_dict(copy.deepcopy(MISSION)), Mission)
    assert isinstance(robot_from_dict(copy.deepcopy(ROBOT)), Robot)
