"""squeal.stats.probit.fisher_scoring, the one Fisher-scoring loop of the probit likelihood, against
statsmodels' GLM (binomial family, probit link) on the same counts."""

from __future__ import annotations

import numpy as np
import pytest
import statsmodels.api as sm
from scipy.special import ndtr

from squeal.stats import probit


def glm_probit(x, n, y, offset):
    family = sm.families.Binomial(link=sm.families.links.Probit())
    model = sm.GLM(y / n, x, family=family, offset=np.broadcast_to(offset, n.shape),
                   var_weights=n)
    return model.fit(tol=1e-13).params


@pytest.fixture
def counts():
    rng = np.random.default_rng(3)
    days = 400
    x = np.column_stack([np.ones(days), rng.uniform(0.3, 0.7, days), rng.normal(0, 1, days)])
    offset = -0.8 + 0.1 * rng.normal(0, 1, days)
    theta = np.array([1.0, -2.0, 0.3])
    n = rng.integers(50, 500, days).astype(float)
    y = rng.binomial(n.astype(int), ndtr(x @ theta + offset)).astype(float)
    return x, n, y, offset


def test_one_fit_is_the_glm_estimate(counts):
    x, n, y, offset = counts
    start = np.zeros(3)
    theta, last_step = probit.fisher_scoring(x, n, y, offset, start, iterations=50)
    assert theta.shape == (3,) and last_step < 1e-12
    assert theta == pytest.approx(glm_probit(x, n, y, offset), abs=1e-9)


def test_each_fit_uses_its_own_days(counts):
    x, n, y, offset = counts
    keep = np.stack([np.arange(len(n)) % 3 != g for g in range(3)])
    theta, last_step = probit.fisher_scoring(x, n, y, offset, np.zeros(3), keep, iterations=50,
                                             fits_at_once=2)  # two blocks
    assert theta.shape == (3, 3) and last_step < 1e-12
    for g in range(3):
        k = keep[g]
        assert theta[g] == pytest.approx(glm_probit(x[k], n[k], y[k], offset[k]), abs=1e-9)
    assert not np.allclose(theta[0], theta[1])


def test_fractional_counts_and_many_columns(counts):
    """Expected fractions (y = n p) and a design of more than four columns (each fit's
    information formed on its own) give the same estimate as the GLM."""
    x, n, y, offset = counts
    rng = np.random.default_rng(4)
    x6 = np.column_stack([x, rng.normal(0, 1, (len(n), 3))])
    fraction = (y + 0.25) / (n + 0.5)
    theta, last_step = probit.fisher_scoring(x6, n, n * fraction, offset, np.zeros(6),
                                             iterations=50, tolerance=1e-13)
    assert last_step < 1e-13
    assert theta == pytest.approx(glm_probit(x6, n, n * fraction, offset), abs=1e-9)


def test_too_few_steps_are_reported_not_hidden(counts):
    x, n, y, offset = counts
    _, last_step = probit.fisher_scoring(x, n, y, offset, np.zeros(3), iterations=1)
    assert last_step > 1e-3  # the caller sees the fit has not converged


@pytest.fixture
def repeated_counts():
    """Days whose design rows repeat (a covariate on a grid of 40 values, as RH to 0.1 %)."""
    rng = np.random.default_rng(5)
    days = 600
    grid = np.round(rng.uniform(0.3, 0.7, 40), 3)
    x = np.column_stack([np.ones(days), rng.choice(grid, days)])
    offset = -0.8
    n = rng.integers(50, 500, days).astype(float)
    y = rng.binomial(n.astype(int), ndtr(x @ np.array([1.0, -2.0]) + offset)).astype(float)
    return x, n, y, offset


def test_merging_equal_rows_gives_the_same_estimates(repeated_counts):
    """probit.merge_equal_rows: the day-by-day steps and the merged ones agree to 1e-12, for
    one fit, for leave-one-group-out fits (0/1 weights) and for fractional weights."""
    x, n, y, offset = repeated_counts
    assert probit.merge_equal_rows(x, n, y, offset) is not None  # the merge does happen
    group = np.arange(len(n)) % 7
    rng = np.random.default_rng(6)
    cases = [(None, np.zeros(2)),
             (group[None, :] != np.arange(7)[:, None], np.array([0.9, -1.8])),
             (rng.uniform(0.0, 1.0, (5, len(n))), np.zeros(2))]
    for keep, start in cases:
        merged, step_m = probit.fisher_scoring(x, n, y, offset, start, keep, iterations=50,
                                               fits_at_once=3)
        plain, step_p = probit.fisher_scoring(x, n, y, offset, start, keep, iterations=50,
                                              fits_at_once=3, merge=False)
        assert step_m < 1e-12 and step_p < 1e-12
        assert merged.shape == plain.shape
        assert np.max(np.abs(merged - plain)) < 1e-12
    k = cases[1][0]
    for g in range(7):
        assert merged_fit(x, n, y, offset, k[g]) == pytest.approx(
            glm_probit(x[k[g]], n[k[g]], y[k[g]], np.full(k[g].sum(), offset)), abs=1e-9)


def merged_fit(x, n, y, offset, kept):
    theta, _ = probit.fisher_scoring(x[kept], n[kept], y[kept], offset, np.zeros(2),
                                     iterations=50)
    return theta


def test_rows_that_do_not_repeat_are_not_merged(counts):
    x, n, y, offset = counts
    assert probit.merge_equal_rows(x, n, y, offset) is None


def test_distinct_rows_are_numpys_unique_rows():
    rng = np.random.default_rng(8)
    rows = np.column_stack([rng.integers(0, 4, 300), rng.choice([0.1, 0.2, 0.3], 300),
                            np.full(300, -0.8)]).astype(float)
    distinct, inverse = probit._distinct_rows(rows)
    expected, expected_inverse = np.unique(rows, axis=0, return_inverse=True)
    np.testing.assert_array_equal(distinct, expected)
    np.testing.assert_array_equal(inverse, expected_inverse.reshape(-1))
    np.testing.assert_array_equal(distinct[inverse], rows)
