"""Fitting eq (16) to daily counts, and what the counts say about the fit.

- :mod:`.probit` -- the binomial probit likelihood (Fisher scoring);
- :mod:`.humiditybins` -- each day's squeal fraction and its humidity bins (Figure 7);
- :mod:`.jackknife` -- delete-one-block (or -month) jackknife intervals, with ``CONFIDENCE``;
- :mod:`.intervals` -- the joint region of (alpha, beta);
- :mod:`.fitting` -- alpha and beta of eq (16) by least squares of the bins or maximum likelihood;
- :mod:`.diagnostics` -- log-likelihood, AIC, dispersion, holdout scores, calibration;
- :mod:`.overdispersion`, :mod:`.rivals`, :mod:`.significance` -- rival models and tests;
- :mod:`.pooled` -- the pooled model of a network (common beta, one alpha per site);
- :mod:`.speedthreshold` -- the speed threshold V*(H) seen in per-pass speeds.

May import: the core modules, :mod:`squeal.cache` and :mod:`squeal.io`. Not :mod:`squeal.physics`.
"""
