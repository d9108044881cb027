"""iCAT: the paper's regularised inverse, exactness when fully active, continuity, priority."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from uvms.control import (
    BellDamping,
    ChiaveriniDamping,
    ConstantDamping,
    NakamuraDamping,
    NoDamping,
    pinv,
    task_priority,
)
from uvms.control.activation import inequality_activation, inequality_reference
from uvms.control.methods.icat import DEFAULT_ETA, icat_increments, regularized_pinv
from uvms.control.pinv import make_metric
from uvms.errors import ControlError, InputError

EPS = BellDamping().epsilon
RULES = [BellDamping(), ConstantDamping(), BellDamping(epsilon=0.3, lambda_max=0.2)]


def orthonormal_rows(rng: np.random.Generator, k: int, n: int) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return q[:, :k].T


def random_stack(rng, n, sizes):
    Js = [rng.normal(size=(m, n)) for m in sizes]
    vs = [rng.normal(size=m) for m in sizes]
    return Js, vs


def total(incs):
    out = np.zeros_like(incs[0])
    for d in incs:
        out = out + d
    return out


def solve(Js, vs, acts, rule=None, eta=DEFAULT_ETA):
    return total(icat_increments(Js, vs, acts, rule, eta=eta))


def ones(Js):
    return [np.ones(J.shape[0]) for J in Js]


def min_projected_singular_value(Js):
    """Smallest singular value of every J_k restricted to the null space of the levels above."""
    n = Js[0].shape[1]
    N = np.eye(n)
    worst = np.inf
    for k, J in enumerate(Js):
        s = np.linalg.svd(J @ N, compute_uv=False)
        worst = min(worst, float(s.min()))
        stack = np.vstack(Js[: k + 1])
        _, sv, Vt = np.linalg.svd(stack)
        r = int(np.count_nonzero(sv > 1e-10))
        N = np.eye(n) - Vt[:r].T @ Vt[:r]
    return worst


def projector_above(Js, acts, k, rule, eta=DEFAULT_ETA):
    """Q_{k-1} of the recursion, rebuilt from the public regularised inverse."""
    n = Js[0].shape[1]
    Q = np.eye(n)
    for J, a in zip(Js[:k], acts[:k], strict=True):
        X = J @ Q
        Q = Q - Q @ regularized_pinv(X, a, None, rule, eta=eta) @ X
    return Q


# --- the regularised pseudo-inverse ------------------------------------------------------------


def literal_regularized_pinv(X, a, Q, rule, eta):
    """The paper's X^{#,A,Q} written out: (X^T A X + eta (I-Q)^T(I-Q) + V^T P V)^-1 X^T A A."""
    n = X.shape[1]
    A = np.diag(a)
    IQ = np.eye(n) - Q
    M = X.T @ A @ X + eta * IQ.T @ IQ
    sigma, V = np.linalg.eigh(M)
    s = np.sqrt(np.maximum(sigma, 0.0))
    if isinstance(rule, ConstantDamping):
        p = np.full(n, rule.lam**2)
    else:
        p = rule.damping_squared(s)
    return np.linalg.solve(M + V @ np.diag(p) @ V.T, X.T @ A @ A)


@pytest.mark.parametrize("rule", [BellDamping(), ConstantDamping(), BellDamping(0.5, 0.3)])
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 6), n=st.integers(2, 10))
@settings(max_examples=40, deadline=None)
def test_regularized_pinv_equals_the_papers_formula(rule, seed, m, n):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(m, n)) * rng.uniform(0.01, 3.0)
    a = np.where(rng.random(m) < 0.3, 1.0, rng.random(m))
    k = int(rng.integers(0, n))
    Q = np.eye(n) - rng.uniform(0, 1) * orthonormal_rows(rng, k, n).T @ orthonormal_rows(rng, k, n)
    eta = float(rng.uniform(0.0, 3.0))
    got = regularized_pinv(X, a, Q, rule, eta=eta)
    ref = literal_regularized_pinv(X, a, Q, rule, eta)
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-9 * max(1.0, np.abs(ref).max()))


