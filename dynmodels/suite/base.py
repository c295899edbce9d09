"""What every dynmodels dm_control domain shares: a Physics built from the Plant's own MjModel, with the
book state as a named accessor, a Task base with actions normalised to [-1, 1], seeded initial states and rewards in
[0, 1] from dm_control.utils.rewards, and the argument checks of every task constructor (``checked_task``)
and of every action (``Task.checked_action``): a bad argument raises a DynmodelsError that names the field,
the task and what was expected, before a plant is compiled or a step is taken.

A task's observations, rewards, inputs and draws are written once for numpy and JAX: they take their
functions from the namespace of the values they get (``dynmodels.namespace.array_namespace``), their
rewards from ``tolerance`` (dm_control's own for numpy, ``array_tolerance`` for any other namespace), so
that ``dynmodels.functional`` runs the same methods on an MJX state. For numpy every result is the bits it
was."""

from __future__ import annotations

import collections
import contextvars
import copy
import dataclasses
import functools
import inspect
import math
import numbers
from collections.abc import Mapping

import numpy as np
from dm_control import mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import rewards
from dm_env import specs

from .. import plants
from ..errors import DynmodelsError, InputError, ParameterError
from ..namespace import array_namespace, is_number, stack
from ..params import closest, resolve
from ..plant import MujocoPlant

# control.Environment's own keyword arguments (all but physics and task), read from dm_control itself.
ENVIRONMENT_KWARGS = tuple(name for name in inspect.signature(control.Environment.__init__).parameters
                           if name not in ("self", "physics", "task"))
_SEED_MAX = 2**32 - 1  # numpy.random.RandomState's seed range, as dm_control's Task seeds one
# The task being built by a checked_task constructor ("cartpole balance"): the Task built inside takes it
# as its label, so its own messages (a bad action) name the domain and task.
_BUILDING = contextvars.ContextVar("dynmodels_suite_task", default=None)


def _choices(name: str, valid) -> str:
    return f"{closest(name, valid) if isinstance(name, str) else ''}; valid: {', '.join(valid)}"


# dm_control.utils.rewards.tolerance's sigmoids: each s(d) of the distance d out of bounds in margins,
# s(0) = 1 and s(1) = value_at_margin; those that reach 0 at d = 1 / scale may take value_at_margin = 0.
SIGMOIDS = ("gaussian", "hyperbolic", "long_tail", "reciprocal", "cosine", "linear", "quadratic", "tanh_squared")
_REACH_ZERO = ("cosine", "linear", "quadratic")


def _sigmoid(xp, d, value, sigmoid: str):
    """s(d) with s(0) = 1 and s(1) = ``value``: each curve's own form, its scale solved from s(1) = value."""
    if sigmoid == "gaussian":  # exp(-(d s)^2 / 2)
        return xp.exp(-0.5 * (d * math.sqrt(-2.0 * math.log(value))) ** 2)
    if sigmoid == "hyperbolic":  # sech(d s)
        return 1.0 / xp.cosh(d * math.acosh(1.0 / value))
    if sigmoid == "long_tail":  # 1 / ((d s)^2 + 1)
        return 1.0 / ((d * math.sqrt(1.0 / value - 1.0)) ** 2 + 1.0)
    if sigmoid == "reciprocal":  # 1 / (|d| s + 1)
        return 1.0 / (xp.abs(d) * (1.0 / value - 1.0) + 1.0)
    if sigmoid == "tanh_squared":  # 1 - tanh(d s)^2
        return 1.0 - xp.tanh(d * math.atanh(math.sqrt(1.0 - value))) ** 2
    # the curves that reach 0 at |d s| = 1 and stay there
    if sigmoid == "cosine":  # (1 + cos(pi d s)) / 2
        ds = d * (math.acos(2.0 * value - 1.0) / math.pi)
        inside = (1.0 + xp.cos(math.pi * ds)) / 2.0
    elif sigmoid == "linear":  # 1 - d s
        ds = d * (1.0 - value)
        inside = 1.0 - ds
    else:  # quadratic: 1 - (d s)^2
        ds = d * math.sqrt(1.0 - value)
        inside = 1.0 - ds**2
    return xp.where(xp.abs(ds) < 1.0, inside, 0.0)


def _check_tolerance(bounds, margin, sigmoid, value_at_margin) -> tuple[float, float]:
    lower, upper = bounds
    if all(is_number(b) for b in bounds) and lower > upper:
        raise InputError(f"tolerance: bounds must be (lower, upper) with lower <= upper, got {bounds!r}")
    if is_number(margin) and margin < 0:
        raise InputError(f"tolerance: margin must be >= 0, got {margin!r}")
    if sigmoid not in SIGMOIDS:
        raise InputError(f"tolerance: unknown sigmoid {sigmoid!r}{_choices(sigmoid, SIGMOIDS)}")
    reach_zero = sigmoid in _REACH_ZERO
    if not (is_number(value_at_margin) and (0.0 <= value_at_margin if reach_zero else 0.0 < value_at_margin)
            and value_at_margin < 1.0):
        within = "[0, 1)" if reach_zero else "(0, 1)"
        raise InputError(f"tolerance: value_at_margin must be a number in {within} for the {sigmoid} sigmoid, "
                         f"got {value_at_margin!r}")
    return lower, upper


