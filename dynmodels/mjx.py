"""MuJoCo's JAX engine (MJX) for the plugin-free MuJoCo plants: their compiled model on MJX, the open-loop
batches of ``simulate(..., engine="mjx")``, and what the functional environments (dynmodels.functional)
build on.

MJX runs the same MjModel as the C engine, traced by JAX: one ``jax.jit`` of a ``vmap`` over the runs of
a ``lax.scan`` over the steps, on a CPU or an accelerator. It is MuJoCo of the same version as the
bindings (the pin: mujoco and mujoco-mjx 4.2.0), in float64 (``jax.enable_x64``, scoped to the call), so
its trajectories match the C engine's to rounding: each plant's tolerance is its check spec's
``mjx_rtol`` (tests/test_mjx.py measures them). What MJX cannot run is refused before any step
(``MjxError``): a plant whose MJCF uses the dynmodels C plugins (MJX would drop their forces), and any
model feature ``mujoco.mjx.put_model`` rejects. JAX and mujoco-mjx are the extra
``pip install "dynmodels[jax]"``; nothing here imports them until a function is called.
"""

from __future__ import annotations

import contextlib
import io
import re
import weakref

import numpy as np

from .errors import DynmodelsError

EXTRA = 'pip install "dynmodels[jax]"'
_compiled: dict = {}  # name -> the jitted batch runner, built at first use
# MjModel -> (its mjx.Model in float64, a fresh mjx.Data of it with step's dtypes): made once a model
_models: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class MjxError(DynmodelsError, ValueError):
    """A plant or a model feature that MJX cannot run; the message names the plant and the feature."""


def modules():
    """(jax, jax.numpy, mujoco.mjx), or DynmodelsError naming the extra.

    Returns
    -------
    tuple of module

    Raises
    ------
    DynmodelsError
        JAX or mujoco-mjx is not installed.
    """
    try:
        import jax
        import jax.numpy as jnp

        # mujoco.mjx prints that its optional Warp backend is absent (print, not a warning) at first import
        with contextlib.redirect_stdout(io.StringIO()):
            from mujoco import mjx
    except ImportError as err:
        raise DynmodelsError(f"engine='mjx' needs JAX and mujoco-mjx, the extra: {EXTRA} ({err})") from None
    return jax, jnp, mjx


def check_plant(plant) -> None:
    """Refuse a plant MJX cannot run, before any work: not a MuJoCo plant, or one that needs the dynmodels
    C plugins (the stepper's phases, the governor's valve, the vehicle's tyres: MJX has no plugins, and
    would silently drop their forces).

    Parameters
    ----------
    plant : dynmodels.Plant

    Raises
    ------
    MjxError
        Naming the plant and what MJX lacks.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import mjx
    >>> mjx.check_plant(dynmodels.load("pendulum"))
    >>> try:
    ...     mjx.check_plant(dynmodels.load("stepper"))
    ... except mjx.MjxError as err:
    ...     print(str(err).split(" (")[0])
    stepper: engine='mjx' cannot run it: its MJCF uses the MuJoCo plugin dynmodels.stepper_phase
    """
    model = getattr(plant, "model", None)
    if model is None:
        raise MjxError(f"{plant.name}: engine='mjx' runs MuJoCo plants, and {plant.name} is a scipy plant "
                       f"(its simulate integrates the book's ODE); leave engine at 'c'")
    if model.nplugin:
        used = sorted(set(re.findall(r'plugin="([^"]+)"', plant.xml))) or [f"{model.nplugin} plugin instance(s)"]
        raise MjxError(f"{plant.name}: engine='mjx' cannot run it: its MJCF uses the MuJoCo plugin "
                       f"{', '.join(used)} (dynmodels' C library), and MJX runs no plugins; use engine='c'")


def put_model(plant, m=None):
    """The plant's compiled model (or ``m``, a copy of it with another step or integrator:
    ``plant.model_for``) on MJX, in float64; made once per MjModel.

    Parameters
    ----------
    plant : dynmodels.MujocoPlant
        A plugin-free MuJoCo plant (``check_plant``).
    m : mujoco.MjModel, optional
        The model to put; default ``plant.model``.

    Returns
    -------
    mujoco.mjx.Model

    Raises
    ------
    MjxError
        A plugin plant, or a feature of the model that MJX does not implement (named as MJX names it).
    DynmodelsError
        JAX or mujoco-mjx is not installed.
    """
    return prepared(plant, m)[0]


def prepared(plant, m=None):
    """(mx, d0) of ``m`` (default ``plant.model``): its ``mujoco.mjx.Model`` in float64 (``put_model``) and a
    fresh ``mjx.Data`` of it (``make_data``), made once a model and kept (``make_data`` traces
    ``mjx.step``: 0.1 to 3 s); d0 is concrete where it was first made outside a trace.

    Parameters
    ----------
    plant : dynmodels.MujocoPlant
        A plugin-free MuJoCo plant (``check_plant``).
    m : mujoco.MjModel, optional
        The model; default ``plant.model``.

    Returns
    -------
    tuple
        (mujoco.mjx.Model, mujoco.mjx.Data).

    Raises
    ------
    MjxError, DynmodelsError
        As ``put_model``.
    """
    check_plant(plant)
    jax, _, mjx = modules()
    m = plant.model if m is None else m
    made = _models.get(m)
    if made is None:
        with jax.enable_x64(True):
            try:
                mx = mjx.put_model(m, impl="jax")
            except NotImplementedError as err:
                raise MjxError(f"{plant.name}: engine='mjx' cannot run its model: MJX does not implement "
                               f"{err}; use engine='c'") from None
            made = _models[m] = (mx, make_data(mx))
    return made


