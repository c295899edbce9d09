"""The cross-check: MuJoCo against the book's equations, one function shared by the tests and the CLI.

For every MuJoCo plant:

- ``derivatives``: MuJoCo's x_dot (mj_forward's qacc and act_dot through the state map) against the
  book's f(t, x, u) at random states and inputs; error relative to each component's largest value.
  Where the MuJoCo multibody is richer than the book's design model (the governor), the generic checks
  compare it with its exact equations of motion (``f_truth``), and the plant's own checks show the
  difference from the book's.
- ``trajectory``: ``simulate`` (MuJoCo, RK4 at the model's step) against ``reference`` (scipy DOP853,
  rtol = atol = 1e-12; for a linear plant the exact zero-order hold through the matrix exponential) over
  the plant's check run; max absolute state error.
- ``convergence``: the error at dt, dt/2, dt/4 against one reference; the measured order is the slope of
  log2(error), which must be within +-0.3 of the integrator's order (RK4: 4, semi-implicit Euler: 1).
- ``energy``: the book's K + U along a MuJoCo run with u = 0 and the dissipation removed (the spec's
  ``energy_preset``); max drift relative to the initial energy.
- the plant's own ``extra_checks`` (the cart-pole's stick transition, say).

Every setting (boxes, check run, tolerances) and the extra checks come from the plant's CheckSpec, which
its module defines beside the plant class (``dynmodels.checkspec``).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict

import numpy as np

from . import sim
from .checkspec import CheckResult, CheckSpec, spec, spec_class
from .plant import MujocoPlant, Plant

__all__ = ["CheckResult", "CheckSpec", "spec", "spec_class", "cross_check", "derivatives", "trajectory", "convergence",
           "energy", "table", "to_json"]

ORDER_TOL = 0.3
ORDERS = {"rk4": 4.0, "euler": 1.0}


def derivatives(plant, n: int = 128, seed: int = 0) -> CheckResult:
    cs = spec(plant)
    rng = np.random.default_rng(seed)
    xs, us = cs.sample(rng, n)
    book = np.array([plant.f_truth(0.0, x, u) for x, u in zip(xs, us)])
    mj = np.array([sim.mujoco_rhs(plant, x, u) for x, u in zip(xs, us)])
    scale = np.abs(book).max(axis=0)
    scale[scale == 0] = 1.0
    rel = np.abs(mj - book) / scale
    worst = np.unravel_index(np.argmax(rel), rel.shape)
    err = float(rel.max())
    return CheckResult(plant.name, "derivatives", plant.equations, err, cs.derivative_tol,
                       err <= cs.derivative_tol, None,
                       f"{n} random states; worst: {plant.states[worst[1]]}_dot")


def trajectory(plant) -> CheckResult:
    cs = spec(plant)
    x0, u = cs.x0(), cs.input(plant.grid())
    mj = plant.simulate(x0=x0, t_final=plant.t_final, u=u)
    ref = plant.reference(x0=x0, t_final=plant.t_final, u=u, model="truth")
    diff = np.abs(mj.x - ref.x)
    err = float(diff.max())
    k, i = np.unravel_index(np.argmax(diff), diff.shape)
    how = f"{mj.meta['integrator']} vs {ref.meta['integrator']}, dt={plant.dt:g} s over {plant.t_final:g} s"
    return CheckResult(plant.name, "trajectory", plant.equations, err, cs.trajectory_tol,
                       err <= cs.trajectory_tol, None,
                       f"{how}; worst: {plant.states[i]} at t={mj.t[k]:.3g} s; "
                       f"max |x| {np.abs(ref.x).max(axis=0).round(3).tolist()}")


def convergence(plant, integrator: str = "rk4") -> CheckResult:
    cs = spec(plant)
    dt = cs.convergence_dt[integrator]
    t_final = cs.convergence_t_final
    x0, u = cs.x0(), cs.convergence_input()
    ref = plant.reference(x0=x0, t_final=t_final, u=u, dt=dt / 4, model="truth")
    errors = []
    for level in (1, 2, 4):
        run = plant.simulate(x0=x0, t_final=t_final, u=u, dt=dt / level, integrator=integrator)
        errors.append(float(np.abs(run.x - ref.x[::4 // level]).max()))
    expected = ORDERS[integrator]
    if min(errors) == 0:  # a run at rest measures nothing: a failure, not an order
        return CheckResult(plant.name, f"order {integrator.upper()}", plant.equations, 0.0, ORDER_TOL, False,
                           float("nan"), "zero error at every dt: the check run does not move", expected)
    pair = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    order = sum(pair) / 2
    passed = abs(order - expected) <= ORDER_TOL and all(abs(p - expected) <= 2 * ORDER_TOL for p in pair)
    return CheckResult(plant.name, f"order {integrator.upper()}", plant.equations, errors[-1], ORDER_TOL,
                       passed, order,
                       f"dt {dt:g}, {dt / 2:g}, {dt / 4:g} s over {t_final:g} s: errors "
                       + ", ".join(f"{e:.3e}" for e in errors) + " (orders "
                       + ", ".join(f"{p:.2f}" for p in pair) + ")", expected)


def energy(plant) -> CheckResult | None:
    if type(plant).energy is Plant.energy:  # this plant defines no energy
        return None
    cs = spec(plant)
    params = dict(plant.params)
    if cs.energy_preset is not None:
        params.update(plant.presets[cs.energy_preset])
    conservative = type(plant)(None, **params)
    run = conservative.simulate(x0=cs.x0(), t_final=plant.t_final)
    e = np.array([conservative.energy(x) for x in run.x])
    drift = float(np.abs(e - e[0]).max() / abs(e[0]))
    return CheckResult(plant.name, "energy", plant.equations, drift, cs.energy_tol,
                       drift <= cs.energy_tol, None,
                       f"u = 0, {cs.energy_preset or 'default parameters'}, E0 = {e[0]:.6g} J, "
                       f"RK4 dt={plant.dt:g} s over {plant.t_final:g} s")


def cross_check(plant) -> list[CheckResult]:
    """Every check that applies to ``plant``, MuJoCo against the book's equations: the one function that
    ``dynmodels check`` and the tests call.

    A MuJoCo plant gets ``derivatives`` (128 random states and inputs, tolerance 1e-9 relative),
    ``trajectory`` (against ``reference``, tolerance 1e-6), ``order RK4`` and ``order EULER`` (within
    +-0.3 of 4 and 1), ``energy`` where the plant defines one, and its own ``extra_checks``; a scipy plant
    (``OdePlant``) the trajectory against its closed form or tight reference, and its own checks. The
    settings (boxes, check run, tolerances) come from the plant's ``CheckSpec``.

    Parameters
    ----------
    plant : Plant
        A loaded plant (``dynmodels.load``), with any preset or parameters.

    Returns
    -------
    list of CheckResult
        One a check, in the order above: ``plant``, ``check``, ``error``, ``tolerance``, ``passed``, and
        ``order`` (with ``expected_order``) for the order checks.

    Raises
    ------
    LookupError
        The plant's class has no CheckSpec beside it (``dynmodels.checkspec.spec``).
    SimulationError
        A check run that is not the physics (a too-coarse step, say), naming the time and state.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import check
    >>> results = check.cross_check(dynmodels.load("mass_spring_damper"))
    >>> [r.check for r in results]
    ['derivatives', 'trajectory', 'order RK4', 'order EULER', 'energy']
    >>> all(r.passed for r in results)
    True
    """
    extra = list(spec(plant).extra_checks())
    if not isinstance(plant, MujocoPlant):
        return [trajectory(plant)] + extra
    results = [derivatives(plant), trajectory(plant), convergence(plant, "rk4"), convergence(plant, "euler")]
    e = energy(plant)
    return results + ([e] if e else []) + extra


def table(results: list[CheckResult]) -> str:
    """The results as the aligned text table ``dynmodels check`` prints.

    Parameters
    ----------
    results : list of CheckResult
        From ``cross_check``, of one plant or several.

    Returns
    -------
    str
        A header, a rule and one line a result (plant, equation, check, max error, tolerance, order,
        pass or FAIL).

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import check
    >>> print(check.table(check.cross_check(dynmodels.load("first_order"))).splitlines()[0])
    plant        equation  check       max error  tolerance  order  result
    """
    head = ("plant", "equation", "check", "max error", "tolerance", "order", "result")
    rows = [head]
    for r in results:
        tol = (f"+-{r.tolerance:g} of {r.expected_order:g}" if r.expected_order is not None
               else "-" if math.isnan(r.tolerance) else f"{r.tolerance:.0e}")
        error = f"{r.error:.3g}" if math.isnan(r.tolerance) else f"{r.error:.2e}"
        rows.append((r.plant, r.equation, r.check, error, tol,
                     "" if r.order is None else f"{r.order:.2f}", "pass" if r.passed else "FAIL"))
    widths = [max(len(row[i]) for row in rows) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def to_json(results: list[CheckResult]) -> str:
    """The results as JSON (``dynmodels check --json``): a list of objects with the fields of
    ``CheckResult``; a number that is not finite (a NaN tolerance) is null.

    Parameters
    ----------
    results : list of CheckResult
        From ``cross_check``.

    Returns
    -------
    str
        The JSON text, indented.

    Examples
    --------
    >>> import json, dynmodels
    >>> from dynmodels import check
    >>> json.loads(check.to_json(check.cross_check(dynmodels.load("first_order"))))[0]["check"]
    'trajectory'
    """
    def clean(v):
        return None if isinstance(v, float) and not math.isfinite(v) else v
    return json.dumps([{k: clean(v) for k, v in asdict(r).items()} for r in results], indent=2)
