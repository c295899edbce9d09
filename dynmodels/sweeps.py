"""Parameter sweeps: one run (or one batch of runs) of a plant at every point of a grid of parameters,
as one labelled xarray Dataset, run in this process or as Ray tasks.

    >>> import dynmodels, numpy as np
    >>> ds = dynmodels.sweep("cartpole", {"l": np.linspace(0.5, 2, 4), "M": [1, 2]}, t_final=0.5)
    >>> theta = ds["theta"].sel(l=0.5, M=2)      # (time,): bit for bit load("cartpole", l=0.5, M=2).simulate(...)
    >>> bool((theta.values == dynmodels.load("cartpole", l=0.5, M=2).simulate(t_final=0.5)["theta"]).all())
    True
    >>> dynmodels.sweeps.dataset_to_file(ds, "sweep.nc")  # or sweep(..., out=...); xarray.load_dataset reads it
    PosixPath('sweep.nc')

The grid is the outer product of its value lists, in the dict's order (which is the order of the
Dataset's dimensions). Every point is checked before any run: the names and values of the grid and of
``params`` (the same range checks as ``load``, each failure naming its point), the run arguments against
the first point, the memory of the whole result and, with ``out``, the file. A MuJoCo plant compiles one
model per point (the cart-pole's: 5 MB, most of it the skybox texture, and 25 ms, as long as 2000 of its
steps), so its models are built chunk by chunk (side by side on the cores: MuJoCo's compile releases
the GIL), just before their chunk runs, and dropped after it: a point that MuJoCo itself refuses to
compile, or whose step differs from the first point's when ``dt`` is not given (no plant's parameters
change its step today), stops the sweep before its chunk runs, naming the point. (A scipy plant has no
model to compile: its points' steps are all compared before any run.) A point whose run fails
(``SimulationError``) stops the sweep too, naming the point (and the run of a batch): a sweep returns
whole or not at all, and nothing is written.

Layout of the Dataset (docs/sweeps.md):

* dimensions: one per grid parameter (coordinate: its values, attrs ``units`` and ``long_name``), then
  ``run`` (0..B-1, only when ``x0`` is an (B, n) batch or ``u`` an (B, N, m) array), then ``time``;
* one float64 variable per state, per input and per MuJoCo signal (the vehicle's ``X``), each over
  (*grid, [run], time). An input is held over [t_k, t_k+1) and so has one value less than the states:
  it is stored on the same ``time`` dimension with NaN at the last sample (as a trajectory's CSV does),
  so that every variable shares one time axis;
* attrs: ``plant``, ``source`` ("mujoco" or "scipy"), ``dt``, ``integrator`` (and an OdePlant's ``rtol``
  and ``atol``), ``t0``, ``t_final``, ``preset`` (when one is given), ``dynmodels_version``, and
  ``param_<name>`` for every parameter not in the grid (its value at every point).

``engine="ray"`` sends the same chunks as Ray tasks to the cluster that ``ray.init`` connected to (a
local one is started with ``ray.init()`` when none is; ``ray_address=`` connects to an existing one)
and gathers them in order: the numbers are bit for bit those of the local engine.
"""

from __future__ import annotations

import functools
import itertools
import math
import numbers
import sys
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import limits, sim
from .errors import DynmodelsError, InputError, OutputError, ParameterError, SimulationError
from .files import atomic_path, check_output
from .inputs import is_batch, prepare, prepare_batch
from .params import closest, resolve
from .plant import MujocoPlant
from .plants import plant_class

ENGINES = ("local", "ray")
SUFFIXES = (".nc",)
RAY_HINT = 'pip install "dynmodels[ray]"'


# --- checks before any run ------------------------------------------------------------------------------