def array_tolerance(xp, x, bounds=(0.0, 0.0), margin=0.0, sigmoid="gaussian", value_at_margin=0.1):
    """dm_control's ``rewards.tolerance`` in the array namespace ``xp`` (``jax.numpy``, or numpy), written
    from its documented definition: 1 where ``bounds[0] <= x <= bounds[1]``; outside, 0 where
    ``margin == 0``, else ``s(d)`` of the distance to the nearer bound in margins, ``d = (lower - x) /
    margin`` below and ``(x - upper) / margin`` above, where the sigmoid ``s`` has ``s(0) = 1`` and
    ``s(1) = value_at_margin`` (``SIGMOIDS``).

    Parameters
    ----------
    xp : module
        The array namespace (``dynmodels.namespace.array_namespace``).
    x : array
        Where to evaluate it.
    bounds : (float, float), default (0, 0)
        The inclusive target interval; either end may be infinite, both may be equal.
    margin : float, default 0
        The distance out of bounds at which the value is ``value_at_margin``; 0: a step to 0.
    sigmoid : str, default "gaussian"
        One of ``SIGMOIDS``.
    value_at_margin : float, default 0.1
        In (0, 1); 0 is also taken by the curves that reach it (cosine, linear, quadratic).

    Returns
    -------
    array
        Of ``x``'s shape, in [0, 1].

    Raises
    ------
    InputError
        ``lower > upper``, a negative margin, an unknown sigmoid or a value_at_margin out of range.

    Examples
    --------
    >>> import numpy as np
    >>> from dynmodels.suite import base
    >>> round(float(base.array_tolerance(np, np.asarray(1.5), bounds=(0.0, 1.0), margin=0.5)), 12)  # one margin out
    0.1
    """
    lower, upper = _check_tolerance(bounds, margin, sigmoid, value_at_margin)
    inside = xp.logical_and(lower <= x, x <= upper)
    if is_number(margin) and margin == 0:
        return xp.where(inside, 1.0, 0.0)
    # the distance out of bounds, 0 inside (where the sigmoid is not used: no inf - inf from an open end)
    d = xp.where(x < lower, lower - x, xp.where(x > upper, x - upper, 0.0)) / margin
    return xp.where(inside, 1.0, _sigmoid(xp, d, value_at_margin, sigmoid))


def tolerance(x, bounds=(0.0, 0.0), margin=0.0, sigmoid="gaussian", value_at_margin=0.1):
    """A task's reward term, as dm_control's ``rewards.tolerance``: for numpy values (and numbers) that
    function itself (the bits dm_control gives), for any other namespace's (a JAX array or tracer)
    ``array_tolerance`` in it.

    Parameters
    ----------
    x : float or array
        Where to evaluate it.
    bounds, margin, sigmoid, value_at_margin
        As ``array_tolerance``.

    Returns
    -------
    float or array
        A float for a number or a 0-d numpy value, as dm_control returns it; else an array of ``x``'s shape.

    Examples
    --------
    >>> from dynmodels.suite import base
    >>> base.tolerance(0.5, bounds=(0.0, 1.0))
    1.0
    """
    xp = array_namespace(x)
    if xp is np:
        return rewards.tolerance(x, bounds=bounds, margin=margin, sigmoid=sigmoid, value_at_margin=value_at_margin)
    return array_tolerance(xp, x, bounds, margin, sigmoid, value_at_margin)


def check_seconds(value, field: str, label: str, unlimited: bool = False) -> float:
    """A number of seconds, checked: finite and > 0 (not a bool).

    Parameters
    ----------
    value : float
        The number to check.
    field : str
        Its name in a message (``"time_limit"``).
    label : str
        The task in a message (``"cartpole balance"``).
    unlimited : bool, default False
        Take inf too (dm_control's ``time_limit`` default: no limit).

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    InputError
        Not a number, NaN, <= 0, or inf where not ``unlimited``, naming ``field`` and the task.

    Examples
    --------
    >>> from dynmodels.suite import base
    >>> base.check_seconds(5, "time_limit", "cartpole balance")
    5.0
    """
    what = "a number of seconds > 0 (inf: no limit)" if unlimited else "a finite number of seconds > 0"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputError(f"{label}: {field} must be {what}, got {value!r}")
    v = float(value)
    if math.isnan(v) or v <= 0 or (v == math.inf and not unlimited):
        raise InputError(f"{label}: {field} must be {what}, got {v!r}")
    return v


def check_random(random, label: str):
    """``random`` as dm_control's Task takes it: None (a fresh seed), an integer seed in [0, 2**32 - 1] or
    a numpy RandomState (used as it is); a numpy Generator is also taken, and drives a RandomState on its
    own bit generator (so the task draws from, and advances, the caller's stream).

    Parameters
    ----------
    random : None, int, numpy.random.RandomState or numpy.random.Generator
        What to check.
    label : str
        The task in a message.

    Returns
    -------
    None, int or numpy.random.RandomState
        What dm_control's Task takes.

    Raises
    ------
    InputError
        A float, a string, a bool, a seed out of range or anything else.

    Examples
    --------
    >>> import numpy as np
    >>> from dynmodels.suite import base
    >>> base.check_random(7, "cartpole balance")
    7
    >>> type(base.check_random(np.random.default_rng(0), "cartpole balance")).__name__
    'RandomState'
    """
    if random is None or isinstance(random, np.random.RandomState):
        return random
    if isinstance(random, np.random.Generator):
        return np.random.RandomState(random.bit_generator)
    if isinstance(random, numbers.Integral) and not isinstance(random, (bool, np.bool_)) \
            and 0 <= random <= _SEED_MAX:
        return int(random)
    raise InputError(f"{label}: random must be None, an integer seed in [0, 2**32 - 1], a "
                     f"numpy.random.RandomState or a numpy.random.Generator; got {random!r} "
                     f"({type(random).__name__})")


