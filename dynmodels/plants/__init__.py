"""The plant registry: every module in this package defines one plant class, and joins by existing."""

from __future__ import annotations

import importlib
import pkgutil
from functools import cache

from ..errors import UnknownPlantError
from ..params import closest
from ..plant import Plant


@cache
def registry() -> dict[str, type[Plant]]:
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
    plants = registry()
    if name not in plants:
        raise UnknownPlantError(f"unknown plant {name!r}{closest(str(name), plants)}; "
                                f"plants: {', '.join(plants)}")
    return plants[name]
