"""The fast paths of dynmodels.sim (issue 10): reused MjData and Rollout objects, the cheap per-step
warning check and MuJoCo's time callback cleared while stepping. Behaviour only, no timings: every run is
bit-identical to a fresh-MjData step-by-step run, the time-callback pointer is put back (also after a
run that raises), the switch keeps it, and a warning still stops the run at the same step."""

from __future__ import annotations

import copy
import os
import threading

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import mjwarn, sim
from dynmodels.errors import InputError, SimulationError
from dynmodels.inputs import step_count, time_grid

STEPS = 40


def _slot():
    slot = sim.timer_slot()
    if slot is None:
        pytest.skip("libmujoco's mjcb_time is not reachable here")
    return slot


def _runs(plant):
    """(label, simulate keywords) of open-loop and feedback runs, whole and with a shortened last step."""
    m = len(plant.inputs)
    tf = STEPS * plant.dt
    ramp = 0.1 * np.linspace(0.0, 1.0, STEPS)[:, None] * np.ones(m)
    return [("none", dict(t_final=tf)),
            ("constant", dict(t_final=tf, u=np.full(m, 0.1))),
            ("array", dict(t_final=tf, u=ramp)),
            ("short", dict(t_final=tf + 0.37 * plant.dt, u=np.full(m, 0.1))),
            ("feedback", dict(t_final=tf, u=lambda t, x: np.full(m, 0.1) * np.cos(t))),
            ("feedback-short", dict(t_final=tf + 0.37 * plant.dt, u=lambda t, x: np.full(m, 0.05))),
            ("rk4", dict(t_final=tf, u=np.full(m, 0.1), integrator="rk4"))]


def _reference(plant, traj, kw):
    """The run as dynmodels stepped it before issue 10: a fresh MjData, one mj_step per step in Python
    (rollout's C loop is the same mj_step), the book state through the plant's map."""
    t = traj.t
    m = plant.model_for(None, kw.get("integrator"))
    models = [m] * (len(t) - 1)
    if step_count(float(kw["t_final"]), plant.dt)[1]:
        models[-1] = copy.copy(m)
        models[-1].opt.timestep = t[-1] - t[-2]
    u = kw.get("u")
    feedback = callable(u)
    d = mujoco.MjData(m)
    d.time = t[0]
    x0 = plant.x0
    sim.set_state(plant, d, x0, np.zeros(m.nu) if feedback else traj.u[0])
    x = [x0]
    rows = []
    for k in range(len(t) - 1):
        if not feedback and models[k] is not m:
            d.qacc_warmstart[:] = 0  # an open-loop run's shortened last step starts its solver cold (sim.py)
        d.ctrl[:] = np.asarray(u(t[k], x[-1].copy()), float) if feedback else traj.u[k]
        mujoco.mj_step(models[k], d)
        assert not np.count_nonzero(d.warning.number)
        if feedback:
            x.append(plant.from_mujoco(d.qpos, d.qvel, d.act))
        rows.append((d.qpos.copy(), d.qvel.copy(), d.act.copy()))
    if not feedback:
        q, v, a = (np.array([r[i] for r in rows]) for i in range(3))
        x = [x0, *plant.from_mujoco(q, v, a)]
    return np.array(x)


def _same(a, b) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _same_traj(a, b) -> bool:
    return (_same(a.t, b.t) and _same(a.x, b.x) and _same(a.u, b.u) and a.signals.keys() == b.signals.keys()
            and all(_same(np.asarray(a.signals[k]), np.asarray(b.signals[k])) for k in a.signals))


def test_every_run_is_bit_identical_to_a_fresh_mjdata_run_and_to_itself(mujoco_name):
    plant = dynmodels.load(mujoco_name)
    slot = sim.timer_slot()
    before = None if slot is None else slot.value
    for label, kw in _runs(plant):
        first = plant.simulate(**kw)
        assert _same(first.x, _reference(plant, first, kw)), label
        plant.simulate(t_final=7 * plant.dt, u=lambda t, x: np.full(len(plant.inputs), -0.2))  # dirty the data
        again = plant.simulate(**kw)
        assert _same_traj(first, again), label
    assert (None if slot is None else slot.value) == before