def _grid(cls, grid, fixed: Mapping) -> tuple[tuple[str, ...], tuple[np.ndarray, ...]]:
    """(names, values) of a grid {name: [numbers]}: known parameters, non-empty lists of distinct
    numbers, none of them also in ``fixed``; InputError or ParameterError naming the entry otherwise."""
    if not isinstance(grid, Mapping) or not grid:
        raise InputError(f"grid must be a non-empty dict {{parameter: [values]}} of {cls.name}'s parameters "
                         f"({', '.join(p.name for p in cls.parameters)}), got {grid!r}")
    known = [p.name for p in cls.parameters]
    names, values = [], []
    for key, raw in grid.items():
        if not isinstance(key, str) or key not in known:
            raise ParameterError(f"{cls.name}: unknown parameter {key!r} in grid"
                                 f"{closest(key, known) if isinstance(key, str) else ''}; parameters: "
                                 f"{', '.join(known)}")
        if key in fixed:
            raise InputError(f"parameter {key!r} is both in grid and in params; give it in one of them")
        field = f"grid[{key!r}]"
        if isinstance(raw, (str, bytes)) or not np.iterable(raw):
            raise InputError(f"{field} must be a list of numbers (one value is a list of one), got {raw!r}")
        entries = list(raw)
        if not entries:
            raise InputError(f"{field} must hold at least one value, got an empty list")
        out = np.empty(len(entries))
        for i, v in enumerate(entries):
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
                raise InputError(f"{field} must be a list of numbers; entry {i} is {v!r} ({type(v).__name__})")
            try:
                out[i] = float(v)
            except OverflowError:
                raise InputError(f"{field}: entry {i} is an integer beyond float64") from None
        _, first, counts = np.unique(out, return_index=True, return_counts=True)
        if (counts > 1).any():
            dup = float(out[np.sort(first[counts > 1])[0]])
            raise InputError(f"{field} must hold distinct values (each is a coordinate); {dup!r} is there "
                             f"{int(counts[counts > 1][0])} times")
        names.append(key)
        values.append(out)
    return tuple(names), tuple(values)


def point_text(point: Mapping[str, float]) -> str:
    """'l=0.5, M=2.0': a grid point as the messages name it (each value's repr: exact)."""
    return ", ".join(f"{k}={float(v)!r}" for k, v in point.items())


def _check_points(cls, preset, fixed, dims, values) -> list[dict[str, float]]:
    """Every point's parameters through the checks ``load`` makes (dynmodels.params.resolve): the
    preset and the fixed parameters once, then each point, a failure naming the point."""
    resolve(cls.name, cls.parameters, cls.presets, preset, fixed)  # a bad preset or params: not a point's fault
    points = []
    for combo in itertools.product(*values):
        point = dict(zip(dims, (float(v) for v in combo)))
        try:
            resolve(cls.name, cls.parameters, cls.presets, preset, {**fixed, **point})
        except ParameterError as err:
            raise ParameterError(f"grid point {point_text(point)}: {err}") from None
        points.append(point)
    return points


def _build(cls, preset, fixed, point):
    """The plant of one point; MuJoCo's refusal to compile it is a ParameterError naming the point."""
    try:
        return cls(preset, **fixed, **point)
    except ParameterError as err:
        raise ParameterError(f"grid point {point_text(point)}: {err}") from None


def _check_step(plant, point, step: float) -> None:
    """With dt not given every point runs at its own default step, which must be the first point's (one
    time axis for the whole Dataset)."""
    if plant.dt != step:
        raise InputError(f"dt: grid point {point_text(point)} has the default step {plant.dt!r} s, the first "
                         f"point {step!r} s; pass dt to run every point at one step")


def _check_chunk(chunk, n_points: int, field: str = "chunk") -> int | None:
    if chunk is None:
        return None
    if isinstance(chunk, (bool, np.bool_)) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise InputError(f"{field} must be a whole number >= 1 (points per rollout call) or None, got {chunk!r}")
    return min(int(chunk), n_points)


# --- running points -------------------------------------------------------------------------------------

