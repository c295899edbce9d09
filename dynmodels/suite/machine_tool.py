"""dm_control domain: the machine-tool drive of Exercise 1.6, positioning the table (the load angle)."""

import numpy as np
from dm_control.utils import containers

from .. import plants
from ..errors import UnknownPlantError
from . import base
from .control import set_point_lqr

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def load_angle(self):
        """theta_l, the lead screw's end: the table position (the book's output)."""
        return self.named.data.qpos["theta_l"][0]


class Position(base.SetPoint):
    """Turn the lead screw to a random target angle 0.5 to 2 rad away on either side, through the geared,
    torsionally soft drive. The drive starts near theta_l = 0, nearly at rest, so holding still scores
    little; reward 1 within 0.01 rad of the target, 0.1 at 0.25 rad beyond."""

    actions, scale = ("tau_m",), (0.1,)  # the motor torque: 0.1 N m at action +-1 (table ~1.9 rad/s at most)
    units = {"target": "rad"}  # of theta_l
    target_range, tolerance, margin = (-2.0, 2.0), 0.01, 0.25
    target_gap = 0.5  # |target| >= this: far beyond the start's drift
    bounds = {"target": target_range}  # the episode draws it from target_range

    def initial_state(self, physics):
        # the table within 0.05 rad of 0, the screw a little twisted, both shafts slowly turning
        theta_l = self.random.uniform(-0.05, 0.05)
        theta_m = theta_l / physics.plant.params["N"] + self.random.uniform(-0.05, 0.05)
        return [theta_m, self.random.uniform(-0.5, 0.5), theta_l, self.random.uniform(-0.1, 0.1)]

    def measure(self, physics):
        return physics.load_angle()


@SUITE.add("benchmarking")
@base.checked_task
def position(time_limit=5.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = plants.load("machine_tool", preset, **(params or {}))
    return base.environment(plant, Physics, Position(random=random), time_limit, 0.005, environment_kwargs)


def baseline(task: str, env):
    """The classical controller of ``task`` (dynmodels.baselines): for ``position``, LQR with reference
    feed-forward on Exercise 1.6's model (motor I_m, c_m; gear N; torsional screw k; load I_l, c_l).

    The gain is python-control's discrete LQR (``dlqr``) of the plant's own ``ss()`` sampled with a
    zero-order hold at the control step, weighted by Bryson's rule (each state's largest acceptable
    excursion): the table angle theta_l to the reward's margin (0.25 rad), the motor angle to the same seen
    through the gear (0.25 rad / N), the shaft speeds to their top speeds at full torque (the motor's
    tau / (c_m + N^2 c_l), the table's N times that) and the torque to its 0.1 N m. The feed-forward is
    the equilibrium at the target, x* = (r / N, 0, r, 0) with tau* = 0 (from [A B; C 0] [x*; u*] =
    [0; r]), so tau_m = tau* - K (x - x*)."""
    if task != "position":
        raise UnknownPlantError(f"no baseline for machine_tool task {task!r}; tasks: position")
    p, margin = env.physics.plant.params, env.task.margin
    top = env.task.scale[0] / (p["c_m"] + p["N"] ** 2 * p["c_l"])  # the motor's top speed at full torque
    Q = np.diag([(p["N"] / margin) ** 2, 1 / top**2, 1 / margin**2, 1 / (p["N"] * top) ** 2])
    return set_point_lqr(env, "theta_l", Q)