def test_the_timer_slot_is_the_bindings_callback_in_the_loaded_libmujoco():
    slot = _slot()
    assert slot.value is not None  # the bindings install one at import
    assert sim.code_file(slot.value).startswith(os.path.dirname(os.path.abspath(mujoco.__file__)))
    assert mujoco.get_mjcb_time() is None  # invisible to the bindings' getter


@pytest.mark.parametrize("kind", ["open-loop", "feedback"])
def test_the_timer_is_off_while_stepping_and_put_back_after(kind, monkeypatch):
    monkeypatch.delenv("DYNMODELS_KEEP_MJCB_TIME", raising=False)
    slot = _slot()
    before = slot.value
    p = dynmodels.load("pendulum")
    seen = []
    u = (lambda t, x: seen.append(slot.value) or [0.0]) if kind == "feedback" else np.zeros(20)[:, None]
    p.simulate(t_final=20 * p.dt, u=u)
    assert slot.value == before
    if kind == "feedback":
        assert seen and set(seen) == {None}
    d = p.sim_cache.run_datas(p.model)[-1]  # the run's reused MjData: its profiling timer gained nothing
    assert d.timer[mujoco.mjtTimer.mjTIMER_STEP].number > 0
    assert d.timer[mujoco.mjtTimer.mjTIMER_STEP].duration == 0


@pytest.mark.parametrize("switch", ["env", "attribute"])
@pytest.mark.parametrize("kind", ["open-loop", "feedback"])
def test_the_switch_keeps_the_timer(switch, kind, monkeypatch):
    slot = _slot()
    before = slot.value
    if switch == "env":
        monkeypatch.setenv("DYNMODELS_KEEP_MJCB_TIME", "1")
    else:
        monkeypatch.setattr(sim, "KEEP_MJCB_TIME", True)
    p = dynmodels.load("pendulum")
    seen = []
    u = (lambda t, x: seen.append(slot.value) or [0.0]) if kind == "feedback" else np.zeros(20)[:, None]
    a = p.simulate(t_final=20 * p.dt, u=u)
    assert slot.value == before
    if kind == "feedback":
        assert set(seen) == {before}
    assert p.sim_cache.run_datas(p.model)[-1].timer[mujoco.mjtTimer.mjTIMER_STEP].duration > 0
    monkeypatch.delenv("DYNMODELS_KEEP_MJCB_TIME", raising=False)
    monkeypatch.setattr(sim, "KEEP_MJCB_TIME", False)
    assert _same_traj(a, p.simulate(t_final=20 * p.dt, u=u))  # the clock changes no bit


def test_a_user_time_callback_is_kept():
    slot = _slot()
    before = slot.value
    calls = []
    mujoco.set_mjcb_time(lambda: calls.append(1) or 0.0)
    try:
        p = dynmodels.load("pendulum")
        p.simulate(t_final=5 * p.dt, u=lambda t, x: [0.0])
        assert calls
    finally:
        mujoco.set_mjcb_time(None)
    assert slot.value == before


def _raise(t, x):
    if t > 0.05:
        raise KeyError("controller")
    return [0.0]


def _bad_shape(t, x):
    return [0.0] if t < 0.05 else [0.0, 1.0]


@pytest.mark.parametrize("u, error", [(_raise, KeyError), (_bad_shape, InputError),
                                      (lambda t, x: [1e300] if t > 0.05 else [0.0], SimulationError),
                                      ("array", SimulationError)])
def test_the_timer_pointer_is_put_back_after_a_run_that_raises(u, error):
    slot = _slot()
    before = slot.value
    p = dynmodels.load("pendulum")
    if isinstance(u, str):
        u = np.zeros((30, 1))
        u[10] = 1e300
    with pytest.raises(error):
        p.simulate(t_final=30 * p.dt, u=u)
    assert slot.value == before
    assert sim.stepping_depth() == 0
    p.simulate(t_final=5 * p.dt)  # the reused MjData is usable after a failed run
    assert slot.value == before