def run_points(plants, x0, t_final, u, dt, t0, integrator, threads=None) -> list:
    """The runs of a sweep's points: the one place a sweep runs (a test that a sweep checks everything
    before it runs replaces it).

    MuJoCo plants of one class run through ``dynmodels.sim.simulate_many`` (one mujoco.rollout call over
    every (model, run) pair, on a pool of ``threads``: a Ray task's share of its node), scipy plants as a
    loop of ``simulate``, a batch row by row (a stacked scipy batch is not bit for bit its single runs), so
    that every run is the same single run.

    Parameters
    ----------
    plants : list of Plant
        The points' plants, of one class.
    x0, t_final, u, dt, t0, integrator
        Those of ``Plant.simulate``, the same for every plant.
    threads : int, optional
        The pool's threads (MuJoCo plants); None: ``sim.cores()``.

    Returns
    -------
    list of Trajectory
        One a plant (batched where x0 or u is a batch), each bit for bit ``plant.simulate(...)``.

    Raises
    ------
    SimulationError
        A run failed; ``run`` and ``plant_index`` name it (``sim.run_error``).

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import sweeps
    >>> runs = sweeps.run_points([dynmodels.load("pendulum", l=l) for l in (0.5, 1.0)], None, 0.1, None, None,
    ...                          0.0, None)
    >>> [r.x.shape for r in runs]
    [(11, 2), (11, 2)]
    """
    if plants and isinstance(plants[0], MujocoPlant):
        return sim.simulate_many(plants, x0, t_final, u, dt, t0=t0, integrator=integrator, threads=threads)
    if not is_batch(x0, u):
        return [p.simulate(x0, t_final, u, dt, t0=t0, integrator=integrator) for p in plants]
    from .trajectory import Trajectory

    runs = len(x0) if np.ndim(x0) == 2 else len(u)
    out = []
    for p in plants:
        rows = []
        for b in range(runs):
            try:
                rows.append(p.simulate(x0[b] if np.ndim(x0) == 2 else x0, t_final,
                                       u[b] if u is not None and np.ndim(u) == 3 else u, dt, t0=t0,
                                       integrator=integrator))
            except SimulationError as err:  # named as simulate_many names it
                raise sim.run_error(err, b, None) from None
        out.append(Trajectory.stack(rows))
    return out


def _at_point(err: SimulationError, point) -> SimulationError:
    """``err`` of one grid point's run(s), named by the point (and its run, in a batch)."""
    run = getattr(err, "run", None)
    where = f"grid point {point_text(point)}" + (f", run {run}" if run is not None else "")
    return SimulationError(f"{where}: {getattr(err, 'detail', str(err))}", err.time, err.state)


def _run_chunk(job: dict, points: list[dict[str, float]]) -> dict:
    """Build the plants of ``points``, run them (``run_points``) and return their numbers stacked:
    ``x`` (k, [B], T, n), ``u`` (k, [B], T-1, m), ``signals`` {name: (k, [B], T)}, ``t``, ``meta``.
    Module level so that a Ray worker runs exactly this; errors name the point."""
    cls = plant_class(job["name"])
    build = functools.partial(_build, cls, job["preset"], job["fixed"])
    threads = min(job["threads"], len(points))
    if threads > 1:  # MuJoCo's compile releases the GIL: a chunk's models are built side by side, in order
        with ThreadPoolExecutor(threads) as pool:
            plants = list(pool.map(build, points))
    else:
        plants = [build(point) for point in points]
    if job["dt"] is None:
        for point, p in zip(points, plants):
            _check_step(p, point, job["step"])
    try:
        trajs = run_points(plants, job["x0"], job["t_final"], job["u"], job["dt"], job["t0"], job["integrator"],
                            job["threads"])
    except SimulationError as err:
        index = getattr(err, "plant_index", None)  # simulate_many names the plant of a list of several
        if index is not None:
            raise _at_point(err, points[index]) from None
        if len(points) == 1:
            raise _at_point(err, points[0]) from None
        # which point failed: rerun them one by one (cheap next to a failed sweep) to name it
        for point, p in zip(points, plants):
            try:
                run_points([p], job["x0"], job["t_final"], job["u"], job["dt"], job["t0"], job["integrator"])
            except SimulationError as one:
                raise _at_point(one, point) from None
        raise SimulationError(f"grid points {'; '.join(map(point_text, points))}: {err}", err.time,
                              err.state) from None
    first = trajs[0]
    return {"t": first.t, "x": np.stack([tr.x for tr in trajs]), "u": np.stack([tr.u for tr in trajs]),
            "signals": {k: np.stack([tr.signals[k] for tr in trajs]) for k in first.signals},
            "source": first.source, "meta": {k: v for k, v in first.meta.items() if k not in ("params", "preset")}}


