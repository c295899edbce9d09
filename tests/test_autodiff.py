"""dynmodels.autodiff (the extra ``pip install dynmodels[jax]``) against the numpy code it shares its equations
with, on every plant of the registry (its book model, and its truth model where it has one):

- the JAX right-hand side against numpy's ``f`` (``f_truth``) at 10^4 random states of the cross-check's
  boxes, columns (n, B) and single states (n,) under ``jax.vmap``: within 1e-14 of the largest |f_i| over
  the sample, for each component i (XLA may fuse a * b + c into one rounding and reorder a sum, so the bits
  differ in some states even where f is plain arithmetic; 1e-14 is some 50 roundings);
- ``linearize(method="exact")`` against today's central differences, to the differences' own error;
- the diffrax reference against ``Plant.reference`` (DOP853, the closed form or the exact hold), and its
  gradients against central finite differences of ``Plant.reference``: with respect to x0 one batch of
  2 n + 1 runs, with respect to each parameter a plant a side (a whole-number parameter, which a plant
  refuses between whole numbers, by differences of the diffrax trajectory, ``_differenced``).

Measured on the 2-core machine with diffrax 0.7.2 and jax 0.10.2 (the worst plant of each): the right-hand
sides 4.2e-16 of the component's scale (the cart-pole); exact against central Jacobians 1.1e-9 of the
largest entry (the cart-pole); the trajectories 1.1e-11 of max |x| (Lotka-Volterra); gradients 4.9e-9 (x0)
and 5.1e-8 (parameters: h1_max) relative (the cascaded tanks). The file takes about two minutes on the
loaded machine, most of it XLA compiling one forward-mode solve per plant and model (3 to 6 s each); the
reverse-mode test (13 s more of compiling) is with the soak tests.
"""

import functools
import subprocess
import sys

import numpy as np
import pytest

jax = pytest.importorskip("jax", reason="dynmodels.autodiff needs the jax extra: pip install dynmodels[jax]")
pytest.importorskip("diffrax", reason="dynmodels.autodiff's reference needs diffrax, in the jax extra: "
                                      "pip install dynmodels[jax]")

import dynmodels  # noqa: E402
from dynmodels import autodiff  # noqa: E402
from dynmodels.checkspec import CheckSpec, spec  # noqa: E402
from dynmodels.errors import DynmodelsError, InputError, ParameterError, SimulationError  # noqa: E402
from dynmodels.params import RANGES  # noqa: E402

CASES = [(name, model) for name in dynmodels.names() for model in ("book", "truth")
         if model == "book" or dynmodels.load(name).has_truth_model]
IDS = [f"{name}-{model}" for name, model in CASES]

RHS_TOL = 1e-14  # of the component's largest |f_i| over the sample (see the module docstring)
# Central differences (dynmodels.reference.central_jacobian: step h = 1e-6 max(1, |z|)) are within
# h^2 |f'''| / 6 (truncation, ~1e-12 of the Jacobian) plus eps |f| / h (rounding: 2.2e-16 / 1e-6 = 2.2e-10 of
# |f| / max(1, |z|)) of the derivative; |f| over the check boxes is up to ~40 times |J| |z|, so the
# differences are within ~1e-8 of the largest entry of [A B], the tolerance.
LINEARIZE_TOL = 1e-8
# Both references meet rtol = atol = 1e-12 per step; over these 50-step runs each is within ~1e-11 of the
# exact solution, and the two within 1e-9 of max |x|, as tests/test_reference.py holds a DOP853 row.
TRAJECTORY_TOL = 1e-9
GRADIENT_TOL = 1e-6  # the issue's: central differences at a relative step of 1e-5 are within ~1e-8
FD_STEP = 1e-5  # relative (absolute for a value 0)
DIFFRAX_FD_STEP = 1e-4  # relative, for the differences of the diffrax trajectory (``_differenced``)


@functools.cache
def plant(name):
    return dynmodels.load(name)


def run_args(p):
    """The check's initial state and input (its open-loop form: a feedback law is not JAX's) over a tenth of
    the plant's run, in 50 steps."""
    t_final = p.t_final / 10
    dt = t_final / 50
    u = spec(p).input(p.grid(t_final, dt))
    if callable(u):
        u = CheckSpec.input(spec(p), p.grid(t_final, dt))  # the generic sine, open loop
    return {"x0": spec(p).x0(), "t_final": t_final, "u": u, "dt": dt}


@functools.cache
def gradients(name, model):
    p = plant(name)
    return autodiff.trajectory_gradients(p, **run_args(p), model=model)


