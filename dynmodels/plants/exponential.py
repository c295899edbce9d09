"""Exponential (Malthusian) population growth, Zak, *Systems and Control*, Section 1.7.5, eqs. (1.80)-(1.81).

Equations
A population x grows at a rate proportional to itself, (1.80), and from x(0) = x0 the solution is (1.81):

    x_dot = r x,    x(t) = e^{r t} x0

In the form x_dot = x g(x) of dynmodels.population, the per-capita rate is g(x) = r (``growth``).

Parameters
    r = 0.71 1/yr: growth rate (r < 0: a decay); chosen: the intrinsic growth rate of the Pacific halibut
        that the ``logistic`` plant uses (Boyce & DiPrima, *Elementary Differential Equations*, Sec. 2.5)
The book gives no number for r. With this one the plant is the logistic one without crowding
(K -> infinity). Any r is allowed (r < 0 is a decay); x0 is one unit of population, t in years, and the
default run of 5 yr grows x about 35 times (e^{3.55}).

Simulation
``simulate`` integrates in log coordinates (dynmodels.population: z = log x, z_dot = r) with scipy LSODA
(rtol 1e-10, atol 1e-12); the reference is the closed form (1.81) (``exact_step``). A fast growth
(r = 200 over the default 5 yr would reach e^1000) raises SimulationError when x passes the state limit
1e150 (Plant.state_limit), in ``simulate`` and in the closed form alike, instead of returning inf.

Checks
The generic trajectory check (1e-6, absolute) against the closed form. Its own check, decay to near 0:
the absolute check cannot see a population near 0, so a decay at -|r| (-1 when r = 0) over 10 t_final,
50 yr, down to e^{-35.5} ~ 4e-16 of x0 by default, must stay positive and exact relative to x
(|ln(x / x0 e^{r t})| <= 1e-9, which log coordinates make possible), and x0 = 0 must stay exactly 0. The
state box, 40, serves the soak and fuzz tests (``sample`` draws x in [0, 40]: populations are >= 0).
"""

import numpy as np

from ..checkspec import CheckResult
from ..drawspec import DrawSpec
from ..namespace import array_namespace
from ..params import Param
from ..population import Population, PopulationCheck


class Exponential(Population):
    """Exponential (Malthusian) population growth: Zak, *Systems and Control*, Section 1.7.5.

    Its equations, parameters, simulation and checks: the docstring of ``dynmodels.plants.exponential``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "exponential"
    title = "exponential (Malthusian) population growth"
    section = "Section 1.7.5"
    equations = "(1.80)-(1.81)"
    states = ("x",)
    inputs = ()
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "x": ("1", "population in units of the default x0 (one unit); 0 none (it stays 0); never negative"),
    }
    parameters = (
        Param("r", 0.71, "1/yr", "growth rate (r < 0: decay)", range="real",
              source="chosen: the halibut's intrinsic rate, as in the logistic plant "
                     "(Boyce & DiPrima, Sec. 2.5)"),
    )
    default_x0 = (1.0,)
    linear = True  # (1.80): x_dot = r x
    t_final = 5.0  # x grows e^{3.55} ~ 35 times

    def growth(self, x):
        r = self.params["r"]
        return array_namespace(x).full_like(x, r)  # (1.80): x_dot = r x, so g(x) = r

    def exact_step(self, x, u, h):
        return x * np.exp(self.params["r"] * h)


class ExponentialDrawSpec(DrawSpec):
    """What the exponential animated plot draws (dynmodels.drawspec): drawing only."""

    plant_class = Exponential
    # Four time constants 1/r (5.7 yr with the default r, a year a second): x grows e^4 ~ 55 times.
    @property
    def video_seconds(self) -> float:
        return float(np.ceil(4.0 / self.plant.params["r"] * 10) / 10)  # to 0.1 yr, up

    curve_names = {"x": "population"}


class ExponentialCheck(PopulationCheck):
    """How the cross-check exercises the exponential plant (dynmodels.checkspec)."""

    plant_class = Exponential
    state_box = (40.0,)

    def extra_checks(self):
        return [_decay_check(self.plant)]


def _decay_check(plant):
    """The absolute trajectory check cannot see a population near 0: a decay at -|r| over 10 t_final
    (to e^{-35.5} ~ 4e-16 of x0 by default) must stay positive and relatively exact in log coordinates,
    and x0 = 0 must stay exactly 0."""
    decay = type(plant)(None, r=-abs(plant.params["r"]) or -1.0)
    t_final = 10 * plant.t_final
    run = decay.simulate(x0=plant.x0, t_final=t_final)
    exact = plant.x0[0] * np.exp(decay.params["r"] * (run.t - run.t[0]))
    positive = bool((run.x > 0).all())
    err = float(np.abs(np.log(run["x"] / exact)).max()) if positive else float("inf")
    zero = bool((decay.simulate(x0=[0.0], t_final=plant.t_final).x == 0).all())
    tol = 1e-9
    return CheckResult(plant.name, "decay to near 0", "(1.81)", err, tol, err <= tol and zero, None,
                       f"r = {decay.params['r']:g} over {t_final:g}: x falls to {run['x'][-1]:.3e}, "
                       f"max |ln(x / x0 e^(r t))| {err:.2e}; x0 = 0 stays 0: {zero}")
