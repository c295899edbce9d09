"""The Gymnasium layer (dynmodels/gym.py): every suite task a registered, checked, seeded Gymnasium env whose
steps are the dm_control environment's, bit for bit."""

import os
import pickle
import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

import dynmodels
from dynmodels import gym as dgym
from dynmodels import suite

TASKS = suite.ALL_TASKS
IDS = [f"{plant}-{task}" for plant, task in TASKS]
# check_env's warning that a Box is unbounded is expected (velocities, positions); one that an observation
# left its space is an error here.
pytestmark = [pytest.mark.filterwarnings("ignore:.*A Box observation space (minimum|maximum) value is"),
              pytest.mark.filterwarnings("error:.*is not within the observation space")]


def _actions(env, n, seed=0, beyond=1.2):
    """``n`` actions uniform in [-beyond, beyond] (beyond [-1, 1] too: the Task clips them)."""
    shape = env.action_space.shape
    return np.random.RandomState(seed).uniform(-beyond, beyond, (n, *shape))


def _same(a, b) -> bool:
    """Bit-identical observations (dicts of arrays) or arrays."""
    if isinstance(a, dict):
        return set(a) == set(b) and all(_same(a[k], b[k]) for k in a)
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_the_registered_ids_are_the_suite_tasks():
    assert dgym.tasks() == suite.ALL_TASKS  # read from the sources, without importing the suite
    for plant, task in TASKS:
        spec = gymnasium.spec(dgym.env_id(plant, task))
        assert spec.entry_point == dgym.ENTRY_POINT and spec.kwargs == {"plant": plant, "task": task}
    assert dgym.env_id("cartpole", "balance") == "dynmodels/cartpole-balance-v0"
    dgym.register()  # again: nothing changes, nothing warns of an override


@pytest.mark.parametrize(("plant", "task"), TASKS, ids=IDS)
def test_check_env_passes_and_the_spaces_are_bounded_boxes(plant, task):
    env = gymnasium.make(dgym.env_id(plant, task), render_mode="rgb_array")
    check_env(env.unwrapped)  # unchanged; its render-mode and close checks make more envs from the spec
    dm = suite.load(plant, task)
    n = dm.action_spec().shape[0]
    assert env.action_space == spaces.Box(-1.0, 1.0, (n,), np.float64)
    space = env.observation_space
    observation = dm.reset().observation
    assert isinstance(space, spaces.Dict) and set(space.spaces) == set(observation)
    bounds = type(dm.task).bounds
    for name, box in space.spaces.items():
        assert isinstance(box, spaces.Box) and box.dtype == np.float64 and box.shape == observation[name].shape
        lo, hi = bounds.get(name, (-np.inf, np.inf))
        assert np.array_equal(box.low, np.broadcast_to(lo, box.shape))
        assert np.array_equal(box.high, np.broadcast_to(hi, box.shape))
    obs, _ = env.reset(seed=1)
    assert space.contains(obs)
    for action in _actions(env, 50, seed=1, beyond=1.0):
        obs, reward, terminated, truncated, _ = env.step(action)
        assert space.contains(obs), f"{plant} {task}: an observation outside {space}: {obs}"
        assert 0.0 <= reward <= 1.0 and not terminated and not truncated
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.shape == (240, 320, 3)
    assert frame.std() > 0  # not a blank image
    assert env.metadata["render_fps"] == pytest.approx(1.0 / dm.control_timestep())
    env.close()


@pytest.mark.parametrize(("plant", "task"), TASKS, ids=IDS)
def test_a_step_is_the_dm_control_step_bit_for_bit(plant, task):
    env = gymnasium.make(dgym.env_id(plant, task), environment_kwargs={"time_limit": 0.5})
    dm = suite.load(plant, task, task_kwargs={"random": 7}, environment_kwargs={"time_limit": 0.5})
    assert env.action_space == spaces.Box(-1.0, 1.0, dm.action_spec().shape, np.float64)  # passed on as it is
    obs, _ = env.reset(seed=7)
    assert _same(obs, dict(dm.reset().observation))
    physics = env.unwrapped.physics
    for i, action in enumerate(_actions(env, 10_000)):
        obs, reward, terminated, truncated, info = env.step(action)
        step = dm.step(action)
        assert _same(obs, dict(step.observation)) and reward == step.reward, f"step {i}"
        # the action as the Task scaled and clipped it into the plant's inputs, and what that did:
        assert _same(physics.data.ctrl, dm.physics.data.ctrl) and _same(physics.data.qpos, dm.physics.data.qpos)
        assert info["timestep.discount"] == step.discount
        # dm_control's time limit ends with discount 1: truncated; a discount of 0 ends it: terminated
        assert (terminated, truncated) == (step.last() and step.discount == 0, step.last() and step.discount > 0)
        if step.last():
            break
    else:
        pytest.fail("the time limit never came")
    assert dm.physics.data.time == pytest.approx(0.5) and truncated


