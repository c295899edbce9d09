"""The book's ODE integrated by scipy on the same zero-order-held input as a MuJoCo run, and closed forms.

Each run of equal consecutive input samples is one ``solve_ivp`` call (DOP853, rtol = atol = 1e-12),
restarted at every change of the input so no step straddles a jump. A callable input is evaluated on
the reference's own state at the start of each step (the closed loop of the book's model).

Every integration is guarded, so a run that blows up or is too stiff for its method raises
``SimulationError`` (naming the state, its value, the time and why) instead of running for minutes. The
guards only observe: a run that passes them gives bit for bit the numbers it gave without them.

- **State limit**: before integrating, x0, and at every evaluation of f, the book state must stay within
  ``plant.state_limit`` in magnitude (Plant's default 1e150: products of states, x_i x_j or a velocity
  squared, overflow float64 near 1e154), and f must be finite. The
  closed forms and the finished run's samples are held to the same limit, so no run returns inf.
- **Stiffness, up front** (explicit methods: DOP853): the eigenvalues of the Jacobian of the integrated
  f at (x0, u0), by central differences. DOP853 is stable only for |h lambda| <= 6.8 (its stability
  region, from scipy's coefficients, reaches 5.96 on the imaginary axis, 6.39 on the negative real
  axis, 6.79 at most), so a stretch of length T needs at least |lambda_max| T / 6.8 steps of 12
  evaluations each; a run whose longest stretch needs more evaluations than ``MAX_EVALUATIONS`` is
  refused before it starts, naming its fastest mode.
- **Evaluation budget** (the backstop): one ``solve_ivp`` call (a stretch of equal inputs, or one step
  of a feedback run) may evaluate f at most ``MAX_EVALUATIONS`` times, and at most
  ``STALL_EVALUATIONS`` times in a row without getting past the latest time it reached (a collapsed
  step size: LSODA, fed a finite but enormous f, loops at one time forever).

The budgets, measured over `tests/test_nonmechanical.py` and `tests/test_crosscheck.py` (every
cross-check run, 72000 solve_ivp calls): the most evaluations of one call was 4295 (the stepper, DOP853),
the longest stall 118 (the stepper); extreme but legitimate runs use more: 18953 and a stall of 11 for
the logistic from x0 = 1e149 (LSODA through a transient over 150 decades of time), 79309 for
Lotka-Volterra over 2000 time units (275 cycles), a stall of 157 for the competing species' reference
from x0 = (1e3, 0.5). The budgets are far above: 200000 evaluations (47 times the cross-checks' most; on
this project's loaded 2-core machine 10 to 40 s of evaluations) and 2000 in a row (17 times the
cross-checks' longest stall; 0.2 to 0.6 s). A longer stretch in one call (Lotka-Volterra over more
than about 5000 time units) may raise ``MAX_EVALUATIONS``.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import SimulationError
from .inputs import prepare
from .trajectory import Trajectory

RTOL = ATOL = 1e-12

MAX_EVALUATIONS = 200_000  # evaluations of f in one solve_ivp call (measured normal maximum: 4295)
STALL_EVALUATIONS = 2_000  # evaluations in a row without passing the latest time reached (normal: 157)
# Explicit methods: (the largest |h lambda| of the stability region, evaluations of f per step).
EXPLICIT_METHODS = {"DOP853": (6.8, 12)}


def state_limit(plant) -> float:
    """The largest magnitude a state of ``plant`` may reach in a run (``Plant.state_limit``)."""
    return float(plant.state_limit)


def _named(names, values) -> str:
    return ", ".join(f"{n} = {float(v):.6g}" for n, v in zip(names, np.ravel(values)))


def _beyond(plant, x: np.ndarray, t: float, where: str) -> SimulationError | None:
    """SimulationError for a state x beyond the plant's limit (or not finite); None when x is within."""
    limit = state_limit(plant)
    if (np.abs(x) <= limit).all():
        return None
    i = int(np.argmax(~(np.abs(x) <= limit)))
    value = float(x[i])
    what = "is not finite" if not np.isfinite(value) else f"is beyond the state limit {limit:.6g}"
    return SimulationError(
        f"{plant.name}: {plant.states[i]} = {value:.6g} {what} at t = {t:.6g} s ({where}; state "
        f"{_named(plant.states, x)}): the run is blowing up, and past |x| = {limit:.3g} "
        f"({type(plant).__name__}.state_limit) float64 arithmetic in f overflows", float(t), np.array(x))


