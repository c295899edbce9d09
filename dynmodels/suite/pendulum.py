"""dm_control domain: the pendulum of Example 1.2, swing-up with a torque too weak to lift it directly."""

from collections.abc import Callable

import numpy as np
from dm_control.utils import containers

from .. import plants
from ..errors import UnknownPlantError
from ..namespace import array_namespace
from . import base

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def angle(self):
        """theta, from the downward vertical."""
        return self.named.data.qpos["hinge"][0]

    def angular_velocity(self):
        return self.named.data.qvel["hinge"][0]


class SwingUp(base.Task):
    """Bring the bob above the hub and hold it there; |u| <= M g l / 3, so it must pump energy in."""

    actions = ("u",)
    units = {"orientation": ("1", "1"), "velocity": "rad/s"}  # [cos theta, sin theta]; theta_dot
    bounds = {"orientation": (-1.0, 1.0)}  # [cos(theta), sin(theta)]

    def __init__(self, limit, random=None):
        self.scale = (limit,)  # the hub torque at action +-1: M g l / 3
        super().__init__(random=random)

    def initial_state(self, physics):
        return [self.random.uniform(-np.pi, np.pi), 0.0]

    def observe(self, physics):
        th = physics.angle()
        xp = array_namespace(th)  # numpy, or jax.numpy (dynmodels.functional)
        return self.observation(orientation=[xp.cos(th), xp.sin(th)], velocity=physics.angular_velocity())

    def get_reward(self, physics):
        th = physics.angle()
        return base.tolerance(-array_namespace(th).cos(th), bounds=(np.cos(np.deg2rad(8)), 1.0), margin=0.0)


@SUITE.add("benchmarking")
@base.checked_task
def swingup(time_limit=20.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = plants.load("pendulum", preset, **(params or {}))
    p = plant.params
    task = SwingUp(p["M"] * p["g"] * p["l"] / 3, random=random)
    return base.environment(plant, Physics, task, time_limit, 0.02, environment_kwargs)


def baseline(task: str, env) -> Callable:
    """The classical controller of ``task`` on ``env`` (dynmodels.baselines): time_step -> action.

    swingup: energy shaping, then an LQR catch. Away from the top the full torque u_max pumps the
    pendulum's energy E (``Pendulum.energy``, Example 1.2: 1/2 M l^2 theta_dot^2 + M g l (1 - cos theta))
    toward the top's 2 M g l: u = u_max sign((2 M g l - E) theta_dot), so dE/dt = u theta_dot >= 0 below
    it (a bang-bang energy controller, Astrom & Furuta 2000). Within 0.3 rad of the top (where
    u_max = M g l / 3 still beats gravity, asin(1/3) = 0.34 rad) an LQR (Zak, ch. 5; python-control's
    ``lqr``) on the plant's own ``ss`` at theta = pi holds it, with Bryson's weights (0.1 rad, 0.5 rad/s,
    u_max).
    """
    import control

    if task != "swingup":
        raise UnknownPlantError(f"pendulum has no baseline for task {task!r}; tasks: swingup")
    plant, u_max = env.physics.plant, env.task.scale[0]
    p = plant.params
    top = 2 * p["M"] * p["g"] * p["l"]
    bryson = np.diag(1 / np.array([0.1, 0.5]) ** 2)
    K = np.asarray(control.lqr(plant.ss([np.pi, 0.0]), bryson, [[1 / u_max**2]])[0])[0]

    def act(time_step):
        theta, theta_dot = env.physics.book_state()
        error = np.arctan2(-np.sin(theta), -np.cos(theta))  # theta - pi, wrapped to (-pi, pi]
        if abs(error) < 0.3:
            u = -K @ [error, theta_dot]
        else:  # copysign, not sign: at rest (theta_dot = 0, even hanging straight down) it still pushes
            u = u_max * np.sign(top - plant.energy([theta, theta_dot])) * np.copysign(1.0, theta_dot)
        return np.clip([u / u_max], -1.0, 1.0)

    return act
