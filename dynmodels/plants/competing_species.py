"""Two species competing for one resource, Zak, *Systems and Control*, Section 1.7.5, eqs. (1.84)-(1.86).

Equations
Each species alone grows logistically to its saturation level r_i / c_i, x_i_dot = (r_i - c_i x_i) x_i
(1.84); when both are present, each lowers the other's growth rate in proportion to its own population
(a1, a2), (1.85)-(1.86):

    x1_dot = (r1 - c1 x1 - a1 x2) x1
    x2_dot = (r2 - c2 x2 - a2 x1) x2

In the form x_dot = x g(x) of dynmodels.population, g is the bracket (``growth``). Besides 0 and the
single-species levels (r1/c1, 0), (0, r2/c2), the species coexist at the solution of c1 x1 + a1 x2 = r1,
a2 x1 + c2 x2 = r2 (``coexistence``), which attracts every state with both species present when it is
positive and c1 c2 > a1 a2 (competition between the species weaker than within each).

Parameters
The book gives no numbers. The defaults are the coexistence example of Boyce & DiPrima, *Elementary
Differential Equations*, Section 9.4 (the section Zak recommends for these equations):
    r1 = 1: growth rate of species 1 alone (it saturates at r1/c1); Boyce & DiPrima, Sec. 9.4
    r2 = 0.75: growth rate of species 2 alone (it saturates at r2/c2); Boyce & DiPrima, Sec. 9.4
    c1 = 1: crowding of species 1 by itself; Boyce & DiPrima, Sec. 9.4
    c2 = 1: crowding of species 2 by itself; Boyce & DiPrima, Sec. 9.4
    a1 = 1: how much species 2 lowers the growth of species 1 (0: the noninteracting (1.84));
        Boyce & DiPrima, Sec. 9.4
    a2 = 0.5: how much species 1 lowers the growth of species 2; Boyce & DiPrima, Sec. 9.4
So the species coexist at (0.5, 0.5), a stable node with the eigenvalues -1/2 +- sqrt(2)/4 (time
constants 6.8 and 1.2). Populations and time are in their scaled units. x0 = (0.1, 0.9) is chosen:
species 2 is ahead at first, and species 1 still catches up to 0.5.

Simulation
``simulate`` integrates in log coordinates (dynmodels.population) with scipy LSODA (rtol 1e-10,
atol 1e-12). There is no closed form: the reference is scipy DOP853 at rtol = atol = 1e-12 on the book's
equations.

Checks
The generic trajectory check (1e-6) against the reference. Its own checks:
- coexistence (only where a stable coexistence equilibrium exists): simulate from the check's x0 over 40
  slow time constants approaches the analytic equilibrium within 1e-9 of its size (e^{-40} leaves 4e-18 of
  the start: what remains is the solver's);
- x2 = 0 boundary (1.84): species 2 absent stays exactly 0, and species 1 is then logistic with K = r1/c1:
  from 0.1 K over t_final, within 1e-6 of the closed form.
The state box, 1.5 for each species, serves the soak and fuzz tests (``sample`` draws x in [0, 1.5]:
populations are >= 0).
"""

import numpy as np

from ..checkspec import CheckResult
from ..drawspec import DrawSpec
from ..namespace import array_namespace, stack
from ..params import Param
from ..population import Population, PopulationCheck

BD = "Boyce & DiPrima, Elementary Differential Equations, Sec. 9.4 (a coexistence example)"


