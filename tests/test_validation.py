"""Input conversion (uvms._validation): complex numbers are refused, not truncated; a far
component is named."""

from __future__ import annotations

import numpy as np
import pytest

from uvms._validation import as_matrix, as_vector, far_component
from uvms.errors import InputError

pytestmark = pytest.mark.tried("summaries")


@pytest.mark.parametrize(
    "value", [np.array([1.0, 2.0 + 0.5j]), [1.0, 2j], np.zeros(2, dtype=np.complex128)]
)
def test_a_complex_vector_is_refused_not_truncated(value: object) -> None:
    with pytest.raises(InputError, match=r"^v: expected real numbers, got complex values"):
        as_vector(value, "v", 2)  # type: ignore[arg-type]


def test_a_complex_matrix_is_refused_not_truncated() -> None:
    with pytest.raises(InputError, match=r"^M: expected real numbers"):
        as_matrix(np.eye(2) * 1j, "M", (2, 2))


def test_far_component_names_the_first_component_beyond_the_bound() -> None:
    assert far_component(np.array([1.0, -5.0]), "q", 10.0, "m") is None
    assert far_component(np.array([1.0, -50.0, 60.0]), "q", 10.0, "m") == (
        "q: q[1] = -50 is beyond +-10 (m)"
    )
