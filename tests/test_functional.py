"""dynmodels.functional: every functional (JAX) environment against its dm_control task, step for step on
CPU in float64, from the same state, under the same actions, to the end of a short episode; its random
initial states against the dm_control task's; its reward terms (base.array_tolerance) against dm_control's
rewards.tolerance; and its refusals.

One XLA compile of a vmapped reset and one of a vmapped step per task: 20-40 s each here (two shared
cores, under load), so two tasks run in every suite (theta-r reach: a 2-input action, an observation from
MuJoCo's kinematics; the quarter car: an exogenous input, an activation, a task state kept by after_step)
and the others in the soak (``-m soak``), as tests/test_mjx.py does.
"""

from __future__ import annotations

import functools
import inspect
import math
import subprocess
import sys

import numpy as np
import pytest

jax = pytest.importorskip("jax", reason='dynmodels.functional needs JAX, the extra: pip install "dynmodels[jax]"')
pytest.importorskip("mujoco.mjx", reason='dynmodels.functional needs mujoco-mjx: pip install "dynmodels[jax]"')

import jax.numpy as jnp  # noqa: E402
from dm_control.utils import rewards  # noqa: E402
from scipy import stats  # noqa: E402

import dynmodels  # noqa: E402
from dynmodels import functional, suite  # noqa: E402
from dynmodels.errors import DynmodelsError, InputError, UnknownPlantError  # noqa: E402
from dynmodels.mjx import MjxError  # noqa: E402
from dynmodels.suite import base  # noqa: E402

TASKS = functional.tasks()
# The tasks every suite runs (module docstring); the others are in the soak.
EVERY_SUITE = {("theta_r", "reach"), ("quarter_car", "ride_comfort")}
STEPS = 20  # control steps of the compared episodes (their time limit): short, the end included
KEYS = 256  # functional resets per task: the initial-state distribution, and the four episodes drawn from them
# Measured on CPU, float64 (|functional - dm_control| / (1 + |dm_control|), four episodes a task): the quarter
# car's reward 1.7e-15 and state 1.2e-15, every other task's states, observations and rewards within 5e-16;
# held to 1e-12.
RTOL = 1e-12


def marked(pairs):
    return [pytest.param(d, t, marks=() if (d, t) in EVERY_SUITE else pytest.mark.soak, id=f"{d}-{t}")
            for d, t in pairs]


@functools.cache
def env_of(domain: str, task: str):
    """The task's functional environment with a time limit of STEPS control steps."""
    control_timestep = suite.load(domain, task).control_timestep()
    return functional.make(domain, task, time_limit=STEPS * control_timestep)


@functools.cache
def resets(domain: str, task: str):
    """KEYS functional resets (one jit of a vmapped reset), as numpy."""
    env = env_of(domain, task)
    keys = jax.random.split(jax.random.key(2024), KEYS)
    with jax.enable_x64(True):
        states = jax.jit(jax.vmap(env.reset))(keys)
    return jax.tree.map(np.asarray, states)


def pick(tree, b):
    return jax.tree.map(lambda a: a[b], tree)


def start_dm_control(dm, state):
    """Start the dm_control environment ``dm`` (of the same task) at the functional State ``state`` (one
    episode's, numpy): reset (so that dm_control steps it), then its MuJoCo state and the task's own state
    set from ``state``."""
    dm.reset()
    physics = dm.physics
    with physics.reset_context():
        d = physics.data
        d.qpos[:], d.qvel[:], d.act[:] = state.data.qpos, state.data.qvel, state.data.act
    for name, value in state.task.items():
        setattr(dm.task, name, value)
    return dm


