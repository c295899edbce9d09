"""Functional (JAX) environments of the dm_control tasks of the plugin-free MuJoCo plants, in the manner of
gymnax and MuJoCo Playground: ``env = make(domain, task)``, then ``state = env.reset(key)`` and ``state =
env.step(state, action)``, pure functions of their arguments that ``jax.jit`` compiles and ``jax.vmap``
batches (one jit of a vmapped step runs a whole batch of episodes).

The task is the dm_control task itself (``dynmodels.suite``): its observations, rewards, inputs, random
draws and running state are written once for numpy and JAX (``dynmodels.suite.base``), and this module runs
those same methods on an MJX state, so each environment is its dm_control task step for step:

- the physics is the plant's own compiled model on MJX (``dynmodels.mjx.put_model``: MuJoCo of the same
  version, the same step, integrator and options), ``n_sub_steps`` physics steps per action as the
  dm_control environment takes, after which positions are brought up to date (dm_control's
  ``mj_step1``: MJX's ``kinematics``) before the task observes;
- the action is clipped to [-1, 1] and scaled by the task's ``scale`` (``Task.physical``), the inputs the
  agent does not drive are the task's ``exogenous`` ones (the quarter car's road), set at the start of
  each control step as dm_control sets them;
- the episode's draws (the initial state, a target, a road) are the task's own ``start_episode`` and
  ``initial_state``, drawing from ``jax.random`` in place of numpy's RandomState: the same distributions,
  other numbers;
- ``done`` is dm_control's time limit, ``step count >= time_limit / control_timestep``;
- the task's own state between steps (a target, a road, the quarter car's running mean square) is what its
  ``start_episode``, ``initial_state`` and ``after_step`` assign to it: ``State.task``, by attribute name.

A step that ``done`` ends is not reset here: call ``reset`` (MuJoCo Playground's way; wrap it for
auto-reset). The dm_control options the functional environment does not mirror are refused by name
(InputError), never ignored: ``random`` (``reset`` takes a key), ``randomize``, ``obs_noise``,
``action_noise``, the cart-pole's ``push``, dm_control's ``legacy_step=False``; so are tasks with their own
termination.

float64
    The environments compute in float64, as dynmodels' MuJoCo models and tolerances are: ``reset`` and
    ``step`` refuse to be traced where it is not in effect (``jax.enable_x64(True)`` around the calls,
    or ``jax.config.update("jax_enable_x64", True)``). Measured against dm_control on CPU
    (tests/test_functional.py): states, observations and rewards agree to 1e-12 or better, episode ends
    exactly.

Actions are checked for shape when traced; their values cannot be checked inside ``jit`` (a NaN action
gives NaN states, where dm_control's ``step`` raises InputError).

It needs the extra ``pip install "dynmodels[jax]"`` (JAX, mujoco-mjx); without it ``make`` raises
DynmodelsError saying so, and nothing else in dynmodels notices: this module imports JAX only inside its
functions.
"""

from __future__ import annotations

import collections
import copy
import inspect
import math
from typing import Any, NamedTuple

import mujoco
import numpy as np
from dm_control.rl import control
from dm_control.suite import base as dm_base

from . import mjx as dmjx
from . import plants, suite
from .errors import DynmodelsError, InputError
from .namespace import array_namespace
from .suite import base

EXTRA = dmjx.EXTRA
REQUIRES = ("jax", "mujoco.mjx")  # the extra's modules the examples import (tests/test_doc_examples.py)
# The task and environment arguments the functional environment mirrors; every other one is taken only at
# its default (a no-op), and refused otherwise.
TASK_KWARGS = ("time_limit", "preset", "params")
ENVIRONMENT_KWARGS = ("time_limit", "control_timestep", "n_sub_steps", "flat_observation")
# The mjx.Data fields a task may read by name (physics.named.data.<field>[name]) after a step: what MJX's
# kinematics brings up to date, and the state and inputs. field -> (MuJoCo object type, its address and
# size in the field: a function of (model, id) -> (start, size)); body/geom/site rows are whole rows.
_QSIZE = {int(mujoco.mjtJoint.mjJNT_FREE): (7, 6), int(mujoco.mjtJoint.mjJNT_BALL): (4, 3),
          int(mujoco.mjtJoint.mjJNT_SLIDE): (1, 1), int(mujoco.mjtJoint.mjJNT_HINGE): (1, 1)}
