"""dynmodels.suite with every task randomised and noisy: ``load`` adds ``ROBUST`` to the caller's
task_kwargs (the caller's own keys win). tests/test_dm_control_suite_test.py points a second copy of
dm_control's suite_test.py here, so dm_control's own checks run on the robust tasks too."""

from dynmodels import suite
from dynmodels.suite import *  # noqa: F403  (ALL_TASKS, BENCHMARKING, REWARD_VIZ, ...: suite_test reads them)

ROBUST = {"randomize": 0.2, "obs_noise": 0.01, "action_noise": 0.05}


def load(domain_name, task_name, task_kwargs=None, environment_kwargs=None, visualize_reward=False):
    return suite.load(domain_name, task_name, {**ROBUST, **(task_kwargs or {})}, environment_kwargs,
                      visualize_reward)
