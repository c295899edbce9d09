"""scipy runs never hang and never return inf: the guards of dynmodels.reference (state limit, stiffness
up front, evaluation budget) on the issue's cases, the two tanks' levels >= 0, and that the guards only
observe (a normal run is bit for bit what it was without them).

The time bounds are generous limits against hangs (each case raised in about 0.1 to 0.8 s on the
project's loaded 2-core machine), not benchmarks."""

import math
import re
import time

import numpy as np
import pytest

import dynmodels
from dynmodels import InputError, SimulationError, reference
from dynmodels.plants.two_tank import LEVEL_NOISE


def _raises_fast(run, pattern, seconds):
    t = time.perf_counter()
    with pytest.raises(SimulationError, match=pattern) as info:
        run()
    elapsed = time.perf_counter() - t
    assert elapsed < seconds, f"took {elapsed:.2f} s: {info.value}"
    assert np.isfinite(info.value.time)
    return info.value


@pytest.mark.parametrize("run, pattern", [
    (lambda: dynmodels.load("first_order", a=100).simulate(),
     r"first_order: x = 1\.\d+e\+150 is beyond the state limit 1e\+150 at t = 3\.45\d* s \(LSODA"),
    (lambda: dynmodels.load("lotka_volterra").simulate(x0=[1e200, 1e200]),
     r"lotka_volterra: x1 = 1e\+200 is beyond the state limit 1e\+150 at t = 0 s \(x0, before integrating"),
    (lambda: dynmodels.load("logistic").simulate(x0=[1e308]),
     r"logistic: x = 1e\+308 is beyond the state limit 1e\+150 at t = 0 s"),
    (lambda: dynmodels.load("competing_species").simulate(x0=[1e300, 0.5]),
     r"competing_species: x1 = 1e\+300 is beyond the state limit 1e\+150 at t = 0 s"),
    (lambda: dynmodels.load("two_tank").simulate(u=[1e300]),
     r"two_tank: the solver \(LSODA\) evaluated f 2000 times in a row without getting past t = 0 s"
     r".*h1 = 0, h2 = 0 the fastest rate there is h1's, 3\.18e\+299"),
], ids=["first_order a=100", "lotka_volterra 1e200", "logistic 1e308", "competing_species 1e300",
        "two_tank q_i=1e300"])
def test_the_issue_cases_raise_within_2_s(run, pattern):
    _raises_fast(run, pattern, 2.0)


def test_exponential_growth_never_returns_inf():
    """r = 200 over 5 yr would be e^1000: an error, or finite numbers equal to the closed form."""
    p = dynmodels.load("exponential", r=200)
    for run in (p.simulate, p.reference):
        try:
            traj = run()
        except SimulationError as err:
            assert re.search(r"exponential: .*x (= |to )(inf|\S+e\+\d+) .*(is not finite|beyond the state limit)",
                             str(err)), str(err)
        else:  # pragma: no cover (today both raise)
            assert np.isfinite(traj.x).all()
            np.testing.assert_allclose(traj["x"], np.exp(200 * traj.t), rtol=1e-9)


def test_closed_forms_and_dop853_stop_at_the_state_limit():
    p = dynmodels.load("first_order", a=100)
    err = _raises_fast(p.reference, r"first_order: the closed form takes x to 1\.8\d*e\+150 at t = 3\.46 s, "
                       r"beyond the state limit 1e\+150 .* from x = 6\.7\d*e\+149 at t = 3\.45 s", 2.0)
    assert err.time == pytest.approx(3.45) and err.state[0] < 1e150
    _raises_fast(lambda: p.reference(x0=[1e140], model="truth"),  # DOP853 (e^23 to the limit: quick)
                 r"first_order: x = 1\.\d+e\+150 is beyond the state limit 1e\+150 at t = 0\.23\d* s "
                 r"\(DOP853", 2.0)


