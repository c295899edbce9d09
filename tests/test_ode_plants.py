"""The plants that are not rigid bodies (OdePlant, the scipy co-simulation route): the population models
of Section 1.7.5 and the two tanks of Exercise 1.4 registered with their public names, their cross-check,
their closed forms solving f, and their parameter ranges."""

import math

import numpy as np
import pytest
from conftest import cross_check

import dynmodels
from dynmodels import ParameterError

POPULATIONS = ("exponential", "logistic", "competing_species", "lotka_volterra")
PLANTS = POPULATIONS + ("two_tank",)


def test_the_plants_are_registered_scipy_plants_with_the_public_names():
    expected = {"exponential": ("r",), "logistic": ("r", "K"),
                "competing_species": ("r1", "r2", "c1", "c2", "a1", "a2"),
                "lotka_volterra": ("r1", "r2", "d", "e"), "two_tank": ("D1", "D2", "R1", "R2")}
    for name, params in expected.items():
        p = dynmodels.load(name)
        assert name in dynmodels.names() and not isinstance(p, dynmodels.MujocoPlant)
        assert tuple(p.params) == params
        assert p.inputs == (("q_i",) if name == "two_tank" else ())
    assert dict(dynmodels.load("two_tank").params) == {"D1": 2.0, "D2": 3.0, "R1": 10.0, "R2": 20.0}


@pytest.mark.parametrize("plant", PLANTS)
def test_cross_check_passes(plant):
    results = cross_check(plant)
    assert "trajectory" in results and len(results) >= 2, f"{plant}: {sorted(results)}"
    for r in results.values():
        assert r.passed, f"{plant} {r.check}: {r.error:.3e} (tol {r.tolerance:g}) {r.detail}"
    assert results["trajectory"].tolerance <= 1e-6


@pytest.mark.parametrize("plant, points", [
    ("exponential", [([0.5], []), ([3.0], []), ([30.0], [])]),
    ("logistic", [([1.0], []), ([20.125], []), ([80.5], []), ([150.0], [])]),
    ("two_tank", [([0.0, 0.0], [0.1]), ([3.0, 2.0], [0.1]), ([1.0, 4.0], [0.0]), ([2.0, 0.5], [0.3])]),
])
def test_closed_form_is_a_solution_of_f(plant, points):
    """d/dh exact_step(x, u, h) at h = 0, by central differences, is the book's f(x, u)."""
    p = dynmodels.load(plant)
    h = 1e-2 if plant == "two_tank" else 1e-4  # well inside the fastest time constant (21 s, 1.4 yr)
    for x, u in points:
        x, u = np.array(x), np.array(u)
        slope = (p.exact_step(x, u, h) - p.exact_step(x, u, -h)) / (2 * h)
        f = p.f(0.0, x, u)
        atol = max(1e-7 * np.abs(f).max(), 1e-12)  # relative to the point's largest rate (0 at rest)
        np.testing.assert_allclose(slope, f, rtol=1e-7, atol=atol, err_msg=f"{plant} at x={x}, u={u}")
        np.testing.assert_array_equal(p.exact_step(x, u, 0.0), x)


@pytest.mark.parametrize("plant, param", [("logistic", "K"), ("logistic", "r"), ("two_tank", "D1"),
                                          ("two_tank", "D2"), ("two_tank", "R1"), ("two_tank", "R2"),
                                          ("lotka_volterra", "d"), ("lotka_volterra", "e"),
                                          ("competing_species", "c1")])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan])
def test_non_positive_parameters_are_refused(plant, param, value):
    with pytest.raises(ParameterError, match=rf"parameter '{param}'.*must be a finite number > 0"):
        dynmodels.load(plant, **{param: value})