def check_environment_kwargs(environment_kwargs, label: str) -> dict:
    """The keyword arguments of dm_control's ``control.Environment``, checked: known keys only
    (``ENVIRONMENT_KWARGS``), ``time_limit`` and ``control_timestep`` finite > 0, ``n_sub_steps`` a whole
    number >= 1, ``flat_observation`` and ``legacy_step`` bools.

    Parameters
    ----------
    environment_kwargs : dict or None
        What to check.
    label : str
        The task in a message.

    Returns
    -------
    dict
        A new dict of the arguments (empty for None).

    Raises
    ------
    InputError
        Not a mapping, an unknown key (with the valid ones), or a bad value, named.

    Examples
    --------
    >>> from dynmodels.suite import base
    >>> base.check_environment_kwargs({"flat_observation": True}, "cartpole balance")
    {'flat_observation': True}
    """
    if environment_kwargs is None:
        return {}
    if not isinstance(environment_kwargs, Mapping):
        raise InputError(f"{label}: environment_kwargs must be None or a dict with keys from "
                         f"{', '.join(ENVIRONMENT_KWARGS)}; got {environment_kwargs!r}")
    kwargs = dict(environment_kwargs)
    for key in kwargs:
        if key not in ENVIRONMENT_KWARGS:
            raise InputError(f"{label}: unknown environment_kwargs key {key!r}{_choices(key, ENVIRONMENT_KWARGS)}")
    for key in ("time_limit", "control_timestep"):
        if key in kwargs:
            kwargs[key] = check_seconds(kwargs[key], f"environment_kwargs[{key!r}]", label, key == "time_limit")
    if "n_sub_steps" in kwargs:
        n = kwargs["n_sub_steps"]
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, numbers.Integral) or n < 1:
            raise InputError(f"{label}: environment_kwargs['n_sub_steps'] must be a whole number >= 1 "
                             f"(physics steps per control step), got {n!r}")
        if "control_timestep" in kwargs:
            raise InputError(f"{label}: environment_kwargs may give control_timestep or n_sub_steps, not "
                             f"both (got {kwargs['control_timestep']!r} and {n!r})")
        kwargs["n_sub_steps"] = int(n)
    for key in ("flat_observation", "legacy_step"):
        if key in kwargs and not isinstance(kwargs[key], (bool, np.bool_)):
            raise InputError(f"{label}: environment_kwargs[{key!r}] must be True or False, got {kwargs[key]!r}")
    return kwargs


def task_parameters(constructor) -> tuple[str, ...]:
    """The ``task_kwargs`` a task constructor takes: its parameters but ``environment_kwargs``.

    Parameters
    ----------
    constructor : callable
        A task constructor of a domain's ``SUITE``.

    Returns
    -------
    tuple of str
        The parameter names, in order.

    Examples
    --------
    >>> from dynmodels import suite
    >>> from dynmodels.suite import base
    >>> base.task_parameters(suite.DOMAINS["cartpole"].SUITE["balance"])
    ('time_limit', 'random', 'preset', 'params', 'push', 'randomize', 'obs_noise', 'action_noise')
    """
    return tuple(n for n in inspect.signature(constructor).parameters if n != "environment_kwargs") \
        + ROBUSTNESS_KWARGS


def check_task_kwargs(constructor, task_kwargs, label: str) -> dict:
    """``task_kwargs`` as a dict whose keys the constructor takes.

    Parameters
    ----------
    constructor : callable
        A task constructor of a domain's ``SUITE``.
    task_kwargs : dict or None
        What to check.
    label : str
        The task in a message.

    Returns
    -------
    dict
        A new dict of the arguments (empty for None).

    Raises
    ------
    InputError
        Not a mapping, or a key the constructor does not take (listing the valid keys).

    Examples
    --------
    >>> from dynmodels import suite
    >>> from dynmodels.suite import base
    >>> base.check_task_kwargs(suite.DOMAINS["cartpole"].SUITE["balance"], {"random": 0}, "cartpole balance")
    {'random': 0}
    """
    if task_kwargs is None:
        return {}
    valid = task_parameters(constructor)
    if not isinstance(task_kwargs, Mapping):
        raise InputError(f"{label}: task_kwargs must be None or a dict with keys from {', '.join(valid)}; "
                         f"got {task_kwargs!r}")
    for key in task_kwargs:
        if key not in valid:
            hint = " (give it as environment_kwargs)" if key == "environment_kwargs" else ""
            raise InputError(f"{label}: unknown task_kwargs key {key!r}{hint}{_choices(key, valid)}")
    return dict(task_kwargs)


def _check_plant_arguments(domain: str, label: str, preset, params) -> None:
    plant = plants.plant_class(domain)
    if preset is not None and not isinstance(preset, str):
        presets = f"None or one of {', '.join(plant.presets)}" if plant.presets else f"None ({domain} has no presets)"
        raise ParameterError(f"{label}: preset must be {presets}, got {preset!r}")
    if params is not None and not (isinstance(params, Mapping) and all(isinstance(k, str) for k in params)):
        raise ParameterError(f"{label}: params must be None or a dict of parameter names to values "
                             f"(parameters: {', '.join(p.name for p in plant.parameters)}); got {params!r}")


