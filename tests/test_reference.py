"""dynmodels.reference, one run and a batch: scipy runs never hang and never return inf (the guards:
state limit, stiffness up front, evaluation budget, on the cases that once hung; the two tanks' levels
>= 0), and the guards only observe (a normal run is bit for bit what it was without them); the batched
reference (``plant.reference(x0=(B, n), u=...)``, ``OdePlant.simulate`` on a batch), the book's f on
columns, and the exact zero-order hold of the linear plants.

Tolerances stated here: a stacked solve_ivp cannot give a single run's bits (its steps are the stack's),
so a DOP853 row is held to 1e-9 of its single reference (both are within ~1e-11 of the exact solution on
these short runs) and an LSODA row (``simulate``, rtol 1e-10) to 1e-7 of max |x|; a batch of one, the
closed forms and the zero-order hold are bit for bit. The time bounds are generous limits against hangs
(each case raised in about 0.1 to 0.8 s on the project's loaded 2-core machine), not benchmarks; timing
goals live in benchmarks/reference_batch.py."""

import math
import re
import time

import numpy as np
import pytest

import dynmodels
from dynmodels import InputError, SimulationError, reference
from dynmodels.check import spec
from dynmodels.plant import OdePlant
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


ROWS_TOL = 1e-9  # DOP853 row against its single reference (absolute, states of order 1 to 10)
LSODA_TOL = 1e-7  # LSODA row against its single simulate, relative to max |x|


def _sample(plant, n, seed=0):
    X, U = spec(plant).sample(np.random.default_rng(seed), n)
    return X, U


# --- the book's f on columns ----------------------------------------------------------------------------

@pytest.mark.parametrize("name", dynmodels.names())
def test_f_on_columns_is_each_single_call_bit_for_bit(name):
    p = dynmodels.load(name)
    X, U = _sample(p, 9)
    if isinstance(p, OdePlant) and p.coordinates(p.x0) is not None:
        X[0, 0] = 0.0  # a species at 0 keeps z = x (the coordinates' other branch)
    for fn in (p.f, p.f_truth):
        cols = fn(0.7, np.ascontiguousarray(X.T), np.ascontiguousarray(U.T))
        assert cols.shape == (len(p.states), len(X))
        single = np.array([fn(0.7, x, u) for x, u in zip(X, U)]).T
        np.testing.assert_array_equal(cols, single, err_msg=f"{name}.{fn.__name__}")
    if isinstance(p, OdePlant) and p.has_closed_form:
        cols = p.exact_step(np.ascontiguousarray(X.T), np.ascontiguousarray(U.T), 0.013)
        np.testing.assert_array_equal(cols, np.array([p.exact_step(x, u, 0.013) for x, u in zip(X, U)]).T)
    if isinstance(p, OdePlant) and p.coordinates(p.x0) is not None:
        to, back, rhs = p.coordinates(X.T)
        Z = to(X.T)
        singles = [p.coordinates(x) for x in X]
        np.testing.assert_array_equal(Z, np.array([c[0](x) for c, x in zip(singles, X)]).T)
        np.testing.assert_array_equal(back(Z), np.array([c[1](c[0](x)) for c, x in zip(singles, X)]).T)
        np.testing.assert_array_equal(rhs(0.7, Z, U.T),
                                      np.array([c[2](0.7, c[0](x), u) for c, x, u in zip(singles, X, U)]).T)


# --- the linear flag ------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", dynmodels.names())
def test_the_linear_flag_matches_f(name):
    """linear=True: f(t, x, u) = A x + B u + c at random points and times, to 1e-12 of the terms' size;
    linear=False: f is not (so a linear plant cannot go unflagged, nor a nonlinear one be flagged)."""
    p = dynmodels.load(name)
    X, U = _sample(p, 64, seed=1)
    X, U = 3 * X, 3 * U  # beyond the box too: affine everywhere, not just near 0
    A, B, c = reference.affine(p)
    t = np.random.default_rng(2).uniform(-50, 50, len(X))
    f = np.array([p.f(tk, x, u) for tk, x, u in zip(t, X, U)])
    model = X @ A.T + U @ B.T + c
    scale = np.abs(X) @ np.abs(A).T + np.abs(U) @ np.abs(B).T + np.abs(c) + 1e-300
    deviation = (np.abs(f - model) / scale).max()
    if p.linear:
        assert deviation <= 1e-12, f"{name} is flagged linear, but f deviates from A x + B u + c by {deviation:.3g}"
    else:
        assert deviation > 1e-6, f"{name}'s f is affine ({deviation:.3g}): set linear = True"


