"""How the cross-check exercises a plant, described apart from its physics.

A plant module defines its ``Plant`` subclass (the book's model) and, beside it, one ``CheckSpec``
subclass that names it in ``plant_class``: the boxes of the random states and inputs, the check run,
the tolerances, and the plant's own extra checks. ``dynmodels.check`` reads only the spec; the plant
class holds only physics. ``spec(plant)`` finds the spec of a plant instance (of a subclass, too).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import ClassVar

import numpy as np


@dataclass(frozen=True)
class CheckResult:
    """One check of one plant. For convergence, ``tolerance`` bounds |order - expected_order|; a NaN
    tolerance marks a measurement (the pull-in rate, say) whose ``error`` field holds the value."""

    plant: str
    check: str
    equation: str
    error: float
    tolerance: float
    passed: bool
    order: float | None = None
    detail: str = ""
    expected_order: float | None = None


_SPECS: dict[type, type[CheckSpec]] = {}


class CheckSpec:
    """The cross-check settings of one plant class (``plant_class``), bound to a plant instance.

    ``state_box``/``input_box``: half-widths of the derivative check's random states and inputs;
    ``trajectory_tol``: the bound on MuJoCo against the reference over the check run (``x0``, ``input``
    over the plant's ``t_final``); ``convergence_dt``: the coarsest of the three steps of each order
    check, over ``convergence_t_final`` with ``convergence_input`` held; ``energy_preset``: the preset in
    which the plant's ``energy`` is conserved at u = 0, drifting at most ``energy_tol`` (``no_energy``:
    why a MuJoCo plant without ``energy`` conserves none); ``mjx_rtol``: MJX's bound against the C engine.
    """

    plant_class: ClassVar[type]
    state_box: ClassVar[tuple[float, ...]]
    input_box: ClassVar[tuple[float, ...]] = ()
    derivative_tol: ClassVar[float] = 1e-9
    trajectory_tol: ClassVar[float] = 1e-6
    energy_preset: ClassVar[str | None] = None
    no_energy: ClassVar[str] = ""
    energy_tol: ClassVar[float] = 1e-8
    convergence_dt: ClassVar[dict[str, float]] = {"rk4": 0.04, "euler": 0.01}
    convergence_t_final: ClassVar[float] = 5.0
    # engine="mjx" against the C engine on a batch around the check run (tests/test_mjx.py): the bound on
    # max |x_mjx - x_c| / max(1, |x_c|). MJX is the same MuJoCo, traced by XLA: its runs differ by rounding
    mjx_rtol: ClassVar[float] = 1e-12

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "plant_class" in cls.__dict__:  # a shared base (the populations') names no plant
            _SPECS[cls.plant_class] = cls

    def __init__(self, plant):
        self.plant = plant

    def x0(self) -> np.ndarray:
        """The initial state of the trajectory, convergence and energy checks: by default the plant's x0."""
        return self.plant.x0

    def input(self, t: np.ndarray):
        """The input of the trajectory check on the grid t: an (N, m) array sampled at t[:-1], smooth
        and exciting every input, or a feedback callable u(t, x) where open loop would not stay bounded."""
        k = np.arange(len(self.plant.inputs))
        return np.asarray(self.input_box) * 0.5 * np.sin((1.0 + 0.7 * k) * t[:-1, None] + k)

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        """n random states and inputs in the plant's domain (the derivative check's, the soak's), uniform
        in +-state_box, +-input_box; a plant whose domain is smaller (populations >= 0) overrides it."""
        x = rng.uniform(-1, 1, (n, len(self.plant.states))) * np.asarray(self.state_box)
        u = rng.uniform(-1, 1, (n, len(self.plant.inputs))) * np.asarray(self.input_box)
        return x, u

    def convergence_input(self):
        """The constant input of the convergence checks (None: zero), the same at every dt."""
        return None

    def extra_checks(self) -> list[CheckResult]:
        """Checks of this plant's own physics beyond the generic ones."""
        return []


def spec_class(plant_class: type) -> type[CheckSpec]:
    """The CheckSpec subclass of a plant class (or of the nearest base class that has one).

    A spec registers itself when its module runs, and it is defined beside its plant class: so each class
    of the MRO has its module imported (a no-op where it already is) before its spec is looked up. This
    needs no registry, and finds the spec of a plant class that is not registered too."""
    for cls in plant_class.__mro__:
        importlib.import_module(cls.__module__)
        if cls in _SPECS:
            return _SPECS[cls]
    raise LookupError(f"{plant_class.__name__} has no CheckSpec: its module must define one beside it, "
                      f"with plant_class = {plant_class.__name__}")


def spec(plant) -> CheckSpec:
    """The cross-check specification of a plant instance."""
    return spec_class(type(plant))(plant)
