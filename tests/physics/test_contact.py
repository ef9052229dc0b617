"""The creep-force law of squeal.physics.contact: shape, limits, and its analytic slope."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from squeal.physics import contact

creeps = st.floats(-0.06, 0.06, allow_nan=False)
mus = st.floats(0.1, 0.8)
loads = st.floats(40e3, 160e3)
speeds = st.floats(1.0, 30.0)


@settings(max_examples=300, deadline=None)
@given(xi=creeps, mu=mus, load=loads, speed=speeds)
def test_slope_matches_central_finite_difference(xi, mu, load, speed):
    h = 1e-9
    f_plus = contact.creep_force_ratio(xi + h, mu, load, speed)
    f_minus = contact.creep_force_ratio(xi - h, mu, load, speed)
    finite_difference = (f_plus - f_minus) / (2 * h)
    slope = contact.creep_force_ratio_slope(xi, mu, load, speed)
    # f' is continuous; f'' jumps only at xi = 0, so there the central difference is
    # accurate to O(h f'') ~ 1e-4 and elsewhere to O(h^2). The slope scale is C/(mu N) ~ 300.
    assert slope == pytest.approx(finite_difference, rel=1e-5, abs=1e-4)


def test_slope_matches_finite_difference_on_a_dense_grid_through_saturation():
    xi = np.linspace(1e-4, 0.05, 2001)
    h = 1e-8
    fd = (contact.creep_force_ratio(xi + h, 0.49, 100e3, 10.0)
          - contact.creep_force_ratio(xi - h, 0.49, 100e3, 10.0)) / (2 * h)
    np.testing.assert_allclose(contact.creep_force_ratio_slope(xi, 0.49, 100e3, 10.0), fd,
                               rtol=1e-5, atol=1e-4)


@given(xi=creeps, mu=mus, load=loads, speed=speeds)
def test_law_is_odd_and_bounded_by_friction(xi, mu, load, speed):
    f = contact.creep_force_ratio(xi, mu, load, speed)
    assert contact.creep_force_ratio(-xi, mu, load, speed) == pytest.approx(-f, abs=1e-15)
    assert abs(f) <= 1.0
    assert contact.creep_force_ratio_slope(-xi, mu, load, speed) == pytest.approx(
        contact.creep_force_ratio_slope(xi, mu, load, speed))


def test_initial_slope_is_kalkers_linear_coefficient():
    load, mu = 100e3, 0.5
    c = contact.lateral_creep_coefficient_n(load)
    assert float(contact.creep_force_ratio_slope(0.0, mu, load, 10.0)) == pytest.approx(
        c / (mu * load))
    # so for tiny creepage Q_y = C xi (Kalker's linear theory)
    xi = 1e-7
    assert float(contact.lateral_creep_force_n(xi, mu, load, 10.0)) == pytest.approx(
        c * xi, rel=1e-5)


def test_three_regions_rising_saturating_falling():
    load, mu, speed = 100e3, 0.49, 10.33
    sat = float(contact.saturation_creepage(mu, load))
    xi = np.linspace(1e-5, 4 * sat, 4000)
    slope = contact.creep_force_ratio_slope(xi, mu, load, speed)
    assert np.all(slope[xi < 0.5 * sat] > 0)          # a) rises
    assert np.all(slope[xi >= sat] < 0)               # c) falls in full sliding
    peak = xi[np.argmax(contact.creep_force_ratio(xi, mu, load, speed))]
    assert 0.5 * sat < peak <= sat                   # b) maximum just before full sliding
    # in full sliding the slope is V times the slope of Polach's friction ratio
    beyond = xi[xi > sat]
    np.testing.assert_allclose(
        contact.creep_force_ratio_slope(beyond, mu, load, speed),
        speed * contact.polach_friction_ratio_slope(speed * beyond))


def test_vermeulen_johnson_cubic_written_out():
    u = np.linspace(0.0, 3.0, 31)
    np.testing.assert_allclose(contact.saturation_ratio(u), u - u**2 / 3 + u**3 / 27)
    assert float(contact.saturation_ratio_slope(3.0)) == 0.0
    assert float(contact.saturation_ratio(10.0)) == 1.0


def test_polach_friction_limits():
    assert float(contact.polach_friction_ratio(0.0)) == 1.0
    assert float(contact.polach_friction_ratio(1e4)) == pytest.approx(contact.POLACH_A)
    w = np.linspace(0, 5, 50)
    assert np.all(np.diff(contact.polach_friction_ratio(w)) < 0)


def test_hertz_radius_scales_with_cube_root_of_load():
    a1, a8 = contact.hertz_contact_radius_m([1e4, 8e4])
    assert a8 / a1 == pytest.approx(2.0)
    # a few millimetres for a freight wheel load (sanity of units)
    assert 3e-3 < float(contact.hertz_contact_radius_m(100e3)) < 10e-3


def test_functions_broadcast():
    xi = np.linspace(0, 0.03, 7)[None, :]
    mu = np.array([0.3, 0.5, 0.7])[:, None]
    assert contact.creep_force_ratio(xi, mu, 100e3, 10.0).shape == (3, 7)
    assert contact.creep_force_ratio_slope(xi, mu, 100e3, 10.0).shape == (3, 7)
    coefficient = contact.lateral_creep_coefficient_n(100e3)
    explicit = contact.creep_force_ratio(0.01, 0.5, 100e3, 10.0,
                                         law=contact.CreepLaw(creep_coefficient_n=coefficient))
    default = contact.creep_force_ratio(0.01, 0.5, 100e3, 10.0)
    assert float(explicit) == pytest.approx(float(default))


@settings(max_examples=200, deadline=None)
@given(xi=creeps, mu=mus, load=loads, speed=speeds,
       coefficient=st.one_of(st.none(), st.floats(5e6, 2e7)))
def test_force_function_is_bit_for_bit_the_creep_force(xi, mu, load, speed, coefficient):
    """contact.lateral_creep_force_function (constants computed once) gives exactly
    lateral_creep_force_n, for a scalar creepage and for arrays of runs side by side."""
    law = contact.CreepLaw(creep_coefficient_n=coefficient)
    force = contact.lateral_creep_force_function(mu, load, speed, law=law)
    expected = contact.lateral_creep_force_n(xi, mu, load, speed, law=law)
    assert force(np.float64(xi)) == expected
    axis = np.array([-2 * xi, -xi, 0.0, xi, 3 * xi, 0.05])
    mus_ = mu * np.linspace(0.8, 1.2, 6)
    stacked = contact.lateral_creep_force_function(mus_, load, speed, law=law)
    np.testing.assert_array_equal(stacked(axis), contact.lateral_creep_force_n(
        axis, mus_, load, speed, law=law))


def test_the_creep_law_is_one_value():
    """Its defaults are the module's published sets, G follows E and nu, and a changed law
    changes the force the way its parameter says."""
    law = contact.CreepLaw()
    assert (law.polach_a, law.polach_b_s_per_m, law.kalker_c22) == (
        contact.POLACH_A, contact.POLACH_B_S_PER_M, contact.KALKER_C22_CIRCULAR)
    assert law.shear_modulus_pa == contact.SHEAR_MODULUS_PA
    assert law.replace(poisson_ratio=0.3).shear_modulus_pa < law.shear_modulus_pa
    sliding = 0.05  # far beyond saturation: f -> A
    lower = contact.creep_force_ratio(sliding, 0.5, 100e3, 10.0, law=law.replace(polach_a=0.2))
    assert float(lower) < float(contact.creep_force_ratio(sliding, 0.5, 100e3, 10.0))
    stiffer = law.replace(kalker_c22=2 * law.kalker_c22)
    assert float(contact.lateral_creep_coefficient_n(100e3, stiffer)) == pytest.approx(
        2 * float(contact.lateral_creep_coefficient_n(100e3)))
    with pytest.raises(TypeError):
        contact.CreepLaw(0.4)  # keyword-only


def test_no_signature_repeats_the_creep_law():
    """The creep law's parameters travel as one CreepLaw: no function or record of the library
    takes them one by one (the private inner step ``_polach`` aside), and every public function
    of contact that evaluates the law takes ``law``."""
    import ast
    import dataclasses
    import inspect
    from pathlib import Path

    import squeal

    names = {f.name for f in dataclasses.fields(contact.CreepLaw)} | {
        "c22", "shear_modulus_pa", "hertz_kwargs", "contact_kwargs"}
    spread = []
    for path in sorted(Path(squeal.__file__).parent.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                a = node.args
                taken = {x.arg for x in a.posonlyargs + a.args + a.kwonlyargs}
                taken |= {x.arg for x in (a.vararg, a.kwarg) if x is not None}
                where = node.name
            elif isinstance(node, ast.ClassDef) and node.name != "CreepLaw":
                taken = {s.target.id for s in node.body
                         if isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name)}
                where = node.name
            else:
                continue
            if (taken & names) and where != "_polach":
                spread.append(f"{path.name}:{node.lineno} {where} {sorted(taken & names)}")
    assert not spread, f"take law: CreepLaw instead: {spread}"
    public = [f for name, f in vars(contact).items() if inspect.isfunction(f)
              and not name.startswith("_") and f.__module__ == contact.__name__]
    assert len(public) >= 10
    evaluates = {"hertz_contact_radius_m", "lateral_creep_coefficient_n", "saturation_creepage",
                 "polach_friction_ratio", "polach_friction_ratio_slope", "creep_force_ratio",
                 "creep_force_ratio_slope", "lateral_creep_force_n",
                 "lateral_creep_force_function"}
    for f in public:
        takes_law = "law" in inspect.signature(f).parameters
        assert takes_law == (f.__name__ in evaluates), f.__name__
        if takes_law:
            assert isinstance(inspect.signature(f).parameters["law"].default, contact.CreepLaw)
