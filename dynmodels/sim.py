"""MjSpec -> MjModel -> stepping, the private map to the book's state, and MuJoCo warnings as errors.

Open-loop inputs (None, constant, array) run through ``mujoco.rollout`` in C, never step by step in
Python; a callable input is feedback and is evaluated once per step in a Python loop.

Runs reuse their MjData and ``mujoco.rollout.Rollout`` objects (per plant and thread: ``SimCache``) and
switch MuJoCo's time callback off while they step (``stepping_without_timer``); why, what that costs and
how to keep the callback: benchmarks/README.md, "The timer callback while dynmodels steps".
"""

from __future__ import annotations

import contextlib
import copy
import ctypes
import glob
import os
import threading
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from . import mjwarn, stability
from .errors import InputError, SimulationError
from .inputs import BatchInput, HeldInput, input_values, is_batch, prepare, prepare_batch, state_vector, step_count
from .trajectory import Trajectory

_INTEGRATORS = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "rk4": mujoco.mjtIntegrator.mjINT_RK4,
                "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
_CTRL = int(mujoco.mjtState.mjSTATE_CTRL.value)

# True keeps MuJoCo's time callback (its profiling timers) during runs; so does DYNMODELS_KEEP_MJCB_TIME=1.
KEEP_MJCB_TIME = False
_timer_lock = threading.Lock()
_timer_depth = 0
_timer_saved: int | None = None  # the mjcb_time pointer before the outermost run cleared it
_timer_cleared = False
_timer_slot_cache: list = []  # [c_void_p in libmujoco or None], resolved on first use
_threads = threading.local()  # .rollout, .pool: this thread's mujoco.rollout.Rollout objects


class SimCache:
    """What ``dynmodels.sim`` keeps for one plant between its runs; a MuJoCo plant creates one and holds it
    (``MujocoPlant.sim_cache``), and only this module reads or changes it.

    * per thread, MjData of the plant's model, each made once (making one costs ~0.6 ms): the derivative
      scratch (``scratch``), the idle MjData of its runs (``run_datas``: a run takes one and puts it back,
      a run nested in a feedback ``u`` takes a second one) and those of the batch pool (``pool_datas``);
      a model replaced on the plant gets new ones;
    * ``stable_steps``: the (dt, integrator, x, u) whose step was already found stable (``check_step``),
      at most ``STABLE_STEPS_KEPT`` of them.

    Examples
    --------
    >>> import dynmodels
    >>> p = dynmodels.load("pendulum")
    >>> _ = p.simulate(t_final=0.1)
    >>> len(p.sim_cache.run_datas(p.model))  # the run's MjData, idle again
    1
    """

    STABLE_STEPS_KEPT = 256

    def __init__(self):
        self.stable_steps: dict = {}
        self._local = threading.local()

    def _datas(self, kind: str, model) -> list:
        """This thread's list ``kind`` of MjData of ``model`` (a new, empty one for another model)."""
        local = self._local
        entry = getattr(local, kind, None)
        if entry is None or entry[0] is not model:
            entry = (model, [])
            setattr(local, kind, entry)
        return entry[1]

    def scratch(self, model) -> mujoco.MjData:
        """This thread's derivative scratch MjData of ``model`` (``mujoco_rhs``, the step checks)."""
        datas = self._datas("scratch", model)
        if not datas:
            datas.append(mujoco.MjData(model))
        return datas[0]

    def run_datas(self, model) -> list:
        """This thread's idle MjData of ``model``'s runs, the one used last at the end (``run_data``)."""
        return self._datas("runs", model)

    def pool_datas(self, model, n: int) -> list:
        """``n`` MjData of ``model`` for this thread's batch pool (reused; rollout resets what it reads)."""
        datas = self._datas("pool", model)
        while len(datas) < n:
            datas.append(mujoco.MjData(model))
        return datas[:n]

    def is_stable(self, key) -> bool:
        """Whether the step ``key`` (dt, integrator, x, u) was already found stable."""
        return key in self.stable_steps

    def remember_stable(self, key) -> None:
        """Keep ``key`` as stable (the cache is emptied when it holds more than ``STABLE_STEPS_KEPT``)."""
        if len(self.stable_steps) > self.STABLE_STEPS_KEPT:
            self.stable_steps.clear()
        self.stable_steps[key] = True


def is_mujoco_plant(plant) -> bool:
    """Whether ``plant`` is one this module runs: it holds a ``SimCache`` (a ``MujocoPlant``)."""
    return isinstance(getattr(plant, "sim_cache", None), SimCache)


def _keep_timer() -> bool:
    return bool(KEEP_MJCB_TIME) or os.environ.get("DYNMODELS_KEEP_MJCB_TIME", "").strip() not in ("", "0")


def _find_timer_slot():
    """libmujoco's global ``mjcb_time`` as a ctypes c_void_p, or None where it cannot be confirmed to be
    the one the bindings use: the libmujoco beside mujoco/__init__.py must already be loaded (RTLD_NOLOAD
    opens no second copy) and its pointer must be NULL or point into the mujoco package's code (the
    bindings' callback, in mujoco/_callbacks*.so)."""
    package = os.path.dirname(os.path.abspath(mujoco.__file__))
    for path in sorted(glob.glob(os.path.join(package, "libmujoco.so*"))):
        try:
            lib = ctypes.CDLL(path, mode=os.RTLD_NOLOAD)
            slot = ctypes.c_void_p.in_dll(lib, "mjcb_time")
        except (OSError, ValueError, AttributeError):
            continue
        if slot.value is None or code_file(slot.value).startswith(package + os.sep):
            return slot
    return None


