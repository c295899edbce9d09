"""dm_control domain: the theta-r robot arm of Example 1.3, reaching a target point with the load."""

from collections.abc import Callable

import numpy as np
from dm_control.utils import containers

from .. import plants
from ..errors import UnknownPlantError
from ..namespace import array_namespace, stack
from . import base

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def load_position(self):
        """The load's (x, y) in the arm's vertical plane (MuJoCo's x, z)."""
        return self.named.data.xpos["load"][0::2].copy()  # a slice (x, z): JAX arrays take no list index


class Reach(base.Task):
    """Bring the load to a random point of the upper half-annulus 0.5 <= r <= 1.5 m and hold it."""

    actions, scale = ("T_theta", "F_r"), (200.0, 100.0)  # 200 N m and 100 N at action +-1
    units = {"load": ("m", "m"), "target": ("m", "m")}  # (x, y) in the arm's vertical plane
    bounds = {"target": ([-1.5, 0.0], [1.5, 1.5])}  # a point of the upper half-annulus r <= 1.5 m

    def __init__(self, random=None):
        super().__init__(random=random)
        self.target = np.array([0.0, 1.0])  # until an episode draws one

    def start_episode(self, physics):
        r, th = self.random.uniform(0.5, 1.5), self.random.uniform(0.0, np.pi)
        xp = array_namespace(r, th)  # numpy, or jax.numpy (dynmodels.functional)
        self.target = stack(xp, [r * xp.cos(th), r * xp.sin(th)])

    def initial_state(self, physics):
        return [self.random.uniform(-np.pi / 2, np.pi / 2), 0.0, self.random.uniform(0.5, 1.5), 0.0]

    def observe(self, physics):
        return self.observation(state=physics.book_state(), load=physics.load_position(), target=self.target)

    def get_reward(self, physics):
        offset = physics.load_position() - self.target
        distance = array_namespace(offset).linalg.norm(offset)
        return base.tolerance(distance, bounds=(0.0, 0.05), margin=1.0)


@SUITE.add("benchmarking")
@base.checked_task
def reach(time_limit=10.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = plants.load("theta_r", preset, **(params or {}))
    return base.environment(plant, Physics, Reach(random=random), time_limit, 0.02, environment_kwargs)


def baseline(task: str, env) -> Callable:
    """The classical controller of ``task`` on ``env`` (dynmodels.baselines): time_step -> action.

    reach: gravity compensation plus LQR. The target point (x, y) is the arm state theta* = atan2(y, x),
    r* = |(x, y)| at rest; the inputs that hold any state at rest are the gradient of Example 1.3's
    potential U = (m1 r1 + m2 r) g sin(theta): (T_theta, F_r) = ((m1 r1 + m2 r) g cos(theta), m2 g sin(theta)),
    applied at the current state; on top, the LQR (Zak, ch. 5; python-control's ``lqr``) of the plant's
    own ``ss`` at the target with its holding inputs, Bryson's weights (0.05 rad, 1 rad/s, 0.05 m,
    1 m/s, and the inputs' full scale 200 N m, 100 N). The gain is designed once per target.
    """
    import control

    if task != "reach":
        raise UnknownPlantError(f"theta_r has no baseline for task {task!r}; tasks: reach")
    plant, scale = env.physics.plant, np.asarray(env.task.scale, dtype=float)
    p = plant.params
    bryson = np.diag(1 / np.array([0.05, 1.0, 0.05, 1.0]) ** 2), np.diag(1 / scale**2)
    design = {}  # target -> (state, gain)

    def holding(theta, r):
        return np.array([(p["m1"] * p["r1"] + p["m2"] * r) * p["g"] * np.cos(theta), p["m2"] * p["g"] * np.sin(theta)])

    def act(time_step):
        target = tuple(time_step.observation["target"])
        if target not in design:
            theta, r = np.arctan2(target[1], target[0]), np.hypot(*target)
            goal = np.array([theta, 0.0, r, 0.0])
            design.clear()
            design[target] = goal, np.asarray(control.lqr(plant.ss(goal, holding(theta, r)), *bryson)[0])
        goal, K = design[target]
        x = env.physics.book_state()
        return np.clip((holding(x[0], x[2]) - K @ (x - goal)) / scale, -1.0, 1.0)

    return act