@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 6), n=st.integers(2, 10))
@settings(max_examples=40, deadline=None)
def test_regularized_pinv_without_damping_is_the_moore_penrose_form(seed, m, n):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(m, n))
    a = rng.uniform(0.05, 1.0, m)
    Q = np.eye(n) - 0.5 * np.outer(*(2 * [orthonormal_rows(rng, 1, n)[0]]))
    eta = 0.7
    A = np.diag(a)
    IQ = np.eye(n) - Q
    M = X.T @ A @ X + eta * IQ.T @ IQ
    ref = np.linalg.pinv(M, rcond=1e-12, hermitian=True) @ X.T @ A @ A
    got = regularized_pinv(X, a, Q, NoDamping(), eta=eta)
    np.testing.assert_allclose(got, ref, rtol=1e-6, atol=1e-8 * max(1.0, np.abs(ref).max()))


@pytest.mark.parametrize("rule", [BellDamping(), ConstantDamping(), NoDamping()])
def test_regularized_pinv_fully_active_with_identity_q_is_the_damped_pinv(rule):
    rng = np.random.default_rng(3)
    for _ in range(50):
        m, n = int(rng.integers(1, 7)), int(rng.integers(1, 11))
        J = rng.normal(size=(m, n)) * rng.choice([1e-3, 0.03, 1.0])
        np.testing.assert_allclose(
            regularized_pinv(J, np.ones(m), None, rule), pinv(J, rule), rtol=1e-9, atol=1e-12
        )


# --- exactness when fully active ----------------------------------------------------------------


@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(3, 10),
    levels=st.integers(1, 4),
    weighted=st.booleans(),
)
@settings(max_examples=80, deadline=None)
def test_icat_fully_active_equals_the_classical_recursion(seed, n, levels, weighted):
    rng = np.random.default_rng(seed)
    sizes = [int(rng.integers(1, 4)) for _ in range(levels)]
    assume(sum(sizes) <= n)
    Js, vs = random_stack(rng, n, sizes)
    if weighted:
        G = rng.normal(size=(n, n))
        W = G @ G.T + 0.5 * np.eye(n)
    else:
        W = None
    metric = make_metric(W, n)
    Jt = [metric.to_tilde_jacobian(J) for J in Js]
    assume(min_projected_singular_value(Jt) > 2 * EPS)  # outside the damping zone
    incs = icat_increments(Jt, vs, ones(Js), BellDamping())
    zeta = total([metric.from_tilde(d) for d in incs])
    ref = task_priority(list(zip(Js, vs, strict=True)), "classical", BellDamping(), W)
    np.testing.assert_allclose(zeta, ref, rtol=1e-9, atol=1e-10 * max(1.0, np.abs(ref).max()))


def test_icat_fully_active_independent_tasks_equals_every_other_method():
    rng = np.random.default_rng(7)
    for _ in range(100):
        n = int(rng.integers(4, 11))
        sizes = [int(rng.integers(1, 3)) for _ in range(int(rng.integers(2, 5)))]
        if sum(sizes) > n:
            continue
        basis = orthonormal_rows(rng, sum(sizes), n)
        cuts = np.cumsum(sizes)[:-1]
        mix = [np.diag(rng.uniform(0.5, 2.0, m)) @ orthonormal_rows(rng, m, m) for m in sizes]
        Js = [g @ rows for g, rows in zip(mix, np.split(basis, cuts), strict=True)]
        vs = [rng.normal(size=m) for m in sizes]
        zeta = solve(Js, vs, ones(Js))
        stack = list(zip(Js, vs, strict=True))
        for method in ("paper", "augmented", "classical"):
            ref = task_priority(stack, method)
            np.testing.assert_allclose(zeta, ref, rtol=1e-9, atol=1e-11)


def test_level_with_uniform_activation_contributes_its_square():
    """W_k = A_k for an undamped level of full row rank, so the rows act with weight a^2."""
    rng = np.random.default_rng(11)
    Js, vs = random_stack(rng, 8, [3])
    full = solve(Js, vs, ones(Js), NoDamping())
    for x in (0.0, 1e-6, 0.01, 0.3, 0.99):
        got = solve(Js, vs, [np.full(3, x)], NoDamping())
        np.testing.assert_allclose(got, x**2 * full, rtol=1e-10, atol=1e-15)


def test_level_task_velocity_is_a_squared_times_the_reference_row_by_row():
    rng = np.random.default_rng(13)
    for _ in range(50):
        J = rng.normal(size=(3, 7))
        v = rng.normal(size=3)
        a = rng.uniform(0.1, 1.0, 3)
        zeta = solve([J], [v], [a], NoDamping())
        np.testing.assert_allclose(J @ zeta, a**2 * v, rtol=1e-9, atol=1e-12)


