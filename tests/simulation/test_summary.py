"""The run summary (uvms.simulation.summary): always strict JSON, without floating-point
warnings, whatever the rows hold; each task's final error and whether it was met, against a
tolerance per task; success means every task met; a sustained sign-alternating zeta is
reported as a limit cycle."""

from __future__ import annotations

import json
import math
import tomllib
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import uvms
from uvms.simulation.loop import layout_of
from uvms.simulation.mission import mission_from_dict
from uvms.simulation.summary import (
    RunInfo,
    StreamingSummary,
    row_units,
    strict,
    task_outcome,
    yaw_target,
)
from uvms.tasks import TASK_TYPES, Depth, Heading

pytestmark = pytest.mark.tried("summaries")

MISSIONS = Path(str(resources.files("uvms") / "data" / "missions"))
DATA = Path(__file__).resolve().parents[1] / "data"


def test_strict_makes_every_non_finite_float_null_recursively() -> None:
    value = {"a": math.inf, "b": [1.0, -math.inf, {"c": np.float64("nan")}], "d": "x", "e": 2}
    assert strict(value) == {"a": None, "b": [1.0, None, {"c": None}], "d": "x", "e": 2}


def test_a_summary_of_rows_holding_inf_is_strict_json_and_warns_nothing() -> None:
    mission = uvms.load_mission("paper-grasp")
    layout = layout_of(mission)
    rows = np.zeros((3, layout.width))
    rows[:, layout.t] = [0.0, 0.01, 0.02]
    rows[2, layout.grasper] = [1e308, 1e308, np.inf]  # the norm overflows
    rows[2, layout.zeta.start] = np.inf
    acc = StreamingSummary(mission, layout)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        acc.update(rows)
        summary = acc.summary(RunInfo(backend="numpy", activated_at=[None] * 4))
    json.dumps(summary, allow_nan=False)
    assert summary["final_grasper_error_m"] is None
    assert summary["max_zeta_norm"] is None


def _paper_with(**task: object) -> dict:
    """The paper mission under the augmented method (whose lower priorities do not leak into
    the higher ones, as Algorithm 1 as printed does), with one task appended."""
    data = tomllib.loads((MISSIONS / "paper-grasp.toml").read_text())
    data["control"]["method"] = "augmented"
    data["tasks"].append(task)
    return data


def test_a_task_left_off_its_target_makes_the_run_fail_naming_the_task() -> None:
    # the grasper goes 1 m down; a depth task of lowest priority asks the vehicle to stay up
    result = uvms.simulate(mission_from_dict(_paper_with(type="depth", target_m=[0.3])))
    s = result.summary
    assert s["position_settle_time_s"] is not None  # the grasper did get there
    assert s["task_met"] == {
        "heading": True,
        "grasper_position": True,
        "roll_pitch": True,
        "joint_configuration": True,
        "depth": False,
    }
    assert s["task_final_error"]["depth"][0] < -0.1  # m: target minus value
    assert s["task_tolerance"]["depth"] == [0.01]
    assert s["success"] is False
    assert s["failure_reason"].startswith("task not met: depth (final error of z ")


def test_a_tolerance_in_the_file_decides_whether_the_task_was_met() -> None:
    loose = mission_from_dict(_paper_with(type="depth", target_m=[0.3], tolerance=5.0))
    s = uvms.simulate(loose).summary
    assert s["task_met"]["depth"] is True and s["task_tolerance"]["depth"] == [5.0]
    assert s["success"] is True and s["failure_reason"] is None


def test_the_paper_mission_meets_every_task_with_the_default_tolerances() -> None:
    s = uvms.simulate(uvms.load_mission("paper-grasp")).summary
    assert all(s["task_met"].values()) and s["success"] is True
    assert s["task_tolerance"]["heading"] == [1.0]  # deg
    assert s["task_tolerance"]["grasper_position"] == [0.01] * 3  # success_tolerance_m


@pytest.mark.parametrize("type_name", sorted(TASK_TYPES))
def test_every_task_type_has_a_file_unit_for_each_row(type_name: str) -> None:
    task = TASK_TYPES[type_name].example(uvms.load_robot("robcutt2"))
    units = row_units(task)
    assert len(units) == task.dim and set(units) <= {"m", "deg", "m3"}


def test_an_inequality_task_s_final_error_is_its_violation() -> None:
    task = Depth([0.0], lower=[0.0], upper=[1.0], buffer=[0.1])
    err, met = task_outcome(task, np.array([0.2]), (0.01,), assigned=True)
    assert err == [0.0] and met
    err, met = task_outcome(task, np.array([-0.05]), (0.01,), assigned=True)
    assert err == [pytest.approx(0.05)] and not met


def test_angle_rows_are_in_degrees_and_a_task_never_assigned_is_not_met() -> None:
    task = Heading([0.0])
    err, met = task_outcome(task, np.array([math.radians(0.5)]), (1.0,), assigned=True)
    assert err == [pytest.approx(0.5)] and met
    _, met = task_outcome(task, np.zeros(1), (1.0,), assigned=False)
    assert not met