@pytest.mark.parametrize(("plant", "task"), TASKS, ids=IDS)
def test_reset_with_a_seed_replays_the_episode(plant, task):
    def episode(env, seed):
        first, _ = env.reset(seed=seed)
        return [first] + [env.step(a)[0] for a in _actions(env, 20, seed=3)]

    env = gymnasium.make(dgym.env_id(plant, task))
    one = episode(env, 11)
    env.reset()  # another episode, from the stream, between the two
    for a in _actions(env, 5):
        env.step(a)
    assert all(_same(a, b) for a, b in zip(one, episode(env, 11)))
    assert all(_same(a, b) for a, b in zip(one, episode(gymnasium.make(dgym.env_id(plant, task)), 11)))


@pytest.mark.parametrize(("plant", "task"), TASKS, ids=IDS)
def test_make_vec_sync_steps(plant, task):
    envs = gymnasium.make_vec(dgym.env_id(plant, task), num_envs=4, vectorization_mode="sync")
    obs, _ = envs.reset(seed=0)
    assert envs.observation_space.contains(obs)
    envs.action_space.seed(0)
    for _ in range(5):
        obs, reward, terminated, truncated, _ = envs.step(envs.action_space.sample())
        assert envs.observation_space.contains(obs)
        assert reward.shape == terminated.shape == truncated.shape == (4,)
    firsts = [o[0] for o in obs.values()]
    assert not all(np.array_equal(f, o[1]) for f, o in zip(firsts, obs.values()))  # seeds 0..3 differ
    envs.close()


def test_the_module_prefix_form_in_a_fresh_process():
    code = ("import sys, gymnasium\n"
            "assert 'dynmodels' not in sys.modules\n"
            f"for plant, task in {list(TASKS)!r}:\n"
            "    env = gymnasium.make(f'dynmodels:dynmodels/{plant}-{task}-v0', render_mode='rgb_array')\n"
            "    obs, _ = env.reset(seed=0)\n"
            "    assert env.observation_space.contains(obs)\n"
            "    assert env.render().shape == (240, 320, 3)\n"
            "print('ok', type(env.unwrapped).__module__)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")})
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["ok", "dynmodels.gym"]


