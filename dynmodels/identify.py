"""Grey-box identification: the book's parameters of a plant fitted to measured inputs and outputs.

    >>> import numpy as np, dynmodels
    >>> true = dynmodels.load("mass_spring_damper", B=3.0, K=140.0)
    >>> run = true.simulate(x0=[0.0, 0.0], t_final=2.0, u=[10.0])  # a step of 10 N from rest
    >>> fit = dynmodels.identify("mass_spring_damper", t=run.t, u=run.u, y=run["x"], params=["B", "K"],
    ...                          outputs=["x"], x0=[0.0, 0.0])
    >>> {k: round(v, 6) for k, v in fit.estimates.items()}
    {'B': 3.0, 'K': 140.0}

The model's output is ``outputs`` of the simulated states, each a state's name or one of the plant's
``measurements`` (a sensor reading such as the two tanks' outflow), read through an affine sensor
``y = gain * value + offset``; the input the plant gets is ``gain * u + offset`` of the data's input. The
gains and offsets are parameters too, named ``"<output>.gain"``, ``"<output>.offset"``, ``"<input>.gain"``
and ``"<input>.offset"`` (1 and 0 unless ``values`` says otherwise). The criterion is the simulation error
(output error: one run from x0 over the whole record, as the data were taken) or, with
``criterion="prediction"``, the one-step-ahead prediction error from every measured state (every state
measured).

The optimiser is scipy's ``least_squares`` (trust-region reflective) within each parameter's range
(``Param.range``: a positive parameter stays > 0). Its Jacobian is forward differences computed by the
package's own batches: the runs of all perturbed plants as one ``mujoco.rollout`` call (one compiled model
a point, ``dynmodels.sim.simulate_many``) or, for a scipy plant, one stacked ``solve_ivp`` whose columns
each evaluate their own plant's ``f`` (``dynmodels.reference.integrate``); the initial state's and the
inputs' columns as one batch of the unperturbed plant; the sensor's columns in closed form. A scipy plant
with a closed form (a linear one's exact zero-order hold, the logistic's solution) is run by it
(``Plant.reference``): exact, and matrix products instead of one ``solve_ivp`` per held input. The
uncertainty is the usual one of nonlinear least squares at the optimum: the covariance
s^2 (J^T J)^-1 with s^2 the residual variance, a standard error per parameter and a 95 % interval from
Student's t.

Before any optimisation every argument is checked (lengths, NaN, a time that does not increase or is not
evenly spaced, an unknown parameter), the model is run once at the starting values and the Jacobian there
is tested for rank: when the outputs do not change along some combination of the parameters (a pendulum's
mass and length, which its angle sees only as g / l and M l^2), an ``IdentificationError`` names the
combination as relative changes, and no fit is attempted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import sim
from .errors import IdentificationError, InputError, ParameterError, SimulationError
from .inputs import state_vector
from .params import closest
from .plant import Plant
from .plants import load
from .reference import integrate
from .trajectory import Trajectory

CRITERIA = ("simulation", "prediction")
SENSOR_FIELDS = ("gain", "offset")
# Relative forward-difference steps: MuJoCo's fixed-step runs are smooth in the parameters to rounding
# (sqrt of the machine epsilon is the classic step); an adaptive scipy run is smooth only to its
# tolerance (rtol 1e-10), so its step is the square root of that.
MUJOCO_STEP = math.sqrt(np.finfo(float).eps)
SCIPY_STEP = 1e-5
# The Jacobian's columns (scaled to unit length) are of rank < P when a singular value falls below this
# share of the largest: ten times the difference error of each kind of run.
RANK_TOL = {"mujoco": 1e-6, "exact": 1e-6, "scipy": 1e-4}


def kind(plant: Plant) -> str:
    """How identify runs ``plant``: "mujoco"; "exact", the closed form of a scipy plant that has one (a
    linear one's exact zero-order hold, ``Plant.reference``); "scipy", its scipy simulation."""
    if sim.is_mujoco_plant(plant):
        return "mujoco"
    return "exact" if plant.linear or getattr(plant, "has_closed_form", False) else "scipy"


# --- the problem: what is fitted, to what ----------------------------------------------------------------

@dataclass(frozen=True)
class _Unknown:
    """One fitted (or held) quantity: a plant parameter, an output's or input's gain or offset, or an
    initial state."""

    name: str
    kind: str  # "plant", "output", "input" or "x0"
    index: int  # the output's, input's or state's index (plant: -1)
    field: str  # "gain" / "offset" (sensor and input maps), the parameter's or state's name otherwise


def _sensor_name(name: str):
    """(target, field) of "<target>.gain" / "<target>.offset", else None."""
    target, dot, what = name.rpartition(".")
    return (target, what) if dot and what in SENSOR_FIELDS else None


def _unknown(plant: Plant, name, outputs: tuple[str, ...], field_name: str) -> _Unknown:
    """The quantity ``name`` names, or a ParameterError listing what may be named."""
    if not isinstance(name, str):
        raise ParameterError(f"{field_name}: each entry must be a parameter's name (str), got {name!r}")
    specs = {p.name: p for p in plant.parameters}
    if name in specs:
        if specs[name].range == "count":
            raise ParameterError(f"{field_name}: {plant.name}'s parameter {name!r} ({specs[name].doc}) is a whole "
                                 f"number, which least squares does not fit; hold it (load(..., {name}=...))")
        return _Unknown(name, "plant", -1, name)
    sensor = _sensor_name(name)
    if sensor is not None:
        target, what = sensor
        if target in outputs:
            return _Unknown(name, "output", outputs.index(target), what)
        if target in plant.inputs:
            return _Unknown(name, "input", plant.inputs.index(target), what)
    known = [*specs, *(f"{o}.{w}" for o in outputs for w in SENSOR_FIELDS),
             *(f"{i}.{w}" for i in plant.inputs for w in SENSOR_FIELDS)]
    raise ParameterError(f"{field_name}: unknown parameter {name!r}{closest(name, known)}; {plant.name}'s "
                         f"parameters: {', '.join(specs)}; the sensor's and inputs' gains and offsets: "
                         f"{', '.join(known[len(specs):])}")


def _as_plant(plant) -> Plant:
    if isinstance(plant, str):
        return load(plant)
    if isinstance(plant, Plant):
        return plant
    raise InputError(f"plant must be a plant's name or a loaded plant (dynmodels.load), got {plant!r}")


def _outputs(plant: Plant, outputs, p: int | None) -> tuple[str, ...]:
    if outputs is None:
        if p is not None and plant.outputs and len(plant.outputs) == p:
            return tuple(plant.outputs)
        if p is None or p == len(plant.states):
            return tuple(plant.states)
        raise InputError(f"outputs: y has {p} column(s); name what they measure, from {plant.name}'s states "
                         f"{plant.states}" + (f" and measurements {tuple(plant.measurements)}"
                                              if plant.measurements else ""))
    if isinstance(outputs, str):
        outputs = (outputs,)
    outputs = tuple(outputs)
    if not outputs:
        raise InputError("outputs must name at least one state or measurement")
    for name in outputs:
        if name not in plant.states and name not in plant.measurements:
            known = (*plant.states, *plant.measurements)
            raise InputError(f"outputs: {name!r} is neither a state nor a measurement of {plant.name}"
                             f"{closest(name, known) if isinstance(name, str) else ''}; states {plant.states}"
                             + (f", measurements {tuple(plant.measurements)}" if plant.measurements else ""))
    if len(set(outputs)) != len(outputs):
        raise InputError(f"outputs must not repeat a name, got {outputs}")
    return outputs


def _array(value, field_name: str, expected: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{field_name} must be {expected}, got {type(value).__name__}") from None
    return arr


def _finite(arr: np.ndarray, field_name: str, names: Sequence[str] | None = None) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        where = np.argwhere(bad)[0]
        col = f", column {where[1]}" + (f" ({names[where[1]]})" if names else "") if arr.ndim == 2 else ""
        raise InputError(f"{field_name} must be finite (no NaN or inf: fill or cut missing samples before "
                         f"fitting); sample {where[0]}{col} is {float(arr[tuple(where)])!r}")


def _time(t) -> tuple[float, float, int]:
    """(t0, dt, N) of an evenly spaced, increasing time vector of N + 1 samples."""
    t = _array(t, "t", "a 1-D array of sample times in seconds")
    if t.ndim != 1 or len(t) < 2:
        raise InputError(f"t must be a 1-D array of at least 2 sample times, got shape {t.shape}")
    _finite(t, "t")
    steps = np.diff(t)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0))
        raise InputError(f"t must increase from sample to sample; t[{k}] = {float(t[k])!r}, "
                         f"t[{k + 1}] = {float(t[k + 1])!r}")
    dt = (t[-1] - t[0]) / (len(t) - 1)
    off = np.abs(steps - dt)
    if off.max() > 1e-6 * dt:  # a CSV's rounded times pass; a missing sample does not
        k = int(np.argmax(off))
        raise InputError(f"t must be evenly spaced (the input is held over each step, as simulate holds it); "
                         f"the mean step is {dt:.9g} s, t[{k + 1}] - t[{k}] = {steps[k]:.9g} s")
    return float(t[0]), float(dt), len(t) - 1


