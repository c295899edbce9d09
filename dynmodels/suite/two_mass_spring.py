"""dm_control domain: the two carts of Exercise 1.8, placing the far cart (the book's output x2)."""

import numpy as np
from dm_control.utils import containers

from .. import plants
from ..errors import UnknownPlantError
from . import base
from .control import set_point_lqr

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def far_cart(self):
        return self.named.data.qpos["x2"][0]


class Position(base.SetPoint):
    """Push cart 1 (+-2 N) so that cart 2, on the spring, comes to rest at a random target 0.5 to 1.5 m
    away on either side. The carts start near the origin, nearly at rest (the spring a little stretched),
    so staying put scores little; reward 1 within 5 cm of the target, 0.1 at 25 cm beyond."""

    actions, scale = ("u",), (2.0,)  # the push u on cart 1: 2 N at action +-1
    units = {"target": "m"}  # of x2
    target_range, tolerance, margin = (-1.5, 1.5), 0.05, 0.25
    target_gap = 0.5  # |target| >= this: far beyond the start's drift
    bounds = {"target": target_range}  # the episode draws it from target_range

    def initial_state(self, physics):
        # both carts within 10 cm of the origin, moving at most 1 cm/s
        return self.random.uniform(-1, 1, 4) * np.array([0.1, 0.01, 0.1, 0.01])

    def measure(self, physics):
        return physics.far_cart()


@SUITE.add("benchmarking")
@base.checked_task
def position(time_limit=20.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = plants.load("two_mass_spring", preset, **(params or {}))
    return base.environment(plant, Physics, Position(random=random), time_limit, 0.05, environment_kwargs)


def baseline(task: str, env):
    """The classical controller of ``task`` (dynmodels.baselines): for ``position``, LQR with reference
    feed-forward on Exercise 1.8's model (the carts m1, m2 and the spring k, force u on cart 1).

    The gain is python-control's discrete LQR (``dlqr``) of the plant's own ``ss()`` sampled with a
    zero-order hold at the control step, weighted by Bryson's rule (each state's largest acceptable
    excursion): both carts' position errors to the reward's margin (0.25 m), both speeds to 1 m/s and the
    force to its 2 N. The feed-forward is the equilibrium at the target, x* = (r, 0, r, 0) with
    u* = 0 (from [A B; C 0] [x*; u*] = [0; r]), so u = u* - K (x - x*)."""
    if task != "position":
        raise UnknownPlantError(f"no baseline for two_mass_spring task {task!r}; tasks: position")
    margin = env.task.margin
    return set_point_lqr(env, "x2", np.diag([1 / margin**2, 1.0, 1 / margin**2, 1.0]))
