"""dynmodels.sim, one run and a batch. The fast paths (reused MjData and Rollout objects, the cheap
per-step warning check, MuJoCo's time callback cleared while stepping) as behaviour, no timings: every
run is bit-identical to a fresh-MjData step-by-step run, the time-callback pointer is put back (also
after a run that raises), the switch keeps it, and a warning stops the run at the same step. A batch
(``simulate(x0=<(B, n)>)``, ``sim.simulate_many``) runs through one pool rollout, each run bit-identical
to the single-run call; its errors name the run."""

from __future__ import annotations

import copy
import os
import threading

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import InputError, SimulationError, check, mjwarn, sim, stability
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


MUJOCO = [n for n in dynmodels.names() if issubclass(dynmodels.plant_class(n), dynmodels.MujocoPlant)]
B = 5


def _starts(plant, rng, count=B):
    """``count`` starts around x0, within a fifth of the check's state box (half-widths) of it."""
    box = np.asarray(check.spec(plant).state_box, float)
    return plant.x0 + 0.2 * box * rng.uniform(-1, 1, (count, len(plant.states)))


def _same_array(a, b) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _same_run(batch, b, one) -> bool:
    return (_same_array(batch.t, one.t) and _same_array(batch.x[b], one.x) and _same_array(batch.u[b], one.u)
            and batch.signals.keys() == one.signals.keys()
            and all(_same_array(np.asarray(batch.signals[k])[b], np.asarray(one.signals[k])) for k in one.signals))


@pytest.mark.parametrize("name", MUJOCO)
def test_every_run_of_a_batch_is_bit_identical_to_the_single_call(name):
    p = dynmodels.load(name)
    rng = np.random.default_rng(10)
    X0 = _starts(p, rng)
    m = len(p.inputs)
    n = 40
    U = 0.5 * np.asarray(check.spec(p).input_box, float) * rng.uniform(-1, 1, (B, n, m))  # one for each run
    cases = [("array", dict(t_final=n * p.dt, u=U[0]), lambda b: U[0]),
             ("per-run array", dict(t_final=n * p.dt, u=U), lambda b: U[b]),
             ("short last step", dict(t_final=(n - 1 + 0.37) * p.dt, u=U), lambda b: U[b]),
             ("none", dict(t_final=n * p.dt), lambda b: None)]
    for label, kw, single_u in cases:
        batch = p.simulate(x0=X0, **kw)
        assert batch.batch == B and batch.x.shape == (B, len(batch.t), len(p.states)), label
        assert batch.u.shape == (B, len(batch.t) - 1, m), label
        for b in range(B):
            one = p.simulate(x0=X0[b], **{**kw, "u": single_u(b)})
            assert _same_run(batch, b, one), (label, b)


@pytest.mark.parametrize("name", ["pendulum", "cartpole", "stepper"])
def test_a_vectorised_feedback_law_runs_each_row_as_its_single_run(name):
    p = dynmodels.load(name)
    X0 = _starts(p, np.random.default_rng(11))
    m = len(p.inputs)
    gain = np.linspace(0.1, 0.3, m)

    def law(t, X):  # elementwise: row b's arithmetic is the single law's
        return -gain * X[:, :1] + 0.01 * np.cos(t)

    batch = p.simulate(x0=X0, t_final=30.37 * p.dt, u=law)
    for b in range(B):
        one = p.simulate(x0=X0[b], t_final=30.37 * p.dt, u=lambda t, x: law(t, x[None])[0])
        assert _same_run(batch, b, one), b


def test_a_batch_of_one_and_a_batch_from_u_alone():
    p = dynmodels.load("cartpole")
    one = p.simulate(x0=p.x0, t_final=0.05)
    batch = p.simulate(x0=p.x0[None], t_final=0.05)
    assert batch.batch == 1 and _same_run(batch, 0, one)
    U = np.random.default_rng(3).uniform(-5, 5, (3, 50, 1))
    from_u = p.simulate(t_final=0.05, u=U)  # x0 (n,) is shared by the runs of an (B, N, m) u
    assert from_u.batch == 3
    for b in range(3):
        assert _same_run(from_u, b, p.simulate(t_final=0.05, u=U[b]))