# The task_kwargs every task takes on top of its constructor's own (checked_task handles them).
ROBUSTNESS_KWARGS = ("randomize", "obs_noise", "action_noise")
# The parameters `randomize=<a number>` draws, by their unit: every mass (and rotational inertia),
# length, stiffness and damping; not gravity, ratios, electrical constants, loads or speeds.
RANDOMIZED_UNITS = {"kg": "mass", "kg m^2": "inertia", "N m s^2/rad": "inertia", "m": "length",
                    "N/m": "stiffness", "N m/rad": "stiffness", "N/rad": "stiffness",
                    "N s/m": "damping", "N m s/rad": "damping"}


@dataclasses.dataclass(frozen=True)
class Robustness:
    """What a task draws on top of its own episode: ``widths`` (parameter -> relative half-width, each
    episode's value uniform in nominal x (1 +- width)), ``obs_noise`` (observation name -> the standard
    deviation of Gaussian noise added to each entry, in the observation's units) and ``action_noise``
    (the standard deviation of Gaussian noise added to the normalised action, before it is clipped)."""

    widths: Mapping[str, float] = dataclasses.field(default_factory=dict)
    obs_noise: Mapping[str, float] | float = 0.0
    action_noise: float = 0.0


def randomized_parameters(plant_class) -> tuple[str, ...]:
    """The parameters that ``randomize=<a number>`` draws: every mass, inertia, length, stiffness and
    damping of the plant (``RANDOMIZED_UNITS``, by unit).

    Parameters
    ----------
    plant_class : type
        A plant class (``dynmodels.plant_class(name)``).

    Returns
    -------
    tuple of str
        The parameter names, in the plant's order.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels.suite import base
    >>> base.randomized_parameters(dynmodels.plant_class("cartpole"))
    ('m', 'M', 'l')
    """
    return tuple(p.name for p in plant_class.parameters if p.unit in RANDOMIZED_UNITS)