_NAMED = {
    "qpos": (mujoco.mjtObj.mjOBJ_JOINT, lambda m, i: (m.jnt_qposadr[i], _QSIZE[int(m.jnt_type[i])][0])),
    "qvel": (mujoco.mjtObj.mjOBJ_JOINT, lambda m, i: (m.jnt_dofadr[i], _QSIZE[int(m.jnt_type[i])][1])),
    "act": (mujoco.mjtObj.mjOBJ_ACTUATOR, lambda m, i: (m.actuator_actadr[i], m.actuator_actnum[i])),
    "ctrl": (mujoco.mjtObj.mjOBJ_ACTUATOR, lambda m, i: (i, 1)),
    "xpos": (mujoco.mjtObj.mjOBJ_BODY, None),
    "xquat": (mujoco.mjtObj.mjOBJ_BODY, None),
    "xipos": (mujoco.mjtObj.mjOBJ_BODY, None),
    "geom_xpos": (mujoco.mjtObj.mjOBJ_GEOM, None),
    "site_xpos": (mujoco.mjtObj.mjOBJ_SITE, None),
}


class State(NamedTuple):
    """An environment's state, a JAX pytree (a NamedTuple: ``jit``, ``vmap`` and ``lax.scan`` take it).

    Attributes
    ----------
    data : mujoco.mjx.Data
        MuJoCo's state after the last control step (positions, velocities, activations, time, the inputs
        held over the step, the kinematics of the new positions).
    obs : collections.OrderedDict or array
        The dm_control task's observation: name -> array, in the task's order (one array
        ``{"observations": ...}`` with ``flat_observation``, as dm_control flattens it).
    reward : array
        The step's reward in [0, 1] (0 at a reset, where dm_control gives None).
    done : array
        bool: the time limit is reached (dm_control's last step of the episode).
    step : array
        int32: the control steps taken since the reset.
    task : dict
        The task's own episode state, by attribute name (``{"target": ...}``; ``{}`` for a task that has
        none).
    """

    data: Any
    obs: Any
    reward: Any
    done: Any
    step: Any
    task: Any


def _modules():
    """(jax, jax.numpy, mujoco.mjx), or DynmodelsError naming the extra."""
    try:
        return dmjx.modules()
    except DynmodelsError as err:
        raise DynmodelsError(f"dynmodels.functional needs JAX and mujoco-mjx, the extra: {EXTRA} "
                             f"({err.__cause__ or err})") from None


def tasks() -> tuple[tuple[str, str], ...]:
    """The (domain, task) pairs that have a functional environment: every task of ``dynmodels.suite``
    whose plant MJX can run (no dynmodels C plugins).

    Returns
    -------
    tuple of (str, str)
        In ``dynmodels.suite.ALL_TASKS``'s order.

    Examples
    --------
    >>> from dynmodels import functional
    >>> ("pendulum", "swingup") in functional.tasks(), ("vehicle", "lane_keeping") in functional.tasks()
    (True, False)
    """
    return tuple((d, t) for d, t in suite.ALL_TASKS if not plants.plant_class(d).uses_plugins)


def _is_default(value, default) -> bool:
    if value is default:
        return True
    try:
        return type(value) is not bool and bool(value == default)
    except (TypeError, ValueError):  # an array, a dict against a number: not the default
        return False