def test_inactive_level_changes_nothing():
    rng = np.random.default_rng(12)
    Js, vs = random_stack(rng, 9, [2, 3, 2])
    acts = [np.array([1.0, 0.4]), np.zeros(3), np.array([0.7, 1.0])]
    with_zero = icat_increments(Js, vs, acts)
    without = icat_increments([Js[0], Js[2]], [vs[0], vs[2]], [acts[0], acts[2]])
    np.testing.assert_array_equal(with_zero[1], np.zeros(9))
    np.testing.assert_allclose(total(with_zero), total(without), rtol=0, atol=1e-15)


# --- priority ------------------------------------------------------------------------------------


@given(seed=st.integers(0, 2**32 - 1), k=st.integers(0, 2))
@settings(max_examples=80, deadline=None)
def test_fully_active_level_is_not_disturbed_by_the_levels_below(seed, k):
    """J~_k zeta is the same with or without the lower levels, whatever they ask."""
    rng = np.random.default_rng(seed)
    n = 10
    sizes = [int(rng.integers(1, 4)) for _ in range(4)]
    Js, vs = random_stack(rng, n, sizes)
    acts = [rng.uniform(0.0, 1.0, m) for m in sizes]
    acts[k] = np.ones(sizes[k])
    rule = BellDamping()
    Q = projector_above(Js, acts, k, rule)
    assume(np.linalg.svd(Js[k] @ Q, compute_uv=False).min() > 2 * EPS)  # undamped level k
    upto = solve(Js[: k + 1], vs[: k + 1], acts[: k + 1], rule)
    for _ in range(3):
        lower_v = [rng.normal(size=m) * 10 for m in sizes[k + 1 :]]
        full = solve(Js, vs[: k + 1] + lower_v, acts, rule)
        np.testing.assert_allclose(Js[k] @ full, Js[k] @ upto, rtol=1e-9, atol=1e-9)


def test_eta_keeps_a_lower_level_out_of_a_partly_active_higher_one():
    """Two conflicting one-row levels (the same unit row j): closed form of docs/control.md.

    ``j zeta = a1^2 v1 + W2 (v2 - a1^2 v1)`` with ``W2 = (1-a1)^2 / ((1-a1)^2 + eta a1^2)``.
    """
    j = np.array([[0.6, 0.8, 0.0]])
    v1, v2 = np.array([1.0]), np.array([-2.0])
    for eta in (0.0, 0.1, 1.0, 10.0):
        for a1 in (0.0, 0.1, 0.5, 0.9):
            zeta = solve([j, j], [v1, v2], [np.array([a1]), np.ones(1)], NoDamping(), eta)
            w2 = (1 - a1) ** 2 / ((1 - a1) ** 2 + eta * a1**2)
            expected = a1**2 * v1[0] + w2 * (v2[0] - a1**2 * v1[0])
            assert float((j @ zeta)[0]) == pytest.approx(expected, abs=1e-12)


# --- continuity ----------------------------------------------------------------------------------


def jump(Js, vs, acts, level, row, a0, delta, rule):
    lo = [a.copy() for a in acts]
    hi = [a.copy() for a in acts]
    lo[level][row] = a0
    hi[level][row] = a0 + delta
    return float(np.linalg.norm(solve(Js, vs, hi, rule) - solve(Js, vs, lo, rule)))


@pytest.mark.parametrize("rule", RULES)
def test_zeta_is_continuous_as_one_row_activates(rule):
    """||zeta(a + d) - zeta(a)|| shrinks like d: no jump anywhere on [0, 1], even at 0."""
    rng = np.random.default_rng(21)
    for _ in range(40):
        sizes = [int(rng.integers(1, 4)) for _ in range(3)]
        Js, vs = random_stack(rng, 10, sizes)
        acts = [np.where(rng.random(m) < 0.5, 1.0, rng.random(m)) for m in sizes]
        level = int(rng.integers(0, 3))
        row = int(rng.integers(0, sizes[level]))
        for a0 in (0.0, 1e-5, 1e-3, 0.02, 0.5, 1.0 - 1e-6):
            j1 = jump(Js, vs, acts, level, row, a0, 1e-7, rule)
            j2 = jump(Js, vs, acts, level, row, a0, 1e-8, rule)
            assert j2 <= 0.15 * j1 + 1e-12, (a0, j1, j2)


def test_without_damping_a_row_that_activates_jumps():
    """Negative control: the exact inverse jumps at a = 0 (the damping is what smooths it)."""
    rng = np.random.default_rng(22)
    Js, vs = random_stack(rng, 10, [3])
    acts = [np.array([1.0, 1.0, 0.0])]
    j = jump(Js, vs, acts, 0, 2, 0.0, 1e-10, NoDamping())
    assert j > 1e-3
    assert jump(Js, vs, acts, 0, 2, 0.0, 1e-10, BellDamping()) < 1e-6