def test_import_dynmodels_registers_without_loading_dm_control():
    code = ("import sys, dynmodels, gymnasium\n"
            "assert 'dynmodels/cartpole-balance-v0' in gymnasium.registry\n"
            "print(sorted(m for m in ('dm_control', 'shimmy', 'dynmodels.suite') if m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_flat_observation_is_one_box_with_the_bounds_concatenated():
    env = gymnasium.make("dynmodels/cartpole-balance-v0", environment_kwargs={"flat_observation": True})
    check_env(env.unwrapped)
    box = env.observation_space["observations"]
    assert list(env.observation_space.spaces) == ["observations"]
    assert np.array_equal(box.low, [-np.inf, -1, -1, -np.inf, -np.inf])
    assert np.array_equal(box.high, [np.inf, 1, 1, np.inf, np.inf])
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def test_it_pickles_as_its_arguments():
    env = gymnasium.make("dynmodels/pendulum-swingup-v0", task_kwargs={"preset": None}).unwrapped
    copy = pickle.loads(pickle.dumps(env))
    assert type(copy) is type(env) is dgym.DynmodelsEnv
    assert _same(copy.reset(seed=5)[0], env.reset(seed=5)[0])
    action = np.array([0.5])
    assert _same(copy.step(action)[0], env.step(action)[0])


def test_other_render_modes_and_a_refused_one():
    env = gymnasium.make("dynmodels/pendulum-swingup-v0", render_mode="multi_camera")
    env.reset(seed=0)
    ncam = env.unwrapped.physics.model.ncam
    columns = int(np.ceil(np.sqrt(ncam)))  # every camera, in a grid
    assert ncam >= 2 and env.render().shape == (240 * int(np.ceil(ncam / columns)), 320 * columns, 3)
    env = gymnasium.make("dynmodels/pendulum-swingup-v0", render_mode="depth_array",
                         render_kwargs={"height": 48, "width": 64, "camera_id": 1})
    env.reset(seed=0)
    assert env.render().shape == (48, 64)
    with pytest.raises(dynmodels.InputError, match="render_mode must be None or one of rgb_array"):
        dgym.DynmodelsEnv("pendulum", "swingup", render_mode="humann")


def test_bad_bounds_say_which_task_and_observation():
    env = suite.load("pendulum", "swingup")
    env.task.bounds = {"orientaton": (-1, 1)}
    with pytest.raises(dynmodels.DynmodelsError, match="names 'orientaton', not an observation; observations: "
                                                       "orientation, velocity"):
        dgym.observation_space(env)
    env.task.bounds = {"orientation": ([-1, -1, -1], [1, 1, 1])}
    with pytest.raises(dynmodels.DynmodelsError, match=r"bounds\['orientation'\] must be \(low, high\)"):
        dgym.observation_space(env)
    env.task.bounds = {"velocity": (1, -1)}
    with pytest.raises(dynmodels.DynmodelsError, match="low > high"):
        dgym.observation_space(env)


@pytest.mark.parametrize(("plant", "task"), TASKS, ids=IDS)
def test_flatten_gives_one_box_in_sorted_key_order(plant, task):
    env = gymnasium.make(dgym.env_id(plant, task), flatten=True)
    check_env(env.unwrapped)  # unchanged, on the flat observation
    nested = gymnasium.make(dgym.env_id(plant, task))
    keys = sorted(nested.observation_space.spaces)  # the documented order: the Dict's keys, sorted
    boxes = [nested.observation_space[k] for k in keys]
    box = env.observation_space
    assert isinstance(box, spaces.Box) and box.dtype == np.float64 and box.shape == (sum(b.shape[0] for b in boxes),)
    assert np.array_equal(box.low, np.concatenate([b.low for b in boxes]))
    assert np.array_equal(box.high, np.concatenate([b.high for b in boxes]))
    assert env.unwrapped.observation_labels == tuple(f"{k}[{i}]" for k, b in zip(keys, boxes)
                                                     for i in range(b.shape[0]))
    wrapped = gymnasium.wrappers.FlattenObservation(gymnasium.make(dgym.env_id(plant, task)))
    assert wrapped.observation_space == box  # what Gymnasium's own wrapper makes of the Dict
    flat, _ = env.reset(seed=4)
    d, _ = nested.reset(seed=4)
    assert _same(flat, np.concatenate([d[k] for k in keys])) and _same(flat, wrapped.reset(seed=4)[0])
    for action in _actions(env, 20, seed=2):
        flat = env.step(action)[0]
        d = nested.step(action)[0]
        assert box.contains(flat) and _same(flat, np.concatenate([d[k] for k in keys]))
        assert _same(flat, wrapped.step(action)[0])


def test_flatten_pickles_and_is_checked():
    env = gymnasium.make("dynmodels/theta_r-reach-v0", flatten=True).unwrapped
    assert env.observation_labels == ("load[0]", "load[1]", "state[0]", "state[1]", "state[2]", "state[3]",
                                      "target[0]", "target[1]")  # sorted: load, state, target
    copy = pickle.loads(pickle.dumps(env))
    assert copy.flatten and _same(copy.reset(seed=5)[0], env.reset(seed=5)[0])
    with pytest.raises(dynmodels.InputError, match="theta_r reach: flatten must be True or False, got 'yes'"):
        dgym.DynmodelsEnv("theta_r", "reach", flatten="yes")


def test_the_env_class_documents_its_spaces_in_gymnasiums_sections():
    doc = dgym.DynmodelsEnv.__doc__
    headings = [line.strip() for line in doc.splitlines() if line.strip().startswith("## ")]
    assert headings == ["## Action Space", "## Observation Space", "## Rewards", "## Starting State",
                        "## Episode End", "## Arguments"]
    assert "sorted key order" in doc and "flatten=True" in doc and "flatten=True" in dgym.__doc__
