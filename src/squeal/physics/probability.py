"""The probabilistic criterion for squeal (eqs 6-8, 10-13) and its Monte Carlo checks.

The paper turns the damping criterion of one pass into a probability over many passes:

- eq (6): a pass squeals when its system damping S = c + mu p**2 X (eq 5, with the system
  parameter X = N f'(xi) / V of eq 7) is below a critical value, S < S_crit
  (:func:`squeal.physics.dynamics.system_damping_from_x`, :func:`squeals`);
- eq (8): if S is normal over passes, a pass squeals with probability
  P = 1/2 [1 + erf((S_crit - <S>) / (sigma_S sqrt2))] (:func:`squeal_probability_normal`), and
  n passes give on average n P squeals, with binomial spread (:func:`expected_squeal_count`,
  :func:`squeal_count_sd`, :func:`squeal_count_interval`);
- eqs (10)-(13): the *complex* model linearises X in speed and friction,
  X = X0 + dX/dV (V - V0) + dX/dmu (mu - mu0), which gives <S> and sigma_S in closed form
  (:func:`system_damping_mean_complex`, :func:`system_damping_sd_complex`) and the argument of
  the error function (:func:`erf_argument_from_sensitivities`) that the paper's eq (16)
  summarises by alpha + beta mu (how well, and what it leaves undetermined, is in
  :mod:`squeal.physics.simple_complex`).

Because the paper publishes only alpha and beta, not c, p or the sensitivities, the damping
of one pass is known only up to the positive factor p**2 dX/dV. Dividing by it, eqs (11) and
(16) give the *scaled damping* S / (p**2 dX/dV) = mu (V - V*(mu)) [km/h], with the threshold
speed V*(mu) = sqrt2 sigma_V (alpha + beta mu) below which a pass squeals
(:func:`squeal.models.threshold_speed_kmh`, :func:`scaled_system_damping_kmh`). That is the
per-pass model
the Monte Carlo checks sample (:func:`monte_carlo_check_complex`).

Beyond the paper, this module also holds the checks on its normal assumption: speed laws with
the site's mean and standard deviation (:func:`speed_distribution`), the share of a normal law
at negative speed (:func:`negative_speed_fraction`), samples of X from the creep law of
:mod:`squeal.physics.contact` (:func:`system_parameter_x_samples`) and the probability the normal
assumption gives against the one the samples give (:func:`normal_approximation_check`).

Everything takes scalars or numpy arrays; random draws come from a seeded
:class:`numpy.random.Generator` passed in by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats
from scipy.special import ndtr

from squeal import models
from squeal.models import PAPER_MODEL, SQRT2, SquealModel
from squeal.physics.contact import DEFAULT_LAW, CreepLaw
from squeal.physics.dynamics import system_parameter_x

KMH_PER_M_S = 3.6

#: Speed laws :func:`speed_distribution` knows, all with the site's mean and spread.
SPEED_LAWS = ("normal", "truncated_normal", "gamma", "lognormal")


# --- eqs (5)-(8): the criterion, one pass and n passes -----------------------------------------


def squeals(system_damping, s_crit: float = PAPER_MODEL.s_crit):
    """The squeal criterion of eq (6): True where S < S_crit.

    Parameters
    ----------
    system_damping : array_like
        S of each pass [N s/m] (or any unit, if ``s_crit`` shares it).
    s_crit : float
        Critical damping S_crit; default 0, the paper's choice for the complex model.

    >>> squeals([-1.0, 0.0, 2.0]).tolist()
    [True, False, False]
    """
    return np.asarray(system_damping, dtype=float) < s_crit


def squeal_probability_normal(mean_s, sd_s, s_crit: float = PAPER_MODEL.s_crit):
    """Probability that one pass squeals when S is normal, eq (8) divided by n.

    P = 1/2 [1 + erf((S_crit - <S>) / (sigma_S sqrt2))] = Phi((S_crit - <S>) / sigma_S),

    evaluated with :func:`scipy.special.ndtr`, which keeps full relative accuracy in the lower
    tail (where ``1 + erf`` loses every digit).

    Parameters
    ----------
    mean_s : array_like
        Mean system damping <S> over passes [N s/m].
    sd_s : array_like
        Standard deviation sigma_S of the system damping [N s/m], > 0.
    s_crit : float
        Critical damping S_crit [N s/m]; default 0.

    Returns
    -------
    numpy.ndarray
        P(S < S_crit) [-].

    >>> round(float(squeal_probability_normal(2.0, 1.0)), 6)
    0.02275
    """
    sd = np.asarray(sd_s, dtype=float)
    if np.any(sd <= 0):
        raise ValueError("sd_s must be > 0")
    return ndtr((s_crit - np.asarray(mean_s, dtype=float)) / sd)


def expected_squeal_count(n_passes, p_squeal):
    """Mean number of squealing passes among ``n_passes``, <n_squeal> = n P (eq 8).

    >>> float(expected_squeal_count(2100, 0.0264))
    55.44
    """
    return np.asarray(n_passes, dtype=float) * np.asarray(p_squeal, dtype=float)


def squeal_count_sd(n_passes, p_squeal):
    """Binomial standard deviation of the squeal count, sqrt(n P (1 - P)) [passes].

    Passes are taken as independent trials with the same P, which is what eq (8) assumes.

    >>> round(float(squeal_count_sd(2100, 0.0264)), 3)
    7.347
    """
    return stats.binom.std(np.asarray(n_passes), np.asarray(p_squeal, dtype=float))


def squeal_count_interval(n_passes, p_squeal, level: float = 0.95):
    """Central binomial interval (low, high) holding ``level`` of the squeal counts [passes].

    >>> [int(k) for k in squeal_count_interval(2100, 0.0264)]
    [42, 70]
    """
    return stats.binom.interval(level, np.asarray(n_passes), np.asarray(p_squeal, dtype=float))


# --- eqs (10)-(13): the complex model -----------------------------------------------------------


def x_offset_a(x0, dx_dspeed, dx_dmu, speed0_kmh, mu0):
    """The constant A = X0 - dX/dV|0 V0 - dX/dmu|0 mu0 of eq (12) [N s/m].

    Parameters
    ----------
    x0 : array_like
        System parameter at the nominal state, X0 [N s/m].
    dx_dspeed : array_like
        dX/dV at the nominal state [N s/m per km/h].
    dx_dmu : array_like
        dX/dmu at the nominal state [N s/m].
    speed0_kmh, mu0 : array_like
        Nominal speed V0 [km/h] and friction mu0 [-].
    """
    return x0 - dx_dspeed * np.asarray(speed0_kmh, dtype=float) - dx_dmu * np.asarray(mu0)


def system_damping_mean_complex(
    mu, mean_speed_kmh, damping_c, participation_p, x_offset, dx_dspeed, dx_dmu
):
    """Mean system damping of the complex model, eq (12) [N s/m].

    <S> = c + mu p**2 (A + dX/dV|0 <V> + dX/dmu|0 mu).

    Parameters
    ----------
    mu : array_like
        Friction coefficient [-] (the same for every pass of a day).
    mean_speed_kmh : array_like
        Mean pass speed <V> [km/h].
    damping_c : array_like
        Modal damping c [N s/m].
    participation_p : array_like
        Modal participation factor p [-].
    x_offset : array_like
        A of eq (12) [N s/m] (:func:`x_offset_a`).
    dx_dspeed : array_like
        dX/dV|0 [N s/m per km/h].
    dx_dmu : array_like
        dX/dmu|0 [N s/m].

    >>> float(system_damping_mean_complex(0.5, 40.0, 10.0, 1.0, -80.0, 1.0, 20.0))
    -5.0
    """
    mu = np.asarray(mu, dtype=float)
    return damping_c + mu * participation_p**2 * (
        x_offset + dx_dspeed * np.asarray(mean_speed_kmh, dtype=float) + dx_dmu * mu
    )


def system_damping_sd_complex(mu, sd_speed_kmh, participation_p, dx_dspeed):
    """Standard deviation of the system damping of the complex model, eq (13) [N s/m].

    sigma_S = mu p**2 |dX/dV|0| sigma_V. The paper writes it without the absolute value, which
    presumes dX/dV > 0 (faster passes are better damped, as X = N f'/V with f' < 0 implies).

    >>> float(system_damping_sd_complex(0.5, 14.0, 2.0, 3.0))
    84.0
    """
    return (
        np.asarray(mu, dtype=float) * participation_p**2 * np.abs(dx_dspeed)
        * np.asarray(sd_speed_kmh, dtype=float)
    )


def erf_argument_from_sensitivities(
    mu, mean_speed_kmh, sd_speed_kmh, damping_c, participation_p, x_offset, dx_dspeed, dx_dmu,
    s_crit: float = PAPER_MODEL.s_crit,
):
    """(S_crit - <S>) / (sigma_S sqrt2) of eq (8) with <S>, sigma_S from eqs (12), (13) [-]."""
    mean_s = system_damping_mean_complex(
        mu, mean_speed_kmh, damping_c, participation_p, x_offset, dx_dspeed, dx_dmu
    )
    sd_s = system_damping_sd_complex(mu, sd_speed_kmh, participation_p, dx_dspeed)
    return (s_crit - mean_s) / (SQRT2 * sd_s)


# --- eq (16) taken as exact: damping per pass in units of p**2 dX/dV -----------------------------


def scaled_system_damping_kmh(speed_kmh, mu, model: SquealModel = PAPER_MODEL):
    """System damping of one pass divided by p**2 dX/dV|0: mu (V - V*(mu)) [km/h].

    From eq (11), S = mu p**2 dX/dV (V - V*(mu)) exactly once the c, A and dX/dmu terms are
    collected into V*(mu) (:func:`squeal.models.threshold_speed_kmh`); eq (16) is what makes V*
    linear in mu.
    The unknown positive factor p**2 dX/dV [N s/m per km/h] does not change the sign of S, so
    the criterion S < 0 (eq 6 with S_crit = 0) can be evaluated on this scaled damping.

    Parameters
    ----------
    speed_kmh : array_like
        Pass speed V [km/h].
    mu : array_like
        Friction coefficient [-], broadcast against ``speed_kmh``.
    model : squeal.models.SquealModel
        alpha, beta and sigma_V of V*(mu); default the paper's.

    >>> m = PAPER_MODEL.replace(alpha=1.0, beta=0.0, sd_speed_kmh=10.0 / SQRT2)
    >>> float(scaled_system_damping_kmh(0.0, 0.5, m))
    -5.0
    """
    mu = np.asarray(mu, dtype=float)
    return mu * (np.asarray(speed_kmh, dtype=float) - models.threshold_speed_kmh(mu, model))


def scaled_system_damping_moments(mu, model: SquealModel = PAPER_MODEL):
    """Mean and standard deviation of the scaled damping (eqs 12, 13 over p**2 dX/dV) [km/h].

    <S>/(p**2 dX/dV) = mu (<V> - V*(mu)) and sigma_S/(p**2 dX/dV) = mu sigma_V.

    >>> [round(float(v), 3) for v in scaled_system_damping_moments(0.6)]
    [16.617, 8.58]
    """
    mu = np.asarray(mu, dtype=float)
    mean = mu * (model.mean_speed_kmh - models.threshold_speed_kmh(mu, model))
    return mean, mu * model.sd_speed_kmh


# --- speed laws -------------------------------------------------------------------------------


def speed_distribution(
    mean_speed_kmh: float = PAPER_MODEL.mean_speed_kmh,
    sd_speed_kmh: float = PAPER_MODEL.sd_speed_kmh,
    law: str = "normal",
):
    """A frozen :mod:`scipy.stats` law of pass speed [km/h].

    The paper publishes only the mean and standard deviation of speed. The laws:

    - ``"normal"`` -- the paper's, N(<V>, sigma_V); it has mass at negative speed
      (:func:`negative_speed_fraction`);
    - ``"truncated_normal"`` -- the *normal cut at zero*: the same normal with its negative part
      cut off and the rest renormalised, so its mean and spread shift (37.39 and 14.04 km/h for
      the paper's 37.2 and 14.3). Not the synthetic generator's *moment-matched* truncated
      normal (:func:`squeal.studies.synthetic.truncated_normal_parameters`), whose parent is placed
      so
      that the cut law keeps the given mean and sd;
    - ``"gamma"`` and ``"lognormal"`` -- positive laws with exactly the given mean and standard
      deviation (shape k = (<V>/sigma_V)**2 for the gamma).

    >>> law = speed_distribution(law="gamma")
    >>> round(float(law.mean()), 6), round(float(law.std()), 6)
    (37.2, 14.3)
    >>> cut = speed_distribution(law="truncated_normal")
    >>> round(float(cut.mean()), 2), round(float(cut.std()), 2)
    (37.39, 14.04)
    """
    if sd_speed_kmh <= 0:
        raise ValueError("sd_speed_kmh must be > 0")
    if law == "normal":
        return stats.norm(mean_speed_kmh, sd_speed_kmh)
    if law == "truncated_normal":
        return stats.truncnorm(-mean_speed_kmh / sd_speed_kmh, np.inf,
                               loc=mean_speed_kmh, scale=sd_speed_kmh)
    if mean_speed_kmh <= 0:
        raise ValueError(f"the {law} law needs mean_speed_kmh > 0")
    cv = sd_speed_kmh / mean_speed_kmh
    if law == "gamma":
        return stats.gamma(cv**-2, scale=sd_speed_kmh * cv)
    if law == "lognormal":
        return stats.lognorm(np.sqrt(np.log1p(cv**2)), scale=mean_speed_kmh / np.sqrt(1 + cv**2))
    raise ValueError(f"unknown speed law {law!r}; known: {', '.join(SPEED_LAWS)}")


def negative_speed_fraction(
    mean_speed_kmh: float = PAPER_MODEL.mean_speed_kmh,
    sd_speed_kmh: float = PAPER_MODEL.sd_speed_kmh,
):
    """Share of a normal speed law below zero, Phi(-<V>/sigma_V) [-].

    >>> round(float(negative_speed_fraction()), 5)
    0.00464
    """
    return ndtr(-np.asarray(mean_speed_kmh, dtype=float) / sd_speed_kmh)


def squeal_probability_speed_law(mu, model: SquealModel = PAPER_MODEL, law: str = "normal"):
    """P(V < V*(mu)) under a chosen speed law, with V* from eq (16) as fitted by the paper [-].

    With the ``"normal"`` law this is the paper's P = 1/2 [1 + erf(alpha + beta mu - kappa)].
    With another law it answers: what would the same threshold give if speeds were not normal?
    (alpha and beta themselves were fitted under the normal law.)

    >>> round(float(squeal_probability_speed_law(0.6)), 4)
    0.0264
    """
    v_star = models.threshold_speed_kmh(mu, model)
    return speed_distribution(model.mean_speed_kmh, model.sd_speed_kmh, law).cdf(v_star)


# --- Monte Carlo --------------------------------------------------------------------------------


@dataclass(frozen=True)
class MonteCarloEstimate:
    """A simulated squeal probability: ``n_squeal`` squealing passes out of ``n_passes``.

    >>> est = MonteCarloEstimate(n_passes=10_000, n_squeal=250)
    >>> est.probability, round(est.standard_error, 6)
    (0.025, 0.001561)
    """

    n_passes: int
    n_squeal: int

    @property
    def probability(self) -> float:
        """Fraction of passes that squealed [-]."""
        return self.n_squeal / self.n_passes

    @property
    def standard_error(self) -> float:
        """Binomial standard error sqrt(p (1 - p) / n) of :attr:`probability` [-]."""
        p = self.probability
        return float(np.sqrt(p * (1.0 - p) / self.n_passes))

    def z_score(self, p_expected: float) -> float:
        """(simulated - expected) / standard error; inf if the standard error is 0."""
        diff = self.probability - float(p_expected)
        se = self.standard_error
        if se == 0.0:
            return 0.0 if diff == 0.0 else float(np.copysign(np.inf, diff))
        return diff / se


def monte_carlo_squeal_probability(system_damping, s_crit: float = PAPER_MODEL.s_crit):
    """Count the passes with S < S_crit (eq 6) among simulated dampings.

    >>> monte_carlo_squeal_probability([-1.0, 1.0, 2.0, -0.5]).probability
    0.5
    """
    hits = squeals(system_damping, s_crit)
    return MonteCarloEstimate(n_passes=int(hits.size), n_squeal=int(np.count_nonzero(hits)))


def simulate_scaled_damping_kmh(
    rng: np.random.Generator,
    n_passes: int,
    mu: float,
    model: SquealModel = PAPER_MODEL,
    law: str = "normal",
):
    """Scaled damping mu (V - V*(mu)) [km/h] of ``n_passes`` passes with speeds drawn from
    :func:`speed_distribution` (one friction coefficient for all of them, as on one day)."""
    speeds = speed_distribution(model.mean_speed_kmh, model.sd_speed_kmh, law).rvs(
        size=n_passes, random_state=rng
    )
    return scaled_system_damping_kmh(speeds, mu, model)


def monte_carlo_table(rh_percent, seed, closed_form, simulate_damping, published,
                      s_crit: float, friction=models.friction_from_humidity):
    """Simulated against closed-form squeal probability at each humidity (the loop shared by
    :func:`monte_carlo_check_complex` and
    :func:`squeal.physics.simple_complex.monte_carlo_check_sensitivities`).

    ``closed_form(mu)`` gives eq (8)'s P, ``simulate_damping(rng, mu)`` the damping of each
    simulated pass, ``published(rh)`` the paper's curve; friction is ``friction(rh)``, by
    default the paper's eq (14). Each humidity level draws from its own stream, spawned from
    ``seed``.
    """
    rh = np.atleast_1d(np.asarray(rh_percent, dtype=float))
    mu = friction(rh)
    streams = np.random.default_rng(seed).spawn(rh.size)
    rows = []
    for h, m, rng in zip(rh, mu, streams, strict=True):
        p_closed = float(closed_form(m))
        est = monte_carlo_squeal_probability(simulate_damping(rng, m), s_crit)
        rows.append({
            "rh_percent": float(h),
            "mu": float(m),
            "p_closed_form": p_closed,
            "p_published": float(published(h)),
            "p_monte_carlo": est.probability,
            "standard_error": est.standard_error,
            "z": est.z_score(p_closed),
        })
    return pd.DataFrame(rows)


def monte_carlo_check_complex(
    rh_percent,
    n_passes: int,
    seed: int = 0,
    model: SquealModel = PAPER_MODEL,
):
    """Simulate passes at each humidity and compare with eq (8) in closed form.

    At each relative humidity, friction is mu(H) of eq (14) (``model``'s line, by default the
    paper's, as are its speed statistics and alpha, beta); ``n_passes`` speeds are drawn from
    the normal law N(<V>, sigma_V); each pass gets its scaled damping mu (V - V*(mu)) (eq 11
    with eq 16) and squeals if it is negative (eq 6). The closed form is eq (8) with the moments
    of eqs (12)-(13), :func:`squeal_probability_normal` of :func:`scaled_system_damping_moments`.
    Each humidity level draws from its own stream, spawned from ``seed``.

    Returns
    -------
    pandas.DataFrame
        One row per humidity: ``rh_percent``, ``mu``, ``p_closed_form``, ``p_published``
        (:func:`squeal.models.squeal_probability_vs_humidity`), ``p_monte_carlo``,
        ``standard_error``, ``z`` (simulated minus closed form, in standard errors).
    """
    return monte_carlo_table(
        rh_percent, seed,
        closed_form=lambda m: squeal_probability_normal(
            *scaled_system_damping_moments(m, model)),
        simulate_damping=lambda rng, m: simulate_scaled_damping_kmh(rng, n_passes, m, model),
        published=lambda h: models.squeal_probability_vs_humidity(h, model),
        s_crit=model.s_crit,
        friction=lambda h: models.friction_from_humidity(h, model.mu_intercept,
                                                         model.mu_slope_per_rh_percent),
    )


# --- how normal is X? -------------------------------------------------------------------------


def _positive_normal(rng, n, mean, sd):
    """n draws of N(mean, sd) truncated to > 0 (mean itself if sd == 0)."""
    if sd == 0:
        return np.full(n, float(mean))
    return stats.truncnorm(-mean / sd, np.inf, loc=mean, scale=sd).rvs(size=n, random_state=rng)


def sample_passes(
    rng: np.random.Generator,
    n_passes: int,
    mean_speed_kmh: float = PAPER_MODEL.mean_speed_kmh,
    sd_speed_kmh: float = PAPER_MODEL.sd_speed_kmh,
    speed_law: str = "truncated_normal",
    normal_load_n: float = 100e3,
    load_cv: float = 0.0,
    creep: float = 0.02,
    creep_sd: float = 0.0,
):
    """Draw the random inputs of ``n_passes`` axle passes.

    Speed V from :func:`speed_distribution` (default: the site's normal law cut at zero,
    because X = N f'(xi)/V is meaningless at V <= 0); wheel load N and nominal
    creepage xi (about the angle of attack) from normal laws truncated to positive values, with
    means ``normal_load_n`` [N] and ``creep`` [-], coefficient of variation ``load_cv`` [-] and
    standard deviation ``creep_sd`` [-]. Zero spread keeps the input at its mean. The three are
    drawn independently (an assumption: the paper gives no joint law).

    Returns
    -------
    pandas.DataFrame
        Columns ``speed_kmh``, ``normal_load_n``, ``creep``.
    """
    speed = speed_distribution(mean_speed_kmh, sd_speed_kmh, speed_law).rvs(
        size=n_passes, random_state=rng
    )
    load = _positive_normal(rng, n_passes, normal_load_n, load_cv * normal_load_n)
    xi = _positive_normal(rng, n_passes, creep, creep_sd)
    return pd.DataFrame({"speed_kmh": speed, "normal_load_n": load, "creep": xi})


def system_parameter_x_samples(passes: pd.DataFrame, mu: float, law: CreepLaw = DEFAULT_LAW):
    """X = N f'(xi) / V [N s/m] of each pass (eq 7), with the creep law of
    :mod:`squeal.physics.contact`.

    ``passes`` is a table from :func:`sample_passes`; ``law`` is the creep law's parameters
    (:class:`squeal.physics.contact.CreepLaw`).
    """
    return system_parameter_x(
        passes["normal_load_n"].to_numpy(), passes["creep"].to_numpy(),
        passes["speed_kmh"].to_numpy() / KMH_PER_M_S, mu, law=law,
    )


def normality_summary(samples) -> dict:
    """How far a sample is from normal: moments and the straightness of its normal QQ plot.

    Returns a dict of floats: ``mean``, ``sd`` (ddof = 1), ``skewness``, ``excess_kurtosis``
    (0 for a normal law) and ``qq_correlation`` (the correlation r of the normal probability
    plot of :func:`scipy.stats.probplot`; 1 for a perfectly normal sample).

    >>> s = normality_summary(np.random.default_rng(1).normal(size=20_000))
    >>> abs(s["skewness"]) < 0.05, s["qq_correlation"] > 0.999
    (True, True)
    """
    x = np.asarray(samples, dtype=float)
    _, (_, _, r) = stats.probplot(x, dist="norm")
    return {
        "mean": float(np.mean(x)),
        "sd": float(np.std(x, ddof=1)),
        "skewness": float(stats.skew(x)),
        "excess_kurtosis": float(stats.kurtosis(x)),
        "qq_correlation": float(r),
    }


def tail_comparison(samples, z_level: float = 2.0) -> dict:
    """Where a sample's tails lie against a normal law with the sample's mean and sd.

    The sample is standardised by its own mean and standard deviation (ddof = 1), z = (x -
    <x>) / s -- the standardisation eq (8) applies. Returns a dict of floats:

    - ``share_below``, ``share_above`` -- fractions of the sample with z < -``z_level`` and
      z > ``z_level`` [-];
    - ``normal_share`` -- Phi(-``z_level``), what a normal law puts beyond either level [-];
    - ``z_min``, ``z_max`` -- the standardised extremes of the sample [-].

    A longer lower tail at the level means ``share_below > normal_share``; negative skewness
    with a hard bound far out shows as ``share_below > normal_share`` together with a ``z_min``
    only a little beyond the level.

    >>> t = tail_comparison(-np.random.default_rng(1).exponential(size=100_000))
    >>> t["share_below"] > t["normal_share"] > t["share_above"]
    True
    """
    x = np.asarray(samples, dtype=float)
    z = (x - np.mean(x)) / np.std(x, ddof=1)
    return {
        "share_below": float(np.mean(z < -z_level)),
        "share_above": float(np.mean(z > z_level)),
        "normal_share": float(ndtr(-z_level)),
        "z_min": float(z.min()),
        "z_max": float(z.max()),
    }


def standardised_quantile(samples, probability) -> np.ndarray:
    """The sample's ``probability``-quantiles in standard deviations from its mean [-].

    Compare with the normal law's quantile, ``scipy.stats.norm.ppf(probability)``: a lower
    quantile further out than the normal one means more of the sample lies in that tail.

    >>> x = np.random.default_rng(2).normal(5.0, 3.0, size=200_000)
    >>> abs(float(standardised_quantile(x, 0.025)) + 1.96) < 0.03
    True
    """
    x = np.asarray(samples, dtype=float)
    return (np.quantile(x, probability) - np.mean(x)) / np.std(x, ddof=1)


def normal_approximation_check(samples, p_true_targets):
    """The probability eq (8) gives for X < t, against the sampled one, at chosen thresholds.

    For each target probability q, the threshold t is the sample q-quantile of X (so that the
    sampled P(X < t) is about q). The normal assumption replaces the sample by a normal law with
    the sample's mean and standard deviation: P_normal = Phi((t - <X>) / sigma_X). Because
    S = c + mu p**2 X, "X < t" is the squeal criterion S < S_crit for t = (S_crit - c)/(mu p**2),
    so this is the error of eq (8) at a site whose c, p and S_crit put the true squeal
    probability at q -- without needing those unknowns.

    A second normal law, located and scaled robustly (median and the normal-consistent median
    absolute deviation, :func:`scipy.stats.median_abs_deviation`), shows whether the *core* of
    the sample is normal even when a few extreme values spoil the moments.

    Returns
    -------
    pandas.DataFrame
        One row per target: ``p_target``, ``threshold_x``, ``p_sampled`` (fraction of samples
        with X < t), ``standard_error`` (binomial, of ``p_sampled``), ``p_normal`` (moments),
        ``ratio`` = p_normal / p_sampled, ``p_normal_robust`` and ``ratio_robust``.
    """
    x = np.asarray(samples, dtype=float)
    mean, sd = float(np.mean(x)), float(np.std(x, ddof=1))
    centre = float(np.median(x))
    spread = float(stats.median_abs_deviation(x, scale="normal"))
    rows = []
    for q in np.atleast_1d(p_true_targets):
        t = float(np.quantile(x, q))
        est = MonteCarloEstimate(n_passes=int(x.size), n_squeal=int(np.count_nonzero(x < t)))
        p_normal = float(ndtr((t - mean) / sd))
        p_robust = float(ndtr((t - centre) / spread))
        rows.append({
            "p_target": float(q),
            "threshold_x": t,
            "p_sampled": est.probability,
            "standard_error": est.standard_error,
            "p_normal": p_normal,
            "ratio": p_normal / est.probability if est.n_squeal else float("inf"),
            "p_normal_robust": p_robust,
            "ratio_robust": p_robust / est.probability if est.n_squeal else float("inf"),
        })
    return pd.DataFrame(rows)
