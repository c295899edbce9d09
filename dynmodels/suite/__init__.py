"""dynmodels as dm_control environments, in the manner of ``dm_control.suite``.

    >>> from dynmodels import suite
    >>> env = suite.load("cartpole", "swingup", task_kwargs={"random": 0, "preset": "frictionless"})
    >>> suite.ALL_TASKS[:2]
    (('cartpole', 'balance'), ('cartpole', 'swingup'))

One module a plant (a domain), found by existing (``dynmodels/suite/<plant>.py``): a ``Physics`` subclass
with named accessors, small ``Task`` classes and a tagged ``SUITE`` of task constructors; a module of this
package is a domain when it defines a ``SUITE`` (``base`` and ``control`` are what the domains share). A
MuJoCo plant without a domain is allowed: ``without_domain()`` lists it, with its reason from
``NO_DOMAIN`` where one is given (docs/plants.md and ``dynmodels info`` show it; ``load`` quotes it). The
physics is the Plant's own MjModel: ``task_kwargs`` may carry ``preset`` and ``params`` (as for
``dynmodels.load``), ``random`` (None, an integer seed, a numpy RandomState or Generator) and
``time_limit`` (seconds > 0); ``environment_kwargs`` those of dm_control's ``control.Environment``
(``base.ENVIRONMENT_KWARGS``). Every task also takes ``randomize``, ``obs_noise`` and ``action_noise``
(``load``; ``base.check_robustness``). Bad arguments and actions raise DynmodelsErrors.
"""

from __future__ import annotations

import importlib
import pkgutil

import numpy as np

# No `import dynmodels` for the headless GL backend: importing this package ran dynmodels/__init__.py
# first (as importing any submodule of dynmodels does), and that chose it before mujoco was imported.
from .. import plants
from ..errors import InputError, UnknownPlantError
from ..params import closest
from ..plant import MujocoPlant
from . import base

# Why a MuJoCo plant has no dm_control domain, where there is more to say than NO_TASK_YET: (plant, why:
# one line). A new MuJoCo plant needs no entry: without a domain module it is listed with NO_TASK_YET.
NO_DOMAIN: tuple[tuple[str, str], ...] = ()
NO_TASK_YET = "no domain module dynmodels/suite/<plant>.py yet"

# Every module that defines a SUITE is a domain (base and control, the shared ones, define none).
DOMAINS = {name: module for name, module in
           ((info.name, importlib.import_module(f"{__name__}.{info.name}")) for info in pkgutil.iter_modules(__path__))
           if hasattr(module, "SUITE")}


def without_domain() -> dict[str, str]:
    """The registered MuJoCo plants that have no dm_control domain, each with why.

    Returns
    -------
    dict of str to str
        Plant name -> its reason: its entry in ``NO_DOMAIN``, else ``NO_TASK_YET``; in registry order.

    Examples
    --------
    >>> from dynmodels import suite
    >>> "pendulum" in suite.without_domain()  # it has dynmodels/suite/pendulum.py
    False
    """
    reasons = dict(NO_DOMAIN)
    return {name: reasons.get(name, NO_TASK_YET) for name, cls in plants.registry().items()
            if issubclass(cls, MujocoPlant) and name not in DOMAINS}


def _tagged(tag: str | None) -> tuple[tuple[str, str], ...]:
    """(domain, task) pairs with ``tag`` (None: every task), sorted, as dm_control.suite builds them."""
    return tuple(sorted((d, t) for d, module in DOMAINS.items()
                        for t in (module.SUITE if tag is None else module.SUITE.tagged(tag))))


# The module attributes of dm_control.suite, built the same way (dm_control's own suite_test.py runs on
# them: tests/test_suite.py).
ALL_TASKS = _tagged(None)
BENCHMARKING = _tagged("benchmarking")
EASY = _tagged("easy")
HARD = _tagged("hard")
EXTRA = tuple(sorted(set(ALL_TASKS) - set(BENCHMARKING)))
NO_REWARD_VIZ = _tagged("no_reward_visualization")
REWARD_VIZ = tuple(sorted(set(ALL_TASKS) - set(NO_REWARD_VIZ)))
TASKS_BY_DOMAIN = {d: tuple(t for dd, t in ALL_TASKS if dd == d) for d in sorted({d for d, _ in ALL_TASKS})}
TASKS_BY_TAG = {"benchmarking": BENCHMARKING, "easy": EASY, "hard": HARD,
                "no_reward_visualization": NO_REWARD_VIZ}