def code_file(address: int) -> str:
    """The file of the loaded object (a shared library, the executable) holding the code address
    ``address``, by ``dladdr``; '' where it is not known. ``timer_slot`` asks it whose ``mjcb_time`` is set.

    Parameters
    ----------
    address : int
        A code address (a C function pointer's value).

    Returns
    -------
    str
        The absolute path, or ''.

    Examples
    --------
    >>> import ctypes
    >>> from dynmodels import sim
    >>> sim.code_file(ctypes.cast(ctypes.CDLL(None).dladdr, ctypes.c_void_p).value) != ""
    True
    """
    class DlInfo(ctypes.Structure):
        _fields_ = [("dli_fname", ctypes.c_char_p), ("dli_fbase", ctypes.c_void_p),
                    ("dli_sname", ctypes.c_char_p), ("dli_saddr", ctypes.c_void_p)]
    try:
        info = DlInfo()
        if not ctypes.CDLL(None).dladdr(ctypes.c_void_p(address), ctypes.byref(info)) or not info.dli_fname:
            return ""
        return os.path.abspath(os.fsdecode(info.dli_fname))
    except (OSError, AttributeError):
        return ""


def timer_slot():
    """libmujoco's ``mjcb_time`` pointer (ctypes c_void_p; ``.value`` is the address or None), or None
    where it is not found (then runs leave it alone)."""
    if not _timer_slot_cache:
        with _timer_lock:
            if not _timer_slot_cache:
                _timer_slot_cache.append(_find_timer_slot())
    return _timer_slot_cache[0]


def stepping_depth() -> int:
    """How many ``stepping_without_timer`` blocks are open now, in all threads (0 when no run steps).

    Examples
    --------
    >>> from dynmodels import sim
    >>> sim.stepping_depth()
    0
    """
    return _timer_depth


@contextlib.contextmanager
def stepping_without_timer():
    """MuJoCo's time callback off for the block (benchmarks/README.md, "The timer callback while
    dynmodels steps"; ``KEEP_MJCB_TIME`` or ``DYNMODELS_KEEP_MJCB_TIME=1`` keeps it): set to NULL when the
    first concurrent block opens, the previous pointer put back when the last one closes, also on an error."""
    global _timer_depth, _timer_saved, _timer_cleared
    slot = timer_slot()
    with _timer_lock:
        if _timer_depth == 0:
            _timer_cleared = (slot is not None and slot.value is not None and not _keep_timer()
                              and mujoco.get_mjcb_time() is None)
            if _timer_cleared:
                _timer_saved = slot.value
                slot.value = None
        _timer_depth += 1
    try:
        yield
    finally:
        with _timer_lock:
            _timer_depth -= 1
            if _timer_depth == 0 and _timer_cleared:
                slot.value = _timer_saved
                _timer_cleared, _timer_saved = False, None


def _rollout_object() -> rollout.Rollout:
    """This thread's persistent ``mujoco.rollout.Rollout`` (nthread=0: it steps on the calling thread)."""
    r = getattr(_threads, "rollout", None)
    if r is None:
        r = _threads.rollout = rollout.Rollout(nthread=0)
    return r


@contextlib.contextmanager
def run_data(plant, m):
    """An MjData for one run of ``plant`` with model ``m`` (plant.model or a copy of it), reset by
    mj_resetData: this thread's reused one, or a new one where it is in use (a run inside a feedback u)."""
    cache = plant.sim_cache
    free = cache.run_datas(plant.model)
    d = free.pop() if free else mujoco.MjData(plant.model)
    mujoco.mj_resetData(m, d)
    try:
        yield d
    finally:
        if cache.run_datas(plant.model) is free:
            free.append(d)


def mjcf_dir() -> Path:
    """mjcf/: inside the package in a wheel (dynmodels/mjcf), beside it in a source checkout."""
    here = Path(__file__).parent
    return here / "mjcf" if (here / "mjcf").is_dir() else here.parent / "mjcf"


def load_spec(filename: str) -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(mjcf_dir() / filename))


def integrator_enum(name: str):
    try:
        return _INTEGRATORS[str(name).lower()]
    except KeyError:
        raise InputError(f"integrator must be one of {sorted(_INTEGRATORS)}, got {name!r}") from None


def set_state(plant, data, x, u):
    """Put the book state x and the control u into MuJoCo's ``data`` (through the plant's state map)."""
    qpos, qvel, act = plant.to_mujoco(x)
    data.qpos[:], data.qvel[:] = qpos, qvel
    data.act[:] = act
    data.ctrl[:] = u


def mujoco_rhs(plant, x, u) -> np.ndarray:
    """The book's x_dot as MuJoCo computes it: mj_forward, then (qvel, qacc, act_dot) through the map."""
    m = plant.model
    d = scratch(plant)
    mujoco.mj_resetData(m, d)
    set_state(plant, d, x, u)
    with mjwarn.capture():
        mujoco.mj_forward(m, d)
    return plant.rate_from_mujoco(d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.qacc.copy(), d.act_dot.copy())


