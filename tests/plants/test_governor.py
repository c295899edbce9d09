"""Watt's governor: truth model (MuJoCo multibody) against the book's design model (1.38)."""

import numpy as np
import pytest

import dynmodels
from dynmodels import check, sim


@pytest.fixture(scope="module")
def governor():
    return dynmodels.load("governor")


def test_mujoco_matches_its_exact_equations_not_the_books(governor):
    """Derivatives: to 1e-9 against f_truth, but the book's f misses the weights' inertia."""
    r = check.derivatives(governor)
    assert r.passed and r.error < 1e-9, r.detail
    x, u = check.spec(governor).x0(), np.array([100.0])
    mj = sim.mujoco_rhs(governor, x, u)
    np.testing.assert_allclose(mj, governor.f_truth(0, x, u), rtol=1e-12, atol=1e-15)
    share = 2 * governor.params["m"] * governor.params["N"] ** 2 * np.sin(x[0]) ** 2 / governor.params["I"]
    assert abs(mj[2] - governor.f(0, x, u)[2]) > 0.1 * share * abs(mj[2])


def test_trajectory_against_the_exact_ode(governor):
    r = check.trajectory(governor)
    assert r.passed and r.error <= 1e-6, r.detail


def test_design_model_error_shrinks_with_the_weights_share(governor):
    (r,) = [c for c in check.spec(governor).extra_checks() if c.check == "design model"]
    assert r.passed, r.detail


def test_equilibrium_from_the_books_relations(governor):
    p = governor.params
    phi0, _, w0 = governor.equilibrium()
    assert p["kappa"] * np.cos(phi0) == pytest.approx(p["tau"], rel=1e-14)
    assert p["N"] ** 2 * w0**2 * np.cos(phi0) == pytest.approx(p["g"], rel=1e-14)
    (r,) = [c for c in check.spec(governor).extra_checks() if c.check == "equilibrium"]
    assert r.passed, r.detail


def test_default_regulates_and_hunting_hunts(governor):
    reg = [c for c in check.spec(governor).extra_checks() if c.check == "regulation"]
    hunt = [c for c in check.spec(dynmodels.load("governor", "hunting")).extra_checks() if c.check == "hunting"]
    assert reg and reg[0].passed and reg[0].error < 0, reg
    assert hunt and hunt[0].passed and hunt[0].error > 0, hunt


def test_a_load_step_lowers_the_speed_and_the_governor_recovers(governor):
    x_eq = governor.equilibrium()
    run = governor.simulate(x0=x_eq, t_final=60.0, u=[500.0])  # 500 N m more load
    # proportional action only: a new, slower equilibrium where kappa cos(phi) = tau + 500
    p = governor.params
    phi1 = np.arccos((p["tau"] + 500.0) / p["kappa"])
    assert run["phi"][-1] == pytest.approx(phi1, abs=1e-4)
    assert run["omega"][-1] < x_eq[2]