def test_simulate_many_runs_one_model_per_plant_bit_identically():
    plants = [dynmodels.load("pendulum", l=v) for v in (0.5, 1.0, 2.0)]
    X0 = _starts(plants[0], np.random.default_rng(4), 3)
    runs = sim.simulate_many(plants, x0=X0, t_final=0.3)
    assert len(runs) == 3
    for p, traj in zip(plants, runs):
        assert traj.meta["params"]["l"] == p.params["l"]
        for b in range(3):
            assert _same_run(traj, b, p.simulate(x0=X0[b], t_final=0.3))
    single = sim.simulate_many(plants, t_final=0.3)  # x0 one state: single-run trajectories
    assert all(s.batch is None and _same_array(s.x, p.simulate(t_final=0.3).x) for s, p in zip(single, plants))


@pytest.mark.parametrize("plants, match", [
    ([], "non-empty list"),
    (["pendulum"], r"plants\[0\] must be a MuJoCo plant"),
    ([dynmodels.load("pendulum"), dynmodels.load("cartpole")], "must be of one class"),
    ([dynmodels.load("logistic")], r"plants\[0\] must be a MuJoCo plant"),
])
def test_simulate_many_refuses_what_is_not_one_class_of_mujoco_plants(plants, match):
    with pytest.raises(InputError, match=match):
        sim.simulate_many(plants, t_final=0.1)


def test_simulate_many_asks_for_dt_where_the_plants_default_steps_differ(monkeypatch):
    a, b = dynmodels.load("pendulum", l=1.0), dynmodels.load("pendulum", l=2.0)
    monkeypatch.setattr(type(b), "dt", property(lambda self: 0.002 if self.params["l"] == 2.0 else 0.001))
    with pytest.raises(InputError, match=r"dt: the plants' default steps differ \(0\.001, 0\.002 s\)"):
        sim.simulate_many([a, b], t_final=0.1)
    assert len(sim.simulate_many([a, b], t_final=0.01, dt=0.001)) == 2


@pytest.mark.parametrize("kw, match", [
    (dict(x0=np.zeros((3, 3))), r"x0 must have shape \(B, 4\)"),
    (dict(x0=np.zeros((0, 4))), "at least one run"),
    (dict(x0=[[0, 0, 0, 0], [0, np.inf, 0, 0]]), r"x0 must be finite; run 1: theta_dot = inf"),
    (dict(x0=np.zeros((3, 4)), u=np.zeros((2, 50, 1))), r"u \(batch array\) must have shape \(3, 50, 1\)"),
    (dict(x0=np.zeros((3, 4)), u=lambda t, X: np.zeros((2, 1))), r"u\(t, X\) at t = 0 s must have shape \(3, 1\)"),
    (dict(x0=np.zeros((3, 4)), u=lambda t: 0), "vectorised callable u"),
])
def test_bad_batch_arguments_name_the_field_before_any_run(kw, match):
    with pytest.raises(InputError, match=match):
        dynmodels.load("cartpole").simulate(t_final=0.05, **kw)


def test_a_batch_is_refused_beyond_the_memory_cap_counting_every_run(monkeypatch):
    monkeypatch.setenv("DYNMODELS_MAX_RUN_BYTES", "1e6")
    p = dynmodels.load("pendulum")
    p.simulate(x0=np.zeros(2), t_final=10.0)  # one run of 1000 steps fits
    with pytest.raises(InputError, match="steps"):
        p.simulate(x0=np.zeros((200, 2)), t_final=10.0)


def test_a_run_that_fails_in_a_batch_is_named_with_its_time():
    p = dynmodels.load("cartpole")
    for run, step in ((2, 50), (1, 99)):  # mid-run, and in the last step
        u = np.zeros((4, 100, 1))
        u[run, step:] = 1e12  # MuJoCo: "huge value in CTRL"
        with pytest.raises(SimulationError, match=rf"^run {run}: cartpole: MuJoCo mjWARN_BADCTRL .* t = "
                                                  rf"{step / 1000:g} s") as err:
            p.simulate(x0=np.zeros((4, 4)), t_final=0.1, u=u)
        assert err.value.run == run and err.value.time == pytest.approx(step * 1e-3)


