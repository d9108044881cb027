"""Task activation conditions: the schema (the compiled condition and level are tested in
tests/backends/test_control_phase.py)."""

from __future__ import annotations

import pytest

from uvms.errors import InputError
from uvms.simulation.activation import Activation


@pytest.mark.parametrize(
    "kwargs", [{"when": "after", "after_s": -1.0}, {"when": "near", "within_m": 0.0}]
)
def test_bad_activation_raises_input_error(kwargs: dict) -> None:
    with pytest.raises(InputError):
        Activation(**kwargs)