def check_sigma(value, field: str, label: str) -> float:
    """A standard deviation (a noise's, a disturbance's): a finite number >= 0, or InputError naming ``field``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not (
            math.isfinite(value) and value >= 0):
        raise InputError(f"{label}: {field} must be a finite standard deviation >= 0, got {value!r}")
    return float(value)


def check_robustness(domain: str, label: str, preset=None, params=None, randomize=None, obs_noise=0.0,
                     action_noise=0.0) -> Robustness:
    """The ``randomize``, ``obs_noise`` and ``action_noise`` task arguments, checked against the plant
    before it is compiled.

    Parameters
    ----------
    domain : str
        The plant.
    label : str
        The task in a message ("pendulum swingup").
    preset, params
        The task's own plant arguments: the nominal values the widths are relative to.
    randomize : dict or float, optional
        Parameter name -> relative half-width >= 0 (each episode draws the parameter uniformly in
        nominal x (1 +- width), which must stay in the parameter's range: below 1 for a positive one); a
        number: that width for every parameter of ``randomized_parameters``.
    obs_noise : float or dict, optional
        The standard deviation of the Gaussian noise on every observation entry, in its own units; a dict:
        per observation name (checked when the task is built).
    action_noise : float, optional
        The standard deviation of the Gaussian noise on the normalised action (in [-1, 1] units).

    Returns
    -------
    Robustness

    Raises
    ------
    ParameterError
        An unknown parameter (with the closest names), a width that is not a number >= 0, a parameter
        that is zero (a relative width draws nothing) or a count, or a drawn range that leaves the
        parameter's own range (naming the parameter and the end that leaves it).
    InputError
        A noise that is not a finite number >= 0.

    Examples
    --------
    >>> from dynmodels.suite import base
    >>> base.check_robustness("pendulum", "pendulum swingup", randomize={"M": 0.2}).widths
    {'M': 0.2}
    """
    cls = plants.plant_class(domain)
    by_name = {p.name: p for p in cls.parameters}
    if randomize is None:
        widths = {}
    elif isinstance(randomize, numbers.Real) and not isinstance(randomize, (bool, np.bool_)):
        widths = dict.fromkeys(randomized_parameters(cls), randomize)
    elif isinstance(randomize, Mapping) and all(isinstance(k, str) for k in randomize):
        widths = dict(randomize)
    else:
        raise ParameterError(f"{label}: randomize must be None, a relative half-width for every mass, "
                             f"length, stiffness and damping, or a dict of parameter names to widths; got "
                             f"{randomize!r}")
    nominal = resolve(domain, cls.parameters, cls.presets, preset, params or {})
    for name, width in widths.items():
        if name not in by_name:
            raise ParameterError(f"{label}: randomize names an unknown parameter {name!r}"
                                 f"{_choices(name, list(by_name))}")
        param = by_name[name]
        if isinstance(width, (bool, np.bool_)) or not isinstance(width, numbers.Real) or not (
                math.isfinite(width) and width >= 0):
            raise ParameterError(f"{label}: randomize[{name!r}] must be a relative half-width >= 0 (the "
                                 f"parameter drawn in nominal x (1 +- width)), got {width!r}")
        if param.range == "count":
            raise ParameterError(f"{label}: randomize[{name!r}]: {name} ({param.doc}) is a whole number; it is "
                                 f"not drawn from a continuous range")
        if nominal[name] == 0 and width > 0:
            raise ParameterError(f"{label}: randomize[{name!r}]: {name} is 0 here, and a relative width draws "
                                 f"nothing; give it a nonzero value in params first")
        for end in (nominal[name] * (1 - width), nominal[name] * (1 + width)):
            try:
                param.check(end, domain)
            except ParameterError as err:
                raise ParameterError(f"{label}: randomize[{name!r}] = {width!r} draws {name} from "
                                     f"{nominal[name]!r} x (1 +- {width!r}), reaching {end!r} [{param.unit}], "
                                     f"outside its range: {err}") from None
        widths[name] = float(width)
    if isinstance(obs_noise, Mapping):
        obs_noise = {str(k): check_sigma(v, f"obs_noise[{k!r}]", label) for k, v in obs_noise.items()}
    else:
        obs_noise = check_sigma(obs_noise, "obs_noise", label)
    return Robustness(widths, obs_noise, check_sigma(action_noise, "action_noise", label))


def checked_task(constructor):
    """Decorate a domain's task constructor (below ``SUITE.add``): its arguments are checked before the
    plant is loaded (unknown keywords listing the valid ones, time_limit, random, preset, params and
    environment_kwargs), and the Task's messages name the domain and task ("cartpole balance").

    Parameters
    ----------
    constructor : callable
        ``constructor(time_limit=..., random=None, preset=None, params=None, environment_kwargs=None)``
        returning a ``control.Environment``, in a module ``dynmodels/suite/<plant>.py``.

    Returns
    -------
    callable
        The checked constructor, with the same signature and a ``label`` attribute.

    Raises
    ------
    InputError
        (when the returned constructor is called) Bad task or environment arguments, named.
    ParameterError
        (likewise) A preset that is not a string or params that are not a dict of names.

    Examples
    --------
    >>> from dynmodels import suite
    >>> suite.DOMAINS["cartpole"].SUITE["balance"].label
    'cartpole balance'
    """
    domain = constructor.__module__.rsplit(".", 1)[-1]
    label = f"{domain} {constructor.__name__}"
    signature = inspect.signature(constructor)

    @functools.wraps(constructor)
    def build(*args, **kwargs):
        robust = {key: kwargs.pop(key) for key in ROBUSTNESS_KWARGS if key in kwargs}
        check_task_kwargs(constructor, {k: v for k, v in kwargs.items() if k != "environment_kwargs"}, label)
        try:
            bound = signature.bind(*args, **kwargs)
        except TypeError as error:
            raise InputError(f"{label}: {error}; task arguments: {', '.join(signature.parameters)}") from None
        given = dict(bound.arguments)
        bound.apply_defaults()
        a = bound.arguments
        env_kwargs = check_environment_kwargs(a["environment_kwargs"], label)
        if "time_limit" in given and "time_limit" in env_kwargs:
            raise InputError(f"{label}: time_limit given twice, as a task argument ({given['time_limit']!r}) "
                             f"and in environment_kwargs ({env_kwargs['time_limit']!r}); give one")
        check_seconds(a["time_limit"], "time_limit", label, unlimited=True)
        a["random"] = check_random(a["random"], label)
        _check_plant_arguments(domain, label, a["preset"], a["params"])
        robustness = check_robustness(domain, label, a["preset"], a["params"], **robust)
        token = _BUILDING.set(label)
        try:
            env = constructor(*bound.args, **bound.kwargs)
        finally:
            _BUILDING.reset(token)
        env.task.make_robust(env.physics, robustness)
        return env

    build.label = label
    return build


class Physics(mujoco.Physics):
    """A dm_control Physics of a dynmodels plant. ``plant`` is the Plant whose model this is (one source:
    its parameters are the physics' parameters)."""

    plant: MujocoPlant

    @classmethod
    def from_plant(cls, plant):
        """The Physics of a copy of ``plant``'s compiled model (the plant is not changed).

        Parameters
        ----------
        plant : MujocoPlant
            A loaded MuJoCo plant, with its preset and parameters.

        Returns
        -------
        Physics
            With ``physics.plant`` the plant.

        Examples
        --------
        >>> import dynmodels
        >>> from dynmodels.suite import base
        >>> physics = base.Physics.from_plant(dynmodels.load("pendulum"))
        >>> physics.plant.name
        'pendulum'
        """
        physics = cls.from_model(wrapper.MjModel(copy.copy(plant.model)))  # a copy: the plant stays as it is
        physics.plant = plant
        return physics

    def use_plant(self, plant) -> None:
        """Make this physics ``plant``'s: a copy of its compiled model in place of the current one, with
        fresh data (a randomised episode's draw; the model's structure is the same, its numbers the drawn
        plant's). dm_control has no public call that swaps in a compiled model (its ``reload_from_xml_*``
        go through MJCF text, which MjSpec writes to 6 significant digits), so this uses the one its own
        reloads end in; rendering contexts are made again at the next render.

        Parameters
        ----------
        plant : MujocoPlant
            A plant of the same MJCF file (the domain's, with other parameter values).

        Examples
        --------
        >>> import dynmodels
        >>> from dynmodels.suite import base
        >>> physics = base.Physics.from_plant(dynmodels.load("pendulum"))
        >>> physics.use_plant(dynmodels.load("pendulum", M=4.0))
        >>> float(physics.model.body_mass[1]), physics.plant.params["M"]
        (4.0, 4.0)
        """
        self._reload_from_model(wrapper.MjModel(copy.copy(plant.model)))
        self.plant = plant

    def book_state(self) -> np.ndarray:
        """The plant's state in the book's order (``Plant.states``), through the plant's own map.

        Returns
        -------
        numpy.ndarray
            Shape (n,).

        Examples
        --------
        >>> import dynmodels
        >>> from dynmodels.suite import base
        >>> physics = base.Physics.from_plant(dynmodels.load("pendulum"))
        >>> physics.set_book_state([0.5, 0.0])
        >>> physics.book_state()
        array([0.5, 0. ])
        """
        d = self.data
        return self.plant.from_mujoco(d.qpos.copy(), d.qvel.copy(), d.act.copy())

    def set_book_state(self, x) -> None:
        """Set MuJoCo's (qpos, qvel, act) to the book state ``x`` (inside ``reset_context``: the derived
        quantities are recomputed).

        Parameters
        ----------
        x : array_like
            The state (n,) in the book's order.

        Examples
        --------
        >>> import dynmodels
        >>> from dynmodels.suite import base
        >>> physics = base.Physics.from_plant(dynmodels.load("pendulum"))
        >>> physics.set_book_state([0.5, 0.0])
        """
        qpos, qvel, act = self.plant.to_mujoco(np.asarray(x, dtype=float))
        with self.reset_context():
            self.data.qpos[:], self.data.qvel[:], self.data.act[:] = qpos, qvel, act


class Task(base.Task):
    """A task on a dynmodels plant. Subclasses set ``actions`` (the plant inputs the agent drives) and
    ``scale`` (the physical value of each at action +-1: actions are normalised to [-1, 1], as dm_control's
    benchmarking tasks require), and write ``initial_state``, ``observe`` and ``get_reward``, and where an
    episode draws more (a target, a road), ``start_episode``; ``observe`` must work before the first reset
    (dm_control's specs are read from it), so what an episode draws has a default from ``__init__``.
    ``get_observation`` is ``observe`` with the observation noise of ``make_robust`` added. Inputs the
    agent does not drive are set by ``exogenous`` (a disturbance: zero by default); ``set_inputs`` maps
    the scaled action onto the plant's inputs. ``label`` names the task in messages ("cartpole balance";
    the class name outside ``checked_task``)."""

    actions: tuple[str, ...] = ()
    scale: tuple[float, ...] = ()
    # Observation bounds that hold by construction (a cosine, a target drawn from a range): observation
    # name -> (low, high), each a number or one per entry (-inf/inf for the unbounded ones); observations
    # not named are unbounded. dynmodels.gym builds its Box spaces from them.
    bounds: dict[str, tuple] = {}
    # The observations' units (an ``obs_noise`` is in them): name -> one unit for every entry, or one per
    # entry; ``state`` (the book state) has the plant's own (``Plant.conventions``) and needs none here.
    units: dict[str, str | tuple[str, ...]] = {}

    def __init__(self, random=None):
        self.label = _BUILDING.get() or type(self).__name__
        super().__init__(random=check_random(random, self.label))
        self.robustness, self.nominal, self.drawn = Robustness(), None, {}
        self._noise = None  # the observation noise of the current step, drawn in after_step

    def drawing_from(self, random) -> Task:
        """A shallow copy of the task whose draws (``self.random``) come from ``random``, an object with
        numpy RandomState's ``uniform``, ``normal`` and ``choice`` (dynmodels.functional's jax.random
        draws); the task itself is not changed.

        Parameters
        ----------
        random : object
            What the copy's ``random`` is.

        Returns
        -------
        Task
            The copy: its attributes are the task's, until a method of the copy assigns one.

        Examples
        --------
        >>> import numpy as np
        >>> from dynmodels import suite
        >>> env = suite.load("pendulum", "swingup", task_kwargs={"random": 0})
        >>> env.task.drawing_from(np.random.RandomState(1)).random is env.task.random
        False
        """
        task = copy.copy(self)
        task._random = random  # dm_control's Task keeps its RandomState there, behind a read-only property
        return task

    def make_robust(self, physics, robustness: Robustness) -> None:
        """Randomise the plant's parameters every episode and add noise to observations and actions
        (``checked_task`` calls it with the ``randomize``, ``obs_noise`` and ``action_noise`` task arguments).
        Every draw comes from the task's own ``random``, so a seed gives the same parameters, noise and
        episode bit for bit. Noisy observations lose the bounds that held by construction (``bounds``).

        Parameters
        ----------
        physics : Physics
            The task's physics, of the nominal plant (the widths are relative to its parameters).
        robustness : Robustness
            From ``check_robustness``.

        Raises
        ------
        InputError
            ``obs_noise`` names an observation the task does not have.
        """
        observations = list(self.observe(physics))
        for name in robustness.obs_noise if isinstance(robustness.obs_noise, Mapping) else ():
            if name not in observations:
                raise InputError(f"{self.label}: obs_noise names {name!r}, not an observation"
                                 f"{_choices(name, observations)}")
        self.robustness, self.nominal = robustness, physics.plant
        self.bounds = {name: b for name, b in type(self).bounds.items() if not self.obs_sigma(name) > 0}

    def observation_units(self, physics) -> dict[str, tuple[str, ...]]:
        """The unit of every entry of every observation (``units``; ``state``: the plant's conventions).

        Parameters
        ----------
        physics : Physics
            The task's physics.

        Returns
        -------
        dict
            Observation name -> a tuple of units, one per entry.

        Raises
        ------
        DynmodelsError
            An observation whose units the task does not give, or gives for another number of entries.

        Examples
        --------
        >>> from dynmodels import suite
        >>> env = suite.load("pendulum", "swingup")
        >>> env.task.observation_units(env.physics)
        {'orientation': ('1', '1'), 'velocity': ('rad/s',)}
        """
        out = {}
        for name, value in self.observe(physics).items():
            unit = (tuple(physics.plant.conventions[s][0] for s in physics.plant.states) if name == "state"
                    else self.units.get(name))
            unit = (unit,) * value.size if isinstance(unit, str) else unit
            if unit is None or len(unit) != value.size:
                raise DynmodelsError(f"{self.label}: Task.units must give observation {name!r} one unit or "
                                     f"{value.size} (one per entry), got {self.units.get(name)!r}")
            out[name] = tuple(unit)
        return out

    def obs_sigma(self, name: str) -> float:
        """The observation noise's standard deviation on the observation ``name`` (0: none)."""
        noise = self.robustness.obs_noise
        return float(noise.get(name, 0.0)) if isinstance(noise, Mapping) else float(noise)

    def action_spec(self, physics):
        """The normalised action's spec: a BoundedArray in [-1, 1], one entry per driven input.

        Parameters
        ----------
        physics : Physics
            The task's physics (unused: the spec is the task's).

        Returns
        -------
        dm_env.specs.BoundedArray
            Shape (len(actions),), named by the driven inputs.
        """
        n = len(self.actions)
        return specs.BoundedArray((n,), float, -np.ones(n), np.ones(n), name=",".join(self.actions))

    def checked_action(self, action) -> np.ndarray:
        """The action as a float array of the action spec's shape, all finite (entries beyond [-1, 1] are
        clipped by ``before_step``, as dm_control's actuators clip ctrlrange).

        Parameters
        ----------
        action : array_like
            The agent's action.

        Returns
        -------
        numpy.ndarray
            Shape (len(actions),), float64.

        Raises
        ------
        InputError
            Not numbers, the wrong shape, or an entry that is not finite (naming the input).
        """
        shape = (len(self.actions),)
        spec = f"the action spec {','.join(self.actions)!r} of shape {shape}"
        try:
            a = np.asarray(action, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{self.label}: action must be an array of shape {shape} for {spec}, "
                             f"got {action!r}") from None
        if a.shape != shape:
            raise InputError(f"{self.label}: action must have shape {shape} for {spec}, got shape {a.shape}")
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"{self.label}: action must be finite ({spec}); {self.actions[i]} = {float(a[i])!r}")
        return a

    def physical(self, action) -> np.ndarray:
        """The physical inputs of a normalised action: clipped to [-1, 1], times ``scale``.

        Parameters
        ----------
        action : array_like
            The normalised action.

        Returns
        -------
        numpy.ndarray
            The driven inputs in physical units (N, V, rad, ...).

        Raises
        ------
        InputError
            A bad action (``checked_action``).

        Examples
        --------
        >>> from dynmodels import suite
        >>> env = suite.load("cartpole", "balance", task_kwargs={"random": 0})
        >>> env.task.physical([0.5])                  # 20 N at +1
        array([10.])
        """
        xp = array_namespace(action)
        if xp is not np:  # a JAX action: dynmodels.functional checked its shape when it traced it
            return xp.clip(action, -1.0, 1.0) * np.asarray(self.scale, dtype=float)
        return np.clip(self.checked_action(action), -1.0, 1.0) * np.asarray(self.scale, dtype=float)

    def before_step(self, action, physics):
        sigma = self.robustness.action_noise
        if sigma > 0:  # in the action's own (normalised) units, before the clip to [-1, 1]
            action = self.checked_action(action) + sigma * self.random.normal(size=len(self.actions))
        self.set_inputs(physics, self.physical(action))

    def after_step(self, physics):
        super().after_step(physics)  # dm_control's: the reward's colours (it runs at every reset too)
        if self.robustness.obs_noise:  # one draw per observation dm_control returns; specs read none
            self._noise = {name: self.obs_sigma(name) * self.random.normal(size=np.shape(value))
                           for name, value in self.observe(physics).items()}

    def get_observation(self, physics):
        """The task's observation (``observe``), with the observation noise of this step added.

        Parameters
        ----------
        physics : Physics
            The task's physics.

        Returns
        -------
        collections.OrderedDict
            Name -> numpy.ndarray, as ``observe`` gives it, plus noise where ``obs_noise`` asks for it.
        """
        clean = self.observe(physics)
        if self._noise is None:
            return clean
        return collections.OrderedDict((name, value + self._noise[name]) for name, value in clean.items())

    def observe(self, physics):
        """The observation without noise, a dict of float arrays (each task writes it; ``observation``
        makes one). It must work before the first reset: dm_control reads the specs from it."""
        raise NotImplementedError

    def set_inputs(self, physics, values) -> None:
        """Set the plant's inputs: the driven ones to ``values`` (physical units), the others to
        ``exogenous``.

        Parameters
        ----------
        physics : Physics
            The task's physics.
        values : array_like
            One value per driven input (``actions``), in physical units.
        """
        u = self.exogenous(physics)
        inputs = physics.plant.inputs
        xp = array_namespace(u, values)
        if xp is not np:  # JAX arrays are immutable: the inputs built anew, in the plant's order
            driven = dict(zip(self.actions, values))
            physics.set_control(stack(xp, [driven[name] if name in driven else u[i] for i, name in enumerate(inputs)]))
            return
        for name, value in zip(self.actions, values):
            u[inputs.index(name)] = value
        physics.set_control(u)

    def exogenous(self, physics) -> np.ndarray:
        """The inputs the agent does not drive (a disturbance: the quarter car's road); default zero.

        Parameters
        ----------
        physics : Physics
            The task's physics.

        Returns
        -------
        numpy.ndarray
            Every plant input (m,); the driven ones are then overwritten by ``set_inputs``.
        """
        return np.zeros(len(physics.plant.inputs))

    def initialize_episode(self, physics):
        """A new episode: the randomised parameters first (what the episode draws next may read them),
        then the task's own draws (``start_episode``), then the initial state."""
        widths = self.robustness.widths
        if widths:
            nominal = self.nominal.params
            self.drawn = {name: nominal[name] * (1 + w * self.random.uniform(-1.0, 1.0)) for name, w in widths.items()}
            physics.use_plant(plants.load(self.nominal.name, self.nominal.preset, **{**nominal, **self.drawn}))
        self.start_episode(physics)
        physics.set_book_state(self.initial_state(physics))
        super().initialize_episode(physics)

    def start_episode(self, physics) -> None:
        """What a task draws for an episode besides its initial state (a target, a road, load steps),
        with ``self.random``; the parameters are this episode's. Default: nothing.

        Parameters
        ----------
        physics : Physics
            The task's physics.
        """

    def initial_state(self, physics) -> np.ndarray:
        """The book state an episode starts from, drawn with ``self.random`` (each task writes it).

        Parameters
        ----------
        physics : Physics
            The task's physics.

        Returns
        -------
        numpy.ndarray
            The state (n,).
        """
        raise NotImplementedError

    @staticmethod
    def observation(**items):
        """An observation dict: each item a new float64 array of at least one dimension, in order.

        Parameters
        ----------
        **items : array_like
            The observation's entries by name.

        Returns
        -------
        collections.OrderedDict
            Name -> numpy.ndarray.

        Examples
        --------
        >>> from dynmodels.suite import base
        >>> dict(base.Task.observation(position=0.5, velocity=[1, 2]))
        {'position': array([0.5]), 'velocity': array([1., 2.])}
        """
        out = collections.OrderedDict()
        for k, v in items.items():
            xp = array_namespace(*v) if isinstance(v, (list, tuple)) else array_namespace(v)
            if xp is np:
                out[k] = np.atleast_1d(np.asarray(v, dtype=float)).copy()
            else:  # a JAX value (dynmodels.functional): its float type is JAX's (float64 under x64)
                a = stack(xp, v) if isinstance(v, (list, tuple)) else xp.asarray(v)
                out[k] = xp.reshape(a, (1,)) if a.ndim == 0 else a
        return out


def environment(plant, physics_class, task, time_limit, control_timestep, environment_kwargs=None):
    """A ``control.Environment`` of ``plant`` with ``task`` (a domain's constructors end with it).

    Parameters
    ----------
    plant : MujocoPlant
        The loaded plant.
    physics_class : type
        The domain's ``Physics`` subclass.
    task : Task
        The task.
    time_limit : float
        The task's default episode length in seconds (inf: none).
    control_timestep : float
        The task's default control step, a whole multiple of the plant's step.
    environment_kwargs : dict, optional
        ``control.Environment``'s arguments, replacing the defaults (``n_sub_steps`` replaces
        ``control_timestep``).

    Returns
    -------
    dm_control.rl.control.Environment

    Raises
    ------
    InputError
        Bad environment arguments, or a control step that is not a whole multiple >= 1 of the plant's
        step.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import suite
    >>> from dynmodels.suite import base
    >>> env = suite.load("pendulum", "swingup", task_kwargs={"random": 0})
    >>> env2 = base.environment(dynmodels.load("pendulum"), type(env.physics), env.task, 5.0, 0.01)
    >>> env2.control_timestep()
    0.01
    """
    label = getattr(task, "label", None) or plant.name
    kwargs = check_environment_kwargs(environment_kwargs, label)
    kwargs.setdefault("time_limit", check_seconds(time_limit, "time_limit", label, unlimited=True))
    if "n_sub_steps" not in kwargs:
        kwargs.setdefault("control_timestep", control_timestep)
    physics = physics_class.from_plant(plant)
    if "control_timestep" in kwargs:
        dt, ct = physics.timestep(), kwargs["control_timestep"]
        ratio = ct / dt
        if ct < dt or abs(ratio - round(ratio)) > 1e-8:  # dm_control's own test, as an InputError
            raise InputError(f"{label}: control_timestep must be a whole multiple >= 1 of the plant's step "
                             f"{dt:g} s, got {ct!r} ({ratio:.6g} steps)")
    return control.Environment(physics, task, **kwargs)


class SetPoint(Task):
    """Bring one measured coordinate to a random target (uniform in ``target_range``) and hold it there:
    reward 1 within +-``tolerance``, falling to 0.1 at ``margin`` beyond. Starts at rest at x = 0."""

    target_range: tuple[float, float] = (-1.0, 1.0)
    tolerance: float = 0.01
    margin: float = 1.0
    target_gap: float = 0.0  # > 0: the target is at least this far from 0, on a random side

    def __init__(self, random=None):
        super().__init__(random=random)
        self.target = 0.5 * sum(self.target_range)  # until the first episode draws one

    def measure(self, physics) -> float:
        """The coordinate the task brings to its target (each set-point task writes it).

        Parameters
        ----------
        physics : Physics
            The task's physics.

        Returns
        -------
        float
            The measured value, in the target's units.
        """
        raise NotImplementedError

    def start_episode(self, physics):
        if self.target_gap > 0:  # |target| in [target_gap, target_range[1]], either side of the start
            self.target = self.random.choice([-1.0, 1.0]) * self.random.uniform(self.target_gap, self.target_range[1])
        else:
            self.target = self.random.uniform(*self.target_range)

    def initial_state(self, physics):
        return np.zeros(len(physics.plant.states))

    def observe(self, physics):
        return self.observation(state=physics.book_state(), target=self.target)

    def get_reward(self, physics):
        return tolerance(self.measure(physics) - self.target, bounds=(-self.tolerance, self.tolerance),
                         margin=self.margin)