def _check_arguments(domain: str, task: str, label: str, task_kwargs: dict, environment_kwargs) -> dict:
    """Refuse, by name, what the functional environment does not mirror; return the environment kwargs."""
    constructor = suite.DOMAINS[domain].SUITE[task]
    base.check_task_kwargs(constructor, task_kwargs, label)  # unknown keys, listing the valid ones
    if "random" in task_kwargs:
        raise InputError(f"functional {label}: random is not taken: reset(key) draws each episode from its "
                         f"jax.random key")
    defaults = {name: p.default for name, p in inspect.signature(constructor).parameters.items()}
    defaults.update(randomize=None, obs_noise=0.0, action_noise=0.0)  # base.ROBUSTNESS_KWARGS' defaults
    for key, value in task_kwargs.items():
        if key not in TASK_KWARGS and not _is_default(value, defaults.get(key)):
            raise InputError(f"functional {label}: {key}={value!r} is not supported by the functional "
                             f"environment, which takes {', '.join(TASK_KWARGS)} (and the others at their "
                             f"defaults); dynmodels.suite.load's dm_control environment takes it")
    env_kwargs = base.check_environment_kwargs(environment_kwargs, f"functional {label}")
    for key, value in env_kwargs.items():
        if key not in ENVIRONMENT_KWARGS and not (key == "legacy_step" and value):
            raise InputError(f"functional {label}: environment_kwargs[{key!r}] = {value!r} is not supported by "
                             f"the functional environment, which takes {', '.join(ENVIRONMENT_KWARGS)}")
    return env_kwargs


def make(domain: str, task: str, environment_kwargs=None, **task_kwargs) -> Env:
    """The functional environment of ``task`` on ``domain``: a jittable ``reset(key)`` / ``step(state,
    action)`` pair, step for step the dm_control task ``dynmodels.suite.load(domain, task, ...)``.

    Parameters
    ----------
    domain : str
        A plugin-free MuJoCo plant with a dm_control domain (``tasks()`` lists the pairs).
    task : str
        One of its tasks.
    environment_kwargs : dict, optional
        ``time_limit``, ``control_timestep`` or ``n_sub_steps``, ``flat_observation``, as for
        ``dynmodels.suite.load``.
    **task_kwargs
        ``time_limit``, ``preset`` and ``params``, as for ``dynmodels.suite.load``; the task's other
        arguments only at their defaults.

    Returns
    -------
    Env

    Raises
    ------
    UnknownPlantError
        An unknown domain or task (with the closest names).
    MjxError
        A plant MJX cannot run (one that uses the dynmodels C plugins), naming it.
    InputError
        An argument the functional environment does not mirror (``random``, ``randomize``,
        ``obs_noise``, ``action_noise``, ``push``, ``legacy_step=False``), named; any bad argument
        ``dynmodels.suite.load`` refuses.
    ParameterError
        A bad preset or parameter.
    DynmodelsError
        JAX or mujoco-mjx is not installed (the extra ``pip install "dynmodels[jax]"``), or a task with
        its own termination.

    Examples
    --------
    >>> import jax
    >>> from dynmodels import functional
    >>> env = functional.make("pendulum", "swingup")
    >>> with jax.enable_x64(True):
    ...     state = jax.jit(env.reset)(jax.random.key(0))
    >>> list(state.obs), env.action_size, env.episode_length
    (['orientation', 'velocity'], 1, 1000)
    """
    _modules()
    if not isinstance(domain, str) or domain not in suite.DOMAINS or not isinstance(task, str) \
            or task not in suite.DOMAINS[domain].SUITE:
        suite.load(domain, task)  # its UnknownPlantError, with the closest names
    return Env(domain, task, environment_kwargs, task_kwargs)


