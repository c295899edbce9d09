"""dm_control domain: the car of Section 1.7.2, changing lane by steering."""

import numpy as np
from dm_control.utils import containers, rewards

from .. import plants
from ..errors import UnknownPlantError
from . import base

SUITE = containers.TaggedTasks()

LANE = 3.5  # m, a lane's width


class Physics(base.Physics):
    def lateral_position(self):
        """Y in the fixed frame (positive to the left)."""
        return self.named.data.qpos["Y"][0]

    def heading(self):
        """theta, the book's heading (positive to the right)."""
        return self.book_state()[1]


class LaneChange(base.Task):
    """Move one lane to the left (or right) at the forward speed v_x, and settle straight in it."""

    actions, scale = ("delta_f",), (0.1,)  # the front steer angle: 0.1 rad at action +-1
    units = {"lane_error": "m"}  # Y - the target lane's centre

    def __init__(self, random=None):
        super().__init__(random=random)
        self.target = LANE  # until an episode draws a side

    def start_episode(self, physics):
        self.target = LANE * self.random.choice([-1.0, 1.0])

    def initial_state(self, physics):
        # somewhere in the own lane, nearly straight
        return [0.0, self.random.uniform(-0.02, 0.02), 0.0, self.random.uniform(-0.3, 0.3)]

    def observe(self, physics):
        return self.observation(state=physics.book_state(), lane_error=physics.lateral_position() - self.target)

    lane_margin, heading_margin = LANE, 0.2  # the reward falls to 0.1 this far beyond +-0.2 m, +-0.02 rad

    def get_reward(self, physics):
        in_lane = rewards.tolerance(physics.lateral_position() - self.target, bounds=(-0.2, 0.2),
                                    margin=self.lane_margin)
        straight = rewards.tolerance(physics.heading(), bounds=(-0.02, 0.02), margin=self.heading_margin)
        return in_lane * straight


@SUITE.add("benchmarking")
@base.checked_task
def lane_change(time_limit=8.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = plants.load("vehicle", preset, **(params or {}))
    return base.environment(plant, Physics, LaneChange(random=random), time_limit, 0.02, environment_kwargs)


def baseline(task: str, env):
    """The classical controller of ``task`` (dynmodels.baselines): for ``lane_change``, a path-tracking
    LQR on the book's linear bicycle model (1.54), Section 1.7.2, steering the front wheels only.

    The model is the plant's own ``ss()`` at straight running, input delta_f (the rear wheels are not
    steered), sampled with a zero-order hold at the control step; its state (y_dot, theta, omega_z, Y) is
    taken relative to the target lane's centre line, e = (y_dot, theta, omega_z, Y - Y_target), whose
    straight run there is an equilibrium with delta_f = 0. python-control's discrete LQR (``dlqr``)
    weighs it by Bryson's rule (each state's largest acceptable excursion): the lateral error to the
    reward's lane margin (3.5 m), the heading to its heading margin (0.2 rad), the lateral velocity and
    yaw rate not at all, and the steer to its 0.1 rad; delta_f = -K e."""
    import control

    if task != "lane_change":
        raise UnknownPlantError(f"no baseline for vehicle task {task!r}; tasks: lane_change")
    plant, dt, scale = env.physics.plant, env.control_timestep(), env.task.scale[0]
    front = plant.ss(np.zeros(4))[:, "delta_f"]
    Q = np.diag([0.0, 1 / env.task.heading_margin**2, 0.0, 1 / env.task.lane_margin**2])
    gain, _, _ = control.dlqr(control.c2d(front, dt), Q, 1 / scale**2)
    lane = plant.states.index("Y")

    def act(time_step):
        error = np.array(time_step.observation["state"], dtype=float)
        error[lane] = time_step.observation["lane_error"][0]
        return np.clip(-(gain @ error) / scale, -1.0, 1.0)

    return act