class _Guard:
    """The right-hand side a solver integrates, observed: it counts the evaluations and raises
    SimulationError (stopping solve_ivp at once) on a state beyond the limit, a non-finite f, more than
    MAX_EVALUATIONS evaluations or STALL_EVALUATIONS without progress. It returns f's own value.

    The limit is checked on the integrated coordinates z, against the bounds to(-limit), to(+limit) of
    each component (``to`` is increasing in each component: the identity, or log x where -limit has no
    image and z has no lower bound), in plain Python: numpy's per-call cost on 1 to 4 numbers is larger
    than that of the plants' f."""

    def __init__(self, plant, rhs, method, t_span, bounds, back):
        self.plant, self.rhs, self.method, self.t_span, self.back = plant, rhs, method, t_span, back
        self.low, self.high = bounds
        self.n = self.stall = 0
        self.t_max = -np.inf

    def __call__(self, t, z, u):
        self.n += 1
        if t > self.t_max:
            self.t_max, self.stall = t, 0
        else:
            self.stall += 1
        if self.n > MAX_EVALUATIONS or self.stall > STALL_EVALUATIONS:
            raise self._cost_error(t, z, u)
        for lo, v, hi in zip(self.low, z.tolist(), self.high):
            if not lo <= v <= hi:  # also nan
                with np.errstate(all="ignore"):
                    x = np.asarray(self.back(z), float)
                where = f"{self.method} integration" + (
                    "" if self.back is _identity else f", integrated coordinates z = {z.tolist()}")
                raise _beyond(self.plant, x, t, where) or SimulationError(
                    f"{self.plant.name}: the integrated coordinates {z.tolist()} left their bounds at "
                    f"t = {t:.6g} s ({self.method} integration)", float(t), x)
        dz = self.rhs(t, z, u)
        if not all(map(math.isfinite, np.ravel(dz).tolist())):
            with np.errstate(all="ignore"):
                x = np.asarray(self.back(z), float)
            i = int(np.argmax(~np.isfinite(np.ravel(dz))))
            raise SimulationError(
                f"{self.plant.name}: the rate of {self.plant.states[i]} is {float(np.ravel(dz)[i])} at "
                f"t = {t:.6g} s ({self.method} integration; state {_named(self.plant.states, x)}): f "
                f"overflows float64, the run is blowing up", float(t), x)
        return dz

    def _cost_error(self, t, z, u):
        plant = self.plant
        with np.errstate(all="ignore"):
            x = np.asarray(self.back(z), float)
            rate = np.abs(np.asarray(self.rhs(t, z, u), float))
        i = int(np.nanargmax(rate)) if np.isfinite(rate).any() else 0
        fastest = f"the fastest rate there is {plant.states[i]}'s, {rate[i]:.3g} per unit time"
        t0, t1 = self.t_span
        if self.n > MAX_EVALUATIONS:
            why = (f"the solver ({self.method}) needed more than {MAX_EVALUATIONS} evaluations of f "
                   f"(dynmodels.reference.MAX_EVALUATIONS, per stretch) for t = {t0:.6g} .. {t1:.6g} s "
                   f"and got to t = {self.t_max:.6g} s")
        else:
            why = (f"the solver ({self.method}) evaluated f {STALL_EVALUATIONS} times in a row without "
                   f"getting past t = {self.t_max:.6g} s (dynmodels.reference.STALL_EVALUATIONS): its "
                   f"step size collapsed")
        return SimulationError(f"{plant.name}: {why}; at state {_named(plant.states, x)} {fastest} "
                               f"(stiff or blowing up)", float(t), x)


def _identity(z):
    return z


def _bounds(plant, to) -> tuple[list, list]:
    """Lists of the lower and upper bounds of each integrated coordinate: to(-limit), to(+limit), with
    no bound where -limit has no image (log x)."""
    limit = state_limit(plant)
    with np.errstate(all="ignore"):
        low, high = (np.asarray(to(np.full(len(plant.states), v)), float).tolist() for v in (-limit, limit))
    return [v if v == v else -math.inf for v in low], [v if v == v else math.inf for v in high]