def test_a_stiff_reference_is_refused_up_front():
    """`dynmodels simulate pendulum --t-final 1 --param g=1e12 --reference`: the fastest mode at x0,
    |lambda| = sqrt(g cos(theta0) / l) = 5.2e5 1/s, needs 5.2e5 / 6.8 = 7.6e4 DOP853 steps over 1 s. (The
    issue's own case, the mass-spring-damper at K = 1e12, is linear: its reference is now the exact
    zero-order hold, which no stiffness slows down; see the last test here.)"""
    run = lambda: dynmodels.load("pendulum", g=1e12).reference(t_final=1)  # noqa: E731
    err = _raises_fast(run, r"pendulum: too stiff for DOP853 .*\|lambda\| = 5\.198e\+05, mostly in theta_dot"
                       r".* needs at least 7\.64e\+04 steps \(9\.17e\+05 evaluations of f\), more than the "
                       r"budget of 200000", 10.0)
    assert err.time == 0.0


def test_the_stiff_reference_from_the_command_line(tmp_path, capsys):
    from dynmodels import cli

    out = tmp_path / "a.csv"
    t = time.perf_counter()
    status = cli.main(["simulate", "pendulum", "--t-final", "1", "--param", "g=1e12", "--reference",
                       "--out", str(out)])
    assert time.perf_counter() - t < 10.0
    assert status != 0 and not out.exists()
    assert "too stiff for DOP853" in capsys.readouterr().err


def test_a_stiff_linear_plant_has_its_exact_reference():
    """The mass-spring-damper at K = 1e12 (omega = 1e6 rad/s): the zero-order hold is exact however stiff,
    so its reference is the damped oscillation from rest that DOP853 could not afford."""
    p = dynmodels.load("mass_spring_damper", K=1e12)
    ref = p.reference(t_final=1e-4, dt=1e-7)  # 16 periods, 1000 steps
    x0 = ref.x[0, 0]
    assert ref.x[0, 1] == 0
    omega = np.sqrt(p.params["K"] / p.params["M"])
    zeta = p.params["B"] / (2 * np.sqrt(p.params["K"] * p.params["M"]))
    wd = omega * np.sqrt(1 - zeta**2)
    exact = x0 * np.exp(-zeta * omega * ref.t) * (np.cos(wd * ref.t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * ref.t))
    assert np.max(np.abs(ref["x"] - exact)) < 1e-12 * abs(x0)  # measured 2.1e-14: expm's rounding over 1000 products


def test_the_evaluation_budget_is_a_deterministic_backstop(monkeypatch):
    p = dynmodels.load("lotka_volterra")
    monkeypatch.setattr(reference, "MAX_EVALUATIONS", 300)
    with pytest.raises(SimulationError, match=r"lotka_volterra: the solver \(LSODA\) needed more than 300 "
                       r"evaluations of f .* for t = 0 \.\. 20 s and got to t = .*x1 = .*x2 = .*the fastest "
                       r"rate there is"):
        p.simulate()
    with pytest.raises(SimulationError, match=r"the solver \(DOP853\) needed more than 300 evaluations"):
        p.reference()


def test_the_budgets_are_far_above_normal_runs():
    """The normal runs' counts (measured over the cross-checks: 4295 evaluations in one call, 118 in a
    row without progress) leave the budgets 47 and 17 times the room; DOP853's stability radius is the
    largest |z| on the boundary of its region, so |lambda| T / 6.8 is a lower bound on its steps."""
    assert reference.MAX_EVALUATIONS >= 40 * 4295 and reference.STALL_EVALUATIONS >= 10 * 157
    from scipy.integrate._ivp.rk import DOP853

    s = DOP853.n_stages
    A, b = DOP853.A[:s, :s], DOP853.B
    radius, per_step = reference.EXPLICIT_METHODS["DOP853"]
    assert per_step == s
    for angle in np.linspace(math.pi / 2, math.pi, 19):  # |R(z)| > 1 just outside the radius, every way
        z = radius * np.exp(1j * angle)
        R = 1 + z * b @ np.linalg.solve(np.eye(s) - z * A, np.ones(s))
        assert abs(R) > 1


