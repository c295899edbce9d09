"""dynmodels as Gymnasium environments: every task of ``dynmodels.suite`` is ``dynmodels/<plant>-<task>-v0``.

    >>> import gymnasium, dynmodels
    >>> env = gymnasium.make("dynmodels/cartpole-balance-v0", render_mode="rgb_array")
    >>> obs, info = env.reset(seed=0)          # the same episode as task_kwargs={"random": 0}
    >>> env = gymnasium.make("dynmodels:dynmodels/pendulum-swingup-v0")   # in a fresh process: imports dynmodels

The ids are registered when both dynmodels and Gymnasium are imported, in either order, without
``import dynmodels`` importing Gymnasium (it would add ~0.15 s to every import): ``import dynmodels``
registers at once if Gymnasium's registry is loaded, and otherwise puts a one-shot finder on
``sys.meta_path`` that registers right after ``gymnasium.envs.registration`` first runs (``register``
imports only that registry; the task names are read from the source of ``dynmodels/suite/<plant>.py``,
so dm_control loads on the first ``make``, not on import). ``gymnasium.make(id, task_kwargs=..., environment_kwargs=...,
render_kwargs=...)`` passes them on to ``dynmodels.suite.load`` and the renderer.

Built on Farama's shimmy: its ``DmControlCompatibilityV0`` installs beside the pinned mujoco and
dm-control without changing either (it brings gymnasium, cloudpickle and Farama-Notifications; imageio
is for Gymnasium's MuJoCo renderer, which it imports) and passes ``check_env`` on every task as it is.
``DynmodelsEnv`` subclasses it for what it lacks:

* it is built from ``(plant, task, ...)``, so it can be registered, and pickles as those arguments;
* bounded Boxes: shimmy's come from dm_control's inferred specs, all unbounded; here each observation's
  Box takes its bounds from ``Task.bounds`` (cosines and sines in [-1, 1], targets in the range they are
  drawn from), and is -inf..inf elsewhere;
* rendering: camera 0 of the model (its named camera) rather than the free camera; render modes
  ``rgb_array``, ``depth_array`` and ``multi_camera`` (``"human"`` needs a window: ``gymnasium.make``
  then wraps ``rgb_array`` in its HumanRendering); ``render_fps`` is 1 / control_timestep, per instance
  (shimmy writes control_timestep * 1000 into the metadata its class shares).

Spaces: the observation is a ``Dict`` of float64 Boxes, one per dm_control observation (Gymnasium keeps
the Dict's keys sorted); the action is
``Box(-1, 1, (n,), float64)``, dm_control's normalised action unchanged (the Task scales it). Seeding:
``reset(seed=s)`` gives the task a fresh ``numpy.random.RandomState(s)``, as ``task_kwargs={"random": s}``
does, so the episode is the dm_control one bit for bit; ``reset()`` continues the stream. Episode end:
dm_control's time limit (discount 1) is ``truncated=True``; a discount of 0 would be ``terminated``.

A flat observation for RL libraries that take one Box (Stable-Baselines3's MlpPolicy, CleanRL, ...):
``gymnasium.make(id, flatten=True)``. The observation is then one float64 Box, the Dict's entries
concatenated in the Dict's (sorted) key order, each entry's elements in order, with their bounds: exactly
what ``gymnasium.wrappers.FlattenObservation`` (``gymnasium.spaces.flatten``) makes of the Dict, done inside
the environment, so that ``check_env(env.unwrapped)`` and pickling see it too. ``env.unwrapped.
observation_labels`` names each element (``"position[0]"``, ...)::

    >>> env = gymnasium.make("dynmodels/cartpole-balance-v0", flatten=True)
    >>> env.observation_space
    Box([-inf  -1.  -1. -inf -inf], [inf  1.  1. inf inf], (5,), float64)
    >>> env.unwrapped.observation_labels
    ('position[0]', 'position[1]', 'position[2]', 'velocity[0]', 'velocity[1]')

Wrapping the Dict environment yourself, ``gymnasium.wrappers.FlattenObservation(gymnasium.make(id))``,
gives the same vectors. ``environment_kwargs={"flat_observation": True}`` is dm_control's own flattening:
a Dict of one Box, ``"observations"``, in dm_control's (not sorted) order.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["NAMESPACE", "DynmodelsEnv", "env_id", "tasks", "register", "observation_space"]  # noqa: F822 (__getattr__)

REGISTRY = "gymnasium.envs.registration"

NAMESPACE = "dynmodels"
ENTRY_POINT = "dynmodels.gym:DynmodelsEnv"
RENDER_MODES = ("rgb_array", "depth_array", "multi_camera")
_SUITE = Path(__file__).with_name("suite")


def env_id(plant: str, task: str) -> str:
    """The Gymnasium id of a task: ``dynmodels/cartpole-balance-v0``."""
    return f"{NAMESPACE}/{plant}-{task}-v0"


def _is_suite_add(decorator) -> bool:
    import ast

    call = decorator.func if isinstance(decorator, ast.Call) else decorator
    return (isinstance(call, ast.Attribute) and call.attr == "add" and isinstance(call.value, ast.Name)
            and call.value.id == "SUITE")


def tasks() -> tuple[tuple[str, str], ...]:
    """The (plant, task) pairs of dynmodels.suite, sorted, read without importing it (or dm_control): the
    functions under ``@SUITE.add`` in each module of dynmodels/suite/ (a domain is a module with a SUITE,
    as dynmodels.suite.DOMAINS has it; the shared modules add no task). tests/test_gym.py checks it
    against ``suite.ALL_TASKS``."""
    import ast
    import pkgutil

    found = []
    for info in pkgutil.iter_modules([str(_SUITE)]):
        text = "" if info.ispkg else (_SUITE / f"{info.name}.py").read_text(encoding="utf-8")
        if "@SUITE.add" not in text:  # no task: not parsed (base.py is the largest module)
            continue
        tree = ast.parse(text)
        found += [(info.name, node.name) for node in tree.body
                  if isinstance(node, ast.FunctionDef) and any(map(_is_suite_add, node.decorator_list))]
    return tuple(sorted(found))


def register() -> None:
    """Register every task's id with Gymnasium (once: ids already registered are left as they are)."""
    from gymnasium.envs.registration import register as _register
    from gymnasium.envs.registration import registry

    for plant, task in tasks():
        name = env_id(plant, task)
        if name not in registry:
            _register(id=name, entry_point=ENTRY_POINT, kwargs={"plant": plant, "task": task})


