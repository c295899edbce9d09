"""Batched MuJoCo runs (issue 10): ``simulate(x0=<(B, n)>)`` and ``sim.simulate_many`` through one pool
rollout, each run bit-identical to the single-run call; the errors name the run."""

from __future__ import annotations

import numpy as np
import pytest

import dynmodels
from dynmodels import InputError, SimulationError, check, sim, stability

MUJOCO = [n for n in dynmodels.names() if issubclass(dynmodels.plant_class(n), dynmodels.MujocoPlant)]
B = 5


def _starts(plant, rng, count=B):
    """``count`` starts around x0, within a fifth of the check's state box (half-widths) of it."""
    box = np.asarray(check.spec(plant).state_box, float)
    return plant.x0 + 0.2 * box * rng.uniform(-1, 1, (count, len(plant.states)))


def _same(a, b) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _same_run(batch, b, one) -> bool:
    return (_same(batch.t, one.t) and _same(batch.x[b], one.x) and _same(batch.u[b], one.u)
            and batch.signals.keys() == one.signals.keys()
            and all(_same(np.asarray(batch.signals[k])[b], np.asarray(one.signals[k])) for k in one.signals))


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
    assert all(s.batch is None and _same(s.x, p.simulate(t_final=0.3).x) for s, p in zip(single, plants))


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
            assert whole.shape[:2] == (2, 3) and _same(whole[i, j], one)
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
        assert _same(batched[k], single)
        limit = stability.StepLimit(m, sim.scratch(p), *(c[k] for c in parts), ctrl[k])
        for h in (m.opt.timestep, 10 * m.opt.timestep, 100 * m.opt.timestep):
            verdict = stability.stable_at(m, sim.scratch(p), *(c[k:k + 1] for c in parts), ctrl[k:k + 1], h)[0]
            assert verdict == (limit.finite and limit.stable(h)), h


def test_a_batched_trajectory_saves_as_npz_only(tmp_path):
    p = dynmodels.load("vehicle")
    batch = p.simulate(x0=np.zeros((3, 4)), t_final=0.2)
    path = batch.save(tmp_path / "b.npz")
    back = dynmodels.Trajectory.load(path)
    assert back.batch == 3 and _same(back.x, batch.x) and _same(back.signals["X"], batch.signals["X"])
    with pytest.raises(dynmodels.OutputError, match=r"a batch of 3 runs saves as \.npz"):
        batch.save(tmp_path / "b.csv")
    assert not (tmp_path / "b.csv").exists()
    batch[1].save(tmp_path / "one.csv")
    assert _same(dynmodels.Trajectory.load(tmp_path / "one.csv").x, batch.x[1])


def test_trajectory_stack_is_the_inverse_of_indexing_a_batch():
    p = dynmodels.load("vehicle")  # a plant with signals (X, Y) beside its states
    batch = p.simulate(x0=_starts(p, np.random.default_rng(3), 3), t_final=0.1)
    again = dynmodels.Trajectory.stack(batch[i] for i in range(3))
    assert again.batch == 3 and _same(again.x, batch.x) and _same(again.u, batch.u) and _same(again.t, batch.t)
    assert all(_same(again.signals[k], batch.signals[k]) for k in batch.signals) and again.meta == batch.meta
    with pytest.raises(dynmodels.InputError, match=r"runs must be one or more single-run Trajectories"):
        dynmodels.Trajectory.stack([])
    with pytest.raises(dynmodels.InputError, match=r"runs must be one or more single-run"):
        dynmodels.Trajectory.stack([batch])
    other = p.simulate(t_final=0.2)
    with pytest.raises(dynmodels.InputError, match=r"runs\[1\] is not a run of vehicle's on the same time grid"):
        dynmodels.Trajectory.stack([batch[0], other])