def test_a_start_beyond_the_step_limit_in_a_batch_is_named_before_the_run():
    p = dynmodels.load("pendulum")
    with pytest.raises(SimulationError, match=r"^run 2: pendulum: dt = 0\.01 s is beyond the RK4 integrator's "
                                              r"stability limit at x0"):
        p.simulate(x0=[[0.1, 0], [0.1, 0], [0, 2e11], [0.2, 0]], t_final=0.5)


@pytest.mark.parametrize("name", MUJOCO)
def test_to_mujoco_of_stacked_states_is_each_states_own_bit_for_bit(name):
    """A batch's step check converts all its states in one to_mujoco call: each row must be the single
    state's conversion (the one set_state uses), and round-trip through from_mujoco as it does."""
    p = dynmodels.load(name)
    X = _starts(p, np.random.default_rng(7), 6).reshape(2, 3, -1)  # any leading shape
    stacked = p.to_mujoco(X)
    for i, j in np.ndindex(2, 3):
        for whole, one in zip(stacked, p.to_mujoco(X[i, j])):
            assert whole.shape[:2] == (2, 3) and _same_array(whole[i, j], one)
    np.testing.assert_allclose(p.from_mujoco(*stacked), X, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", MUJOCO)
def test_the_batched_jacobians_are_the_single_ones_bit_for_bit(name):
    p = dynmodels.load(name)
    X = _starts(p, np.random.default_rng(5), 4)
    m = p.model
    ctrl = np.full((4, m.nu), 0.1)
    parts = p.to_mujoco(X)
    batched = stability.jacobians(m, sim.scratch(p), *parts, ctrl)
    for k in range(4):
        single = stability.jacobian(m, sim.scratch(p), *(c[k] for c in parts), ctrl[k])
        assert _same_array(batched[k], single)
        limit = stability.StepLimit(m, sim.scratch(p), *(c[k] for c in parts), ctrl[k])
        for h in (m.opt.timestep, 10 * m.opt.timestep, 100 * m.opt.timestep):
            verdict = stability.stable_at(m, sim.scratch(p), *(c[k:k + 1] for c in parts), ctrl[k:k + 1], h)[0]
            assert verdict == (limit.finite and limit.stable(h)), h


def test_a_batched_trajectory_saves_as_npz_only(tmp_path):
    p = dynmodels.load("vehicle")
    batch = p.simulate(x0=np.zeros((3, 4)), t_final=0.2)
    path = batch.save(tmp_path / "b.npz")
    back = dynmodels.Trajectory.load(path)
    assert back.batch == 3 and _same_array(back.x, batch.x) and _same_array(back.signals["X"], batch.signals["X"])
    with pytest.raises(dynmodels.OutputError, match=r"a batch of 3 runs saves as \.npz"):
        batch.save(tmp_path / "b.csv")
    assert not (tmp_path / "b.csv").exists()
    batch[1].save(tmp_path / "one.csv")
    assert _same_array(dynmodels.Trajectory.load(tmp_path / "one.csv").x, batch.x[1])


def test_trajectory_stack_is_the_inverse_of_indexing_a_batch():
    p = dynmodels.load("vehicle")  # a plant with signals (X, Y) beside its states
    batch = p.simulate(x0=_starts(p, np.random.default_rng(3), 3), t_final=0.1)
    again = dynmodels.Trajectory.stack(batch[i] for i in range(3))
    assert again.batch == 3 and _same_array(again.x, batch.x) and _same_array(again.u, batch.u)
    assert _same_array(again.t, batch.t)
    assert all(_same_array(again.signals[k], batch.signals[k]) for k in batch.signals) and again.meta == batch.meta
    with pytest.raises(dynmodels.InputError, match=r"runs must be one or more single-run Trajectories"):
        dynmodels.Trajectory.stack([])
    with pytest.raises(dynmodels.InputError, match=r"runs must be one or more single-run"):
        dynmodels.Trajectory.stack([batch])
    other = p.simulate(t_final=0.2)
    with pytest.raises(dynmodels.InputError, match=r"runs\[1\] is not a run of vehicle's on the same time grid"):
        dynmodels.Trajectory.stack([batch[0], other])
