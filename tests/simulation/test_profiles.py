"""Reference profiles: the timing laws s(tau) and their rates."""

from __future__ import annotations

import numpy as np
import pytest

from uvms.errors import InputError
from uvms.simulation.profiles import Profile


@pytest.mark.parametrize("shape", ["quintic", "trapezoidal"])
def test_profile_goes_from_0_to_1_and_stays(shape: str) -> None:
    p = Profile(shape=shape, duration_s=4.0)
    assert p.timing(0.0) == (0.0, 0.0)
    assert p.timing(4.0) == (1.0, 0.0)
    assert p.timing(10.0) == (1.0, 0.0)
    s = np.array([p.timing(t)[0] for t in np.linspace(0, 4, 401)])
    assert np.all(np.diff(s) >= -1e-15)


@pytest.mark.parametrize("shape", ["quintic", "trapezoidal"])
def test_profile_rate_is_the_derivative_of_progress(shape: str) -> None:
    p = Profile(shape=shape, duration_s=3.0, accel_fraction=0.3)
    h = 1e-6
    for t in np.linspace(0.05, 2.95, 37):
        fd = (p.timing(t + h)[0] - p.timing(t - h)[0]) / (2 * h)
        assert p.timing(t)[1] == pytest.approx(fd, abs=1e-7)


def test_quintic_starts_and_ends_at_rest_with_peak_rate_15_over_8T() -> None:
    p = Profile(shape="quintic", duration_s=2.0)
    assert p.timing(1e-9)[1] < 1e-12
    assert p.timing(2.0 - 1e-9)[1] < 1e-12
    assert p.timing(1.0)[1] == pytest.approx(15.0 / 8.0 / 2.0)


def test_step_profile_is_at_the_target_at_once() -> None:
    assert Profile().timing(0.0) == (1.0, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"shape": "quintic", "duration_s": 0.0}, "duration_s"),
        ({"shape": "spline", "duration_s": 1.0}, "shape"),
        ({"shape": "trapezoidal", "duration_s": 1.0, "accel_fraction": 0.7}, "accel_fraction"),
    ],
)
def test_bad_profile_raises_input_error_naming_the_field(kwargs: dict, key: str) -> None:
    with pytest.raises(InputError, match=key):
        Profile(**kwargs)
