"""dm_control domain: the stick balancer of Section 1.7.4, with the book's Coulomb cart friction."""

from collections.abc import Callable

import numpy as np
from dm_control.utils import containers

from .. import plants
from ..errors import UnknownPlantError
from ..namespace import array_namespace
from . import base

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def cart_position(self):
        return self.named.data.qpos["slider"][0]

    def angle(self):
        """theta, from the upward vertical."""
        return self.named.data.qpos["hinge"][0]

    def velocities(self):
        return self.data.qvel.copy()


class Balance(base.Task):
    """Keep the stick up (within 0.2 rad of the top) and the cart near the middle (friction mu_c opposes
    every move of the cart); swing-up starts it hanging. ``push`` > 0: a disturbance force on the cart,
    added to the agent's u (the book's u is the cart's whole applied force), a new Gaussian level of
    standard deviation ``push`` newtons every ``push_hold`` seconds, drawn with the task's ``random``."""

    actions, scale = ("u",), (20.0,)  # the cart force u: 20 N at action +-1
    units = {"position": ("m", "1", "1"), "velocity": ("m/s", "rad/s")}  # [x, cos theta, sin theta]; [x_dot, theta_dot]
    bounds = {"position": ([-np.inf, -1.0, -1.0], [np.inf, 1.0, 1.0])}  # [x, cos(theta), sin(theta)]

    push_hold = 0.5  # s, how long each push level is held

    def __init__(self, swing_up, push=0.0, random=None):
        self.swing_up = swing_up
        super().__init__(random=random)
        self.push, self.pushes = push, []

    def start_episode(self, physics):
        self.pushes = []

    def disturbance(self, time) -> float:
        """The push on the cart at ``time`` (N), its levels drawn as the episode reaches them."""
        if not self.push > 0:  # no push: no draw (and no level index, which a traced time has not)
            return 0.0
        k = int(time // self.push_hold)
        while len(self.pushes) <= k:
            self.pushes.append(self.random.normal(0.0, self.push))
        return self.pushes[k]

    def set_inputs(self, physics, values):
        physics.set_control([values[0] + self.disturbance(physics.data.time)])

    def initial_state(self, physics):
        theta = np.pi + self.random.uniform(-0.1, 0.1) if self.swing_up else self.random.uniform(-0.1, 0.1)
        return [theta, 0.0, self.random.uniform(-0.5, 0.5), 0.0]

    def observe(self, physics):
        th = physics.angle()
        xp = array_namespace(th)  # numpy, or jax.numpy (dynmodels.functional)
        return self.observation(position=[physics.cart_position(), xp.cos(th), xp.sin(th)],
                                velocity=physics.velocities())

    def get_reward(self, physics):
        # Upright: 1 within 0.2 rad of the top, 0.1 at 1.2 rad. (Not (cos theta + 1) / 2: a stick that
        # falls and then swings freely over the top averages 1/2 of that, doing nothing.)
        th = physics.angle()
        xp = array_namespace(th)
        theta = xp.arctan2(xp.sin(th), xp.cos(th))
        upright = base.tolerance(theta, bounds=(-0.2, 0.2), margin=1.0)
        centered = base.tolerance(physics.cart_position(), bounds=(-0.25, 0.25), margin=2.0)
        return upright * (1 + centered) / 2


@SUITE.add("benchmarking")
@base.checked_task
def balance(time_limit=10.0, random=None, preset=None, params=None, push=0.0, environment_kwargs=None):
    push = base.check_sigma(push, "push", "cartpole balance")  # before the plant compiles
    plant = plants.load("cartpole", preset, **(params or {}))
    return base.environment(plant, Physics, Balance(False, push, random), time_limit, 0.01, environment_kwargs)


@SUITE.add("benchmarking")
@base.checked_task
def swingup(time_limit=10.0, random=None, preset=None, params=None, push=0.0, environment_kwargs=None):
    push = base.check_sigma(push, "push", "cartpole swingup")
    plant = plants.load("cartpole", preset, **(params or {}))
    return base.environment(plant, Physics, Balance(True, push, random), time_limit, 0.01, environment_kwargs)


def baseline(task: str, env) -> Callable:
    """The classical controller of ``task`` on ``env`` (dynmodels.baselines): time_step -> action.

    Both tasks hold the stick with an LQR (Zak, ch. 5) from python-control's ``lqr`` on the plant's own
    linearisation ``ss`` about the upright, taken at a sliding state (x_dot = 1 m/s: there the Coulomb
    friction mu_c sign(x_dot) of Section 1.7.4 has zero derivative, so A, B are the frictionless ones),
    with Bryson's weights (theta 0.2 rad, theta_dot 1 rad/s, x 0.25 m, x_dot 1 m/s, u 20 N), plus the
    feed-forward mu_c tanh(x_dot / 0.01 m/s) that cancels the friction while the cart slides.

    swingup: energy shaping (Astrom & Furuta 2000) until the stick is within 0.5 rad of the top, then the
    LQR catches it. The stick's energy about the hinge, E = 1/2 (4/3) m l^2 theta_dot^2 + m g l (cos theta
    - 1), is 0 upright at rest; the cart acceleration a = 2 g (E / m g l) sign(theta_dot cos theta) makes
    dE/dt = -m l cos(theta) theta_dot a >= 0 while E < 0, and a PD term (1 rad/s, damping 0.7) keeps the
    cart near the middle. The force giving a is solved from the book's f (affine in u, friction included).
    """
    import control

    if task not in ("balance", "swingup"):
        raise UnknownPlantError(f"cartpole has no baseline for task {task!r}; tasks: balance, swingup")
    plant, scale = env.physics.plant, env.task.scale[0]
    p = plant.params
    m, l, g, mu_c = p["m"], p["l"], p["g"], p["mu_c"]
    bryson = np.diag(1 / np.array([0.2, 1.0, 0.25, 1.0]) ** 2)
    K = np.asarray(control.lqr(plant.ss([0.0, 0.0, 0.0, 1.0]), bryson, [[1 / scale**2]])[0])[0]
    catch = 0.5 if task == "swingup" else np.inf  # rad from the top where the LQR takes over

    def act(time_step):
        x = env.physics.book_state()
        theta = np.arctan2(np.sin(x[0]), np.cos(x[0]))
        if abs(theta) < catch:
            u = -K @ [theta, x[1], x[2], x[3]] + mu_c * np.tanh(x[3] / 0.01)
        else:
            energy = 0.5 * (4 / 3) * m * l**2 * x[1] ** 2 + m * g * l * (np.cos(theta) - 1)
            a = 2 * g * energy / (m * g * l) * np.sign(x[1] * np.cos(theta)) - 1.0 * x[2] - 1.4 * x[3]
            a0, a1 = plant.f(0.0, x, [0.0])[3], plant.f(0.0, x, [1.0])[3]  # x_ddot at u = 0 and 1 N
            u = (a - a0) / (a1 - a0)
        return np.clip([u / scale], -1.0, 1.0)

    return act