def _warning(data) -> str | None:
    """The first MuJoCo warning raised in ``data``, or None."""
    if not np.count_nonzero(data.warning.number):  # one look at every kind's count; names only when one is set
        return None
    for kind in mujoco.mjtWarning.__members__.values():
        if kind != mujoco.mjtWarning.mjNWARNING and data.warning[kind].number:
            return f"{kind.name} (index {data.warning[kind].lastinfo})"
    return None


def _failure(plant, what: str, t: float, x: np.ndarray, dt: float) -> SimulationError:
    """The SimulationError of a step starting at t in book state x in which MuJoCo raised ``what``."""
    log = mjwarn.current()
    said = log.describe() if log else ""
    return SimulationError(f"{plant.name}: MuJoCo {what} in the step starting at t = {t:.6g} s "
                           f"(state {_state_text(plant, x)}); the run is unstable at dt = {dt:g} s: reduce dt "
                           f"or check the parameters" + (f"; {said}" if said else ""), t, x)


def _fail(plant, what: str, t: float, x: np.ndarray, dt: float):
    raise _failure(plant, what, t, x, dt)


def _step_models(m, t, short: bool) -> list:
    """The model of each step of a run on the grid t: ``m``, and for a shortened last step (``short``: it
    ends the run exactly at t0 + t_final) a copy of it with that step's length."""
    models = [m] * (len(t) - 1)
    if short:
        models[-1] = copy.copy(m)
        models[-1].opt.timestep = t[-1] - t[-2]
    return models


def step_limit(plant, m, x0, u0) -> stability.StepLimit:
    """The stability of ``m``'s integrator at the book state x0 with input u0 (see dynmodels.stability)."""
    return stability.StepLimit(m, scratch(plant), *plant.to_mujoco(x0), u0)


def scratch(plant) -> mujoco.MjData:
    """An MjData of the plant's model for this thread, reused (making one costs ~0.6 ms; ``SimCache``)."""
    return plant.sim_cache.scratch(plant.model)


# After a run the step is checked again at this many samples along it: a nonlinear plant's modes change
# with its state (the cart-pole's friction mode exists only while the cart sticks). A linear one's do
# not (Plant.truth_linear): its check at x0 holds along the whole run.
RECHECKS = 8


def check_step(plant, m, x, u, t, before: bool = True) -> None:
    """Refuse a step beyond the integrator's stability limit at the book state x with input u: such a
    run returns numbers that are not the physics (growing or ringing) long before MuJoCo warns."""
    key = (m.opt.timestep, int(m.opt.integrator), x.tobytes(), np.asarray(u, float).tobytes())
    cache = plant.sim_cache
    if cache.is_stable(key):
        return
    limit = step_limit(plant, m, x, u)
    dt = float(m.opt.timestep)
    where = "at x0" if before else f"at t = {t:.6g} s of the run ({_state_text(plant, x)})"
    if not limit.finite:
        raise SimulationError(f"{plant.name}: MuJoCo's derivatives {where} are not finite (the state or the "
                              f"parameters overflow the dynamics); check x0, u and the parameters", float(t), x)
    if not limit.stable(dt):
        h = limit.largest_stable_step(dt)
        name = _integrator_name(m)
        others = [k for k, v in _INTEGRATORS.items() if v != m.opt.integrator
                  and step_limit(plant, plant.model_for(dt, k), x, u).stable(dt)]
        raise SimulationError(
            f"{plant.name}: dt = {dt:g} s is beyond the {name.upper()} integrator's stability limit {where}: "
            f"the largest stable step there is {h:.4g} s. The fastest mode is {limit.fastest.describe()}; at "
            f"dt a mode that should not grow grows by {1 + limit.amplification(dt):.4g}x per step. Use "
            f"dt <= {h:.4g} s" + (f" or the integrator {' or '.join(map(repr, others))}" if others else ""),
            float(t), x)
    cache.remember_stable(key)


def _recheck_samples(plant, n: int) -> list[int]:
    """The samples of a run of n steps where its step is checked again (RECHECKS of them, not x0; none
    for a linear plant)."""
    if not n or plant.truth_linear:
        return []
    return sorted(set(np.linspace(0, n - 1, RECHECKS + 1).astype(int).tolist()) - {0})


def _recheck(plant, m, t, x, u) -> None:
    """The step check at RECHECKS samples along a finished run (see check_step)."""
    for k in _recheck_samples(plant, len(u)):
        check_step(plant, m, x[k], u[k], t[k], before=False)


def _check_steps(plant, m, X, U, times, runs, before, batched, plant_index, threads=1) -> None:
    """``check_step`` at K book states X (K, n) with inputs U (K, m) at once (stability.stable_at, on
    ``threads`` threads): a state that fails is checked again alone, which raises with its details and
    the run's index."""
    qpos, qvel, act = plant.to_mujoco(np.asarray(X, float))
    ok = stability.stable_at(m, scratch(plant), qpos.reshape(len(X), -1), qvel.reshape(len(X), -1),
                             act.reshape(len(X), -1), np.asarray(U, float).reshape(len(X), -1),
                             float(m.opt.timestep), helpers=_pool_datas(plant, threads)[1:])
    for k in np.flatnonzero(~ok):
        try:
            check_step(plant, m, X[k], U[k], times[k], before)
        except SimulationError as err:
            raise run_error(err, int(runs[k]) if batched else None, plant_index) from None