def central_jacobian(fun, z: np.ndarray, rows: int) -> np.ndarray:
    """The (rows, len(z)) Jacobian of fun(z) by central differences (relative step 1e-6): the one
    used by Plant.linearize and by the stiffness check here."""
    cols = []
    for i in range(len(z)):
        h = 1e-6 * max(1.0, abs(z[i]))
        e = np.zeros_like(z)
        e[i] = h
        cols.append((np.asarray(fun(z + e), float) - np.asarray(fun(z - e), float)) / (2 * h))
    return np.array(cols).T.reshape(rows, len(z))


def check_stiffness(plant, rhs, method, t0, z0, u0, longest) -> None:
    """Refuse up front a run that an explicit ``method`` could not finish within MAX_EVALUATIONS for
    stability alone: the fastest eigenvalue at (z0, u0) and the longest stretch of equal inputs."""
    if method not in EXPLICIT_METHODS or not len(z0):
        return
    radius, per_step = EXPLICIT_METHODS[method]
    with np.errstate(all="ignore"):
        J = central_jacobian(lambda z: rhs(t0, z, u0), np.asarray(z0, float), len(z0))
    if not np.isfinite(J).all():
        return  # f overflows next to x0: the state guard names it at the first evaluation
    lam, vectors = np.linalg.eig(J)
    k = int(np.argmax(np.abs(lam)))
    steps = abs(lam[k]) * longest / radius
    if steps * per_step <= MAX_EVALUATIONS:
        return
    v = np.abs(vectors[:, k])
    moves = [plant.states[i] for i in np.flatnonzero(v >= 0.5 * v.max())]
    re, im = lam[k].real, abs(lam[k].imag)
    if im <= 1e-9 * abs(lam[k]):
        mode = f"lambda = {re:.4g}"
    elif abs(re) < 1e-6 * im:  # a real part below what central differences resolve next to im
        mode = f"lambda = +-{im:.4g}j"
    else:
        mode = f"lambda = {re:.4g} +- {im:.4g}j"
    raise SimulationError(
        f"{plant.name}: too stiff for {method} (an explicit method): its fastest mode at x0 "
        f"({_named(plant.states, z0)}), {mode} per unit time (|lambda| = {abs(lam[k]):.4g}, mostly in "
        f"{', '.join(moves)}), allows steps of at most {radius:g} / |lambda| = {radius / abs(lam[k]):.3g} s, "
        f"so the {longest:.6g} s stretch needs at least {steps:.3g} steps ({steps * per_step:.3g} "
        f"evaluations of f), more than the budget of {MAX_EVALUATIONS} (dynmodels.reference."
        f"MAX_EVALUATIONS); shorten the run or change the parameters that make this mode fast",
        float(t0), np.array(z0, float))


def _segments(u: np.ndarray):
    """(start, stop) step indices of runs of identical rows."""
    change = np.flatnonzero(np.any(u[1:] != u[:-1], axis=1)) + 1
    edges = np.concatenate([[0], change, [len(u)]])
    return zip(edges[:-1], edges[1:])


def _solve(plant, rhs, t_eval, z, uk, method, rtol, atol, bounds, back):
    from scipy.integrate import solve_ivp  # here, not at import: scipy.integrate is half of `import dynmodels`

    guard = _Guard(plant, rhs, method, (float(t_eval[0]), float(t_eval[-1])), bounds, back)
    sol = solve_ivp(guard, (t_eval[0], t_eval[-1]), z, method=method, t_eval=t_eval, args=(uk,),
                    rtol=rtol, atol=atol)
    if not sol.success or not np.isfinite(sol.y).all():
        raise SimulationError(f"{plant.name}: {method} integration failed after t = {sol.t[-1]:.6g} s: "
                              f"{sol.message}", float(sol.t[-1]), sol.y[:, -1])
    return sol.y.T


def _check_samples(plant, t, x, what):
    """No sample of a finished run beyond the state limit or not finite (the solvers' output is
    interpolated between the states the guard saw)."""
    with np.errstate(all="ignore"):
        ok = (np.abs(x) <= state_limit(plant)).all(axis=1)
    if not ok.all():
        k = int(np.argmin(ok))
        raise _beyond(plant, x[k], float(t[k]), what)