def test_the_zero_order_hold_is_one_expm_per_step_length():
    p = dynmodels.load("machine_tool")
    A, B, c = reference.affine(p)
    Ad, Bd, cd = reference.zoh_matrices(p, 0.01)
    from scipy.linalg import expm

    np.testing.assert_allclose(Ad, expm(A * 0.01), rtol=1e-13, atol=1e-15)
    assert reference.zoh_matrices(p, 0.01)[0] is Ad  # cached per plant and h
    assert not c.any() and Bd.shape == (4, 1) and cd.shape == (4,)


@pytest.mark.parametrize("name", [n for n in dynmodels.names()
                                  if dynmodels.plants.plant_class(n).linear
                                  and not issubclass(dynmodels.plants.plant_class(n), OdePlant)])
def test_the_zero_order_hold_agrees_with_dop853(name):
    """The exact hold against the DOP853 `integrate` restarted at every step, on the cross-check's run
    (its first 300 steps): within 1e-9 of max |x| (measured: 1e-14 to 3e-12)."""
    p = dynmodels.load(name)
    cs = spec(p)
    t_final = 300 * p.dt
    u = cs.input(p.grid(t_final))
    hold = p.reference(x0=cs.x0(), t_final=t_final, u=u)
    assert hold.meta["integrator"] == reference.ZOH and hold.source == "closed form"
    dop = reference.integrate(p, cs.x0(), t_final, u, None, 0.0)
    np.testing.assert_allclose(hold.x, dop.x, rtol=0, atol=1e-9 * np.abs(dop.x).max())
    # the truth model of a plant without another one is the book's: the hold too
    if not p.has_truth_model:
        np.testing.assert_array_equal(p.reference(x0=cs.x0(), t_final=t_final, u=u, model="truth").x, hold.x)


def test_the_zero_order_hold_with_feedback_is_the_closed_loop():
    p = dynmodels.load("mass_spring_damper")
    law = lambda t, x: np.array([-3.0 * x[0] - 0.5 * x[1] + np.sin(t)])  # noqa: E731
    hold = p.reference(x0=[0.2, -1.0], t_final=1.0, u=law)
    dop = reference.integrate(p, [0.2, -1.0], 1.0, law, None, 0.0)
    np.testing.assert_allclose(hold.x, dop.x, rtol=0, atol=1e-11)
    np.testing.assert_allclose(hold.u, dop.u, rtol=0, atol=1e-10)  # the law on each one's own state
    same = p.reference(x0=[0.2, -1.0], t_final=1.0, u=hold.u)  # the same held values, open loop
    np.testing.assert_array_equal(same.x, hold.x)


# --- the batch: shapes and rows ----------------------------------------------------------------------------

CASES = [("pendulum", "reference"), ("cartpole", "reference"), ("governor", "reference"),
         ("mass_spring_damper", "reference"), ("vehicle", "reference"), ("logistic", "reference"),
         ("two_tank", "reference"), ("lotka_volterra", "reference"), ("lotka_volterra", "simulate"),
         ("competing_species", "simulate"), ("two_tank", "simulate"), ("governor", "truth"),
         ("vehicle", "truth")]


@pytest.mark.parametrize("name, how", CASES, ids=[f"{n}-{h}" for n, h in CASES])
def test_each_row_is_its_single_run(name, how):
    p = dynmodels.load(name)
    X, U = _sample(p, 5, seed=3)
    if name == "cartpole":
        U[:] = p.params["mu_c"] * np.sign(X[:, 3:4])  # the cart keeps sliding: sign(x_dot) fixed
    if name == "two_tank":
        X = X + 1.0  # tanks well above empty
    N = 40
    t_final = N * p.dt
    u = np.repeat(U[:, None, :], N, axis=1)  # (B, N, m)
    run = (lambda **kw: p.reference(**kw, model="truth")) if how == "truth" else getattr(p, how)
    batch = run(x0=X, t_final=t_final, u=u)
    n, m = len(p.states), len(p.inputs)
    assert batch.batch == 5 and batch.x.shape == (5, N + 1, n) and batch.u.shape == (5, N, m)
    assert batch.t.shape == (N + 1,) and batch.meta["batch"] == 5
    np.testing.assert_array_equal(batch.x[:, 0], X)
    singles = [run(x0=X[i], t_final=t_final, u=u[i]) for i in range(5)]
    for i, single in enumerate(singles):
        np.testing.assert_array_equal(batch[i].t, single.t)
        np.testing.assert_array_equal(batch.u[i], single.u)
        if batch.meta["integrator"] in ("closed form", reference.ZOH):
            np.testing.assert_array_equal(batch.x[i], single.x, err_msg=f"run {i}")
        elif how == "simulate":
            np.testing.assert_allclose(batch.x[i], single.x, rtol=0, atol=LSODA_TOL * np.abs(single.x).max())
        else:
            np.testing.assert_allclose(batch.x[i], single.x, rtol=0, atol=ROWS_TOL, err_msg=f"run {i}")
    one = run(x0=X[:1], t_final=t_final, u=u[:1])  # a batch of one: the single run, bit for bit
    np.testing.assert_array_equal(one.x[0], singles[0].x)