@pytest.mark.parametrize("name, model", CASES, ids=IDS)
def test_the_jax_right_hand_side_is_numpys(name, model):
    p = plant(name)
    x, u = spec(p).sample(np.random.default_rng(23), 10_000)
    f = autodiff.rhs(p, model)
    with autodiff.float64():
        columns = np.asarray(jax.jit(f)(0.0, x.T, u.T))
        single = np.asarray(jax.jit(jax.vmap(lambda a, b: f(0.0, a, b)))(x, u)).T
    numpy = np.asarray(p.rhs(model)(0.0, x.T.copy(), u.T.copy()))
    scale = np.abs(numpy).max(axis=1, keepdims=True)
    for label, got in (("columns", columns), ("single states", single)):
        assert got.shape == numpy.shape and np.isfinite(got).all()
        error = float((np.abs(got - numpy) / scale).max())
        assert error <= RHS_TOL, f"{name} ({model}, {label}): the JAX f is {error:.3g} of |f_i| from numpy's"


@pytest.mark.parametrize("name, model", CASES, ids=IDS)
def test_exact_linearization_matches_central_differences(name, model):
    p = plant(name)
    xs, us = spec(p).sample(np.random.default_rng(5), 8)
    for x, u in zip(xs, us):
        u = u if len(u) else None
        central = np.hstack(p.linearize(x, u, model))
        exact = np.hstack(p.linearize(x, u, model, method="exact"))
        assert exact.shape == central.shape and np.isfinite(exact).all()
        error = float(np.abs(exact - central).max() / np.abs(exact).max())
        assert error <= LINEARIZE_TOL, f"{name} ({model}) at x = {x}, u = {u}: {error:.3g} of max |J|"


@pytest.mark.parametrize("name", [n for n, model in CASES if model == "book" and plant(n).linear])
def test_an_affine_plant_is_linearized_to_its_matrices(name):
    """f = A x + B u + c: the exact Jacobian is (A, B) to rounding at any state (central differences of an
    affine f are exact too, up to their rounding, 1e-10)."""
    from dynmodels.reference import affine

    p = plant(name)
    A, B, _ = affine(p)
    for x, u in zip(*spec(p).sample(np.random.default_rng(2), 4)):
        Ae, Be = p.linearize(x, u if len(u) else None, method="exact")
        scale = max(np.abs(A).max(), np.abs(B).max(initial=0.0))
        assert np.abs(Ae - A).max() <= 1e-14 * scale and np.abs(Be - B).max(initial=0.0) <= 1e-14 * scale


@pytest.mark.parametrize("name, model", CASES, ids=IDS)
def test_the_differentiable_reference_is_plant_reference(name, model):
    p = plant(name)
    ref = p.reference(**run_args(p), model=model)
    g = gradients(name, model)
    np.testing.assert_array_equal(g.t, ref.t)
    assert np.array_equal(g.x[0], ref.x[0])
    error = float(np.abs(g.x - ref.x).max() / np.abs(ref.x).max())
    assert error <= TRAJECTORY_TOL, f"{name} ({model}): diffrax is {error:.3g} of max |x| from Plant.reference"


@pytest.mark.parametrize("name, model", CASES, ids=IDS)
def test_gradients_with_respect_to_x0_match_finite_differences_of_plant_reference(name, model):
    """Central differences of one batch of ``Plant.reference`` runs; where x0 - h leaves the plant's domain
    (a tank empty at x0), the one-sided second-order difference (-3 x(x0) + 4 x(x0 + h) - x(x0 + 2 h)) / 2h."""
    p = plant(name)
    args = run_args(p)
    x0, n = args["x0"], len(p.states)
    g = gradients(name, model)
    h = FD_STEP * np.maximum(1.0, np.abs(x0))
    inside = []
    for j in range(n):
        try:
            p.check_state(x0 - h[j] * np.eye(n)[j])
            inside.append(True)
        except InputError:
            inside.append(False)
    E = np.diag(h)
    X0 = np.concatenate([x0 + E, np.where(np.array(inside)[:, None], x0 - E, x0 + 2 * E), x0[None]])
    batch = p.reference(**{**args, "x0": X0}, model=model).x  # (2n + 1, N+1, n)
    fd = np.empty_like(g.d_x0)
    for j in range(n):
        ahead, other, here = batch[j], batch[n + j], batch[2 * n]
        fd[:, :, j] = (ahead - other) / (2 * h[j]) if inside[j] else (4 * ahead - other - 3 * here) / (2 * h[j])
    np.testing.assert_array_equal(g.d_x0[0], np.eye(n))
    error = float(np.abs(g.d_x0 - fd).max() / np.abs(g.d_x0).max())
    assert error <= GRADIENT_TOL, f"{name} ({model}): d x / d x0 is {error:.3g} relative from finite differences"


