"""Damping rules: bounds, exactness away from singularities, shape of the bell, resolution."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uvms.control import (
    DAMPING_NAMES,
    BellDamping,
    ChiaveriniDamping,
    ConstantDamping,
    DampingRule,
    NakamuraDamping,
    NoDamping,
    pinv,
    resolve_damping,
)
from uvms.errors import ControlError

FINITE_BOUND_RULES = [
    ConstantDamping(),
    ConstantDamping(lam=0.3),
    BellDamping(),
    BellDamping(epsilon=0.1, lambda_max=0.01),
    BellDamping(epsilon=0.05, lambda_max=0.5),
    ChiaveriniDamping(),
    ChiaveriniDamping(epsilon=0.05, lambda_max=0.02),
    ChiaveriniDamping(epsilon=0.05, lambda_max=0.2),
    ChiaveriniDamping(epsilon=0.2, lambda_max=0.1),
]


def orthonormal(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(n, k)))
    return q[:, :k]


def matrix_with_singular_values(rng: np.random.Generator, m: int, n: int, s: np.ndarray):
    k = len(s)
    return orthonormal(rng, m, k) @ np.diag(s) @ orthonormal(rng, n, k).T


def spd(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.normal(size=(n, n))
    return np.diag(rng.uniform(0.5, 2.0, n)) + 0.1 * a @ a.T


def rule_id(rule: DampingRule) -> str:
    return repr(rule)


def sup_of_gains(rule: DampingRule) -> float:
    """Dense numerical sup of the gains over vectors of singular values with minimum ``t``."""
    grid = np.unique(np.concatenate([np.geomspace(1e-6, 5.0, 1500), np.linspace(0, 0.5, 1501)]))
    best = 0.0
    for t in grid[grid < 0.5]:
        s = np.concatenate([[t], grid[grid >= t]])  # uniform rules see s_min = t
        best = max(best, float(rule.inverse_gains(s).max()))
    return best


@pytest.mark.parametrize("rule", FINITE_BOUND_RULES, ids=rule_id)
def test_pinv_norm_stays_below_bound_as_smallest_singular_value_goes_to_zero(rule):
    rng = np.random.default_rng(1)
    W = spd(rng, 6)
    C = np.linalg.cholesky(W)
    for s_min in [*np.geomspace(1.0, 1e-14, 40), 0.0]:
        J = matrix_with_singular_values(rng, 3, 6, np.array([2.0, 0.7, s_min]))
        plain = np.linalg.norm(pinv(J, rule), 2)
        weighted = np.linalg.norm(C.T @ pinv(J, rule, W), 2)  # ||J~^+||_2
        assert np.isfinite(plain) and np.isfinite(weighted)
        assert plain <= rule.bound() * (1 + 1e-12)
        assert weighted <= rule.bound() * (1 + 1e-12)


@pytest.mark.parametrize("rule", FINITE_BOUND_RULES, ids=rule_id)
def test_bound_is_the_supremum_of_the_gains(rule):
    sup = sup_of_gains(rule)
    assert sup <= rule.bound() * (1 + 1e-12)
    assert sup >= rule.bound() * (1 - 2e-3)


def test_constant_damping_bound_is_one_over_two_lambda():
    rule = ConstantDamping(lam=0.2)
    assert rule.bound() == pytest.approx(2.5, rel=1e-15)
    assert rule.inverse_gains(np.array([0.2]))[0] == pytest.approx(2.5, rel=1e-15)


def test_bell_bound_for_equal_parameters_is_1_066_over_epsilon():
    eps = 0.05
    u = (1 + math.sqrt(13)) / 6  # root of 3u^2 - u - 1 = 0
    expected = math.sqrt(u) / (eps * (u + (1 - u) ** 2))
    assert BellDamping(eps, eps).bound() == pytest.approx(expected, rel=1e-14)
    assert BellDamping(eps, eps).bound() * eps == pytest.approx(1.06636, abs=1e-5)


@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 6), extra=st.integers(0, 4))
@settings(max_examples=40, deadline=None)
def test_bell_equals_exact_pinv_when_every_weighted_singular_value_exceeds_epsilon(seed, m, extra):
    rng = np.random.default_rng(seed)
    n = m + extra
    W = np.diag(rng.uniform(0.5, 2.0, n))
    s = rng.uniform(0.08, 3.0, m)  # weighted values >= 0.08 / sqrt(2) > epsilon = 0.05
    J = matrix_with_singular_values(rng, m, n, s)
    exact = pinv(J, NoDamping(), W)
    bell = pinv(J, BellDamping(), W)
    assert np.max(np.abs(bell - exact)) <= 1e-12 * np.max(np.abs(exact))


def test_bell_gains_are_exactly_inverse_at_and_above_epsilon():
    rule = BellDamping(epsilon=0.05, lambda_max=0.05)
    s = np.array([0.05, 0.050001, 0.3, 3.0])
    np.testing.assert_array_equal(rule.inverse_gains(s), 1.0 / s)


def test_bell_damping_is_maximal_at_zero_decreasing_and_c1_at_epsilon():
    rule = BellDamping(epsilon=0.05, lambda_max=0.04)
    s = np.linspace(0.0, 0.05, 1001)
    lam2 = rule.damping_squared(s)
    assert lam2[0] == pytest.approx(0.04**2, rel=1e-15)
    assert np.all(np.diff(lam2) < 0)
    assert lam2[-1] == 0.0
    # C^1: lambda^2 (eps - d) = 4 lambda_max^2 d^2 / eps^2 + O(d^3), so the slope tends to 0.
    for d in [1e-3, 1e-4, 1e-5]:
        value = rule.damping_squared(np.array([0.05 - d]))[0]
        assert value == pytest.approx(4 * 0.04**2 * d**2 / 0.05**2, rel=3 * d / 0.05)


def test_no_damping_drops_singular_values_at_the_rank_threshold():
    rule = NoDamping(rtol=1e-10)
    # s_max > 1: relative threshold 1e-10 * 5
    g = rule.inverse_gains(np.array([5.0, 6e-10, 5e-10, 0.0]))
    np.testing.assert_array_equal(g, [0.2, 1 / 6e-10, 0.0, 0.0])
    # s_max < 1: absolute floor 1e-10
    g = rule.inverse_gains(np.array([1e-3, 2e-10, 1e-10]))
    np.testing.assert_array_equal(g, [1e3, 1 / 2e-10, 0.0])
    # a matrix of round-off only has rank 0
    np.testing.assert_array_equal(rule.inverse_gains(np.array([3e-16, 1e-17])), [0.0, 0.0])
    assert rule.bound() == math.inf


def test_chiaverini_damping_is_uniform_and_zero_above_epsilon():
    rule = ChiaveriniDamping(epsilon=0.1, lambda_max=0.05)
    s = np.array([2.0, 0.5, 0.04])
    lam2 = 0.05**2 * (1 - (0.04 / 0.1) ** 2)
    np.testing.assert_allclose(rule.inverse_gains(s), s / (s**2 + lam2), rtol=1e-15)
    s = np.array([2.0, 0.1])
    np.testing.assert_array_equal(rule.inverse_gains(s), 1.0 / s)


def test_nakamura_damping_follows_manipulability_and_is_zero_above_w0():
    rule = NakamuraDamping(w0=0.01, lambda0=0.05)
    s = np.array([0.2, 0.01])  # w = 0.002 < w0
    lam2 = 0.05**2 * (1 - 0.002 / 0.01) ** 2
    np.testing.assert_allclose(rule.inverse_gains(s), s / (s**2 + lam2), rtol=1e-15)
    s = np.array([2.0, 0.1])  # w = 0.2 >= w0
    np.testing.assert_array_equal(rule.inverse_gains(s), 1.0 / s)
    # exact singularity: w = 0, full damping lambda0, gain <= 1 / (2 lambda0)
    assert rule.inverse_gains(np.array([1.0, 0.0])).max() <= 1 / (2 * 0.05)


def test_nakamura_gain_is_unbounded_when_manipulability_exceeds_w0_with_a_tiny_singular_value():
    rule = NakamuraDamping(w0=0.01, lambda0=0.05)
    assert rule.bound() == math.inf
    g = rule.inverse_gains(np.array([1e5, 1e-6]))  # w = 0.1 >= w0: no damping at all
    assert g[1] == pytest.approx(1e6, rel=1e-12)


@given(
    seed=st.integers(0, 2**32 - 1),
    k=st.integers(1, 5),
    s_max=st.floats(0.05, 4.0),
    w0=st.floats(1e-4, 1.0),
    lambda0=st.floats(1e-3, 0.5),
)
@settings(max_examples=100, deadline=None)
def test_nakamura_conditional_bound_holds_for_bounded_singular_values(seed, k, s_max, w0, lambda0):
    rule = NakamuraDamping(w0=w0, lambda0=lambda0)
    rng = np.random.default_rng(seed)
    bound = rule.bound_for(s_max, k)
    for _ in range(20):
        s = s_max * rng.uniform(0, 1, k) ** rng.uniform(1, 30)
        s[0] = s_max * rng.uniform(0.5, 1.0)
        assert rule.inverse_gains(s).max() <= bound * (1 + 1e-12)


def test_resolve_damping_maps_names_none_and_rules():
    assert resolve_damping(None) == BellDamping()
    assert resolve_damping("none") == NoDamping()
    assert resolve_damping("dls") == ConstantDamping()
    assert resolve_damping("constant") == ConstantDamping()
    assert resolve_damping("Bell") == BellDamping()
    assert resolve_damping("nakamura") == NakamuraDamping()
    assert resolve_damping("chiaverini") == ChiaveriniDamping()
    custom = BellDamping(epsilon=0.2, lambda_max=0.1)
    assert resolve_damping(custom) is custom


def test_resolve_damping_rejects_unknown_name_listing_valid_names():
    with pytest.raises(ControlError) as err:
        resolve_damping("levenberg")
    msg = str(err.value)
    assert "'levenberg'" in msg
    for name in DAMPING_NAMES:
        assert name in msg


def test_resolve_damping_rejects_other_types():
    with pytest.raises(ControlError, match=r"expected a DampingRule.*got float"):
        resolve_damping(0.1)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("factory", "field", "value"),
    [
        (lambda v: ConstantDamping(lam=v), "ConstantDamping.lam", -0.1),
        (lambda v: ConstantDamping(lam=v), "ConstantDamping.lam", 0.0),
        (lambda v: BellDamping(epsilon=v), "BellDamping.epsilon", -0.05),
        (lambda v: BellDamping(lambda_max=v), "BellDamping.lambda_max", -1.0),
        (lambda v: BellDamping(lambda_max=v), "BellDamping.lambda_max", math.nan),
        (lambda v: ChiaveriniDamping(epsilon=v), "ChiaveriniDamping.epsilon", -2.0),
        (lambda v: ChiaveriniDamping(lambda_max=v), "ChiaveriniDamping.lambda_max", -0.01),
        (lambda v: NakamuraDamping(w0=v), "NakamuraDamping.w0", -0.01),
        (lambda v: NakamuraDamping(lambda0=v), "NakamuraDamping.lambda0", math.inf),
        (lambda v: NoDamping(rtol=v), "NoDamping.rtol", -1e-10),
        (lambda v: NoDamping(rtol=v), "NoDamping.rtol", 1.5),
    ],
)
def test_invalid_damping_parameters_raise_naming_field_and_value(factory, field, value):
    with pytest.raises(ControlError) as err:
        factory(value)
    assert field in str(err.value)
    assert repr(value) in str(err.value)


def test_damping_rules_are_frozen():
    rule = BellDamping()
    with pytest.raises(dataclasses.FrozenInstanceError):
        rule.epsilon = 1.0  # type: ignore[misc]