def _state_text(plant, x) -> str:
    return ", ".join(f"{n}={v:.6g}" for n, v in zip(plant.states, x))


ENGINES = ("c", "mjx")


def check_engine(plant, engine, u) -> None:
    """Refuse, before any work, an engine that is not one of ``ENGINES``, and for "mjx" a plant or an input
    MJX cannot run (``dynmodels.mjx.check_plant``; a feedback law, which steps in Python)."""
    if not isinstance(engine, str) or engine not in ENGINES:
        raise InputError(f"engine must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}")
    if engine == "mjx":
        from . import mjx

        mjx.check_plant(plant)
        if callable(u):
            raise InputError(f"{plant.name}: u: engine='mjx' takes an open-loop input (None, a constant (m,), "
                             f"an (N, m) or (B, N, m) array); a feedback law u(t, x) runs on engine='c'")


def simulate(plant, x0, t_final, u, dt, t0, integrator, engine="c") -> Trajectory:
    """A MuJoCo run of ``plant`` (see MujocoPlant.simulate); MuJoCo's own warnings go into the error.
    ``engine="mjx"``: the same run, or batch, stepped by MJX (``dynmodels.mjx``), every check the same."""
    check_engine(plant, engine, u)
    with mjwarn.capture():
        if engine == "mjx":
            return _simulate_many([plant], x0, t_final, u, dt, t0, integrator, cores(), engine)[0]
        return _simulate(plant, x0, t_final, u, dt, t0, integrator)


def _simulate(plant, x0, t_final, u, dt, t0, integrator) -> Trajectory:
    if is_batch(x0, u):
        return _simulate_many([plant], x0, t_final, u, dt, t0, integrator, cores())[0]
    t_final = plant.t_final if t_final is None else t_final
    x0, t, dt, held = prepare(plant, x0, t_final, u, dt, t0)
    _, short = step_count(float(t_final), dt)
    m = plant.model_for(None if dt == plant.dt else dt, integrator)
    check_step(plant, m, x0, held.first(), t[0])
    models = _step_models(m, t, short)
    n_steps = len(t) - 1
    with run_data(plant, m) as d, stepping_without_timer():
        d.time = t[0]
        if held.array is not None:
            x, u_held, rows = _open_loop(plant, m, d, models, x0, t, held, n_steps, short)
        else:
            x, u_held, rows = _feedback(plant, m, d, models, x0, t, held, n_steps)
    _recheck(plant, m, t, x, u_held)
    return _trajectory(plant, m, dt, t, plant.check_run(t, x, u_held), u_held, rows)


def _trajectory(plant, m, dt, t, x, u_held, rows, engine="c") -> Trajectory:
    """The Trajectory of a run (or a batch) of ``plant`` in model ``m``: its meta and its MuJoCo signals
    (an MJX run's meta says so: ``engine``)."""
    meta = {"dt": float(dt), "integrator": _integrator_name(m), "params": dict(plant.params), "preset": plant.preset}
    if engine != "c":
        meta["engine"] = engine
    return Trajectory(t, x, u_held, plant.states, plant.inputs, plant.name, "mujoco", meta,
                      plant.signals(*state_columns(m, rows)))


def _open_loop(plant, m, d, models, x0, t, held, n_steps, short):
    """(x, u, full-physics rows) of an open-loop run in ``d``: mujoco.rollout for the full steps, one
    mj_step for a shortened last one; a warning or a non-finite state is replayed step by step to raise."""
    rows = np.empty((len(t), mujoco.mj_stateSize(m, _STATE)))
    rows[0] = _initial_rows(plant, m, x0[None], t[0])[0]  # as a batch makes its rows: one function for both
    n_full = n_steps - short
    if n_full:
        # rollout's own argument checks and allocations skipped: rows 1..n_full are its output
        control = np.ascontiguousarray(held.array[:n_full], dtype=np.float64)[None]
        _rollout_object().rollout([m], [d], rows[:1], control, control_spec=_CTRL, skip_checks=True,
                                  nstep=n_full, state=rows[1:n_full + 1][None])
    if short:
        mujoco.mj_setState(m, d, rows[-2], _STATE)
        # a cold constraint solver, as rollout starts each run: a batch's rows cannot carry rollout's
        # warm start to their shortened steps, and the same rule keeps a single run bit-identical to them
        d.qacc_warmstart[:] = 0
        d.ctrl[:] = held.array[-1]
        mujoco.mj_step(models[-1], d)
        mujoco.mj_getState(m, d, rows[-1], _STATE)
    qpos, qvel, act = state_columns(m, rows)
    x = plant.from_mujoco(qpos, qvel, act)
    x[0] = x0  # from_mujoco(to_mujoco(x0)) may differ from x0 in the last bit: x(t0) is x0 itself
    if np.count_nonzero(d.warning.number) or not np.isfinite(x).all():
        _replay(plant, models, d, x0, t, held)  # find the failing step and raise with its time and state
    return x, held.array, rows


