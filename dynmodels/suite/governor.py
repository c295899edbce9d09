"""dm_control domain: Watt's governor of Section 1.7.1, holding the engine speed against load steps."""

from collections.abc import Callable

import numpy as np
from dm_control.utils import containers, rewards

from .. import plants
from ..errors import UnknownPlantError
from . import base

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def engine_speed(self):
        """omega, the flywheel's speed (the spindle turns at N omega)."""
        return self.book_state()[2]


class SpeedRegulation(base.Task):
    """Hold the engine at omega_0 within +-1 % while the load torque changes; the agent adds a trim
    torque (the throttle) to the governor's valve.

    Watt's valve is proportional, so it droops: holding an extra load d needs kappa cos(phi) = tau + d,
    and the arms' balance N^2 omega^2 cos(phi) = g then gives omega / omega_0 = sqrt(tau / (tau + d)).
    The load is held at 4 levels (from t = 0 and from 3 random times in 5-25 s), each 10-20 % of tau
    (800-1600 N m, within the trim's 2000 N m) of random sign: on the valve alone the speed settles
    4.7-8.7 % low (d > 0) or 5.4-11.8 % high (d < 0), at least 3.7 % beyond the reward's +-1 % band,
    where the reward (0.1 at 2 % beyond) is below 1e-3. Only a trim equal to the load (the agent's:
    the load is not observed) holds omega_0, with phi back at phi_0."""

    actions, scale = ("trim",), (2000.0,)  # the trim torque: 2000 N m at action +-1
    units = {"speed_error": "rad/s", "trim": "N m"}  # omega - omega_0; the action trim, a torque (not an input)
    tolerance, margin = 0.01, 0.02  # the speed band (+-1 % of omega_0) and 2 % beyond it, where reward 0.1

    def __init__(self, random=None):
        super().__init__(random=random)
        self.steps, self.loads = np.zeros(1), np.zeros(1)  # no load until an episode draws its levels

    def start_episode(self, physics):
        self.steps = np.concatenate([[0.0], np.sort(self.random.uniform(5.0, 25.0, 3))])
        sign = self.random.choice([-1.0, 1.0], 4)
        self.loads = sign * self.random.uniform(0.1, 0.2, 4) * physics.plant.params["tau"]

    def load(self, time) -> float:
        """The extra load torque at ``time``: the level of the last change before it."""
        return float(self.loads[np.searchsorted(self.steps, time, side="right") - 1])

    def set_inputs(self, physics, values):
        physics.set_control([self.load(physics.data.time) - values[0]])  # dtau: the net extra load torque

    def initial_state(self, physics):
        return physics.plant.equilibrium() + [self.random.uniform(-0.02, 0.02), 0.0, 0.0]

    def observe(self, physics):
        omega0 = physics.plant.equilibrium()[2]
        return self.observation(state=physics.book_state(), speed_error=physics.engine_speed() - omega0)

    def get_reward(self, physics):
        error = physics.engine_speed() / physics.plant.equilibrium()[2] - 1
        return rewards.tolerance(error, bounds=(-self.tolerance, self.tolerance), margin=self.margin)


@SUITE.add("benchmarking")
@base.checked_task
def speed_regulation(time_limit=30.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = plants.load("governor", preset, **(params or {}))
    return base.environment(plant, Physics, SpeedRegulation(random=random), time_limit, 0.05,
                            environment_kwargs)


def baseline(task: str, env) -> Callable:
    """The classical controller of ``task`` on ``env`` (dynmodels.baselines): time_step -> action.

    speed_regulation: throttle trim with integral action, an LQR with an integrator (Zak, ch. 5;
    python-control's ``lqr``). The design model is the plant's own ``ss`` of (1.38) at the equilibrium
    (phi_0, 0, omega_0) of Section 1.7.1, the trim entering as -dtau, augmented with z = integral of
    (omega - omega_0) dt; Bryson's weights: phi 0.1 rad, phi_dot 1 rad/s, omega 1 % of omega_0, z that
    error held for 1 s, the trim's full 2000 N m. The integrator makes the trim settle at the unobserved
    load (no steady-state droop); it sums at the control step and restarts with each episode.
    """
    import control

    if task != "speed_regulation":
        raise UnknownPlantError(f"governor has no baseline for task {task!r}; tasks: speed_regulation")
    plant, scale, dt = env.physics.plant, env.task.scale[0], env.control_timestep()
    x0 = plant.equilibrium()
    lin = plant.ss(x0)
    A = np.block([[lin.A, np.zeros((3, 1))], [np.array([[0.0, 0.0, 1.0, 0.0]])]])
    B = np.vstack([-lin.B, [[0.0]]])  # the trim is -dtau
    band = 0.01 * x0[2]
    Q = np.diag(1 / np.array([0.1, 1.0, band, band]) ** 2)
    K = np.asarray(control.lqr(A, B, Q, [[1 / scale**2]])[0])[0]
    integral = [0.0]

    def act(time_step):
        if time_step.first():
            integral[0] = 0.0
        error = env.physics.book_state() - x0
        trim = -K @ [*error, integral[0]]
        integral[0] += error[2] * dt
        return np.clip([trim / scale], -1.0, 1.0)

    return act
