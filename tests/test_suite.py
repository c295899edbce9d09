"""The dm_control layer: every MJCF through dm_control, every task a conforming, seeded dm_env."""

import re

import numpy as np
import pytest
from absl.testing import absltest  # noqa: E402
from dm_control import mjcf  # noqa: E402
from dm_env import test_utils  # noqa: E402

import dynmodels
from dynmodels import plugins, suite  # first: it selects headless rendering (EGL) for dm_control
from dynmodels.sim import mjcf_dir

MUJOCO = [n for n in dynmodels.names() if issubclass(dynmodels.plants.plant_class(n), dynmodels.MujocoPlant)]


@pytest.mark.parametrize("name", MUJOCO)
def test_every_mjcf_parses_and_compiles_in_dm_control(name):
    plugins.load()
    root = mjcf.from_path(str(mjcf_dir() / f"{name}.xml"))
    physics = mjcf.Physics.from_mjcf_model(root)
    assert physics.model.nu == len(dynmodels.plants.plant_class(name).inputs)


@pytest.mark.parametrize("name", MUJOCO)
def test_every_mujoco_plant_has_a_domain_or_is_listed_without_one(name):
    """A MuJoCo plant without a domain is allowed: suite.without_domain() lists it with its reason (NO_DOMAIN's,
    else NO_TASK_YET), and `dynmodels info` and docs/plants.md say it."""
    missing = suite.without_domain()
    if name not in suite.DOMAINS:
        assert name in missing and isinstance(missing[name], str) and missing[name].strip()
        assert "\n" not in missing[name], f"the reason {name} has no domain must be one line, got {missing[name]!r}"
        pytest.skip(f"no task yet: {name} has no dm_control domain ({missing[name]}); dynmodels/suite/{name}.py "
                    f"adds one (a Physics, a Task and a SUITE of task constructors; mass_spring_damper.py is the "
                    f"smallest)")
    assert name not in missing
    assert name not in dict(suite.NO_DOMAIN), (f"{name} has a domain (dynmodels/suite/{name}.py): remove it from "
                                               "NO_DOMAIN in dynmodels/suite/__init__.py")
    assert len(suite.DOMAINS[name].SUITE) >= 1, f"dynmodels/suite/{name}.py has no task in its SUITE"


def test_every_domain_and_exemption_is_a_registered_mujoco_plant():
    strays = sorted(set(suite.DOMAINS) - set(MUJOCO))
    assert not strays, (f"dynmodels/suite/ has modules with a SUITE that are no MuJoCo plant's domain: "
                        f"{', '.join(strays)} (a domain module is named after its plant; a shared module defines "
                        f"no SUITE)")
    exempt = [entry[0] for entry in suite.NO_DOMAIN]
    assert all(isinstance(e, tuple) and len(e) == 2 for e in suite.NO_DOMAIN), "NO_DOMAIN holds (plant, reason)"
    assert len(exempt) == len(set(exempt)), f"NO_DOMAIN names a plant twice: {exempt}"
    unknown = sorted(set(exempt) - set(MUJOCO))
    assert not unknown, f"NO_DOMAIN names plants that are not registered MuJoCo plants: {', '.join(unknown)}"
    assert {d for d, _ in suite.ALL_TASKS} == set(suite.DOMAINS) == set(MUJOCO) - set(suite.without_domain())
    assert ("cartpole", "balance") in suite.ALL_TASKS and ("cartpole", "swingup") in suite.ALL_TASKS
    assert suite.TASKS_BY_TAG["benchmarking"] == suite.ALL_TASKS


def test_a_mujoco_plant_without_a_domain_is_listed_and_refused_with_its_reason(monkeypatch):
    monkeypatch.setattr(suite, "DOMAINS", {d: m for d, m in suite.DOMAINS.items() if d != "pendulum"})
    assert suite.without_domain()["pendulum"] == suite.NO_TASK_YET
    with pytest.raises(dynmodels.UnknownPlantError, match=r"^no dm_control domain 'pendulum' \(pendulum has no "
                                                          r"dm_control domain yet: no domain module dynmodels/suite/"):
        suite.load("pendulum", "swingup")


def test_a_plant_in_no_domain_is_refused_with_its_reason(monkeypatch):
    monkeypatch.setattr(suite, "DOMAINS", {d: m for d, m in suite.DOMAINS.items() if d != "pendulum"})
    monkeypatch.setattr(suite, "NO_DOMAIN", (("pendulum", "no task designed yet"),))
    expected = r"^no dm_control domain 'pendulum' \(pendulum has no dm_control domain yet: no task designed yet\); "
    with pytest.raises(dynmodels.UnknownPlantError, match=expected + "domains: cartpole"):
        suite.load("pendulum", "swingup")


