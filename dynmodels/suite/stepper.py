"""dm_control domain: the PM stepper motor of Section 1.7.3, positioning the rotor by phase voltages."""

from collections.abc import Callable

import numpy as np
from dm_control.utils import containers

from .. import plants
from ..errors import UnknownPlantError
from . import base

SUITE = containers.TaggedTasks()


class Physics(base.Physics):
    def rotor_angle(self):
        return self.named.data.qpos["theta"][0]

    def currents(self):
        return self.data.act.copy()


class Position(base.SetPoint):
    """Drive the two phase voltages (+-12 V) to bring the rotor to a random angle and hold it there."""

    actions, scale = ("v_a", "v_b"), (12.0, 12.0)  # the phase voltages: 12 V at action +-1
    units = {"target": "rad"}  # of theta
    target_range, tolerance, margin = (-np.pi, np.pi), 0.01, 0.5
    bounds = {"target": target_range}  # the episode draws it uniformly from target_range

    def measure(self, physics):
        return physics.rotor_angle()


@SUITE.add("benchmarking")
@base.checked_task
def position(time_limit=1.0, random=None, preset=None, params=None, environment_kwargs=None):
    plant = plants.load("stepper", preset, **(params or {}))
    return base.environment(plant, Physics, Position(random=random), time_limit, 0.001, environment_kwargs)


def baseline(task: str, env) -> Callable:
    """The classical controller of ``task`` on ``env`` (dynmodels.baselines): time_step -> action.

    position: LQR in the rotor's frame (field orientation). With c, s = cos, sin(R_t theta), the currents
    i_d = c i_a + s i_b, i_q = -s i_a + c i_b turn (1.61) of Section 1.7.3 into I omega_dot = -B omega
    + K_b i_q, L di_q/dt = v_q - R i_q - K_b omega - L R_t omega i_d, L di_d/dt = v_d - R i_d + L R_t omega
    i_q (v_d, v_q the voltages turned alike): the same at every angle, and, with the speed terms
    L R_t omega (-i_q, i_d) cancelled in (v_d, v_q), exactly the plant's own ``ss`` at theta = 0, zero
    current (where i_a = i_d, i_b = i_q). Its discrete LQR (Zak, ch. 5; python-control's ``c2d`` with
    the control step's zero-order hold, ``dlqr``) drives (theta - target, omega, i_d, i_q) to 0, Bryson's
    weights 0.01 rad (the reward's band), 100 rad/s, 1.2 A (12 V / R) and 12 V; (v_d, v_q) are turned
    back to the phases and clipped at 12 V.
    """
    import control

    if task != "position":
        raise UnknownPlantError(f"stepper has no baseline for task {task!r}; tasks: position")
    plant, scale = env.physics.plant, np.asarray(env.task.scale, dtype=float)
    p = plant.params
    R_t, L = p["R_t"], p["L"]
    sampled = control.c2d(plant.ss(np.zeros(4)), env.control_timestep())
    bryson = np.diag(1 / np.array([0.01, 100.0, 1.2, 1.2]) ** 2), np.diag(1 / scale**2)
    K = np.asarray(control.dlqr(sampled.A, sampled.B, *bryson)[0])

    def act(time_step):
        theta, omega, i_a, i_b = env.physics.book_state()
        c, s = np.cos(R_t * theta), np.sin(R_t * theta)
        i_d, i_q = c * i_a + s * i_b, -s * i_a + c * i_b
        v_d, v_q = -K @ [theta - time_step.observation["target"][0], omega, i_d, i_q]
        v_d, v_q = v_d - L * R_t * omega * i_q, v_q + L * R_t * omega * i_d
        return np.clip(np.array([c * v_d - s * v_q, s * v_d + c * v_q]) / scale, -1.0, 1.0)

    return act