def register_when_gymnasium_is_imported() -> None:
    """Register now if Gymnasium's registry is loaded, else right after it loads (see the docstring)."""
    from . import hooks

    hooks.after_import(REGISTRY, _register_module)


def _register_module(module) -> None:
    register()


def observation_space(env):
    """The Dict of Boxes of a dynmodels dm_control environment's observations: float64, bounded where its
    Task's ``bounds`` says (a bound one per entry, or one number for all), -inf..inf elsewhere."""
    import numpy as np
    from dm_control.rl import control
    from gymnasium import spaces

    from .errors import DynmodelsError

    task = env.task
    label = getattr(task, "label", type(task).__name__)
    observation = task.get_observation(env.physics)
    bounds = dict(getattr(task, "bounds", {}))
    unknown = sorted(set(bounds) - set(observation))
    if unknown:
        raise DynmodelsError(f"{label}: Task.bounds names {', '.join(map(repr, unknown))}, not an observation; "
                             f"observations: {', '.join(observation)}")
    low, high = {}, {}
    for name, value in observation.items():
        lo, hi = bounds.get(name, (-np.inf, np.inf))
        try:
            low[name], high[name] = (np.broadcast_to(np.asarray(b, dtype=np.float64), value.shape).copy()
                                     for b in (lo, hi))
        except ValueError:
            raise DynmodelsError(f"{label}: Task.bounds[{name!r}] must be (low, high), each a number or "
                                 f"{value.size} numbers (the observation's shape {value.shape}); got "
                                 f"{bounds[name]!r}") from None
        if not np.all(low[name] <= high[name]):
            raise DynmodelsError(f"{label}: Task.bounds[{name!r}] has low > high: {bounds[name]!r}")
    spec = env.observation_spec()
    if list(spec) == [control.FLAT_OBSERVATION_KEY] and list(observation) != list(spec):  # flat_observation
        low = {control.FLAT_OBSERVATION_KEY: np.concatenate([b.ravel() for b in low.values()])}
        high = {control.FLAT_OBSERVATION_KEY: np.concatenate([b.ravel() for b in high.values()])}
    return spaces.Dict({name: spaces.Box(low[name], high[name], s.shape, np.float64) for name, s in spec.items()})


