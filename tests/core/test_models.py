"""The published model: eq (14), eq (15), eqs (8)/(16)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from scipy.special import erf

from squeal import models
from squeal.paper import PAPER_PARAMETERS, paper_value


def test_friction_line_matches_eq14():
    assert models.friction_from_humidity(0.0) == 0.6
    assert math.isclose(models.friction_from_humidity(100.0), 0.38)
    np.testing.assert_allclose(models.friction_from_humidity([0, 50, 100]), [0.6, 0.49, 0.38])


def test_kappa_matches_eq15():
    kappa = models.speed_ratio_kappa(37.2, 14.3)
    assert round(float(kappa), 2) == paper_value("kappa")
    assert math.isclose(kappa, 1.8394665916, rel_tol=1e-9)


def test_published_models_values_of_p():
    p = models.squeal_probability_vs_humidity([0.0, 100.0])
    np.testing.assert_allclose(p, [0.0264, 0.0590], atol=5e-5)


@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(0, 1), st.floats(0, 4))
def test_ndtr_form_equals_erf_form(alpha, beta, mu, kappa):
    p = models.squeal_probability_complex(mu, alpha, beta, kappa)
    expected = 0.5 * (1.0 + erf(alpha + beta * mu - kappa))
    assert math.isclose(p, expected, rel_tol=1e-9, abs_tol=1e-15)
    assert 0.0 <= p <= 1.0


def test_far_lower_tail_keeps_relative_accuracy():
    # 1/2(1 + erf(-20)) is 0.0 in floating point; the true value 1/2 erfc(20) ~ 2.7e-176.
    p = models.squeal_probability_complex(0.0, alpha=-20.0, beta=0.0, kappa=0.0)
    assert p > 0.0
    assert math.isclose(p, 0.5 * math.erfc(20.0), rel_tol=1e-12)


@given(st.floats(0, 100), st.floats(0, 100))
def test_probability_rises_with_humidity_for_negative_beta(h1, h2):
    lo, hi = sorted((h1, h2))
    p_lo, p_hi = models.squeal_probability_vs_humidity([lo, hi])
    assert p_lo <= p_hi


def test_kappa_rejects_non_positive_sd():
    for sd in (0.0, -1.0):
        try:
            models.speed_ratio_kappa(37.2, sd)
        except ValueError:
            continue
        raise AssertionError("sd <= 0 accepted")


def test_every_published_value_has_source_and_unit():
    for name, entry in PAPER_PARAMETERS.items():
        assert entry.source and entry.unit and entry.meaning, name
