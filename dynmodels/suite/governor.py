"""dm_control domain: Watt's governor of Section 1.7.1, holding the engine speed against load steps."""

import numpy as np
from dm_control.utils import containers, rewards

import dynmodels

from . import base

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def engine_speed(self):
        """omega, the flywheel's speed (the spindle turns at N omega)."""
        return self.book_state()[2]


class SpeedRegulation(base.Task):
    """The governor's valve regulates proportionally and so droops under load; the agent adds a trim
    torque (the throttle) to hold omega_0 while the load steps by up to +-15 % at random times."""

    actions, limits = ("trim",), (2000.0,)

    def initialize_episode(self, physics):
        plant = physics.plant
        self.omega0 = plant.equilibrium()[2]
        self.steps = np.sort(self.random.uniform(1.0, 20.0, 3))
        self.loads = self.random.uniform(-0.15, 0.15, 3) * plant.params["tau"]
        super().initialize_episode(physics)

    def before_step(self, action, physics):
        load = float(np.sum(self.loads[self.steps <= physics.data.time]))
        trim = float(np.clip(self.checked_action(action)[0], -self.limits[0], self.limits[0]))
        physics.set_control([load - trim])  # dtau: the net extra load torque on the flywheel

    def initial_state(self, physics):
        return physics.plant.equilibrium() + [self.random.uniform(-0.02, 0.02), 0.0, 0.0]

    def get_observation(self, physics):
        return self.observation(state=physics.book_state(), speed_error=physics.engine_speed() - self.omega0)

    def get_reward(self, physics):
        error = physics.engine_speed() / self.omega0 - 1
        return rewards.tolerance(error, bounds=(-0.005, 0.005), margin=0.1)


@SUITE.add("benchmarking")
@base.checked_task
def speed_regulation(time_limit=30.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = dynmodels.load("governor", preset, **(params or {}))
    return base.environment(plant, Physics, SpeedRegulation(random=random), time_limit, 0.05,
                            environment_kwargs)