class _Random:
    """The draws of a task's ``start_episode`` and ``initial_state`` from a jax.random key, under numpy's
    RandomState names and arguments (what the tasks call): the same distributions, each draw on a key split
    from the last."""

    def __init__(self, key, label: str):
        self._key, self._label = key, label

    def _next(self):
        import jax

        self._key, key = jax.random.split(self._key)
        return key

    @staticmethod
    def _shape(size) -> tuple[int, ...]:
        return () if size is None else (int(size),) if np.ndim(size) == 0 else tuple(int(s) for s in size)

    def uniform(self, low=0.0, high=1.0, size=None):
        import jax

        return jax.random.uniform(self._next(), self._shape(size), minval=low, maxval=high)

    def normal(self, loc=0.0, scale=1.0, size=None):
        import jax

        return loc + scale * jax.random.normal(self._next(), self._shape(size))

    def choice(self, a):
        """One of the values ``a`` (a 1-d sequence), each with the same probability."""
        import jax
        import jax.numpy as jnp

        values = jnp.asarray(a)
        return values[jax.random.randint(self._next(), (), 0, values.shape[0])]

    def __getattr__(self, name):
        raise DynmodelsError(f"functional {self._label}: the task draws with numpy's RandomState.{name}, which "
                             f"dynmodels.functional does not mirror in jax.random (it has uniform, normal and "
                             f"choice)")


class _NoRandom:
    """A step's ``random``: the functional environment's steps draw nothing (the options that draw in a
    step, noise and pushes, are refused)."""

    def __init__(self, label: str):
        self._label = label

    def __getattr__(self, name):
        raise DynmodelsError(f"functional {self._label}: the task draws ({name}) during a step; "
                             f"dynmodels.functional's step takes no key")


class _Named:
    """``physics.named.data``: fields of the mjx.Data by the names of MuJoCo objects, as dm_control's named
    indexing gives them (a joint's qpos entries, a body's xpos row)."""

    def __init__(self, physics):
        self._physics = physics

    @property
    def data(self):
        return self

    def __getattr__(self, field):
        if field not in _NAMED:
            raise DynmodelsError(f"functional {self._physics.label}: physics.named.data.{field} is not "
                                 f"mirrored (it has {', '.join(_NAMED)})")
        return _Field(self._physics, field)


class _Field:
    def __init__(self, physics, field: str):
        self._physics, self._field = physics, field

    def __getitem__(self, name):
        physics, field = self._physics, self._field
        values = getattr(physics.data, field)
        if not isinstance(name, str):
            return values[name]
        objtype, span = _NAMED[field]
        m = physics.plant.model
        i = mujoco.mj_name2id(m, objtype, name)
        if i < 0:
            raise DynmodelsError(f"functional {physics.label}: no {objtype.name[6:].lower()} named {name!r} for "
                                 f"physics.named.data.{field}")
        if span is None:
            return values[i]
        start, size = (int(v) for v in span(m, i))
        return values[start:start + size]


class _Physics:
    """A dm_control Physics' face over an mjx.Data, for the task's methods: ``data`` (the mjx.Data:
    ``qpos``, ``qvel``, ``act``, ``ctrl``, ``time``), ``named.data``, ``plant``, ``book_state``,
    ``set_book_state``, ``set_control``, ``timestep``; the domain's own accessors (``angle``, ...) are
    copied onto a subclass of this from the domain's Physics (``Env``)."""

    def __init__(self, env: Env, data):
        self.env, self.data = env, data
        self.plant, self.label = env.plant, env.label
        self.named = _Named(self)

    def timestep(self) -> float:
        return float(self.plant.model.opt.timestep)

    def book_state(self):
        jnp = self.env.jnp
        d = self.data
        return jnp.asarray(self.env.from_mujoco) @ jnp.concatenate([d.qpos, d.qvel, d.act])

    def set_book_state(self, x) -> None:
        """A fresh MuJoCo state (time 0, inputs 0: dm_control's reset) at the book state ``x``, its
        kinematics computed (dm_control's forward after a reset)."""
        jnp, m = self.env.jnp, self.plant.model
        z = jnp.asarray(self.env.to_mujoco) @ jnp.asarray(x, dtype=jnp.float64)
        qpos, qvel, act = z[:m.nq], z[m.nq:m.nq + m.nv], z[m.nq + m.nv:]
        self.data = self.env.kinematics(self.env.data0.replace(qpos=qpos, qvel=qvel, act=act))

    def set_control(self, u) -> None:
        self.data = self.data.replace(ctrl=self.env.jnp.asarray(u, dtype=self.env.jnp.float64))


