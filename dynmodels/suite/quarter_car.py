"""dm_control domain: the quarter-car of Exercise 1.5, ride comfort over a random road."""

import numpy as np
from dm_control.utils import containers

from .. import plants
from ..errors import UnknownPlantError
from ..namespace import array_namespace, stack
from . import base

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def body_velocity(self):
        """z_s_dot, the sprung mass's vertical velocity (the book's output y = x2)."""
        return self.book_state()[1]

    def deflection(self):
        return self.named.data.qpos["suspension"][0]

    def body_acceleration(self):
        """z_s_ddot, the sprung mass's vertical acceleration under the inputs held now (Exercise 1.5's
        x2_dot = (-k_s x1 - b_s (x2 - x4) + F_a) / m_s)."""
        return self.plant.f(self.data.time, self.book_state(), self.data.ctrl)[1]


class RideComfort(base.Task):
    """Keep the ride comfortable with the actuator F_a while the road (a sum of random sines, the road
    velocity d) shakes the wheel; the suspension must stay within +-0.1 m.

    Comfort is ISO 2631-1's: the running r.m.s. of the sprung mass's vertical acceleration over
    ``window`` = 1 s (exponentially weighted, observed as ``discomfort``), reward 1 below 0.315 m/s^2
    ("not uncomfortable"), falling to 0.1 at 1.6 m/s^2 (where "uncomfortable" ends), times 1 within the
    travel, falling to 0.1 at 5 cm beyond. The road's four sines have velocity amplitudes of 0.05 to
    0.2 m/s at 1 to 12 rad/s (a flat road-velocity spectrum, as ISO 8608's roads), rough enough that the
    passive suspension is uncomfortable, not so rough that it leaves its travel."""

    actions, scale = ("F_a",), (2000.0,)  # the actuator force F_a: 2000 N at action +-1
    units = {"discomfort": "m/s^2"}  # the running r.m.s. of z_s_ddot
    travel, window = 0.1, 1.0  # m, the suspension's limit; s, ISO 2631-1's running r.m.s. time
    comfortable, uncomfortable = 0.315, 1.6  # m/s^2 r.m.s.: ISO 2631-1's "not uncomfortable", reward 0.1

    def __init__(self, random=None):
        super().__init__(random=random)
        self.road = (np.zeros(4), np.ones(4), np.zeros(4))  # a flat road until an episode draws one
        self.mean_square, self.time = 0.0, 0.0  # the running mean square of z_s_ddot and when it was taken

    def start_episode(self, physics):
        self.road = (self.random.uniform(0.05, 0.2, 4), self.random.uniform(1.0, 12.0, 4),
                     self.random.uniform(0, 2 * np.pi, 4))

    def after_step(self, physics):
        # the exponentially weighted running mean square (time constant ``window``), sampled each step
        a2, dt = physics.body_acceleration() ** 2, physics.data.time - self.time
        self.mean_square = a2 + (self.mean_square - a2) * array_namespace(a2, dt).exp(-dt / self.window)
        self.time = physics.data.time
        super().after_step(physics)  # dm_control's: the reward's colours

    def exogenous(self, physics):
        amp, w, phase = self.road
        xp = array_namespace(amp, physics.data.time)  # numpy, or jax.numpy (dynmodels.functional)
        return stack(xp, [0.0, xp.sum(amp * xp.cos(w * physics.data.time + phase))])

    def initial_state(self, physics):
        # a small random bounce: suspension and tyre deflected, both masses moving
        x = self.random.uniform(-1, 1, 4) * np.array([0.02, 0.1, 0.002, 0.1])
        # the running mean square starts at the bounce's own acceleration (F_a = 0 at a reset), before
        # dm_control's initialize_episode reads the reward
        at_rest = np.zeros(len(physics.plant.inputs))
        self.mean_square, self.time = physics.plant.f(0.0, x, at_rest)[1] ** 2, physics.data.time
        return x

    def observe(self, physics):
        return self.observation(state=physics.book_state(),
                                discomfort=array_namespace(self.mean_square).sqrt(self.mean_square))

    def get_reward(self, physics):
        comfort = base.tolerance(array_namespace(self.mean_square).sqrt(self.mean_square),
                                 bounds=(0.0, self.comfortable), margin=self.uncomfortable - self.comfortable)
        travel = base.tolerance(physics.deflection(), bounds=(-self.travel, self.travel), margin=0.05)
        return comfort * travel


@SUITE.add("benchmarking")
@base.checked_task
def ride_comfort(time_limit=5.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = plants.load("quarter_car", preset, **(params or {}))
    return base.environment(plant, Physics, RideComfort(random=random), time_limit, 0.01, environment_kwargs)


def baseline(task: str, env):
    """The classical controller of ``task`` (dynmodels.baselines): for ``ride_comfort``, skyhook damping
    (Karnopp's), F_a = -c_sky z_s_dot, on Exercise 1.5's quarter car.

    The skyhook damper ties the sprung mass to the inertial frame; c_sky = 2 sqrt(k_s m_s) damps the body
    mode (the sprung mass on the suspension spring, wheel held) critically by itself, on top of the
    passive b_s. The suspension-travel limit is respected: while the suspension is at or beyond its
    +-0.1 m, a skyhook force that would push it further out is withheld. The force saturates at the
    actuator's 2000 N."""
    if task != "ride_comfort":
        raise UnknownPlantError(f"no baseline for quarter_car task {task!r}; tasks: ride_comfort")
    p, scale, limit = env.physics.plant.params, env.task.scale[0], env.task.travel
    c_sky = 2.0 * np.sqrt(p["k_s"] * p["m_s"])
    states = env.physics.plant.states
    travel, body = states.index("z_s_minus_z_u"), states.index("z_s_dot")

    def act(time_step):
        x = time_step.observation["state"]
        force = -c_sky * x[body]
        if force * x[travel] > 0 and abs(x[travel]) >= limit:  # F_a > 0 stretches the suspension
            force = 0.0
        return np.clip([force / scale], -1.0, 1.0)

    return act
