"""What a refit of alpha and beta leaves of a structurally damped member of the eq (16) family."""

from __future__ import annotations

import numpy as np

from squeal.physics import simple_complex

HUMIDITIES = np.array([38.5, 46.2, 55.6, 64.9, 75.0, 84.6, 91.2])  # a campaign's bin means


def test_the_published_form_leaves_nothing():
    assert np.max(np.abs(simple_complex.curvature_after_refit(0.0, HUMIDITIES))) < 1e-10


def test_what_is_left_grows_with_the_structural_damping():
    left = [np.max(np.abs(simple_complex.curvature_after_refit(g, HUMIDITIES)))
            for g in (0.25, 0.5, 1.0)]
    assert 0 < left[0] < left[1] < left[2]
    # nearly proportional to gamma: the curvature is small against the line
    assert abs(left[2] / left[1] - 2.0) < 0.2


def test_a_narrower_humidity_range_absorbs_more():
    wide = simple_complex.curvature_after_refit(1.0, np.linspace(0.0, 100.0, 7))
    narrow = simple_complex.curvature_after_refit(1.0, np.linspace(50.0, 70.0, 7))
    assert np.max(np.abs(narrow)) < np.max(np.abs(wide)) / 5