def _make_case(domain, task):
    class Case(test_utils.EnvironmentTestMixin, absltest.TestCase):
        def make_object_under_test(self):
            return suite.load(domain, task, task_kwargs={"random": 0})

    Case.__name__ = Case.__qualname__ = f"TestDmEnv_{domain}_{task}"
    return Case


for _domain, _task in suite.ALL_TASKS:
    globals()[f"TestDmEnv_{_domain}_{_task}"] = _make_case(_domain, _task)


def _rollout(domain, task, seed, n=30):
    env = suite.load(domain, task, task_kwargs={"random": seed})
    spec = env.action_spec()
    actions = np.random.default_rng(1).uniform(spec.minimum, spec.maximum, (n, *spec.shape))
    steps = [env.reset()] + [env.step(a) for a in actions]
    return steps


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_seeded_and_deterministic_with_rewards_in_0_1(domain, task):
    a, b = _rollout(domain, task, 3), _rollout(domain, task, 3)
    for sa, sb in zip(a, b):
        for key in sa.observation:
            np.testing.assert_array_equal(sa.observation[key], sb.observation[key])
        assert sa.reward == sb.reward
    rewards = [s.reward for s in a[1:]]
    assert all(0.0 <= r <= 1.0 for r in rewards)
    c = _rollout(domain, task, 4)
    assert any(not np.array_equal(sa.observation[k], sc.observation[k])
               for sa, sc in zip(a, c) for k in sa.observation)  # another seed, another episode


def test_the_physics_is_the_plants_model():
    env = suite.load("pendulum", "swingup", task_kwargs={"params": {"l": 1.0}, "random": 0})
    assert env.physics.model.body_ipos[1][2] == -1.0
    assert env.physics.plant.params["l"] == 1.0
    env = suite.load("cartpole", "balance", task_kwargs={"preset": "frictionless", "random": 0})
    assert env.physics.named.model.dof_frictionloss["slider"] == 0.0
    env = suite.load("cartpole", "balance")
    assert env.physics.named.model.dof_frictionloss["slider"] == 1.0


def test_book_state_accessor_matches_the_plant_map():
    env = suite.load("quarter_car", "ride_comfort", task_kwargs={"random": 0})
    env.reset()
    for _ in range(5):
        env.step([100.0])
    ph = env.physics
    np.testing.assert_array_equal(ph.book_state(), ph.plant.from_mujoco(ph.data.qpos, ph.data.qvel, ph.data.act))


def test_environment_kwargs_reach_the_environment():
    env = suite.load("pendulum", "swingup", environment_kwargs={"flat_observation": True})
    assert list(env.reset().observation) == ["observations"]


def test_unknown_domain_and_task():
    with pytest.raises(dynmodels.UnknownPlantError, match="did you mean 'pendulum'"):
        suite.load("pendulm", "swingup")
    with pytest.raises(dynmodels.UnknownPlantError, match="did you mean 'swingup'"):
        suite.load("pendulum", "swing_up")


# --- refusals: every bad argument is a DynmodelsError naming the field, the task and what is valid ------

def test_unknown_domain_names_the_closest_and_every_domain():
    with pytest.raises(dynmodels.UnknownPlantError, match=r"no dm_control domain 'cartpol' \(did you mean "
                                                           r"'cartpole'\?\); domains: cartpole, governor"):
        suite.load("cartpol", "balance")
    with pytest.raises(dynmodels.UnknownPlantError, match=r"logistic is integrated by scipy.*; domains: "):
        suite.load("logistic", "balance")
    with pytest.raises(dynmodels.UnknownPlantError, match=r"no dm_control domain 3; domains: cartpole"):
        suite.load(3, "balance")
    with pytest.raises(dynmodels.UnknownPlantError, match=r"no task 'balanse' for cartpole \(did you mean "
                                                           r"'balance'.*\); tasks: balance, swingup"):
        suite.load("cartpole", "balanse")
    with pytest.raises(dynmodels.UnknownPlantError, match=r"no task None for cartpole; tasks: balance, swingup"):
        suite.load("cartpole", None)
    assert issubclass(dynmodels.UnknownPlantError, dynmodels.DynmodelsError)


def test_the_no_plant_fixture_catches_a_load(no_plant_is_loaded):
    """The fixture the argument-check tests lean on does catch a task that loads its plant."""
    with pytest.raises(AssertionError, match="a plant was loaded before the arguments were checked"):
        suite.load("cartpole", "balance")


