"""The reference profiles' timing law (uvms.backends.numba.profiles.profile_timing, the one
definition the mission loop uses), on the shapes of uvms.simulation.profiles.Profile."""

from __future__ import annotations

import numpy as np
import pytest

from uvms.backends.numba.profiles import PROFILE_CODES, profile_timing
from uvms.simulation.profiles import Profile


def timing(p: Profile, tau: float) -> tuple[float, float]:
    s, s_dot = profile_timing(PROFILE_CODES[p.shape], p.duration_s, p.accel_fraction, tau)
    return float(s), float(s_dot)


@pytest.mark.parametrize("shape", ["quintic", "trapezoidal"])
def test_profile_goes_from_0_to_1_and_stays(shape: str) -> None:
    p = Profile(shape=shape, duration_s=4.0)
    assert timing(p, 0.0) == (0.0, 0.0)
    assert timing(p, 4.0) == (1.0, 0.0)
    assert timing(p, 10.0) == (1.0, 0.0)
    s = np.array([timing(p, t)[0] for t in np.linspace(0, 4, 401)])
    assert np.all(np.diff(s) >= -1e-15)


@pytest.mark.parametrize("shape", ["quintic", "trapezoidal"])
def test_profile_rate_is_the_derivative_of_progress(shape: str) -> None:
    p = Profile(shape=shape, duration_s=3.0, accel_fraction=0.3)
    h = 1e-6
    for t in np.linspace(0.05, 2.95, 37):
        fd = (timing(p, t + h)[0] - timing(p, t - h)[0]) / (2 * h)
        assert timing(p, t)[1] == pytest.approx(fd, abs=1e-7)


def test_quintic_starts_and_ends_at_rest_with_peak_rate_15_over_8T() -> None:
    p = Profile(shape="quintic", duration_s=2.0)
    assert timing(p, 1e-9)[1] < 1e-12
    assert timing(p, 2.0 - 1e-9)[1] < 1e-12
    assert timing(p, 1.0)[1] == pytest.approx(15.0 / 8.0 / 2.0)


def test_step_profile_is_at_the_target_at_once() -> None:
    assert timing(Profile(), 0.0) == (1.0, 0.0)
