"""Executable reproduction of "Probabilistic Prediction of Wheel Squeal under Field
Humidity Variation".

Modules are named after the ideas of the paper:

- :mod:`squeal.paper` -- the paper's published constants, with equation numbers and units;
- :mod:`squeal.models` -- friction against humidity (eq 14), the speed ratio kappa (eq 15) and
  the probability of squeal per axle pass of the complex model (eqs 8, 12, 13, 16), and the
  simplified model (eq 9);
- :mod:`squeal.probability` -- the squeal criterion and eq (8) with binomial counts, the complex
  model's moments from linear sensitivities (eqs 10-13), Monte Carlo checks of the closed
  forms, speed laws and the normality of X;
- :mod:`squeal.simple_complex` -- the simplified model against the complex one: what eq (16)
  approximates, the parameter sets it leaves undetermined, the fit of eq (9) to a curve;
- :mod:`squeal.contact` -- the lateral creep-force law f(xi) of eq (4) and its slope
  (Kalker, Vermeulen-Johnson saturation, Polach's falling friction);
- :mod:`squeal.dynamics` -- the wheel mode of eqs (1)-(5): system damping S, system parameter
  X (eq 7), eigenvalues, linear stability maps;
- :mod:`squeal.nonlinear` -- beyond the linearisation: the nonlinear modal simulation, growth
  rates from peaks, the simulated boundary, the limit cycle and the finite-kick check of the
  Hopf bifurcation at S = 0;
- :mod:`squeal.tables` -- the core under every reader: tables with every row located, the one
  strict/lenient check engine, repeated dates;
- :mod:`squeal.passes` -- reading and validating axle passes; time stamps, offsets and zones;
- :mod:`squeal.weather` -- every weather reader (daily, sub-daily, the Bureau of Meteorology's
  formats);
- :mod:`squeal.daytable` -- the per-day table the field fit uses, with the account of every row;
- :mod:`squeal.synthetic` -- the synthetic stand-in field campaign and its humidity climate (not
  field data);
- :mod:`squeal.fitting` -- binning daily squeal fractions by humidity, fitting alpha and beta of
  eq (16) by least squares of the bins or by maximum likelihood, their intervals, and R^2
  (Figure 7), as pure functions of a per-day table;
- :mod:`squeal.humiditybins` -- each day's squeal fraction and its humidity bins (Figure 7);
- :mod:`squeal.jackknife` -- the delete-one-block (or -month) jackknife of those fits'
  intervals, its blocks chosen from the day residuals' persistence;
- :mod:`squeal.intervals` -- the joint region of (alpha, beta);
- :mod:`squeal.coverage` -- the coverage study of the intervals on synthetic campaigns;
- :mod:`squeal.significance` -- the tests behind the paper's "correlated ... with 95 %
  confidence": correlation of bins and model, the test of beta = 0;
- :mod:`squeal.diagnostics` -- what the daily counts say about a fitted model: log-likelihood,
  AIC, Pearson dispersion, holdout score against a constant rate, calibration;
- :mod:`squeal.psychrometrics` -- dew point and the relative humidity at a surface of another
  temperature (Magnus form, Alduchov and Eskridge 1996), for rail-surface humidity;
- :mod:`squeal.network` -- the layout of a network of sites and the synthetic network;
- :mod:`squeal.engines` -- the per-(site, day) table of a network by pandas, DuckDB or Dask;
- :mod:`squeal.pooled` -- the pooled model (common beta, one alpha per site);
- :mod:`squeal.network_analysis` -- per-site fits and the pooled fit of a network;
- :mod:`squeal.results` -- the Summary object (text, HTML, DataFrame) every result returns;
- :mod:`squeal.site` -- a site analysis: read passes and weather once, fit every method
  (``squeal fit``); the speed-threshold check of a site (``squeal check-speed``);
- :mod:`squeal.recovery` -- the recovery study on synthetic campaigns (bias, coverage, R^2);
- :mod:`squeal.standin` -- the book's synthetic stand-in, generated once under data/generated;
- :mod:`squeal.paths` -- where the project's files live;
- :mod:`squeal.plotting` -- the one figure style all chapters use, one submodule per family of
  figures;
- :mod:`squeal.cli` -- the ``squeal`` command, one module per subcommand.
"""

__version__ = "0.1.0"
