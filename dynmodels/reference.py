"""The book's ODE integrated by scipy on the same zero-order-held input as a MuJoCo run, and closed forms.

Each run of equal consecutive input samples is one ``solve_ivp`` call (DOP853, rtol = atol = 1e-12),
restarted at every change of the input so no step straddles a jump. A callable input is evaluated on
the reference's own state at the start of each step (the closed loop of the book's model).

A linear plant (``Plant.linear``: the book's f affine in (x, u), as in Ex. 1.5, 1.6, 1.8, 1.9 and
(1.54)) is not integrated: ``hold`` steps the exact solution x_{k+1} = Ad x_k + Bd u_k + cd, with
(A, B, c) read off f (``affine``) and one matrix exponential per distinct step length
(``zoh_matrices``).

A single run is a batch of one. Every function here takes one run (x0 (n,)) or a batch of B runs on one
time grid (x0 (B, n) or u (B, N, m): ``dynmodels.inputs.prepare_batch``) and makes one computation of
it: ``integrate`` stacks the runs into one solve_ivp per stretch of equal inputs (tolerances scaled so
that every run meets the single run's), ``stepwise`` and ``hold`` step all runs as array operations.
The plants' f, f_truth, coordinates and exact_step take the runs as columns (n, B), and a single run as
the state (n,) itself (``Stack``: its numbers are a batch of one's, bit for bit, without the cost of
arrays of one column); an error of a batch names the run ("pendulum, run 3: ...").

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

The budgets, measured over `tests/test_ode_plants.py`, `tests/plants/` and `tests/test_crosscheck.py` (every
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
import weakref

import numpy as np

from .errors import SimulationError
from .inputs import is_batch, prepare, prepare_batch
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


# --- the runs of one call: a batch, or a single run as a batch of one ---------------------------------

def _runs(plant, x0, t_final, u, dt, t0):
    """(X0 (B, n), the time grid, dt, the held inputs (a BatchInput), batch) of a call: a batch
    (``prepare_batch``), or one run (``prepare``) as a batch of one (``HeldInput.as_batch``: its
    feedback law called on its own state (n,), its checks and messages a single run's); ``batch`` is
    False for the single run, whose errors name no run."""
    if is_batch(x0, u):
        X0, t, dt, held = prepare_batch(plant, x0, t_final, u, dt, t0)
        return X0, t, dt, held, True
    x0, t, dt, held = prepare(plant, x0, t_final, u, dt, t0)
    return x0[None], t, dt, held.as_batch(), False


def _in_run(err: SimulationError, plant, run: int) -> SimulationError:
    """``err`` (a single run's message, "<plant>: ...") as the error of run ``run`` of a batch."""
    text, head = str(err), f"{plant.name}: "
    return SimulationError(f"{plant.name}, run {run}: {text.removeprefix(head)}", err.time, err.state)


def _of_run(err: SimulationError, plant, run: int, batch: bool) -> SimulationError:
    """``err`` of run ``run``: named (``_in_run``) in a batch, as it is for a single run."""
    return _in_run(err, plant, run) if batch else err


def _check_x0(plant, X0: np.ndarray, t0: float, where: str, batch: bool) -> None:
    for b, row in enumerate(X0):
        error = _beyond(plant, row, t0, where)
        if error is not None:
            raise _of_run(error, plant, b, batch)


def _check_runs(plant, t, x, u, batch: bool) -> np.ndarray:
    """``plant.check_run`` of each run of x (B, N+1, n), u (B, N, m); its error names the run."""
    for b in range(len(x)):
        try:
            xb = x[b]
            checked = plant.check_run(t, xb, u[b])
            if checked is not xb:  # the default returns x itself: no copy
                x[b] = checked
        except SimulationError as err:
            raise _of_run(err, plant, b, batch) from None
    return x


def _first_beyond(plant, x: np.ndarray) -> tuple[int, int] | None:
    """(step k, run b) of the first sample of x (N+1, n, B) beyond the state limit (or not finite)."""
    limit = state_limit(plant)
    with np.errstate(invalid="ignore"):
        if np.abs(x).max(initial=0.0) <= limit:  # one reduction in the usual case (a nan fails it too)
            return None
        bad = ~(np.abs(x) <= limit)
    k = int(np.argmax(bad.any(axis=(1, 2))))
    return k, int(np.argmax(bad[k].any(axis=0)))


def _blow_up(plant, how: str, t, x, k: int, b: int, batch: bool) -> SimulationError:
    """The SimulationError of a closed form (or the hold) taking run b beyond the limit at step k >= 1."""
    limit = state_limit(plant)
    new, old = x[k, :, b], x[k - 1, :, b]
    i = int(np.argmax(~(np.abs(new) <= limit)))
    err = SimulationError(
        f"{plant.name}: {how} takes {plant.states[i]} to {float(new[i]):.6g} at t = {t[k]:.6g} s, beyond the "
        f"state limit {limit:.6g} ({type(plant).__name__}.state_limit), from {_named(plant.states, old)} at "
        f"t = {t[k - 1]:.6g} s: the run is blowing up", float(t[k - 1]), old.copy())
    return _of_run(err, plant, b, batch)


def _result(plant, t, x, u_held, source: str, meta: dict, batch: bool) -> Trajectory:
    """The Trajectory of the runs x (B, N+1, n), u (B, N, m): batched (``meta`` with ``batch``: B), or
    the single run's."""
    if batch:
        return Trajectory(t, x, u_held, plant.states, plant.inputs, plant.name, source, meta)
    return Trajectory(t, x[0], u_held[0], plant.states, plant.inputs, plant.name, source, meta)


def _params(plant) -> dict:
    """The part of a Trajectory's meta that names the plant's parametrisation."""
    return {"params": dict(plant.params), "preset": plant.preset}


def _closed_meta(plant, dt, integrator: str, B: int, batch: bool) -> dict:
    """The meta of a closed form's or the hold's Trajectory (a batch's B last)."""
    meta = {"dt": dt, "integrator": integrator, **_params(plant)}
    return {**meta, "batch": B} if batch else meta


# --- the guard: a right-hand side observed ----------------------------------------------------------

def _spent(guard, t) -> bool:
    """Count one evaluation of f at time t on ``guard`` (its n, stall and t_max): True once it has used
    MAX_EVALUATIONS, or STALL_EVALUATIONS in a row without passing the latest time it reached."""
    guard.n += 1
    if t > guard.t_max:
        guard.t_max, guard.stall = t, 0
    else:
        guard.stall += 1
    return guard.n > MAX_EVALUATIONS or guard.stall > STALL_EVALUATIONS


def _cost_error(guard, t, x, rate) -> SimulationError:
    """The evaluation budget's or the stall's SimulationError of ``guard`` at time t, book state x (n,)
    and |rates| (n,) of the integrated coordinates."""
    plant = guard.plant
    i = int(np.nanargmax(rate)) if np.isfinite(rate).any() else 0
    fastest = f"the fastest rate there is {plant.states[i]}'s, {rate[i]:.3g} per unit time"
    t0, t1 = guard.t_span
    if guard.n > MAX_EVALUATIONS:
        why = (f"the solver ({guard.method}) needed more than {MAX_EVALUATIONS} evaluations of f "
               f"(dynmodels.reference.MAX_EVALUATIONS, per stretch) for t = {t0:.6g} .. {t1:.6g} s "
               f"and got to t = {guard.t_max:.6g} s")
    else:
        why = (f"the solver ({guard.method}) evaluated f {STALL_EVALUATIONS} times in a row without "
               f"getting past t = {guard.t_max:.6g} s (dynmodels.reference.STALL_EVALUATIONS): its "
               f"step size collapsed")
    return SimulationError(f"{plant.name}: {why}; at state {_named(plant.states, x)} {fastest} "
                           f"(stiff or blowing up)", float(t), x)


def _identity(z):
    return z


def _all_finite(a: np.ndarray) -> bool:
    """Whether every entry of ``a`` is finite: in plain Python for a few numbers (numpy's per-call cost
    on 1 to 8 numbers is larger than that of the plants' f), else one reduction (its sum), usually."""
    if a.size <= 8:
        return all(map(math.isfinite, a.ravel().tolist()))
    return math.isfinite(a.sum()) or bool(np.isfinite(a).all())


class Stack:
    """Runs integrated as one system: the rows ``rows`` (a slice) of the batch ``runs`` (their indices;
    None: a single run), the integrated coordinates (``to``, ``back``, their right-hand side ``rhs``),
    the tolerances the stack is integrated at (``rtol``, ``atol``: ``stacked_tolerance``) and the
    bounds of each coordinate (``low``, ``high``: to(-limit), to(+limit), -inf/+inf where there is none).

    ``to``, ``back`` and ``rhs`` see the runs' states as columns (n, B) and their inputs as (m, B); a
    single run's as the state (n,) and the input (m,) themselves (``columns``), which is what a single
    run has always given them: the same numbers as a batch of one, without the cost of arrays of one
    column."""

    def __init__(self, plant, rows: slice, runs, X0: np.ndarray, method, rtol, atol, coordinates, rhs):
        self.rows, self.runs = rows, runs
        self.single = runs is None
        self.size = 1 if self.single else len(runs)
        coords = coordinates and coordinates(self.columns(X0))
        self.to, self.back, self.rhs = coords or (_identity, _identity, rhs or plant.f)
        self.rtol, self.atol = stacked_tolerance(method, rtol, atol, self.size)
        self.low, self.high = self._bounds(plant)

    def columns(self, X: np.ndarray) -> np.ndarray:
        """The runs' states or inputs (B, k) as the stack's functions see them: (k, B), or (k,) alone."""
        return X[0] if self.single else np.ascontiguousarray(X.T)

    def of_columns(self, Z: np.ndarray) -> np.ndarray:
        """The inverse of ``columns``: (B, k)."""
        return Z[None] if self.single else Z.T

    def column(self, Z: np.ndarray, r: int) -> np.ndarray:
        """Run r's column of Z (k, B) (a single run's Z (k,) itself)."""
        return Z if self.single else Z[:, r]

    def run(self, r: int) -> int | None:
        """The batch index of the stack's run r; None for a single run."""
        return None if self.single else self.runs[r]

    def _bounds(self, plant):
        limit, n = state_limit(plant), len(plant.states)
        shape = (n,) if self.single else (n, self.size)
        with np.errstate(all="ignore"):
            low, high = (np.asarray(self.to(np.full(shape, v)), float) for v in (-limit, limit))
        low, high = np.where(np.isnan(low), -np.inf, low), np.where(np.isnan(high), np.inf, high)
        return (low.tolist(), high.tolist()) if self.single else (low, high)


class Guard:
    """The right-hand side a solver integrates for a ``Stack``, observed: it counts the evaluations and
    raises SimulationError (stopping solve_ivp at once) on a state beyond the limit, a non-finite f,
    more than MAX_EVALUATIONS evaluations or STALL_EVALUATIONS without progress; otherwise it returns
    f's own value, so that a run that passes gives bit for bit the numbers it gave without it. The
    budgets count evaluations of the stack; an error of a batch names the run (in a stack of several:
    the one with the fastest rate, or the first one outside its bounds).

    The flat state y of a stack of B runs (``columns``) is the (n, B) columns row after row (f's input
    and output without a copy), except for LSODA, which differentiates f itself when it turns stiff:
    there (``by_run``) y is the (B, n) states run after run, so that each run's block of the Jacobian
    lies in a band of width n - 1 and LSODA's banded Jacobian costs 2n - 1 evaluations, not B n. A
    single run's y is its state.

    The limit is checked on the integrated coordinates z, against the bounds to(-limit), to(+limit) of
    each component (``to`` is increasing in each component: the identity, or log x where -limit has no
    image and z has no lower bound)."""

    def __init__(self, plant, stack: Stack, method: str, t_span, by_run: bool = False):
        self.plant, self.stack, self.rhs, self.method, self.t_span = plant, stack, stack.rhs, method, t_span
        self.back, self.by_run = stack.back, by_run
        self.limit = state_limit(plant) if stack.back is _identity else None
        self.n = self.stall = 0
        self.t_max = -np.inf

    def columns(self, y: np.ndarray) -> np.ndarray:
        """The stack's columns (n, B) of a flat state y (a view; a single run's y itself)."""
        stack = self.stack
        if stack.single:
            return y
        return y.reshape(stack.size, -1).T if self.by_run else y.reshape(-1, stack.size)

    def flat(self, dZ: np.ndarray) -> np.ndarray:
        """The inverse of ``columns``: the flat rate of the stack's rates (n, B)."""
        if self.stack.single:
            return dZ
        return dZ.T.ravel() if self.by_run else dZ.ravel()

    def book(self, Z: np.ndarray, r: int) -> np.ndarray:
        """Run r's book state (n,) of the integrated coordinates Z (n, B)."""
        with np.errstate(all="ignore"):
            return np.array(self.stack.column(np.asarray(self.back(Z), float), r))

    def _inside(self, y, Z) -> bool:
        stack = self.stack
        if stack.single:  # plain Python: see _all_finite (also false for nan)
            return all(lo <= v <= hi for lo, v, hi in zip(stack.low, y.tolist(), stack.high))
        if self.limit is not None:  # the book's coordinates: |z| <= limit, one reduction (nan fails it)
            return np.abs(y).max(initial=0.0) <= self.limit
        return bool(((stack.low <= Z) & (Z <= stack.high)).all())

    def _error(self, err: SimulationError, r: int) -> SimulationError:
        run = self.stack.run(r)
        return err if run is None else _in_run(err, self.plant, run)

    def __call__(self, t, y, U):
        stack = self.stack
        spent = _spent(self, t)
        Z = self.columns(y)
        if spent:
            with np.errstate(all="ignore"):
                rate = np.abs(np.asarray(self.rhs(t, Z, U), float))  # (n, B)
            # the run with the fastest rate: the one that holds the solver back
            r = 0 if stack.single else int(np.argmax(np.where(np.isfinite(rate), rate, -np.inf).max(axis=0)))
            raise self._error(_cost_error(self, t, self.book(Z, r), stack.column(rate, r)), r)
        if not self._inside(y, Z):
            r = 0 if stack.single else int(np.argmin(((stack.low <= Z) & (Z <= stack.high)).all(axis=0)))
            x, z = self.book(Z, r), stack.column(Z, r).tolist()
            where = f"{self.method} integration" + (
                "" if self.back is _identity else f", integrated coordinates z = {z}")
            raise self._error(_beyond(self.plant, x, t, where) or SimulationError(
                f"{self.plant.name}: the integrated coordinates {z} left their bounds at t = {t:.6g} s "
                f"({self.method} integration)", float(t), x), r)
        dZ = np.asarray(self.rhs(t, Z, U), float)  # (n, B)
        if not _all_finite(dZ):
            bad = np.argwhere(~np.isfinite(dZ))[0]
            i, r = int(bad[0]), (0 if stack.single else int(bad[1]))
            x = self.book(Z, r)
            raise self._error(SimulationError(
                f"{self.plant.name}: the rate of {self.plant.states[i]} is {float(stack.column(dZ, r)[i])} at "
                f"t = {t:.6g} s ({self.method} integration; state {_named(self.plant.states, x)}): f overflows "
                f"float64, the run is blowing up", float(t), x), r)
        return self.flat(dZ)


# --- stiffness, up front ------------------------------------------------------------------------------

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


def check_stiffness(plant, stack: Stack, method, t0, Z0: np.ndarray, U0: np.ndarray, longest) -> None:
    """Refuse up front a run that an explicit ``method`` could not finish within MAX_EVALUATIONS for
    stability alone: the fastest eigenvalue of the Jacobian of ``stack.rhs`` at each run's (z0, u0) (Z0
    (B, n), U0 (B, m)), by central differences (``central_jacobian``'s, on the stack's columns), and the
    longest stretch of equal inputs ``longest``. The error names the run in a batch."""
    B, n = Z0.shape
    if method not in EXPLICIT_METHODS or not n:
        return
    Zc, Uc = stack.columns(Z0), stack.columns(U0)
    J = np.empty((B, n, n))
    with np.errstate(all="ignore"):
        for i in range(n):
            h = 1e-6 * np.maximum(1.0, np.abs(Zc[i]))
            E = np.zeros_like(Zc)
            E[i] = h
            J[:, :, i] = stack.of_columns((np.asarray(stack.rhs(t0, Zc + E, Uc), float)
                                           - np.asarray(stack.rhs(t0, Zc - E, Uc), float)) / (2 * h))
    radius, per_step = EXPLICIT_METHODS[method]
    finite = np.flatnonzero(np.isfinite(J).all(axis=(1, 2)))
    if not len(finite):
        return  # f overflows next to x0: the state guard names it at the first evaluation
    fastest = np.abs(np.linalg.eigvals(J[finite])).max(axis=1)
    for r in finite[fastest * longest / radius * per_step > 0.5 * MAX_EVALUATIONS]:  # candidates; decided below
        error = _stiffness_error(plant, method, t0, Z0[r], J[r], longest)
        if error is not None:
            run = stack.run(int(r))
            raise error if run is None else _in_run(error, plant, run)


def _stiffness_error(plant, method, t0, z0, J, longest) -> SimulationError | None:
    """check_stiffness's SimulationError for the Jacobian J at z0, or None where the run fits the budget."""
    radius, per_step = EXPLICIT_METHODS[method]
    lam, vectors = np.linalg.eig(J)
    k = int(np.argmax(np.abs(lam)))
    steps = abs(lam[k]) * longest / radius
    if steps * per_step <= MAX_EVALUATIONS:
        return None
    v = np.abs(vectors[:, k])
    moves = [plant.states[i] for i in np.flatnonzero(v >= 0.5 * v.max())]
    re, im = lam[k].real, abs(lam[k].imag)
    if im <= 1e-9 * abs(lam[k]):
        mode = f"lambda = {re:.4g}"
    elif abs(re) < 1e-6 * im:  # a real part below what central differences resolve next to im
        mode = f"lambda = +-{im:.4g}j"
    else:
        mode = f"lambda = {re:.4g} +- {im:.4g}j"
    return SimulationError(
        f"{plant.name}: too stiff for {method} (an explicit method): its fastest mode at x0 "
        f"({_named(plant.states, z0)}), {mode} per unit time (|lambda| = {abs(lam[k]):.4g}, mostly in "
        f"{', '.join(moves)}), allows steps of at most {radius:g} / |lambda| = {radius / abs(lam[k]):.3g} s, "
        f"so the {longest:.6g} s stretch needs at least {steps:.3g} steps ({steps * per_step:.3g} "
        f"evaluations of f), more than the budget of {MAX_EVALUATIONS} (dynmodels.reference."
        f"MAX_EVALUATIONS); shorten the run or change the parameters that make this mode fast",
        float(t0), np.array(z0, float))


# --- scipy: one solve_ivp per stretch of equal inputs, for every run of a stack at once ----------------

# Methods whose error norm is the RMS over all components (scipy's RK23, RK45, DOP853, Radau, BDF). LSODA
# (ODEPACK) uses the weighted max norm: stacking runs cannot dilute one run's error there.
RMS_NORM_METHODS = frozenset({"RK23", "RK45", "DOP853", "Radau", "BDF"})
SCIPY_RTOL_FLOOR = 100 * np.finfo(float).eps  # solve_ivp raises a smaller rtol to this, with a warning


def stacked_tolerance(method: str, rtol: float, atol: float, runs: int) -> tuple[float, float]:
    """(rtol, atol) for ``runs`` runs stacked in one solve_ivp call such that every run meets (rtol, atol)
    on its own: with the RMS norm over all B n components, a step passes when sqrt(sum_b e_b^2 / B) <= 1
    (e_b: run b's RMS error at the single-run tolerance, scaled by the weights), which lets one run's e_b
    reach sqrt(B); tolerances scaled by 1/sqrt(B) make it sqrt(sum_b e_b^2) <= 1, so every e_b <= 1.
    The max norm (LSODA) needs no scaling."""
    if method not in RMS_NORM_METHODS or runs == 1:
        return rtol, atol
    s = 1.0 / math.sqrt(runs)
    return rtol * s, atol * s


def stacks(method: str, rtol: float, runs: int) -> list[slice]:
    """The rows of a batch of ``runs`` runs split into stacks small enough that the scaled rtol
    (``stacked_tolerance``) stays above scipy's floor of 100 eps, below which solve_ivp would loosen it.

    Parameters
    ----------
    method : str
        The solve_ivp method; a max-norm one (LSODA) keeps every run in one stack.
    rtol : float
        The runs' relative tolerance.
    runs : int
        B.

    Returns
    -------
    list of slice
        Consecutive rows, as equal in size as they divide.

    Examples
    --------
    >>> from dynmodels import reference
    >>> reference.stacks("DOP853", 1e-12, 5000)  # at rtol = 1e-12, 2029 runs a stack at most
    [slice(0, 1667, None), slice(1667, 3333, None), slice(3333, 5000, None)]
    """
    cap = runs if method not in RMS_NORM_METHODS else max(1, int((rtol / SCIPY_RTOL_FLOOR) ** 2))
    count = -(-runs // cap)
    edges = np.linspace(0, runs, count + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def _segments(u: np.ndarray):
    """(start, stop) step indices of runs of identical rows."""
    change = np.flatnonzero(np.any(u[1:] != u[:-1], axis=1)) + 1
    edges = np.concatenate([[0], change, [len(u)]])
    return zip(edges[:-1], edges[1:])


def _solve(plant, stack: Stack, method, t_eval, Z0, U):
    """solve_ivp on one stack from Z0 (B, n) over t_eval, one stretch of the held inputs U (B, m): the
    integrated coordinates (len(t_eval), B, n)."""
    from scipy.integrate import solve_ivp  # here, not at import: scipy.integrate is half of `import dynmodels`

    B, n = Z0.shape
    by_run, options = method == "LSODA" and B > 1, {}
    if by_run:
        options = {"lband": n - 1, "uband": n - 1}  # block-diagonal Jacobian: a band, run after run
    elif B > 1 and method in ("Radau", "BDF"):
        from scipy.sparse import eye, kron

        options = {"jac_sparsity": kron(np.ones((n, n)), eye(B))}  # component-major: blocks of diagonals
    guard = Guard(plant, stack, method, (float(t_eval[0]), float(t_eval[-1])), by_run)
    y0 = Z0.ravel() if by_run or stack.single else Z0.T.ravel()
    sol = solve_ivp(guard, (t_eval[0], t_eval[-1]), y0, method=method, t_eval=t_eval, args=(stack.columns(U),),
                    rtol=stack.rtol, atol=stack.atol, **options)
    if not sol.success or not np.isfinite(sol.y).all():
        raise _failed(plant, stack, guard, method, sol, stack.columns(U))
    Y = sol.y.T  # (len(t_eval), B n)
    return Y.reshape(len(Y), B, n) if by_run or stack.single else Y.reshape(len(Y), n, B).transpose(0, 2, 1)


def _failed(plant, stack: Stack, guard: Guard, method, sol, U) -> SimulationError:
    """The SimulationError of a solve_ivp call that failed (or returned numbers that are not finite)."""
    if stack.single:
        return SimulationError(f"{plant.name}: {method} integration failed after t = {sol.t[-1]:.6g} s: "
                               f"{sol.message}", float(sol.t[-1]), sol.y[:, -1])
    Z = guard.columns(sol.y[:, -1])
    with np.errstate(all="ignore"):
        rate = np.abs(np.asarray(stack.rhs(sol.t[-1], Z, U), float))
    bad = ~np.isfinite(np.stack([guard.columns(y) for y in sol.y.T])).all(axis=(0, 1))
    if bad.any():
        r, why = int(np.argmax(bad)), "this run's output is not finite"
    else:
        r, why = int(np.argmax(np.where(np.isfinite(rate), rate, -1).max(axis=0))), "this run has the fastest rate"
    return _in_run(SimulationError(
        f"{plant.name}: {method} integration failed after t = {sol.t[-1]:.6g} s (a stack of {stack.size} "
        f"runs; {why}): {sol.message}", float(sol.t[-1]), guard.book(Z, r)), plant, stack.runs[r])


def integrate(plant, x0, t_final, u, dt, t0, *, method="DOP853", rtol=RTOL, atol=ATOL,
              source="reference", coordinates=None, rhs=None) -> Trajectory:
    """Integrate ``rhs`` (default ``plant.f``) with scipy on the held input: one solve_ivp call per
    stretch of equal inputs, restarted wherever the input changes (a feedback u: one call per step).

    One run (x0 (n,)) or a batch (``dynmodels.inputs.prepare_batch``: x0 (B, n), u None, (m,), (N, m),
    (B, N, m) or a vectorised u(t, X) -> (B, m)): the B runs are stacked into one system of B n states
    and integrated by ONE solve_ivp call per stretch (restarted wherever any run's input changes; a
    feedback batch: the law called once per step on the (B, n) states). ``rhs`` and ``coordinates``
    take columns (n, B) (a single run: its state (n,), see ``Stack``).

    ``coordinates(x0)`` returning (to, back, rhs) integrates z = to(x) with z_dot = rhs(t, z, u) instead,
    for plants that must stay in a region (positive populations: z = log x); None integrates x with f.
    ``to`` must be increasing in each component (the state limit is checked on z through it).

    At the same tolerance: scipy's DOP853 (RK45, Radau, BDF) measures the error of a step by the RMS
    over all components, in which one run's error among B would be diluted by sqrt(B); the stack is
    therefore integrated at rtol / sqrt(B) and atol / sqrt(B) (``stacked_tolerance``), so that every run
    meets rtol, atol by itself. (LSODA's norm is the max: it keeps them.) Batches beyond what keeps the
    scaled rtol above scipy's 100 eps (2029 runs at 1e-12) are integrated in several stacks (``stacks``).
    Every run's step is the stack's (the smallest any run needs), so a run is at least as accurate as
    alone; a batch of one is the single run, bit for bit.

    The guards (``Guard``) work on the stack and name the run of a batch: its initial state and every
    state of every evaluation within the limit, f finite, the evaluation budget and the stall counted
    per solve_ivp call (naming the run with the fastest rate), the stiffness up front per run."""
    X0, t, dt, held, batch = _runs(plant, x0, t_final, u, dt, t0)
    _check_x0(plant, X0, float(t[0]), "x0, before integrating", batch)
    B, n = X0.shape
    parts = [Stack(plant, rows, range(B)[rows] if batch else None, X0[rows], method, rtol, atol, coordinates, rhs)
             for rows in stacks(method, rtol, B)]
    z = np.empty((len(t), B, n))
    for s in parts:
        z[0, s.rows] = s.of_columns(np.asarray(s.to(s.columns(X0[s.rows])), float))
    if held.array is not None:
        u_held = held.array
        _integrate_held(plant, parts, method, t, z, held)
    else:
        u_held = _integrate_feedback(plant, parts, method, t, z, held)
    x = _book_states(parts, z, X0, bool(coordinates))
    found = _first_beyond(plant, x.transpose(1, 2, 0))
    if found is not None:
        k, b = found
        raise _of_run(_beyond(plant, x[b, k], float(t[k]), f"{method} output"), plant, b, batch)
    x = _check_runs(plant, t, x, u_held, batch)  # the plant's own bounds (tank levels >= 0)
    meta = {"dt": dt, "integrator": method, "rtol": rtol, "atol": atol}
    if batch:
        meta.update(batch=B, stacked_rtol=min(s.rtol for s in parts), stacked_atol=min(s.atol for s in parts))
    return _result(plant, t, x, u_held, source, {**meta, **_params(plant)}, batch)


def _integrate_held(plant, parts, method, t, z, held) -> None:
    """The open-loop runs (``held.array`` (B, N, m)) into z (N+1, B, n), z[0] given: the stiffness
    check, then one solve_ivp per stack and stretch of equal inputs of all runs."""
    u_held = held.array
    B, N, m = u_held.shape
    segments = list(_segments(u_held.transpose(1, 0, 2).reshape(N, B * m))) if N else []
    longest = max((t[b] - t[a] for a, b in segments), default=0.0)
    for s in parts:
        check_stiffness(plant, s, method, t[0], z[0, s.rows], held.first()[s.rows], longest)
    for a, b in segments:
        for s in parts:
            z[a + 1:b + 1, s.rows] = _solve(plant, s, method, t[a:b + 1], z[a, s.rows], u_held[s.rows, a])[1:]


def _integrate_feedback(plant, parts, method, t, z, held) -> np.ndarray:
    """The feedback runs into z (N+1, B, n), z[0] given: the law called once per step on the book
    states of all runs, then one solve_ivp per stack over the step. Returns the held inputs (B, N, m)."""
    N, B, n = len(t) - 1, z.shape[1], z.shape[2]
    u_held = np.empty((B, N, len(plant.inputs)))
    # a feedback law is not called before the run (it may keep state): the stiffness at u = 0
    for s in parts:
        check_stiffness(plant, s, method, t[0], z[0, s.rows], held.first()[s.rows], float(np.diff(t).max()))
    X = np.empty((B, n))
    for k in range(N):
        for s in parts:
            X[s.rows] = z[k, s.rows] if s.back is _identity else s.of_columns(
                np.asarray(s.back(s.columns(z[k, s.rows])), float))
        u_held[:, k] = held.at(k, t[k], X)
        for s in parts:
            z[k + 1, s.rows] = _solve(plant, s, method, t[k:k + 2], z[k, s.rows], u_held[s.rows, k])[-1]
    return u_held


def _book_states(parts, z, X0, coordinates: bool) -> np.ndarray:
    """The book states (B, N+1, n) of the integrated coordinates z (N+1, B, n); x[:, 0] is X0 itself
    (back(to(x0)) may differ from x0 in the last bit; the identity axiom wants x0 itself)."""
    x = z
    if coordinates:
        x = np.empty_like(z)
        with np.errstate(over="ignore"):
            for s in parts:
                if s.single:  # the state (n,) a row: back of every sample at once, each row its own bits
                    x[:, s.rows] = np.asarray(s.back(z[:, 0]), float)[:, None]
                else:
                    x[:, s.rows] = np.asarray(s.back(z[:, s.rows].transpose(0, 2, 1)), float).transpose(0, 2, 1)
    x = np.ascontiguousarray(x.transpose(1, 0, 2))  # (B, N+1, n)
    x[:, 0] = X0
    return x


# --- closed forms -------------------------------------------------------------------------------------

def _columns(X: np.ndarray, batch: bool) -> np.ndarray:
    """The runs' states or inputs (B, k) as a plant's closed form takes them: columns (k, B), or a single
    run's (k,) itself."""
    return np.ascontiguousarray(X.T) if batch else X[0]


def stepwise(plant, x0, t_final, u, dt, t0) -> Trajectory:
    """The closed form: ``plant.exact_step(x, u, h)`` from sample to sample on the held input, for one
    run or a batch (the states of all runs as columns (n, B) at once, which gives each run the bits of
    its single run: the closed forms are elementwise); a state beyond the plant's state limit (or inf)
    raises SimulationError instead of being returned."""
    X0, t, dt, held, batch = _runs(plant, x0, t_final, u, dt, t0)
    _check_x0(plant, X0, float(t[0]), "x0", batch)
    B, n = X0.shape
    N, m = len(t) - 1, len(plant.inputs)
    x = np.empty((N + 1, n, B))
    u_held = np.empty((B, N, m))
    x[0] = X0.T
    for k in range(N):
        uk = held.at(k, t[k], x[k].T)
        u_held[:, k] = uk
        with np.errstate(over="ignore", invalid="ignore"):
            step = plant.exact_step(_columns(x[k].T, batch), _columns(uk, batch), t[k + 1] - t[k])
        x[k + 1] = step if batch else np.asarray(step)[:, None]
        found = _first_beyond(plant, x[k:k + 2])
        if found is not None:
            raise _blow_up(plant, "the closed form", t, x, k + 1, found[1], batch)
    x = _check_runs(plant, t, np.ascontiguousarray(x.transpose(2, 0, 1)), u_held, batch)
    return _result(plant, t, x, u_held, "closed form", _closed_meta(plant, dt, "closed form", B, batch), batch)


# --- linear plants: the exact zero-order hold ----------------------------------------------------------

ZOH = "zero-order hold (expm)"  # meta["integrator"] of a linear plant's reference
ZOH_CACHE = 1024  # step lengths kept per plant (a run's grid has ~15 distinct ones: t0 + k dt rounds)


# per plant instance: its (A, B, c) and (Ad, Bd, cd) per step length; kept here, not on the plant, and
# dropped with the plant
_HOLD_CACHES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _hold_cache(plant) -> dict:
    return _HOLD_CACHES.setdefault(plant, {"steps": {}})


def affine(plant) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, c) of a linear plant's book ODE x_dot = f(x, u) = A x + B u + c (``Plant.linear``: f affine
    in (x, u) and independent of t), read off f exactly: c = f(0, 0), column i of A = f(e_i, 0) - c and
    column j of B = f(0, e_j) - c. f is affine, so there is no differencing error, only the rounding of
    each coefficient's expression in f. One vectorised call of f on those 1 + n + m columns; cached."""
    cache = _hold_cache(plant)
    if "abc" not in cache:
        n, m = len(plant.states), len(plant.inputs)
        X, U = np.zeros((n, 1 + n + m)), np.zeros((m, 1 + n + m))
        X[:, 1:1 + n], U[:, 1 + n:] = np.eye(n), np.eye(m)
        F = np.asarray(plant.f(0.0, X, U), float).reshape(n, 1 + n + m)
        c = F[:, 0].copy()
        cache["abc"] = (F[:, 1:1 + n] - c[:, None], F[:, 1 + n:] - c[:, None], c)
    return cache["abc"]


def zoh_matrices(plant, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Ad, Bd, cd) with x(t + h) = Ad x(t) + Bd u + cd exactly while u is held: one matrix exponential
    of the augmented [[A, B, c], [0, 0, 0]] h (Van Loan's block form of the variation-of-constants
    integral), cached per plant instance and step length h."""
    cache = _hold_cache(plant)["steps"]
    h = float(h)
    if h not in cache:
        from scipy.linalg import expm

        if len(cache) >= ZOH_CACHE:
            cache.clear()
        A, B, c = affine(plant)
        n, m = B.shape
        M = np.zeros((n + m + 1, n + m + 1))
        M[:n, :n], M[:n, n:n + m], M[:n, n + m] = A * h, B * h, c * h
        E = expm(M)
        cache[h] = (E[:n, :n].copy(), E[:n, n:n + m].copy(), E[:n, n + m].copy())
    return cache[h]


def _hold_runs(plant, X0: np.ndarray, t: np.ndarray, U=None, at=None, batch: bool = False):
    """x (B, N+1, n) and u (B, N, m) of B runs of the zero-order hold from X0 (B, n): on the inputs U
    (B, N, m), or on at(k, t_k, X (B, n)) -> (B, m) (feedback, called once per step for all runs).

    Each step is x_{k+1} = Ad x_k + (cd + Bd u_k) in columns (n, B), as sums of products of a matrix
    column and a state row in a fixed order (no BLAS kernel whose rounding depends on B): a run's numbers
    are the same bits whatever the batch around it, and an open-loop input gives the bits of a feedback
    law returning the same values."""
    B, n = X0.shape
    N, m = len(t) - 1, len(plant.inputs)
    steps, which = np.unique(np.diff(t), return_inverse=True)
    mats = [zoh_matrices(plant, h) for h in steps]
    a_cols = [[Ad[:, j:j + 1] for j in range(n)] for Ad, _, _ in mats]
    x = np.empty((N + 1, n, B))
    x[0] = X0.T
    u_held = U if U is not None else np.empty((B, N, m))
    block = 1024  # the steps whose held terms cd + Bd u are formed at once (bounded memory)
    with np.errstate(over="ignore", invalid="ignore"):
        for k0 in range(0, N, block):
            ks = range(k0, min(k0 + block, N))
            if U is not None:  # cd + Bd u of the whole block in one go
                Bd = np.stack([mats[i][1] for i in which[ks.start:ks.stop]])  # (K, n, m)
                W = np.stack([mats[i][2] for i in which[ks.start:ks.stop]])[:, :, None] * np.ones(B)
                Ut = U[:, ks.start:ks.stop].transpose(1, 2, 0)  # (K, m, B)
                for j in range(m):
                    W += Bd[:, :, j:j + 1] * Ut[:, j:j + 1]
            for k in ks:
                if U is None:
                    if k and _first_beyond(plant, x[k:k + 1]) is not None:
                        break  # the law never sees a state beyond the limit: reported below
                    uk = at(k, t[k], x[k].T)
                    u_held[:, k] = uk
                    _, Bd_k, cd_k = mats[which[k]]
                    w = cd_k[:, None] * np.ones(B)
                    for j in range(m):
                        w += Bd_k[:, j:j + 1] * uk[:, j]
                else:
                    w = W[k - k0]
                a, xk = a_cols[which[k]], x[k]
                nxt = a[0] * xk[0]
                for j in range(1, n):
                    nxt += a[j] * xk[j]
                nxt += w
                x[k + 1] = nxt
            else:
                continue
            x[k + 1:] = np.nan  # stopped before step k: mark what was not computed
            break
    found = _first_beyond(plant, x)
    if found is not None:
        raise _blow_up(plant, "the zero-order hold (the linear ODE's exact solution)", t, x, *found, batch)
    return np.ascontiguousarray(x.transpose(2, 0, 1)), u_held


def hold(plant, x0, t_final, u, dt, t0) -> Trajectory:
    """The reference of a linear plant (``Plant.linear``): the book's x_dot = A x + B u + c solved exactly
    from sample to sample on the held input, x_{k+1} = Ad x_k + Bd u_k + cd (``zoh_matrices``), a feedback
    u(t, x) evaluated on that state at the start of each step; for one run or a batch, stepped together
    as array operations, each run bit for bit its single run (``_hold_runs``). A state beyond the plant's
    state limit raises SimulationError, as ``stepwise`` does."""
    X0, t, dt, held, batch = _runs(plant, x0, t_final, u, dt, t0)
    _check_x0(plant, X0, float(t[0]), "x0", batch)
    x, u_held = _hold_runs(plant, X0, t, U=held.array, at=held.at, batch=batch)
    x = _check_runs(plant, t, x, u_held, batch)  # the plant's own bounds
    return _result(plant, t, x, u_held, "closed form", _closed_meta(plant, dt, ZOH, len(X0), batch), batch)
