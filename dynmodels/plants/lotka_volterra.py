"""Predator and prey (Lotka-Volterra), Zak, *Systems and Control*, Section 1.7.5, eqs. (1.87)-(1.89).

Equations
Without predators the prey x1 grows exponentially, x1_dot = r1 x1 (1.87); without prey the predators x2
die out, x2_dot = -r2 x2 (1.88); meetings, in proportion to x1 x2, cost the prey (d) and feed the
predators (e): the Lotka-Volterra equations (1.89),

    x1_dot = (r1 - d x2) x1
    x2_dot = (-r2 + e x1) x2

In the form x_dot = x g(x) of dynmodels.population, g is the bracket (``growth``). All four constants are
positive. The positive equilibrium is (r2/e, r1/d) (``equilibrium``), a centre: every other orbit with
both species present is closed, the level set of the conserved quantity (``invariant``)

    V(x1, x2) = e x1 - r2 ln x1 + d x2 - r1 ln x2,
    dV/dt = (e - r2/x1) x1_dot + (d - r1/x2) x2_dot = (e x1 - r2)(r1 - d x2) + (d x2 - r1)(e x1 - r2) = 0,

whose minimum V* is at the equilibrium. Small cycles take 2 pi / sqrt(r1 r2). ``prey_minimum`` finds the
least prey on the orbit through a state from V alone (where the predators pass r1/d).

Parameters
The book gives no numbers. The defaults are the example of Boyce & DiPrima, *Elementary Differential
Equations*, Section 9.5 (the section Zak recommends for these equations):
    r1 = 1: growth rate of the prey alone; Boyce & DiPrima, Sec. 9.5
    r2 = 0.75: death rate of the predators alone; Boyce & DiPrima, Sec. 9.5
    d = 0.5: prey lost per meeting; Boyce & DiPrima, Sec. 9.5
    e = 0.25: predators gained per meeting; Boyce & DiPrima, Sec. 9.5
So the equilibrium is (3, 2) and small cycles take 7.26 time units. x0 = (1, 1) (chosen) runs a wide
cycle, prey 0.70 to 8.0, predators 0.59 to 4.8; the default run of 20 time units is about 2.5 cycles.

Simulation
``simulate`` integrates in log coordinates (dynmodels.population) with scipy LSODA (rtol 1e-10,
atol 1e-12), in which a crash to 1e-9 is an ordinary excursion to z = -21. There is no closed form: the
reference is scipy DOP853 at rtol = atol = 1e-12 on the book's equations.

Checks
The generic trajectory check (1e-6) against the reference. Its own checks, on the default run and on a
crash over 2 t_final from a predator boom 20 times its equilibrium, x0 = (r2/e, 20 r1/d) (``crash_x0``:
the prey falls to ~6e-10 and the predators to ~8e-8 with the default parameters, far below where an
integrator in x would hold its sign):
- invariant V, and invariant V (crash): the drift of V along simulate, relative to V0 - V* (V is defined
  up to a constant, V0 - V* is not), within invariant_tol = 5e-8: LSODA at rtol 1e-10 drifts 4e-9 over
  the default run and 8e-9 over the crash;
- positivity (crash): the crash stays positive, and its depth matches the orbit's prey minimum from V.
  Sampling at dt misses the bottom by about z'' dt^2 / 8 in z = ln x1 (z'' = d r2 r1/d ~ 1 there), so the
  tolerance on |ln(min / analytic)| is 1e-4 at dt = 0.01.
The state box, (10, 5), serves the soak and fuzz tests (``sample`` draws x1 in [0, 10], x2 in [0, 5]:
populations are >= 0).
"""

import numpy as np

from ..checkspec import CheckResult
from ..drawspec import DrawSpec
from ..namespace import array_namespace, stack
from ..params import Param
from ..population import Population, PopulationCheck

BD = "Boyce & DiPrima, Elementary Differential Equations, Sec. 9.5 (predator-prey example)"


