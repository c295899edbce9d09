"""Tasks that test robustness: ``task_kwargs`` ``randomize`` (the plant's own parameters drawn every episode
through its MjSpec), ``obs_noise`` and ``action_noise`` on every task, seeded and deterministic, refused by
name when wrong, and every drawn plant still the book's plant (its derivatives checked against f)."""

import numpy as np
import pytest

import dynmodels
from dynmodels import check, suite
from dynmodels.suite import base

TASKS = suite.ALL_TASKS
IDS = [f"{d}-{t}" for d, t in TASKS]
ROBUST = {"randomize": 0.2, "obs_noise": 0.01, "action_noise": 0.05}


def _episode(env, steps=20, action=0.3):
    obs = [env.reset().observation]
    for _ in range(steps):
        obs.append(env.step(np.full(env.action_spec().shape, action)).observation)
    return obs


def test_the_issues_call_works_and_a_seed_repeats_the_masses_and_observations():
    kwargs = {"randomize": {"M": 0.2}, "random": 1}
    a, b = (suite.load("pendulum", "swingup", task_kwargs=dict(kwargs)) for _ in range(2))
    obs_a, obs_b = _episode(a), _episode(b)
    assert np.array_equal(a.physics.model.body_mass, b.physics.model.body_mass)
    assert all(np.array_equal(x[k], y[k]) for x, y in zip(obs_a, obs_b) for k in x)
    M = a.task.drawn["M"]
    assert a.physics.plant.params["M"] == M and a.physics.model.body_mass[1] == M and abs(M / 3.0 - 1) <= 0.2
    other = suite.load("pendulum", "swingup", task_kwargs={"randomize": {"M": 0.2}, "random": 2})
    other.reset()
    assert other.task.drawn["M"] != M and not np.array_equal(other.physics.model.body_mass, a.physics.model.body_mass)


def test_every_episode_draws_again_from_the_nominal_plant():
    env = suite.load("cartpole", "balance", task_kwargs={"randomize": 0.2, "random": 0})
    draws = []
    for _ in range(50):
        env.reset()
        draws.append([env.task.drawn[k] for k in ("m", "M", "l")])
    draws = np.array(draws)
    nominal = np.array([0.1, 1.0, 0.5])
    assert set(env.task.drawn) == {"m", "M", "l"}  # masses and the length; not g or the friction
    assert np.all(np.abs(draws / nominal - 1) <= 0.2)
    assert np.all(draws.max(0) / nominal - 1 > 0.15) and np.all(draws.min(0) / nominal - 1 < -0.15)  # uniform
    assert len({tuple(d) for d in draws}) == 50


@pytest.mark.parametrize("domain, task", TASKS, ids=IDS)
def test_a_drawn_plant_is_still_the_books_plant(domain, task):
    """Every mass, length, stiffness and damping +-20 %: the physics is the drawn plant's compiled model
    and MuJoCo's derivatives match the book's f on it (the cross-check's derivative check, 1e-9)."""
    env = suite.load(domain, task, task_kwargs={"randomize": 0.2, "random": 7})
    env.reset()
    plant = env.physics.plant
    assert env.task.drawn and all(plant.params[k] == v for k, v in env.task.drawn.items())
    assert set(env.task.drawn) == set(base.randomized_parameters(type(plant)))
    assert np.array_equal(env.physics.model.body_mass, plant.model.body_mass)
    assert np.array_equal(env.physics.model.geom_size, plant.model.geom_size)
    result = check.derivatives(plant, n=32)
    assert result.passed, f"{domain} {task}: {result}"
    env.step(np.zeros(env.action_spec().shape))  # and it steps


@pytest.mark.parametrize("domain, task", TASKS, ids=IDS)
def test_noise_and_draws_are_deterministic_per_seed(domain, task):
    a, b, c = (suite.load(domain, task, task_kwargs={**ROBUST, "random": s}) for s in (3, 3, 4))
    ea, eb, ec = _episode(a, 10), _episode(b, 10), _episode(c, 10)
    assert a.task.drawn == b.task.drawn != c.task.drawn
    assert all(np.array_equal(x[k], y[k]) for x, y in zip(ea, eb) for k in x)
    assert not all(np.array_equal(x[k], y[k]) for x, y in zip(ea, ec) for k in x)


