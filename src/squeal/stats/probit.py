"""Probit maximum likelihood of binomial counts by Fisher scoring, several fits side by side.

The fits of eq (16) by maximum likelihood all maximise the binomial log-likelihood of a probit
model: y_i ~ Binomial(n_i, P_i) with P_i = Phi(eta_i), eta_i = x_i' theta + o_i (for eq (16),
x_i = sqrt2 (1, mu_i) and o_i = -sqrt2 kappa, so that P_i = 1/2 [1 + erf(alpha + beta mu_i -
kappa)]). A Fisher-scoring step is

    theta <- theta + I(theta)^-1 U(theta),
    U = sum_i k_i (y_i - n_i P_i) phi_i / (P_i (1 - P_i)) x_i,
    I = sum_i k_i n_i phi_i^2 / (P_i (1 - P_i)) x_i x_i',

with phi the standard normal density at eta_i and k_i a day's weight in the fit (1 or 0: kept or
left out). :func:`fisher_scoring` is the one place this is written. It runs G fits side by side,
fit g with its own weights k_g (the delete-one-month jackknife of one site,
:func:`squeal.stats.jackknife.mle_fit_estimates`, and of the pooled network model,
:mod:`squeal.stats.pooled`), and it takes fractional counts (the large-campaign limit of the fit on
expected squeal fractions, :mod:`squeal.studies.recovery`). The full-data fit of a table is
statsmodels' GLM (:mod:`squeal.stats.fitting`); the steps here start from its estimate.

Days with the same design row and offset (the same mu(H): humidity is written to 0.1 % RH, so a
3-year campaign of 1096 days has about 460 distinct values) have the same eta_i, P_i and phi_i
in every fit, and U and I are linear in (n_i, y_i) given eta_i. So they are merged before the
steps (:func:`merge_equal_rows`): each fit's trials and successes on a distinct row are the sums
of k_gi n_i and k_gi y_i over its days, and the sums above run over distinct rows -- the same
score and information up to the order of floating-point additions (tested: estimates agree to
1e-12), with the normal integral evaluated about half as often.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

from squeal import models

#: Merge equal rows only when at most this share of the rows is distinct (else finding them
#: costs more than the steps save).
MERGE_BELOW_SHARE = 0.75


def _distinct_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the distinct rows in lexicographic order, the index of each row among them): what
    ``np.unique(rows, axis=0, return_inverse=True)`` gives, by a lexsort of the few columns
    (a tenth of the time of that function's sort of whole rows as bytes)."""
    if not len(rows):
        return rows, np.zeros(0, dtype=np.intp)
    order = np.lexsort(rows.T[::-1])
    ordered = rows[order]
    starts = np.ones(len(rows), dtype=bool)
    starts[1:] = np.any(ordered[1:] != ordered[:-1], axis=1)
    inverse = np.empty(len(rows), dtype=np.intp)
    inverse[order] = np.cumsum(starts) - 1
    return ordered[starts], inverse


def merge_equal_rows(x, n, y, offset, keep=None):
    """The data of :func:`fisher_scoring` with equal (design row, offset) pairs merged.

    Returns ``(x_u, n_u, y_u, offset_u, keep_u)``: the distinct rows, and the trials and
    successes on each, per fit when ``keep`` is given (then ``n_u``, ``y_u`` are (G, U) arrays
    of sum_i k_gi n_i and sum_i k_gi y_i, and ``keep_u`` is 1), else (U,) arrays of sums of
    n_i and y_i; the score U and information I of the module docstring are the same sums
    regrouped. None when too few rows repeat (:data:`MERGE_BELOW_SHARE`).

    >>> x = np.array([[1.0, 0.5], [1.0, 0.4], [1.0, 0.5]])
    >>> xu, nu, yu, ou, ku = merge_equal_rows(x, np.array([10., 20, 30]), np.array([1., 2, 3]),
    ...                                       0.0, np.array([[1., 1, 0], [0, 1, 1]]))
    >>> xu[:, 1].tolist(), nu.tolist(), yu.tolist()
    ([0.4, 0.5], [[20.0, 10.0], [20.0, 30.0]], [[2.0, 1.0], [2.0, 3.0]])
    """
    rows = len(x)
    offset = np.broadcast_to(np.asarray(offset, dtype=float), (rows,))
    distinct, inverse = _distinct_rows(np.column_stack([x, offset]))
    n_u = len(distinct)
    if n_u > MERGE_BELOW_SHARE * rows:
        return None
    if keep is None:
        return (distinct[:, :-1], np.bincount(inverse, n, n_u), np.bincount(inverse, y, n_u),
                distinct[:, -1], None)
    keep = np.asarray(keep, dtype=float)
    cell = (np.arange(len(keep))[:, None] * n_u + inverse[None, :]).reshape(-1)

    def per_fit(values):
        return np.bincount(cell, (keep * values).reshape(-1), len(keep) * n_u).reshape(
            len(keep), n_u)

    return distinct[:, :-1], per_fit(n), per_fit(y), distinct[:, -1], 1.0


