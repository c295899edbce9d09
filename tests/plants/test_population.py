"""The population models of Section 1.7.5 (scipy plants): closed forms, positivity, invariants and
equilibria, and their errors."""

import math

import numpy as np
import pytest

import dynmodels
from dynmodels import InputError, ParameterError, check

POPULATIONS = ("exponential", "logistic", "competing_species", "lotka_volterra")
PLANTS = POPULATIONS + ("two_tank",)


def test_logistic_halibut_example():
    """Boyce & DiPrima's halibut: from K/4, the biomass after 2 years is 0.5797 K."""
    p = dynmodels.load("logistic")
    K = p.params["K"]
    for run in (p.reference(x0=[K / 4], t_final=2.0), p.simulate(x0=[K / 4], t_final=2.0)):
        assert run["x"][-1] / K == pytest.approx(0.5797, abs=5e-5)


def test_exponential_is_the_closed_form():
    p = dynmodels.load("exponential", r=-0.3)  # a decay is allowed
    run = p.simulate(x0=[2.0], t_final=5.0)
    np.testing.assert_allclose(run["x"], 2.0 * np.exp(-0.3 * run.t), rtol=1e-12, atol=0)


@pytest.mark.parametrize("plant", POPULATIONS)
def test_simulate_starts_at_x0_exactly(plant):
    """exp(log x0) may miss x0 by an ulp: the identity phi(t0; t0, x0) = x0 is kept exactly."""
    p = dynmodels.load(plant)
    x0 = np.full(len(p.states), 0.7) + 0.1 * np.arange(len(p.states))
    np.testing.assert_array_equal(p.simulate(x0=x0, t_final=0.1).x[0], x0)


def test_predator_prey_crash_stays_positive():
    p = dynmodels.load("lotka_volterra")
    x0 = p.crash_x0()
    run = p.simulate(x0=x0, t_final=40.0)
    assert (run.x > 0).all()
    assert run["x1"].min() < 1e-9 and run["x2"].min() < 1e-7  # the crash comes very close to 0
    # and it is the right crash: the prey's least value is the orbit's minimum from V
    assert run["x1"].min() == pytest.approx(p.prey_minimum(x0), rel=1e-4)
    V, V_star = p.invariant(run.x), p.invariant(p.equilibrium())
    assert np.abs(V - V[0]).max() / (V[0] - V_star) <= check.spec(p).invariant_tol


def test_lotka_volterra_invariant_is_conserved():
    p = dynmodels.load("lotka_volterra")
    run = p.simulate(t_final=40.0)
    V = p.invariant(run.x)
    scale = V[0] - p.invariant(p.equilibrium())
    assert np.abs(V - V[0]).max() / scale <= check.spec(p).invariant_tol
    # V really is an invariant of the book's f: its gradient is orthogonal to f everywhere
    e, r2, d, r1 = (p.params[k] for k in ("e", "r2", "d", "r1"))
    for x in np.random.default_rng(1).uniform(0.1, 10.0, (20, 2)):
        grad = np.array([e - r2 / x[0], d - r1 / x[1]])
        f = p.f(0.0, x, np.zeros(0))
        assert abs(grad @ f) <= 1e-12 * np.abs(grad).max() * np.abs(f).max()