def close(a, b) -> float:
    """The largest |a - b| / (1 + |b|)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / (1 + np.abs(b)), initial=0.0))


def compare(domain: str, task: str) -> tuple[dict, list, np.ndarray]:
    """Four episodes of the functional environment (one jit of a vmapped lax.scan of its step) against
    dm_control's from the same states under the same actions: the largest relative differences of the
    states, observations and rewards (``close``), the rewards at the KEYS initial states and the
    functional rewards (4, steps); every step's count and done, and the episode's end, asserted."""
    env = env_of(domain, task)
    states = resets(domain, task)
    # Four episodes: the two initial states dm_control rewards most (so that a reward that is 0 away from
    # its goal, the pendulum's, is compared where it is not), and the first two others.
    dm = env.dm_control_env(random=0)
    reward0 = []
    for b in range(KEYS):
        dm = start_dm_control(dm, pick(states, b))
        reward0.append(dm.task.get_reward(dm.physics))
    best = list(np.argsort(reward0, kind="stable")[::-1][:2])
    chosen = best + [b for b in range(KEYS) if b not in best][:2]
    start = pick(states, np.asarray(chosen))
    actions = np.random.default_rng(7).uniform(-1.2, 1.2, (4, STEPS + 2, env.action_size))  # some clipped

    def episode(state, actions):
        def body(s, a):
            s = env.step(s, a)
            return s, (env.book_state(s), s.obs, s.reward, s.done, s.step)
        return jax.lax.scan(body, state, actions)[1]

    with jax.enable_x64(True):
        x, obs, reward, done, count = jax.tree.map(np.asarray, jax.jit(jax.vmap(episode))(start, jnp.asarray(actions)))

    worst = {"state": 0.0, "observation": 0.0, "reward": 0.0}
    for e, b in enumerate(chosen):
        dm = start_dm_control(dm, pick(states, b))
        first = dm.task.get_observation(dm.physics)
        assert list(first) == list(states.obs) == list(env.observation_spec)
        worst["observation"] = max(worst["observation"], *(close(states.obs[k][b], v) for k, v in first.items()))
        assert states.step[b] == 0 and not states.done[b] and states.reward[b] == 0.0
        for k in range(STEPS + 2):
            ts = dm.step(actions[e, k])
            worst["state"] = max(worst["state"], close(x[e, k], dm.physics.book_state()))
            worst["observation"] = max(worst["observation"],
                                       *(close(obs[name][e, k], v) for name, v in ts.observation.items()))
            worst["reward"] = max(worst["reward"], close(reward[e, k], ts.reward))
            assert count[e, k] == k + 1
            assert bool(done[e, k]) == ts.last(), f"step {k + 1}: done {done[e, k]}, dm_control's {ts.step_type}"
            if ts.last():
                break
        assert ts.last() and env.episode_length == k + 1, f"the episode ended at step {k + 1}"
    return worst, reward0, reward


@pytest.mark.parametrize("domain, task", marked(TASKS))
def test_functional_matches_dm_control_step_for_step(domain, task):
    worst, reward0, reward = compare(domain, task)
    assert max(worst.values()) <= RTOL, worst
    # the episodes are not trivial: the rewards compared are not all one number
    assert np.ptp(reward) > 0 or np.ptp(reward0) > 0, "every reward compared was the same"


@pytest.mark.parametrize("domain, task", marked(TASKS))
def test_initial_states_have_the_dm_control_distribution(domain, task):
    """The functional resets (jax.random) and dm_control's (numpy's RandomState) draw the same initial book
    state and task state (a target, a road): a two-sample Kolmogorov-Smirnov test of each component, at
    fixed seeds (so it is not flaky), p > 1e-3; components drawn as constants are equal."""
    env = env_of(domain, task)
    states = resets(domain, task)
    functional_draws = np.concatenate([np.asarray(env.book_state(states))] +
                                      [np.reshape(a, (KEYS, -1)) for a in jax.tree.leaves(states.task)], axis=1)
    dm = env.dm_control_env(random=11)
    dm_draws = []
    for _ in range(KEYS):
        dm.reset()
        leaves = [np.ravel(a) for a in jax.tree.leaves([getattr(dm.task, name) for name in states.task])]
        dm_draws.append(np.concatenate([dm.physics.book_state()] + leaves))
    dm_draws = np.asarray(dm_draws, float)
    assert functional_draws.shape == dm_draws.shape
    for i in range(dm_draws.shape[1]):
        a, b = functional_draws[:, i], dm_draws[:, i]
        if np.ptp(b) == 0:
            np.testing.assert_array_equal(a, b, err_msg=f"component {i} is drawn as a constant by dm_control")
        else:
            p = stats.ks_2samp(a, b).pvalue
            assert p > 1e-3, f"component {i}: KS p = {p:.2g} (functional {a.min():.3g}..{a.max():.3g}, " \
                             f"dm_control {b.min():.3g}..{b.max():.3g})"


# --- the reward terms ------------------------------------------------------------------------------------

@pytest.mark.parametrize("sigmoid", base.SIGMOIDS)
def test_array_tolerance_is_dm_control_tolerance(sigmoid):
    """base.array_tolerance (written from dm_control's documented definition) in jax.numpy and in numpy
    against dm_control's own rewards.tolerance, at 4001 points of each of 6 bounds x 3 margins x 3 or 4
    values at the margin (the bounds themselves and one margin beyond them among the points); every task's
    reward is made of it (the gaussian sigmoid). Measured: within 1.1e-16 for the gaussian, 4.4e-16 for the
    hyperbolic, 1.6e-15 for tanh_squared (1 - tanh^2 near 0: one ulp of tanh), exactly for the others
    (below 1e-300 a gaussian may be 0 in one and subnormal in the other)."""
    x = np.linspace(-6.0, 6.0, 4001)
    worst = 0.0
    values = (0.1, 0.5, 0.95) + ((0.0,) if sigmoid in ("cosine", "linear", "quadratic") else ())
    for bounds in ((0.0, 0.0), (-1.0, 2.0), (-np.inf, 0.5), (0.5, np.inf), (-0.2, 0.2), (3.0, 3.0)):
        for margin in (0.0, 0.3, 2.0):
            points = np.concatenate([x, [b + s * m for b in bounds for s in (-1, 0, 1) for m in (0, margin)
                                         if np.isfinite(b)]])
            for value in values:
                want = rewards.tolerance(points, bounds=bounds, margin=margin, sigmoid=sigmoid, value_at_margin=value)
                with jax.enable_x64(True):
                    got = np.asarray(base.array_tolerance(jnp, jnp.asarray(points), bounds, margin, sigmoid, value))
                mine = base.array_tolerance(np, points, bounds, margin, sigmoid, value)
                worst = max(worst, np.max(np.abs(got - want)), np.max(np.abs(mine - want)))
                assert np.array_equal(got == 1.0, want == 1.0)  # in bounds: exactly 1
    assert worst <= 4e-15, worst


def test_tolerance_is_dm_control_for_numpy_and_refuses_bad_arguments():
    for v in (0.3, np.float64(-0.7), np.linspace(-2, 2, 9)):  # numpy: dm_control's own function, its bits
        assert np.array_equal(base.tolerance(v, bounds=(-0.25, 0.25), margin=1.0),
                              rewards.tolerance(v, bounds=(-0.25, 0.25), margin=1.0))
    with jax.enable_x64(True):
        assert float(base.tolerance(jnp.asarray(1.5), bounds=(0.0, 1.0), margin=0.5)) == pytest.approx(0.1, abs=1e-15)
    for kwargs, field in (({"bounds": (1.0, 0.0)}, "bounds"), ({"margin": -1.0}, "margin"),
                          ({"sigmoid": "gauss"}, "sigmoid"),
                          ({"margin": 1.0, "value_at_margin": 1.0}, "value_at_margin"),
                          ({"margin": 1.0, "value_at_margin": 0.0}, "value_at_margin")):
        with pytest.raises(InputError, match=field):
            base.array_tolerance(np, np.zeros(3), **kwargs)
    base.array_tolerance(np, np.zeros(3), margin=1.0, sigmoid="linear", value_at_margin=0.0)  # reaches 0: allowed


# --- the environment's interface and refusals --------------------------------------------------------------

def test_specs_are_dm_control_ones():
    domain, task = sorted(EVERY_SUITE)[0]
    env, dm = env_of(domain, task), suite.load(domain, task)
    assert env.observation_spec == dm.observation_spec()
    assert dict(env.observation_size) == {k: s.shape for k, s in dm.observation_spec().items()}
    assert env.action_spec == dm.action_spec() and env.action_size == dm.action_spec().shape[0]
    assert env.n_sub_steps * env.plant.model.opt.timestep == pytest.approx(dm.control_timestep(), rel=1e-15)
    assert env.episode_length == STEPS
    assert functional.make(domain, task, time_limit=math.inf).episode_length is None
    assert all(not dynmodels.plant_class(d).uses_plugins for d, _ in TASKS)
    assert set(TASKS) == {(d, t) for d, t in suite.ALL_TASKS if not dynmodels.plant_class(d).uses_plugins}


def test_flat_observation_and_n_sub_steps():
    domain, task = sorted(EVERY_SUITE)[0]
    env = functional.make(domain, task, environment_kwargs={"flat_observation": True, "n_sub_steps": 3})
    dm = env.dm_control_env(random=0)
    assert env.n_sub_steps == 3 and env.control_timestep == dm.control_timestep()
    with jax.enable_x64(True):
        state = jax.tree.map(np.asarray, env.reset(jax.random.key(0)))
    dm = start_dm_control(dm, state)
    flat = np.concatenate([v.ravel() for v in dm.task.get_observation(dm.physics).values()])
    assert list(state.obs) == ["observations"] and close(state.obs["observations"], flat) <= RTOL


def test_refusals():
    domain, task = sorted(EVERY_SUITE)[0]
    plugin = next(d for d in suite.DOMAINS if dynmodels.plant_class(d).uses_plugins)
    with pytest.raises(MjxError, match=plugin):
        functional.make(plugin, suite.TASKS_BY_DOMAIN[plugin][0])
    with pytest.raises(UnknownPlantError, match="closest|domains"):
        functional.make("pendulm", "swingup")
    with pytest.raises(UnknownPlantError, match="tasks"):
        functional.make(domain, "no_such_task")
    for key, value in (("random", 0), ("randomize", 0.1), ("obs_noise", 0.01), ("action_noise", 0.1)):
        with pytest.raises(InputError, match=key):
            functional.make(domain, task, **{key: value})
    with pytest.raises(InputError, match="unknown task_kwargs key"):
        functional.make(domain, task, wind=1.0)
    with pytest.raises(InputError, match="legacy_step"):
        functional.make(domain, task, environment_kwargs={"legacy_step": False})
    # a task's own option is refused where it is not its default (the cart-pole's push draws in a step)
    own = [(d, t, name, p.default) for d, t in TASKS
           for name, p in inspect.signature(suite.DOMAINS[d].SUITE[t]).parameters.items()
           if name not in functional.TASK_KWARGS + ("random", "environment_kwargs")]
    for d, t, name, default in own:
        with pytest.raises(InputError, match=name):
            functional.make(d, t, **{name: default + 1.0})

    env = env_of(domain, task)
    with jax.enable_x64(True):
        for bad in (3, jnp.zeros(3), jax.random.split(jax.random.key(0), 2)):
            with pytest.raises(InputError, match="key"):
                env.reset(bad)
        state = env.reset(jax.random.key(0))
        for action in (jnp.zeros(env.action_size + 1), jnp.zeros((1, env.action_size)), "left"):
            with pytest.raises(InputError, match="action"):
                env.step(state, action)
        with pytest.raises(InputError, match="State"):
            env.step(tuple(state), jnp.zeros(env.action_size))
    with jax.enable_x64(False), pytest.raises(DynmodelsError, match="float64"):
        env.reset(jax.random.key(0))


def test_defaults_of_refused_options_are_taken():
    domain, task = sorted(EVERY_SUITE)[0]
    env = functional.make(domain, task, randomize=None, obs_noise=0.0, action_noise=0.0)
    assert env.action_size == env_of(domain, task).action_size


def test_without_jax_make_names_the_extra():
    """The module imports without JAX (nothing at its top needs it); make then names the extra."""
    script = ("import sys\n"
              "sys.modules['jax'] = None\n"
              "import dynmodels.functional as f\n"
              "from dynmodels.errors import DynmodelsError\n"
              "try:\n"
              "    f.make('pendulum', 'swingup')\n"
              "except DynmodelsError as err:\n"
              "    print(err)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert 'pip install "dynmodels[jax]"' in done.stdout, done.stdout
