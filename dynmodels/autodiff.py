"""The book's right-hand sides in JAX: exact Jacobians, and a differentiable reference with its gradients.

Every plant's ``f`` and ``f_truth`` is written once for numpy and JAX (``dynmodels.namespace``), so the same
equations run here under ``jax.numpy``:

- ``rhs(plant, model)``: the right-hand side as a pure JAX function f(t, x, u, params) of the state, the
  input and the parameters (name -> scalar; a parameter left out takes the plant's value);
- ``jacobians(plant, x, u)``: (A, B) = (df/dx, df/du) at an operating point by ``jax.jacfwd``, exact to
  rounding (``Plant.linearize(..., method="exact")``);
- ``trajectory_function(plant, ...)``: a differentiable reference, a pure JAX function (x0, params) -> the
  states on the run's grid: the book's ODE integrated by diffrax's Dopri8 (Dormand and Prince's 8(7) pair,
  the peer of scipy's DOP853) at dynmodels.reference's tolerances, rtol = atol = 1e-12, on the input held
  over each step as ``Plant.reference`` holds it: one solve a step of the grid, restarted at each sample
  (``Plant.reference`` restarts where the input changes), so that no step straddles a change of the input;
- ``reference(plant, ...)``: that trajectory as a ``Trajectory``, beside ``Plant.reference``'s;
- ``trajectory_gradients(plant, ...)``: the trajectory and its derivatives with respect to x0 and every
  parameter, by forward mode (``jax.jacfwd`` through ``diffrax.ForwardMode``: a run's n + p inputs are far
  fewer than its (N + 1) n outputs), or reverse mode (``jax.jacrev``) on request.

A solve compiles in a few seconds (XLA); ``jacobians``, ``reference`` and ``trajectory_gradients`` keep what
they compiled per plant (by grid, input, model and mode), so that calls at other points (x, u, x0, params)
reuse it and take milliseconds.

It needs the extra ``pip install dynmodels[jax]`` (jax, diffrax); without it, every function here raises
DynmodelsError saying so, and the rest of dynmodels does not notice (nothing imports this module but
``Plant.linearize(method="exact")``, and this module imports JAX only inside its functions).

float64
    JAX computes in float32 unless told otherwise. Every function here that computes (``jacobians``,
    ``reference``, ``trajectory_gradients``) does so inside ``float64()``, JAX's scoped
    ``jax.enable_x64(True)``: a program of the caller's keeps its own setting outside the call. The pure
    functions ``rhs`` and ``trajectory_function`` return refuse to run (DynmodelsError) where float64 is not
    in effect: call them inside ``with dynmodels.autodiff.float64():``, or set ``jax_enable_x64`` for the
    whole program (``jax.config.update("jax_enable_x64", True)``).

Parameters passed as JAX values are not range-checked (a traced value has no value to check); the plant's
own are. An input is open-loop (None, a constant, or an (N, m) array on the grid); a feedback law is a
Python function of numpy states, which JAX cannot trace.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .errors import DynmodelsError, InputError, SimulationError
from .inputs import is_batch, prepare, state_vector
from .params import closest
from .reference import ATOL, MAX_EVALUATIONS, RTOL
from .trajectory import Trajectory

EXTRA = "pip install dynmodels[jax]"
REQUIRES = ("jax", "diffrax")  # the extra's modules the examples import (tests/test_doc_examples.py)
INTEGRATOR = "diffrax Dopri8"
# Dopri8 evaluates f 13 times a step (14 stages, the first the last step's): the reference's budget of
# evaluations (dynmodels.reference.MAX_EVALUATIONS) as steps, for the solve of one step of the grid.
MAX_STEPS = MAX_EVALUATIONS // 13
MODES = ("forward", "reverse")
# Per plant instance, its compiled functions (jitted: the Jacobians of ``jacobians`` by model, the solves and
# gradients of ``reference`` and ``trajectory_gradients`` by grid, input, model and mode), so that a second call
# at another point (x, u, x0 or params) runs in microseconds to milliseconds instead of compiling again (a
# few seconds for a solve); dropped with the plant.
_COMPILED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
COMPILED_PER_PLANT = 32  # beyond it a plant's cache starts afresh


def _compiled(plant, key: tuple, build):
    """The jitted function ``build(get_plant)`` of ``plant`` under ``key``, compiled (traced) at its first call.
    ``get_plant`` is a weak reference: what is cached must not keep the plant (its key) alive; a call traces
    only inside a function that holds the plant."""
    cache = _COMPILED.setdefault(plant, {})
    if key not in cache:
        if len(cache) >= COMPILED_PER_PLANT:
            cache.clear()
        jax, _ = _jax()
        cache[key] = jax.jit(build(weakref.ref(plant)))
    return cache[key]


def _jax():
    """(jax, jax.numpy), or DynmodelsError naming the extra."""
    try:
        import jax
        import jax.numpy as jnp
    except ImportError as err:
        raise DynmodelsError(f"dynmodels.autodiff needs JAX and diffrax, the extra: {EXTRA} ({err})") from None
    return jax, jnp


def _diffrax():
    try:
        import diffrax
    except ImportError as err:
        raise DynmodelsError(f"dynmodels.autodiff's reference needs diffrax, in the extra: {EXTRA} ({err})") from None
    return diffrax


def float64():
    """The context in which JAX computes in float64: ``jax.enable_x64(True)``, scoped to the ``with``
    block (a program's own setting holds outside it).

    Returns
    -------
    context manager

    Raises
    ------
    DynmodelsError
        JAX is not installed (the extra ``pip install dynmodels[jax]``).

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> from dynmodels import autodiff
    >>> with autodiff.float64():
    ...     jnp.ones(1).dtype
    dtype('float64')
    """
    jax, _ = _jax()
    return jax.enable_x64(True)


def require_float64() -> None:
    """Raise DynmodelsError unless JAX computes in float64 here (inside ``float64()``, or with
    ``jax_enable_x64`` set): dynmodels' equations and tolerances (1e-12) are float64's.

    Raises
    ------
    DynmodelsError
        float64 is not in effect, or JAX is not installed.

    Examples
    --------
    >>> from dynmodels import autodiff
    >>> with autodiff.float64():
    ...     autodiff.require_float64()
    """
    jax, jnp = _jax()
    if not jax.config.jax_enable_x64 or jnp.zeros(()).dtype != jnp.float64:
        raise DynmodelsError("JAX computes in float32 here, and dynmodels' equations need float64: call inside "
                             "`with dynmodels.autodiff.float64():` (scoped), or set "
                             "jax.config.update('jax_enable_x64', True) for the whole program")


def parameters(plant, params=None) -> dict:
    """The plant's parameters with ``params`` over them.

    Parameters
    ----------
    plant : Plant
        The plant.
    params : mapping, optional
        name -> value (a number or a JAX scalar) for some or all of the plant's parameters.

    Returns
    -------
    dict
        Every parameter, in the plant's order: the given value, else the plant's.

    Raises
    ------
    InputError
        ``params`` is not a mapping, or names a parameter the plant does not have.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import autodiff
    >>> autodiff.parameters(dynmodels.load("pendulum"), {"l": 1.0})
    {'M': 3.0, 'l': 1.0, 'g': 10.0}
    """
    values = dict(plant.params)
    if params is None:
        return values
    if not isinstance(params, Mapping):
        raise InputError(f"params must be a mapping name -> value of {plant.name}'s parameters "
                         f"({', '.join(values)}), got {type(params).__name__}")
    for name in params:
        if name not in values:
            raise InputError(f"params: {plant.name} has no parameter {name!r}{closest(str(name), values)}; its "
                             f"parameters: {', '.join(values)}")
    values.update(params)
    return values


def _with_params(plant, params: dict):
    """A shallow copy of ``plant`` whose ``params`` are ``params`` (JAX values, say), for its f and f_truth:
    they read every parameter from ``self.params`` at each call (two_tank's areas too), so a derivative with
    respect to a parameter flows through all of f. Not a plant to run: nothing is recompiled or checked."""
    view = object.__new__(type(plant))
    view.__dict__.update(plant.__dict__)
    view.params = params
    return view


def _model(plant, model: str) -> str:
    plant.rhs(model)  # InputError for a model that is neither "book" nor "truth"
    return model


def rhs(plant, model: str = "book"):
    """The plant's right-hand side as a pure JAX function: the book's ``f`` ("book") or ``f_truth``
    ("truth"), the same code as numpy's.

    Parameters
    ----------
    plant : Plant
        The plant; its parameters are the defaults of the function's ``params``.
    model : {"book", "truth"}, default "book"
        Which equations, as ``Plant.rhs``.

    Returns
    -------
    callable
        ``f(t, x, u, params=None) -> x_dot``: x (n,) or columns (n, B), u (m,) or (m, B) (None: zero),
        params a mapping name -> scalar over the plant's (``parameters``). It raises DynmodelsError where
        float64 is not in effect (``require_float64``). ``jax.jit``, ``jax.jacfwd``, ``jax.grad`` and
        ``jax.vmap`` apply.

    Raises
    ------
    InputError
        An unknown model.
    DynmodelsError
        JAX is not installed.

    Examples
    --------
    >>> import jax, dynmodels
    >>> from dynmodels import autodiff
    >>> f = autodiff.rhs(dynmodels.load("pendulum"))
    >>> with autodiff.float64():
    ...     x_dot = f(0.0, [0.0, 1.0], [0.0])
    ...     d_dl = jax.jacfwd(lambda l: f(0.0, [0.5, 0.0], [0.0], {"l": l}))(2.0)
    >>> x_dot.tolist(), round(float(d_dl[1]), 6)       # d/dl of -(g / l) sin(theta) = g sin(theta) / l^2
    ([1.0, 0.0], 1.198564)
    """
    _jax()
    return _rhs(lambda: plant, plant.name, _model(plant, model))


def _rhs(get_plant, name: str, model: str):
    """``rhs``'s function, of the plant ``get_plant()`` returns: the function itself for ``rhs`` (which holds
    its plant), a weak reference for what is cached per plant (``_compiled``: JAX's tracing caches keep the
    functions they trace, and these must not keep the plant alive)."""

    def f(t, x, u=None, params=None):
        require_float64()
        _, jnp = _jax()
        plant = get_plant()
        x = jnp.asarray(x, dtype=jnp.float64)
        u = jnp.zeros((len(plant.inputs),) + x.shape[1:]) if u is None else jnp.asarray(u, dtype=jnp.float64)
        return _with_params(plant, parameters(plant, params)).rhs(model)(t, x, u)

    f.__name__ = f.__qualname__ = f"{name}_{'f' if model == 'book' else 'f_truth'}"
    f.__doc__ = f"{name}'s {'f' if model == 'book' else 'f_truth'}(t, x, u, params=None) in JAX " \
                f"(dynmodels.autodiff.rhs)."
    return f


def jacobians(plant, x, u=None, model: str = "book", params=None) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) = (df/dx, df/du) of the plant's right-hand side at (x, u), by ``jax.jacfwd``: exact to
    rounding, where central differences are within about 1e-9 relative.

    Parameters
    ----------
    plant : Plant
        The plant.
    x : array_like
        The state (n,).
    u : array_like, optional
        The input (m,); None: zero.
    model : {"book", "truth"}, default "book"
        Which equations (``Plant.rhs``).
    params : mapping, optional
        Parameters over the plant's (``parameters``).

    Returns
    -------
    A : numpy.ndarray
        (n, n).
    B : numpy.ndarray
        (n, m).

    Raises
    ------
    InputError
        A bad x, u, model or params.
    DynmodelsError
        JAX is not installed.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import autodiff
    >>> A, B = autodiff.jacobians(dynmodels.load("pendulum", l=1.0), [0.0, 0.0])
    >>> A.tolist(), B.tolist()
    ([[0.0, 1.0], [-10.0, 0.0]], [[0.0], [0.3333333333333333]])
    """
    jax, jnp = _jax()
    x = state_vector(x, plant.states, "x")
    u = np.zeros(len(plant.inputs)) if u is None else state_vector(u, plant.inputs, "u", kind="inputs")
    model = _model(plant, model)
    values = parameters(plant, params)

    def build(get_plant):  # compiled once per plant and model (a few tenths of a second), then microseconds a call
        f = _rhs(get_plant, plant.name, model)
        return jax.jacfwd(lambda xx, uu, pp: f(0.0, xx, uu, pp), argnums=(0, 1))

    jac = _compiled(plant, ("jacobians", model), build)
    with float64():
        A, B = jac(jnp.asarray(x), jnp.asarray(u), {k: jnp.asarray(v, dtype=jnp.float64) for k, v in values.items()})
        return np.array(A, dtype=float).reshape(len(x), len(x)), np.array(B, dtype=float).reshape(len(x), len(u))


# --- the differentiable reference ------------------------------------------------------------------------

def _run(plant, x0, t_final, u, dt, t0):
    """(x0 (n,), t (N+1,), the held inputs (N, m)) of one open-loop run, checked as ``Plant.reference``
    checks them (``dynmodels.inputs.prepare``)."""
    if callable(u):
        raise InputError("u must be open-loop for dynmodels.autodiff (None, a constant (m,) or an (N, m) array on "
                         "the grid): a feedback law u(t, x) is a Python function of numpy states, which JAX cannot "
                         "trace")
    if is_batch(x0, u):
        raise InputError("dynmodels.autodiff runs one trajectory: x0 must be one state (n,) and u None, (m,) or "
                         "(N, m); jax.vmap the function of trajectory_function for a batch")
    x0, t, _, held = prepare(plant, x0, t_final, u, dt, t0)
    return x0, t, held.array


def _solver(get_plant, t: np.ndarray, U: np.ndarray, model: str, mode: str, throw: bool):
    """run(x0, params) -> (states (N+1, n), whether diffrax succeeded on each step (N,)): the plant's (that of
    ``get_plant()`` when run is traced) ``model`` f integrated by Dopri8 at rtol = atol = 1e-12 from sample to
    sample of the grid t, U[k] held over [t[k], t[k+1]].

    One solve a step of the grid (a ``jax.lax.scan`` over the steps), each started afresh at the sample, as
    ``Plant.reference`` restarts its solve_ivp where the input changes: no step straddles a change of the
    input, and each sample is the end of a step (diffrax's dense output between steps is far less accurate
    than its steps: 3e-10 against 1e-15 for x_dot = -x over 1 s at these tolerances, unlike scipy's). It
    also compiles faster than one solve landing on every sample (``step_ts``, ``jump_ts``)."""
    jax, jnp = _jax()
    diffrax = _diffrax()
    controller = diffrax.PIDController(rtol=RTOL, atol=ATOL)
    adjoint = diffrax.ForwardMode() if mode == "forward" else diffrax.RecursiveCheckpointAdjoint()
    solver = diffrax.Dopri8()

    def run(x0, params=None):
        require_float64()
        plant = get_plant()
        f, n = _rhs(get_plant, plant.name, model), len(plant.states)
        term = diffrax.ODETerm(lambda s, y, args: f(s, y, args[0], args[1]))
        x0 = jnp.asarray(x0, dtype=jnp.float64)
        if x0.shape != (n,):
            raise InputError(f"x0 must have shape ({n},) for the states {plant.states}, got shape {x0.shape}")
        values = {k: jnp.asarray(v, dtype=jnp.float64) for k, v in parameters(plant, params).items()}

        def step(x, sample):
            a, b, u = sample
            sol = diffrax.diffeqsolve(term, solver, t0=a, t1=b, dt0=None, y0=x, args=(u, values),
                                      saveat=diffrax.SaveAt(t1=True), stepsize_controller=controller,
                                      max_steps=MAX_STEPS, adjoint=adjoint, throw=throw)
            nxt = sol.ys[-1]
            return nxt, (nxt, sol.result == diffrax.RESULTS.successful)

        samples = (jnp.asarray(t[:-1]), jnp.asarray(t[1:]), jnp.asarray(U))
        _, (xs, ok) = jax.lax.scan(step, x0, samples)
        return jnp.concatenate([x0[None], xs]), ok

    return run


def _mode(mode: str) -> str:
    if mode not in MODES:
        raise InputError(f"mode must be 'forward' (jax.jacfwd, jax.jvp) or 'reverse' (jax.grad, jax.jacrev, "
                         f"jax.vjp), got {mode!r}")
    return mode


def trajectory_function(plant, t_final=None, u=None, dt=None, *, t0: float = 0.0, model: str = "book",
                        mode: str = "forward"):
    """The differentiable reference as a pure, jitted JAX function of x0 and the parameters.

    Parameters
    ----------
    plant : Plant
        The plant; its parameters are the defaults of the function's ``params``.
    t_final : float, optional
        The run's length in seconds; None: the plant's ``t_final``.
    u : None, array_like, optional
        The open-loop input held over each step: None (zero), a constant (m,), or (N, m) on the grid.
    dt : float, optional
        The sample interval; None: the plant's ``dt``.
    t0 : float, default 0.0
        The start time.
    model : {"book", "truth"}, default "book"
        Which equations (``Plant.rhs``).
    mode : {"forward", "reverse"}, default "forward"
        The derivatives the function supports: "forward" (``jax.jacfwd``, ``jax.jvp``; diffrax's
        ``ForwardMode``), "reverse" (``jax.grad``, ``jax.jacrev``, ``jax.vjp``; its
        ``RecursiveCheckpointAdjoint``).

    Returns
    -------
    callable
        ``run(x0, params=None) -> x``: x (N+1, n) on ``plant.grid(t_final, dt)`` shifted by t0, x[0] = x0;
        params a mapping name -> scalar over the plant's. It raises DynmodelsError where float64 is not in
        effect, and diffrax's error where the solver fails (more than ``MAX_STEPS`` steps in a step of the
        grid: stiff, or blowing up).

    Raises
    ------
    InputError
        A bad t_final, u, dt, t0, model or mode, a feedback law, or a batch.
    DynmodelsError
        JAX or diffrax is not installed.

    Examples
    --------
    >>> import jax, numpy as np, dynmodels
    >>> from dynmodels import autodiff
    >>> p = dynmodels.load("first_order")                # x_dot = a x, a = -1
    >>> run = autodiff.trajectory_function(p, t_final=1.0, dt=0.5)
    >>> with autodiff.float64():
    ...     x = run([2.0])
    ...     dx_da = jax.jacfwd(lambda a: run([2.0], {"a": a}))(-1.0)   # d/da of 2 e^(a t) = 2 t e^(a t)
    >>> np.asarray(x)[:, 0].round(9).tolist(), np.asarray(dx_da)[:, 0].round(9).tolist()
    ([2.0, 1.213061319, 0.735758882], [0.0, 0.60653066, 0.735758882])
    """
    jax, _ = _jax()
    _diffrax()
    model, mode = _model(plant, model), _mode(mode)
    _, t, U = _run(plant, None, t_final, u, dt, t0)
    solve = _solver(lambda: plant, t, U, model, mode, throw=True)  # the function holds its plant

    def run(x0, params=None):
        return solve(x0, params)[0]

    run.__name__ = run.__qualname__ = f"{plant.name}_trajectory"
    return jax.jit(run)


def _failure(plant, t, ok, ys) -> None:
    """SimulationError at the first step of the grid where the solver failed (its step budget: stiff, or
    blowing up) or took a state beyond the plant's state limit (or not finite), as ``Plant.reference``
    refuses one, with the time and state at the step's start."""
    solved = np.asarray(ok, dtype=bool)
    limit = float(plant.state_limit)
    with np.errstate(invalid="ignore"):
        within = (np.abs(ys[1:]) <= limit).all(axis=1)  # False for a NaN too
    good = solved & within
    if good.all():
        return
    k = int(np.argmin(good))
    why = (f"it took the state beyond the state limit {limit:.3g} ({type(plant).__name__}.state_limit), or to a "
           f"value that is not finite: the run is blowing up" if not within[k] else
           f"it needed more than {MAX_STEPS} steps (dynmodels.autodiff.MAX_STEPS): stiff or blowing up")
    raise SimulationError(f"{plant.name}: {INTEGRATOR} (rtol = atol = {RTOL:g}) failed in the step from t = "
                          f"{t[k]:.6g} s to {t[k + 1]:.6g} s: {why}", float(t[k]), ys[k].copy())


def reference(plant, x0=None, t_final=None, u=None, dt=None, *, t0: float = 0.0, model: str = "book",
              params=None) -> Trajectory:
    """The differentiable reference's run as a ``Trajectory``, on the grid of ``Plant.reference``'s.

    Parameters
    ----------
    plant : Plant
        The plant.
    x0 : array_like, optional
        The initial state (n,); None: the plant's ``x0``.
    t_final, u, dt, t0, model
        As ``trajectory_function``'s.
    params : mapping, optional
        Parameters over the plant's (``parameters``).

    Returns
    -------
    Trajectory
        ``source`` "diffrax", ``meta`` with the integrator, its tolerances and the parameters; the plant's
        ``check_run`` applied, as ``Plant.reference`` applies it.

    Raises
    ------
    InputError
        A bad argument (as ``Plant.reference``), a feedback law, or a batch.
    SimulationError
        The solver failed (stiff, or blowing up), or a bound of ``check_run`` is broken.
    DynmodelsError
        JAX or diffrax is not installed.

    Examples
    --------
    >>> import numpy as np, dynmodels
    >>> from dynmodels import autodiff
    >>> p = dynmodels.load("pendulum")
    >>> run = autodiff.reference(p, t_final=1.0, u=[2.0])
    >>> bool(np.abs(run.x - p.reference(t_final=1.0, u=[2.0]).x).max() < 1e-9)
    True
    """
    model = _model(plant, model)
    x0, t, U = _run(plant, x0, t_final, u, dt, t0)
    values = parameters(plant, params)
    solve = _compiled(plant, ("solve", model, t.tobytes(), U.shape, U.tobytes()),
                      lambda get_plant: _solver(get_plant, t, U, model, "forward", throw=False))
    _, jnp = _jax()
    with float64():
        ys, ok = solve(jnp.asarray(x0), {k: jnp.asarray(v, dtype=jnp.float64) for k, v in values.items()})
        ys = np.array(ys, dtype=float)
    _failure(plant, t, ok, ys)
    ys[0] = x0
    ys = plant.check_run(t, ys, U)
    meta = {"dt": float(t[1] - t[0]) if len(t) > 1 else None, "integrator": INTEGRATOR, "rtol": RTOL, "atol": ATOL,
            "params": {k: float(v) for k, v in values.items()}, "preset": plant.preset, "model": model}
    return Trajectory(t, ys, U, plant.states, plant.inputs, plant.name, "diffrax", meta)


@dataclass(frozen=True)
class TrajectoryGradients:
    """A run of the differentiable reference and its derivatives (``trajectory_gradients``).

    ``t`` (N+1,) the sample times, ``x`` (N+1, n) the states, ``d_x0`` (N+1, n, n) with
    ``d_x0[k, i, j] = d x[k, i] / d x0[j]``, and ``d_params`` {name: (N+1, n)} with
    ``d_params[name][k, i] = d x[k, i] / d name``, for every parameter of the plant."""

    t: np.ndarray
    x: np.ndarray
    d_x0: np.ndarray
    d_params: dict


def trajectory_gradients(plant, x0=None, t_final=None, u=None, dt=None, *, t0: float = 0.0, model: str = "book",
                         params=None, mode: str = "forward") -> TrajectoryGradients:
    """A run of the differentiable reference and its derivatives with respect to x0 and every parameter.

    Parameters
    ----------
    plant : Plant
        The plant.
    x0 : array_like, optional
        The initial state (n,); None: the plant's ``x0``.
    t_final, u, dt, t0, model
        As ``trajectory_function``'s.
    params : mapping, optional
        Parameters over the plant's (``parameters``): the point at which to differentiate.
    mode : {"forward", "reverse"}, default "forward"
        ``jax.jacfwd`` (n + p tangents, one solve carrying them all: the faster for a whole trajectory) or
        ``jax.jacrev`` ((N + 1) n cotangents).

    Returns
    -------
    TrajectoryGradients
        t, x, d_x0 (N+1, n, n) and d_params {name: (N+1, n)}.

    Raises
    ------
    InputError
        A bad argument, a feedback law, or a batch.
    SimulationError
        The solver failed (stiff, or blowing up).
    DynmodelsError
        JAX or diffrax is not installed.

    Examples
    --------
    >>> import numpy as np, dynmodels
    >>> from dynmodels import autodiff
    >>> p = dynmodels.load("first_order")                # x(t) = x0 e^(a t)
    >>> g = autodiff.trajectory_gradients(p, x0=[2.0], t_final=1.0, dt=0.5)
    >>> g.d_x0[:, 0, 0].round(9).tolist()                # e^(a t)
    [1.0, 0.60653066, 0.367879441]
    >>> g.d_params["a"][:, 0].round(9).tolist()          # x0 t e^(a t)
    [0.0, 0.60653066, 0.735758882]
    """
    jax, jnp = _jax()
    model, mode = _model(plant, model), _mode(mode)
    x0, t, U = _run(plant, x0, t_final, u, dt, t0)
    values = parameters(plant, params)

    def build(get_plant):
        solve = _solver(get_plant, t, U, model, mode, throw=False)

        def outputs(z0, p):
            ys, ok = solve(z0, p)
            return ys, (ys, ok)

        return (jax.jacfwd if mode == "forward" else jax.jacrev)(outputs, argnums=(0, 1), has_aux=True)

    jac = _compiled(plant, ("gradients", model, mode, t.tobytes(), U.shape, U.tobytes()), build)
    with float64():
        p0 = {k: jnp.asarray(v, dtype=jnp.float64) for k, v in values.items()}
        (d_x0, d_p), (ys, ok) = jac(jnp.asarray(x0), p0)
        ys = np.array(ys, dtype=float)
        _failure(plant, t, ok, ys)
        ys[0] = x0
        return TrajectoryGradients(t, ys, np.array(d_x0, dtype=float),
                                   {k: np.array(v, dtype=float) for k, v in d_p.items()})
