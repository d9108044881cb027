"""Task activation conditions."""

from __future__ import annotations

import pytest

from uvms.errors import InputError
from uvms.simulation.activation import Activation


def test_start_is_always_met() -> None:
    assert Activation().is_met(0.0, 100.0)


def test_after_is_met_from_its_time_on() -> None:
    a = Activation(when="after", after_s=2.0)
    assert not a.is_met(1.99, 0.0)
    assert a.is_met(2.0, 0.0)


def test_near_is_met_within_the_distance() -> None:
    a = Activation(when="near", within_m=0.3)
    assert not a.is_met(0.0, 0.31)
    assert a.is_met(0.0, 0.3)


@pytest.mark.parametrize(
    "kwargs", [{"when": "after", "after_s": -1.0}, {"when": "near", "within_m": 0.0}]
)
def test_bad_activation_raises_input_error(kwargs: dict) -> None:
    with pytest.raises(InputError):
        Activation(**kwargs)
