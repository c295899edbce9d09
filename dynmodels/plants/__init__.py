"""The plant registry: every module in this package defines one plant class, and joins by existing.

``names()`` and ``load()`` live here, beside the registry they read; the package's front door
(``dynmodels.names``, ``dynmodels.load``) re-exports them, and every module inside the package imports
them from here, never from ``dynmodels`` itself.
"""

from __future__ import annotations

import importlib
import pkgutil
from functools import cache

from ..errors import UnknownPlantError
from ..params import closest
from ..plant import Plant


@cache
def registry() -> dict[str, type[Plant]]:
    """Every plant class by name, sorted: each module of this package imported, its own Plant subclasses kept."""
    found = {}
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        for obj in vars(module).values():
            if isinstance(obj, type) and issubclass(obj, Plant) and obj.__module__ == module.__name__:
                found[obj.name] = obj
    return dict(sorted(found.items()))


def figure_owner(name: str) -> type[Plant]:
    """The plant class that offers the book's figure ``name`` (``Plant.figures``)."""
    owners = {fig: cls for cls in registry().values() for fig in cls.figures}
    if name not in owners:
        choices = list(registry()) + list(owners)
        raise UnknownPlantError(f"{name!r} is neither a plant nor a figure{closest(str(name), choices)}; "
                                f"plants: {', '.join(registry())}; figures: {', '.join(owners) or 'none'}")
    return owners[name]


def plant_class(name: str) -> type[Plant]:
    """The registered plant class called ``name``; an unknown name raises UnknownPlantError with the closest."""
    plants = registry()
    if name not in plants:
        raise UnknownPlantError(f"unknown plant {name!r}{closest(str(name), plants)}; "
                                f"plants: {', '.join(plants)}")
    return plants[name]


def names() -> tuple[str, ...]:
    """The names of the registered plants.

    Returns
    -------
    tuple of str
        Every plant's name, sorted: what `load` takes.

    Examples
    --------
    >>> import dynmodels
    >>> names = dynmodels.names()
    >>> "pendulum" in names, names == tuple(sorted(names))
    (True, True)
    """
    return tuple(registry())


def load(name: str, preset: str | None = None, **params) -> Plant:
    """A plant: the book's parameters, then a named preset, then your overrides.

    Parameters
    ----------
    name : str
        The plant's name, one of `names()`.
    preset : str, optional
        A named set of parameter values of the plant (``Plant.presets``), applied over the defaults.
    **params : float
        Parameter values by name (SI units), applied last; each is checked against its range.

    Returns
    -------
    Plant
        A `MujocoPlant` (its MuJoCo model compiled with these parameters) or an `OdePlant`.

    Raises
    ------
    UnknownPlantError
        For a name that is not a plant (the message names the closest ones).
    ParameterError
        For an unknown preset or parameter, or a value outside its range.

    Examples
    --------
    >>> import dynmodels
    >>> p = dynmodels.load("pendulum", l=1.0)
    >>> p.params["l"], p.states
    (1.0, ('theta', 'theta_dot'))
    >>> dynmodels.load("cartpole", "frictionless").params["mu_c"]
    0.0
    """
    return plant_class(name)(preset, **params)
