"""The probabilistic criterion (eqs 6-8), the complex model's moments (eqs 10-13), the simplified
model (eq 9) and the Monte Carlo and normality checks of ``squeal.physics.probability``."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy import stats
from scipy.special import erf

from squeal import models
from squeal.models import PAPER_MODEL
from squeal.paper import paper_value
from squeal.physics import contact, dynamics, probability, simple_complex

finite = dict(allow_nan=False, allow_infinity=False)


# --- eq (8) ---------------------------------------------------------------------------------


@given(st.floats(-50, 50, **finite), st.floats(1e-3, 50, **finite), st.floats(-50, 50, **finite))
def test_eq8_is_the_erf_form_and_a_probability(mean_s, sd_s, s_crit):
    p = probability.squeal_probability_normal(mean_s, sd_s, s_crit)
    expected = 0.5 * (1.0 + erf((s_crit - mean_s) / (sd_s * math.sqrt(2.0))))
    assert 0.0 <= p <= 1.0
    assert math.isclose(p, expected, rel_tol=1e-9, abs_tol=1e-15)


@given(st.floats(-20, 20, **finite), st.floats(0.1, 20, **finite), st.floats(-20, 20, **finite),
       st.floats(1e-3, 5, **finite))
def test_eq8_monotone_in_each_argument(mean_s, sd_s, s_crit, step):
    p = probability.squeal_probability_normal(mean_s, sd_s, s_crit)
    # a higher critical damping or a lower mean damping means more squeal
    assert probability.squeal_probability_normal(mean_s, sd_s, s_crit + step) >= p
    assert probability.squeal_probability_normal(mean_s - step, sd_s, s_crit) >= p
    # more spread means more squeal when the mean is on the safe side of S_crit, less otherwise
    wider = probability.squeal_probability_normal(mean_s, sd_s + step, s_crit)
    if mean_s > s_crit:
        assert wider >= p
    elif mean_s < s_crit:
        assert wider <= p


@pytest.mark.parametrize("z", [5.0, 10.0, 20.0, 37.0])
def test_eq8_lower_tail_is_finite_and_accurate(z):
    # 1/2 (1 + erf(-z/sqrt2)) is 0.0 in floating point beyond z ~ 8.3; the value is erfc/2.
    p = probability.squeal_probability_normal(z, 1.0, 0.0)
    assert p > 0.0
    assert math.isclose(p, 0.5 * math.erfc(z / math.sqrt(2.0)), rel_tol=1e-12)


def test_eq8_upper_tail_saturates_at_one_without_overflow():
    p = probability.squeal_probability_normal(-1e6, 1e-3, 0.0)
    assert p == 1.0 and np.isfinite(p)


def test_eq8_rejects_non_positive_spread():
    with pytest.raises(ValueError):
        probability.squeal_probability_normal(1.0, 0.0)


def test_counts_over_n_passes():
    n, p = 2100, 0.0264
    assert math.isclose(probability.expected_squeal_count(n, p), n * p)
    assert math.isclose(probability.squeal_count_sd(n, p), math.sqrt(n * p * (1 - p)))
    low, high = probability.squeal_count_interval(n, p)
    assert low < n * p < high
    # the interval holds at least 95 % of the binomial mass
    from scipy import stats

    mass = stats.binom.cdf(high, n, p) - stats.binom.cdf(low - 1, n, p)
    assert mass >= 0.95


def test_criterion_is_strict():
    assert probability.squeals([-1e-12, 0.0, 1e-12]).tolist() == [True, False, False]
    assert probability.squeals([1.0, 2.0], s_crit=1.5).tolist() == [True, False]


# --- eqs (10)-(13) and (16) ---------------------------------------------------------------------

physical = st.fixed_dictionaries({
    "mu": st.floats(0.05, 1.0),
    "mean_speed_kmh": st.floats(5, 100),
    "sd_speed_kmh": st.floats(1, 40),
    "damping_c": st.floats(0, 500),
    "participation_p": st.floats(0.2, 2.0),
    "x_offset": st.floats(-5000, 5000),
    "dx_dspeed": st.floats(1, 200),
    "dx_dmu": st.floats(-5000, 5000),
    "s_crit": st.floats(-100, 100),
})


@given(st.floats(-5000, 5000), st.floats(1, 200), st.floats(-5000, 5000), st.floats(5, 80),
       st.floats(0.3, 0.7), st.floats(0.05, 1.0))
def test_eq12_mean_damping_is_the_average_of_eq11_over_speed(x0, x_v, x_mu, v0, mu0, mu):
    """<S> of eq (12), with A = X0 - X_V V0 - X_mu mu0, is the mean of eq (11) over passes."""
    speeds = np.array([10.0, 25.0, 37.2, 52.0, 71.0])
    c, p = 120.0, 0.8
    s_per_pass = c + mu * p**2 * (x0 + x_v * (speeds - v0) + x_mu * (mu - mu0))  # eq (11)
    a = probability.x_offset_a(x0, x_v, x_mu, v0, mu0)
    mean_s = probability.system_damping_mean_complex(mu, speeds.mean(), c, p, a, x_v, x_mu)
    assert math.isclose(mean_s, s_per_pass.mean(), rel_tol=1e-9,
                        abs_tol=1e-9 * (1 + np.abs(s_per_pass).max()))


@given(physical)
def test_eqs_12_13_8_reduce_to_the_eq16_form(par):
    """(S_crit - <S>)/(sigma_S sqrt2) = eq16_combination - <V>/(sqrt2 sigma_V), exactly."""
    lhs = probability.erf_argument_from_sensitivities(**par)
    par16 = {k: v for k, v in par.items() if k != "mean_speed_kmh"}
    kappa = models.speed_ratio_kappa(par["mean_speed_kmh"], par["sd_speed_kmh"])
    rhs = simple_complex.eq16_combination(**par16) - kappa
    assert math.isclose(lhs, rhs, rel_tol=1e-9, abs_tol=1e-9 * (1 + abs(lhs)))


@given(physical)
def test_eq16_is_linear_in_mu_exactly_when_s_crit_equals_c(par):
    par = dict(par, s_crit=par["damping_c"])
    par.pop("mean_speed_kmh")
    scale = math.sqrt(2.0) * par["sd_speed_kmh"] * par["dx_dspeed"]
    alpha = -par["x_offset"] / scale
    beta = -par["dx_dmu"] / scale
    value = simple_complex.eq16_combination(**par)
    assert math.isclose(value, alpha + beta * par["mu"], rel_tol=1e-9, abs_tol=1e-9)


@given(st.floats(0.0, 3.0))
def test_a_fitted_line_absorbs_the_damping_term_up_to_the_inverse_friction_residual(gamma):
    """With c > S_crit the eq (16) combination is a + b mu - gamma/mu; the best line over the
    humidity range misses it by gamma times the residual of the line through 1/mu."""
    line = simple_complex.inverse_friction_line(0.38, 0.6)
    mu = np.linspace(0.38, 0.6, 1001)
    combination = 0.3 - 1.5 * mu - gamma / mu
    slope, intercept = np.polyfit(mu, combination, 1)
    assert math.isclose(slope, -1.5 - gamma * line.slope, rel_tol=1e-9, abs_tol=1e-9)
    assert math.isclose(intercept, 0.3 - gamma * line.intercept, rel_tol=1e-9, abs_tol=1e-9)
    miss = np.max(np.abs(combination - (intercept + slope * mu)))
    assert math.isclose(miss, gamma * line.max_abs_error, rel_tol=1e-6, abs_tol=1e-12)


def test_inverse_friction_line_over_the_paper_range():
    line = simple_complex.inverse_friction_line(0.38, 0.6)
    assert line.slope < 0 and line.intercept > 0
    assert 0.05 < line.max_abs_error < 0.1
    with pytest.raises(ValueError):
        simple_complex.inverse_friction_line(0.6, 0.38)


@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(0.05, 1.0), st.floats(-20, 100),
       st.floats(1, 40))
def test_scaled_damping_gives_the_published_probability(alpha, beta, mu, mean_v, sd_v):
    model = PAPER_MODEL.replace(alpha=alpha, beta=beta, mean_speed_kmh=mean_v, sd_speed_kmh=sd_v)
    mean_s, sd_s = probability.scaled_system_damping_moments(mu, model)
    p = probability.squeal_probability_normal(mean_s, sd_s)
    kappa = models.speed_ratio_kappa(mean_v, sd_v)
    expected = models.squeal_probability_complex(mu, alpha, beta, kappa)
    assert math.isclose(p, expected, rel_tol=1e-9, abs_tol=1e-300)


def test_threshold_speed_is_where_the_scaled_damping_changes_sign():
    mu = np.array([0.38, 0.49, 0.6])
    v_star = models.threshold_speed_kmh(mu)
    np.testing.assert_allclose(probability.scaled_system_damping_kmh(v_star, mu), 0, atol=1e-12)
    assert np.all(probability.scaled_system_damping_kmh(v_star - 1e-6, mu) < 0)
    assert np.all(np.diff(v_star) < 0)  # lower friction, higher threshold (beta < 0)


# --- the published model: bounds and monotonicity in each argument ------------------------------

model_args = st.fixed_dictionaries({
    "rh_percent": st.floats(0, 100),
    "alpha": st.floats(-3, 3),
    "beta": st.floats(-3, 3),
    "mean_speed_kmh": st.floats(1, 100),
    "sd_speed_kmh": st.floats(1, 40),
})


def _p_at(rh_percent, **fields):
    return models.squeal_probability_vs_humidity(rh_percent, PAPER_MODEL.replace(**fields))


@given(model_args, st.floats(1e-3, 5))
def test_published_model_is_monotone_in_each_argument(args, step):
    p = _p_at(**args)
    assert 0.0 <= p <= 1.0

    def at(**change):
        return _p_at(**dict(args, **change))

    # faster trains: less squeal; more speed spread (with <V> > 0): more slow passes, more squeal
    assert at(mean_speed_kmh=args["mean_speed_kmh"] + step) <= p
    assert at(sd_speed_kmh=args["sd_speed_kmh"] + step) >= p
    # alpha raises the erf argument; beta multiplies mu > 0
    assert at(alpha=args["alpha"] + step) >= p
    assert at(beta=args["beta"] + step) >= p
    # humidity lowers mu (eq 14): squeal rises with humidity exactly when beta < 0
    wetter = at(rh_percent=min(100.0, args["rh_percent"] + step))
    if args["beta"] < 0:
        assert wetter >= p
    else:
        assert wetter <= p


def test_published_model_far_tails_are_finite():
    tiny = _p_at(0.0, alpha=-20.0, beta=0.0)
    assert 0.0 < tiny < 1e-170
    kappa = models.speed_ratio_kappa(37.2, 14.3)
    assert math.isclose(tiny, 0.5 * math.erfc(20.0 + kappa), rel_tol=1e-10)
    assert _p_at(0.0, alpha=40.0, beta=0.0) == 1.0


# --- the simplified model, eq (9) ---------------------------------------------------------------


@given(st.floats(0.1, 50), st.floats(-50, 50), st.floats(0.2, 2), st.floats(-3, 3),
       st.floats(0.1, 5))
def test_simple_model_trend_has_the_sign_of_s_crit_minus_c(c, s_crit, p, mean_x, sd_x):
    assume(abs(s_crit - c) > 1e-6)
    rh = np.array([0.0, 100.0])
    mu = models.friction_from_humidity(rh)
    prob = models.squeal_probability_simple(mu, s_crit, c, p, mean_x, sd_x)
    assert np.all((prob >= 0) & (prob <= 1))
    trend = prob[1] - prob[0]
    if 0.0 < prob.min() and prob.max() < 0.5:
        # lower tail above underflow: ndtr keeps relative accuracy, so the sign must show
        assert np.sign(trend) == np.sign(s_crit - c)
    else:
        # underflow to 0 or rounding near 1 may hide the difference, never reverse it
        assert trend == 0 or np.sign(trend) == np.sign(s_crit - c)


@pytest.mark.parametrize("c", [0.5, 3.0, 10.0])
def test_simple_model_trend_flips_exactly_where_s_crit_crosses_c(c):
    mu = models.friction_from_humidity(np.linspace(0, 100, 11))

    def trend(s_crit):
        prob = models.squeal_probability_simple(mu, s_crit, c, 1.0, 2.6, 1.0)
        return np.diff(prob)

    eps = 1e-6 * c
    assert np.all(trend(c - eps) < 0)       # S_crit < c: squeal falls as humidity rises
    assert np.all(trend(c + eps) > 0)       # S_crit > c: squeal rises as humidity rises
    assert np.all(trend(c) == 0)            # S_crit = c: friction drops out
    assert np.all(trend(0.0) < 0)           # the physical S_crit = 0 < c


def test_simple_model_matches_eq8_with_its_moments():
    mu, s_crit, c, p, mean_x, sd_x = 0.45, 2.0, 1.0, 1.3, 0.7, 0.4
    mean_s = c + mu * p**2 * mean_x
    sd_s = mu * p**2 * sd_x
    assert math.isclose(models.squeal_probability_simple(mu, s_crit, c, p, mean_x, sd_x),
                        probability.squeal_probability_normal(mean_s, sd_s, s_crit), rel_tol=1e-12)


# --- Monte Carlo --------------------------------------------------------------------------------


def test_monte_carlo_agrees_with_closed_form_across_humidity():
    rh = np.linspace(0, 100, 11)
    table = probability.monte_carlo_check_complex(rh, n_passes=100_000, seed=3)
    assert len(table) == 11 >= 5
    assert (table["z"].abs() < 3).all(), table
    np.testing.assert_allclose(table["p_closed_form"], table["p_published"], rtol=1e-12)
    np.testing.assert_allclose(table["p_closed_form"], models.squeal_probability_vs_humidity(rh),
                               rtol=1e-12)


def test_monte_carlo_detects_a_wrong_closed_form():
    """The check has power: with the sqrt2 dropped from kappa the simulated P disagrees."""
    table = probability.monte_carlo_check_complex([0.0, 50.0, 100.0], n_passes=100_000, seed=3)
    mu = models.friction_from_humidity(table["rh_percent"])
    wrong = models.squeal_probability_complex(mu, PAPER_MODEL.alpha, PAPER_MODEL.beta, 37.2 / 14.3)
    se = table["standard_error"]
    assert (np.abs(table["p_monte_carlo"] - wrong) / se > 3).all()


def test_monte_carlo_is_deterministic():
    a = probability.monte_carlo_check_complex([0, 100], n_passes=5_000, seed=11)
    b = probability.monte_carlo_check_complex([0, 100], n_passes=5_000, seed=11)
    c = probability.monte_carlo_check_complex([0, 100], n_passes=5_000, seed=12)
    pd.testing.assert_frame_equal(a, b)
    assert not a["p_monte_carlo"].equals(c["p_monte_carlo"])


def test_monte_carlo_of_physical_damping_matches_eqs_12_13():
    """Passes with S = c + mu p^2 (A + X_V V + X_mu mu) in N s/m (eq 11), counted against eq (8)
    with the moments of eqs (12)-(13), at five humidity levels."""
    rng = np.random.default_rng(5)
    c, p, a, x_v, x_mu = 800.0, 1.0, -6000.0, 150.0, 4000.0
    n = 100_000
    for rh in np.linspace(0, 100, 5):
        mu = float(models.friction_from_humidity(rh))
        speed = rng.normal(37.2, 14.3, n)
        x = a + x_v * speed + x_mu * mu
        est = probability.monte_carlo_squeal_probability(
            dynamics.system_damping_from_x(x, mu, c, p))
        mean_s = probability.system_damping_mean_complex(mu, 37.2, c, p, a, x_v, x_mu)
        sd_s = probability.system_damping_sd_complex(mu, 14.3, p, x_v)
        closed = probability.squeal_probability_normal(mean_s, sd_s)
        assert 0.001 < closed < 0.999
        assert abs(est.z_score(closed)) < 3


def test_monte_carlo_estimate_standard_error():
    est = probability.MonteCarloEstimate(n_passes=400, n_squeal=100)
    assert est.probability == 0.25
    assert math.isclose(est.standard_error, math.sqrt(0.25 * 0.75 / 400))
    assert math.isclose(est.z_score(0.2), 0.05 / est.standard_error)
    none = probability.MonteCarloEstimate(n_passes=10, n_squeal=0)
    assert none.z_score(0.0) == 0.0 and none.z_score(0.1) == -math.inf


# --- speed laws and the normality of X ----------------------------------------------------------


@pytest.mark.parametrize("law", ["normal", "gamma", "lognormal"])
def test_speed_laws_have_the_site_mean_and_sd(law):
    dist = probability.speed_distribution(37.2, 14.3, law)
    assert math.isclose(dist.mean(), 37.2, rel_tol=1e-9)
    assert math.isclose(dist.std(), 14.3, rel_tol=1e-9)


def test_truncated_normal_has_no_negative_speeds_and_normal_has_phi_minus_2_6():
    assert probability.speed_distribution(law="truncated_normal").cdf(0.0) == 0.0
    neg = probability.negative_speed_fraction(37.2, 14.3)
    assert math.isclose(neg, probability.speed_distribution().cdf(0.0), rel_tol=1e-12)
    assert 0.0045 < neg < 0.0047
    with pytest.raises(ValueError):
        probability.speed_distribution(law="uniform")


def test_normal_speed_law_reproduces_the_published_curve_and_others_do_not():
    mu = models.friction_from_humidity(np.array([0.0, 100.0]))
    normal = probability.squeal_probability_speed_law(mu)
    np.testing.assert_allclose(normal, models.squeal_probability_vs_humidity([0.0, 100.0]),
                               rtol=1e-12)
    for law in ("truncated_normal", "gamma", "lognormal"):
        other = probability.squeal_probability_speed_law(mu, law=law)
        assert np.all(other < normal)  # fewer very slow passes than the normal law has


@given(st.sampled_from(probability.SPEED_LAWS), st.floats(0.05, 1.0), st.floats(1e-3, 0.5),
       st.floats(-3, 3), st.floats(-3, 0))
def test_speed_law_probability_is_a_probability_and_falls_with_friction(law, mu, step, alpha,
                                                                         beta):
    """P(V < V*(mu)) for every speed law: in [0, 1], and (beta < 0) not rising with friction."""
    model = PAPER_MODEL.replace(alpha=alpha, beta=beta)
    p = probability.squeal_probability_speed_law(mu, model, law=law)
    higher = probability.squeal_probability_speed_law(mu + step, model, law=law)
    assert 0.0 <= p <= 1.0 and 0.0 <= higher <= 1.0
    assert higher <= p


def test_sample_passes_is_deterministic_and_positive():
    a = probability.sample_passes(np.random.default_rng(1), 1000, load_cv=0.15, creep_sd=0.003)
    b = probability.sample_passes(np.random.default_rng(1), 1000, load_cv=0.15, creep_sd=0.003)
    pd.testing.assert_frame_equal(a, b)
    assert (a > 0).all().all()
    fixed = probability.sample_passes(np.random.default_rng(1), 10)
    assert (fixed["normal_load_n"] == 100e3).all() and (fixed["creep"] == 0.02).all()


def test_x_on_the_falling_branch_is_negative_and_nearly_normal():
    passes = probability.sample_passes(np.random.default_rng(2), 20_000)
    x = probability.system_parameter_x_samples(passes, 0.6)
    assert np.all(x < 0)
    summary = probability.normality_summary(x)
    assert abs(summary["skewness"]) < 0.2 and summary["qq_correlation"] > 0.99


def test_x_of_speed_is_concave_so_its_lower_tail_is_longer_at_two_sigma():
    # X = -N (1 - A) B exp(-B V xi) on the falling branch: concave in V ...
    speed = np.linspace(1.0, 30.0, 200)
    x = dynamics.system_parameter_x(100e3, 0.02, speed, 0.6)
    assert np.all(np.diff(x, 2) < 0)
    # ... so the speed-only sample is negatively skewed, with more mass beyond -2 sigma than a
    # normal law and less beyond +2 sigma, and bounded by X(V -> 0) = -N (1 - A) B
    passes = probability.sample_passes(np.random.default_rng(3), 200_000)
    sample = probability.system_parameter_x_samples(passes, 0.6)
    tails = probability.tail_comparison(sample)
    se = np.sqrt(tails["normal_share"] * (1 - tails["normal_share"]) / sample.size)
    assert probability.normality_summary(sample)["skewness"] < 0
    assert tails["share_below"] > tails["normal_share"] + 3 * se
    assert tails["share_above"] < tails["normal_share"] - 3 * se
    bound = -100e3 * (1 - contact.POLACH_A) * contact.POLACH_B_S_PER_M
    assert sample.min() > bound
    assert math.isclose(float(dynamics.system_parameter_x(100e3, 0.02, 1e-9, 0.6)), bound,
                        rel_tol=1e-6)
    q = probability.standardised_quantile(sample, [0.0264, 0.059])
    assert np.all(q < stats.norm.ppf([0.0264, 0.059]))


def test_tail_comparison_of_a_normal_sample_matches_the_normal_law():
    z = np.random.default_rng(5).normal(3.0, 2.0, size=400_000)
    tails = probability.tail_comparison(z, z_level=2.0)
    assert abs(tails["share_below"] - tails["normal_share"]) < 1e-3
    assert abs(tails["share_above"] - tails["normal_share"]) < 1e-3
    assert tails["z_min"] < -4 and tails["z_max"] > 4
    np.testing.assert_allclose(probability.standardised_quantile(z, [0.01, 0.5, 0.99]),
                               stats.norm.ppf([0.01, 0.5, 0.99]), atol=0.02)


def test_normal_approximation_check_is_exact_for_normal_and_wrong_for_skewed_samples():
    rng = np.random.default_rng(4)
    normal = probability.normal_approximation_check(rng.normal(size=400_000), [0.01, 0.05])
    np.testing.assert_allclose(normal["ratio"], 1.0, atol=0.05)
    np.testing.assert_allclose(normal["ratio_robust"], 1.0, atol=0.05)
    # an exponential sample has no lower tail at all: the normal law badly overstates it
    skewed = probability.normal_approximation_check(rng.exponential(size=400_000), [0.01])
    assert skewed["ratio"].iloc[0] > 3
    assert (skewed["p_sampled"] - skewed["p_target"]).abs().max() < 1e-3


def test_paper_constants_used_as_defaults():
    assert models.threshold_speed_kmh(0.0) == pytest.approx(
        math.sqrt(2) * paper_value("sd_speed_kmh") * paper_value("alpha"))
    assert PAPER_MODEL == models.SquealModel.published()
    for name in ("alpha", "beta", "mu_intercept", "mu_slope_per_rh_percent", "mean_speed_kmh",
                 "sd_speed_kmh", "s_crit"):
        assert getattr(PAPER_MODEL, name) == paper_value(name)


@settings(max_examples=30)
@given(st.floats(0.05, 1.0), st.floats(-3, 3), st.floats(-3, 3))
def test_scaled_damping_criterion_is_the_speed_threshold(mu, alpha, beta):
    speeds = np.linspace(-20, 100, 241)
    model = PAPER_MODEL.replace(alpha=alpha, beta=beta)
    s = probability.scaled_system_damping_kmh(speeds, mu, model)
    v_star = models.threshold_speed_kmh(mu, model)
    np.testing.assert_array_equal(probability.squeals(s), speeds < v_star)


# --- simplified versus complex ------------------------------------------------------------------


def test_simple_margin_form_is_eq9():
    mu, s_crit, c, p, mean_x, sd_x = 0.5, 3.0, 1.0, 1.2, 2.0, 0.8
    margin = (s_crit - c) / (p**2 * sd_x)
    kappa_x = mean_x / (math.sqrt(2) * sd_x)
    assert math.isclose(simple_complex.squeal_probability_simple_margin(mu, margin, kappa_x),
                        models.squeal_probability_simple(mu, s_crit, c, p, mean_x, sd_x),
                        rel_tol=1e-12)


def test_fit_simple_model_recovers_a_known_margin_and_needs_a_positive_one():
    rh = np.linspace(0, 100, 21)
    mu = models.friction_from_humidity(rh)
    truth = simple_complex.squeal_probability_simple_margin(mu, 0.25, 1.6)
    fit = simple_complex.fit_simple_model(rh, truth, kappa_x=None)
    assert math.isclose(fit.margin, 0.25, rel_tol=1e-6)
    assert math.isclose(fit.kappa_x, 1.6, rel_tol=1e-6)
    assert fit.max_abs_error < 1e-9
    published = simple_complex.fit_simple_model(rh, models.squeal_probability_vs_humidity(rh))
    assert published.margin > 0
    # by default kappa_X is fitted, not borrowed from eq (15)'s speed ratio
    assert published.kappa_x != paper_value("kappa")
    assert published == simple_complex.fit_simple_model(
        rh, models.squeal_probability_vs_humidity(rh), kappa_x=None)


@given(st.floats(0.0, 3.0), st.floats(-3, 3), st.floats(-3, 3))
def test_complex_model_from_eq16_refits_to_alpha_beta(gamma, alpha, beta):
    par = simple_complex.complex_model_from_eq16(gamma, PAPER_MODEL.replace(alpha=alpha, beta=beta))
    mu = np.linspace(0.38, 0.6, 1001)
    combination = simple_complex.eq16_combination(mu, **par)
    slope, intercept = np.polyfit(mu, combination, 1)
    assert math.isclose(intercept, alpha, abs_tol=1e-8)
    assert math.isclose(slope, beta, abs_tol=1e-8)
    assert par["damping_c"] >= par["s_crit"]


def test_complex_model_from_eq16_rejects_negative_gamma():
    with pytest.raises(ValueError):
        simple_complex.complex_model_from_eq16(-0.1)


def test_probability_jacobian_matches_finite_differences_and_has_rank_2():
    rh = np.linspace(0, 100, 11)
    jac = simple_complex.probability_jacobian(rh)
    base = {"alpha": 1.19, "beta": -1.20, "mean_speed_kmh": 37.2, "sd_speed_kmh": 14.3}
    for name in simple_complex.MODEL_PARAMETERS:
        h = 1e-6 * max(1.0, abs(base[name]))
        up = _p_at(rh, **dict(base, **{name: base[name] + h}))
        down = _p_at(rh, **dict(base, **{name: base[name] - h}))
        np.testing.assert_allclose(jac[name], (up - down) / (2 * h), rtol=1e-5, atol=1e-10)
    assert np.linalg.matrix_rank(jac.to_numpy(), tol=1e-10) == 2


def test_monte_carlo_check_sensitivities_across_humidity():
    par = simple_complex.complex_model_from_eq16(1.0)
    table = simple_complex.monte_carlo_check_sensitivities(np.linspace(0, 100, 6), 100_000, seed=9,
                                                        **par)
    assert (table["z"].abs() < 3).all(), table
    # gamma = 1 bends the curve away from the published line by more than the noise
    assert ((table["p_closed_form"] - table["p_published"]).abs() > 5 * table["standard_error"]
            ).any()