def _feedback(plant, m, d, models, x0, t, held, n_steps):
    """(x, u, full-physics rows) of a feedback run in ``d``, one Python step each, with as little beside
    ``u(t, x)`` and ``mj_step`` as the checks allow (the same operations as ``step``, so the same bits):

    * u's value: one ``np.asarray`` and a shape comparison per step; its finiteness is not looked at
      per step, because MuJoCo itself warns (mjWARN_BADCTRL) at a non-finite ctrl, and then the
      failing step's u is checked first so the error is the InputError a single check would raise;
    * MuJoCo's warnings: one ``np.count_nonzero`` of the live counts; the states' finiteness once after
      the loop (a NaN state that MuJoCo did not flag raises at the first step that made it);
    * ``u`` gets the fresh book state ``from_mujoco`` made (no copy to protect x); the full-physics row
      is recorded only for plants whose ``signals`` read it."""
    nx, nu = len(plant.states), len(plant.inputs)
    x = np.empty((len(t), nx))
    u_held = np.empty((n_steps, nu))
    rows = np.empty((len(t), mujoco.mj_stateSize(m, _STATE)))
    x[0] = x0
    set_state(plant, d, x0, np.zeros(m.nu))
    get_state, mj_step, asarray, count = mujoco.mj_getState, mujoco.mj_step, np.asarray, np.count_nonzero
    get_state(m, d, rows[0], _STATE)
    record = plant.has_signals
    qpos, qvel, act, ctrl, warned = d.qpos, d.qvel, d.act, d.ctrl, d.warning.number
    law, from_mujoco, shape = held.feedback, plant.from_mujoco, (nu,)
    x_k = x0.copy()
    for k in range(n_steps):
        try:
            u = asarray(law(t[k], x_k), dtype=float)
        except (TypeError, ValueError, OverflowError):  # not numbers: the per-step check's InputError
            u = None
        if u is None or u.shape != shape:
            held.at(k, t[k], x[k])  # raises the InputError a per-step check raises
        ctrl[:] = u
        mj_step(models[k], d)
        u_held[k] = u
        if count(warned):
            _feedback_failure(plant, held, t, x, u_held, models, k, _warning(d) or "warning")
        x_k = from_mujoco(qpos, qvel, act)
        x[k + 1] = x_k
        if record:
            get_state(m, d, rows[k + 1], _STATE)
    if not np.isfinite(x).all():
        _feedback_failure(plant, held, t, x, u_held, models, n_steps, None)
    if not record:
        rows[1:] = np.nan  # not read: the plant records no signals
    return x, u_held, rows


def _feedback_failure(plant, held, t, x, u_held, models, k, warning):
    """Raise for a feedback run that failed: the first step up to k that made a non-finite state, else
    step k, at which MuJoCo raised ``warning``; a non-finite u of that step is the InputError first."""
    finite = np.isfinite(x[:k + 1]).all(axis=1)
    if not finite.all():
        k, warning = int(np.argmin(finite)) - 1, "non-finite state"
    if not np.isfinite(u_held[k]).all():
        input_values(u_held[k], (len(held.names),), held.names, f"u(t, x) at t = {t[k]:.6g} s")
    _fail(plant, warning, t[k], x[k], models[k].opt.timestep)


def step(plant, m, d, held, k, t, x):
    """One held-input step k from book state x: (u_k, the next book state); a MuJoCo warning or a
    non-finite state raises SimulationError with the step's time and starting state."""
    u = held.at(k, t[k], x)
    d.ctrl[:] = u
    mujoco.mj_step(m, d)
    x_next = plant.from_mujoco(d.qpos, d.qvel, d.act)
    if np.count_nonzero(d.warning.number) or not np.isfinite(x_next).all():
        _fail(plant, _warning(d) or "non-finite state", t[k], x, m.opt.timestep)
    return u, x_next


def _replay(plant, models, d, x0, t, held):
    """Step the run again one step at a time in ``d`` from x0, so that its failing step raises."""
    mujoco.mj_resetData(models[0], d)
    d.time = t[0]
    set_state(plant, d, x0, held.array[0])
    x = x0
    for k in range(len(t) - 1):
        _, x = step(plant, models[k], d, held, k, t, x)
    raise SimulationError(f"{plant.name}: rollout reported a warning that a step-by-step replay did not "
                          f"reproduce", t[0], x0)


def state_columns(m, states):
    """The qpos, qvel and act columns (views) of MuJoCo full-physics state rows of model ``m``.

    Parameters
    ----------
    m : mujoco.MjModel
        The model whose ``mjSTATE_FULLPHYSICS`` rows these are (layout: time, qpos, qvel, act, ...).
    states : numpy.ndarray
        Rows (..., nstate), as ``mj_getState`` and ``mujoco.rollout`` write them.

    Returns
    -------
    tuple of numpy.ndarray
        qpos (..., nq), qvel (..., nv), act (..., na): views into ``states``.

    Examples
    --------
    >>> import mujoco, numpy as np, dynmodels
    >>> from dynmodels import sim
    >>> m = dynmodels.load("pendulum").model
    >>> rows = np.zeros((5, mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    >>> [c.shape for c in sim.state_columns(m, rows)]
    [(5, 1), (5, 1), (5, 0)]
    """
    i = 1
    qpos = states[..., i:i + m.nq]
    i += m.nq
    qvel = states[..., i:i + m.nv]
    i += m.nv
    return qpos, qvel, states[..., i:i + m.na]


