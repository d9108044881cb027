"""Typed records (uvms.backends.numba.records): declared once, allocated to their shapes."""

from __future__ import annotations

import numpy as np
import pytest

from uvms.backends.numba.missionpack import MissionData
from uvms.backends.numba.records import Field, allocate, record
from uvms.errors import InputError

Demo = record(
    "Demo",
    __name__,
    (
        Field("dt", "f", (), "a step, s"),
        Field("count", "i", (), "a count"),
        Field("table", "f", ("n", 2), "a table"),
        Field("flags", "i", ("n",), "flags"),
        Field("k", "i", (1,), "a mutable scalar"),
    ),
)


def test_a_record_is_a_named_tuple_of_its_declared_fields_with_a_docstring() -> None:
    assert Demo._fields == ("dt", "count", "table", "flags", "k")
    assert [f.name for f in Demo.FIELDS] == list(Demo._fields)
    assert "``table`` (float, (n, 2)): a table" in Demo.__doc__


def test_allocate_makes_zeroed_writable_contiguous_arrays_of_the_declared_kinds() -> None:
    d = allocate(Demo, {"n": 3}, dt=0.01, count=np.int64(4))
    assert d.dt == 0.01 and type(d.dt) is float and d.count == 4 and type(d.count) is int
    assert d.table.shape == (3, 2) and d.table.dtype == np.float64 and not d.table.any()
    assert d.flags.dtype == np.int64 and d.k.shape == (1,)
    for arr in (d.table, d.flags, d.k):
        assert arr.flags.c_contiguous and arr.flags.writeable


def test_a_given_array_is_copied_and_checked_against_its_shape() -> None:
    source = np.ones((2, 2))
    source.flags.writeable = False
    d = allocate(Demo, {"n": 2}, dt=1.0, count=0, table=source)
    d.table[0, 0] = 5.0
    assert source[0, 0] == 1.0 and d.table.flags.writeable
    with pytest.raises(InputError, match=r"Demo.table: expected shape \(3, 2\)"):
        allocate(Demo, {"n": 3}, dt=1.0, count=0, table=source)


@pytest.mark.parametrize(
    ("sizes", "values", "match"),
    [
        ({"n": 2}, {"count": 0}, "scalar field 'dt'"),
        ({"n": 2}, {"dt": 1.0, "count": 0, "other": 1}, "unknown fields"),
        ({}, {"dt": 1.0, "count": 0}, "no size 'n'"),
    ],
)
def test_allocate_names_what_is_missing_or_unknown(
    sizes: dict[str, int], values: dict[str, object], match: str
) -> None:
    with pytest.raises(InputError, match=match):
        allocate(Demo, sizes, **values)


def test_a_bad_kind_is_refused_at_declaration() -> None:
    with pytest.raises(InputError, match="kind 'x'"):
        record("Bad", __name__, (Field("a", "x", (), "?"),))


def test_the_mission_records_document_every_field() -> None:
    assert all(f.doc for f in MissionData.FIELDS)
    assert len(set(MissionData._fields)) == len(MissionData.FIELDS)