def _ray_chunk(job: dict, points: list) -> dict:
    """``_run_chunk`` in a Ray worker; a DynmodelsError comes back as a value (its class, message and a
    SimulationError's time and state), since SimulationError does not survive pickling as an exception."""
    try:
        return _run_chunk(job, points)
    except DynmodelsError as err:
        return {"error": (type(err).__name__, str(err), getattr(err, "time", None), getattr(err, "state", None))}


def _reraise(record) -> None:
    from . import errors

    kind, message, time, state = record
    cls = getattr(errors, kind, DynmodelsError)
    if issubclass(cls, SimulationError):
        raise cls(message, time, state)
    raise cls(message)


def ray_module():
    """The ray module, imported where ``engine="ray"`` asks for it.

    Returns
    -------
    module
        ``ray``.

    Raises
    ------
    DynmodelsError
        Ray is not installed: the message says how (Ray is the optional extra ``dynmodels[ray]``, never
        needed by the rest of dynmodels).
    """
    try:
        import ray
    except ImportError:
        raise DynmodelsError(f"engine='ray' needs Ray, which is not installed: {RAY_HINT}") from None
    return ray


_remote_cache: dict = {}


def _connect(ray, ray_address) -> None:
    """Connect to Ray: ``ray_address`` (``"auto"``, ``"ray://host:10001"``, ...) when given, else the
    cluster this process already joined, else ``ray.init()``: a new local Ray instance on this machine."""
    if not ray.is_initialized():
        ray.init(address=ray_address)
    elif ray_address is not None:
        raise InputError(f"ray_address={ray_address!r}: Ray is already initialised in this process; call "
                         f"ray.shutdown() first, or leave ray_address out to use the cluster it is connected to")


def _ray_engine(ray, job, chunks, progress):
    """Each chunk as a Ray task of ``_ray_chunk``, yielded in order as soon as it and those before it
    have ended; ``progress`` moves as each ends. On an error or Ctrl-C the tasks still running are
    cancelled."""
    remote = _remote_cache.get(id(ray))
    if remote is None:
        remote = _remote_cache[id(ray)] = ray.remote(num_cpus=1)(_ray_chunk)
    shared = ray.put(job)  # x0 and u once in the object store, not once per task
    refs = [remote.remote(shared, points) for points in chunks]
    where = {ref: i for i, ref in enumerate(refs)}
    ended, pending, following = {}, list(refs), 0
    try:
        while following < len(refs):
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                out = ray.get(ref)
                if "error" in out:
                    _reraise(out["error"])
                ended[where[ref]] = out
                progress(len(chunks[where[ref]]))
            while following in ended:
                yield ended.pop(following)
                following += 1
    finally:
        for ref in pending:
            try:
                ray.cancel(ref)
            except Exception:  # noqa: BLE001 - a task that already ended cannot be cancelled
                pass


def _local_engine(job, chunks, progress):
    for points in chunks:
        out = _run_chunk(job, points)
        progress(len(points))
        yield out


# --- the sweep ------------------------------------------------------------------------------------------

def watched(stream) -> bool:
    """Whether a person watches the progress: a Jupyter kernel (tqdm.auto draws its notebook bar, or its
    text bar where ipywidgets is missing, which the notebook shows), or ``stream`` a terminal. A pipe or a
    log file is not: there a bar is a flood of carriage-return frames. The CLI's render progress asks it too."""
    if "ipykernel.zmqshell" in sys.modules:  # the test tqdm.autonotebook makes
        return True
    try:
        return stream.isatty()
    except (AttributeError, ValueError, OSError):  # no isatty, or closed
        return False


class _Progress:
    """The sweep's progress: ``update(n)`` after each chunk of n points, ``close()`` at the end. A tqdm.auto
    bar (the notebook widget in Jupyter) where a person watches (``watched``); elsewhere no bar and, once
    the sweep is done, one line on stderr. ``show`` False: nothing at all."""

    def __init__(self, total: int, desc: str, show: bool):
        from tqdm.auto import tqdm

        self.total, self.desc, self.done = total, desc, 0
        self.line = show and not watched(sys.stderr)
        self.bar = tqdm(total=total, unit="point", desc=desc, disable=not show or self.line, file=sys.stderr,
                        leave=True)

    def update(self, n: int) -> None:
        self.done += n
        self.bar.update(n)

    def close(self) -> None:
        self.bar.close()
        if self.line and self.done == self.total:  # a failed sweep says so itself: no "done" line
            print(f"{self.desc}: {self.done}/{self.total} points", file=sys.stderr, flush=True)