def _integrator_name(m) -> str:
    return next(k for k, v in _INTEGRATORS.items() if v == m.opt.integrator)


# --- batches -----------------------------------------------------------------------------------------

def cores() -> int:
    """The CPU cores this process may run on (its affinity mask), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _pool_rollout(threads: int) -> rollout.Rollout:
    """This thread's persistent ``mujoco.rollout.Rollout`` with a pool of ``threads`` threads (batches;
    one thread: nthread=0, the rollout steps on the calling thread)."""
    n = 0 if threads <= 1 else int(threads)
    r = getattr(_threads, "pool", None)
    if r is None or r.nthread != n:
        if r is not None:
            r.close()
        r = _threads.pool = rollout.Rollout(nthread=n)
    return r


def _chunk(total: int, nthread: int) -> int | None:
    """Rows per pool task: four equal shares a thread. rollout's default, total / (10 nthread) rounded
    down, leaves a short last task (256 rows on 2 threads: 21 of 12 and one of 4), so one thread idles
    at the end; equal shares were 2-5 % faster here, on every plant measured."""
    return None if nthread <= 1 else max(1, -(-total // (4 * nthread)))


def _pool_datas(plant, n: int) -> list:
    """``n`` MjData of the plant's model for this thread's pool (``SimCache.pool_datas``)."""
    return plant.sim_cache.pool_datas(plant.model, n)


def simulate_many(plants, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, integrator=None,
                  threads=None) -> list[Trajectory]:
    """MuJoCo runs of several plants of one class (one compiled model each: a parameter sweep) from the
    same x0, one state (n,) or a batch (B, n), with the same u: one Trajectory per plant, batched when x0
    or u is. All runs go through ONE ``mujoco.rollout`` call over a pool of ``threads`` threads (default
    ``cores()``; the models of one class have one size signature), and each run is bit-identical to
    ``plants[i].simulate(x0[b], ...)``. ``dt`` None: the plants' own default step, which must agree."""
    threads = cores() if threads is None else _thread_count(threads)
    with mjwarn.capture():
        return _simulate_many(plants, x0, t_final, u, dt, t0, integrator, threads)


def _thread_count(threads) -> int:
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise InputError(f"threads must be a whole number >= 1, got {threads!r}")
    return int(threads)


def _check_plants(plants) -> list:
    plants = [plants] if is_mujoco_plant(plants) else list(plants)
    if not plants:
        raise InputError("plants must be a non-empty list of MuJoCo plants of one class")
    cls = type(plants[0])
    for i, p in enumerate(plants):
        if not is_mujoco_plant(p):
            raise InputError(f"plants[{i}] must be a MuJoCo plant (dynmodels.MujocoPlant), got {type(p).__name__}")
        if type(p) is not cls:
            raise InputError(f"plants must be of one class: plants[0] is {cls.__name__}, plants[{i}] is "
                             f"{type(p).__name__}")
    return plants


def run_error(err: SimulationError, run: int | None, plant_index: int | None) -> SimulationError:
    """``err`` with the run (and the plant of a sweep) that raised it named first: the error
    ``simulate_many`` raises for a failed run of several.

    Parameters
    ----------
    err : SimulationError
        The single run's error.
    run : int or None
        The run's index in its batch; None for a single run.
    plant_index : int or None
        The plant's index among several; None where there is one.

    Returns
    -------
    SimulationError
        "plant 1, run 3: <err>", with the attributes ``run``, ``plant_index`` and ``detail`` (the message
        without them: a sweep names its grid point in the plant's place), and err's time and state.

    Examples
    --------
    >>> from dynmodels import SimulationError, sim
    >>> e = sim.run_error(SimulationError("pendulum: diverged", 0.5, None), 3, None)
    >>> str(e), e.run, e.detail
    ('run 3: pendulum: diverged', 3, 'pendulum: diverged')
    """
    where = ", ".join(w for w in (f"plant {plant_index}" if plant_index is not None else "",
                                  f"run {run}" if run is not None else "") if w)
    out = SimulationError(f"{where}: {err}" if where else str(err), err.time, err.state)
    out.run, out.plant_index, out.detail = run, plant_index, str(err)
    return out