def test_observation_noise_has_the_asked_spread_and_specs_draw_none():
    sigma = 0.05
    env = suite.load("mass_spring_damper", "hold", task_kwargs={"obs_noise": sigma, "random": 0})
    spec_before = env.observation_spec()
    assert env.task.get_observation(env.physics)["state"].tolist() == env.task.observe(env.physics)["state"].tolist()
    env.reset()
    errors = []
    for _ in range(400):
        ts = env.step([0.2])
        clean = env.task.observe(env.physics)
        errors.append(np.concatenate([ts.observation[k] - clean[k] for k in clean]))
    errors = np.array(errors)
    # 400 x 3 draws: the sample standard deviation is within 10 % of sigma (its own spread is ~2 %)
    assert abs(errors.std() / sigma - 1) < 0.1 and abs(errors.mean()) < 0.01
    assert env.observation_spec() == spec_before
    assert "target" not in env.task.bounds  # a noisy target leaves the range it is drawn from


def test_observation_noise_by_name_touches_only_that_observation():
    env = suite.load("vehicle", "lane_change", task_kwargs={"obs_noise": {"lane_error": 0.1}, "random": 0})
    ts = env.reset()
    clean = env.task.observe(env.physics)
    assert np.array_equal(ts.observation["state"], clean["state"])
    assert not np.array_equal(ts.observation["lane_error"], clean["lane_error"])


def test_action_noise_is_in_the_actions_units_before_the_clip():
    sigma = 0.1
    env = suite.load("mass_spring_damper", "hold", task_kwargs={"action_noise": sigma, "random": 0})
    env.reset()
    scale = env.task.scale[0]
    applied = []
    for _ in range(400):
        env.step([0.5])
        applied.append(env.physics.data.ctrl[0] / scale)
    applied = np.array(applied)
    assert abs(applied.std() / sigma - 1) < 0.1 and abs(applied.mean() - 0.5) < 0.02
    env.reset()
    for _ in range(50):
        env.step([1.0])
        assert env.physics.data.ctrl[0] <= scale  # clipped after the noise


@pytest.mark.parametrize("domain, kwargs, error, message", [
    ("pendulum", {"randomize": {"Mx": 0.2}}, dynmodels.ParameterError,
     r"pendulum swingup: randomize names an unknown parameter 'Mx' \(did you mean 'M'\?\); valid: M, l, g"),
    ("pendulum", {"randomize": {"M": 1.5}}, dynmodels.ParameterError,
     r"randomize\['M'\] = 1.5 draws M from 3.0 x \(1 \+- 1.5\), reaching -1.5 \[kg\], outside its range"),
    ("pendulum", {"randomize": {"M": -0.1}}, dynmodels.ParameterError, r"randomize\['M'\] must be a relative "
     r"half-width >= 0"),
    ("pendulum", {"randomize": {"M": float("nan")}}, dynmodels.ParameterError, r"half-width >= 0"),
    ("pendulum", {"randomize": "all"}, dynmodels.ParameterError, r"randomize must be None, a relative half-width"),
    ("stepper", {"randomize": {"R_t": 0.1}}, dynmodels.ParameterError, r"R_t .* is a whole number"),
    ("cartpole", {"randomize": {"mu_c": 0.2}, "preset": "frictionless"}, dynmodels.ParameterError,
     r"mu_c is 0 here, and a relative width draws nothing"),
    ("pendulum", {"obs_noise": -1.0}, dynmodels.InputError, r"obs_noise must be a finite standard deviation >= 0"),
    ("pendulum", {"obs_noise": {"velocity": float("inf")}}, dynmodels.InputError, r"obs_noise\['velocity'\] must"),
    ("pendulum", {"action_noise": "0.1"}, dynmodels.InputError, r"action_noise must be a finite standard"),
])
def test_bad_robustness_arguments_are_refused_by_name_before_a_plant_is_compiled(domain, kwargs, error, message,
                                                                                  no_plant_is_loaded):
    task = suite.TASKS_BY_DOMAIN[domain][0]
    with pytest.raises(error, match=message):
        suite.load(domain, task, task_kwargs=kwargs)


