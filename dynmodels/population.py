"""What the population plants of Section 1.7.5 share: x_dot = x * g(x), with g the per-capita rates.

``simulate`` integrates in log coordinates z = log x, where z_dot = g(x), so a positive population can
come arbitrarily close to 0 but never cross it. A species that starts at exactly 0 keeps its own
coordinate z = x (its x_dot = 0 * g = 0), so it stays exactly 0. ``reference`` integrates the book's
x_dot = f(x) itself (or uses the closed form), so the trajectory check also checks the change of
coordinates. A negative x0 is refused.
"""

import numpy as np

from .checkspec import CheckSpec
from .errors import InputError
from .plant import OdePlant


class Population(OdePlant):
    """Base of the population plants: a plant defines ``growth(x)``, the per-capita rates g(x) of
    x_dot = x * g(x), and inherits f, the log coordinates and the x0 >= 0 check. ``growth``, like every
    plant's f, is written once for numpy and JAX: its functions come from
    ``dynmodels.namespace.array_namespace(x)``."""

    def growth(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def f(self, t, x, u):
        # x_dot = x g(x): the form of (1.80), (1.82), (1.85)-(1.86) and (1.89); for numpy and JAX arrays alike
        return x * self.growth(x)

    def check_state(self, x):
        if (x < 0).any():
            i = int(np.argmax(x < 0))
            raise InputError(f"x0 must be >= 0 (a population) for the states {self.states}; "
                             f"{self.states[i]} = {float(x[i])!r}")

    def coordinates(self, x0):
        """(to, back, rhs) for z = log x on the species positive in x0; a species at 0 keeps z = x = 0,
        since log 0 = -inf would stop the solver."""
        positive = np.asarray(x0, dtype=float) > 0

        def to(x):
            return np.where(positive, np.log(np.where(positive, x, 1.0)), x)

        def back(z):
            return np.where(positive, np.exp(np.where(positive, z, 0.0)), z)

        def rhs(t, z, u):
            g = self.growth(back(z))
            return np.where(positive, g, g * back(z))  # d(log x)/dt = g; a zero species: x_dot = 0

        return to, back, rhs


class PopulationCheck(CheckSpec):
    """What the population plants' checks share: random states in their domain, x >= 0."""

    def sample(self, rng, n):
        x, u = super().sample(rng, n)
        return np.abs(x), u  # populations are >= 0: uniform in [0, state_box]