def test_every_input_form_of_a_batch():
    p = dynmodels.load("pendulum")
    X, _ = _sample(p, 4, seed=4)
    N, t_final = 30, 30 * p.dt
    ramp = np.linspace(0.0, 1.0, N)[:, None]
    forms = {"none": (None, [None] * 4), "constant": ([0.5], [[0.5]] * 4), "array": (ramp, [ramp] * 4),
             "batch array": (np.stack([ramp * k for k in range(4)]), [ramp * k for k in range(4)])}
    for label, (u, per_run) in forms.items():
        batch = p.reference(x0=X, t_final=t_final, u=u)
        for i in range(4):
            single = p.reference(x0=X[i], t_final=t_final, u=per_run[i])
            np.testing.assert_array_equal(batch.u[i], single.u, err_msg=label)
            np.testing.assert_allclose(batch.x[i], single.x, rtol=0, atol=ROWS_TOL, err_msg=label)
    gains = np.array([0.0, 1.0, 2.0, 3.0])  # a vectorised feedback: one call per step for all runs
    batch = p.reference(x0=X, t_final=t_final, u=lambda t, Xs: -(gains * Xs[:, 0])[:, None])
    for i in range(4):
        single = p.reference(x0=X[i], t_final=t_final, u=lambda t, x, k=gains[i]: [-(k * x[0])])
        np.testing.assert_allclose(batch.x[i], single.x, rtol=0, atol=ROWS_TOL)
        np.testing.assert_allclose(batch.u[i], single.u, rtol=0, atol=ROWS_TOL)
    # one x0 and an (B, N, m) input: B from u
    batch = p.reference(x0=X[0], t_final=t_final, u=np.stack([ramp, -ramp]))
    assert batch.batch == 2 and (batch.x[:, 0] == X[0]).all()


def test_a_batch_of_the_hold_and_the_closed_forms_is_bit_for_bit():
    for name in ("machine_tool", "quarter_car", "first_order", "exponential"):
        p = dynmodels.load(name)
        X, U = _sample(p, 6, seed=5)
        N = 25
        u = np.repeat(U[:, None, :], N, axis=1) if p.inputs else None
        batch = p.reference(x0=X, t_final=N * p.dt + 0.37 * p.dt, u=None if u is None else
                            np.concatenate([u, u[:, -1:]], axis=1))  # a shortened last step too
        for i in range(6):
            single = p.reference(x0=X[i], t_final=N * p.dt + 0.37 * p.dt, u=None if u is None else batch.u[i])
            np.testing.assert_array_equal(batch.x[i], single.x, err_msg=f"{name} run {i}")
        m = len(p.inputs)
        if m:
            batch = p.reference(x0=X, t_final=N * p.dt, u=lambda t, Xs, m=m: -0.1 * Xs[:, :m])
            for i in range(6):
                single = p.reference(x0=X[i], t_final=N * p.dt, u=lambda t, x, m=m: -0.1 * x[:m])
                np.testing.assert_array_equal(batch.x[i], single.x, err_msg=f"{name} feedback run {i}")


def test_the_stack_meets_each_runs_tolerance():
    """One hard run among 63 at rest: without the 1/sqrt(B) scaling of rtol and atol the RMS norm would
    dilute its error 8 times (measured: 10x the single run's error); with it, the single run's."""
    p = dynmodels.load("pendulum")
    X = np.zeros((64, 2))
    X[0] = [3.0, 0.0]  # near upright: a strongly nonlinear swing
    tight = reference.integrate(p, X[0], 10.0, None, None, 0.0, rtol=3e-14, atol=3e-14)
    single = np.abs(p.reference(x0=X[0], t_final=10.0).x - tight.x).max()
    batch = p.reference(x0=X, t_final=10.0)
    assert np.abs(batch.x[0] - tight.x).max() <= 1.5 * single
    assert batch.meta["stacked_rtol"] == pytest.approx(1e-12 / 8) and batch.meta["rtol"] == 1e-12
    assert reference.stacked_tolerance("LSODA", 1e-10, 1e-12, 64) == (1e-10, 1e-12)  # the max norm
    chunks = reference.stacks("DOP853", 1e-12, 5000)
    assert len(chunks) == 3 and max(c.stop - c.start for c in chunks) <= 2029