def test_an_unknown_observation_is_refused_by_name():
    with pytest.raises(dynmodels.InputError, match=r"obs_noise names 'velocty', not an observation \(did you mean "
                                                   r"'velocity'\?\)"):
        suite.load("pendulum", "swingup", task_kwargs={"obs_noise": {"velocty": 0.1}})


def test_without_robustness_nothing_changes_bit_for_bit():
    """No randomize, no noise: the same episode as before this layer (the draws are only made when asked)."""
    plain = _episode(suite.load("quarter_car", "ride_comfort", task_kwargs={"random": 5}))
    zero = _episode(suite.load("quarter_car", "ride_comfort", task_kwargs={"random": 5, "randomize": {},
                                                                           "obs_noise": 0.0, "action_noise": 0.0}))
    assert all(np.array_equal(x[k], y[k]) for x, y in zip(plain, zero) for k in x)


def test_gymnasium_reset_seed_repeats_the_draws_and_reports_them():
    import gymnasium

    env = gymnasium.make("dynmodels/cartpole-balance-v0", task_kwargs=ROBUST)
    obs1, info1 = env.reset(seed=11)
    obs2, info2 = env.reset(seed=11)
    obs3, info3 = env.reset(seed=12)
    assert info1["params"] == info2["params"] != info3["params"]
    assert info1["params"] == env.unwrapped.environment.task.drawn or info3["params"] == \
        env.unwrapped.environment.task.drawn
    assert all(np.array_equal(obs1[k], obs2[k]) for k in obs1)
    assert set(info1["params"]) == {"m", "M", "l"}


@pytest.mark.filterwarnings("ignore:.*A Box observation space (minimum|maximum) value is")
@pytest.mark.filterwarnings("error:.*is not within the observation space")
@pytest.mark.parametrize("domain, task", TASKS, ids=IDS)
def test_gymnasiums_check_env_passes_with_randomisation_and_noise(domain, task):
    """Gymnasium's own checker, unchanged, on the robust task (a noisy cosine may leave [-1, 1]: its bound
    goes, and an observation outside its space is an error here), rendering a drawn plant included."""
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    from dynmodels import gym as dgym

    for flatten in (False, True):
        env = gymnasium.make(dgym.env_id(domain, task), task_kwargs=ROBUST, render_mode="rgb_array", flatten=flatten)
        check_env(env.unwrapped)
        env.reset(seed=0)
        for _ in range(5):
            observation = env.step(env.action_space.sample())[0]
            assert env.observation_space.contains(observation)
        assert env.render().shape == (240, 320, 3)


def test_the_cart_pole_takes_a_seeded_push_on_the_cart():
    """``push``: a disturbance force on the cart (N), added to the agent's u, a new level every 0.5 s."""
    a, b = (suite.load("cartpole", "balance", task_kwargs={"push": 5.0, "random": 0}) for _ in range(2))
    plain = suite.load("cartpole", "balance", task_kwargs={"random": 0})
    ea, eb, ep = _episode(a, 120, 0.0), _episode(b, 120, 0.0), _episode(plain, 120, 0.0)
    assert all(np.array_equal(x[k], y[k]) for x, y in zip(ea, eb) for k in x)
    assert not np.array_equal(ea[-1]["position"], ep[-1]["position"])
    assert len(a.task.pushes) == 3 and a.physics.data.ctrl[0] == a.task.pushes[2]  # the action is 0 from t = 1 s
    task = suite.load("cartpole", "balance", task_kwargs={"push": 5.0, "random": 1}).task
    levels = np.array([task.disturbance(0.5 * k) for k in range(2000)])
    assert abs(levels.std() / 5.0 - 1) < 0.1  # 2000 Gaussian levels of standard deviation push (+-3 % 1 sigma)


def test_a_bad_push_is_refused_before_the_plant_compiles(no_plant_is_loaded):
    with pytest.raises(dynmodels.InputError, match=r"cartpole swingup: push must be a finite standard deviation"):
        suite.load("cartpole", "swingup", task_kwargs={"push": float("nan")})
