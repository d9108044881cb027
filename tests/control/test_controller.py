"""API misuse of uvms.Controller (uvms.control.controller) is a uvms error naming the
argument, not a raw TypeError, AttributeError or ValueError."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

import uvms
from uvms.tasks import GrasperPosition

pytestmark = pytest.mark.tried("summaries")

ROBOT = uvms.load_robot("robcutt2")


def _controller() -> uvms.Controller:
    return uvms.Controller(ROBOT, [GrasperPosition([1.0, 2.0, 3.0])], backend="numpy")


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: GrasperPosition([1.0, 2.0, 3.0], k2="2"), r"k2: expected a number, got '2'"),
        (lambda: uvms.Controller(ROBOT, [None]), r"tasks\[0\]: expected a uvms task"),
        (lambda: uvms.Controller(ROBOT, None), r"tasks: expected a sequence of tasks"),
        (lambda: _controller().solve(np.zeros(10) + 1j), r"q: expected real numbers"),
        (lambda: _controller().solve(np.full(10, 1e308)), r"q: q\[0\] = 1e\+308 is beyond"),
        (lambda: _controller().solve(np.zeros(10), active="x"), r"active"),
    ],
)
def test_api_misuse_is_a_uvms_error_naming_the_argument(
    build: Callable[[], object], match: str
) -> None:
    with pytest.raises(uvms.UvmsError, match=match):
        build()


def test_simulate_given_a_name_says_to_load_the_mission() -> None:
    with pytest.raises(uvms.InputError, match=r"load it with uvms\.load_mission"):
        uvms.simulate("paper-grasp")  # type: ignore[arg-type]
