"""Checking run arguments and turning every form of ``u`` into one zero-order-held signal.

``u`` may be None (zero), a constant vector, an (N, m) array, or a callable ``u(t, x)`` of the book
state evaluated once at the start of each step. MuJoCo and the scipy reference both hold each sample
over its step, so they integrate the same signal.

Any positive ``t_final`` works: when it is not a whole number of steps, the last step is shortened so
that the run ends exactly at ``t0 + t_final``.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import limits
from .errors import InputError

# Sample times must resolve a step: t0 + t_final is representable to this fraction of dt.
TIME_RESOLUTION = 1e-6


def finite_number(value, field: str, positive: bool = True) -> float:
    """A finite float (> 0 unless ``positive`` is False); InputError naming ``field`` otherwise."""
    if isinstance(value, (bool, np.bool_)):
        raise InputError(f"{field} must be a number, got {value!r}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond float64, e.g. 10**400
        raise InputError(f"{field} must be a finite number{' > 0' if positive else ''}, got an integer "
                         f"of {len(str(abs(int(value))))} digits (beyond float64)") from None
    except (TypeError, ValueError):
        raise InputError(f"{field} must be a number, got {value!r}") from None
    if not math.isfinite(v) or (positive and v <= 0):
        raise InputError(f"{field} must be a finite number{' > 0' if positive else ''}, got {v!r}")
    return v


def step_count(t_final: float, dt: float) -> tuple[int, bool]:
    """(number of steps, whether the last is a shortened one) of a run of t_final in steps of dt."""
    ratio = t_final / dt
    if not ratio < 2**52:  # far beyond any memory cap; callers check the size first
        raise InputError(f"t_final / dt = {ratio:.3g} steps: too many to count in float64")
    n = round(ratio)
    if n >= 1 and abs(n * dt - t_final) <= 1e-9 * t_final:
        return n, False
    return math.floor(ratio) + 1, True


def time_grid(t_final, dt, t0=0.0) -> np.ndarray:
    """The sample times t0, t0 + dt, ..., t0 + t_final; a last step shorter than dt ends the run exactly
    at t0 + t_final when t_final is not a whole number of steps."""
    t_final = finite_number(t_final, "t_final")
    dt = finite_number(dt, "dt")
    t0 = finite_number(t0, "t0", positive=False)
    if np.spacing(abs(t0) + t_final) > TIME_RESOLUTION * dt:
        raise InputError(f"t0 ({t0!r} s) and t_final ({t_final!r} s) are too large for steps of dt = {dt!r} s: "
                         f"float64 sample times there are {np.spacing(abs(t0) + t_final):.3g} s apart, more than "
                         f"{TIME_RESOLUTION:g} of a step; start nearer t0 = 0")
    limits.check_size("samples", t_final / dt, 8, "shorten t_final or raise dt")
    n, short = step_count(t_final, dt)
    if short:
        return np.append(t0 + dt * np.arange(n), t0 + t_final)
    return t0 + dt * np.arange(n + 1)


def _float_array(value, field: str, expected: str) -> np.ndarray:
    try:
        return np.array(value, dtype=float)
    except OverflowError:
        raise InputError(f"{field} must be {expected}; an entry is an integer beyond float64") from None
    except (TypeError, ValueError):
        raise InputError(f"{field} must be {expected}, got {value!r}") from None


def state_vector(x, names: tuple[str, ...], field: str = "x0", kind: str = "states") -> np.ndarray:
    """A finite float vector with one entry for each of ``names`` (the plant's states or inputs)."""
    arr = _float_array(x, field, f"a vector of {len(names)} numbers for the {kind} {names}")
    if arr.shape != (len(names),):
        raise InputError(f"{field} must have shape ({len(names)},) for the {kind} {names}, "
                         f"got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise InputError(f"{field} must be finite; {names[int(np.argmax(bad))]} = {float(arr[bad][0])!r}")
    return arr


def input_values(value, shape: tuple[int, ...], names: tuple[str, ...], field: str) -> np.ndarray:
    """``value`` as a finite float array of ``shape`` for the inputs ``names``: the check of every input a
    run holds (a constant, an array, a feedback law's value).

    Parameters
    ----------
    value : array_like
        The input values.
    shape : tuple of int
        The shape they must have: (m,), (N, m), (B, m) or (B, N, m), m = len(names).
    names : tuple of str
        The plant's inputs, named in the messages.
    field : str
        What the messages call ``value`` ("u (array)", "u(t, x) at t = 0.5 s").

    Returns
    -------
    numpy.ndarray
        A new float64 array of ``shape``.

    Raises
    ------
    InputError
        ``value`` is not numbers, has another shape, or holds a value that is not finite (named, with its
        step for an (N, m) array).

    Examples
    --------
    >>> from dynmodels.inputs import input_values
    >>> input_values([1, 2], (2,), ("F", "tau"), "u")
    array([1., 2.])
    """
    arr = _float_array(value, field, f"numbers of shape {shape} for the inputs {names}")
    if arr.shape != shape:
        raise InputError(f"{field} must have shape {shape} for the inputs {names}, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = np.argwhere(bad)[0]
        raise InputError(f"{field} must be finite; input {names[idx[-1]]!r} is {float(arr[tuple(idx)])!r}"
                         + (f" at step {idx[0]}" if arr.ndim == 2 else ""))
    return arr


def _check_feedback(u, what: str = "a callable u(t, x) of the time and the book state") -> None:
    """A feedback callable must accept (t, x): say so at once instead of failing inside the run."""
    try:
        inspect.signature(u).bind(0.0, np.zeros(1))
    except TypeError as err:
        name = getattr(u, "__qualname__", type(u).__name__)
        raise InputError(f"u must be {what}; {name} cannot be called with two arguments ({err})") from None
    except ValueError:  # no signature to read (some builtins): the call itself will tell
        pass


@dataclass
class HeldInput:
    """A per-step input: ``array`` (N, m) for open-loop forms, or ``feedback`` for a callable."""

    names: tuple[str, ...]
    array: np.ndarray | None = None
    feedback: Callable | None = None

    @classmethod
    def build(cls, u, n_steps: int, names: tuple[str, ...], plant: str = "the plant") -> HeldInput:
        m = len(names)
        if m == 0 and u is not None and (callable(u) or np.size(u)):  # an empty array is no input
            raise InputError(f"{plant} has no inputs; u must be None, got {u!r}")
        if callable(u):
            _check_feedback(u)
            return cls(names, feedback=u)
        if u is None:
            return cls(names, array=np.zeros((n_steps, m)))
        arr = _float_array(u, "u", f"None, a constant vector of {m}, a ({n_steps}, {m}) array or a "
                                   f"callable u(t, x)")
        if m == 1 and arr.ndim == 1 and arr.shape[0] == n_steps and n_steps != 1:
            arr = arr[:, None]  # a plain sequence for a single-input plant
        if arr.ndim <= 1:
            const = input_values(np.broadcast_to(arr, (m,)) if arr.ndim == 0 and m == 1 else arr,
                                  (m,), names, "u (constant)")
            return cls(names, array=np.tile(const, (n_steps, 1)))
        return cls(names, array=input_values(arr, (n_steps, m), names, "u (array)").copy())

    def at(self, k: int, t: float, x: np.ndarray) -> np.ndarray:
        """The input held over step k, which starts at time t in book state x."""
        if self.array is not None:
            return self.array[k]
        value = self.feedback(t, x.copy())
        return input_values(value, (len(self.names),), self.names, f"u(t, x) at t = {t:.6g} s")

    def first(self) -> np.ndarray:
        """The input of the first step where it is known before the run (zero for feedback)."""
        return self.array[0] if self.array is not None and len(self.array) else np.zeros(len(self.names))

    def as_batch(self) -> BatchInput:
        """This run's input as a batch of one, for the code that runs batches (a single run is a batch of
        one): ``array`` (1, N, m), a view of this one's, and ``at`` asking a feedback law for the run's own
        state (n,), its value checked and named as this run's (``u(t, x)``, shape (m,)).

        Returns
        -------
        BatchInput
            B = 1.

        Examples
        --------
        >>> from dynmodels.inputs import HeldInput
        >>> HeldInput.build([0.5], 3, ("tau",)).as_batch().array.shape
        (1, 3, 1)
        """
        return _OneRun(self.names, 1, None if self.array is None else self.array[None], self.feedback, self)


def prepare(plant, x0, t_final, u, dt, t0):
    """Checked arguments shared by MuJoCo runs and the reference: x0, the time grid, dt and the held input.

    The run's size is checked against dynmodels.limits before any array is made."""
    x0 = plant.x0 if x0 is None else state_vector(x0, plant.states)
    plant.check_state(x0)
    dt = plant.dt if dt is None else finite_number(dt, "dt")
    t_final = finite_number(plant.t_final if t_final is None else t_final, "t_final")
    limits.check_size("steps", t_final / dt, plant.bytes_per_step(), "shorten t_final or raise dt")
    t = time_grid(t_final, dt, t0)
    return x0, t, dt, HeldInput.build(u, len(t) - 1, plant.inputs, plant.name)


# --- batches ------------------------------------------------------------------------------------------

def is_batch(x0, u) -> bool:
    """Whether (x0, u) ask for a batch of runs: an (B, n) x0 or an (B, N, m) u array."""
    return np.ndim(x0) == 2 or (u is not None and not callable(u) and np.ndim(u) == 3)


@dataclass
class BatchInput:
    """The per-step inputs of B runs: ``array`` (B, N, m), or ``feedback`` u(t, X) -> (B, m) of the (B, n)
    book states (one vectorised call per step for the whole batch)."""

    names: tuple[str, ...]
    batch: int
    array: np.ndarray | None = None
    feedback: Callable | None = None

    @classmethod
    def build(cls, u, batch: int, n_steps: int, names: tuple[str, ...], plant: str = "the plant") -> BatchInput:
        m = len(names)
        if callable(u):
            if m == 0:
                raise InputError(f"{plant} has no inputs; u must be None, got {u!r}")
            _check_feedback(u, "a vectorised callable u(t, X) of the time and the (B, n) book states, "
                               "returning (B, m)")
            return cls(names, batch, feedback=u)
        if u is not None and np.ndim(u) == 3:
            arr = input_values(u, (batch, n_steps, m), names, "u (batch array)")
            return cls(names, batch, array=np.ascontiguousarray(arr))
        one = HeldInput.build(u, n_steps, names, plant).array  # None, constant or (N, m): the same for each run
        return cls(names, batch, array=np.ascontiguousarray(np.broadcast_to(one, (batch, n_steps, m))))

    def at(self, k: int, t: float, X: np.ndarray) -> np.ndarray:
        """The (B, m) inputs held over step k, which starts at time t in book states X (B, n)."""
        if self.array is not None:
            return self.array[:, k]
        value = self.feedback(t, X.copy())
        return input_values(value, (self.batch, len(self.names)), self.names, f"u(t, X) at t = {t:.6g} s")

    def first(self) -> np.ndarray:
        """(B, m): the first step's inputs where known before the run (zero for feedback)."""
        if self.array is not None and self.array.shape[1]:
            return self.array[:, 0]
        return np.zeros((self.batch, len(self.names)))


@dataclass
class _OneRun(BatchInput):
    """A HeldInput as a batch of one (``HeldInput.as_batch``)."""

    run: HeldInput | None = None

    def at(self, k: int, t: float, X: np.ndarray) -> np.ndarray:
        """(1, m): the run's input over step k, from its own ``at`` on its state X[0]."""
        return self.run.at(k, t, X[0])[None]


def state_batch(x0, plant, batch: int | None) -> np.ndarray:
    """(B, n) finite initial states: an (B, n) array, or one state (or None: ``plant.x0``) for each of
    ``batch`` runs; each row passes ``plant.check_state``."""
    names = plant.states
    if x0 is None or np.ndim(x0) < 2:
        one = plant.x0 if x0 is None else state_vector(x0, names)
        X0 = np.tile(one, (batch, 1))
    else:
        X0 = _float_array(x0, "x0", f"an (B, {len(names)}) array of initial states {names}")
        if X0.ndim != 2 or X0.shape[1] != len(names) or not len(X0):
            raise InputError(f"x0 must have shape (B, {len(names)}) with B >= 1 for the states {names}, "
                             f"got shape {X0.shape}")
        bad = ~np.isfinite(X0)
        if bad.any():
            b, i = np.argwhere(bad)[0]
            raise InputError(f"x0 must be finite; run {b}: {names[i]} = {float(X0[b, i])!r}")
    for b, row in enumerate(X0):
        try:
            plant.check_state(row)
        except InputError as err:
            raise InputError(f"x0 run {b}: {err}") from None
    return X0


def prepare_batch(plant, x0, t_final, u, dt, t0):
    """``prepare`` for a batch: (X0 (B, n), the time grid, dt, BatchInput). B is x0's first axis, or u's
    when x0 is one state (or None) and u is an (B, N, m) array; the size check counts every run."""
    batch = len(x0) if np.ndim(x0) == 2 else int(np.shape(u)[0])
    if batch < 1:
        raise InputError("a batch needs at least one run: x0 has shape (0, n)")
    X0 = state_batch(x0, plant, batch)
    dt = plant.dt if dt is None else finite_number(dt, "dt")
    t_final = finite_number(plant.t_final if t_final is None else t_final, "t_final")
    limits.check_size("steps", len(X0) * t_final / dt, plant.bytes_per_step(),
                      "shorten t_final, raise dt or run fewer at once")
    t = time_grid(t_final, dt, t0)
    return X0, t, dt, BatchInput.build(u, len(X0), len(t) - 1, plant.inputs, plant.name)
