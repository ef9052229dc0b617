"""Figures of the probabilistic criterion (squeal.physics.probability): Figure 4's damping
densities,
the Monte Carlo check of eq (8), the shape of the system parameter X, and the P(H) model line
of Figure 7 that several chapters draw."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from squeal.plotting.style import book_axes


def plot_probability_vs_humidity(rh_percent, p_squeal, ax=None, label=None, **line_kwargs):
    """Draw P(squeal per axle pass) against relative humidity (the model line of Figure 7).

    Parameters
    ----------
    rh_percent : array_like
        Relative humidity [%].
    p_squeal : array_like
        Probability of squeal per axle pass [-], same shape.
    """
    ax = book_axes(ax)
    ax.plot(np.asarray(rh_percent), np.asarray(p_squeal), label=label, **line_kwargs)
    ax.set_xlabel("Relative humidity H [%]")
    ax.set_ylabel("P(squeal per axle pass) [-]")
    ax.set_xlim(0, 100)
    ax.set_ylim(bottom=0)
    return ax


def plot_damping_distributions(cases, s_crit: float = 0.0, ax=None, n_points: int = 600,
                               xlabel="Scaled system damping S / (p² ∂X/∂V) [km/h]"):
    """Normal densities of the system damping with the squeal area S < S_crit hatched
    (the paper's Figure 4).

    Parameters
    ----------
    cases : list of dict
        One per curve, with keys ``mean`` and ``sd`` (of S, in the unit of the x axis),
        ``label`` and optionally ``p`` (the hatched area, printed in the legend).
    s_crit : float
        Critical damping, drawn as a vertical line.
    """
    from scipy import stats

    ax = book_axes(ax)
    lo = min(c["mean"] - 4 * c["sd"] for c in cases)
    hi = max(c["mean"] + 4 * c["sd"] for c in cases)
    s = np.linspace(min(lo, s_crit), max(hi, s_crit), n_points)
    hatches = ["////", "\\\\\\\\", "xx", ".."]
    peak = 0.0
    for i, case in enumerate(cases):
        density = stats.norm.pdf(s, case["mean"], case["sd"])
        peak = max(peak, float(density.max()))
        label = case["label"]
        if "p" in case:
            label += f":\nP(S < S_crit) = {case['p']:.4f}"
        (line,) = ax.plot(s, density, label=label)
        below = s <= s_crit
        ax.fill_between(s[below], density[below], facecolor="none", edgecolor=line.get_color(),
                        hatch=hatches[i % len(hatches)], linewidth=0.5)
    ax.axvline(s_crit, color="0.2", linestyle=":", linewidth=1.2)
    ax.annotate("$S_\\mathrm{crit}$", (s_crit, 0.5 * peak), xytext=(-4, 0),
                textcoords="offset points", ha="right")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Probability density [1/(km/h)]")
    ax.set_ylim(0, 1.08 * peak)
    ax.legend(loc="upper right", fontsize=9)
    return ax


def plot_monte_carlo_check(table, ax=None, n_se: float = 3.0):
    """Simulated squeal probabilities with +- ``n_se`` standard errors over the closed form.

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`squeal.physics.probability.monte_carlo_check_complex` (columns ``rh_percent``,
        ``p_closed_form``, ``p_monte_carlo``, ``standard_error``).
    """
    ax = book_axes(ax)
    ax.plot(table["rh_percent"], table["p_closed_form"], label="eq (8) with eqs (12)–(13)")
    ax.errorbar(table["rh_percent"], table["p_monte_carlo"], yerr=n_se * table["standard_error"],
                fmt="o", markersize=4, capsize=3, label=f"Monte Carlo ± {n_se:g} SE")
    ax.set_xlabel("Relative humidity H [%]")
    ax.set_ylabel("P(squeal per axle pass) [-]")
    ax.set_xlim(-2, 102)
    ax.legend(loc="upper left")
    return ax


def _robust_location_scale(x):
    """Median and normal-consistent median absolute deviation of ``x``."""
    from scipy import stats

    return float(np.median(x)), float(stats.median_abs_deviation(x, scale="normal"))


def plot_histogram_with_normal(samples, ax=None, bins: int = 80,
                               quantile_range=(0.0005, 0.9995), unit_scale: float = 1e-3,
                               xlabel="System parameter X [kN s/m]",
                               ylabel="Probability density [1/(kN s/m)]",
                               moment_law: bool = True):
    """Histogram (as a density over all samples) of ``samples`` with two normal laws: the one of
    the same mean and standard deviation, and one placed by median and median absolute deviation.

    Samples are drawn times ``unit_scale`` (default: N s/m drawn in kN s/m), so the axes need no
    exponent. Only samples between the ``quantile_range`` quantiles are binned, so a few extreme
    values do not squash the picture; the legend says how many were left out.
    ``moment_law=False`` leaves out the law of the sample's mean and standard deviation, for a
    sample of a law whose moments do not exist (the sample's are then artefacts of the draw).
    """
    from scipy import stats

    ax = book_axes(ax)
    x = unit_scale * np.asarray(samples, dtype=float)
    lo, hi = np.quantile(x, quantile_range)
    inside = (x >= lo) & (x <= hi)
    # Density relative to all samples: each sample weighs 1 / (n * bin width).
    ax.hist(x[inside], bins=bins, range=(lo, hi), alpha=0.55,
            weights=np.full(inside.sum(), bins / (x.size * (hi - lo))), label="samples")
    grid = np.linspace(lo, hi, 400)
    if moment_law:
        ax.plot(grid, stats.norm.pdf(grid, x.mean(), x.std(ddof=1)), label="normal: mean, sd")
    centre, spread = _robust_location_scale(x)
    ax.plot(grid, stats.norm.pdf(grid, centre, spread), "--", label="normal: median, MAD")
    n_out = int(x.size - inside.sum())
    if n_out:
        ax.plot([], [], " ", label=f"{n_out} of {x.size} samples off the axis")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_ylim(0, 1.5 * ax.get_ylim()[1])  # headroom for the legend
    ax.xaxis.set_major_locator(plt.MaxNLocator(5))
    ax.legend(loc="upper left", fontsize=9)
    return ax


def plot_normal_qq(samples, ax=None, max_points: int = 4000, limit: float = 5.0):
    """Normal QQ plot of ``samples`` standardised by median and median absolute deviation.

    Robust standardisation keeps the bulk of a sample on the diagonal when it is normal, even if
    a few extreme values would dominate its standard deviation. Points are thinned to
    ``max_points`` evenly spaced order statistics; the vertical axis is cut at +- ``limit`` and
    the legend says how many sample points lie beyond.
    """
    from scipy import stats

    ax = book_axes(ax)
    x = np.sort(np.asarray(samples, dtype=float))
    centre, spread = _robust_location_scale(x)
    z = (x - centre) / spread
    n = z.size
    idx = np.unique(np.linspace(0, n - 1, min(max_points, n)).astype(int))
    theoretical = stats.norm.ppf((idx + 0.5) / n)
    ax.plot(theoretical, z[idx], ".", markersize=2.5, label="samples")
    ax.plot([-limit, limit], [-limit, limit], color="0.3", linewidth=1.0, label="normal")
    n_out = int(np.count_nonzero(np.abs(z) > limit))
    if n_out:
        ax.plot([], [], " ", label=f"{n_out} of {n} points off the axis")
    ax.set_xlim(-limit, limit)
    ax.set_ylim(-limit, limit)
    ax.set_xlabel("Normal quantile [-]")
    ax.set_ylabel("(sample − median) / MAD [-]")
    ax.legend(loc="upper left", fontsize=9)
    return ax