class LotkaVolterra(Population):
    """Predator and prey (Lotka-Volterra): Zak, *Systems and Control*, Section 1.7.5.

    Its equations, parameters, simulation and checks: the docstring of ``dynmodels.plants.lotka_volterra``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "lotka_volterra"
    title = "predator and prey (Lotka-Volterra)"
    section = "Section 1.7.5"
    equations = "(1.89)"
    states = ("x1", "x2")  # prey, predator
    inputs = ()
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "x1": ("1", "prey population in scaled units; 0 absent; never negative"),
        "x2": ("1", "predator population in scaled units; 0 absent; never negative"),
    }
    parameters = (
        Param("r1", 1.0, "1/time", "growth rate of the prey alone", source=BD),
        Param("r2", 0.75, "1/time", "death rate of the predators alone", source=BD),
        Param("d", 0.5, "1/(time population)", "prey lost per meeting", source=BD),
        Param("e", 0.25, "1/(time population)", "predators gained per meeting", source=BD),
    )
    default_x0 = (1.0, 1.0)
    t_final = 20.0  # about 2.5 cycles of the default orbit

    def growth(self, x):
        xp = array_namespace(x)  # numpy, or jax.numpy (dynmodels.autodiff)
        r1, r2, d, e = (self.params[k] for k in ("r1", "r2", "d", "e"))
        x1, x2 = x  # prey, predator
        g1 = r1 - d * x2  # (1.89), first row: x1_dot = (r1 - d x2) x1
        g2 = -r2 + e * x1  # (1.89), second row: x2_dot = (-r2 + e x1) x2
        return stack(xp, [g1, g2])

    def equilibrium(self) -> np.ndarray:
        p = self.params
        return np.array([p["r2"] / p["e"], p["r1"] / p["d"]])

    def invariant(self, x) -> np.ndarray:
        """V = e x1 - r2 ln x1 + d x2 - r1 ln x2, constant along every orbit with both species present;
        x may be one state (2,) or rows (..., 2)."""
        p = self.params
        x = np.asarray(x, dtype=float)
        x1, x2 = x[..., 0], x[..., 1]
        return p["e"] * x1 - p["r2"] * np.log(x1) + p["d"] * x2 - p["r1"] * np.log(x2)

    def prey_minimum(self, x0) -> float:
        """The least prey on the orbit through x0: where the predators pass r1/d, from V alone."""
        p = self.params
        x1s, x2s = self.equilibrium()
        level = self.invariant(x0) - (p["d"] * x2s - p["r1"] * np.log(x2s))
        g = lambda x1: p["e"] * x1 - p["r2"] * np.log(x1) - level  # noqa: E731 (decreasing below x1s)
        if g(x1s) >= 0:
            return float(x1s)
        z_low = min(np.log(x1s), -level / p["r2"]) - 1.0  # there -r2 z - level > r2: g > 0
        from scipy.optimize import brentq  # here: scipy.optimize would slow `dynmodels --help` down

        return float(np.exp(brentq(lambda z: g(np.exp(z)), z_low, np.log(x1s), xtol=1e-14, rtol=1e-15)))

    def crash_x0(self) -> np.ndarray:
        # A predator boom, 20 times its equilibrium: the prey falls to ~6e-10 and the predators to ~8e-8
        # (default parameters), far below where an integrator in x would hold its sign.
        x1s, x2s = self.equilibrium()
        return np.array([x1s, 20 * x2s])


def _small_cycle(plant) -> float:
    """The period 2 pi / sqrt(r1 r2) of the small cycles about the centre (7.26 with the defaults)."""
    return float(2 * np.pi / np.sqrt(plant.params["r1"] * plant.params["r2"]))


class LotkaVolterraDrawSpec(DrawSpec):
    """What the predator-prey animated plot draws (dynmodels.drawspec): drawing only."""

    plant_class = LotkaVolterra
    # 2.5 periods of the small cycles, 2 pi / sqrt(r1 r2) (18.1 with the defaults): the wide default orbit
    # (period 8.0) closes twice.
    @property
    def video_seconds(self) -> float:
        return float(np.ceil(2.5 * _small_cycle(self.plant) * 100) / 100)  # to 0.01, up

    video_speed = 2.5  # 18.1 in 7.3 s of video
    curve_names = {"x1": "prey", "x2": "predator"}

    def reference_lines(self, traj):
        """The centre (r2/e, r1/d) that every orbit circles."""
        x1, x2 = self.plant.equilibrium()
        return [(f"centre (r2/e, r1/d) = ({x1:.3g}, {x2:.3g})", {"x1": x1, "x2": x2})]


class LotkaVolterraCheck(PopulationCheck):
    """How the cross-check exercises the lotka volterra plant (dynmodels.checkspec)."""

    plant_class = LotkaVolterra
    state_box = (10.0, 5.0)
    # relative to V0 - V*: LSODA at rtol 1e-10 drifts 4e-9 over the default run and 8e-9 over the crash
    invariant_tol = 5e-8

    def extra_checks(self):
        crash = self.plant.simulate(x0=self.plant.crash_x0(), t_final=2 * self.plant.t_final)
        return [_invariant_check(self.plant, self.plant.simulate(x0=self.x0()), "invariant V", self.invariant_tol),
                _invariant_check(self.plant, crash, "invariant V (crash)", self.invariant_tol),
                _crash_check(self.plant, crash)]


def _invariant_check(plant, run, label, tol):
    V = plant.invariant(run.x)
    scale = V[0] - plant.invariant(plant.equilibrium())  # V is defined up to a constant: V0 - V* is not
    drift = float(np.abs(V - V[0]).max() / scale)
    return CheckResult(plant.name, label, "(1.89)", drift, tol, drift <= tol, None,
                       f"max |V - V0| / (V0 - V*) along simulate from x0 = {run.x[0].tolist()} over "
                       f"{run.t[-1] - run.t[0]:g}; V0 - V* = {scale:.6g}; "
                       f"min x1, x2 = {run['x1'].min():.3g}, {run['x2'].min():.3g}")


def _crash_check(plant, run):
    """The crash stays positive, and its depth matches the orbit's prey minimum from V.

    Sampling at dt misses the bottom by about z'' dt^2 / 8 in z = ln x1 (z'' = d r2 r1/d ~ 1 there),
    so the tolerance on |ln(min / analytic)| is 1e-4 at dt = 0.01."""
    sampled, analytic = float(run["x1"].min()), plant.prey_minimum(run.x[0])
    positive = bool((run.x > 0).all())
    err = abs(float(np.log(sampled / analytic))) if sampled > 0 else float("inf")
    tol = 1e-4
    return CheckResult(plant.name, "positivity (crash)", "(1.89)", err, tol, positive and err <= tol, None,
                       f"x0 = {run.x[0].tolist()}: min prey {sampled:.6e} (the orbit's minimum from V "
                       f"{analytic:.6e}), min predator {run['x2'].min():.3e}; all > 0: {positive}")