def integrate(plant, x0, t_final, u, dt, t0, *, method="DOP853", rtol=RTOL, atol=ATOL,
              source="reference", coordinates=None, rhs=None) -> Trajectory:
    """Integrate ``rhs`` (default ``plant.f``) with scipy on the held input; one solve_ivp call per run
    of equal inputs.

    ``coordinates(x0)`` returning (to, back, rhs) integrates z = to(x) with z_dot = rhs(t, z, u) instead,
    for plants that must stay in a region (positive populations: z = log x); None integrates x with f.
    ``to`` must be increasing in each component (the state limit is checked on z through it).
    """
    x0, t, dt, held = prepare(plant, x0, t_final, u, dt, t0)
    error = _beyond(plant, x0, float(t[0]), "x0, before integrating")
    if error is not None:
        raise error
    coordinates = coordinates and coordinates(x0)
    to, back, rhs = coordinates or (_identity, _identity, rhs or plant.f)
    bounds = _bounds(plant, to)
    z = np.empty((len(t), len(plant.states)))
    z[0] = to(x0)

    def solve(a, b, uk):  # the samples a..b from z[a] with uk held
        return _solve(plant, rhs, t[a:b + 1], z[a], uk, method, rtol, atol, bounds, back)

    if held.array is not None:
        u_held = held.array
        segments = list(_segments(u_held)) if len(u_held) else []
        longest = max((t[b] - t[a] for a, b in segments), default=0.0)
        check_stiffness(plant, rhs, method, t[0], z[0], held.first(), longest)
        for a, b in segments:
            z[a + 1:b + 1] = solve(a, b, u_held[a])[1:]
    else:
        u_held = np.empty((len(t) - 1, len(plant.inputs)))
        # a feedback law is not called before the run (it may keep state): the stiffness at u = 0
        check_stiffness(plant, rhs, method, t[0], z[0], held.first(), float(np.diff(t).max()))
        for k in range(len(t) - 1):
            u_held[k] = held.at(k, t[k], back(z[k]))
            z[k + 1] = solve(k, k + 1, u_held[k])[-1]
    with np.errstate(over="ignore"):
        x = np.array([back(zk) for zk in z]) if coordinates else z
    x[0] = x0  # back(to(x0)) may differ from x0 in the last bit; the identity axiom wants x0 itself
    _check_samples(plant, t, x, f"{method} output")
    x = plant.check_run(t, x, u_held)  # the plant's own bounds (tank levels >= 0)
    return Trajectory(t, x, u_held, plant.states, plant.inputs, plant.name, source,
                      {"dt": dt, "integrator": method, "rtol": rtol, "atol": atol,
                       "params": dict(plant.params), "preset": plant.preset})


def stepwise(plant, x0, t_final, u, dt, t0) -> Trajectory:
    """The closed form: ``plant.exact_step(x, u, h)`` from sample to sample on the held input; a state
    beyond the plant's state limit (or inf) raises SimulationError instead of being returned."""
    x0, t, dt, held = prepare(plant, x0, t_final, u, dt, t0)
    error = _beyond(plant, x0, float(t[0]), "x0")
    if error is not None:
        raise error
    limit = state_limit(plant)
    x = np.empty((len(t), len(plant.states)))
    u_held = np.empty((len(t) - 1, len(plant.inputs)))
    x[0] = x0
    for k in range(len(t) - 1):
        u_held[k] = held.at(k, t[k], x[k])
        with np.errstate(over="ignore", invalid="ignore"):
            x[k + 1] = plant.exact_step(x[k], u_held[k], t[k + 1] - t[k])
        if not (np.abs(x[k + 1]) <= limit).all():
            i = int(np.argmax(~(np.abs(x[k + 1]) <= limit)))
            raise SimulationError(
                f"{plant.name}: the closed form takes {plant.states[i]} to {float(x[k + 1, i]):.6g} at "
                f"t = {t[k + 1]:.6g} s, beyond the state limit {limit:.6g} ({type(plant).__name__}."
                f"state_limit), from {_named(plant.states, x[k])} at t = {t[k]:.6g} s: the run is blowing "
                f"up", float(t[k]), x[k].copy())
    x = plant.check_run(t, x, u_held)  # the plant's own bounds (tank levels >= 0)
    return Trajectory(t, x, u_held, plant.states, plant.inputs, plant.name, "closed form",
                      {"dt": dt, "integrator": "closed form", "params": dict(plant.params),
                       "preset": plant.preset})