def pair_products(x) -> np.ndarray | None:
    """x_i x_i' of each row, (rows, k^2), so that I of every fit is one matrix product; None
    for more than four columns (rows x k^2 would not fit in memory; each fit's I is then
    formed on its own)."""
    k = x.shape[1]
    return (x[:, :, None] * x[:, None, :]).reshape(-1, k * k) if k <= 4 else None


def score_and_information(x, n, y, offset, theta, weights=1.0, pairs="auto"):
    """The score U and the information I of the module docstring at each row of ``theta``
    (G, k): arrays (G, k) and (G, k, k). ``n``, ``y``, ``weights``: (days,) or (G, days);
    ``pairs``: :func:`pair_products` of ``x`` (computed when ``"auto"``)."""
    if isinstance(pairs, str):
        pairs = pair_products(x)
    k = x.shape[1]
    eta = theta @ x.T + offset
    p = np.clip(ndtr(eta), 1e-300, 1.0 - 1e-16)
    density = models.standard_normal_pdf(eta)
    weight = density / (p * (1.0 - p)) * weights
    score = ((y - n * p) * weight) @ x
    info_weight = n * density * weight
    info = (info_weight @ pairs).reshape(-1, k, k) if pairs is not None else np.stack(
        [(x.T * w) @ x for w in info_weight])
    return score, info


def fisher_scoring(x, n, y, offset, start, keep=None, iterations: int = 8,
                   tolerance: float = 1e-12, fits_at_once: int = 48, merge: bool = True
                   ) -> tuple[np.ndarray, float]:
    """Fisher scoring of the probit likelihood (module docstring) from ``start``.

    Parameters
    ----------
    x : array (days, k)
        The design, one row x_i per day.
    n, y : array (days,)
        Trials and successes of each day (fractional values allowed: y = n times an expected
        fraction gives the fit's limit on that fraction).
    offset : float or array (days,)
        o_i.
    start : array (k,) or (G, k)
        The starting theta, one row per fit, or one row for all of them (without ``keep``,
        a 1-D start is one fit, returned 1-D).
    keep : array (G, days), optional
        Weight k_gi of day i in fit g (default: every day in one fit per row of ``start``).
    iterations : int
        Most steps per fit; the steps stop early once every fit of a block of
        ``fits_at_once`` fits (which bounds memory) moved by less than ``tolerance``.
    merge : bool
        Merge days of equal design row and offset first (:func:`merge_equal_rows`; the same
        estimates up to rounding, fewer evaluations of Phi and phi).

    Returns
    -------
    theta, last_step
        The estimates (shaped like ``start`` broadcast to the fits) and the largest absolute
        step of the last iteration over all fits (NaN if any estimate is not finite). Callers
        judge convergence from ``last_step``.
    """
    x = np.asarray(x, dtype=float)
    n, y = np.asarray(n, dtype=float), np.asarray(y, dtype=float)
    one_fit = np.ndim(start) == 1 and keep is None
    start = np.atleast_2d(np.asarray(start, dtype=float))
    n_fits = start.shape[0] if keep is None else len(keep)
    merged = merge_equal_rows(x, n, y, offset, keep) if merge else None
    if merged is not None:
        # with keep, each fit's own days are in its rows of n and y (keep_weight is 1)
        x, n, y, offset, keep_weight = merged
    else:
        keep_weight = keep
    theta = np.broadcast_to(start, (n_fits, x.shape[1])).copy()
    xx = pair_products(x)
    last_step = 0.0
    with np.errstate(all="ignore"):
        for first in range(0, n_fits, fits_at_once):
            block = slice(first, min(first + fits_at_once, n_fits))
            est = theta[block]
            weights = keep_weight[block] if np.ndim(keep_weight) == 2 else 1.0
            n_b = n if np.ndim(n) == 1 else n[block]
            y_b = y if np.ndim(y) == 1 else y[block]
            step = np.zeros_like(est)
            for _ in range(iterations):
                score, info = score_and_information(x, n_b, y_b, offset, est, weights, xx)
                step = np.linalg.solve(info, score[:, :, None])[:, :, 0]
                est = est + step
                if np.max(np.abs(step)) < tolerance:  # converged: further steps change nothing
                    break
            theta[block] = est
            block_step = np.max(np.abs(step)) if np.all(np.isfinite(est)) else np.nan
            last_step = max(last_step, block_step) if np.isfinite(block_step) else np.nan
            if not np.isfinite(last_step):
                break
    return (theta[0] if one_fit else theta), float(last_step)