class CompetingSpecies(Population):
    """Two competing species: Zak, *Systems and Control*, Section 1.7.5.

    Its equations, parameters, simulation and checks: the docstring of ``dynmodels.plants.competing_species``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "competing_species"
    title = "two competing species"
    section = "Section 1.7.5"
    equations = "(1.85)-(1.86)"
    states = ("x1", "x2")
    inputs = ()
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "x1": ("1", "species 1's population in scaled units (alone it levels off at r1/c1); 0 absent; never "
                    "negative"),
        "x2": ("1", "species 2's population in scaled units (alone it levels off at r2/c2); 0 absent; never "
                    "negative"),
    }
    parameters = (
        Param("r1", 1.0, "1/time", "growth rate of species 1 alone (saturates at r1/c1)", source=BD),
        Param("r2", 0.75, "1/time", "growth rate of species 2 alone (saturates at r2/c2)", source=BD),
        Param("c1", 1.0, "1/(time population)", "crowding of species 1 by itself", source=BD),
        Param("c2", 1.0, "1/(time population)", "crowding of species 2 by itself", source=BD),
        Param("a1", 1.0, "1/(time population)", "how much species 2 lowers the growth of species 1",
              range="nonnegative", source=BD),  # 0: the noninteracting species of (1.84)
        Param("a2", 0.5, "1/(time population)", "how much species 1 lowers the growth of species 2",
              range="nonnegative", source=BD),
    )
    default_x0 = (0.1, 0.9)  # chosen: species 2 ahead at first, species 1 still catches up to 0.5
    t_final = 20.0

    def growth(self, x):
        xp = array_namespace(x)  # numpy, or jax.numpy (dynmodels.autodiff)
        r1, r2, c1, c2, a1, a2 = (self.params[k] for k in ("r1", "r2", "c1", "c2", "a1", "a2"))
        x1, x2 = x
        g1 = r1 - c1 * x1 - a1 * x2  # (1.85): x1_dot = (r1 - c1 x1 - a1 x2) x1
        g2 = r2 - c2 * x2 - a2 * x1  # (1.86): x2_dot = (r2 - c2 x2 - a2 x1) x2
        return stack(xp, [g1, g2])

    def coexistence(self) -> np.ndarray | None:
        """The equilibrium with both species present if it exists and is stable (c1 c2 > a1 a2), else None."""
        p = self.params
        M = np.array([[p["c1"], p["a1"]], [p["a2"], p["c2"]]])
        if p["c1"] * p["c2"] <= p["a1"] * p["a2"]:
            return None
        x = np.linalg.solve(M, [p["r1"], p["r2"]])
        return x if (x > 0).all() else None


def _slow_time(plant) -> float:
    """The slow time constant of the approach to coexistence (6.8 with the defaults): 1/|Re lambda| of the
    Jacobian diag(x*) [[-c1, -a1], [-a2, -c2]] of x_dot = x g(x) at the equilibrium x*, where g(x*) = 0."""
    p, xs = plant.params, plant.coexistence()
    J = np.diag(xs) @ -np.array([[p["c1"], p["a1"]], [p["a2"], p["c2"]]])
    return float(1.0 / np.abs(np.linalg.eigvals(J).real).min())


class CompetingSpeciesDrawSpec(DrawSpec):
    """What the competing species' animated plot draws (dynmodels.drawspec): drawing only."""

    plant_class = CompetingSpecies
    # Five slow time constants (5 x 6.8 with the defaults): the species end within e^-5 ~ 0.7 % of the way
    # from their start to the coexistence equilibrium.
    @property
    def video_seconds(self) -> float:
        return float(np.ceil(5 * _slow_time(self.plant) * 10) / 10)  # to 0.1, up

    video_speed = 5.0  # 34.2 in 6.8 s of video
    curve_names = {"x1": "species 1", "x2": "species 2"}

    def reference_lines(self, traj):
        """The equilibrium the run approaches: coexistence where it is stable, else the single species'
        level (r1/c1, 0) or (0, r2/c2) nearer the run's end (the winner)."""
        xs = self.plant.coexistence()
        if xs is not None:
            return [(f"coexistence ({xs[0]:.3g}, {xs[1]:.3g})", {"x1": xs[0], "x2": xs[1]})]
        p = self.plant.params
        alone = [("species 1 alone (r1/c1, 0)", np.array([p["r1"] / p["c1"], 0.0])),
                 ("species 2 alone (0, r2/c2)", np.array([0.0, p["r2"] / p["c2"]]))]
        label, x = min(alone, key=lambda item: float(np.linalg.norm(traj.x[-1] - item[1])))
        return [(label, {"x1": x[0], "x2": x[1]})]


class CompetingSpeciesCheck(PopulationCheck):
    """How the cross-check exercises the competing species plant (dynmodels.checkspec)."""

    plant_class = CompetingSpecies
    state_box = (1.5, 1.5)

    def extra_checks(self):
        # without a stable coexistence equilibrium (c1 c2 <= a1 a2) there is no such point to approach
        approach = [_coexistence_check(self.plant, self.x0())] if self.plant.coexistence() is not None else []
        return approach + [_boundary_check(self.plant)]


def _coexistence_check(plant, x0):
    """simulate from the check state x0 approaches the analytic equilibrium (after 40 slow time constants)."""
    xs = plant.coexistence()
    slow = np.abs(np.linalg.eigvals(plant.linearize(xs)[0]).real).min()
    t_final = float(np.ceil(40.0 / slow))
    run = plant.simulate(x0=x0, t_final=t_final)
    err = float(np.abs(run.x[-1] - xs).max())
    tol = 1e-9 * float(np.abs(xs).max())  # e^{-40} leaves 4e-18 of the start: what remains is the solver's
    return CheckResult(plant.name, "coexistence", "(1.85)-(1.86)", err, tol, err <= tol, None,
                       f"x({t_final:g}) = {np.round(run.x[-1], 10).tolist()} vs the solution of "
                       f"c1 x1 + a1 x2 = r1, a2 x1 + c2 x2 = r2: {np.round(xs, 10).tolist()}; "
                       f"min over the run {run.x.min():.3g} > 0")


def _boundary_check(plant):
    """Species 2 absent stays exactly 0, and species 1 is then logistic with K = r1/c1 (closed form)."""
    r1, c1 = plant.params["r1"], plant.params["c1"]
    K, x10 = r1 / c1, 0.1 * r1 / c1
    run = plant.simulate(x0=[x10, 0.0], t_final=plant.t_final)
    logistic = K * x10 / (x10 + (K - x10) * np.exp(-r1 * (run.t - run.t[0])))
    err = float(np.abs(run["x1"] - logistic).max())
    zero = bool(np.all(run["x2"] == 0.0))
    tol = 1e-6
    return CheckResult(plant.name, "x2 = 0 boundary", "(1.84)", err, tol, err <= tol and zero, None,
                       f"x0 = ({x10:g}, 0): x2 stays exactly 0: {zero}; x1 vs the logistic closed form "
                       f"with K = r1/c1 = {K:g}")