def _simulate_many(plants, x0, t_final, u, dt, t0, integrator, threads, engine="c") -> list[Trajectory]:
    plants = _check_plants(plants)
    batched = is_batch(x0, u)
    if dt is None:
        steps = sorted({p.dt for p in plants})
        if len(steps) > 1:
            raise InputError(f"dt: the plants' default steps differ ({', '.join(f'{h:g}' for h in steps)} s); "
                             f"pass one dt for every plant")
    t_final = plants[0].t_final if t_final is None else t_final
    if not batched and callable(u):  # one run per plant: the single-run law u(t, x), asked for each
        law = u
        u = lambda t, X: np.asarray(law(t, X[0].copy()), float)[None]  # noqa: E731
    prepared = [prepare_batch(p, x0 if batched else np.atleast_2d(p.x0 if x0 is None else state_vector(x0, p.states)),
                              t_final, u, dt, t0) for p in plants]
    t, dt = prepared[0][1], prepared[0][2]
    n_steps = len(t) - 1
    _, short = step_count(float(t[-1] - t[0]), dt)
    models = [p.model_for(None if dt == p.dt else dt, integrator) for p in plants]
    for i, (p, m, (X0, _, _, held)) in enumerate(zip(plants, models, prepared)):
        _check_steps(p, m, X0, held.first(), np.full(len(X0), t[0]), np.arange(len(X0)), True,
                     batched, i if len(plants) > 1 else None, threads)
    feedback = prepared[0][3].feedback is not None
    with stepping_without_timer():
        if feedback:
            runs = [_feedback_batch(p, m, X0, t, held, n_steps, short, batched, i if len(plants) > 1 else None)
                    for i, (p, m, (X0, _, _, held)) in enumerate(zip(plants, models, prepared))]
        elif engine == "mjx":
            runs = _mjx_batch(plants, models, prepared, t, batched)
        else:
            runs = _open_loop_batch(plants, models, prepared, t, n_steps, short, batched, threads)
    out = []
    for i, (p, m, (X0, _, _, _), (x, u_held, rows)) in enumerate(zip(plants, models, prepared, runs)):
        ks = _recheck_samples(p, n_steps)
        if ks:
            B = len(X0)
            _check_steps(p, m, x[:, ks].reshape(B * len(ks), -1), u_held[:, ks].reshape(B * len(ks), -1),
                         np.tile(t[ks], B), np.repeat(np.arange(B), len(ks)), False, batched,
                         i if len(plants) > 1 else None, threads)
        for b in range(len(X0)):
            try:
                x[b] = p.check_run(t, x[b], u_held[b])
            except SimulationError as err:
                raise run_error(err, b if batched else None, i if len(plants) > 1 else None) from None
        traj = _trajectory(p, m, dt, t, x, u_held, rows, engine)
        out.append(traj if batched else traj[0])
    return out


def _initial_rows(plant, m, X0, t0) -> np.ndarray:
    """(B, nstate) full-physics initial states of single runs and batches alike: a reset data at t0
    (mj_getState), its qpos, qvel, act columns (``state_columns``) set from the book states all at once."""
    d = scratch(plant)
    mujoco.mj_resetData(m, d)
    d.time = t0
    rows = np.empty((len(X0), mujoco.mj_stateSize(m, _STATE)))
    mujoco.mj_getState(m, d, rows[0], _STATE)
    rows[1:] = rows[0]
    for column, value in zip(state_columns(m, rows), plant.to_mujoco(np.asarray(X0, float))):
        column[:] = np.reshape(value, column.shape)
    return rows


def _layout_groups(models, sizes) -> list[tuple[int, slice]]:
    """(first plant, its rows) of each run of consecutive plants whose models one ``mujoco.rollout`` call
    takes together, with MjData of the first one's model. From mujoco 4.2 rollout refuses models and data
    whose plugin configuration differs ("not the same mjData layout"): the plugin plants' parameters are
    plugin attributes, so a sweep's models differ there, and models of one class differ nowhere else."""
    groups, first, start = [], 0, 0
    for i in range(1, len(models) + 1):
        if i == len(models) or not np.array_equal(models[i].plugin_attr, models[first].plugin_attr):
            stop = start + sum(sizes[first:i])
            groups.append((first, slice(start, stop)))
            first, start = i, stop
    return groups


def _open_loop_batch(plants, models, prepared, t, n_steps, short, batched, threads):
    """[(x, u, rows)] per plant of open-loop runs: every (plant, run) row in one pool rollout.

    rollout stops stepping a row at its first warning and repeats that state to the end, so a warning
    shows as a sample time that does not advance; one step more than needed is rolled out (and dropped)
    so that a warning in the last needed step shows too. Such a row, or a non-finite one, is replayed
    alone, step by step, to raise with its time and state."""
    n_full = n_steps - short
    sizes = [len(X0) for X0, _, _, _ in prepared]
    nstate = mujoco.mj_stateSize(models[0], _STATE)
    init = np.concatenate([_initial_rows(p, m, X0, t[0]) for p, m, (X0, _, _, _) in zip(plants, models, prepared)])
    total = len(init)
    states = np.empty((total, n_full + 1, nstate))
    if n_full:
        control = np.empty((total, n_full + 1, models[0].nu))
        row_models = []
        r = 0
        for m, (_, _, _, held), size in zip(models, prepared, sizes):
            control[r:r + size, :n_full] = held.array[:, :n_full]
            control[r:r + size, n_full] = held.array[:, n_full - 1]  # the extra step: see above
            row_models += [m] * size
            r += size
        runner = _pool_rollout(threads)
        for first, rows in _layout_groups(models, sizes):
            n = rows.stop - rows.start
            runner.rollout(row_models[rows], _pool_datas(plants[first], max(1, runner.nthread)), init[rows],
                           control[rows], control_spec=_CTRL, skip_checks=True, nstep=n_full + 1,
                           state=states[rows], chunk_size=_chunk(n, runner.nthread))
    out, r = [], 0
    for i, (p, m, (X0, _, _, held), size) in enumerate(zip(plants, models, prepared, sizes)):
        rows = np.empty((size, len(t), nstate))
        rows[:, 0] = init[r:r + size]
        rows[:, 1:n_full + 1] = states[r:r + size, :n_full]
        models_b = _step_models(m, t, short)
        with run_data(p, m) as d:
            if short:
                last = models_b[-1]
                for b in range(size):
                    mujoco.mj_resetData(m, d)
                    mujoco.mj_setState(m, d, rows[b, -2], _STATE)
                    d.ctrl[:] = held.array[b, -1]
                    mujoco.mj_step(last, d)
                    mujoco.mj_getState(m, d, rows[b, -1], _STATE)
                    if np.count_nonzero(d.warning.number):
                        rows[b, -1, 0] = rows[b, -2, 0]  # flagged like a frozen rollout row below
            qpos, qvel, act = state_columns(m, rows)
            x = p.from_mujoco(qpos, qvel, act)
            x[:, 0] = X0
            times = np.concatenate([rows[:, :, 0], states[r:r + size, n_full:, 0]], axis=1) if n_full else \
                rows[:, :, 0]
            bad = ~(np.diff(times, axis=1) > 0).all(axis=1) | ~np.isfinite(x).reshape(size, -1).all(axis=1)
            for b in np.flatnonzero(bad):
                one = HeldInput(p.inputs, array=held.array[b])
                try:
                    _replay(p, models_b, d, X0[b], t, one)
                except SimulationError as err:
                    raise run_error(err, int(b) if batched else None, i if len(plants) > 1 else None) from None
        out.append((x, held.array, rows))
        r += size
    return out