def _inputs(plant: Plant, u, N: int) -> np.ndarray:
    m = len(plant.inputs)
    if u is None or (m == 0 and np.size(u) == 0):  # a trajectory of a plant without inputs has u (N, 0)
        return np.zeros((N, m))
    if m == 0:
        raise InputError(f"u: {plant.name} has no inputs; u must be None")
    arr = _array(u, "u", f"an (N, {m}) array of the inputs {plant.inputs}")
    if arr.ndim == 1 and m == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] != m or len(arr) not in (N, N + 1):
        raise InputError(f"u must have shape ({N}, {m}) for the inputs {plant.inputs}, one row a step between "
                         f"the {N + 1} samples of t (or ({N + 1}, {m}): the last row, which acts on no sample, "
                         f"is dropped); got shape {arr.shape}")
    arr = arr[:N]
    _finite(arr, "u", plant.inputs)
    return arr


def _measured(y, N: int, outputs: tuple[str, ...]) -> np.ndarray:
    arr = _array(y, "y", f"an ({N + 1}, {len(outputs)}) array of the outputs {outputs}")
    if arr.ndim == 1 and len(outputs) == 1:
        arr = arr[:, None]
    if arr.shape != (N + 1, len(outputs)):
        raise InputError(f"y must have shape ({N + 1}, {len(outputs)}): one row per sample of t, one column per "
                         f"output {outputs}; got shape {arr.shape}")
    _finite(arr, "y", outputs)
    return arr


def _from_trajectory(plant: Plant, data, outputs):
    if not isinstance(data, Trajectory):
        raise InputError(f"data must be a Trajectory (t, u and the outputs' states), got {type(data).__name__}")
    if data.batch is not None:
        raise InputError(f"data must be a single run, got a batch of {data.batch}; fit its runs one by one")
    if data.inputs != plant.inputs:
        raise InputError(f"data: a trajectory of the inputs {data.inputs}, but {plant.name} has {plant.inputs}")
    if data.states != plant.states:  # measured outputs (a record's trajectory): its columns are the outputs
        outputs = _outputs(plant, data.states if outputs is None else outputs, len(data.states))
        if set(outputs) != set(data.states):
            raise InputError(f"data: a record of the outputs {data.states}; outputs must name those, got {outputs}")
        return data.t, data.u, np.column_stack([data[o] for o in outputs]), outputs
    outputs = _outputs(plant, outputs, None)
    y = np.column_stack([data[o] if o in plant.states else plant.measure(o, data.x) for o in outputs])
    return data.t, data.u, y, outputs


