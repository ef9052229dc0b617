"""When a per-day table can fix alpha and beta of eq (16): the checks made before any fit.

Through eq (14), Phi^-1(P)/sqrt2 = alpha + beta mu(H) - kappa is a probit line in the day's
humidity H: two parameters, an intercept and a slope in H. Least squares of the bin means and
the binomial likelihood of the daily counts both return *numbers* for data that cannot fix that
line, and the numbers look like results: with squeal in one humidity bin only, the bins fit
ran off to alpha = 337.6, beta = -723.3 with a zero-width interval; one squeal in 12,000
passes gave a beta interval [1.11, 1.42] that "excludes 0". So every fit first asks
:func:`check_identifiable`, which refuses, in one line that says why and what would help:

1. **Squealing and quiet passes** -- at least :data:`EVENTS_PER_PREDICTOR` of the rarer outcome
   per predictor (:func:`min_events`): 10 squealing and 10 quiet passes for the one predictor,
   humidity, of eq (16) (20 for the speed check's probit in speed and humidity). This is the
   rule of thumb of Peduzzi et al. (1996), *A simulation study of the number of events per
   variable in logistic regression analysis*, J Clin Epidemiol 49(12):1373-1379, whose
   simulations found estimates biased and intervals mis-sized below about ten events per
   variable. Overdispersed daily counts carry less information than that count of independent
   passes, so this is a floor, not a guarantee.
2. **A spread of humidity** -- at least :data:`MIN_BINS` humidity bins with at least
   :data:`MIN_BIN_DAYS` days each (bins with fewer have no interval of their mean and are left
   out of the fit, :mod:`squeal.stats.humiditybins`). Two parameters need two points; with exactly
   two the bins fit passes through both, so it has no residual, no dispersion, no interval
   from the independent days and an R^2 of 1 by construction. The third bin is the least that
   leaves the data any say about the curve.
3. **Squeal seen at two humidities** -- at least :data:`MIN_MIXED_BINS` of those bins with both
   squealing and quiet passes (a mean squeal fraction strictly between 0 and 1). With one such
   bin, a curve through that bin's mean can approach 0 (or 1) at every other bin by steepening
   without end: the least-squares optimum lies at infinity. A table with squeal on the ten
   days above 90 %RH only (3 of 40 passes each, none on 50 drier days) gave the bins fit
   alpha = 79.7, beta = -199.8 with standard errors of 0.0000, and the binomial likelihood
   alpha = -5 x 10^14.

(A bin mean without day-to-day scatter has no measured variance; an interval that would
have zero width is reported as none, :func:`squeal.stats.fitting.normal_interval`.)

The thresholds live here once; :func:`squeal.stats.fitting.fit_squeal_model`,
:func:`squeal.stats.rivals.fit_rivals` and
:func:`squeal.stats.speedthreshold.check_speed_threshold` apply them.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from squeal.errors import SquealError
from squeal.stats.humiditybins import humidity_bins

#: Least count of the rarer outcome (squealing or quiet passes) per predictor of the fit.
EVENTS_PER_PREDICTOR = 10
#: Least number of days in a humidity bin for the bin to take part in the fit.
MIN_BIN_DAYS = 2
#: Least number of humidity bins with at least MIN_BIN_DAYS days.
MIN_BINS = 3
#: Least number of those bins that hold both squealing and quiet passes.
MIN_MIXED_BINS = 2
#: Bin widths [%RH] that :func:`check_identifiable` may suggest instead of the one given.
SUGGESTED_WIDTHS = (5.0, 10.0, 20.0, 25.0, 50.0)


def min_events(n_predictors: int = 1) -> int:
    """Least number of squealing passes, and of quiet passes, for a binary-outcome fit with
    ``n_predictors`` predictors besides its intercept (module docstring, rule 1).

    >>> min_events(1), min_events(2)
    (10, 20)
    """
    return EVENTS_PER_PREDICTOR * int(n_predictors)


def check_event_counts(n_squeal: int, n_passes: int, n_predictors: int = 1,
                       what: str = "alpha and beta") -> None:
    """Rule 1 of the module docstring on counts alone; a one-line SquealError if it fails."""
    n_squeal, n_passes = int(n_squeal), int(n_passes)
    if n_squeal == 0:
        raise SquealError(f"no squeal events in {n_passes} passes: nothing to fit")
    if n_squeal == n_passes:
        raise SquealError(f"every one of the {n_passes} passes squealed: nothing to fit")
    least = min_events(n_predictors)
    quiet = n_passes - n_squeal
    if min(n_squeal, quiet) < least:
        few = (f"only {n_squeal} of the {n_passes:,} passes squealed" if n_squeal < least
               else f"only {quiet} of the {n_passes:,} passes were quiet")
        raise SquealError(f"{few}: fitting {what} needs at least {least} squealing and {least} "
                          f"quiet passes ({EVENTS_PER_PREDICTOR} of each per predictor)")


def _bin_counts(days: pd.DataFrame, bin_width_percent: float) -> tuple[int, int]:
    """(bins with at least MIN_BIN_DAYS days, of them bins with both outcomes)."""
    bins = humidity_bins(days, bin_width_percent)
    used = bins["n_days"].to_numpy() >= MIN_BIN_DAYS
    p = bins["p_mean"].to_numpy(float)
    mixed = used & (p > 0.0) & (p < 1.0)
    return int(used.sum()), int(mixed.sum())


def _passes(days: pd.DataFrame, bin_width_percent: float) -> bool:
    used, mixed = _bin_counts(days, bin_width_percent)
    return used >= MIN_BINS and mixed >= MIN_MIXED_BINS


def _advice(days: pd.DataFrame, bin_width_percent: float) -> str:
    """What would help: another bin width that passes rules 2 and 3, else more days."""
    others = sorted((w for w in SUGGESTED_WIDTHS if not math.isclose(w, bin_width_percent)),
                    key=lambda w: abs(math.log(w / bin_width_percent)))
    for width in others:
        if _passes(days, width):
            return f"--bin-width {width:g} would give enough"
    return "more days, over a wider range of humidity"


def check_identifiable(days: pd.DataFrame, bin_width_percent: float = 10.0) -> None:
    """Refuse, with one line that says why, a per-day table whose squeal counts cannot fix
    alpha and beta of eq (16) (rules 1-3 of the module docstring).

    Parameters
    ----------
    days : pandas.DataFrame
        ``n_passes``, ``n_squeal`` and ``rh_percent`` [%] per day (days without passes are
        ignored).
    bin_width_percent : float
        Width of the humidity bins [%RH].

    Raises
    ------
    squeal.errors.SquealError
        When a rule fails.
    """
    days = days.loc[days["n_passes"] > 0]
    if len(days) == 0:
        raise SquealError("no days with both passes and weather: nothing to fit")
    check_event_counts(days["n_squeal"].sum(), days["n_passes"].sum())
    rh = days["rh_percent"].to_numpy(float)
    if np.ptp(rh) == 0.0:
        raise SquealError(f"every day has the same relative humidity ({rh[0]:g} %): the trend "
                          "with humidity cannot be fitted")
    used, mixed = _bin_counts(days, bin_width_percent)
    width = f"{bin_width_percent:g} %RH wide"
    if used < MIN_BINS:
        raise SquealError(f"only {used} humidity bin(s) ({width}) with at least {MIN_BIN_DAYS} "
                          f"days; fitting needs {MIN_BINS} or more, one more than its 2 "
                          f"parameters ({_advice(days, bin_width_percent)})")
    if mixed < MIN_MIXED_BINS:
        raise SquealError(f"only {mixed} humidity bin(s) ({width}) with both squealing and "
                          f"quiet passes; fitting needs {MIN_MIXED_BINS}: with fewer the curve "
                          "steepens without end, and alpha, beta are not identified "
                          f"({_advice(days, bin_width_percent)})")