def sweep(name: str, grid: Mapping, x0=None, t_final=None, u=None, dt=None, *, t0: float = 0.0,
          integrator: str | None = None, params: Mapping | None = None, preset: str | None = None,
          engine: str = "local", ray_address: str | None = None, progress: bool = False, chunk: int | None = None,
          out=None, field: str = "out"):
    """Run plant ``name`` at every point of ``grid`` and return an xarray Dataset of the runs.

    The layout of the Dataset: the module docstring, docs/sweeps.md. Every point's run is bit for bit its
    single run, ``load(name, preset, **params, **point).simulate(...)``.

    Parameters
    ----------
    name : str
        The plant (``dynmodels.names()``).
    grid : dict
        {parameter: values}, an outer product in dict order; each list of distinct numbers (one value is a
        list of one).
    x0, t_final, u, dt
        Those of ``Plant.simulate``, the same for every point. None: each point's default x0, the plant's
        t_final, zero input, each point's default step (which must then be the same at every point). ``x0``
        of shape (B, n), or ``u`` of shape (B, N, m), adds a ``run`` dimension; ``u`` is open loop (None, a
        constant or an array; a feedback callable is refused).
    t0 : float
        The start time.
    integrator : str, optional
        MuJoCo's integrator (default: the model's); MuJoCo plants only.
    params : dict, optional
        {parameter: value}: the parameters that are not swept.
    preset : str, optional
        A named parameter set, applied before ``params`` and each point.
    engine : {"local", "ray"}
        ``"ray"`` runs the chunks as Ray tasks on the cluster this process is connected to
        (``ray.init(address=...)`` first, or ``ray_address=``; with neither, ``ray.init()`` starts a local
        Ray instance), with results bit for bit those of ``"local"``.
    ray_address : str, optional
        With ``engine="ray"``: the cluster's address (``"auto"``, ``"ray://HOST:10001"``).
    progress : bool
        Show the progress where a person watches: a ``tqdm.auto`` bar in a Jupyter notebook (its widget, or
        tqdm's text bar without ipywidgets) or with stderr a terminal. Elsewhere (a pipe, a log) no bar,
        whose carriage-return frames would flood it, and one line on stderr once the sweep is done
        (``"sweep NAME: N/N points"``).
    chunk : int, optional
        Points built and run at a time (default: enough to keep every core busy, at least 1/32 of the
        points, so that the progress moves).
    out : str or path, optional
        A ``.nc`` path, checked before any run (``check_output``, with the result's size) and written
        atomically with ``dataset_to_file`` before the Dataset is returned.
    field : str
        What messages call ``out``.

    Returns
    -------
    xarray.Dataset
        One float64 variable per state, per input and per MuJoCo signal, each over (*grid, [run], time).

    Raises
    ------
    UnknownPlantError
        ``name`` is no plant (with the closest names).
    ParameterError
        A grid entry is no parameter of the plant, or a point's parameters are out of range or refused by
        MuJoCo (the message names the point).
    InputError
        A bad ``grid``, ``params``, ``u``, ``engine``, ``ray_address``, ``chunk`` or ``integrator``, points
        with different default steps, or a result above the memory cap; an ``out`` that cannot be written
        (OutputError, an InputError) before any run.
    SimulationError
        A run diverged (the message names its point, and its run in a batch).
    DynmodelsError
        ``engine="ray"`` without Ray installed.

    Examples
    --------
    >>> import dynmodels
    >>> ds = dynmodels.sweep("pendulum", {"l": [0.5, 1.0, 2.0]}, t_final=1.0)
    >>> ds["theta"].sizes["l"]
    3
    """
    if out is not None:
        check_output(out, SUFFIXES, field=field)
    ray = _check_engine(engine, ray_address)
    cls = plant_class(name)
    fixed, dims, values, points = _check_grid(cls, grid, params, preset, u)
    n_points = len(points)
    chunk = _check_chunk(chunk, n_points)
    t, step, runs, t_final = _check_runs(cls, preset, fixed, points, x0, t_final, u, dt, t0, integrator)
    n_vars = len(cls.states) + len(cls.inputs)
    samples = n_points * (runs or 1) * len(t)
    limits.check_size("samples", samples, 8 * (n_vars + 1), "sweep fewer points, shorten t_final or raise dt")
    if out is not None:
        check_output(out, SUFFIXES, 8 * samples * (n_vars + 1) + 65536, field=field)

    if ray is not None:
        _connect(ray, ray_address)
    chunk = chunk or _default_chunk(n_points, ray)
    chunks = [points[i:i + chunk] for i in range(0, n_points, chunk)]
    # threads: a Ray task has one CPU of the cluster; this process has the cores it may run on
    job = {"name": cls.name, "preset": preset, "fixed": fixed, "x0": x0, "t_final": t_final, "u": u, "dt": dt,
           "t0": t0, "integrator": integrator, "step": step, "threads": 1 if ray is not None else sim.cores()}
    shape = tuple(len(v) for v in values) + ((runs,) if runs is not None else ())
    info, arrays = _collect(cls, job, chunks, ray, bool(progress), shape, len(dims), len(t))
    ds = _dataset(cls, dims, values, runs, info, arrays, shape, preset, fixed, t_final, t0)
    if out is not None:
        dataset_to_file(ds, out, field=field)
    return ds