def test_the_guards_only_observe(monkeypatch):
    """Bit for bit the same numbers with the guards replaced by the bare right-hand side."""
    runs = [lambda: dynmodels.load("lotka_volterra").simulate(x0=[3.0, 40.0]),
            lambda: dynmodels.load("competing_species").reference(),
            lambda: dynmodels.load("two_tank").simulate(u=lambda t, x: [0.1 + 0.01 * np.sin(t)], t_final=30.0),
            lambda: dynmodels.load("mass_spring_damper").reference(t_final=1.0, u=[2.0])]
    guarded = [run().x for run in runs]

    class Bare(reference.Guard):
        def __call__(self, t, y, u):  # the stack's right-hand side, nothing observed
            return self.flat(np.asarray(self.rhs(t, self.columns(y), u), float))

    monkeypatch.setattr(reference, "Guard", Bare)
    monkeypatch.setattr(reference, "check_stiffness", lambda *a: None)
    for x, run in zip(guarded, runs):
        np.testing.assert_array_equal(x, run().x)


# --- the two tanks: no negative level, ever -------------------------------------------------------

def test_two_tank_refuses_negative_levels():
    p = dynmodels.load("two_tank")
    for run in (p.simulate, p.reference):
        with pytest.raises(InputError, match=r"x0 must be >= 0 \(water levels in m\) .*h2 = -0\.5"):
            run(x0=[1.0, -0.5], t_final=10.0)


def test_two_tank_draining_returns_no_negative_level():
    """LSODA's noise near an empty tank (-1e-13 m, within its atol 1e-12) is returned as 0; the closed
    form is positive by itself (a positive system)."""
    p = dynmodels.load("two_tank")
    sim = p.simulate(x0=[1.0, 0.5], t_final=30000.0, dt=10.0)
    ref = p.reference(x0=[1.0, 0.5], t_final=30000.0, dt=10.0)
    assert (sim.x >= 0).all() and (ref.x > 0).all()
    np.testing.assert_allclose(sim.x, ref.x, rtol=0, atol=1e-9)  # LSODA at rtol 1e-10: 7e-11


@pytest.mark.parametrize("x0, q_i, level, when", [([1.0, 0.5], -0.01, "h1", 260.0), ([0.0, 0.0], -0.1, "h1", 1.0)])
def test_two_tank_a_pump_draining_an_empty_tank_raises(x0, q_i, level, when):
    """A negative q_i (the pump reversed) is allowed while tank 1 holds water; taking a level below 0 is not."""
    p = dynmodels.load("two_tank")
    for run in (p.simulate, p.reference):
        with pytest.raises(SimulationError, match=rf"two_tank: {level} = -\S+ m < 0 at t = {when:g} s: tank 1 "
                           rf"ran dry .*q_i = {q_i:g} m\^3/s\); a tank cannot hold negative water") as info:
            run(x0=x0, u=[q_i], t_final=600.0)
        assert info.value.time == when - 1.0 and (info.value.state >= 0).all()
    ok = p.simulate(x0=[1.0, 0.5], u=[-0.001], t_final=100.0)  # pumped out while there is water: fine
    assert (ok.x > 0).all() and ok["h1"][-1] < 1.0


def test_two_tank_noise_floor_is_far_below_a_real_level():
    assert LEVEL_NOISE == 1e-9
    p = dynmodels.load("two_tank")
    x = np.array([[0.0, 0.0], [-5e-13, 1e-3], [2e-3, -1e-10]])
    cleaned = p.check_run(np.arange(3.0), x, np.zeros((2, 1)))
    assert (cleaned >= 0).all() and cleaned[1, 0] == 0.0 and cleaned[2, 1] == 0.0 and x[1, 0] < 0  # a copy