@pytest.mark.parametrize("plant, x0, alive", [
    ("lotka_volterra", [0.0, 2.0], 1),      # no prey: the predators die out, e^{-r2 t}
    ("lotka_volterra", [3.0, 0.0], 0),      # no predators: the prey grows, e^{r1 t}
    ("competing_species", [0.3, 0.0], 0),   # species 1 alone: logistic
    ("competing_species", [0.0, 0.0], None),
    ("logistic", [0.0], None),
    ("exponential", [0.0], None),
])
def test_a_zero_species_stays_zero(plant, x0, alive):
    p = dynmodels.load(plant)
    for run in (p.simulate(x0=x0, t_final=10.0), p.reference(x0=x0, t_final=10.0)):
        dead = [i for i, v in enumerate(x0) if v == 0.0]
        assert np.all(run.x[:, dead] == 0.0), f"{plant} {run.source}"
        assert np.all(run.x[:, [i for i in range(len(x0)) if i not in dead]] > 0)
    run = p.simulate(x0=x0, t_final=10.0)
    if plant == "lotka_volterra" and alive == 1:
        np.testing.assert_allclose(run["x2"], 2.0 * np.exp(-p.params["r2"] * run.t), rtol=1e-8)
    if plant == "lotka_volterra" and alive == 0:
        np.testing.assert_allclose(run["x1"], 3.0 * np.exp(p.params["r1"] * run.t), rtol=1e-8)
    if plant == "competing_species" and alive == 0:
        logistic = dynmodels.load("logistic", r=p.params["r1"], K=p.params["r1"] / p.params["c1"])
        np.testing.assert_allclose(run["x1"], logistic.reference(x0=[0.3], t_final=10.0)["x"], rtol=1e-8)


def test_logistic_tends_to_k_from_both_sides():
    p = dynmodels.load("logistic")
    K, r = p.params["K"], p.params["r"]
    for x0 in (1.0, K / 4, 3 * K):
        x = p.simulate(x0=[x0], t_final=60.0)["x"]
        assert abs(x[-1] - K) <= 1e-8 * K
        assert np.all(np.diff(x) * np.sign(K - x0) >= -1e-9 * K)  # monotone, to the solver's noise at K
        assert np.all((x - K) * np.sign(x0 - K) >= -1e-9 * K)  # never crosses K
    assert np.allclose(p.linearize([K])[0], [[-r]])  # K attracts at the rate r


def test_competing_species_reach_the_coexistence_equilibrium():
    p = dynmodels.load("competing_species")
    q = p.params
    xs = np.linalg.solve([[q["c1"], q["a1"]], [q["a2"], q["c2"]]], [q["r1"], q["r2"]])
    np.testing.assert_allclose(xs, [0.5, 0.5], rtol=1e-15)
    np.testing.assert_allclose(p.coexistence(), xs, rtol=1e-15)
    np.testing.assert_allclose(p.f(0.0, xs, []), 0.0, atol=1e-15)
    assert np.all(np.linalg.eigvals(p.linearize(xs)[0]).real < 0)  # a stable node
    for x0 in ([0.1, 0.9], [1.5, 0.01], [0.01, 1.5]):
        run = p.simulate(x0=x0, t_final=300.0)
        np.testing.assert_allclose(run.x[-1], xs, rtol=0, atol=1e-9)
    # Boyce & DiPrima's other example (strong competition, c1 c2 < a1 a2): no coexistence
    strong = dynmodels.load("competing_species", r2=0.5, c2=0.25, a2=0.75)
    assert strong.coexistence() is None
    assert "coexistence" not in {r.check for r in check.cross_check(strong)}  # no point, so no such check


@pytest.mark.parametrize("plant", POPULATIONS)
def test_negative_population_is_refused(plant):
    p = dynmodels.load(plant)
    x0 = p.x0.copy()
    x0[-1] = -1.0
    state = p.states[-1]
    for run in (p.simulate, p.reference):
        with pytest.raises(InputError, match=rf"x0 must be >= 0 .*{state} = -1.0"):
            run(x0=x0, t_final=1.0)
    with pytest.raises(InputError, match=rf"x0 must be finite; {p.states[0]} = nan"):
        p.simulate(x0=[math.nan] * len(p.states), t_final=1.0)
    with pytest.raises(InputError, match="integrator applies to MuJoCo plants only"):
        p.simulate(t_final=1.0, integrator="rk4")


def test_rates_that_may_be_negative_or_zero():
    assert dynmodels.load("exponential", r=-1.0).params["r"] == -1.0
    assert dynmodels.load("competing_species", a1=0.0, a2=0.0).coexistence() is not None  # (1.84)
    with pytest.raises(ParameterError, match=r"'a1'.*>= 0"):
        dynmodels.load("competing_species", a1=-0.1)