def _check_engine(engine, ray_address):
    """The ray module for ``engine="ray"`` (None for "local"), after checking the engine and the address."""
    if engine not in ENGINES:
        raise InputError(f"engine must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}")
    ray = ray_module() if engine == "ray" else None
    if ray_address is not None and (engine != "ray" or not isinstance(ray_address, str)):
        raise InputError(f"ray_address must be a Ray address (a str: 'auto', 'ray://HOST:10001') with "
                         f"engine='ray', got {ray_address!r} with engine={engine!r}")
    return ray


def _check_grid(cls, grid, params, preset, u):
    """(fixed parameters, grid dimensions, their values, every point's parameters), all checked."""
    if params is not None and not isinstance(params, Mapping):
        raise InputError(f"params must be a dict {{parameter: value}} of the parameters not swept, got {params!r}")
    fixed = dict(params or {})
    dims, values = _grid(cls, grid, fixed)
    if callable(u):
        raise InputError("u must be None, a constant or an array in a sweep: a feedback u(t, x) cannot follow "
                         "each point's parameters")
    return fixed, dims, values, _check_points(cls, preset, fixed, dims, values)


def _check_runs(cls, preset, fixed, points, x0, t_final, u, dt, t0, integrator):
    """(the time grid, the step, B or None, t_final) of every point's run, the run arguments checked
    against the first point (and, for a scipy plant with dt not given, every point's step)."""
    first = _build(cls, preset, fixed, points[0])  # dropped on return: the chunks build their own models
    if integrator is not None:
        if not isinstance(first, MujocoPlant):
            raise InputError(f"{cls.name} is integrated by scipy; integrator applies to MuJoCo plants only")
        sim.integrator_enum(integrator)
    if is_batch(x0, u):
        X0, t, step, _ = prepare_batch(first, x0, t_final, u, dt, t0)
        runs = len(X0)
    else:
        _, t, step, _ = prepare(first, x0, t_final, u, dt, t0)
        runs = None
    if dt is None and not isinstance(first, MujocoPlant):  # cheap to build (no model): every point now
        for point in points[1:]:
            _check_step(_build(cls, preset, fixed, point), point, step)
    return t, step, runs, float(first.t_final if t_final is None else t_final)


def _default_chunk(n_points: int, ray) -> int:
    """Points a chunk: enough to keep every core (a Ray cluster's CPUs: four tasks each) busy, and at
    least 1/32 of the points, so that the progress moves."""
    share = math.ceil(n_points / 32)
    if ray is not None:
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        return max(1, math.ceil(n_points / (4 * cpus)))
    return min(n_points, max(sim.cores(), share))


