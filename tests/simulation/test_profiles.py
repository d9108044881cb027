"""Reference profiles: the schema (the compiled timing law is tested in
tests/backends/test_numba_profiles.py)."""

from __future__ import annotations

import pytest

from uvms.errors import InputError
from uvms.simulation.profiles import Profile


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
