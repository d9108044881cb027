"""simulate_fast gives the reference's log and summary (uvms.simulate) to ~1e-9."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from uvms import load_mission, simulate
from uvms.control import METHODS, NoDamping
from uvms.errors import ControlError
from uvms.fast import simulate_fast, warm_up
from uvms.simulation import Activation, Mission, Profile, TaskSpec
from uvms.tasks import Depth, GrasperOrientation, VehiclePosition

DATA = Path(__file__).resolve().parent / "data"
TOL = 1e-9
#: Steps of the live comparisons (the reference costs ~5-30 ms a step).
SHORT_S = 0.4


@pytest.fixture(scope="module")
def mission() -> Mission:
    return load_mission("paper-grasp")


def _compare(fast_log: np.ndarray, ref_log: np.ndarray) -> None:
    assert fast_log.shape == ref_log.shape
    np.testing.assert_allclose(fast_log, ref_log, rtol=0, atol=TOL)


def test_warm_up_reports_time() -> None:
    assert warm_up() > 0.0


@pytest.mark.parametrize("method", METHODS)
def test_whole_paper_mission_matches_stored_reference(mission: Mission, method: str) -> None:
    """Every 5th row of the whole 2500-step mission, against the stored reference log."""
    stored = np.load(DATA / f"paper-grasp-{method}.npz")
    fast = simulate_fast(mission, method=method)
    assert list(stored["columns"]) == fast.log.columns
    _compare(fast.log.data[stored["rows"]], stored["data"])
    assert fast.summary["method"] == method
    assert fast.summary["success"]


@pytest.mark.parametrize("method", METHODS)
def test_live_reference_short(mission: Mission, method: str) -> None:
    """The first steps against a live reference run (also guards the stored logs' freshness:
    if this fails, rerun tests/fast/make_reference_logs.py after fixing the cause)."""
    short = replace(mission, duration=SHORT_S)
    ref = simulate(short, method=method)
    fast = simulate_fast(short, method=method)
    assert fast.log.columns == ref.log.columns
    _compare(fast.log.data, ref.log.data)
    stored = np.load(DATA / f"paper-grasp-{method}.npz")
    keep = stored["rows"] <= short.steps
    _compare(ref.log.data[stored["rows"][keep]], stored["data"][keep])
    a = {k: v for k, v in ref.summary.items() if k != "wall_time_s"}
    b = {k: v for k, v in fast.summary.items() if k != "wall_time_s"}
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], float | list):
            np.testing.assert_allclose(b[key], a[key], rtol=0, atol=TOL, err_msg=key)
        else:
            assert a[key] == b[key], key


@pytest.mark.parametrize("method", METHODS)
def test_other_profiles_activations_and_tasks(mission: Mission, method: str) -> None:
    """Step and trapezoidal profiles, 'after' activations, saturation, vehicle tasks."""
    specs = list(mission.tasks)
    specs[1] = replace(specs[1], profile=Profile("trapezoidal", 0.5, 0.2))
    specs[3] = replace(specs[3], activation=Activation("after", after_s=0.1))
    specs.append(TaskSpec(Depth([1.5]), Profile("step"), Activation("after", after_s=0.2)))
    specs.append(
        TaskSpec(
            VehiclePosition([0.5, 0.0, 0.0]),
            Profile("quintic", 0.3),
            Activation("near", within_m=5.0),
        )
    )
    tight = np.array(mission.velocity_limits) * 0.3  # forces saturation
    variant = replace(
        mission, tasks=tuple(specs), duration=0.5, velocity_limits=tight, damping=NoDamping()
    )
    ref = simulate(variant, method=method)
    fast = simulate_fast(variant, method=method)
    _compare(fast.log.data, ref.log.data)
    assert fast.summary["max_saturation_scale"] < 1.0
    assert math.isclose(
        fast.summary["max_saturation_scale"], ref.summary["max_saturation_scale"], abs_tol=TOL
    )
    assert fast.summary["assigned_at_s"] == ref.summary["assigned_at_s"]


def test_unsupported_task_raises(mission: Mission) -> None:
    specs = (*mission.tasks, TaskSpec(GrasperOrientation([0.0, 0.0, 0.0])))
    with pytest.raises(ControlError, match="does not support GrasperOrientation"):
        simulate_fast(replace(mission, tasks=specs))


def test_disturbed_or_moving_object_mission_raises(mission: Mission) -> None:
    if not hasattr(mission, "object_velocity"):
        pytest.skip("this Mission has no moving-object field")
    moving = replace(mission, object_velocity=np.array([0.01, 0.0, 0.0]))
    with pytest.raises(ControlError, match="does not support"):
        simulate_fast(moving)