def _collect(cls, job, chunks, ray, progress: bool, shape, n_dims: int, n_t: int):
    """Run the chunks (locally, or as Ray tasks) and gather their numbers in order: (the first chunk's
    result, {variable: (points, [B], time)}). An input's last sample is NaN (it is held over a step)."""
    n_points = sum(map(len, chunks))
    bar = _Progress(n_points, f"sweep {cls.name}", progress)
    results = None
    try:
        results = (_local_engine(job, chunks, bar.update) if ray is None
                   else _ray_engine(ray, job, chunks, bar.update))
        arrays, info, done = None, None, 0
        for part in results:
            k = len(part["x"])
            if arrays is None:  # the result, allocated once its variables (a MuJoCo signal) are known
                info = part
                names = cls.states + cls.inputs + tuple(part["signals"])
                arrays = {v: np.empty((n_points, *shape[n_dims:], n_t)) for v in names}
            for i, s in enumerate(cls.states):
                arrays[s][done:done + k] = part["x"][..., i]
            for i, s in enumerate(cls.inputs):
                arrays[s][done:done + k, ..., :-1] = part["u"][..., i]
                arrays[s][done:done + k, ..., -1] = np.nan
            for s, v in part["signals"].items():
                arrays[s][done:done + k] = v
            done += k
    finally:
        bar.close()
        if results is not None:
            results.close()  # Ray: cancels the tasks still running after an error
    return info, arrays


def _dataset(cls, dims, values, runs, info, arrays, shape, preset, fixed, t_final, t0):
    import xarray as xr

    from .version import __version__

    t = info["t"]
    var_dims = (*dims, *(("run",) if runs is not None else ()), "time")
    by_name = {p.name: p for p in cls.parameters}
    clash = set(arrays) & {*dims, "run", "time"}
    if clash:  # no plant has one; a coordinate and a variable cannot share a name
        raise InputError(f"{cls.name}: the grid parameter(s) {', '.join(sorted(clash))} share a name with a "
                         f"state, input or signal; the Dataset cannot hold both")
    coords = {d: (d, v, {"units": by_name[d].unit, "long_name": by_name[d].doc}) for d, v in zip(dims, values)}
    if runs is not None:
        coords["run"] = ("run", np.arange(runs), {"long_name": "run of the batch (row of x0)"})
    coords["time"] = ("time", t, {"units": "s"})
    data = {}
    for name, arr in arrays.items():
        attrs = {"long_name": f"state {name}"}
        if name in cls.inputs:
            attrs = {"long_name": f"input {name}, held over [t_k, t_k+1); NaN at the last sample"}
        elif name not in cls.states:
            attrs = {"long_name": f"MuJoCo signal {name}"}
        data[name] = (var_dims, arr.reshape(*shape, len(t)), attrs)
    first_point = dict(zip(dims, (float(v[0]) for v in values)))
    resolved = resolve(cls.name, cls.parameters, cls.presets, preset, {**fixed, **first_point})
    attrs = {"plant": cls.name, "source": info["source"]}
    for key in ("dt", "integrator", "rtol", "atol"):
        if info["meta"].get(key) is not None:
            attrs[key] = info["meta"][key]
    attrs.update({"t0": float(t0), "t_final": t_final})
    if preset is not None:
        attrs["preset"] = preset
    attrs["dynmodels_version"] = __version__
    attrs.update({f"param_{k}": float(v) for k, v in resolved.items() if k not in dims})
    return xr.Dataset(data, coords=coords, attrs=attrs)


# --- files ----------------------------------------------------------------------------------------------

def netcdf_bytes(ds) -> float:
    """At least how large ``dataset_to_file`` makes the file of the Dataset ``ds``: its numbers, plus headers."""
    return float(ds.nbytes) + 65536



def dataset_to_file(ds, path, *, field: str = "path"):
    """Write the Dataset ``ds`` of a sweep as netCDF (``.nc``, netCDF-3 through xarray's scipy writer: no
    extra library) atomically: a temporary file beside ``path``, renamed when whole, removed on an error
    or Ctrl-C. The path is checked first (``check_output``). Read it back with ``xarray.load_dataset``."""
    path = check_output(path, SUFFIXES, netcdf_bytes(ds), field=field)
    with atomic_path(path, field) as tmp:
        try:
            ds.to_netcdf(tmp, engine="scipy")
        except (TypeError, ValueError) as err:  # an attribute or dtype netCDF-3 cannot hold
            raise OutputError(f"{field} {str(path)!r}: the Dataset cannot be written as netCDF: {err}") from None
    return path