def _mjx_batch(plants, models, prepared, t, batched):
    """[(x, u, rows)] per plant of open-loop runs stepped by MJX (``dynmodels.mjx.rollout``): the initial
    rows as the C engine makes them; the rows' time, qpos, qvel and act from MJX (the rest NaN: no signal
    of a plugin-free plant reads it). MJX raises no warnings, so a state that is not finite is the failure,
    named with the run, the time and the last finite state."""
    from . import mjx

    out = []
    for i, (p, m, (X0, _, _, held)) in enumerate(zip(plants, models, prepared)):
        rows = np.full((len(X0), len(t), mujoco.mj_stateSize(m, _STATE)), np.nan)
        rows[:, 0] = _initial_rows(p, m, X0, t[0])
        rows[:, 1:, 0] = t[1:]
        stepped = mjx.rollout(p, m, *state_columns(m, rows[:, 0]), held.array, t)
        for column, value in zip(state_columns(m, rows[:, 1:]), stepped):
            column[:] = value
        x = p.from_mujoco(*state_columns(m, rows))
        x[:, 0] = X0
        finite = np.isfinite(x).all(axis=2)
        if not finite.all():
            b = int(np.argmin(finite.all(axis=1)))
            k = int(np.argmin(finite[b])) - 1  # the step that made it
            err = SimulationError(f"{p.name}: the MJX run's state is not finite after the step from "
                                  f"t = {t[k]:.6g} s (dt = {t[k + 1] - t[k]:.6g} s)", t[k], x[b, k])
            raise run_error(err, b if batched else None, i if len(plants) > 1 else None)
        out.append((x, held.array, rows))
    return out


def _feedback_batch(plant, m, X0, t, held: BatchInput, n_steps, short, batched, plant_index):
    """(x, u, rows) of a batch of feedback runs: one vectorised call u(t, X) -> (B, m) per step, then one
    mj_step per run on its own MjData (kept across steps, as a single run keeps its own, so each run
    is bit-identical to a single feedback run given the same inputs)."""
    B = len(X0)
    nstate = mujoco.mj_stateSize(m, _STATE)
    x = np.empty((B, len(t), len(plant.states)))
    u_held = np.empty((B, n_steps, len(plant.inputs)))
    rows = np.empty((B, len(t), nstate))
    x[:, 0] = X0
    datas = [mujoco.MjData(plant.model) for _ in range(B)]
    for b, d in enumerate(datas):
        d.time = t[0]
        set_state(plant, d, X0[b], np.zeros(m.nu))
        mujoco.mj_getState(m, d, rows[b, 0], _STATE)
    step_models = _step_models(m, t, short)
    mj_step, get_state, from_mujoco = mujoco.mj_step, mujoco.mj_getState, plant.from_mujoco
    for k in range(n_steps):
        U = held.at(k, t[k], x[:, k])
        mk = step_models[k]
        for b, d in enumerate(datas):
            d.ctrl[:] = U[b]
            mj_step(mk, d)
            if np.count_nonzero(d.warning.number):
                raise run_error(_failure(plant, _warning(d) or "warning", t[k], x[b, k], mk.opt.timestep),
                                 b if batched else None, plant_index)
            get_state(m, d, rows[b, k + 1], _STATE)
        qpos, qvel, act = state_columns(m, rows[:, k + 1])
        x_next = from_mujoco(qpos, qvel, act)
        if not np.isfinite(x_next).all():
            b = int(np.argmin(np.isfinite(x_next).all(axis=1)))
            raise run_error(_failure(plant, "non-finite state", t[k], x[b, k], mk.opt.timestep),
                             b if batched else None, plant_index)
        u_held[:, k], x[:, k + 1] = U, x_next
    return x, u_held, rows
