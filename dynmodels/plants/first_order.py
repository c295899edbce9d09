"""The first-order system, Zak, *Systems and Control*, Example 1.1, eq. (1.1).

Equations
The book's illustration of the axioms of a dynamical system (Section 1.3): a system without inputs,
modelled by the first-order linear equation (1.1) (the registry writes it x_dot = a x), and its solution:

    x_dot = a x,    x(t) = e^{a (t - t0)} x(t0)

Its transition map phi(t; t0, x0) = e^{a (t - t0)} x0 has the identity, semigroup and time-invariance
properties that the book verifies by hand.

Parameters
    a = -1 1/s: rate; chosen: a unit time constant (the book gives no number for a)

Simulation
It is not a rigid body: ``simulate`` integrates it with scipy LSODA (rtol 1e-10, atol 1e-12), and the
reference is the closed form (``exact_step``). With a > 0 the state grows as e^{a t}: a run raises
SimulationError when |x| passes the state limit 1e150 (Plant.state_limit), in ``simulate`` and in the
closed form, instead of returning inf.

Checks
Only the generic trajectory check, simulate against the closed form at the default tolerance 1e-6, from
x0 = 1 over 10 s. The state box (|x| <= 1) serves the soak and fuzz tests.
"""

import numpy as np

from ..checkspec import CheckSpec
from ..drawspec import DrawSpec
from ..params import Param
from ..plant import OdePlant


class FirstOrder(OdePlant):
    """First-order linear system: Zak, *Systems and Control*, Example 1.1.

    Its equations, parameters, simulation and checks: the docstring of ``dynmodels.plants.first_order``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "first_order"
    title = "first-order linear system"
    section = "Example 1.1"
    equations = "x_dot = a x"
    states = ("x",)
    inputs = ()
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "x": ("1", "the state, dimensionless (the book gives no unit); 0 the equilibrium; either sign"),
    }
    parameters = (Param("a", -1.0, "1/s", "rate", range="real", source="chosen: a unit time constant"),)
    default_x0 = (1.0,)
    linear = True  # x_dot = a x

    def f(self, t, x, u):
        a = self.params["a"]
        x_dot = a * x  # (1.1), Ex. 1.1
        return x_dot

    def exact_step(self, x, u, h):
        return x * np.exp(self.params["a"] * h)


class FirstOrderDrawSpec(DrawSpec):
    """What the first-order animated plot draws (dynmodels.drawspec): drawing only."""

    plant_class = FirstOrder
    # Six time constants 1/|a| (6 s with a = -1): x decays to e^-6 ~ 0.25 % of x0, in real time.
    @property
    def video_seconds(self) -> float:
        return 6.0 / abs(self.plant.params["a"])

    def reference_lines(self, traj):
        """The equilibrium x = 0 (attracting for a < 0)."""
        return [("equilibrium x = 0", {"x": 0.0})]


class FirstOrderCheck(CheckSpec):
    """How the cross-check exercises the first order plant (dynmodels.checkspec)."""

    plant_class = FirstOrder
    state_box = (1.0,)