def test_yaw_settle_time_uses_a_vehicle_attitude_task_s_yaw_target() -> None:
    data = tomllib.loads((MISSIONS / "paper-grasp.toml").read_text())
    data["tasks"][0] = {"type": "vehicle_attitude", "target_deg": [0.0, 0.0, 20.0], "k2": 2.0}
    mission = mission_from_dict(data)
    assert yaw_target(mission) == pytest.approx(math.radians(20.0))
    result = uvms.simulate(mission)
    assert result.summary["yaw_settle_time_s"] is not None
    yaw = result.log["yaw"]
    t = result.log["t"]
    settled = t >= result.summary["yaw_settle_time_s"]
    assert np.all(np.abs(np.degrees(yaw[settled]) - 20.0) < 1.0)
    assert np.abs(np.degrees(yaw[~settled][-1]) - 20.0) >= 1.0


def _cycle_summary(zeta: np.ndarray, chunks: list[int]) -> object:
    mission = uvms.load_mission("paper-grasp")
    layout = layout_of(mission)
    rows = np.zeros((zeta.shape[0], layout.width))
    rows[:, layout.t] = np.arange(zeta.shape[0]) * 0.01
    rows[:, layout.zeta] = zeta
    acc = StreamingSummary(mission, layout)
    for part in np.split(rows, np.cumsum(chunks)[:-1]):
        acc.update(part)
    return acc.summary(RunInfo(backend="numpy", activated_at=[0.0] * 4))["limit_cycle"]


@pytest.mark.parametrize("chunks", [[100], [1] * 100, [31, 2, 1, 66], [29, 71]])
def test_a_sustained_alternation_is_a_limit_cycle_whatever_the_chunking(chunks: list[int]) -> None:
    zeta = np.zeros((100, 10))
    zeta[30:, 7] = 0.2 * (-1.0) ** np.arange(70)  # dtheta_2 flips +-0.2 rad/s from row 30
    zeta[:, 0] = np.linspace(0.0, 0.3, 100)  # a smooth ramp is no cycle
    assert _cycle_summary(zeta, chunks) == {
        "component": "dtheta_2",
        "amplitude": pytest.approx(0.2),
        "since_s": pytest.approx(0.29),  # the row before the first flip
    }


def test_an_alternation_that_stops_or_is_too_small_is_no_limit_cycle() -> None:
    zeta = np.zeros((100, 10))
    zeta[30:90, 7] = 0.2 * (-1.0) ** np.arange(60)  # stops 10 rows before the end
    zeta[80:, 8] = 1e-4 * (-1.0) ** np.arange(20)  # below 1 % of the joint's rate limit
    assert _cycle_summary(zeta, [100]) is None
    zeta[95:, 7] = 0.2 * (-1.0) ** np.arange(5)  # shorter than LIMIT_CYCLE_STEPS
    assert _cycle_summary(zeta, [50, 50]) is None


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_the_classical_method_flips_the_pitch_rate_of_the_conflicting_mission(
    backend: str,
) -> None:
    mission = uvms.load_mission(DATA / "limit_cycle.toml")
    s = uvms.simulate(mission, backend=backend).summary
    cycle = s["limit_cycle"]
    assert cycle is not None and cycle["component"] == "q"
    assert cycle["amplitude"] == pytest.approx(math.radians(30.0))  # the pitch-rate limit
    assert cycle["since_s"] == pytest.approx(1.24)
    assert (
        uvms.simulate(mission.with_method("augmented"), backend=backend).summary["limit_cycle"]
        is None
    )


def _trailing_run_by_definition(
    t: np.ndarray, z: np.ndarray, threshold: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per component, the trailing alternating run, its start time and peak |d|, row by row
    from the end of the whole stream (the definition of the limit-cycle tracker)."""
    dof = z.shape[1]
    run, since, peak = np.zeros(dof, dtype=np.int64), np.full(dof, np.nan), np.zeros(dof)
    d = np.diff(z, axis=0)
    for j in range(dof):
        i = z.shape[0] - 1  # the z row whose alternation is tested: d[i - 1] against d[i - 2]
        while i >= 2:
            a, b = d[i - 1, j], d[i - 2, j]
            if not (abs(a) > threshold[j] and abs(b) > threshold[j] and np.sign(a) == -np.sign(b)):
                break
            run[j] += 1
            i -= 1
        if run[j]:
            s = z.shape[0] - 2 - run[j]  # the first alternating index: z row s + 2
            since[j], peak[j] = t[s], np.max(np.abs(d[s:, j]))
    return run, since, peak


@pytest.mark.parametrize("seed", range(6))
def test_the_limit_cycle_tracker_matches_its_definition_on_long_chunks(seed: int) -> None:
    # long oscillating tails and chunks far longer than the rows the tracker looks at first
    from uvms.simulation.summary import _LimitCycleTracker

    rng = np.random.default_rng(seed)
    rows, dof = 1500, 4
    z = rng.standard_normal((rows, dof)) * 0.001
    for j in range(dof):
        begin = int(rng.integers(0, rows))
        z[begin:, j] = (-1.0) ** np.arange(rows - begin) * rng.uniform(0.05, 0.1, rows - begin)
    t = np.arange(rows) * 0.01
    threshold = np.full(dof, 0.01)
    tracker = _LimitCycleTracker(threshold)
    done = 0
    while done < rows:
        k = int(rng.choice([1, 2, 70, 400, 2000]))
        tracker.update(t[done : done + k], z[done : done + k])
        done += k
        run, since, peak = _trailing_run_by_definition(t[:done], z[:done], threshold)
        assert np.array_equal(tracker.run, run)
        going = run > 0
        assert np.array_equal(tracker.since[going], since[going])
        assert np.array_equal(tracker.peak[going], peak[going])
