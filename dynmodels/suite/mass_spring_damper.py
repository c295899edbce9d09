"""dm_control domain: the mass-spring-damper of Exercise 1.9, holding the mass at a target."""

import numpy as np
from dm_control.utils import containers

from .. import plants
from ..errors import UnknownPlantError
from . import base
from .control import set_point_lqr

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def position(self):
        return self.named.data.qpos["x"][0]


class Hold(base.SetPoint):
    """Move the mass to a random target against the spring (+-50 N) and hold it still. The target lies
    0.15 to 0.4 m from the spring's rest on either side and the mass starts near rest, so letting go (the
    spring returns it to 0) scores little; reward 1 within 1 cm of the target, 0.1 at 10 cm beyond."""

    actions, scale = ("F",), (50.0,)  # the force F: 50 N at action +-1; holding 0.4 m takes K 0.4 = 40 N
    units = {"target": "m"}  # of x
    target_range, tolerance, margin = (-0.4, 0.4), 0.01, 0.1
    target_gap = 0.15  # |target| >= this: never within reach of the released spring
    bounds = {"target": target_range}  # the episode draws it from target_range

    def initial_state(self, physics):
        return [self.random.uniform(-0.05, 0.05), self.random.uniform(-0.2, 0.2)]

    def measure(self, physics):
        return physics.position()


@SUITE.add("benchmarking")
@base.checked_task
def hold(time_limit=5.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = plants.load("mass_spring_damper", preset, **(params or {}))
    return base.environment(plant, Physics, Hold(random=random), time_limit, 0.01, environment_kwargs)


def baseline(task: str, env):
    """The classical controller of ``task`` (dynmodels.baselines): for ``hold``, LQR with reference
    feed-forward on Exercise 1.9's model, M x_ddot + B x_dot + K x = F.

    The gain is python-control's discrete LQR (``dlqr``) of the plant's own ``ss()`` sampled with a
    zero-order hold at the control step, weighted by Bryson's rule (each state's largest acceptable
    excursion: the position error to the reward's margin, 0.1 m, the speed to 1 m/s; the force to its
    50 N); the feed-forward puts the equilibrium at the target, x* = (r, 0) with F* = K r (the force
    that holds the spring there), so u = F* - K_lqr (x - x*)."""
    if task != "hold":
        raise UnknownPlantError(f"no baseline for mass_spring_damper task {task!r}; tasks: hold")
    return set_point_lqr(env, "x", np.diag([1 / env.task.margin**2, 1.0]))
