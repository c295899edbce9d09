"""MjSpec -> MjModel -> stepping, the private map to the book's state, and MuJoCo warnings as errors.

Open-loop inputs (None, constant, array) run through ``mujoco.rollout`` in C, never step by step in
Python; a callable input is feedback and is evaluated once per step in a Python loop.
"""

from __future__ import annotations

import copy
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from . import mjwarn, stability
from .errors import InputError, SimulationError
from .inputs import prepare, step_count
from .trajectory import Trajectory

_INTEGRATORS = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "rk4": mujoco.mjtIntegrator.mjINT_RK4,
                "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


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
    for kind in mujoco.mjtWarning.__members__.values():
        if kind != mujoco.mjtWarning.mjNWARNING and data.warning[kind].number:
            return f"{kind.name} (index {data.warning[kind].lastinfo})"
    return None


def _fail(plant, what: str, t: float, x: np.ndarray, dt: float):
    log = mjwarn.current()
    said = log.describe() if log else ""
    raise SimulationError(f"{plant.name}: MuJoCo {what} in the step starting at t = {t:.6g} s "
                          f"(state {_state_text(plant, x)}); the run is unstable at dt = {dt:g} s: reduce dt "
                          f"or check the parameters" + (f"; {said}" if said else ""), t, x)


def step_limit(plant, m, x0, u0) -> stability.StepLimit:
    """The stability of ``m``'s integrator at the book state x0 with input u0 (see dynmodels.stability)."""
    return stability.StepLimit(m, scratch(plant), *plant.to_mujoco(x0), u0)


def scratch(plant) -> mujoco.MjData:
    """An MjData of the plant's model for this thread, reused (making one costs ~0.6 ms)."""
    local = plant._scratch
    if not hasattr(local, "data"):
        local.data = mujoco.MjData(plant.model)
    return local.data


# After a run the step is checked again at this many samples along it: a nonlinear plant's modes change
# with its state (the cart-pole's friction mode exists only while the cart sticks).
RECHECKS = 8


def check_step(plant, m, x, u, t, before: bool = True) -> None:
    """Refuse a step beyond the integrator's stability limit at the book state x with input u: such a
    run returns numbers that are not the physics (growing or ringing) long before MuJoCo warns."""
    key = (m.opt.timestep, int(m.opt.integrator), x.tobytes(), np.asarray(u, float).tobytes())
    if key in plant._stable_steps:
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
    if len(plant._stable_steps) > 256:
        plant._stable_steps.clear()
    plant._stable_steps[key] = True


def _recheck(plant, m, t, x, u) -> None:
    """The step check at RECHECKS samples along a finished run (see check_step)."""
    n = len(u)
    for k in sorted(set(np.linspace(0, n - 1, RECHECKS + 1).astype(int).tolist()) - {0}):
        check_step(plant, m, x[k], u[k], t[k], before=False)


def _state_text(plant, x) -> str:
    return ", ".join(f"{n}={v:.6g}" for n, v in zip(plant.states, x))


def simulate(plant, x0, t_final, u, dt, t0, integrator) -> Trajectory:
    """A MuJoCo run of ``plant`` (see MujocoPlant.simulate); MuJoCo's own warnings go into the error."""
    with mjwarn.capture():
        return _simulate(plant, x0, t_final, u, dt, t0, integrator)


def _simulate(plant, x0, t_final, u, dt, t0, integrator) -> Trajectory:
    t_final = plant.t_final if t_final is None else t_final
    x0, t, dt, held = prepare(plant, x0, t_final, u, dt, t0)
    _, short = step_count(float(t_final), dt)
    m = plant.model_for(None if dt == plant.dt else dt, integrator)
    check_step(plant, m, x0, held.first(), t[0])
    models = [m] * (len(t) - 1)
    if short:  # the last step ends the run exactly at t0 + t_final
        models[-1] = copy.copy(m)
        models[-1].opt.timestep = t[-1] - t[-2]
    d = mujoco.MjData(m)
    d.time = t[0]
    n_steps = len(t) - 1
    if held.array is not None:
        set_state(plant, d, x0, held.array[0])
        rows = np.empty((len(t), mujoco.mj_stateSize(m, _STATE)))
        mujoco.mj_getState(m, d, rows[0], _STATE)
        n_full = n_steps - short
        if n_full:
            states, _ = rollout.rollout(m, d, rows[:1], held.array[None, :n_full], nstep=n_full)
            rows[1:n_full + 1] = states[0]
        if short:
            mujoco.mj_setState(m, d, rows[-2], _STATE)
            d.ctrl[:] = held.array[-1]
            mujoco.mj_step(models[-1], d)
            mujoco.mj_getState(m, d, rows[-1], _STATE)
        qpos, qvel, act = _split(m, rows)
        x = plant.from_mujoco(qpos, qvel, act)
        x[0] = x0  # from_mujoco(to_mujoco(x0)) may differ from x0 in the last bit: x(t0) is x0 itself
        if _warning(d) or not np.isfinite(x).all():
            _replay(plant, models, x0, t, held)  # find the failing step and raise with its time and state
        u_held = held.array
    else:
        x = np.empty((len(t), len(plant.states)))
        u_held = np.empty((n_steps, len(plant.inputs)))
        rows = np.empty((len(t), mujoco.mj_stateSize(m, _STATE)))
        x[0] = x0
        set_state(plant, d, x0, np.zeros(m.nu))
        mujoco.mj_getState(m, d, rows[0], _STATE)
        for k in range(n_steps):
            u_held[k], x[k + 1] = step(plant, models[k], d, held, k, t, x[k])
            mujoco.mj_getState(m, d, rows[k + 1], _STATE)
        qpos, qvel, act = _split(m, rows)
    _recheck(plant, m, t, x, u_held)
    x = plant.check_run(t, x, u_held)
    return Trajectory(t, x, u_held, plant.states, plant.inputs, plant.name, "mujoco",
                      {"dt": float(dt), "integrator": _integrator_name(m), "params": dict(plant.params),
                       "preset": plant.preset}, plant.signals(qpos, qvel, act))


def step(plant, m, d, held, k, t, x):
    """One held-input step k from book state x: (u_k, the next book state); a MuJoCo warning or a
    non-finite state raises SimulationError with the step's time and starting state."""
    u = held.at(k, t[k], x)
    d.ctrl[:] = u
    mujoco.mj_step(m, d)
    x_next = plant.from_mujoco(d.qpos, d.qvel, d.act)
    if _warning(d) or not np.isfinite(x_next).all():
        _fail(plant, _warning(d) or "non-finite state", t[k], x, m.opt.timestep)
    return u, x_next


def _replay(plant, models, x0, t, held):
    d = mujoco.MjData(models[0])
    d.time = t[0]
    set_state(plant, d, x0, held.array[0])
    x = x0
    for k in range(len(t) - 1):
        _, x = step(plant, models[k], d, held, k, t, x)
    raise SimulationError(f"{plant.name}: rollout reported a warning that a step-by-step replay did not "
                          f"reproduce", t[0], x0)


def _split(m, states):
    """qpos, qvel, act columns of full-physics state rows (layout: time, qpos, qvel, act, ...)."""
    i = 1
    qpos = states[:, i:i + m.nq]
    i += m.nq
    qvel = states[:, i:i + m.nv]
    i += m.nv
    return qpos, qvel, states[:, i:i + m.na]


def _integrator_name(m) -> str:
    return next(k for k, v in _INTEGRATORS.items() if v == m.opt.integrator)