def _define_env_class():
    import numpy as np
    from gymnasium import spaces
    from gymnasium.utils import EzPickle
    from shimmy.dm_control_compatibility import DmControlCompatibilityV0

    from . import suite
    from .errors import InputError

    class DynmodelsEnv(DmControlCompatibilityV0):
        """A dynmodels task as a Gymnasium environment: ``gymnasium.make("dynmodels/<plant>-<task>-v0")``.

        shimmy's dm_control wrapper, with bounded Boxes: each step is the dm_control environment's step
        (``dynmodels.suite.load(plant, task)``), bit for bit. ``dynmodels.gym.tasks()`` lists the tasks;
        ``dynmodels info PLANT`` describes a plant's.

        ## Action Space

        ``Box(-1, 1, (n,), float64)``, n the inputs the task drives (dm_control's ``action_spec``: 1 for
        most tasks, the cart-pole's cart force say; 2 for the stepper's two phase voltages and theta_r's
        torque and force; the quarter car's road input is the task's, not the agent's): dm_control's
        normalised action, which the Task scales onto the plant's input range and clips (an action beyond
        [-1, 1] acts as the nearest bound).

        ## Observation Space

        A ``Dict`` of float64 Boxes, one per dm_control observation of the task, keys sorted (the
        pendulum's swing-up: ``orientation`` (2,) = (cos theta, sin theta) in [-1, 1], ``velocity`` (1,);
        the others' ``state`` is the book state, beside a ``target``, ``load``, ``speed_error``,
        ``discomfort`` or ``lane_error``). Bounds come from the Task's ``bounds`` (cosines and sines in
        [-1, 1], targets in the range they are drawn from), -inf..inf elsewhere. With ``flatten=True``:
        one ``Box``, those entries concatenated in sorted key order (``observation_labels`` names each
        element), as ``gymnasium.wrappers.FlattenObservation`` makes it.

        ## Rewards

        The task's dm_control reward, in [0, 1] every step (``dm_control.utils.rewards.tolerance``: 1 in
        the task's goal region, e.g. the pendulum within 8 degrees of upright, less or 0 outside it).

        ## Starting State

        Drawn by the task from its ``numpy.random.RandomState``: ``reset(seed=s)`` seeds it as
        ``task_kwargs={"random": s}`` would (the same episode as dm_control's, bit for bit); ``reset()``
        continues the stream.

        ## Episode End

        Truncation at the task's time limit (dm_control's discount 1 at the last step: ``truncated=True``;
        the cart-pole's is 10 s, ``environment_kwargs={"time_limit": T}`` changes it). No dynmodels task
        ends early; a dm_control discount of 0 would be ``terminated=True``.

        ## Arguments

        ``task_kwargs`` as for ``dynmodels.suite.load``, the robustness ones included: ``randomize``
        (``{param: width}`` or one width), ``obs_noise`` and ``action_noise`` (standard deviations). The
        parameters drawn at each reset are ``info["params"]`` (and ``env.unwrapped.environment.task.drawn``);
        ``reset(seed=s)`` draws the same ones.

        Parameters
        ----------
        plant, task : str
            The suite task (the registered id names them).
        task_kwargs, environment_kwargs : dict, optional
            As for ``dynmodels.suite.load`` (``random``, ``preset``, ``params``; ``time_limit``, ...).
        visualize_reward : bool
            As for ``dynmodels.suite.load``.
        render_mode : {None, "rgb_array", "depth_array", "multi_camera"}
            ``multi_camera`` draws every camera of the model in a grid.
        render_kwargs : dict, optional
            As for dm_control's ``Physics.render`` (height 240, width 320 and camera 0 unless given).
        flatten : bool
            One flat Box observation instead of the Dict (see Observation Space).

        Raises
        ------
        InputError
            An unknown render mode, a ``flatten`` that is not a bool, or any bad argument
            ``dynmodels.suite.load`` refuses (naming the field and the task).

        Examples
        --------
        >>> import gymnasium
        >>> env = gymnasium.make("dynmodels/cartpole-balance-v0", flatten=True)
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape
        (5,)
        """

        metadata = {"render_modes": list(RENDER_MODES), "render_fps": None}

        def __init__(self, plant: str, task: str, task_kwargs=None, environment_kwargs=None,
                     visualize_reward: bool = False, render_mode: str | None = None, render_kwargs=None,
                     flatten: bool = False):
            if render_mode is not None and render_mode not in RENDER_MODES:
                raise InputError(f"{plant} {task}: render_mode must be None or one of {', '.join(RENDER_MODES)}, "
                                 f"got {render_mode!r} (gymnasium.make(..., render_mode='human') shows rgb_array "
                                 "frames in a window)")
            if not isinstance(flatten, (bool, np.bool_)):
                raise InputError(f"{plant} {task}: flatten must be True or False, got {flatten!r}")
            env = suite.load(plant, task, task_kwargs, environment_kwargs, visualize_reward)
            kwargs = dict(render_kwargs or {})
            if render_mode != "multi_camera":
                kwargs.setdefault("camera_id", 0)
            self.metadata = dict(type(self).metadata)  # shimmy writes render_fps into it: this instance's copy
            super().__init__(env, render_mode=render_mode, render_kwargs=kwargs)
            self.environment = env  # the dm_control environment (its task's ``drawn`` parameters, physics)
            self.metadata["render_fps"] = 1.0 / env.control_timestep()
            EzPickle.__init__(self, plant, task, task_kwargs, environment_kwargs, visualize_reward, render_mode,
                              render_kwargs, flatten)
            self.dict_observation_space = observation_space(env)  # the action space is shimmy's: Box(-1, 1)
            self.flatten = bool(flatten)
            self.observation_labels = tuple(f"{name}[{i}]" for name, box in self.dict_observation_space.items()
                                            for i in range(int(np.prod(box.shape))))
            self.observation_space = (spaces.flatten_space(self.dict_observation_space) if self.flatten
                                      else self.dict_observation_space)

        def _observe(self, observation):
            """The observation as the space says: the Dict, or it flattened in sorted key order."""
            return spaces.flatten(self.dict_observation_space, observation) if self.flatten else observation

        def reset(self, *, seed=None, options=None):
            observation, info = super().reset(seed=seed, options=options)
            if self.environment.task.robustness.widths:  # this episode's parameters, for the log
                info = {**info, "params": dict(self.environment.task.drawn)}
            return self._observe(observation), info

        def step(self, action):
            observation, reward, terminated, truncated, info = super().step(action)
            return self._observe(observation), reward, terminated, truncated, info

    DynmodelsEnv.__qualname__ = "DynmodelsEnv"  # pickle finds it as dynmodels.gym.DynmodelsEnv
    return DynmodelsEnv


def __getattr__(name):
    # DynmodelsEnv subclasses shimmy's wrapper, which imports dm_control: it is defined on first use (the
    # entry point of every id), so that `import dynmodels` stays light.
    if name == "DynmodelsEnv":
        globals()[name] = cls = _define_env_class()
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