def load(plant: str, task: str, task_kwargs=None, environment_kwargs=None, visualize_reward: bool = False):
    """A dm_control ``control.Environment`` of ``task`` on ``plant``, with ``dm_control.suite.load``'s
    arguments. The physics is the plant's own compiled MjModel, so a preset and parameters reach it.

    Every argument is checked before the plant is compiled.

    Parameters
    ----------
    plant : str
        A domain: a MuJoCo plant's name (``TASKS_BY_DOMAIN`` lists them).
    task : str
        One of the domain's tasks (``"balance"``, ``"swingup"``, ...).
    task_kwargs : dict, optional
        ``preset`` and ``params`` (as for ``dynmodels.load``), ``random`` (None, an integer seed in
        [0, 2**32 - 1], a numpy RandomState or Generator) and ``time_limit`` (seconds > 0); and on every
        task, for robustness: ``randomize`` (parameter name -> relative half-width, or one width for
        every mass, inertia, length, stiffness and damping: each episode draws the parameters uniformly
        in nominal x (1 +- width) and recompiles the plant's model with them; ``env.task.drawn`` holds
        them), ``obs_noise`` (the standard deviation of Gaussian noise on every observation entry in its
        own units, or a dict by observation name) and ``action_noise`` (on the normalised action, before
        it is clipped to [-1, 1]). All draws come from ``random``: a seed repeats them bit for bit.
    environment_kwargs : dict, optional
        Keyword arguments of dm_control's ``control.Environment`` (``base.ENVIRONMENT_KWARGS``:
        ``control_timestep``, ``n_sub_steps``, ``flat_observation``, ...).
    visualize_reward : bool, default False
        Colour the models' self/effector/target materials by the reward.

    Returns
    -------
    dm_control.rl.control.Environment
        Actions normalised to [-1, 1]; rewards in [0, 1].

    Raises
    ------
    UnknownPlantError
        An unknown plant or task, with the closest names (a scipy plant: it has no domain).
    InputError
        Unknown ``task_kwargs`` or ``environment_kwargs`` keys (listing the valid ones), a
        ``time_limit`` that is not a finite number > 0, a ``random`` of another kind, or a
        ``visualize_reward`` that is not a bool.
    ParameterError
        A bad preset or parameter in ``task_kwargs``, or a ``randomize`` that names an unknown
        parameter or draws one outside its range (named).

    Examples
    --------
    >>> import numpy as np
    >>> from dynmodels import suite
    >>> env = suite.load("cartpole", "swingup", task_kwargs={"random": 0, "preset": "frictionless"})
    >>> time_step = env.reset()
    >>> time_step = env.step(np.zeros(env.action_spec().shape))
    >>> 0.0 <= time_step.reward <= 1.0
    True
    """
    if not isinstance(plant, str) or plant not in DOMAINS:
        hint, missing = "", without_domain()
        if isinstance(plant, str) and plant in missing:
            hint = f" ({plant} has no dm_control domain yet: {missing[plant]})"
        elif isinstance(plant, str) and plant in plants.names():
            hint = f" ({plant} is integrated by scipy, not MuJoCo, and has no dm_control domain)"
        name = plant if isinstance(plant, str) else ""
        raise UnknownPlantError(f"no dm_control domain {plant!r}{hint or closest(name, DOMAINS)}; domains: "
                                f"{', '.join(sorted(DOMAINS))}")
    tasks = DOMAINS[plant].SUITE
    if not isinstance(task, str) or task not in tasks:
        raise UnknownPlantError(f"no task {task!r} for {plant}{closest(task if isinstance(task, str) else '', tasks)}"
                                f"; tasks: {', '.join(sorted(tasks))}")
    constructor = tasks[task]
    kwargs = base.check_task_kwargs(constructor, task_kwargs, f"{plant} {task}")
    if not isinstance(visualize_reward, (bool, np.bool_)):
        raise InputError(f"{plant} {task}: visualize_reward must be True or False, got {visualize_reward!r}")
    env = constructor(**kwargs, environment_kwargs=environment_kwargs)
    env.task.visualize_reward = bool(visualize_reward)
    return env


build_environment = load  # dm_control.suite's other name for it
