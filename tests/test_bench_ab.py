"""benchmarks/bench_ab.py pairs its batches fairly: the same calls on both sides, the order
alternating, every case in every round (fake workers here; no benchmark runs)."""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType
from typing import Any

import numpy as np
import pytest


@pytest.fixture(scope="module")
def bench(load_script: Callable[[str], ModuleType]) -> ModuleType:
    return load_script("benchmarks/bench_ab.py")


class FakeSide:
    """Answers like a timing worker; per-call times ``call_s[case]``; logs every request."""

    def __init__(self, name: str, call_s: dict[str, float], log: list[tuple[str, str]]) -> None:
        self.name = name
        self.cases = list(call_s)
        self._call_s = call_s
        self._log = log

    def ask(self, request: str) -> dict[str, Any]:
        self._log.append((self.name, request))
        words = request.split()
        t = self._call_s[words[1]]
        if words[0] == "calibrate":
            return {"call_s": t}
        return {"wall": t, "cpu": t / 2}


def test_each_pair_times_the_same_calls_on_both_sides_in_alternating_order(
    bench: ModuleType,
) -> None:
    log: list[tuple[str, str]] = []
    a = {"step_flat/paper": 1e-5, "mission/paper": 0.01}
    b = {"step_flat/paper": 2e-5, "mission/paper": 0.005}
    sides = {"A": FakeSide("A", a, log), "B": FakeSide("B", b, log)}
    out = bench.interleaved(sides, rounds=4)
    runs = [(side, req) for side, req in log if req.startswith("run ")]
    assert len(runs) == 2 * 2 * 4  # two sides, two cases, four rounds
    pairs = [runs[i : i + 2] for i in range(0, len(runs), 2)]
    orders = [tuple(side for side, _ in pair) for pair in pairs]
    # round r, case c: A first when r + c is even
    assert orders == [("A", "B"), ("B", "A"), ("B", "A"), ("A", "B")] * 2
    for (_, req1), (_, req2) in pairs:
        assert req1 == req2  # the same case and the same number of calls
    # the slower side's calibration sets the calls: 20 ms of B's steps, 60 ms of A's missions
    assert {req for _, req in runs} == {"run step_flat/paper 1000", "run mission/paper 6"}
    assert out["A"]["step_flat/paper"] == [1e-5] * 4
    assert out["B"]["cpu:mission/paper"] == [0.0025] * 4


def test_median_interval_takes_the_binomial_order_statistics_with_95_percent_coverage(
    bench: ModuleType,
) -> None:
    # n = 11: P(2 <= B <= 9) = 0.988 >= 0.95 and P(3 <= B <= 8) = 0.935 < 0.95, so l = 2
    assert bench.median_interval(np.arange(11.0)[::-1]) == (1.0, 9.0)
    # n = 61: l = 23 (coverage 0.960; l = 24 gives 0.928), the 23rd and 39th smallest
    assert bench.median_interval(np.arange(61.0)) == (22.0, 38.0)
    # five samples cannot reach 0.95 (the full range covers 1 - 2 / 32): the whole range
    assert bench.median_interval(np.array([3.0, 1.0, 2.0, 5.0, 4.0])) == (1.0, 5.0)
