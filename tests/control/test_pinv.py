"""The weighted robust pseudo-inverse (eqs. 7, 19) and the exact null-space projector."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uvms.control import (
    BellDamping,
    ConstantDamping,
    NoDamping,
    null_space_projector,
    pinv,
)
from uvms.errors import ControlError, InputError


def orthonormal(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(n, max(k, 1))))
    return q[:, :k]


def random_matrix(rng: np.random.Generator, m: int, n: int, rank: int) -> np.ndarray:
    """``m x n`` matrix of the given rank, nonzero singular values in [0.1, 3]."""
    s = rng.uniform(0.1, 3.0, rank)
    return orthonormal(rng, m, rank) @ np.diag(s) @ orthonormal(rng, n, rank).T


def random_spd(rng: np.random.Generator, n: int) -> np.ndarray:
    Q = orthonormal(rng, n, n)
    return Q @ np.diag(rng.uniform(0.3, 3.0, n)) @ Q.T


shapes = st.tuples(st.integers(1, 6), st.integers(1, 8)).flatmap(
    lambda mn: st.tuples(st.just(mn[0]), st.just(mn[1]), st.integers(0, min(mn)))
)


def close(a: np.ndarray, b: np.ndarray, tol: float = 1e-11) -> bool:
    return bool(np.max(np.abs(a - b), initial=0.0) <= tol * max(1.0, np.max(np.abs(b), initial=0)))


@given(seed=st.integers(0, 2**32 - 1), shape=shapes)
@settings(max_examples=50, deadline=None)
def test_exact_pinv_satisfies_the_four_moore_penrose_conditions(seed, shape):
    m, n, r = shape
    J = random_matrix(np.random.default_rng(seed), m, n, r)
    X = pinv(J, NoDamping())
    assert X.shape == (n, m)
    assert close(J @ X @ J, J)
    assert close(X @ J @ X, X)
    assert close((J @ X).T, J @ X)
    assert close((X @ J).T, X @ J)


@given(seed=st.integers(0, 2**32 - 1), shape=shapes)
@settings(max_examples=50, deadline=None)
def test_weighted_exact_pinv_satisfies_the_weighted_penrose_conditions(seed, shape):
    m, n, r = shape
    rng = np.random.default_rng(seed)
    J = random_matrix(rng, m, n, r)
    W = random_spd(rng, n)
    X = pinv(J, "none", W)
    assert close(J @ X @ J, J)
    assert close(X @ J @ X, X)
    assert close((J @ X).T, J @ X)
    assert close((W @ X @ J).T, W @ X @ J)


@given(seed=st.integers(0, 2**32 - 1), shape=shapes)
@settings(max_examples=40, deadline=None)
def test_unweighted_exact_pinv_equals_numpy_pinv(seed, shape):
    m, n, r = shape
    J = random_matrix(np.random.default_rng(seed), m, n, r)
    assert close(pinv(J, NoDamping()), np.linalg.pinv(J, rcond=1e-10))


@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 6), extra=st.integers(0, 4))
@settings(max_examples=40, deadline=None)
def test_pinv_equals_analytic_weighted_formula_for_full_row_rank(seed, m, extra):
    rng = np.random.default_rng(seed)
    n = m + extra
    J = random_matrix(rng, m, n, m)
    W = np.diag(rng.uniform(0.5, 2.0, n))  # weighted singular values >= 0.1/sqrt(2) > 0.05
    Winv = np.linalg.inv(W)
    analytic = Winv @ J.T @ np.linalg.inv(J @ Winv @ J.T)
    assert close(pinv(J, NoDamping(), W), analytic, 1e-10)
    assert close(pinv(J, None, W), analytic, 1e-10)  # default bell: exact away from singularity


@given(seed=st.integers(0, 2**32 - 1), shape=shapes)
@settings(max_examples=40, deadline=None)
def test_damped_pinv_equals_eq19_form_for_any_rank(seed, shape):
    m, n, r = shape
    if m > n:
        m = n
    rng = np.random.default_rng(seed)
    J = random_matrix(rng, m, n, min(r, m))
    J[:, 0] += 0.02 * rng.normal(size=m)  # some singular values inside the bell's support
    W = random_spd(rng, n)
    Winv = np.linalg.inv(W)
    A = J @ Winv @ J.T
    # constant damping: P = lam^2 I
    lam = 0.07
    expected = Winv @ J.T @ np.linalg.inv(A + lam**2 * np.eye(m))
    assert close(pinv(J, ConstantDamping(lam), W), expected, 1e-9)
    # bell damping: P = U diag(lambda_i^2) U^T, U the singular vectors of J W^-1 J^T
    bell = BellDamping()
    C = np.linalg.cholesky(W)
    U, s, _ = np.linalg.svd(J @ np.linalg.inv(C).T)
    P = U @ np.diag(bell.damping_squared(s)) @ U.T
    expected = Winv @ J.T @ np.linalg.inv(A + P)
    assert close(pinv(J, bell, W), expected, 1e-9)


def test_pinv_of_a_task_without_rows_is_an_empty_n_by_0_matrix():
    X = pinv(np.zeros((0, 5)))
    assert X.shape == (5, 0)


def test_pinv_of_tall_full_column_rank_matrix_gives_least_squares():
    rng = np.random.default_rng(3)
    J = random_matrix(rng, 7, 4, 4)
    v = rng.normal(size=7)
    expected = np.linalg.lstsq(J, v, rcond=None)[0]
    assert close(pinv(J, NoDamping()) @ v, expected)
    assert close(pinv(J, BellDamping(), random_spd(rng, 4)) @ v, expected, 1e-10)


def test_pinv_at_exact_singularity_is_finite_and_within_the_bell_bound():
    J = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])  # rank 1
    X = pinv(J)
    assert np.all(np.isfinite(X))
    assert np.linalg.norm(X, 2) <= BellDamping().bound()


@given(seed=st.integers(0, 2**32 - 1), shape=shapes, weighted=st.booleans())
@settings(max_examples=50, deadline=None)
def test_null_space_projector_is_an_exact_w_orthogonal_projector_onto_null_j(seed, shape, weighted):
    m, n, r = shape
    rng = np.random.default_rng(seed)
    J = random_matrix(rng, m, n, r)
    W = random_spd(rng, n) if weighted else np.eye(n)
    N = null_space_projector(J, W if weighted else None)
    assert close(N @ N, N)
    assert close((W @ N).T, W @ N)
    assert np.max(np.abs(J @ N), initial=0.0) <= 1e-11
    assert np.linalg.matrix_rank(N, tol=1e-8) == n - r
    assert close(N, np.eye(n) - pinv(J, NoDamping(), W if weighted else None) @ J)


def test_null_space_projector_of_zero_rows_is_identity():
    np.testing.assert_array_equal(null_space_projector(np.zeros((0, 3))), np.eye(3))


def test_pinv_rejects_nan_in_jacobian():
    with pytest.raises(InputError, match="J: contains NaN or inf"):
        pinv([[1.0, np.nan]])


def test_pinv_rejects_one_dimensional_jacobian_with_its_shape():
    with pytest.raises(
        InputError, match=r"J: expected a 2-D matrix of shape \(m, n\), got shape \(3,\)"
    ):
        pinv([1.0, 2.0, 3.0])


def test_pinv_rejects_weights_of_wrong_shape():
    with pytest.raises(InputError, match=r"weights: expected shape \(3, 3\), got \(2, 2\)"):
        pinv(np.ones((2, 3)), weights=np.eye(2))


def test_pinv_rejects_non_symmetric_weights():
    W = np.eye(3)
    W[0, 1] = 0.1
    with pytest.raises(ControlError, match=r"weights: expected a symmetric matrix.*0\.1"):
        pinv(np.ones((2, 3)), weights=W)


def test_pinv_rejects_non_positive_definite_weights():
    W = np.diag([1.0, -2.0, 1.0])
    with pytest.raises(ControlError, match=r"weights: expected a positive definite.*-2"):
        pinv(np.ones((2, 3)), weights=W)


def test_pinv_rejects_unknown_damping_name():
    with pytest.raises(ControlError, match=r"damping: unknown rule 'tikhonov'.*bell"):
        pinv(np.ones((2, 3)), damping="tikhonov")


def test_null_space_projector_rejects_bad_rtol():
    with pytest.raises(ControlError, match=r"rtol: expected a number in \(0, 1\), got -1"):
        null_space_projector(np.ones((2, 3)), rtol=-1)


def test_diagonal_weights_factor_to_the_same_numbers_as_a_triangular_solve() -> None:
    import scipy.linalg

    from uvms.control.pinv import make_metric

    w = np.array([1.0, 1.0, 1.0, 10.0, 10.0, 1.0, 2.5, 0.3, 7.0, 1.0])
    metric = make_metric(np.diag(w), 10)
    C = np.linalg.cholesky(np.diag(w))
    expected = scipy.linalg.solve_triangular(C, np.eye(10), lower=True).T
    assert metric.cinv_t is not None
    np.testing.assert_array_equal(metric.cinv_t, expected)


def test_a_precomputed_metric_gives_the_same_velocity_as_the_weights() -> None:
    from uvms.control.pinv import make_metric
    from uvms.control.priority import task_priority

    rng = np.random.default_rng(5)
    A = rng.normal(size=(6, 6))
    W = A @ A.T + 6 * np.eye(6)
    stack = [
        (rng.normal(size=(2, 6)), rng.normal(size=2)),
        (rng.normal(size=(3, 6)), rng.normal(size=3)),
    ]
    for method in ("paper", "augmented", "classical"):
        np.testing.assert_array_equal(
            task_priority(stack, method, weights=make_metric(W, 6)),
            task_priority(stack, method, weights=W),
        )