def _at_an_end(p, name):
    """Whether parameter ``name`` sits at an end of its range, a switch of the model rather than a point of a
    smooth family (the vehicle's F_peak = 0 selects its linear tyre; the magic formula takes over above). A
    whole number ("count") is differenced between whole numbers: f is smooth in it."""
    (param,) = [q for q in p.parameters if q.name == name]
    v = p.params[name]
    below = v - (FD_STEP * abs(v) if v else FD_STEP)  # the differences' lower side
    return below < 1 if param.range == "count" else not RANGES[param.range][0](below)


def _differenced(p, k, v, h, args, model):
    """(x(p_k + h) - x(p_k - h)) / 2h of ``Plant.reference`` (a plant a side), or where the plant refuses p_k
    +- h (a whole-number parameter), of the diffrax trajectory at a step of ``DIFFRAX_FD_STEP``: diffrax's
    adaptive steps make its trajectory jitter by ~1e-10 of |x| from one parameter value to the next (scipy's:
    ~1e-14), which the differences divide by 2h."""
    try:
        hi, lo = (type(p)(p.preset, **{**p.params, k: v + s}).reference(**args, model=model).x for s in (h, -h))
    except ParameterError:
        h = DIFFRAX_FD_STEP * abs(v) if v else DIFFRAX_FD_STEP
        hi, lo = (autodiff.trajectory_gradients(p, **args, model=model, params={k: v + s}).x for s in (h, -h))
    return (hi - lo) / (2 * h)


@pytest.mark.parametrize("name, model", CASES, ids=IDS)
def test_gradients_with_respect_to_parameters_match_finite_differences(name, model):
    """Every parameter's d x / d p against central differences of ``Plant.reference``, relative to
    max(max |d x / d p|, max |x| / |p|): a parameter f does not read (a sensor's) has d x / d p = 0 exactly
    and is held to what a relative change of it could move. A parameter at an end of its range is a switch of
    the model (``_at_an_end``): only its derivative's finiteness is checked."""
    p = plant(name)
    args = run_args(p)
    g = gradients(name, model)
    assert set(g.d_params) == set(p.params)
    checked = []
    for k, v in p.params.items():
        assert g.d_params[k].shape == g.x.shape and np.isfinite(g.d_params[k]).all(), k
        if _at_an_end(p, k):
            continue
        fd = _differenced(p, k, v, FD_STEP * abs(v) if v else FD_STEP, args, model)
        scale = max(np.abs(g.d_params[k]).max(), np.abs(g.x).max() / max(abs(v), 1e-300))
        error = float(np.abs(g.d_params[k] - fd).max() / scale)
        assert error <= GRADIENT_TOL, f"{name} ({model}): d x / d {k} is {error:.3g} relative from differences"
        checked.append(k)
    assert len(checked) >= len(p.params) - 1, f"{name}: only {checked} differenced"


def test_reference_is_the_gradients_run_as_a_trajectory():
    p = plant("first_order")  # x(t) = x0 e^(a t)
    args = run_args(p)
    run, g = autodiff.reference(p, **args), gradients("first_order", "book")
    assert run.source == "diffrax" and run.meta["rtol"] == run.meta["atol"] == 1e-12
    assert run.meta["integrator"] == "diffrax Dopri8" and run.meta["params"] == {"a": -1.0}
    exact = args["x0"][0] * np.exp(-(run.t - run.t[0]))
    # two compiled programs (the solve alone, the solve with its tangents) may round differently
    np.testing.assert_allclose(run.x[:, 0], exact, rtol=1e-12)
    np.testing.assert_allclose(g.x[:, 0], exact, rtol=1e-12)
    np.testing.assert_allclose(g.d_x0[:, 0, 0], np.exp(-(run.t - run.t[0])), rtol=1e-12)
    np.testing.assert_allclose(g.d_params["a"][:, 0], (run.t - run.t[0]) * exact, rtol=1e-10, atol=1e-15)


@pytest.mark.soak  # XLA compiles the reverse-mode solve in about 13 s: with the long tests, which CI runs
def test_reverse_mode_gives_the_forward_modes_gradients():
    """mode="reverse" (jax.jacrev through diffrax's RecursiveCheckpointAdjoint) on a short run: the same
    derivatives as forward mode, to rounding (measured 4e-15 on three plants over 50 steps)."""
    p = plant("pendulum")
    args = {"x0": [1.0, 0.0], "t_final": 0.2, "u": [0.5], "dt": 0.05}
    forward = autodiff.trajectory_gradients(p, **args)
    reverse = autodiff.trajectory_gradients(p, **args, mode="reverse")
    np.testing.assert_allclose(reverse.x, forward.x, rtol=0, atol=1e-14)
    np.testing.assert_allclose(reverse.d_x0, forward.d_x0, rtol=0, atol=1e-13 * np.abs(forward.d_x0).max())
    for k, d in forward.d_params.items():
        np.testing.assert_allclose(reverse.d_params[k], d, rtol=0, atol=1e-13 * np.abs(d).max(), err_msg=k)