# --- bad input and blow-ups -------------------------------------------------------------------------------

def test_bad_batch_inputs_name_the_field():
    p = dynmodels.load("pendulum")
    X, _ = _sample(p, 3)
    with pytest.raises(InputError, match=r"u \(batch array\) must have shape \(3, 10, 1\)"):
        p.reference(x0=X, t_final=10 * p.dt, u=np.zeros((4, 10, 1)))
    with pytest.raises(InputError, match=r"u\(t, X\) at t = 0 s must have shape \(3, 1\)"):
        p.reference(x0=X, t_final=10 * p.dt, u=lambda t, Xs: np.zeros((3, 2)))
    with pytest.raises(InputError, match=r"u\(t, X\) at t = 0 s must have shape \(3, 1\)"):
        dynmodels.load("mass_spring_damper").reference(x0=np.zeros((3, 2)), t_final=0.1, u=lambda t, Xs: [0.0])
    with pytest.raises(InputError, match=r"x0 must have shape \(B, 2\)"):
        p.reference(x0=np.zeros((3, 3)))
    with pytest.raises(InputError, match=r"x0 must be finite; run 1: theta_dot"):
        p.reference(x0=[[0.0, 0.0], [0.0, np.nan]])
    with pytest.raises(InputError, match=r"x0 run 2: x0 must be >= 0"):
        dynmodels.load("logistic").reference(x0=[[1.0], [2.0], [-1.0]])
    with pytest.raises(InputError, match=r"model must be 'book' or 'truth'"):
        p.reference(x0=X, model="exact")


def test_a_blow_up_names_its_run():
    u = np.zeros((3, 100, 1))
    u[1] = 1e300  # one run's torque drives theta_dot past the state limit at once
    with pytest.raises(SimulationError, match=r"^pendulum, run 1: theta_dot = .* is beyond the state limit "
                       r"1e\+150 at t = .* \(DOP853 integration"), np.errstate(over="ignore"):  # scipy's first step
        dynmodels.load("pendulum").reference(x0=np.zeros((3, 2)), t_final=1.0, u=u)
    lotka = [[1.0, 1.0], [1e149, 1e-3], [2.0, 1.0]]
    with pytest.raises(SimulationError, match=r"^lotka_volterra, run 1: too stiff for DOP853 .* at x0 \(x1 = 1e\+149"):
        dynmodels.load("lotka_volterra").reference(x0=lotka, t_final=5.0)
    with pytest.raises(SimulationError, match=r"^lotka_volterra, run 1: x\d = \S+ (is not finite|is beyond the state "
                       r"limit).* \(LSODA integration, integrated coordinates"):
        dynmodels.load("lotka_volterra").simulate(x0=lotka, t_final=5.0)
    q_i = np.full((3, 600, 1), 0.1)
    q_i[1] = -1.0  # the pump empties tank 1 of run 1: check_run's error, named
    with pytest.raises(SimulationError, match=r"^two_tank, run 1: h1 = -.* m < 0 at t = .* tank 1 ran dry"):
        dynmodels.load("two_tank").simulate(x0=np.ones((3, 2)), u=q_i)
    with pytest.raises(SimulationError, match=r"^first_order, run 2: the closed form takes x to .* beyond the "
                       r"state limit"):
        dynmodels.load("first_order", a=100).reference(x0=[[1.0], [-1.0], [1e140]])
    u[:] = 0.0
    u[2] = 1e300
    with pytest.raises(SimulationError, match=r"^mass_spring_damper, run 2: the zero-order hold .* takes x(_dot)? "
                       r"to .* beyond the state limit") as info:
        msd = dynmodels.load("mass_spring_damper")
        msd.reference(x0=np.zeros((3, 2)), t_final=100 * msd.dt, u=u)
    assert np.isfinite(info.value.time) and info.value.state.shape == (2,)
    with pytest.raises(SimulationError, match=r"^pendulum, run 1: too stiff for DOP853"):
        dynmodels.load("pendulum", g=1e12).reference(x0=[[np.pi / 2, 0.0], [0.0, 0.0]], t_final=1.0)


def test_the_evaluation_budget_names_a_run(monkeypatch):
    monkeypatch.setattr(reference, "MAX_EVALUATIONS", 300)
    with pytest.raises(SimulationError, match=r"^lotka_volterra, run \d: the solver \(DOP853\) needed more "
                       r"than 300 evaluations of f") as info:
        dynmodels.load("lotka_volterra").reference(x0=[[1.0, 1.0], [2.0, 0.5]])
    assert re.search(r"x1 = .*x2 = .*the fastest rate there is", str(info.value))