@pytest.mark.parametrize("kwargs, message", [
    ({"seed": 0}, r"pendulum swingup: unknown task_kwargs key 'seed'; valid: time_limit, random, preset, params, "
     r"randomize, obs_noise, action_noise$"),
    ({"randm": 0}, r"unknown task_kwargs key 'randm' \(did you mean 'random'.*\); valid: time_limit, random"),
    ({"environment_kwargs": {}}, r"unknown task_kwargs key 'environment_kwargs' \(give it as environment_kwargs\)"),
    ([("random", 0)], r"task_kwargs must be None or a dict with keys from time_limit, random, preset, params"),
])
def test_unknown_task_kwargs_list_the_valid_ones(kwargs, message, no_plant_is_loaded):
    with pytest.raises(dynmodels.InputError, match=message):
        suite.load("pendulum", "swingup", task_kwargs=kwargs)


RANDOM_EXPECTED = (r"pendulum swingup: random must be None, an integer seed in \[0, 2\*\*32 - 1\], a "
                   r"numpy.random.RandomState or a numpy.random.Generator; got ")


@pytest.mark.parametrize("random, shown", [(1.5, r"1\.5 \(float\)"), (np.float64(2.0), r".*2\.0.*\(float64\)"),
                                           ("3", r"'3' \(str\)"), (True, r"True \(bool\)"),
                                           (np.bool_(False), r".*False.* \(bool\)"), (-1, r"-1 \(int\)"),
                                           (2**32, r"4294967296 \(int\)"), ([1, 2], r"\[1, 2\] \(list\)")])
def test_random_that_is_not_a_seed_or_a_generator_is_refused(random, shown, no_plant_is_loaded):
    with pytest.raises(dynmodels.InputError, match=RANDOM_EXPECTED + shown):
        suite.load("pendulum", "swingup", task_kwargs={"random": random})


def _first_observation(random):
    return suite.load("pendulum", "swingup", task_kwargs={"random": random}).reset().observation["orientation"]


def test_random_takes_what_dm_control_takes_and_a_generator():
    # dm_control's Task: None, an integer seed or a RandomState; here also a numpy Generator
    seeded = _first_observation(7)
    np.testing.assert_array_equal(_first_observation(np.int64(7)), seeded)
    np.testing.assert_array_equal(_first_observation(np.random.RandomState(7)), seeded)
    np.testing.assert_array_equal(_first_observation(np.random.default_rng(7)),
                                  _first_observation(np.random.default_rng(7)))
    _first_observation(None)
    _first_observation(2**32 - 1)


@pytest.mark.parametrize("value, shown", [(0, "0.0"), (-1.0, "-1.0"), (float("-inf"), "-inf"),
                                          (float("nan"), "nan"), ("10", "'10'"), (True, "True"), (None, "None")])
def test_time_limit_must_be_a_number_above_0(value, shown, no_plant_is_loaded):
    expected = r"must be a number of seconds > 0 \(inf: no limit\), got "
    with pytest.raises(dynmodels.InputError, match=rf"cartpole balance: time_limit {expected}{shown}$"):
        suite.load("cartpole", "balance", task_kwargs={"time_limit": value})
    with pytest.raises(dynmodels.InputError,
                       match=rf"cartpole balance: environment_kwargs\['time_limit'\] {expected}{shown}$"):
        suite.load("cartpole", "balance", environment_kwargs={"time_limit": value})


def test_time_limit_inf_is_no_limit():
    env = suite.load("cartpole", "balance", task_kwargs={"time_limit": float("inf"), "random": 0})
    assert env.reset().first() and not env.step([0.0]).last()


def test_time_limit_in_both_places_is_refused(no_plant_is_loaded):
    with pytest.raises(dynmodels.InputError, match=r"time_limit given twice, as a task argument \(5\) and in "
                                                   r"environment_kwargs \(6\.0\); give one"):
        suite.load("cartpole", "balance", task_kwargs={"time_limit": 5}, environment_kwargs={"time_limit": 6})


def test_time_limit_sets_the_episode_length():
    for env in (suite.load("cartpole", "balance", task_kwargs={"time_limit": 0.05, "random": 0}),
                suite.load("cartpole", "balance", environment_kwargs={"time_limit": 0.05})):
        env.reset()
        steps = [env.step([0.0]) for _ in range(5)]
        assert [s.last() for s in steps] == [False] * 4 + [True]


ENV_KEYS = "time_limit, control_timestep, n_sub_steps, flat_observation, legacy_step"


