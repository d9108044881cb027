"""simulate_fast with an ocean current gives the reference's log and summary to ~1e-9; the
disturbances it does not support (sensor noise, a stuck joint, a moving object) raise."""

from __future__ import annotations

import copy
import tomllib
from dataclasses import replace
from importlib import resources
from typing import Any

import numpy as np
import pytest

from uvms import simulate
from uvms.control import METHODS
from uvms.errors import ControlError
from uvms.fast import simulate_fast
from uvms.simulation import Mission
from uvms.simulation.campaign import simulate_best
from uvms.simulation.mission import mission_from_dict

TOL = 1e-9
#: Length of the live comparisons, s (300 steps of the reference each).
SHORT_S = 3.0

CURRENT = [0.05, -0.03, 0.02]
#: Two periods in the run: c(t) evaluated at the wrong time would be off by ~1e-5 m a step.
VARIATION = {"amplitude_m_s": [0.04, 0.02, -0.01], "period_s": 1.5}
CASES = {
    "constant": {"current_m_s": CURRENT},
    "varying": {"current_m_s": CURRENT, "current_variation": VARIATION},
    "variation-only": {"current_variation": VARIATION},
}


def _paper(duration_s: float = SHORT_S, **extra: Any) -> dict[str, Any]:
    ref = resources.files("uvms") / "data" / "missions" / "paper-grasp.toml"
    data = tomllib.loads(ref.read_text())
    data["duration_s"] = duration_s
    data.update(copy.deepcopy(extra))
    return data


def _mission(disturbances: dict[str, Any] | None = None) -> Mission:
    extra = {} if disturbances is None else {"disturbances": disturbances}
    return mission_from_dict(_paper(**extra))


def _assert_same_summary(fast: dict[str, Any], ref: dict[str, Any]) -> None:
    a = {k: v for k, v in ref.items() if k != "wall_time_s"}
    b = {k: v for k, v in fast.items() if k != "wall_time_s"}
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], float | list) and not isinstance(a[key], bool):
            np.testing.assert_allclose(b[key], a[key], rtol=0, atol=TOL, err_msg=key)
        else:
            assert a[key] == b[key], key


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("case", ["constant", "varying"])
def test_current_matches_live_reference(case: str, method: str) -> None:
    mission = _mission(CASES[case])
    ref = simulate(mission, method=method)
    fast = simulate_fast(mission, method=method)
    assert fast.log.columns == ref.log.columns
    assert fast.log.data.shape == ref.log.data.shape
    np.testing.assert_allclose(fast.log.data, ref.log.data, rtol=0, atol=TOL)
    _assert_same_summary(fast.summary, ref.summary)
    assert fast.summary["disturbances"]["current_m_s"] == CURRENT


def test_variation_only_matches_live_reference() -> None:
    """A varying current about zero (no ``current_m_s``), on a shorter run."""
    mission = replace(_mission(CASES["variation-only"]), duration=1.0)
    ref = simulate(mission)
    fast = simulate_fast(mission)
    np.testing.assert_allclose(fast.log.data, ref.log.data, rtol=0, atol=TOL)
    _assert_same_summary(fast.summary, ref.summary)


def test_the_current_moves_the_vehicle() -> None:
    """The drift is really applied: first step is pure drift, and it changes the log."""
    calm = simulate_fast(_mission())
    drifted = simulate_fast(_mission(CASES["varying"]))
    dt = calm.mission.dt
    step = drifted.log.data[1, 1:4] - calm.log.data[1, 1:4]
    np.testing.assert_allclose(step, np.array(CURRENT) * dt, rtol=0, atol=1e-15)  # sin(0) = 0
    assert np.max(np.abs(drifted.log.data[:, 1:4] - calm.log.data[:, 1:4])) > 1e-2


@pytest.mark.parametrize(
    "table",
    [
        {},
        {"seed": 3},
        {"current_m_s": [0.0, 0.0, 0.0]},
        {"current_variation": {"amplitude_m_s": [0.0, 0.0, 0.0], "period_s": 2.0}},
        {"noise_q": {"position_m": 0.0, "angle_deg": 0.0, "joint_deg": 0.0}},
    ],
)
def test_a_table_without_effect_is_the_undisturbed_fast_run(table: dict[str, Any]) -> None:
    calm = simulate_fast(_mission())
    quiet = simulate_fast(_mission(table))
    np.testing.assert_array_equal(quiet.log.data, calm.log.data)
    assert "disturbances" not in calm.summary
    assert "disturbances" in quiet.summary


@pytest.mark.parametrize(
    ("table", "feature"),
    [
        ({"noise_q": {"position_m": 0.01}}, "sensor noise"),
        ({"current_m_s": CURRENT, "noise_q": {"joint_deg": 0.5}}, "sensor noise"),
        ({"stuck_joint": {"joint": 2, "from_s": 1.0}}, "a stuck joint"),
        ({"current_m_s": CURRENT, "stuck_joint": {"joint": 1}}, "a stuck joint"),
    ],
)
def test_unsupported_disturbance_raises(table: dict[str, Any], feature: str) -> None:
    with pytest.raises(ControlError, match=f"does not support {feature}"):
        simulate_fast(_mission(table))


def test_moving_object_raises() -> None:
    moving = replace(_mission(CASES["constant"]), object_velocity=np.array([0.01, 0.0, 0.0]))
    with pytest.raises(ControlError, match="does not support a moving object"):
        simulate_fast(moving)


def test_campaign_runs_a_current_on_the_fast_path() -> None:
    mission = replace(_mission(CASES["varying"]), duration=0.5)
    assert simulate_best(mission)["simulator"] == "fast"
    noisy = replace(_mission({"noise_q": {"position_m": 0.01}}), duration=0.1)
    assert simulate_best(noisy)["simulator"] == "reference"
