"""Tests of uvms.backends.numba.dynloop: the dynamic model's packing for the compiled loop.

The loop's numbers are checked against the reference by tests/backends/test_parity.py (the
``simulation.*`` variations); here, what the packing hands the loop.
"""

from __future__ import annotations

import numpy as np

import uvms
from uvms.backends.numba.dynloop import D_COL_ACTUAL, D_COL_ERR, D_COL_THRUST, pack_dynamic
from uvms.backends.numba.loop import NumbaRunner
from uvms.simulation.dynamic import DynamicPlant
from uvms.simulation.loop import ReferenceRunner, layout_of


def test_a_kinematic_mission_packs_the_disabled_placeholders() -> None:
    mission = uvms.load_mission("bluerov-grasp")
    _, _, dyn_i, _, _ = pack_dynamic(mission, layout_of(mission))
    assert dyn_i[0] == 0


def test_a_dynamic_mission_packs_its_columns_inner_steps_and_initial_state() -> None:
    mission = uvms.load_mission("bluerov-grasp").with_model("dynamic")
    layout = layout_of(mission)
    _, dyn_p, dyn_i, dyn_s, _ = pack_dynamic(mission, layout)
    assert dyn_i[0] == 1 and dyn_i[1] == mission.n_inner == 10
    assert layout.actual is not None and layout.thrust is not None
    assert dyn_i[D_COL_ACTUAL] == layout.actual.start
    assert dyn_i[D_COL_THRUST] == layout.thrust.start
    assert dyn_i[D_COL_ERR] == layout.tracking_error == layout.width - 1
    assert list(dyn_p[:3]) == [4, 8, 6]  # joints, thrusters, arm parts (the jaws too)
    plant = DynamicPlant(mission)
    np.testing.assert_array_equal(dyn_s[: plant.state.shape[0]], plant.state)


def test_the_compiled_runner_writes_the_dynamic_columns_as_the_reference() -> None:
    mission = uvms.load_mission("bluerov-grasp").with_model("dynamic")
    fast, ref = NumbaRunner(mission), ReferenceRunner(mission)
    out_fast = np.zeros((20, fast.layout.width))
    out_ref = np.zeros((20, ref.layout.width))
    assert fast.advance(out_fast) == ref.advance(out_ref) == 20
    thrust = fast.layout.thrust
    assert thrust is not None and np.all(out_ref[:, thrust] != 0.0)
    np.testing.assert_allclose(out_fast, out_ref, rtol=0, atol=1e-9)