def test_what_is_compiled_for_a_plant_does_not_keep_it_alive():
    import gc
    import weakref

    p = dynmodels.load("pendulum")
    p.linearize([0.1, 0.0], method="exact")
    alive = weakref.ref(p)
    del p
    gc.collect()
    assert alive() is None


def test_a_run_beyond_the_state_limit_raises_naming_the_step():
    """x_dot = a x with a = 800 passes the state limit 1e150 at t = 0.43 s (e^(800 t) x0, x0 = 1): the solve
    compiled for the other tests, at another parameter value."""
    p = plant("first_order")
    args = run_args(p)
    with pytest.raises(SimulationError, match=r"from t = 0\.42 s to 0\.44 s: .*beyond the state limit 1e\+150"):
        autodiff.trajectory_gradients(p, **args, params={"a": 800.0})


def test_bad_input_is_refused_before_any_work():
    pendulum, first = plant("pendulum"), plant("first_order")
    with pytest.raises(InputError, match="method='exact'.*model='mujoco'"):
        pendulum.linearize([0.1, 0.0], model="mujoco", method="exact")
    with pytest.raises(InputError, match="method must be 'central'.*got 'forward'"):
        pendulum.linearize([0.1, 0.0], method="forward")
    with pytest.raises(InputError, match="method must be"):
        pendulum.ss([0.1, 0.0], method="jacfwd")
    with pytest.raises(InputError, match="model must be"):
        autodiff.rhs(pendulum, "mujoco")
    with pytest.raises(InputError, match="no parameter 'L'.*did you mean 'l'"):
        autodiff.jacobians(pendulum, [0.0, 0.0], params={"L": 1.0})
    with pytest.raises(InputError, match="open-loop"):
        autodiff.reference(pendulum, t_final=0.1, u=lambda t, x: [0.0])
    with pytest.raises(InputError, match="one trajectory"):
        autodiff.trajectory_gradients(first, x0=[[1.0], [2.0]], t_final=0.1)
    with pytest.raises(InputError, match="mode must be"):
        autodiff.trajectory_function(first, t_final=0.1, mode="sideways")
    with pytest.raises(InputError, match="x must have shape"):
        autodiff.jacobians(pendulum, [0.0])


def test_the_pure_functions_refuse_float32():
    f = autodiff.rhs(plant("pendulum"))
    with jax.enable_x64(False), pytest.raises(DynmodelsError, match="float64"):
        f(0.0, [0.1, 0.0], [0.0])
    with autodiff.float64():
        assert f(0.0, [0.1, 0.0], [0.0]).dtype == np.float64


def test_the_exact_ss_is_the_central_one():
    p = plant("quarter_car")
    exact, central = p.ss([0.01, 0.0, 0.0, 0.0], method="exact"), p.ss([0.01, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(exact.A, central.A, rtol=0, atol=LINEARIZE_TOL * np.abs(exact.A).max())
    np.testing.assert_allclose(exact.B, central.B, rtol=0, atol=LINEARIZE_TOL * np.abs(exact.B).max())


def test_without_jax_dynmodels_runs_and_names_the_extra():
    """jax and diffrax unimportable (None in sys.modules): import dynmodels, run a plant, linearize it by
    central differences; method='exact' and autodiff raise DynmodelsError naming the extra."""
    script = ("import sys\n"
              "sys.modules['jax'] = sys.modules['diffrax'] = None\n"
              "import numpy as np, dynmodels\n"
              "from dynmodels import autodiff\n"
              "p = dynmodels.load('pendulum')\n"
              "assert p.simulate(t_final=0.1).x.shape == (11, 2)\n"
              "A, B = p.linearize([0.1, 0.0])\n"
              "for call in (lambda: p.linearize([0.1, 0.0], method='exact'), lambda: autodiff.rhs(p),\n"
              "             lambda: autodiff.reference(p, t_final=0.1)):\n"
              "    try:\n"
              "        call()\n"
              "    except dynmodels.DynmodelsError as err:\n"
              "        assert 'pip install dynmodels[jax]' in str(err), err\n"
              "    else:\n"
              "        raise AssertionError('no error without jax')\n"
              "assert 'jax' not in {m.split('.')[0] for m in sys.modules if sys.modules[m] is not None}\n"
              "print('ok')\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-3000:]
