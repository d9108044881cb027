"""The closed loop's stops (uvms.simulation.loop): a diverging run ends with the reason
"diverged at t = ... s", alike on both backends, without floating-point warnings; a
representation singularity ends both backends' runs alike."""

from __future__ import annotations

import json
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import uvms
from tools.robustness.singularity import CASES, case_mission
from uvms.simulation.loop import DIVERGENCE_BOUND, divergence, layout_of, state_divergence
from uvms.simulation.simulate import simulate

pytestmark = pytest.mark.tried("summaries")

DATA = Path(__file__).resolve().parents[1] / "data"
BACKENDS = ("numpy", "numba")


def _diverging() -> uvms.Mission:
    """k2 dt = 2.5 on a vehicle-position task and no velocity limits: |e| grows 1.5x a step."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", uvms.errors.UvmsWarning)  # the k2 dt >= 2 warning
        mission = uvms.load_mission(DATA / "diverging.toml")
    return replace(mission, velocity_limits=np.full(mission.robot.dof, np.inf))


def _same_result(a: uvms.Result, b: uvms.Result) -> None:
    assert a.log.data.shape == b.log.data.shape
    np.testing.assert_allclose(a.log.data, b.log.data, rtol=1e-10, atol=1e-10)
    skip = {"backend", "wall_time_s"}
    assert a.summary.keys() == b.summary.keys()
    for key in a.summary.keys() - skip:
        _close(a.summary[key], b.summary[key], key)


def _close(va: object, vb: object, key: str) -> None:
    """Summary values agree: floats (also inside lists and dicts) to 1e-9, the rest exactly."""
    if isinstance(va, dict) and isinstance(vb, dict):
        assert va.keys() == vb.keys(), key
        for k in va:
            _close(va[k], vb[k], f"{key}.{k}")
    elif isinstance(va, list) and isinstance(vb, list):
        assert len(va) == len(vb), key
        for i, (x, y) in enumerate(zip(va, vb, strict=True)):
            _close(x, y, f"{key}[{i}]")
    elif isinstance(va, float):
        assert va == pytest.approx(vb, rel=1e-9, abs=1e-9), key
    else:
        assert va == vb, key


def test_a_diverging_loop_stops_with_the_reason_diverged_on_both_backends() -> None:
    mission = _diverging()
    results = [simulate(mission, backend=b) for b in BACKENDS]
    for r in results:
        s = r.summary
        assert s["success"] is False
        assert s["failure_reason"].startswith("diverged at t = 0.38 s: ")
        assert s["aborted_at_s"] == pytest.approx(0.38)
        assert r.log.data.shape[0] == 38  # the log ends at the step before
        assert np.all(np.abs(r.log.data[:, r.log.columns.index("x")]) <= DIVERGENCE_BOUND)
        json.dumps(s, allow_nan=False)
    _same_result(*results)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_diverging_run_raises_no_floating_point_warning(backend: str) -> None:
    mission = _diverging()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = simulate(mission, backend=backend)
    assert result.summary["failure_reason"].startswith("diverged")


def test_the_saturated_diverging_loop_does_not_count_as_diverged() -> None:
    # the file's own limits (1e3 m/s) bind: the error stays bounded (it cycles), no stop
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", uvms.errors.UvmsWarning)
        mission = uvms.load_mission(DATA / "diverging.toml")
    result = simulate(mission, backend="numpy")
    assert result.log.data.shape[0] == mission.steps + 1
    assert "aborted_at_s" not in result.summary


def test_state_divergence_names_the_bound_and_passes_a_bounded_state() -> None:
    q = np.zeros(10)
    assert state_divergence(q, 1.0) is None
    q[7] = 2 * DIVERGENCE_BOUND
    assert state_divergence(q, 1.0) == (
        "diverged at t = 1 s: the configuration q is not finite or beyond +-1e+07 (m, rad)"
    )
    q[7] = np.nan
    assert state_divergence(q, 1.0) is not None


def test_divergence_names_the_non_finite_column_group() -> None:
    mission = uvms.load_mission("paper-grasp")
    layout = layout_of(mission)
    row = np.zeros(layout.width)
    assert divergence(row, layout, 0.5) is None
    row[layout.command.start + 2] = np.inf
    assert divergence(row, layout, 0.5) == "diverged at t = 0.5 s: non-finite command"
    row[layout.zeta.start] = np.nan
    assert divergence(row, layout, 0.5) == "diverged at t = 0.5 s: non-finite velocity zeta"


def test_pitch_at_minus_90_deg_ends_both_backends_runs_with_the_same_result() -> None:
    case = next(c for c in CASES if c.name == "pitch-to-minus-90")
    mission = case_mission(case)
    results = [simulate(mission, backend=b) for b in BACKENDS]
    for r in results:
        assert r.summary["failure_reason"].startswith("representation singularity at t = ")
    _same_result(*results)