@given(seed=st.integers(0, 2**32 - 1))
@settings(max_examples=40, deadline=None)
def test_zeta_is_continuous_in_every_activation_at_once(seed):
    rng = np.random.default_rng(seed)
    sizes = [int(rng.integers(1, 4)) for _ in range(4)]
    Js, vs = random_stack(rng, 10, sizes)
    acts = [rng.uniform(0.0, 1.0, m) * (rng.random(m) < 0.8) for m in sizes]
    direction = [rng.uniform(-1.0, 1.0, m) for m in sizes]

    def at(t):
        return [np.clip(a + t * d, 0.0, 1.0) for a, d in zip(acts, direction, strict=True)]

    z0 = solve(Js, vs, at(0.0))
    j1 = float(np.linalg.norm(solve(Js, vs, at(1e-7)) - z0))
    j2 = float(np.linalg.norm(solve(Js, vs, at(1e-8)) - z0))
    assert j2 <= 0.15 * j1 + 1e-12


# --- arguments -----------------------------------------------------------------------------------


def test_uniform_damping_rules_are_rejected_with_the_reason():
    J = [np.eye(2)]
    for rule in (NakamuraDamping(), ChiaveriniDamping(), "nakamura"):
        with pytest.raises(ControlError, match="per-singular-value"):
            icat_increments(J, [np.zeros(2)], [np.ones(2)], rule)


@pytest.mark.parametrize(
    ("Jt", "v", "a", "kwargs", "error", "match"),
    [
        ([np.eye(2)], [np.zeros(2)], [np.array([1.0, 1.5])], {}, InputError, r"\[0, 1\]"),
        ([np.eye(2)], [np.zeros(2)], [np.array([1.0, -0.1])], {}, InputError, r"\[0, 1\]"),
        ([np.eye(2)], [np.zeros(3)], [np.ones(2)], {}, InputError, "v"),
        ([np.eye(2)], [np.zeros(2)], [np.ones(2), np.ones(1)], {}, ControlError, "one entry"),
        (
            [np.eye(2), np.ones((1, 3))],
            [np.zeros(2), np.zeros(1)],
            [np.ones(2), np.ones(1)],
            {},
            InputError,
            "Jt",
        ),
        ([np.eye(2)], [np.array([np.nan, 0.0])], [np.ones(2)], {}, InputError, "NaN"),
        ([np.eye(2)], [np.zeros(2)], [np.ones(2)], {"eta": -1.0}, ControlError, "eta"),
        ([np.eye(2)], [np.zeros(2)], [np.ones(2)], {"rtol": 2.0}, ControlError, "rtol"),
        (np.eye(2), [np.zeros(2)], [np.ones(2)], {}, ControlError, "Jt"),
    ],
)
def test_icat_rejects_bad_arguments_with_a_named_error(Jt, v, a, kwargs, error, match):
    with pytest.raises(error, match=match):
        icat_increments(Jt, v, a, **kwargs)


def test_empty_stack_gives_no_increment():
    assert icat_increments([], [], []) == []


def test_closed_loop_joint_limit_settles_inside_without_jumps():
    """A task drives a joint into its limit; iCAT's activated limit row stops it smoothly.

    ``sigma += dt zeta_joint``: the joint never reaches the bound, settles at rest inside
    the buffer, and the joint rate changes by little from one step to the next (a switched
    equality row would jump by ~0.6 rad/s here, see docs/control.md table E).
    """
    n, k_gain, upper, buffer, dt = 10, 1.0, 1.0, 0.2, 0.01
    J = np.zeros((1, n))
    J[0, 6] = 1.0
    sigma = upper - 2 * buffer
    rates = []
    for _ in range(2000):
        a = inequality_activation([sigma], -np.inf, upper, buffer)
        v_row = k_gain * (inequality_reference([sigma], -np.inf, upper, buffer) - sigma)
        zeta = solve([J, J], [v_row, np.array([0.5])], [a, np.ones(1)])
        rates.append(float(zeta[6]))
        sigma += dt * rates[-1]
        assert sigma < upper
    assert float(np.max(np.abs(np.diff(rates)))) < 0.05
    assert abs(rates[-1]) < 1e-6
    assert upper - buffer < sigma < upper