#: :func:`quasi_binomial_fit` counts as converged when its last step is below this [-].
STEP_TOLERANCE = 1e-10


def quasi_binomial_fit(x, n, y, offset, start):
    """One probit maximum likelihood with a quasi-binomial covariance, by Fisher scoring.

    Returns ``(theta, covariance, scale)``: the estimate from ``start``
    (:func:`fisher_scoring`), phi I(theta)^-1 with I the expected information (the IRLS weight
    matrix X'WX statsmodels' GLM ends with) and phi = sum_i n_i (y_i/n_i - P_i)^2 /
    (P_i (1 - P_i)) / (rows - k), statsmodels' ``scale="X2"``; the same as :func:`glm_fit`
    (tested: estimates to 1e-10, covariance to 1e-9, scale to 1e-12 on simulated campaigns,
    in a tenth of the time; on noise-free expected counts, where the GLM's IRLS stalls and its
    Newton fallback takes the covariance from the observed information, the covariances
    differ by about 1e-4 relative). None where the steps do not settle below
    :data:`STEP_TOLERANCE`, the information is singular, or no degrees of freedom are left.
    """
    x = np.asarray(x, dtype=float)
    n, y = np.asarray(n, dtype=float), np.asarray(y, dtype=float)
    if len(x) <= x.shape[1]:
        return None
    with np.errstate(all="ignore"):
        try:
            theta, last_step = fisher_scoring(x, n, y, offset, start, iterations=50,
                                              tolerance=1e-13)
            _, info = score_and_information(x, n, y, offset, theta[None, :])
            inverse = np.linalg.inv(info[0])
        except np.linalg.LinAlgError:
            return None
        if not (last_step < STEP_TOLERANCE and np.all(np.isfinite(inverse))):
            return None
        p = ndtr(x @ theta + offset)
        scale = float(np.sum(n * (y / n - p) ** 2 / (p * (1.0 - p))) / (len(x) - x.shape[1]))
    return (theta, inverse * scale, scale) if np.isfinite(scale) else None


def glm_fit(x, n, y, offset, start):
    """:func:`quasi_binomial_fit` by statsmodels' binomial GLM with a probit link (IRLS, then
    Newton's method where IRLS stalls); a :class:`squeal.errors.SquealError` if it fails."""
    import warnings

    from statsmodels.genmod import families
    from statsmodels.genmod.generalized_linear_model import GLM
    from statsmodels.tools.sm_exceptions import PerfectSeparationWarning

    from squeal.errors import SquealError

    n, y = np.asarray(n, dtype=float), np.asarray(y, dtype=float)
    family = families.Binomial(link=families.links.Probit())
    # Proportions with the day's passes as variance weights: the binomial likelihood of the
    # counts, and a Pearson chi^2 that weights each day by its number of passes.
    model = GLM(y / n, x, family=family, offset=np.broadcast_to(offset, n.shape).astype(float),
                var_weights=n)
    with warnings.catch_warnings():
        # statsmodels warns of "perfect separation" when the fit reproduces every day exactly
        # (noise-free counts); with counts that is a perfect fit, not a failure.
        warnings.simplefilter("ignore", PerfectSeparationWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            # IRLS converges in a few iterations; on a near-perfect fit (expected counts) its
            # deviance test can stall, and Newton's method below finishes the job.
            result = model.fit(start_params=start, scale="X2", maxiter=25)
            converged = bool(result.converged)
            if not converged:
                result = model.fit(start_params=result.params, scale="X2", method="newton",
                                   maxiter=100, disp=False)
                converged = bool(result.mle_retvals["converged"])
        except (np.linalg.LinAlgError, ValueError) as err:
            raise SquealError(f"the maximum-likelihood fit failed: {err}") from None
    params = np.asarray(result.params, dtype=float)
    if not (converged and np.all(np.isfinite(params))):
        raise SquealError("the maximum-likelihood fit of the daily counts did not converge")
    return params, np.asarray(result.cov_params(), dtype=float), float(result.scale)
