"""Controller designs that several domains' baselines share, below the domains (dynmodels.baselines
re-exports them): a domain's ``baseline`` may use them without importing dynmodels.baselines, which
itself imports the suite."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def set_point_lqr(env, output: str, Q) -> Callable:
    """LQR with reference feed-forward for a set-point task (``dynmodels.suite.base.SetPoint``) of a
    single-input plant that is linear about rest: the gain is python-control's discrete LQR (``dlqr``) of
    the plant's own ``ss()`` at x = 0, sampled with a zero-order hold at the control step, with state
    weights ``Q`` and the input weighted by 1 / scale^2 (Bryson's rule: the largest acceptable excursion
    of each); the feed-forward is the equilibrium at the target r of the state ``output``,
    ``[A B; C 0] [x*; u*] = [0; r]``, so that ``u = u* - K (x - x*)``. The target is read from the observation."""
    import control

    plant, scale = env.physics.plant, env.task.scale[0]
    n = len(plant.states)
    A, B = plant.linearize(np.zeros(n))
    gain, _, _ = control.dlqr(control.c2d(plant.ss(np.zeros(n)), env.control_timestep()), Q, 1 / scale**2)
    C = np.eye(n)[[plant.states.index(output)]]
    unit = np.linalg.solve(np.block([[A, B], [C, np.zeros((1, 1))]]), np.eye(n + 1)[n])
    x_unit, u_unit = unit[:n], unit[n]

    def act(time_step):
        r = float(time_step.observation["target"][0])
        u = u_unit * r - gain @ (env.physics.book_state() - x_unit * r)
        return np.clip(u / scale, -1.0, 1.0)

    return act