# --- running the model ---------------------------------------------------------------------------------

class _Model:
    """The plant, the data and the unknowns: outputs of one point, and the forward-difference Jacobian
    of the weighted residuals as batches."""

    def __init__(self, plant, t0, dt, u, y, outputs, unknowns, values, x0, criterion, weights, scale):
        self.plant, self.t0, self.dt, self.u_data, self.y = plant, t0, dt, u, y
        self.outputs, self.unknowns, self.criterion, self.weights = outputs, unknowns, criterion, weights
        self.values = values  # every named quantity's value at the start (fitted) or held
        self.x0 = x0
        self.scale = scale  # the optimiser's z is value / scale
        self.kind = kind(plant)
        self.step = SCIPY_STEP if self.kind == "scipy" else MUJOCO_STEP
        N = len(u)
        # A MuJoCo plant steps at its own step (the model's), k steps a sample, so that a record sampled
        # more slowly than the model steps is simulated as the model would be.
        self.k = max(1, math.ceil(dt / plant.dt - 1e-9)) if self.kind == "mujoco" else 1
        self.sim_dt = dt / self.k
        self.N = N
        self.built: dict[tuple, Plant] = {}

    # the point's quantities
    def named(self, z: np.ndarray) -> dict[str, float]:
        """Every quantity's value at the optimiser's point z (value / scale): held, then fitted."""
        out = dict(self.values)
        out.update({q.name: float(v) for q, v in zip(self.unknowns, np.asarray(z) * self.scale)})
        return out

    def plant_at(self, named: Mapping[str, float]) -> Plant:
        fitted = {q.name: named[q.name] for q in self.unknowns if q.kind == "plant"}
        if not fitted:
            return self.plant
        key = tuple(fitted.values())
        if key not in self.built:  # a MuJoCo plant compiles its model: a point's plant is built once
            if len(self.built) > 2 * len(self.unknowns) + 4:
                self.built.clear()
            self.built[key] = type(self.plant)(self.plant.preset,
                                               **{**self.plant.changed_params(preset=True), **fitted})
        return self.built[key]

    def plant_input(self, named) -> np.ndarray:
        m = len(self.plant.inputs)
        gain = np.array([named.get(f"{i}.gain", 1.0) for i in self.plant.inputs]) if m else np.ones(0)
        offset = np.array([named.get(f"{i}.offset", 0.0) for i in self.plant.inputs]) if m else np.zeros(0)
        return self.u_data * gain + offset

    def initial(self, named) -> np.ndarray:
        if self.x0 is not None:
            return self.x0
        return np.array([named[f"x0.{s}"] for s in self.plant.states])

    def read(self, named, x: np.ndarray) -> np.ndarray:
        """The outputs (..., p) of states (..., n) through the sensor; a measurement with the point's own
        parameters (the two tanks' outflow h2 / R2 moves with R2)."""
        plant = self.plant_at(named)
        cols = [x[..., plant.states.index(o)] if o in plant.states else plant.measure(o, x) for o in self.outputs]
        gain = np.array([named.get(f"{o}.gain", 1.0) for o in self.outputs])
        offset = np.array([named.get(f"{o}.offset", 0.0) for o in self.outputs])
        return np.stack(cols, axis=-1) * gain + offset

    def measured_states(self, named) -> np.ndarray:
        """The states behind every sample (prediction: every state measured), the sensor inverted."""
        gain = np.array([named.get(f"{o}.gain", 1.0) for o in self.outputs])
        offset = np.array([named.get(f"{o}.offset", 0.0) for o in self.outputs])
        values = (self.y - offset) / gain
        return values[:, [self.outputs.index(s) for s in self.plant.states]]

    # runs
    def run(self, plant, **kwargs) -> Trajectory:
        """A run of the model: MuJoCo's, the closed form of a scipy plant that has one (exact, and
        matrix products instead of one solve_ivp per held input), else the scipy simulation."""
        return plant.reference(**kwargs) if self.kind == "exact" else plant.simulate(**kwargs)

    def _held(self, u: np.ndarray) -> np.ndarray:
        return np.repeat(u, self.k, axis=-2) if self.k > 1 else u

    def _sampled(self, x: np.ndarray) -> np.ndarray:
        return x[..., ::self.k, :] if self.k > 1 else x

    def states(self, named) -> np.ndarray:
        """The model's states at the samples: (N+1, n) (simulation) or the predictions (N, n)."""
        plant, u = self.plant_at(named), self.plant_input(named)
        if self.criterion == "prediction":
            X = self.measured_states(named)[:-1]
            run = self.run(plant, x0=X, t_final=self.dt, u=self._held(u[:, None, :]), dt=self.sim_dt, t0=self.t0)
            return run.x[:, -1]
        run = self.run(plant, x0=self.initial(named), t_final=self.N * self.dt, u=self._held(u), dt=self.sim_dt,
                             t0=self.t0)
        return self._sampled(run.x)

    def target(self) -> np.ndarray:
        return self.y[1:] if self.criterion == "prediction" else self.y

    def residuals_of(self, named, states) -> np.ndarray:
        return ((self.read(named, states) - self.target()) * self.weights).ravel()

    def many_plants(self, plants) -> list[np.ndarray]:
        """The sampled states of each plant's run from the base point's x0 and input: one batch."""
        named = self.named(self.z_base)
        u = self._held(self.plant_input(named))
        if self.criterion == "prediction":
            X = self.measured_states(named)[:-1]
            U = self._held(self.plant_input(named)[:, None, :])
            if self.kind == "mujoco":
                runs = sim.simulate_many(plants, X, self.dt, U, self.sim_dt, t0=self.t0)
            else:  # N one-step runs of each plant: already one batch a plant
                runs = [self.run(p, x0=X, t_final=self.dt, u=U, dt=self.sim_dt, t0=self.t0) for p in plants]
            return [r.x[:, -1] for r in runs]
        x0, t_final = self.initial(named), self.N * self.dt
        if self.kind == "mujoco":
            return [self._sampled(r.x) for r in sim.simulate_many(plants, x0, t_final, u, self.sim_dt, t0=self.t0)]
        if self.kind == "exact":  # matrix products: a loop over the plants costs next to nothing
            return [p.reference(x0, t_final, u, self.sim_dt, t0=self.t0).x for p in plants]
        return self.stacked(plants, [named] * len(plants))

    def stacked(self, plants, named_list) -> list[np.ndarray]:
        """The runs of a scipy plant's points as one stacked solve_ivp: column j of the (n, B) state
        evaluates plants[j]'s own f from named_list[j]'s x0 under its input."""
        def rhs(t, X, U):
            if X.ndim == 1:
                return plants[0].f(t, X, U)
            return np.column_stack([p.f(t, X[:, j], U[:, j]) for j, p in enumerate(plants)])

        X0 = np.stack([self.initial(nm) for nm in named_list])
        U = np.stack([self._held(self.plant_input(nm)) for nm in named_list])
        t_final = self.N * self.dt
        try:
            run = integrate(plants[0], X0, t_final, U, self.sim_dt, self.t0, rhs=rhs, source="scipy",
                            **plants[0].solver)
        except SimulationError:
            # The stack steps as its hardest column needs and may run out of its evaluation budget at a kink
            # (an emptying tank) that each run alone passes: then each point runs alone.
            return [p.simulate(x, t_final, u, self.sim_dt, t0=self.t0).x for p, x, u in zip(plants, X0, U)]
        return list(run.x)

    def base_batch(self, named_list) -> list[np.ndarray]:
        """The sampled states of the base plant's runs from each point's x0 and input: one batch."""
        plant = self.plant_at(named_list[0])
        if self.criterion == "prediction":
            X = self.measured_states(named_list[0])[:-1]
            U = np.concatenate([self._held(self.plant_input(nm)[:, None, :]) for nm in named_list])
            run = self.run(plant, x0=np.tile(X, (len(named_list), 1)), t_final=self.dt, u=U, dt=self.sim_dt,
                                 t0=self.t0)
            return list(run.x[:, -1].reshape(len(named_list), len(X), -1))
        X0 = np.stack([self.initial(nm) for nm in named_list])
        U = np.stack([self._held(self.plant_input(nm)) for nm in named_list])
        run = self.run(plant, x0=X0, t_final=self.N * self.dt, u=U, dt=self.sim_dt, t0=self.t0)
        return [self._sampled(x) for x in run.x]

    def jacobian(self, z: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        """d residuals / d z by forward differences, each step inside the bounds; the runs as batches."""
        self.z_base = z
        named = self.named(z)
        h = self.step * np.maximum(np.abs(z), 1.0)
        h = np.where(z + h > ub, -h, h)  # step backwards at an upper bound
        points = []
        for i in range(len(z)):
            zi = z.copy()
            zi[i] += h[i]
            points.append(zi)
        by_plant = [i for i, q in enumerate(self.unknowns) if q.kind == "plant"]
        by_run = [i for i, q in enumerate(self.unknowns) if q.kind in ("input", "x0")]
        # states[i]: the run of column i; bases[i]: the unperturbed run it is differenced against, from the
        # same batch (a stacked scipy solve steps as its hardest column needs: its base is not a single run's)
        states: dict[int, np.ndarray] = {}
        bases: dict[int, np.ndarray] = {}
        if self.kind == "scipy" and self.criterion == "simulation" and by_plant and by_run:
            cols = by_plant + by_run  # every column in one stacked solve
            runs = self.stacked([self.plant_at(named)] + [self.plant_at(self.named(points[i])) for i in cols],
                                [named] + [self.named(points[i]) for i in cols])
            for i, x in zip(cols, runs[1:]):
                states[i], bases[i] = x, runs[0]
            base = runs[0]
        else:
            if by_plant:
                plants = [self.plant_at(named)] + [self.plant_at(self.named(points[i])) for i in by_plant]
                runs = self.many_plants(plants)
                for i, x in zip(by_plant, runs[1:]):
                    states[i], bases[i] = x, runs[0]
                base = runs[0]
            if by_run or not by_plant:
                runs = self.base_batch([named] + [self.named(points[i]) for i in by_run])
                for i, x in zip(by_run, runs[1:]):
                    states[i], bases[i] = x, runs[0]
                base = runs[0]
        # The model's outputs are differenced, not the residuals: y would cancel digits away where the
        # outputs are large beside their changes (a sensor's offset of 20 over a travel of 0.07).
        y0 = self.read(named, base)
        J = np.empty((y0.size, len(z)))
        for i, q in enumerate(self.unknowns):
            if q.kind == "output":  # the sensor's columns: the same states read through the moved sensor
                dy = self.read(self.named(points[i]), base) - y0
            else:
                dy = self.read(self.named(points[i]), states[i]) - self.read(named, bases[i])
            J[:, i] = (dy * self.weights).ravel() / h[i]
        return J


# --- the result ------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Identification:
    """A fitted plant (``dynmodels.identify``'s result).

    ``estimates``, ``stderr`` and ``interval`` (95 %) are dicts by fitted name (the plant's parameters and
    the sensor's or inputs' gains and offsets); the fitted initial state, when x0 was fitted, is ``x0``
    with ``x0_stderr``. ``covariance`` is over ``names`` (the fitted names, then "x0.<state>"), in their
    units. ``rmse`` and ``fit_percent`` are dicts by output: the root-mean-square error and the normalised
    fit 100 (1 - |y - y_model| / |y - mean(y)|) that identification tools report. ``plant`` is a normal
    loaded plant with the estimates as its parameters; ``y_model`` and ``residuals`` (y_model - y) are on
    the data's samples (from the second sample on, for the one-step prediction)."""

    plant: Plant
    names: tuple[str, ...]
    estimates: dict[str, float]
    stderr: dict[str, float]
    interval: dict[str, tuple[float, float]]
    covariance: np.ndarray
    x0: np.ndarray
    x0_stderr: dict[str, float] | None
    values: dict[str, float]  # every sensor and input gain and offset used, fitted or held
    outputs: tuple[str, ...]
    criterion: str
    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    y_model: np.ndarray
    residuals: np.ndarray
    rmse: dict[str, float]
    fit_percent: dict[str, float]
    sigma: float  # the residual standard deviation (weighted units), s
    dof: int
    evaluations: int  # runs of the model: single runs plus the runs inside the Jacobian's batches
    jacobians: int
    message: str
    start: dict[str, float] = field(default_factory=dict)

    def simulate_outputs(self, t, u, x0=None) -> np.ndarray:
        """The fitted model's outputs (N+1, p) on another record's t and u from x0 (None: the fitted x0)."""
        return _simulate_outputs(self, t, u, self.x0 if x0 is None else x0)

    def validate(self, t, u, y, x0="fit", **options) -> Identification:
        """The fitted model on another record: its outputs from x0 (``"fit"``: the initial state estimated
        from that record with every parameter held, as the benchmarks' protocol has it; an array: that
        state), with its ``rmse`` and ``fit_percent``; ``options`` go to ``identify`` (``tolerance``,
        ``max_evaluations``).

        Returns
        -------
        Identification
            With no parameters fitted (only x0 when ``"fit"``).
        """
        return identify(self.plant, t=t, u=u, y=y, params=[], outputs=self.outputs, x0=x0,
                        values=self.values, **options)

    def to_dict(self) -> dict:
        """A JSON-ready summary: the estimates, errors, intervals, fit figures and counts (a number that is
        not finite, the fit of a constant output, is None: JSON has no NaN)."""
        return _json_safe({"plant": self.plant.name, "criterion": self.criterion, "outputs": list(self.outputs),
                "estimates": self.estimates, "stderr": self.stderr,
                "interval_95": {k: list(v) for k, v in self.interval.items()},
                "start": self.start, "values": self.values,
                "x0": dict(zip(self.plant.states, map(float, self.x0))), "x0_stderr": self.x0_stderr,
                "rmse": self.rmse, "fit_percent": self.fit_percent, "sigma": self.sigma, "dof": self.dof,
                "evaluations": self.evaluations, "jacobians": self.jacobians, "samples": len(self.t),
                "message": self.message})

    def markdown(self) -> str:
        """The estimates and fit figures as Markdown tables."""
        units = {p.name: p.unit for p in self.plant.parameters}
        rows = ["| parameter | estimate | std. error | 95 % interval | unit |", "|---|---|---|---|---|"]
        for k, v in self.estimates.items():
            lo, hi = self.interval[k]
            rows.append(f"| {k} | {v:.6g} | {self.stderr[k]:.3g} | [{lo:.6g}, {hi:.6g}] | {units.get(k, '')} |")
        fit = ["| output | RMSE | fit (%) |", "|---|---|---|"]
        fit += [f"| {o} | {self.rmse[o]:.6g} | {self.fit_percent[o]:.2f} |" for o in self.outputs]
        return (f"## {self.plant.name}: {self.criterion} error, {len(self.t)} samples\n\n" + "\n".join(rows)
                + "\n\n" + "\n".join(fit) + f"\n\n{self.evaluations} model runs ({self.jacobians} Jacobians); "
                f"{self.message}\n")

    def plot(self, path=None):
        """Measured against modelled outputs and the residuals, one column per output; a matplotlib
        Figure, saved as a PNG when ``path`` is given (atomically)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from .plot import save

        p = len(self.outputs)
        fig = Figure(figsize=(6.4 * min(p, 2), 4.8), layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(2, p, sharex=True, squeeze=False, height_ratios=[2, 1])
        t = self.t if self.criterion == "simulation" else self.t[1:]
        for j, o in enumerate(self.outputs):
            top, bottom = axes[0, j], axes[1, j]
            top.plot(t, self.y[-len(t):, j], ".", ms=2.5, color="0.35", label="measured")
            top.plot(t, self.y_model[:, j], color="C3", lw=1.2,
                     label=f"{self.plant.name} fitted ({self.criterion}): fit {self.fit_percent[o]:.1f} %")
            top.set_ylabel(o)
            top.legend(loc="best", fontsize=8)
            bottom.plot(t, self.residuals[:, j], color="C0", lw=0.8)
            bottom.axhline(0.0, color="0.5", lw=0.6)
            bottom.set_ylabel(f"residual (RMSE {self.rmse[o]:.3g})")
            bottom.set_xlabel("t (s)")
        fig.suptitle(", ".join(f"{k} = {v:.4g} ± {self.stderr[k]:.2g}" for k, v in self.estimates.items()) or
                     self.plant.name, fontsize=9)
        if path is not None:
            save(fig, path)
        return fig


def _json_safe(value):
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _fit_figures(y, y_model, outputs) -> tuple[dict, dict]:
    err = y_model - y
    rmse = {o: float(np.sqrt(np.mean(err[:, j] ** 2))) for j, o in enumerate(outputs)}
    spread = np.linalg.norm(y - y.mean(axis=0), axis=0)
    fit = {o: float(100.0 * (1.0 - np.linalg.norm(err[:, j]) / spread[j])) if spread[j] > 0 else float("nan")
           for j, o in enumerate(outputs)}
    return rmse, fit


def _simulate_outputs(result: Identification, t, u, x0) -> np.ndarray:
    plant = result.plant
    t0, dt, N = _time(t)
    u = _inputs(plant, u, N)
    x0 = _initial(plant, x0)
    model = _Model(plant, t0, dt, u, np.zeros((N + 1, len(result.outputs))), result.outputs, (), result.values,
                   x0, "simulation", np.ones(len(result.outputs)), np.ones(0))
    return model.read(result.values, model.states(result.values))


def _initial(plant, x0):
    x0 = state_vector(x0, plant.states, "x0")
    plant.check_state(x0)
    return x0


# --- the fit -----------------------------------------------------------------------------------------------

def _bounds(plant: Plant, unknowns, start, bounds) -> tuple[np.ndarray, np.ndarray]:
    ranges = {p.name: p.range for p in plant.parameters}
    lb, ub = np.full(len(unknowns), -np.inf), np.full(len(unknowns), np.inf)
    for i, q in enumerate(unknowns):
        if q.kind == "plant" and ranges[q.name] in ("positive", "nonnegative"):
            lb[i] = 0.0
    for name, pair in (bounds or {}).items():
        idx = [i for i, q in enumerate(unknowns) if q.name == name]
        if not idx:
            raise ParameterError(f"bounds: {name!r} is not fitted; fitted: {', '.join(q.name for q in unknowns)}")
        try:
            lo, hi = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise InputError(f"bounds[{name!r}] must be a pair (low, high) of numbers, got {pair!r}") from None
        if not lo < hi:
            raise InputError(f"bounds[{name!r}] must have low < high, got {pair!r}")
        lb[idx[0]], ub[idx[0]] = max(lb[idx[0]], lo), min(ub[idx[0]], hi)
    for i, q in enumerate(unknowns):
        if not lb[i] < start[q.name] < ub[i] and not (lb[i] == 0 == start[q.name] == ub[i]):
            raise ParameterError(f"{q.name}: the starting value {start[q.name]!r} must lie strictly inside its "
                                 f"bounds ({lb[i]!r}, {ub[i]!r}); give values={{{q.name!r}: ...}}")
    return lb, ub


def _scales(unknowns, start) -> np.ndarray:
    # The optimiser works on value / scale, so that a moment of inertia of 1e-6 and a stiffness of 1e4
    # move alike; the scale is the starting value's magnitude (1 where it is 0).
    return np.array([abs(start[q.name]) or 1.0 for q in unknowns])


def _rank_check(unknowns, J: np.ndarray, tol: float, where: str) -> None:
    """IdentificationError when the scaled Jacobian's columns are dependent, naming the combination."""
    norms = np.linalg.norm(J, axis=0)
    for i, q in enumerate(unknowns):
        if not norms[i] > tol * norms.max():  # a column of rounding noise alone would look independent
            raise IdentificationError(f"{q.name} cannot be identified from these data: the outputs do not change "
                                      f"with it {where} (hold it, or measure an output it moves)", [q.name])
    unit = J / norms
    s = np.linalg.svd(unit, compute_uv=False)
    if s[-1] < tol * s[0]:
        # The smallest set of them that is still dependent: drop a parameter (the least involved first)
        # while the rest stay singular; a component of difference noise is dropped so, and a parameter
        # whose column is small but needed is kept.
        _, _, vt = np.linalg.svd(unit, full_matrices=False)
        part = list(range(len(unknowns)))
        for i in np.argsort(np.abs(vt[-1])):
            rest = [j for j in part if j != i]
            if len(rest) >= 2 and np.linalg.svd(unit[:, rest], compute_uv=False)[-1] < tol * s[0]:
                part = rest
        _, _, vt = np.linalg.svd(unit[:, part], full_matrices=False)
        v = vt[-1] / norms[part]  # back from unit columns to relative changes (z is value / start)
        v = v * np.sign(v[0]) / np.abs(v).min()  # the first named change positive, the least of magnitude 1
        names = [unknowns[j].name for j in part]
        direction = dict(zip(names, map(float, v)))
        combination = " : ".join(f"{c:+.3g} d{k}/{k}" for k, c in direction.items())
        raise IdentificationError(
            f"{', '.join(names)} cannot be identified together from these data: {where} the outputs do not change "
            f"along the relative changes {combination} (singular value {s[-1] / s[0]:.1e} of the largest, below "
            f"{tol:g}); hold one of them at a known value, or add data that separates them", names, direction)


def identify(plant, data=None, *, t=None, u=None, y=None, params: Sequence[str] = (), outputs=None, x0=None,
             values: Mapping[str, float] | None = None, bounds: Mapping[str, tuple[float, float]] | None = None,
             criterion: str = "simulation", weights=None, max_evaluations: int = 200,
             tolerance: float = 1e-10) -> Identification:
    """Fit ``params`` of ``plant`` to measured inputs ``u`` and outputs ``y`` by least squares.

    Parameters
    ----------
    plant : str or Plant
        A plant's name or a loaded plant (its parameters, preset included, are the held values and the
        starting values of the fitted ones).
    data : Trajectory, optional
        A run standing for (t, u, y): y is its ``outputs``' states (or measurements); or a measured
        record's trajectory whose "states" are the plant's outputs by name
        (``dynmodels.datasets.Record.trajectory``).
    t : array_like
        The sample times (N+1,), evenly spaced and increasing.
    u : array_like, optional
        The inputs (N, m), u[k] held over [t[k], t[k+1]) as ``simulate`` holds it ((N+1, m): the last row,
        which acts on no sample, is dropped); None: zero.
    y : array_like
        The measured outputs (N+1, p), one column per name of ``outputs``.
    params : sequence of str
        What is fitted: the plant's parameters, and "<output>.gain", "<output>.offset", "<input>.gain",
        "<input>.offset" of the affine sensor and input maps. May be empty when x0 is fitted.
    outputs : sequence of str, optional
        What the columns of y measure: states or the plant's ``measurements``; None: every state (or the
        book's outputs) when the column count says so.
    x0 : None, array_like or "fit"
        The initial state: None, the plant's ``x0``; an array (n,); "fit": estimated with the parameters
        (starting from the plant's x0 with every measured state read from y[0]).
    values : dict, optional
        Starting values of fitted quantities, and the values of held gains and offsets (default 1 and 0).
    bounds : dict, optional
        {name: (low, high)} within the parameter's range.
    criterion : {"simulation", "prediction"}, default "simulation"
        The simulation (output) error, or the one-step-ahead prediction error from every measured state
        (outputs must be every state; x0 is not used).
    weights : array_like, optional
        (p,) weights of the outputs' residuals; None: 1 / the spread (standard deviation) of each output,
        so that outputs in different units count alike.
    max_evaluations : int, default 200
        The optimiser's budget of residual evaluations (``least_squares``' max_nfev).
    tolerance : float, default 1e-10
        ``least_squares``' xtol, ftol and gtol: it stops when a step changes the scaled parameters, the
        cost or the gradient by less than this (1e-10 brings noise-free data back to about 1e-9).

    Returns
    -------
    Identification
        Estimates, standard errors, 95 % intervals, covariance, fit figures, the fitted plant and a plot.

    Raises
    ------
    InputError
        Bad data: lengths that do not match, NaN, a time that does not increase or is unevenly spaced, an
        unknown output, a bad criterion, x0 or weights.
    ParameterError
        An unknown or repeated parameter, a whole-number parameter, a start outside its bounds.
    IdentificationError
        The Jacobian at the start is singular: the message names the combination the data cannot fix.
    SimulationError
        The run at the starting values fails.

    Examples
    --------
    >>> import numpy as np, dynmodels
    >>> p = dynmodels.load("pendulum")                  # M l^2 theta'' = u - M g l sin(theta): (1.3)
    >>> run = p.simulate(t_final=3.0, u=np.sin(np.arange(300)[:, None] / 20))
    >>> try:
    ...     dynmodels.identify(p, data=run, params=["M", "l", "g"], outputs=["theta"])
    ... except dynmodels.IdentificationError as err:
    ...     print(sorted(err.names))
    ['M', 'g', 'l']
    """
    from scipy.optimize import least_squares
    from scipy.stats import t as student

    plant = _as_plant(plant)
    if criterion not in CRITERIA:
        raise InputError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    if data is not None:
        if t is not None or u is not None or y is not None:
            raise InputError("give data (a Trajectory) or t, u and y, not both")
        t, u, y, outputs = _from_trajectory(plant, data, outputs)
    if t is None or y is None:
        raise InputError("t and y are required (or data, a Trajectory)")
    t0, dt, N = _time(t)
    u = _inputs(plant, u, N)
    y_arr = _array(y, "y", "an array of the measured outputs")
    outputs = _outputs(plant, outputs, y_arr.shape[1] if y_arr.ndim == 2 else 1)
    y = _measured(y_arr, N, outputs)
    if isinstance(params, str):
        params = [params]
    unknowns = [_unknown(plant, name, outputs, "params") for name in params]
    if len({q.name for q in unknowns}) != len(unknowns):
        raise ParameterError(f"params must not repeat a name, got {list(params)}")
    held = {}
    for name, v in (values or {}).items():
        q = _unknown(plant, name, outputs, "values")
        v = _array(v, f"values[{name!r}]", "a number")
        if v.ndim or not np.isfinite(v):
            raise InputError(f"values[{name!r}] must be a finite number, got {v!r}")
        if q.kind == "plant" and name not in params:
            raise ParameterError(f"values[{name!r}]: a held plant parameter is the plant's own; "
                                 f"load({plant.name!r}, {name}=...) instead")
        held[name] = float(v)
    start = {q.name: held.get(q.name, plant.params[q.name] if q.kind == "plant"
                              else (1.0 if q.field == "gain" else 0.0)) for q in unknowns}
    maps = {k: v for k, v in held.items() if _sensor_name(k)}
    for name, v in list(maps.items()):
        if _sensor_name(name)[1] == "gain" and v == 0 and name not in params:
            raise InputError(f"values[{name!r}]: a held gain of 0 reads nothing")

    if criterion == "prediction":
        if isinstance(x0, str) or x0 is not None:
            raise InputError("x0: the one-step prediction starts every step from the measured state; give x0=None")
        if sorted(outputs) != sorted(plant.states):
            raise InputError(f"criterion='prediction' needs every state measured: outputs must be the states "
                             f"{plant.states}, got {outputs}")
        x0_fixed = None
    elif isinstance(x0, str):
        if x0 != "fit":
            raise InputError(f"x0 must be None, an array of {len(plant.states)} numbers or 'fit', got {x0!r}")
        x0_fixed = None
        guess = plant.x0
        for j, o in enumerate(outputs):
            if o in plant.states:
                gain, off = maps.get(f"{o}.gain", start.get(f"{o}.gain", 1.0)), maps.get(
                    f"{o}.offset", start.get(f"{o}.offset", 0.0))
                guess[plant.states.index(o)] = (y[0, j] - off) / gain
        unknowns += [_Unknown(f"x0.{s}", "x0", i, s) for i, s in enumerate(plant.states)]
        start.update({f"x0.{s}": float(v) for s, v in zip(plant.states, guess)})
    else:
        x0_fixed = plant.x0 if x0 is None else _initial(plant, x0)
    if not unknowns:
        raise ParameterError("params: nothing to fit; name at least one parameter (or x0='fit')")
    if weights is None:
        spread = y.std(axis=0)
        weights = np.where(spread > 0, 1.0 / np.where(spread > 0, spread, 1.0), 1.0)
    else:
        weights = _array(weights, "weights", f"{len(outputs)} positive numbers")
        if weights.shape != (len(outputs),) or not np.all(np.isfinite(weights)) or (weights <= 0).any():
            raise InputError(f"weights must be {len(outputs)} positive finite numbers (one per output), "
                             f"got {weights!r}")
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, (int, np.integer)) or max_evaluations < 1:
        raise InputError(f"max_evaluations must be a whole number >= 1, got {max_evaluations!r}")
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not 1e-15 <= tolerance < 1:
        raise InputError(f"tolerance must be a number in [1e-15, 1), got {tolerance!r}")
    lb_v, ub_v = _bounds(plant, unknowns, start, bounds)
    scale = _scales(unknowns, start)
    z0 = np.array([start[q.name] for q in unknowns]) / scale
    lb, ub = lb_v / scale, ub_v / scale
    model = _Model(plant, t0, dt, u, y, outputs, tuple(unknowns), {k: v for k, v in maps.items() if k not in params},
                   x0_fixed, criterion, weights, scale)

    count = {"runs": 0, "jacobians": 0}
    failed = {"value": None}

    def residuals(z):
        named = model.named(z)
        try:
            r = model.residuals_of(named, model.states(named))
        except (SimulationError, InputError, ParameterError) as err:
            # a trial point the plant cannot run (unstable, x0 outside its domain, a model MuJoCo will not
            # compile): a large residual rejects the step, and the trust region shrinks
            failed["value"] = err
            return np.full(N * len(outputs) + (len(outputs) if criterion == "simulation" else 0), 1e6)
        finally:
            count["runs"] += 1
        return r

    def jacobian(z):
        count["jacobians"] += 1
        count["runs"] += 1 + len(z)
        return model.jacobian(z, lb, ub)

    # Before the fit: the run at the start (its failure is the caller's), then the rank of the Jacobian.
    try:
        count["runs"] += 1
        model.residuals_of(model.named(z0), model.states(model.named(z0)))
    except SimulationError as err:
        raise SimulationError(f"{plant.name} at the starting values {_text(start, unknowns)}: {err}", err.time,
                              err.state) from None
    _rank_check(unknowns, jacobian(z0), RANK_TOL[model.kind], "at the starting values")
    fit = least_squares(residuals, z0, jac=jacobian, bounds=(lb, ub), method="trf", x_scale="jac",
                        xtol=tolerance, ftol=tolerance, gtol=tolerance, max_nfev=max_evaluations)
    z = fit.x
    named = model.named(z)
    states = model.states(named)
    J = jacobian(z)
    count["runs"] += 1
    r = model.residuals_of(named, states)
    M, P = len(r), len(z)
    dof = max(M - P, 1)
    s2 = float(r @ r) / dof
    _, sv, vt = np.linalg.svd(J, full_matrices=False)
    inv = np.zeros_like(sv)
    inv[sv > sv[0] * 1e-12] = 1.0 / sv[sv > sv[0] * 1e-12] ** 2
    cov = s2 * (vt.T * inv) @ vt * np.outer(scale, scale)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    quantile = float(student.ppf(0.975, dof))
    estimates = {q.name: named[q.name] for q in unknowns if q.kind != "x0"}
    stderr = {q.name: float(se[i]) for i, q in enumerate(unknowns) if q.kind != "x0"}
    interval = {k: (estimates[k] - quantile * stderr[k], estimates[k] + quantile * stderr[k]) for k in estimates}
    y_model = model.read(named, states)
    target = model.target()
    rmse, fit_pct = _fit_figures(target, y_model, outputs)
    x0_fit = model.initial(named) if criterion == "simulation" else plant.x0
    x0_se = ({q.field: float(se[i]) for i, q in enumerate(unknowns) if q.kind == "x0"}
             if x0_fixed is None and criterion == "simulation" else None)
    message = fit.message.rstrip(".") if failed["value"] is None else (
        f"{fit.message.rstrip('.')} (trial points where the plant could not run were rejected, the last: "
        f"{failed['value']})")
    unit = np.linalg.svd(J / np.where(np.linalg.norm(J, axis=0) > 0, np.linalg.norm(J, axis=0), 1.0),
                         compute_uv=False)
    if unit[-1] < RANK_TOL[model.kind] * unit[0]:
        message += (f"; the Jacobian at the optimum is nearly singular (singular value {unit[-1] / unit[0]:.1e} of "
                    f"the largest): some combination of the parameters is barely fixed by the data, and the "
                    f"standard errors along it are not to be trusted")
    sensor_values = {f"{o}.{w}": named.get(f"{o}.{w}", 1.0 if w == "gain" else 0.0)
                     for o in (*outputs, *plant.inputs) for w in SENSOR_FIELDS}
    return Identification(
        plant=model.plant_at(named), names=tuple(q.name for q in unknowns), estimates=estimates, stderr=stderr,
        interval=interval, covariance=cov, x0=np.asarray(x0_fit, float), x0_stderr=x0_se, values=sensor_values,
        outputs=outputs, criterion=criterion, t=np.asarray(t, float), u=u, y=y, y_model=y_model,
        residuals=y_model - target, rmse=rmse, fit_percent=fit_pct, sigma=math.sqrt(s2), dof=dof,
        evaluations=count["runs"], jacobians=count["jacobians"], message=message,
        start={q.name: start[q.name] for q in unknowns})


def _text(values: Mapping[str, float], unknowns) -> str:
    return ", ".join(f"{q.name} = {values[q.name]:.6g}" for q in unknowns)