@pytest.mark.parametrize("kwargs, message", [
    ({"flat_obs": True}, rf"unknown environment_kwargs key 'flat_obs' \(did you mean 'flat_observation'\?\); "
                         rf"valid: {ENV_KEYS}$"),
    ({"physics": None}, rf"unknown environment_kwargs key 'physics'; valid: {ENV_KEYS}$"),
    ([1], rf"environment_kwargs must be None or a dict with keys from {ENV_KEYS}; got \[1\]"),
    ({"control_timestep": 0}, r"environment_kwargs\['control_timestep'\] must be a finite number of seconds "
                              r"> 0, got 0.0$"),
    ({"n_sub_steps": 0}, r"environment_kwargs\['n_sub_steps'\] must be a whole number >= 1 .*got 0"),
    ({"n_sub_steps": 2.0}, r"environment_kwargs\['n_sub_steps'\] must be a whole number >= 1 .*got 2\.0"),
    ({"n_sub_steps": 2, "control_timestep": 0.02},
     r"environment_kwargs may give control_timestep or n_sub_steps, not both \(got 0.02 and 2\)"),
    ({"flat_observation": "yes"}, r"environment_kwargs\['flat_observation'\] must be True or False, got 'yes'"),
])
def test_bad_environment_kwargs_are_refused(kwargs, message, no_plant_is_loaded):
    with pytest.raises(dynmodels.InputError, match=r"pendulum swingup: " + message):
        suite.load("pendulum", "swingup", environment_kwargs=kwargs)


def test_control_timestep_must_be_a_whole_number_of_plant_steps():
    with pytest.raises(dynmodels.InputError, match=r"pendulum swingup: control_timestep must be a whole multiple "
                                                   r">= 1 of the plant's step 0.01 s, got 0.013 \(1.3 steps\)"):
        suite.load("pendulum", "swingup", environment_kwargs={"control_timestep": 0.013})
    env = suite.load("cartpole", "balance", environment_kwargs={"n_sub_steps": 5})
    assert env.control_timestep() == pytest.approx(5 * env.physics.timestep())


def test_preset_and_params_of_the_wrong_type_are_refused(no_plant_is_loaded):
    with pytest.raises(dynmodels.ParameterError,
                       match=r"cartpole balance: preset must be None or one of frictionless, got \['x'\]"):
        suite.load("cartpole", "balance", task_kwargs={"preset": ["x"]})
    with pytest.raises(dynmodels.ParameterError, match=r"pendulum swingup: params must be None or a dict of "
                                                       r"parameter names to values \(parameters: M, l, g\)"):
        suite.load("pendulum", "swingup", task_kwargs={"params": [("l", 1.0)]})


def test_a_task_constructor_called_directly_checks_its_arguments_too(no_plant_is_loaded):
    position = suite.DOMAINS["stepper"].SUITE["position"]
    with pytest.raises(dynmodels.InputError, match=r"stepper position: unknown task_kwargs key 'seed'"):
        position(seed=0)
    with pytest.raises(dynmodels.InputError, match=r"stepper position: time_limit must be a number of seconds > 0"):
        position(-1.0)
    with pytest.raises(dynmodels.InputError, match=r"stepper position: random must be None"):
        position(random=0.5)
    with pytest.raises(dynmodels.InputError, match=r"stepper position: too many positional arguments"):
        position(1.0, 0, None, None, None, None)


def _bad_actions(n):
    return [(np.zeros(n + 1), rf"must have shape \({n},\) .*got shape \({n + 1},\)"),
            (np.zeros((1, n)), rf"must have shape \({n},\) .*got shape \(1, {n}\)"),
            (0.0, rf"must have shape \({n},\) .*got shape \(\)"),
            (np.full(n, np.nan), r"must be finite .*= nan"),
            (np.r_[np.zeros(n - 1), np.inf], r"must be finite .*= inf"),
            ("a", rf"must be an array of shape \({n},\)")]


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_a_wrongly_shaped_or_non_finite_action_is_refused_before_the_step(domain, task):
    env = suite.load(domain, task, task_kwargs={"random": 0})
    spec = env.action_spec()
    env.reset()
    env.step(np.zeros(spec.shape))
    time, state = env.physics.data.time, env.physics.book_state()
    shape = re.escape(str(spec.shape))
    for action, message in _bad_actions(spec.shape[0]):
        with pytest.raises(dynmodels.InputError,
                           match=rf"^{domain} {task}: action .*the action spec '{spec.name}' of shape {shape}"):
            env.step(action)
        with pytest.raises(dynmodels.InputError, match=message):
            env.step(action)
    assert env.physics.data.time == time  # nothing was stepped
    np.testing.assert_array_equal(env.physics.book_state(), state)
    env.step(list(np.zeros(spec.shape)))  # a list of the right length is fine