def _first_warning(plant, u_rows, t):
    """(step, its starting book state, the warning text as the per-kind scan names it) of a fresh-MjData
    step-by-step run. MuJoCo's warning is captured (dynmodels.mjwarn), as dynmodels' own runs capture it, so
    this reference run writes no MUJOCO_LOG.TXT into the working directory."""
    m = plant.model
    d = mujoco.MjData(m)
    d.time = t[0]
    x = plant.x0
    sim.set_state(plant, d, x, u_rows[0])
    with mjwarn.capture():
        for k in range(len(t) - 1):
            d.ctrl[:] = u_rows[k]
            mujoco.mj_step(m, d)
            for kind in mujoco.mjtWarning.__members__.values():
                if kind != mujoco.mjtWarning.mjNWARNING and d.warning[kind].number:
                    return k, x, f"{kind.name} (index {d.warning[kind].lastinfo})"
            x = plant.from_mujoco(d.qpos, d.qvel, d.act)
    raise AssertionError("no warning")


@pytest.mark.parametrize("kind", ["array", "feedback"])
def test_a_warning_stops_the_run_at_the_same_step_with_the_same_message(kind):
    p = dynmodels.load("pendulum")
    n = 100
    t = time_grid(n * p.dt, p.dt)
    rows = np.zeros((n, 1))
    rows[50:] = 1e300
    k, x_k, text = _first_warning(p, rows, t)
    u = rows if kind == "array" else (lambda tt, x: rows[int(round(tt / p.dt))])
    with pytest.raises(SimulationError) as err:
        p.simulate(t_final=n * p.dt, u=u)
    assert k == 50 and err.value.time == t[k] and _same(np.asarray(err.value.state, float), np.asarray(x_k, float))
    assert str(err.value).startswith(f"pendulum: MuJoCo {text} in the step starting at t = {t[k]:.6g} s ")


def test_a_run_inside_a_feedback_input_does_not_disturb_the_outer_run():
    p = dynmodels.load("pendulum")
    inner = []

    def u(t, x):
        inner.append(p.simulate(x0=x, t_final=3 * p.dt, u=np.zeros(1)).x[-1])
        return [-0.5 * x[0]]

    nested = p.simulate(t_final=15 * p.dt, u=u)
    plain = p.simulate(t_final=15 * p.dt, u=lambda t, x: [-0.5 * x[0]])
    assert _same_traj(nested, plain)
    assert all(_same(a, p.simulate(x0=x, t_final=3 * p.dt, u=np.zeros(1)).x[-1])
               for a, x in zip(inner, plain.x[:-1]))


def test_concurrent_runs_are_bit_identical_to_serial_ones_and_restore_the_pointer():
    slot = sim.timer_slot()
    before = None if slot is None else slot.value
    p = dynmodels.load("pendulum")
    jobs = [dict(x0=[0.1 * (i + 1), 0.0], t_final=60 * p.dt,
                 u=(lambda t, x: [-0.3 * x[1]]) if i % 2 else np.full(1, 0.05 * i)) for i in range(6)]
    serial = [p.simulate(**kw) for kw in jobs]
    got = [None] * len(jobs)
    errors = []

    def work(i):
        try:
            for _ in range(3):
                got[i] = p.simulate(**jobs[i])
        except Exception as err:  # pragma: no cover - reported below
            errors.append(err)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(jobs))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors
    assert all(_same_traj(a, b) for a, b in zip(serial, got))
    assert (None if slot is None else slot.value) == before and sim.stepping_depth() == 0


# What `import dynmodels` leaves for where it is used (issue 10: within 1.3x `import mujoco`; benchmarks/).
LAZY = ("scipy.integrate", "scipy.linalg", "gymnasium", "matplotlib", "control", "dm_control", "xarray", "ray")


def test_import_dynmodels_leaves_the_heavy_packages_for_their_first_use():
    """scipy.integrate (half of `import dynmodels` when imported eagerly), Gymnasium (a quarter), matplotlib,
    python-control, dm_control, xarray, Ray: none is imported by `import dynmodels`; scipy.integrate loads
    with the first scipy run, and the Gymnasium ids are there once Gymnasium is imported, in either order."""
    import subprocess
    import sys

    code = ("import sys, dynmodels\n"
            f"print(*[m for m in {LAZY!r} if m in sys.modules] or ['none'])\n"
            "dynmodels.load('first_order').simulate(t_final=0.1)  # scipy LSODA\n"
            "import gymnasium\n"
            "print('scipy.integrate' in sys.modules, sum(i.startswith('dynmodels/') for i in gymnasium.registry))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    imported, after = done.stdout.splitlines()
    assert imported == "none"
    from dynmodels.gym import tasks

    assert after.split() == ["True", str(len(tasks()))]