class Env:
    """A functional environment (``make``): ``reset(key) -> State`` and ``step(state, action) -> State``,
    pure and jittable, with the dm_control task's specs.

    Attributes
    ----------
    domain, task, label : str
        ``"cartpole"``, ``"swingup"``, ``"cartpole swingup"``.
    plant : dynmodels.MujocoPlant
        The plant, with its preset and parameters.
    observation_spec : collections.OrderedDict
        The dm_control environment's own: name -> ``dm_env.specs.Array``.
    observation_size : collections.OrderedDict
        Name -> shape (MuJoCo Playground's form).
    action_spec : dm_env.specs.BoundedArray
        (action_size,) in [-1, 1], named by the driven inputs.
    action_size : int
        The number of driven inputs.
    n_sub_steps : int
        Physics steps per action.
    control_timestep : float
        Seconds per action.
    episode_length : int or None
        The control steps of an episode (None: no time limit).
    """

    def __init__(self, domain: str, task: str, environment_kwargs, task_kwargs: dict):
        self.domain, self.task = domain, task
        self.label = f"{domain} {task}"
        env_kwargs = _check_arguments(domain, task, self.label, dict(task_kwargs), environment_kwargs)
        self._task_kwargs, self._environment_kwargs = dict(task_kwargs), env_kwargs
        reference = self.dm_control_env()
        self.plant = reference.physics.plant
        if self.plant.model.nplugin:
            raise dmjx.MjxError(f"functional {self.label}: {domain} uses the dynmodels C plugins, which MJX does "
                                f"not run (it would drop their forces); its dm_control environment is "
                                f"dynmodels.suite.load({domain!r}, {task!r})")
        jax, _, _ = _modules()
        with jax.ensure_compile_time_eval():  # concrete arrays, made once, outside any trace
            # MjxError: a plugin plant, a feature MJX lacks; the data kept with the model by dynmodels.mjx
            self._model, self._data0 = dmjx.prepared(self.plant)
        self._template = copy.copy(reference.task)  # the task whose copies each reset and step run
        if type(self._template).get_termination is not dm_base.Task.get_termination:
            raise DynmodelsError(f"functional {self.label}: the task has its own termination "
                                 f"(get_termination), which dynmodels.functional does not mirror")
        methods = {}
        for cls in reversed(type(reference.physics).__mro__[:type(reference.physics).__mro__.index(base.Physics)]):
            methods.update({k: v for k, v in vars(cls).items() if inspect.isfunction(v) and not k.startswith("__")})
        self._physics_class = type(f"Functional{type(reference.physics).__name__}", (_Physics,), methods)
        self.to_mujoco, self.from_mujoco = dmjx.state_maps(self.plant)
        dt = reference.physics.timestep()
        self.control_timestep = reference.control_timestep()
        self.n_sub_steps = int(round(self.control_timestep / dt))
        time_limit = env_kwargs.get("time_limit", task_kwargs.get(
            "time_limit", inspect.signature(suite.DOMAINS[domain].SUITE[task]).parameters["time_limit"].default))
        # dm_control's own step limit, the same float: an episode ends at the first count >= it
        self._step_limit = math.inf if time_limit == math.inf else time_limit / (dt * self.n_sub_steps)
        self.episode_length = None if self._step_limit == math.inf else math.ceil(self._step_limit)
        self.flat_observation = bool(env_kwargs.get("flat_observation", False))
        self.observation_spec = reference.observation_spec()
        self.observation_size = collections.OrderedDict((k, s.shape) for k, s in self.observation_spec.items())
        self.action_spec = reference.action_spec()
        self.action_size = int(self.action_spec.shape[0])

    def __repr__(self) -> str:
        return f"functional.Env({self.label!r}, n_sub_steps={self.n_sub_steps}, episode_length={self.episode_length})"

    def dm_control_env(self, random=None):
        """A new dm_control environment of the same task, arguments and plant (``dynmodels.suite.load``).

        Parameters
        ----------
        random : None, int, numpy RandomState or Generator
            Its ``random`` task argument.

        Returns
        -------
        dm_control.rl.control.Environment
        """
        return suite.load(self.domain, self.task, task_kwargs={**self._task_kwargs, "random": random},
                          environment_kwargs=self._environment_kwargs or None)

    # --- what the traced functions use -------------------------------------------------------------------

    @property
    def jnp(self):
        return _modules()[1]

    def _require_float64(self) -> None:
        jax, jnp, _ = _modules()
        if jnp.asarray(0.0).dtype != jnp.float64:
            raise DynmodelsError(f"functional {self.label}: the environment computes in float64; call it inside "
                                 f"`with jax.enable_x64(True):` or set jax.config.update('jax_enable_x64', True)")

    @property
    def model(self):
        """The plant's mujoco.mjx.Model (float64)."""
        return self._model

    @property
    def data0(self):
        """A fresh mjx.Data of the model (dm_control's reset: time 0, inputs 0), made once with the model
        (``dynmodels.mjx.prepared``), outside any trace, so that every reset's trace reuses it."""
        return self._data0

    def kinematics(self, data):
        return _modules()[2].kinematics(self.model, data)

    def _copy_task(self, random, episode=None):
        task = self._template.drawing_from(random)
        for name, value in (episode or {}).items():
            setattr(task, name, value)
        return task

    def _assigned(self, task) -> list[str]:
        """The attributes of ``task`` (a copy of the template) that its methods assigned anew."""
        template = vars(self._template)
        return sorted(k for k, v in vars(task).items()
                      if k != "_random" and (k not in template or v is not template[k]))

    def _as_float(self, tree):
        jax, jnp, _ = _modules()

        def leaf(v):  # float64 and not weakly typed, so that a scan's carry keeps one type
            a = jnp.asarray(v)
            return a.astype(jnp.float64) if jnp.issubdtype(a.dtype, jnp.floating) else a
        return jax.tree.map(leaf, tree)

    def _observe(self, task, physics):
        obs = self._as_float(task.get_observation(physics))
        if self.flat_observation:  # dm_control's flatten_observation: the entries in order, one vector
            jnp = self.jnp
            return collections.OrderedDict(
                [(control.FLAT_OBSERVATION_KEY, jnp.concatenate([jnp.ravel(v) for v in obs.values()]))])
        return obs

    def _check_key(self, key):
        jax, jnp, _ = _modules()
        try:
            key = jnp.asarray(key)
        except TypeError:
            raise InputError(f"functional {self.label}: reset takes a jax.random key (jax.random.key(0)), got "
                             f"{key!r}") from None
        typed = jax.dtypes.issubdtype(key.dtype, jax.dtypes.prng_key)
        if not ((typed and key.shape == ()) or (not typed and key.dtype == jnp.uint32 and key.shape == (2,))):
            raise InputError(f"functional {self.label}: reset takes one jax.random key (jax.random.key(0) or "
                             f"jax.random.PRNGKey(0); vmap reset over a batch of them), got an array of "
                             f"{key.dtype} and shape {key.shape}")
        return key

    # --- the environment -----------------------------------------------------------------------------------

    def reset(self, key) -> State:
        """A new episode: the task's draws from ``key`` (its ``start_episode`` and ``initial_state``), the
        physics at rest in time at the initial state, the first observation.

        Parameters
        ----------
        key : jax.Array
            One jax.random key (``jax.random.key(seed)`` or ``jax.random.PRNGKey(seed)``).

        Returns
        -------
        State
            reward 0, done False, step 0.

        Raises
        ------
        InputError
            Not one key.
        DynmodelsError
            float64 is not in effect.
        """
        self._require_float64()
        jax, jnp, _ = _modules()
        key = self._check_key(key)
        task = self._copy_task(_Random(key, self.label))
        physics = self._physics_class(self, self.data0)
        task.initialize_episode(physics)  # base.Task's: start_episode, set_book_state(initial_state), after_step
        episode = self._as_float({k: getattr(task, k) for k in self._assigned(task)})
        episode = {k: v for k, v in episode.items() if jax.tree.leaves(v)}  # an empty list (no pushes) is no state
        return State(physics.data, self._observe(task, physics), jnp.zeros((), jnp.float64), jnp.zeros((), bool),
                     jnp.zeros((), jnp.int32), episode)

    def step(self, state: State, action) -> State:
        """One control step: the action clipped to [-1, 1] and scaled, the exogenous inputs, ``n_sub_steps``
        physics steps, the task's ``after_step``, reward and observation, and the time limit.

        Parameters
        ----------
        state : State
            From ``reset`` or ``step``.
        action : array_like
            (action_size,), normalised to [-1, 1] (entries beyond are clipped).

        Returns
        -------
        State

        Raises
        ------
        InputError
            An action of another shape, or a ``state`` that is not a ``State``.
        DynmodelsError
            float64 is not in effect.
        """
        self._require_float64()
        jax, jnp, mjx = _modules()
        if not isinstance(state, State):
            raise InputError(f"functional {self.label}: step takes the State that reset or step returned, got "
                             f"{type(state).__name__}")
        try:
            a = jnp.asarray(action, dtype=jnp.float64)
        except (TypeError, ValueError):
            raise InputError(f"functional {self.label}: action must be an array of shape ({self.action_size},), "
                             f"got {action!r}") from None
        if a.shape != (self.action_size,):
            raise InputError(f"functional {self.label}: action must have shape ({self.action_size},) for the "
                             f"action spec {self.action_spec.name!r}, got shape {a.shape}")
        task = self._copy_task(_NoRandom(self.label), state.task)
        physics = self._physics_class(self, state.data)
        task.before_step(a, physics)  # the scaled action and the exogenous inputs: physics.data.ctrl
        mx = self.model
        data = jax.lax.fori_loop(0, self.n_sub_steps, lambda i, d: mjx.step(mx, d), physics.data)
        physics.data = self.kinematics(data)  # dm_control's mj_step1 after the steps
        task.after_step(physics)
        reward = jnp.asarray(task.get_reward(physics), dtype=jnp.float64)
        obs = self._observe(task, physics)
        lost = sorted(set(self._assigned(task)) - set(state.task))
        if lost:
            raise DynmodelsError(f"functional {self.label}: the task's step assigns {', '.join(lost)}, which its "
                                 f"reset does not: dynmodels.functional keeps a task's state from reset")
        episode = self._as_float({k: getattr(task, k) for k in state.task})
        count = state.step + 1
        return State(physics.data, obs, reward, count >= self._step_limit, count, episode)

    def book_state(self, state: State):
        """The plant's book state (``Plant.states``) of a State, through the plant's own map.

        Parameters
        ----------
        state : State

        Returns
        -------
        array
            (n,), or (B, n) for a batch of states: numpy for a State of numpy arrays (one brought back
            from JAX with ``jax.tree.map(numpy.asarray, state)``), else a JAX array.
        """
        d = state.data
        xp = array_namespace(d.qpos, d.qvel, d.act)
        return xp.concatenate([d.qpos, d.qvel, d.act], axis=-1) @ self.from_mujoco.T