def make_data(mx):
    """An ``mjx.Data`` of ``mx`` whose every field has the dtype ``mjx.step`` returns, so that it can be the
    carry of a ``lax.scan`` (``mjx.make_data`` gives some tendon-wrap index fields int32, which a float64
    step returns as int64: measured on the machine tool's tendon).

    Parameters
    ----------
    mx : mujoco.mjx.Model

    Returns
    -------
    mujoco.mjx.Data
    """
    jax, jnp, mjx = modules()
    d = mjx.make_data(mx)
    out = jax.eval_shape(mjx.step, mx, d)
    return jax.tree.map(lambda a, s: jnp.asarray(a, s.dtype), d, out)


def _runner():
    """The jitted batch runner: (mx, the last step's length, qpos0, qvel0, act0 (B, .), controls (B, N, nu))
    -> qpos, qvel, act (B, N, .) after each step; the last step with its own length (a shortened last step
    ends the run exactly at t_final, as the C engine's does)."""
    run = _compiled.get("batch")
    if run is None:
        jax, _, mjx = modules()

        def one(mx, last, d0, time0, qpos0, qvel0, act0, controls):
            d = d0.replace(time=time0, qpos=qpos0, qvel=qvel0, act=act0)

            def body(d, u):
                d = mjx.step(mx, d.replace(ctrl=u))
                return d, (d.qpos, d.qvel, d.act)

            d, (qpos, qvel, act) = jax.lax.scan(body, d, controls[:-1])
            short = mx.replace(opt=mx.opt.replace(timestep=last))
            d = mjx.step(short, d.replace(ctrl=controls[-1]))
            cat = lambda a, b: jax.numpy.concatenate([a, b[None]])  # noqa: E731
            return cat(qpos, d.qpos), cat(qvel, d.qvel), cat(act, d.act)

        run = _compiled["batch"] = jax.jit(jax.vmap(one, in_axes=(None, None, None, None, 0, 0, 0, 0)))
    return run


def rollout(plant, m, qpos0, qvel0, act0, controls, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Open-loop MJX runs of ``plant`` in model ``m`` on the time grid t: the MuJoCo states after each step.

    Parameters
    ----------
    plant : dynmodels.MujocoPlant
        A plugin-free MuJoCo plant.
    m : mujoco.MjModel
        Its model at the run's step and integrator (``plant.model_for``).
    qpos0, qvel0, act0 : numpy.ndarray
        (B, nq), (B, nv), (B, na): each run's initial MuJoCo state.
    controls : numpy.ndarray
        (B, N, nu): the control held over each of the N steps.
    t : numpy.ndarray
        (N + 1,) the grid; every step is ``m.opt.timestep`` long but the last, which may be shorter.

    Returns
    -------
    tuple of numpy.ndarray
        qpos (B, N, nq), qvel (B, N, nv), act (B, N, na) after steps 1..N, float64.
    """
    jax, jnp, _ = modules()
    mx, d0 = prepared(plant, m)
    with jax.enable_x64(True):
        last = jnp.asarray(float(t[-1] - t[-2]))
        out = _runner()(mx, last, d0, jnp.asarray(float(t[0])), jnp.asarray(qpos0), jnp.asarray(qvel0),
                        jnp.asarray(act0), jnp.asarray(controls, dtype=jnp.float64))
        return tuple(np.asarray(a, dtype=float) for a in out)


def state_maps(plant) -> tuple[np.ndarray, np.ndarray]:
    """The plant's map between the book state x (n,) and MuJoCo's z = (qpos, qvel, act) (nq + nv + na,) as
    two matrices, for code that maps inside ``jax.jit`` (dynmodels.functional): z = T @ x, x = F @ z. The
    plugin-free plants' maps are linear (permutations, sums and differences of coordinates); that is
    checked here at random states, to the last bit.

    Parameters
    ----------
    plant : dynmodels.MujocoPlant
        A plugin-free MuJoCo plant (``check_plant``).

    Returns
    -------
    T : numpy.ndarray
        (nq + nv + na, n): ``to_mujoco`` as a matrix.
    F : numpy.ndarray
        (n, nq + nv + na): ``from_mujoco`` as a matrix.

    Raises
    ------
    MjxError
        The plant MJX cannot run, or a state map that is not linear.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import mjx
    >>> T, F = mjx.state_maps(dynmodels.load("cartpole"))  # x = (theta, theta_dot, x, x_dot); dof 0 the cart
    >>> T.astype(int)
    array([[0, 0, 1, 0],
           [1, 0, 0, 0],
           [0, 0, 0, 1],
           [0, 1, 0, 0]])
    """
    check_plant(plant)
    m, n = plant.model, len(plant.states)
    sizes = (m.nq, m.nv, m.na)
    T = np.concatenate(plant.to_mujoco(np.eye(n)), axis=1).T
    eye = np.eye(sum(sizes))
    F = plant.from_mujoco(*np.split(eye, np.cumsum(sizes)[:-1], axis=1)).T
    x = np.random.default_rng(0).standard_normal((16, n))
    z = np.concatenate(plant.to_mujoco(x), axis=1)
    if not (np.array_equal(z, x @ T.T) and np.array_equal(plant.from_mujoco(*np.split(z, np.cumsum(sizes)[:-1],
                                                                                       axis=1)), z @ F.T)):
        raise MjxError(f"{plant.name}: its book-state map (to_mujoco, from_mujoco) is not linear, and "
                       f"dynmodels.mjx maps states inside jit as matrices")
    return T, F
