"""Plant parameters: the book's symbols, SI units, and the range each may take."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from .errors import ParameterError

BOOK = "book"

RANGES = {
    "positive": (lambda v: v > 0, "a finite number > 0"),
    "nonnegative": (lambda v: v >= 0, "a finite number >= 0"),
    "real": (lambda v: True, "a finite number"),
    "count": (lambda v: v >= 1 and v == round(v), "a finite number, whole and >= 1"),
}


@dataclass(frozen=True)
class Param:
    """One parameter: ``source`` is ``"book"`` or a sentence saying where a chosen value comes from."""

    name: str
    default: float
    unit: str
    doc: str
    range: str = "positive"
    source: str = BOOK

    def check(self, value, plant: str) -> float:
        ok, expected = RANGES[self.range]
        if isinstance(value, bool):
            raise ParameterError(f"{plant}: parameter {self.name!r} must be {expected} [{self.unit}], "
                                 f"got {value!r}")
        try:
            v = float(value)
        except OverflowError:  # an int beyond float64, e.g. 10**400
            raise ParameterError(f"{plant}: parameter {self.name!r} ({self.doc}) must be {expected} "
                                 f"[{self.unit}], got an integer of {len(str(abs(int(value))))} digits "
                                 f"(beyond float64)") from None
        except (TypeError, ValueError):
            raise ParameterError(f"{plant}: parameter {self.name!r} must be {expected} [{self.unit}], "
                                 f"got {value!r}") from None
        if not math.isfinite(v) or not ok(v):
            raise ParameterError(f"{plant}: parameter {self.name!r} ({self.doc}) must be {expected} "
                                 f"[{self.unit}], got {v!r}")
        return v


def closest(name: str, choices) -> str:
    """' (did you mean ...?)' for an unknown name, or '' when nothing is close."""
    by_lower = {c.lower(): c for c in choices}  # case-insensitive, so 'k_S' finds 'k_s' first
    import difflib  # here: a fifth of `import dynmodels` beyond mujoco's, for error messages only

    near = [by_lower[c] for c in difflib.get_close_matches(name.lower(), list(by_lower), n=3, cutoff=0.5)]
    return f" (did you mean {', '.join(map(repr, near))}?)" if near else ""


def resolve(plant: str, spec: tuple[Param, ...], presets: Mapping[str, Mapping[str, float]],
            preset: str | None, overrides: Mapping[str, object]) -> Mapping[str, float]:
    """Book defaults, then the preset, then the overrides; every value checked. Read-only result."""
    by_name = {p.name: p for p in spec}
    values = {p.name: p.default for p in spec}
    if preset is not None:
        known = ", ".join(sorted(presets)) or "none"
        if not isinstance(preset, str):
            raise ParameterError(f"{plant}: preset must be a preset's name or None, got {preset!r}; "
                                 f"presets: {known}")
        if preset not in presets:
            raise ParameterError(f"{plant}: unknown preset {preset!r}{closest(preset, presets)}; "
                                 f"presets: {known}")
        values.update(presets[preset])
    for key, value in overrides.items():
        if key not in by_name:
            raise ParameterError(f"{plant}: unknown parameter {key!r}{closest(key, by_name)}; "
                                 f"parameters: {', '.join(by_name)}")
        values[key] = value
    return MappingProxyType({k: by_name[k].check(v, plant) for k, v in values.items()})
