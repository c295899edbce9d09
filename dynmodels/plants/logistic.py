"""Logistic (Verhulst) population growth, Zak, *Systems and Control*, Section 1.7.5, eqs. (1.82)-(1.83).

Equations
The growth rate r falls linearly with the population and turns negative above the carrying capacity K,
(1.82); with c = r/K this is the Verhulst, or logistic, equation (1.83):

    x_dot = r (1 - x/K) x = (r - c x) x,    c = r/K
    x(t) = K x0 / (x0 + (K - x0) e^{-r t})

Every solution from x0 > 0 tends to K; x = 0 and x = K are the equilibria. In the form x_dot = x g(x)
of dynmodels.population, g(x) = r (1 - x/K) (``growth``).

Parameters
The book gives no numbers. The defaults are the Pacific halibut of Boyce & DiPrima, *Elementary
Differential Equations*, Section 2.5 (the book Zak cites for these models):
    r = 0.71 1/yr: intrinsic growth rate; Boyce & DiPrima, Sec. 2.5 (Pacific halibut)
    K = 80.5 (1e6 kg): carrying capacity (saturation level), their 80.5e6 kg; Boyce & DiPrima, Sec. 2.5
The state is the biomass in units of 1e6 kg, so K = 80.5, and x0 = K/4 as in their example (which finds
x(2 yr) = 0.5797 K).

Simulation
``simulate`` integrates in log coordinates (dynmodels.population) with scipy LSODA (rtol 1e-10,
atol 1e-12) over 10 yr by default; the reference is the closed form (``exact_step``).

Checks
The generic trajectory check (1e-6) against the closed form. Its own check, approach to K: from below
(K/4) and from above (2 K), simulate over 40 / r reaches K monotonically, up to the solver's noise at K
(steps back below 1e-9 K); there the closed form is within 3 K e^{-40} ~ 1e-17 K of K, and the tolerance
is 1e-8 K, relative to K so that the check means the same for any carrying capacity. The state box,
2 K, serves the soak and fuzz tests (``sample`` draws x in [0, 2 K]: populations are >= 0).
"""

import numpy as np

from ..checkspec import CheckResult
from ..drawspec import DrawSpec
from ..params import Param
from ..population import Population, PopulationCheck

HALIBUT = "Boyce & DiPrima, Elementary Differential Equations, Sec. 2.5 (Pacific halibut)"


class Logistic(Population):
    """Logistic (Verhulst) population growth: Zak, *Systems and Control*, Section 1.7.5.

    Its equations, parameters, simulation and checks: the docstring of ``dynmodels.plants.logistic``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "logistic"
    title = "logistic (Verhulst) population growth"
    section = "Section 1.7.5"
    equations = "(1.82)-(1.83)"
    states = ("x",)
    inputs = ()
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "x": ("1e6 kg", "biomass; 0 none (it stays 0); never negative; it tends to the carrying capacity K"),
    }
    parameters = (
        Param("r", 0.71, "1/yr", "intrinsic growth rate", source=HALIBUT),
        Param("K", 80.5, "1e6 kg", "carrying capacity (saturation level)", source=HALIBUT),
    )
    default_x0 = (80.5 / 4,)
    t_final = 10.0

    def growth(self, x):
        r, K = self.params["r"], self.params["K"]
        return r * (1.0 - x / K)  # (1.82): x_dot = r (1 - x/K) x

    def exact_step(self, x, u, h):
        r, K = self.params["r"], self.params["K"]
        return K * x / (x + (K - x) * np.exp(-r * h))


class LogisticDrawSpec(DrawSpec):
    """What the logistic animated plot draws (dynmodels.drawspec): drawing only."""

    plant_class = Logistic
    # Seven time constants 1/r (9.9 yr with the halibut's r): from K/4 the closed form is then within
    # 3 e^-7 ~ 0.3 % of K.
    @property
    def video_seconds(self) -> float:
        return float(np.ceil(7.0 / self.plant.params["r"] * 10) / 10)  # to 0.1 yr, up

    video_speed = 1.25  # 9.9 yr in 7.9 s of video
    curve_names = {"x": "biomass"}

    def reference_lines(self, traj):
        """The carrying capacity K, where every positive run ends."""
        return [(f"carrying capacity K = {self.plant.params['K']:g}", {"x": self.plant.params["K"]})]


class LogisticCheck(PopulationCheck):
    """How the cross-check exercises the logistic plant (dynmodels.checkspec)."""

    plant_class = Logistic
    state_box = (2 * 80.5,)

    def extra_checks(self):
        return [_approach_to_k(self.plant)]


def _approach_to_k(plant):
    """From below (K/4) and above (2 K), simulate reaches K monotonically: after 40 / r the closed form
    is within 3 K e^{-40} ~ 1e-17 K of it. Monotone up to the solver's noise at K (steps back < 1e-9 K)."""
    K, r = plant.params["K"], plant.params["r"]
    t_final = round(40.0 / r, 1)
    errors, monotone = [], True
    for x0 in (K / 4, 2 * K):
        x = plant.simulate(x0=[x0], t_final=t_final)["x"]
        errors.append(abs(x[-1] - K))
        monotone &= bool(np.all(np.diff(x) * np.sign(K - x0) >= -1e-9 * K))
    err = max(errors)
    tol = 1e-8 * K  # relative to K, so the check means the same for any carrying capacity
    return CheckResult(plant.name, "approach to K", "(1.82)", float(err), tol, err <= tol and monotone, None,
                       f"x0 = K/4 and 2K over {t_final:g} yr: |x - K| = {errors[0]:.2e}, {errors[1]:.2e} "
                       f"(K = {K:g}); monotone: {monotone}")
